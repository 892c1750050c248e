//! `macs eval --tables plausibility`: the paper's Table 2, physical plausibility of the whole
//! cascade pooled over every training mass and action, with the fit's ablations (without
//! L_touch, without L_col; the networks draw the same samples for each, so those rows differ
//! only in the fit), and the VAE and VAE-GAN baselines in place of TrajDiff and HandDiff,
//! followed by the same ConNet and fit (`Pipeline::complete`) where `--weights` has them.

use std::borrow::Cow;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use macs::Motion;
use macs::core::burn::tensor::Device;
use macs::core::metrics::{FrameContact, Plausibility, PlausibilityTally, counts_for_touch};
use macs::core::nets::BaselineKind;
use macs::fit::{FitConfig, FitWeights};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::eval_motions::OurMotions;
use crate::eval_variety::{Generators, baseline_generators};

/// One row of Table 2.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlausibilityRow {
    /// "Ours", "Ours w/o L_touch", "VAE", ...
    pub method: Cow<'static, str>,
    /// Clips measured.
    pub clips: usize,
    /// m_col, m_dist, m_touch.
    pub plausibility: Plausibility,
}

/// The paper's Table 2: (method, m_col %, m_dist mm, m_touch %).
pub const PAPER_TABLE_2: [(&str, f64, f64, f64); 5] = [
    ("Ours", 97.84, 0.041, 1.97),
    ("Ours w/o L_touch", 100.0, 0.0, 63.3),
    ("Ours w/o L_col", 38.41, 0.296, 1.88),
    ("VAE", 97.2, 0.055, 2.80),
    ("VAE-GAN", 96.03, 0.058, 2.03),
];

/// The fits of Table 2: the pipeline's own (`ours`), the paper's weights as they are (which
/// leave the hands millimetres inside the object, `FitConfig::non_penetrating` says why), then
/// ours with one term switched off.
fn fits(ours: FitConfig) -> [(&'static str, FitConfig); 4] {
    let without = |weights: FitWeights| FitConfig { weights, ..ours };
    [
        ("Ours", ours),
        ("Ours, the paper's fit weights", FitConfig::default()),
        (
            "Ours w/o L_touch",
            without(FitWeights {
                touch: 0.0,
                ..ours.weights
            }),
        ),
        (
            "Ours w/o L_col",
            without(FitWeights {
                collision: 0.0,
                ..ours.weights
            }),
        ),
    ]
}

/// Table 2 for `ours` and each fit ablation of it, then the baselines of `weights` (drawn with
/// `seed`) for the same masses and actions.
pub fn evaluate(
    ours: &OurMotions,
    weights: &Path,
    seed: u64,
) -> anyhow::Result<Vec<PlausibilityRow>> {
    let pipeline = &ours.pipeline;
    let mut rows = Vec::new();
    for (method, fit) in fits(*pipeline.fit_config()) {
        let measured = if fit == *pipeline.fit_config() {
            ours.motions.par_iter().map(measure).collect()
        } else {
            // The same network samples, fitted again; each refit motion is measured and
            // dropped at once, as 500 of them with their meshes take gigabytes.
            let refit = pipeline.clone().with_fit(fit)?;
            ours.motions
                .par_iter()
                .map(|m| {
                    measure(&refit.complete(
                        &m.request,
                        m.object_poses.clone(),
                        m.keypoints.clone(),
                    )?)
                })
                .collect::<anyhow::Result<Vec<_>>>()
                .with_context(|| format!("fitting for {method}"))
        };
        rows.push(row(method, measured?)?);
    }
    let device = Device::flex();
    let conditions = ours.conditions();
    for (method, kind) in [
        ("VAE", BaselineKind::Vae),
        ("VAE-GAN", BaselineKind::VaeGan),
    ] {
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
        let measured = ours
            .motions
            .par_iter()
            .zip(generated.tracks.into_par_iter())
            .zip(keypoints.into_par_iter())
            .map(|((ours, track), keypoints)| {
                measure(&pipeline.complete(&ours.request, track, keypoints)?)
            })
            .collect::<anyhow::Result<Vec<_>>>()
            .with_context(|| format!("fitting the {method} motions"))?;
        rows.push(row(method, measured)?);
    }
    Ok(rows)
}

/// What Table 2 needs of one motion: its frames' contact measures, and whether its action
/// counts for m_touch.
fn measure(motion: &Motion) -> anyhow::Result<(Vec<FrameContact>, bool)> {
    Ok((
        motion.measured_contacts()?,
        counts_for_touch(motion.request.action),
    ))
}

fn row(
    method: &'static str,
    measured: Vec<(Vec<FrameContact>, bool)>,
) -> anyhow::Result<PlausibilityRow> {
    let mut tally = PlausibilityTally::new();
    for (frames, counts) in &measured {
        tally.add_clip(frames, *counts);
    }
    Ok(PlausibilityRow {
        method: method.into(),
        clips: measured.len(),
        plausibility: tally.report()?,
    })
}

/// Table 2 in Markdown, the paper's numbers beside ours.
pub fn markdown(rows: &[PlausibilityRow]) -> String {
    let mut text = String::from("\n## Table 2: physical plausibility and the fit's ablations\n\n");
    let _ = write!(
        text,
        "Whole cascade, pooled over every training mass and action; m_touch leaves out throws. \
         The paper's value follows each of ours in brackets. Our m_dist is the mean of each \
         frame's deepest penetration (see `macs_core::metrics::plausibility`). Ours is the \
         pipeline's fit, whose L_col is stiffer than the paper's and aims 2 mm outside the \
         surface, and which solves any hand still deeper than 0.05 mm again with L_col \
         stiffer still (`FitConfig::non_penetrating`); the second row fits the same keypoints \
         with the paper's weights as they are, and the ablations switch one term of ours off \
         (without L_col there is nothing left to stiffen).\n\n\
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
