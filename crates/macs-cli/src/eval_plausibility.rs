//! `macs eval --tables plausibility`: the paper's Table 2, physical plausibility of the whole
//! cascade pooled over every training mass and action, with the fit's ablations (without
//! L_touch, without L_col; the networks draw the same samples for each, so those rows differ
//! only in the fit), and the VAE and VAE-GAN baselines in place of TrajDiff and HandDiff,
//! followed by the same ConNet and fit (`Pipeline::complete`) where `--weights` has them.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use macs::core::burn::tensor::Device;
use macs::core::metrics::{Plausibility, PlausibilityTally, counts_for_touch};
use macs::core::nets::MotionRequest;
use macs::fit::{FitConfig, FitWeights};
use macs::{Motion, SamplerChoice};
use rayon::prelude::*;
use serde::Serialize;

use crate::eval_cascade::{load_pipeline, request_grid};
use crate::eval_variety::{Generators, baseline_generators};

/// One row of Table 2.
#[derive(Debug, Clone, Serialize)]
pub struct PlausibilityRow {
    /// "Ours", "Ours w/o L_touch", "VAE", ...
    pub method: &'static str,
    /// Clips measured.
    pub clips: usize,
    /// m_col, m_dist, m_touch.
    pub plausibility: Plausibility,
}

/// The paper's Table 2: (method, m_col %, m_dist mm, m_touch %).
const PAPER_TABLE_2: [(&str, f64, f64, f64); 5] = [
    ("Ours", 97.84, 0.041, 1.97),
    ("Ours w/o L_touch", 100.0, 0.0, 63.3),
    ("Ours w/o L_col", 38.41, 0.296, 1.88),
    ("VAE", 97.2, 0.055, 2.80),
    ("VAE-GAN", 96.03, 0.058, 2.03),
];

/// The fits of Table 2: ours (the paper's), then pushed out of the object to within 0.05 mm
/// (`FitConfig::pushed_out`), then ours with one term switched off.
fn fits() -> [(&'static str, FitConfig); 4] {
    let full = FitConfig::default();
    let without = |weights: FitWeights| FitConfig { weights, ..full };
    [
        ("Ours", full),
        ("Ours, pushed out", FitConfig::pushed_out()),
        (
            "Ours w/o L_touch",
            without(FitWeights {
                touch: 0.0,
                ..full.weights
            }),
        ),
        (
            "Ours w/o L_col",
            without(FitWeights {
                collision: 0.0,
                ..full.weights
            }),
        ),
    ]
}

/// Table 2 for the pipeline of `weights` (missing networks are the shipped ones): `samples`
/// seeds from `seed` for every mass of `masses` and every action.
pub fn evaluate(
    masses: &[f64],
    weights: &Path,
    (samples, seed, sampler): (usize, u64, SamplerChoice),
) -> anyhow::Result<Vec<PlausibilityRow>> {
    let (pipeline, _) = load_pipeline(weights)?;
    let requests = request_grid(masses, (samples, seed, sampler));
    let mut rows = Vec::new();
    for (method, fit) in fits() {
        let pipeline = pipeline.clone().with_fit(fit);
        let motions = pipeline
            .synthesize_all(&requests)
            .into_iter()
            .collect::<Result<Vec<Motion>, _>>()
            .with_context(|| format!("synthesizing for {method}"))?;
        rows.push(row(method, &motions)?);
    }
    let device = Device::flex();
    let conditions: Vec<MotionRequest> = requests
        .iter()
        .map(|r| MotionRequest {
            mass_kg: r.mass_kg,
            action: Some(r.action),
        })
        .collect();
    for (method, kind) in [("VAE", "vae"), ("VAE-GAN", "vaegan")] {
        // Table 2 measures fitted hands: a baseline needs its hand half here.
        let Some(generators) =
            baseline_generators(weights, kind, &device)?.filter(Generators::has_hands)
        else {
            continue;
        };
        let generated = generators.generate(&conditions, pipeline.frames(), seed, &device)?;
        let Some(keypoints) = generated.keypoints else {
            continue;
        };
        let motions = requests
            .par_iter()
            .zip(generated.tracks.into_par_iter())
            .zip(keypoints.into_par_iter())
            .map(|((request, track), keypoints)| pipeline.complete(request, track, keypoints))
            .collect::<Result<Vec<Motion>, _>>()
            .with_context(|| format!("fitting the {method} motions"))?;
        rows.push(row(method, &motions)?);
    }
    Ok(rows)
}

fn row(method: &'static str, motions: &[Motion]) -> anyhow::Result<PlausibilityRow> {
    let mut tally = PlausibilityTally::new();
    for motion in motions {
        tally.add_clip(
            &motion.measured_contacts()?,
            counts_for_touch(motion.request.action),
        );
    }
    Ok(PlausibilityRow {
        method,
        clips: motions.len(),
        plausibility: tally.report()?,
    })
}

/// Table 2 in Markdown, the paper's numbers beside ours.
pub fn markdown(rows: &[PlausibilityRow]) -> String {
    let mut text = String::from("\n## Table 2: physical plausibility and the fit's ablations\n\n");
    text.push_str(
        "Whole cascade, pooled over every training mass and action; m_touch leaves out throws. \
         The paper's value follows each of ours in brackets. Our m_dist is the mean of each \
         frame's deepest penetration (see `macs_core::metrics::plausibility`). The second \
         row pushes each hand out of the object to within 0.05 mm after the paper's fit \
         (`FitConfig::pushed_out`, off by default because it makes the fit 7 to 10 times \
         slower).\n\n\
         | method | clips | m_col % ↑ | m_dist mm ↓ | m_touch % ↓ |\n|---|---|---|---|---|\n",
    );
    for row in rows {
        let paper = PAPER_TABLE_2.iter().find(|p| p.0 == row.method);
        let paper_value = |value: fn(&(&str, f64, f64, f64)) -> f64| {
            paper.map_or_else(|| "–".to_owned(), |p| value(p).to_string())
        };
        let p = row.plausibility;
        let touch = p
            .m_touch_percent
            .map_or_else(|| "–".to_owned(), |t| format!("{t:.2}"));
        let _ = writeln!(
            text,
            "| {} | {} | {:.2} [{}] | {:.3} [{}] | {touch} [{}] |",
            row.method,
            row.clips,
            p.m_col_percent,
            paper_value(|p| p.1),
            p.m_dist_mm,
            paper_value(|p| p.2),
            paper_value(|p| p.3),
        );
    }
    text
}
