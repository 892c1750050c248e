//! `macs eval --tables sweep`: TrajDiff's response to mass across the whole range the pipeline
//! accepts without a warning ([`macs::TRUSTED_MASS_KG`]), not only at the captured masses that
//! Table 4 measures. A user drags the mass slider anywhere in that range and expects a heavier
//! object to move slower, so a model that wins Table 4 at five masses but bends between them is
//! not good enough; this table is how the report shows it.
//!
//! The sweep masses are log-uniform over the range and deliberately not the paper's five. Each
//! mass is drawn with the same noise (the same seed and request order): the sweep measures how
//! the response changes with mass alone, and common noise keeps sampling noise out of the
//! differences between neighbouring masses.

use std::fmt::Write as _;

use macs::TRUSTED_MASS_KG;
use macs::core::burn::tensor::Device;
use macs::core::diffusion::Sampler;
use macs::core::glam::DVec3;
use macs::core::nets::TrajGenerator;
use serde::{Deserialize, Serialize};

use crate::eval_motions::conditions_per_action;
use crate::eval_traj::mean_peaks;

/// Masses in the sweep, from the lightest to the heaviest trusted mass.
pub const SWEEP_MASSES: usize = 12;

/// At most this many draws per action and mass: common noise makes the differences between
/// masses precise with few draws, and the full sweep then costs a few minutes, not a quarter
/// of the evaluation.
pub const MAX_DRAWS_PER_ACTION: usize = 8;

/// How much a peak may rise from one sweep mass to the next heavier one and still count as
/// falling: light objects all move at the subject's limits (the capture's 0.05, 0.175 and
/// 0.5 kg peak speeds lie within 2.3 % of each other), so a flat stretch must pass.
pub const RISE_TOLERANCE: f64 = 0.03;

/// One mass of the sweep.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SweepRow {
    pub mass_kg: f64,
    pub draws: usize,
    /// Mean over the draws of each trajectory's peak speed, m/s.
    pub peak_speed_m_s: f64,
    /// Mean over the draws of each trajectory's peak acceleration, m/s².
    pub peak_acceleration_m_s2: f64,
}

/// The sweep's masses: log-uniform over the trusted range, to three significant digits.
pub fn sweep_masses() -> Vec<f64> {
    let (lo, hi) = (TRUSTED_MASS_KG.start().ln(), TRUSTED_MASS_KG.end().ln());
    (0..SWEEP_MASSES)
        .map(|i| {
            let mass = (lo + (hi - lo) * i as f64 / (SWEEP_MASSES - 1) as f64).exp();
            let scale = 10f64.powi(2 - mass.log10().floor() as i32);
            (mass * scale).round() / scale
        })
        .collect()
}

/// Draws `draws_per_action` trajectories per action at every sweep mass from `model`.
pub fn evaluate(
    model: &TrajGenerator,
    draws_per_action: usize,
    (frames, fps): (usize, f64),
    (seed, sampler): (u64, Sampler),
) -> anyhow::Result<Vec<SweepRow>> {
    let device = Device::flex();
    let draws = draws_per_action.clamp(1, MAX_DRAWS_PER_ACTION);
    let mut rows = Vec::new();
    for mass_kg in sweep_masses() {
        let requests = conditions_per_action(mass_kg, draws);
        let sample = model.sample(&requests, frames, seed, &sampler, &device)?;
        let centres: Vec<Vec<DVec3>> = (model.poses(sample)?.iter())
            .map(|poses| poses.iter().map(|pose| pose.translation).collect())
            .collect();
        let peaks = mean_peaks(&centres, fps)?;
        rows.push(SweepRow {
            mass_kg,
            draws: centres.len(),
            peak_speed_m_s: peaks.peak_speed_m_s,
            peak_acceleration_m_s2: peaks.peak_held_acceleration_m_s2,
        });
    }
    Ok(rows)
}

/// The neighbouring sweep masses between which `peak` rises by more than
/// [`RISE_TOLERANCE`], lighter first; none for a response that falls with mass.
pub fn rises(rows: &[SweepRow], peak: fn(&SweepRow) -> f64) -> Vec<(f64, f64)> {
    rows.windows(2)
        .filter(|pair| peak(&pair[1]) > peak(&pair[0]) * (1.0 + RISE_TOLERANCE))
        .map(|pair| (pair[0].mass_kg, pair[1].mass_kg))
        .collect()
}

/// The sweep in Markdown.
pub fn markdown(rows: &[SweepRow]) -> String {
    let mut text = format!(
        "\n## Mass sweep: TrajDiff across the trusted range\n\nMean peak object speed and \
         acceleration of the same draws (common noise) at {} log-uniform masses from {} to {} kg, \
         most of them masses no clip was captured at. A heavier object should never move \
         faster: a rise of more than {:.0} % to the next heavier mass is marked.\n\n\
         | mass (kg) | draws | peak speed (m/s) | peak acc. (m/s²) |\n|---|---|---|---|\n",
        rows.len(),
        TRUSTED_MASS_KG.start(),
        TRUSTED_MASS_KG.end(),
        100.0 * RISE_TOLERANCE,
    );
    let speed_rises = rises(rows, |r| r.peak_speed_m_s);
    let acceleration_rises = rises(rows, |r| r.peak_acceleration_m_s2);
    let mark = |found: &[(f64, f64)], mass: f64| {
        if found.iter().any(|&(_, heavier)| heavier == mass) {
            " ↑"
        } else {
            ""
        }
    };
    for row in rows {
        let _ = writeln!(
            text,
            "| {} | {} | {:.3}{} | {:.2}{} |",
            row.mass_kg,
            row.draws,
            row.peak_speed_m_s,
            mark(&speed_rises, row.mass_kg),
            row.peak_acceleration_m_s2,
            mark(&acceleration_rises, row.mass_kg),
        );
    }
    text
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_sweep_spans_the_trusted_range_log_uniformly() {
        let masses = sweep_masses();
        assert_eq!(masses.len(), SWEEP_MASSES);
        assert_eq!(masses[0], *TRUSTED_MASS_KG.start());
        assert_eq!(masses[SWEEP_MASSES - 1], *TRUSTED_MASS_KG.end());
        let ratios: Vec<f64> = masses.windows(2).map(|m| m[1] / m[0]).collect();
        let expected = (TRUSTED_MASS_KG.end() / TRUSTED_MASS_KG.start()).powf(1.0 / 11.0);
        for ratio in ratios {
            // Rounding to three digits moves a ratio by at most about 1 %.
            assert!(
                (ratio / expected - 1.0).abs() < 0.012,
                "{ratio} vs {expected}"
            );
        }
    }

    fn row(mass_kg: f64, peak_speed_m_s: f64) -> SweepRow {
        SweepRow {
            mass_kg,
            draws: 6,
            peak_speed_m_s,
            peak_acceleration_m_s2: 10.0 * peak_speed_m_s,
        }
    }

    #[test]
    fn a_flat_light_end_passes_and_a_rise_is_found() {
        let speed = |r: &SweepRow| r.peak_speed_m_s;
        let saturated = [
            row(0.05, 1.40),
            row(0.1, 1.41),
            row(0.2, 1.39),
            row(1.0, 1.1),
        ];
        assert!(rises(&saturated, speed).is_empty());
        let bent = [
            row(0.05, 0.73),
            row(0.175, 1.57),
            row(2.0, 1.0),
            row(3.0, 1.1),
        ];
        assert_eq!(rises(&bent, speed), [(0.05, 0.175), (2.0, 3.0)]);
        let text = markdown(&bent);
        assert_eq!(text.matches(" ↑").count(), 4, "{text}");
    }
}
