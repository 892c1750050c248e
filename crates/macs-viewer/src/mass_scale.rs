//! The mass slider: a log scale over the masses the pipeline accepts without a warning, with the
//! masses the shipped TrajDiff and HandDiff were trained at marked and everything beyond them
//! labelled as extrapolation.
//!
//! The slider is logarithmic because mass acts multiplicatively on motion (the networks see
//! log₁₀ of it, see `macs_core::diffusion::condition`): 0.2 → 0.4 kg changes a lift about as much
//! as 2 → 4 kg, and a linear slider would squeeze everything below 1 kg into its first tenth.

use std::ops::RangeInclusive;

use egui::{Color32, Pos2, Rect, Response, Sense, Stroke, StrokeKind, Ui, Vec2};
use macs::TRUSTED_MASS_KG;
use macs::fit::capture::{GAP_MASSES_KG, TRAINING_MASSES_KG};
use macs::weights::TRAINED_MASS_KG;

/// The masses the slider spans, kg.
pub const SLIDER_RANGE_KG: RangeInclusive<f64> = TRUSTED_MASS_KG;

/// Whether the motion networks never saw a mass this light or heavy. ConNet and RatioNet saw
/// a narrower range, but the motion on screen is TrajDiff's and HandDiff's.
pub fn is_extrapolation(mass_kg: f64) -> bool {
    !TRAINED_MASS_KG.contains(&mass_kg)
}

/// Where `mass_kg` sits on the slider, 0 (lightest) … 1 (heaviest); masses outside the range
/// clamp to its ends.
pub fn slider_position(mass_kg: f64) -> f64 {
    let (lo, hi) = (SLIDER_RANGE_KG.start().ln(), SLIDER_RANGE_KG.end().ln());
    ((mass_kg.max(f64::MIN_POSITIVE).ln() - lo) / (hi - lo)).clamp(0.0, 1.0)
}

/// The mass at slider `position` (clamped into 0 … 1), rounded to three significant digits so
/// that a dragged value reads cleanly and reproduces from its label.
pub fn mass_at(position: f64) -> f64 {
    let (lo, hi) = (SLIDER_RANGE_KG.start().ln(), SLIDER_RANGE_KG.end().ln());
    let mass_kg = (lo + position.clamp(0.0, 1.0) * (hi - lo)).exp();
    let rounded = round_significant(mass_kg, 3);
    rounded.clamp(*SLIDER_RANGE_KG.start(), *SLIDER_RANGE_KG.end())
}

fn round_significant(x: f64, digits: i32) -> f64 {
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

/// A horizontal log-scale mass slider with the training masses as ticks (the capture's five
/// long, the training-only ones short) and the extrapolation zones tinted. Changes `mass_kg`
/// while dragged or clicked; the response's `changed()` says when.
pub fn mass_slider(ui: &mut Ui, mass_kg: &mut f64) -> Response {
    let width = ui.available_width().max(120.0);
    let (rect, mut response) =
        ui.allocate_exact_size(Vec2::new(width, 30.0), Sense::click_and_drag());
    let rail = Rect::from_min_max(
        Pos2::new(rect.left() + 8.0, rect.top() + 8.0),
        Pos2::new(rect.right() - 8.0, rect.top() + 14.0),
    );
    let x_at = |mass: f64| rail.left() + slider_position(mass) as f32 * rail.width();
    if let Some(pointer) = response.interact_pointer_pos() {
        let position = f64::from((pointer.x - rail.left()) / rail.width());
        let new_mass = mass_at(position);
        if new_mass != *mass_kg {
            *mass_kg = new_mass;
            response.mark_changed();
        }
    }
    let painter = ui.painter();
    let visuals = ui.visuals();
    painter.rect_filled(rail, 3.0, visuals.extreme_bg_color);
    let trained = TRAINED_MASS_KG;
    let zone = Color32::from_rgba_unmultiplied(220, 140, 40, 70);
    for (a, b) in [
        (*SLIDER_RANGE_KG.start(), *trained.start()),
        (*trained.end(), *SLIDER_RANGE_KG.end()),
    ] {
        let r = Rect::from_x_y_ranges(x_at(a)..=x_at(b), rail.y_range());
        painter.rect_filled(r, 0.0, zone);
    }
    let tick = Stroke::new(1.5, visuals.text_color());
    let ticks = TRAINING_MASSES_KG
        .map(|mass| (mass, 6.0))
        .into_iter()
        .chain(GAP_MASSES_KG.map(|mass| (mass, 11.0)));
    for (mass, above_bottom) in ticks {
        let x = x_at(mass);
        painter.line_segment(
            [
                Pos2::new(x, rail.bottom()),
                Pos2::new(x, rect.bottom() - above_bottom),
            ],
            tick,
        );
    }
    let handle = Pos2::new(x_at(*mass_kg), rail.center().y);
    let handle_color = if is_extrapolation(*mass_kg) {
        Color32::from_rgb(230, 150, 40)
    } else {
        visuals.selection.bg_fill
    };
    painter.circle(handle, 7.0, handle_color, visuals.widgets.active.fg_stroke);
    painter.rect_stroke(
        rail,
        3.0,
        visuals.widgets.noninteractive.bg_stroke,
        StrokeKind::Outside,
    );
    response.on_hover_text(format!(
        "log scale; long ticks: the capture's masses {} kg; short ticks: the masses it adds for \
         training, {} kg; tinted: beyond every mass the motion networks were trained at",
        mass_list(&TRAINING_MASSES_KG),
        mass_list(&GAP_MASSES_KG),
    ))
}

fn mass_list(masses_kg: &[f64]) -> String {
    let masses: Vec<String> = masses_kg.iter().map(f64::to_string).collect();
    masses.join(", ")
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn the_ends_of_the_slider_are_the_ends_of_the_range() {
        assert_eq!(mass_at(0.0), 0.05);
        assert_eq!(mass_at(1.0), 10.0);
        assert_eq!(slider_position(0.05), 0.0);
        assert!((slider_position(10.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn equal_mass_ratios_are_equal_distances() {
        let step = |a: f64, b: f64| slider_position(b) - slider_position(a);
        assert!((step(0.2, 0.4) - step(2.0, 4.0)).abs() < 1e-12);
        // 1 kg is the geometric midpoint of 0.1 and 10 kg, not their arithmetic one.
        assert!(
            (slider_position(1.0) - (slider_position(0.1) + slider_position(10.0)) / 2.0).abs()
                < 1e-12
        );
    }

    #[test]
    fn position_and_mass_are_inverse_up_to_three_digits() {
        for mass in [0.05, 0.175, 0.2, 1.0, 2.5, 4.9, 7.3, 10.0] {
            let back = mass_at(slider_position(mass));
            assert!((back - mass).abs() <= 0.005 * mass, "{mass} -> {back}");
        }
        // Every training mass is reachable exactly (three significant digits suffice).
        for mass in TRAINING_MASSES_KG {
            let position = slider_position(mass);
            assert_eq!(mass_at(position), mass);
        }
    }

    #[test]
    fn out_of_range_positions_and_masses_clamp() {
        assert_eq!(mass_at(-3.0), 0.05);
        assert_eq!(mass_at(7.0), 10.0);
        assert_eq!(slider_position(0.0), 0.0);
        assert_eq!(slider_position(1e9), 1.0);
        assert_eq!(slider_position(f64::NAN), 0.0);
    }

    #[test]
    fn extrapolation_is_beyond_every_training_mass() {
        // 0.1 and 5 kg lie between training masses (0.05 and 0.175, 4.9 and 5.5 kg).
        for mass in [0.05, 0.1, 0.175, 2.5, 4.9, 5.0, 5.5] {
            assert!(!is_extrapolation(mass), "{mass} kg");
        }
        for mass in [0.049, 5.6, 10.0] {
            assert!(is_extrapolation(mass), "{mass} kg");
        }
    }
}
