//! `macs eval --tables traj`: TrajDiff per training mass against the held-out clips: peak
//! object speed and acceleration, and acc. dist (the Wasserstein-1 distance between the
//! acceleration distributions of generated and ground-truth trajectories) with and without mass
//! conditioning, the paper's Table 4.

use std::fmt::Write as _;

use anyhow::Context;
use macs::core::burn::tensor::Device;
use macs::core::data::Clip;
use macs::core::diffusion::Sampler;
use macs::core::glam::DVec3;
use macs::core::metrics::{ObjectMotion, object_centres, track_accelerations, wasserstein_1};
use macs::core::rotation::RigidTransform;
use serde::{Deserialize, Serialize};

use crate::eval_motions::OurMotions;

/// One training mass of the trajectory table.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrajRow {
    pub mass_kg: f64,
    pub samples: usize,
    pub truth_clips: usize,
    pub truth_peak_speed_m_s: f64,
    pub generated_peak_speed_m_s: f64,
    pub truth_peak_acceleration_m_s2: f64,
    pub generated_peak_acceleration_m_s2: f64,
    /// W1 between the pooled object-acceleration magnitudes, m/s².
    pub acc_dist_m_s2: f64,
    /// The same for the model trained without mass conditioning (`None` only in reports from
    /// before that model shipped).
    pub acc_dist_no_mass_m_s2: Option<f64>,
    /// The same for the training clips of this mass: where a model that reproduced its
    /// training data exactly would land, the floor of the acc. dist column (`None` in reports
    /// from before it was measured).
    pub acc_dist_training_m_s2: Option<f64>,
    /// The same for all the training clips, whatever their mass: where a perfect model
    /// without mass conditioning would land.
    pub acc_dist_training_any_mass_m_s2: Option<f64>,
}

/// The object-acceleration magnitudes of one training clip, and its mass: all Table 4 needs
/// of it, computed once as the clip is read.
pub struct TrainingTrack {
    pub mass_kg: f64,
    pub accelerations_m_s2: Vec<f64>,
}

impl TrainingTrack {
    pub fn of(clip: Clip) -> anyhow::Result<Self> {
        Ok(Self {
            mass_kg: clip.mass_kg(),
            accelerations_m_s2: accelerations(&object_centres(&clip), clip.fps())?,
        })
    }
}

/// The pooled object-acceleration magnitudes of one mass, for the histograms.
pub struct AccelerationPools {
    pub mass_kg: f64,
    pub truth_m_s2: Vec<f64>,
    pub ours_m_s2: Vec<f64>,
}

/// The trajectory table of the trajectories of `ours`, of the mass-free TrajDiff its pipeline
/// holds (drawn with `seed` for the same conditions), and of the `training` clips.
pub fn evaluate(
    (truth, training): (&[Clip], &[TrainingTrack]),
    masses: &[f64],
    ours: &OurMotions,
    (seed, sampler): (u64, Sampler),
) -> anyhow::Result<(Vec<TrajRow>, Vec<AccelerationPools>)> {
    let device = Device::flex();
    let frames = truth.first().map_or(120, Clip::frames);
    let fps = truth.first().map_or(macs::FPS, Clip::fps);
    let requests = ours.conditions();
    let centres = |poses: &[RigidTransform]| -> Vec<DVec3> {
        poses.iter().map(|pose| pose.translation).collect()
    };
    let generated: Vec<Vec<DVec3>> = ours.tracks().into_iter().map(centres).collect();
    let generated_no_mass: Vec<Vec<DVec3>> = {
        let model = (ours.pipeline.trajectory_generator().mass_free())
            .context("the pipeline has no mass-free TrajDiff")?;
        let sample = model.sample(&requests, frames, seed, &sampler, &device)?;
        model.poses(sample)?.iter().map(|t| centres(t)).collect()
    };

    let training_of = |wanted: &dyn Fn(f64) -> bool| -> Vec<f64> {
        (training.iter())
            .filter(|track| wanted(track.mass_kg))
            .flat_map(|track| track.accelerations_m_s2.iter().copied())
            .collect()
    };
    let training_any_mass = training_of(&|_| true);
    let (mut rows, mut pools) = (Vec::new(), Vec::new());
    for &mass in masses {
        let of_mass = |tracks: &[Vec<DVec3>]| -> Vec<Vec<DVec3>> {
            requests
                .iter()
                .zip(tracks)
                .filter(|(r, _)| r.mass_kg == mass)
                .map(|(_, track)| track.clone())
                .collect()
        };
        let truth_tracks: Vec<Vec<DVec3>> = truth
            .iter()
            .filter(|c| c.mass_kg() == mass)
            .map(object_centres)
            .collect();
        let ours = of_mass(&generated);
        let (truth_motion, truth_acc) = summarise(&truth_tracks, fps)?;
        let (our_motion, our_acc) = summarise(&ours, fps)?;
        let acc_dist_no_mass =
            wasserstein_1(&summarise(&of_mass(&generated_no_mass), fps)?.1, &truth_acc)?;
        let training_acc = training_of(&|m| m == mass);
        rows.push(TrajRow {
            mass_kg: mass,
            samples: ours.len(),
            truth_clips: truth_tracks.len(),
            truth_peak_speed_m_s: truth_motion.peak_speed_m_s,
            generated_peak_speed_m_s: our_motion.peak_speed_m_s,
            truth_peak_acceleration_m_s2: truth_motion.peak_held_acceleration_m_s2,
            generated_peak_acceleration_m_s2: our_motion.peak_held_acceleration_m_s2,
            acc_dist_m_s2: wasserstein_1(&our_acc, &truth_acc)?,
            acc_dist_no_mass_m_s2: Some(acc_dist_no_mass),
            acc_dist_training_m_s2: distance_if_any(&training_acc, &truth_acc)?,
            acc_dist_training_any_mass_m_s2: distance_if_any(&training_any_mass, &truth_acc)?,
        });
        pools.push(AccelerationPools {
            mass_kg: mass,
            truth_m_s2: truth_acc,
            ours_m_s2: our_acc,
        });
    }
    Ok((rows, pools))
}

/// Mean per-track peak speed and peak acceleration (see [`mean_peaks`]), and the pooled
/// acceleration magnitudes.
fn summarise(tracks: &[Vec<DVec3>], fps: f64) -> anyhow::Result<(ObjectMotion, Vec<f64>)> {
    let mut pooled = Vec::new();
    for track in tracks {
        pooled.extend(accelerations(track, fps)?);
    }
    Ok((mean_peaks(tracks, fps)?, pooled))
}

/// Mean per-track peak speed and peak acceleration, over all frames: a generated trajectory
/// has no flight flags, so ground truth is measured the same way.
pub fn mean_peaks(tracks: &[Vec<DVec3>], fps: f64) -> anyhow::Result<ObjectMotion> {
    let (mut speed, mut peak) = (0.0, 0.0);
    for track in tracks {
        let motion = ObjectMotion::of_track(track, &vec![false; track.len()], fps)?;
        speed += motion.peak_speed_m_s;
        peak += motion.peak_held_acceleration_m_s2;
    }
    let n = tracks.len().max(1) as f64;
    Ok(ObjectMotion {
        peak_speed_m_s: speed / n,
        peak_held_acceleration_m_s2: peak / n,
    })
}

/// The acceleration magnitudes of one object track (m/s²).
fn accelerations(track: &[DVec3], fps: f64) -> anyhow::Result<Vec<f64>> {
    let flat: Vec<f32> = track
        .iter()
        .flat_map(|c| [c.x as f32, c.y as f32, c.z as f32])
        .collect();
    let view = ndarray::ArrayView2::from_shape((track.len(), 3), &flat)?;
    Ok(track_accelerations(view, fps)?)
}

/// W1 from `pool` to `truth`, or `None` for an empty pool (a held-out mass with no training
/// clips).
fn distance_if_any(pool: &[f64], truth: &[f64]) -> anyhow::Result<Option<f64>> {
    Ok(if pool.is_empty() {
        None
    } else {
        Some(wasserstein_1(pool, truth)?)
    })
}

/// The trajectory table in Markdown.
pub fn markdown(rows: &[TrajRow]) -> String {
    let mut text = String::from(
        "\n## Table 4: object trajectories (TrajDiff) per training mass, with and without mass\n\n",
    );
    text.push_str(
        "acc. dist is the W1 distance of the pooled object-acceleration magnitudes (m/s²) to the \
         held-out clips'; the paper's values, from its own capture, in brackets. The last two \
         columns measure our training clips the same way: those of the row's mass are where a \
         model that reproduced its training data exactly would land, and all of them, whatever \
         their mass, where a perfect model without mass would.\n\n\
         | mass (kg) | peak speed GT (m/s) | peak speed ours | peak acc. GT (m/s²) | peak acc. ours \
         | acc. dist ours | acc. dist w/o mass | training clips, this mass | training clips, any \
         mass |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let or_dash = |value: Option<f64>| value.map_or_else(|| "–".to_owned(), |d| format!("{d:.3}"));
    for row in rows {
        let paper = PAPER_TABLE_4.iter().find(|p| p.0 == row.mass_kg);
        let bracket = |value: Option<f64>| value.map_or(String::new(), |v| format!(" [{v}]"));
        let no_mass = or_dash(row.acc_dist_no_mass_m_s2);
        let _ = writeln!(
            text,
            "| {} | {:.3} | {:.3} | {:.2} | {:.2} | {:.3}{} | {no_mass}{} | {} | {} |",
            row.mass_kg,
            row.truth_peak_speed_m_s,
            row.generated_peak_speed_m_s,
            row.truth_peak_acceleration_m_s2,
            row.generated_peak_acceleration_m_s2,
            row.acc_dist_m_s2,
            bracket(paper.map(|p| p.1)),
            bracket(paper.map(|p| p.2)),
            or_dash(row.acc_dist_training_m_s2),
            or_dash(row.acc_dist_training_any_mass_m_s2),
        );
    }
    text
}

/// The paper's Table 4: (mass, ours, without conditioning).
const PAPER_TABLE_4: [(f64, f64, f64); 5] = [
    (0.175, 0.006, 0.089),
    (2.0, 0.010, 0.070),
    (3.6, 0.012, 0.081),
    (3.9, 0.011, 0.061),
    (4.9, 0.011, 0.074),
];
