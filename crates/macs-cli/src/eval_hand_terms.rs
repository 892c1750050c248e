//! `macs eval --tables hands`: the paper's Table 3, HandDiff trained with and without its
//! temporal loss terms L_vel and L_acc.
//!
//! Every HandDiff variant in `--weights` (`hand`, or the shipped one; `hand_no_vel`,
//! `hand_no_acc` from `macs train hand --without vel|acc`) samples keypoints along the same
//! TrajDiff trajectories; acc. dist is the Wasserstein-1 distance between the pooled
//! keypoint-acceleration magnitudes (relative to the object centre, the frame HandDiff works
//! in) and those of the held-out clips.

use std::borrow::Cow;
use std::fmt::Write as _;
use std::path::Path;

use macs::core::burn::tensor::Device;
use macs::core::data::{Clip, TWO_HAND_KEYPOINTS};
use macs::core::diffusion::Sampler;
use macs::core::hand::KEYPOINT_COUNT;
use macs::core::metrics::{AccelerationPool, KeypointFrame};
use macs::core::nets::{FrameKeypoints, HandGenerator};
use macs::core::rotation::RigidTransform;
use ndarray::Array3;
use serde::{Deserialize, Serialize};

use crate::eval_motions::OurMotions;
use crate::network_files::read_network;

/// One HandDiff variant of Table 3.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct HandTermsRow {
    /// "Ours", "Ours w/o L_vel", "Ours w/o L_acc".
    pub variant: Cow<'static, str>,
    /// acc. dist per training mass, m/s², in the order of `masses`.
    pub per_mass_m_s2: Vec<f64>,
    /// acc. dist over every mass, m/s².
    pub pooled_m_s2: f64,
}

/// Table 3 with its masses.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct HandTerms {
    pub masses: Vec<f64>,
    pub rows: Vec<HandTermsRow>,
}

/// The paper's Table 3: ours, w/o L_vel, w/o L_acc.
pub const PAPER_TABLE_3: [(&str, f64); 3] = [
    ("Ours", 7.35),
    ("Ours w/o L_vel", 26.4),
    ("Ours w/o L_acc", 11.2),
];

/// Table 3: the keypoints of `ours`, and those of each ablation `weights` holds (only measured
/// when trained) sampled along the same trajectories for the same conditions.
pub fn evaluate(
    truth: &[Clip],
    masses: &[f64],
    ours: &OurMotions,
    weights: &Path,
    (seed, sampler): (u64, Sampler),
) -> anyhow::Result<HandTerms> {
    let device = Device::flex();
    let fps = truth.first().map_or(macs::FPS, Clip::fps);
    let conditions = ours.conditions();
    let tracks = ours.tracks();
    let truth_pool = |mass: Option<f64>| {
        let mut pool = AccelerationPool::new();
        for clip in truth
            .iter()
            .filter(|c| mass.is_none_or(|m| c.mass_kg() == m))
        {
            pool.add_clip(clip, KeypointFrame::ObjectRelative);
        }
        pool
    };
    // Ground truth's pools, once for every variant: per mass, then all masses.
    let truth_per_mass: Vec<AccelerationPool> =
        masses.iter().map(|&m| truth_pool(Some(m))).collect();
    let truth_all = truth_pool(None);
    let row = |variant: &'static str, keypoints: &[&[FrameKeypoints]]| {
        let pool_of = |mass: Option<f64>| -> anyhow::Result<AccelerationPool> {
            let mut pool = AccelerationPool::new();
            for ((request, track), points) in conditions.iter().zip(&tracks).zip(keypoints) {
                if mass.is_none_or(|m| request.mass_kg == m) {
                    pool.add_keypoint_tracks(object_relative(track, points).view(), fps)?;
                }
            }
            Ok(pool)
        };
        let per_mass_m_s2 = masses
            .iter()
            .zip(&truth_per_mass)
            .map(|(&m, truth)| Ok(pool_of(Some(m))?.hand_distance(truth)?))
            .collect::<anyhow::Result<Vec<f64>>>()?;
        anyhow::Ok(HandTermsRow {
            variant: variant.into(),
            per_mass_m_s2,
            pooled_m_s2: pool_of(None)?.hand_distance(&truth_all)?,
        })
    };
    let ours_keypoints: Vec<&[FrameKeypoints]> = ours
        .motions
        .iter()
        .map(|m| m.keypoints.as_slice())
        .collect();
    let mut rows = vec![row("Ours", &ours_keypoints)?];
    for (variant, folder) in [
        ("Ours w/o L_vel", "hand_no_vel"),
        ("Ours w/o L_acc", "hand_no_acc"),
    ] {
        let Some((config, bytes)) = read_network(weights, folder)? else {
            continue;
        };
        let hands = HandGenerator::load(&config, &bytes, &device)?;
        let keypoints = hands.sample(&tracks, &conditions, seed ^ 0x4a4d, &sampler, &device)?;
        let views: Vec<&[FrameKeypoints]> = keypoints.iter().map(Vec::as_slice).collect();
        rows.push(row(variant, &views)?);
    }
    Ok(HandTerms {
        masses: masses.to_vec(),
        rows,
    })
}

/// `[frame, 42, xyz]` keypoints relative to the object centre of each frame.
pub fn object_relative(track: &[RigidTransform], keypoints: &[FrameKeypoints]) -> Array3<f32> {
    Array3::from_shape_fn((track.len(), TWO_HAND_KEYPOINTS, 3), |(f, k, c)| {
        let (side, joint) = (k / KEYPOINT_COUNT, k % KEYPOINT_COUNT);
        (keypoints[f][side][joint] - track[f].translation)[c] as f32
    })
}

/// Table 3 in Markdown.
pub fn markdown(table: &HandTerms) -> String {
    let mut text = String::from("\n## Table 3: HandDiff's temporal loss terms\n\n");
    text.push_str(
        "acc. dist (m/s²) of the keypoints relative to the object against the held-out clips, \
         HandDiff along the same TrajDiff trajectories; the paper's pooled value in brackets \
         (its units differ).\n\n",
    );
    let masses: Vec<String> = table.masses.iter().map(|m| format!("{m} kg")).collect();
    let _ = writeln!(
        text,
        "| variant | {} | all ↓ |\n|---|{}---|",
        masses.join(" | "),
        "---|".repeat(masses.len())
    );
    for row in &table.rows {
        let cells: Vec<String> = row
            .per_mass_m_s2
            .iter()
            .map(|d| format!("{d:.3}"))
            .collect();
        let paper = PAPER_TABLE_3
            .iter()
            .find(|p| p.0 == row.variant)
            .map_or(String::new(), |p| format!(" [{}]", p.1));
        let _ = writeln!(
            text,
            "| {} | {} | {:.3}{paper} |",
            row.variant,
            cells.join(" | "),
            row.pooled_m_s2
        );
    }
    text
}
