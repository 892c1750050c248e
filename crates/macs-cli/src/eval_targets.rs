//! The report's verdict: the evaluation's targets for the shipped model, checked against
//! the tables just measured, so that a report says by itself which targets it meets and which
//! it misses (`## Targets`, first in the report).
//!
//! A table that was not asked for (`--tables`) contributes no targets. "Above both baselines"
//! is read literally: a larger value than each baseline's, even where a baseline overshoots
//! ground truth.

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::eval_hand_terms::{HandTerms, PAPER_TABLE_3};
use crate::eval_plausibility::{PAPER_TABLE_2, PlausibilityRow};
use crate::eval_probe::MassProbe;
use crate::eval_sweep::{self, SweepRow};
use crate::eval_timing::TimingRow;
use crate::eval_traj::TrajRow;
use crate::eval_variety::{VarietyReport, VarietyRow};

/// One target and what the tables gave.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Target {
    /// What is asked, in words.
    pub target: String,
    /// What was measured.
    pub measured: String,
    pub met: bool,
}

/// The tables the targets are checked on; `None` for one that was not measured.
#[derive(Clone, Copy, Default)]
pub struct Tables<'a> {
    pub trajectories: Option<&'a [TrajRow]>,
    pub sweep: Option<&'a [SweepRow]>,
    pub variety: Option<&'a VarietyReport>,
    pub probe: Option<&'a MassProbe>,
    pub plausibility: Option<&'a [PlausibilityRow]>,
    pub hand_terms: Option<&'a HandTerms>,
    pub timing: Option<&'a [TimingRow]>,
}

/// Every target the measured tables can decide, in the order of the issue.
pub fn check(tables: Tables) -> Vec<Target> {
    let mut targets = Vec::new();
    if let Some(rows) = tables.plausibility {
        plausibility(rows, &mut targets);
    }
    if let Some(report) = tables.variety {
        variety(report, &mut targets);
    }
    if let Some(probe) = tables.probe {
        push(
            &mut targets,
            "mass probe ≥ 92.8 % (the user study)",
            format!("{:.1} % of {} pairs", probe.ours_percent, probe.pairs),
            probe.ours_percent >= 92.8,
        );
    }
    if let Some(terms) = tables.hand_terms {
        hand_terms(terms, &mut targets);
    }
    if let Some(rows) = tables.trajectories {
        mass_conditioning(rows, &mut targets);
    }
    if let Some(rows) = tables.sweep {
        mass_response(rows, &mut targets);
    }
    if let Some(rows) = tables.timing {
        timing(rows, &mut targets);
    }
    targets
}

fn push(targets: &mut Vec<Target>, target: &str, measured: String, met: bool) {
    targets.push(Target {
        target: target.to_owned(),
        measured,
        met,
    });
}

/// The m_dist target: the paper's 0.041 mm, rounded up.
const M_DIST_TARGET_MM: f64 = 0.05;

/// Table 2: the paper's Ours row or better, and the fit's ablations in its direction.
fn plausibility(rows: &[PlausibilityRow], targets: &mut Vec<Target>) {
    let [
        (_, paper_col, paper_dist, paper_touch),
        (_, _, _, paper_touch_without),
        (_, paper_col_without, paper_dist_without, _),
        ..,
    ] = PAPER_TABLE_2;
    let row = |method: &str| {
        rows.iter()
            .find(|r| r.method == method)
            .map(|r| r.plausibility)
    };
    let Some(ours) = row("Ours") else { return };
    push(
        targets,
        &format!("m_col ≥ {paper_col} % (Table 2)"),
        format!("{:.2} %", ours.m_col_percent),
        ours.m_col_percent >= paper_col,
    );
    if let Some(touch) = ours.m_touch_percent {
        push(
            targets,
            &format!("m_touch ≤ {paper_touch} % (Table 2)"),
            format!("{touch:.2} %"),
            touch <= paper_touch,
        );
    }
    push(
        targets,
        &format!("m_dist ≤ {M_DIST_TARGET_MM} mm (Table 2)"),
        format!("{:.3} mm", ours.m_dist_mm),
        ours.m_dist_mm <= M_DIST_TARGET_MM,
    );
    if let Some(ablation) = row("Ours w/o L_touch")
        && let (Some(with), Some(without)) = (ours.m_touch_percent, ablation.m_touch_percent)
    {
        push(
            targets,
            &format!(
                "without L_touch, m_touch rises (paper: {paper_touch} → {paper_touch_without} %)"
            ),
            format!("{with:.2} → {without:.2} %"),
            without > with,
        );
    }
    if let Some(ablation) = row("Ours w/o L_col") {
        push(
            targets,
            &format!("without L_col, m_col falls (paper: {paper_col} → {paper_col_without} %)"),
            format!(
                "{:.2} → {:.2} %",
                ours.m_col_percent, ablation.m_col_percent
            ),
            ablation.m_col_percent < ours.m_col_percent,
        );
        push(
            targets,
            &format!("without L_col, m_dist rises (paper: {paper_dist} → {paper_dist_without} mm)"),
            format!("{:.3} → {:.3} mm", ours.m_dist_mm, ablation.m_dist_mm),
            ablation.m_dist_mm > ours.m_dist_mm,
        );
    }
}

/// Table 1: within 10 % of ground truth, above both baselines.
fn variety(report: &VarietyReport, targets: &mut Vec<Target>) {
    let row = |source: &str| report.rows.iter().find(|r| r.source == source);
    if let (Some(truth), Some(ours)) = (row("GT"), row("Ours")) {
        let baselines: Vec<&VarietyRow> = ["VAE", "VAE-GAN"].into_iter().filter_map(row).collect();
        type Measure = fn(&VarietyRow) -> Option<f64>;
        let measures: [(&str, Measure); 4] = [
            ("hand diversity", |r| {
                r.hands.as_ref().map(|v| v.diversity.mean)
            }),
            ("hand multimodality", |r| {
                r.hands.as_ref().map(|v| v.multimodality.mean)
            }),
            ("trajectory diversity", |r| {
                Some(r.trajectory.diversity.mean)
            }),
            ("trajectory multimodality", |r| {
                Some(r.trajectory.multimodality.mean)
            }),
        ];
        for (name, measure) in measures {
            let (Some(gt), Some(value)) = (measure(truth), measure(ours)) else {
                continue;
            };
            let share = 100.0 * value / gt;
            push(
                targets,
                &format!("{name} within 10 % of GT (Table 1)"),
                format!("{share:.0} % of GT"),
                (share - 100.0).abs() <= 10.0,
            );
            let others: Vec<(&str, f64)> = baselines
                .iter()
                .filter_map(|b| measure(b).map(|v| (&*b.source, 100.0 * v / gt)))
                .collect();
            if !others.is_empty() {
                let listed: Vec<String> = others
                    .iter()
                    .map(|(source, share)| format!("{source} {share:.0} %"))
                    .collect();
                push(
                    targets,
                    &format!("{name} above both baselines (Table 1)"),
                    format!("ours {share:.0} %, {}", listed.join(", ")),
                    others.iter().all(|&(_, other)| share > other),
                );
            }
        }
    }
}

/// Table 3: HandDiff's acceleration error rises without either temporal term.
fn hand_terms(terms: &HandTerms, targets: &mut Vec<Target>) {
    let pooled = |variant: &str| {
        terms
            .rows
            .iter()
            .find(|r| r.variant == variant)
            .map(|r| r.pooled_m_s2)
    };
    let Some(ours) = pooled("Ours") else { return };
    let [(_, paper_ours), ablations @ ..] = PAPER_TABLE_3;
    for (variant, paper) in ablations {
        if let Some(ablation) = pooled(variant) {
            let term = variant.trim_start_matches("Ours w/o ");
            push(
                targets,
                &format!(
                    "without {term}, acc. dist rises (Table 3, paper: {paper_ours} → {paper})"
                ),
                format!("{ours:.3} → {ablation:.3} m/s²"),
                ablation > ours,
            );
        }
    }
}

/// Table 4: mass conditioning brings the accelerations closer at every training mass.
fn mass_conditioning(rows: &[TrajRow], targets: &mut Vec<Target>) {
    let ratios: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| {
            r.acc_dist_no_mass_m_s2
                .map(|without| (r.mass_kg, without / r.acc_dist_m_s2))
        })
        .collect();
    if ratios.is_empty() {
        return;
    }
    let listed: Vec<String> = ratios
        .iter()
        .map(|(mass, ratio)| format!("{mass} kg {ratio:.2}×"))
        .collect();
    push(
        targets,
        "acc. dist smaller with mass conditioning than without, at every mass (Table 4, \
         paper: 5.5–15× smaller)",
        format!("without / with: {}", listed.join(", ")),
        ratios.iter().all(|&(_, ratio)| ratio > 1.0),
    );
}

/// The sweep: a heavier object never moves faster or accelerates harder, anywhere in the
/// trusted range. Not a target of the issue's list, but what its "heavier → lower peak
/// speed and acceleration" asks of a mass slider.
fn mass_response(rows: &[SweepRow], targets: &mut Vec<Target>) {
    let (Some(lightest), Some(heaviest)) = (rows.first(), rows.last()) else {
        return;
    };
    type Peak = fn(&SweepRow) -> f64;
    let peaks: [(&str, &str, Peak); 2] = [
        ("speed", "m/s", |r| r.peak_speed_m_s),
        ("acceleration", "m/s²", |r| r.peak_acceleration_m_s2),
    ];
    for (name, unit, peak) in peaks {
        let rises = eval_sweep::rises(rows, peak);
        let listed: Vec<String> = rises
            .iter()
            .map(|(lighter, heavier)| format!("{lighter} → {heavier} kg"))
            .collect();
        let measured = format!(
            "{:.2} → {:.2} {unit}; {}",
            peak(lightest),
            peak(heaviest),
            if listed.is_empty() {
                "no rise".to_owned()
            } else {
                format!("rises at {}", listed.join(", "))
            }
        );
        push(
            targets,
            &format!(
                "peak {name} falls with mass over {}–{} kg (mass sweep)",
                lightest.mass_kg, heaviest.mass_kg
            ),
            measured,
            rises.is_empty() && peak(heaviest) < peak(lightest),
        );
    }
}

/// Table 5: RatioNet's timing beats uniform timing at every mass.
fn timing(rows: &[TimingRow], targets: &mut Vec<Target>) {
    if rows.is_empty() {
        return;
    }
    let beaten = rows
        .iter()
        .filter(|r| r.ratio_net_m_s2 < r.interpolation_m_s2)
        .count();
    push(
        targets,
        "RatioNet below uniform timing at every mass (Table 5)",
        format!("below in {beaten} of {} rows", rows.len()),
        beaten == rows.len(),
    );
}

/// The targets as a Markdown section.
pub fn markdown(targets: &[Target]) -> String {
    if targets.is_empty() {
        return String::new();
    }
    let met = targets.iter().filter(|t| t.met).count();
    let mut text = format!(
        "\n## Targets\n\nWhat the shipped model should reach on held-out data, checked against \
         the tables below: {met} of {} met.\n\n| target | measured | |\n|---|---|---|\n",
        targets.len()
    );
    for target in targets {
        let mark = if target.met { "✓" } else { "✗ missed" };
        let _ = writeln!(text, "| {} | {} | {mark} |", target.target, target.measured);
    }
    text
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use macs::core::metrics::Plausibility;

    use super::*;

    fn plausibility_row(
        method: &'static str,
        m_col: f64,
        m_dist: f64,
        m_touch: f64,
    ) -> PlausibilityRow {
        PlausibilityRow {
            method: method.into(),
            clips: 10,
            plausibility: Plausibility {
                m_col_percent: m_col,
                m_dist_mm: m_dist,
                m_touch_percent: Some(m_touch),
                frames: 1200,
                touch_frames: 1000,
            },
        }
    }

    fn verdicts(targets: &[Target]) -> Vec<(&str, bool)> {
        targets.iter().map(|t| (t.target.as_str(), t.met)).collect()
    }

    #[test]
    fn table_2_targets_and_ablation_directions() {
        let rows = [
            plausibility_row("Ours", 99.0, 0.02, 3.0),
            plausibility_row("Ours w/o L_touch", 100.0, 0.0, 40.0),
            plausibility_row("Ours w/o L_col", 99.5, 0.5, 2.0),
        ];
        let targets = check(Tables {
            plausibility: Some(&rows),
            ..Tables::default()
        });
        assert_eq!(
            verdicts(&targets),
            [
                ("m_col ≥ 97.84 % (Table 2)", true),
                ("m_touch ≤ 1.97 % (Table 2)", false),
                ("m_dist ≤ 0.05 mm (Table 2)", true),
                (
                    "without L_touch, m_touch rises (paper: 1.97 → 63.3 %)",
                    true
                ),
                ("without L_col, m_col falls (paper: 97.84 → 38.41 %)", false),
                (
                    "without L_col, m_dist rises (paper: 0.041 → 0.296 mm)",
                    true
                ),
            ]
        );
        assert_eq!(targets[4].measured, "99.00 → 99.50 %");
        let text = markdown(&targets);
        assert!(text.contains("4 of 6 met"), "{text}");
        assert_eq!(text.matches("✗ missed").count(), 2);
    }

    #[test]
    fn mass_conditioning_must_win_at_every_mass() {
        let row = |mass_kg, with, without| TrajRow {
            mass_kg,
            samples: 6,
            truth_clips: 6,
            truth_peak_speed_m_s: 1.0,
            generated_peak_speed_m_s: 1.0,
            truth_peak_acceleration_m_s2: 5.0,
            generated_peak_acceleration_m_s2: 5.0,
            acc_dist_m_s2: with,
            acc_dist_no_mass_m_s2: without,
            acc_dist_training_m_s2: None,
            acc_dist_training_any_mass_m_s2: None,
        };
        let check_rows = |rows: &[TrajRow]| {
            check(Tables {
                trajectories: Some(rows),
                ..Tables::default()
            })
        };
        let won = check_rows(&[row(0.175, 1.0, Some(3.0)), row(2.0, 0.5, Some(0.6))]);
        assert!(won[0].met);
        assert_eq!(
            won[0].measured,
            "without / with: 0.175 kg 3.00×, 2 kg 1.20×"
        );
        let lost = check_rows(&[row(0.175, 1.0, Some(3.0)), row(2.0, 0.6, Some(0.5))]);
        assert!(!lost[0].met);
        // Without the no-mass network there is nothing to decide.
        assert!(check_rows(&[row(2.0, 0.6, None)]).is_empty());
    }

    #[test]
    fn the_sweep_must_fall_with_mass() {
        let row = |mass_kg, peak_speed_m_s, peak_acceleration_m_s2| SweepRow {
            mass_kg,
            draws: 6,
            peak_speed_m_s,
            peak_acceleration_m_s2,
        };
        let sweep = [
            row(0.05, 1.4, 14.0),
            row(1.0, 1.1, 15.0),
            row(10.0, 0.3, 2.0),
        ];
        let targets = check(Tables {
            sweep: Some(&sweep),
            ..Tables::default()
        });
        assert_eq!(
            verdicts(&targets),
            [
                (
                    "peak speed falls with mass over 0.05–10 kg (mass sweep)",
                    true
                ),
                (
                    "peak acceleration falls with mass over 0.05–10 kg (mass sweep)",
                    false
                ),
            ]
        );
        assert_eq!(
            targets[1].measured,
            "14.00 → 2.00 m/s²; rises at 0.05 → 1 kg"
        );
    }

    #[test]
    fn nothing_measured_means_no_section() {
        assert!(check(Tables::default()).is_empty());
        assert_eq!(markdown(&[]), "");
    }
}
