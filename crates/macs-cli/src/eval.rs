//! `macs eval`: measure trained networks against the held-out split of a captured dataset.
//!
//! This first version covers what the models issue needs: per training mass, TrajDiff's
//! object speed and acceleration against ground truth, and the Wasserstein-1 distance between
//! the acceleration distributions of generated and ground-truth trajectories, with and
//! without mass conditioning (the paper's Table 4).

use std::fmt::Write as _;

use anyhow::{Context, bail};
use macs::core::action::Action;
use macs::core::burn::tensor::Device;
use macs::core::data::{Clip, Split};
use macs::core::diffusion::{DdimOptions, Sampler};
use macs::core::export::write_atomic;
use macs::core::glam::DVec3;
use macs::core::metrics::{
    ObjectMotion, group_by_mass, object_centres, track_accelerations, wasserstein_1,
};
use macs::core::nets::{MotionRequest, TrajGenerator};
use serde::Serialize;

use macs::SamplerChoice;

use crate::args::{EvalArgs, SamplerArg};
use crate::clips::load_clips;
use crate::eval_cascade::{self, CascadeRow};
use crate::eval_variety::{self, VarietyReport, VarietySettings};
use crate::network_files::read_network;

/// One training mass of the trajectory table.
#[derive(Debug, Clone, Serialize)]
struct TrajRow {
    mass_kg: f64,
    samples: usize,
    truth_clips: usize,
    truth_peak_speed_m_s: f64,
    generated_peak_speed_m_s: f64,
    truth_peak_acceleration_m_s2: f64,
    generated_peak_acceleration_m_s2: f64,
    /// W1 between the pooled object-acceleration magnitudes, m/s².
    acc_dist_m_s2: f64,
    /// The same for the model trained without mass conditioning, when it was given.
    acc_dist_no_mass_m_s2: Option<f64>,
}

#[derive(Debug, Serialize)]
struct Report {
    data: String,
    weights: String,
    seed: u64,
    sampler: Sampler,
    samples_per_condition: usize,
    trajectories: Vec<TrajRow>,
    cascade: Option<Vec<CascadeRow>>,
    cascade_networks: Vec<String>,
    variety: Option<VarietyReport>,
}

pub fn run(args: &EvalArgs) -> anyhow::Result<()> {
    let device = Device::flex();
    let truth = load_clips(&args.data, |split| split != Split::Train, "held-out")?;
    let sampler = match args.sampler {
        SamplerArg::Ddpm => Sampler::default(),
        SamplerArg::Fast => Sampler::Ddim(DdimOptions::default()),
    };
    let load = |name: &str| -> anyhow::Result<Option<TrajGenerator>> {
        let Some((config, weights)) = read_network(&args.weights, name)? else {
            return Ok(None);
        };
        let generator = TrajGenerator::load(&config, &weights, &device)
            .with_context(|| format!("loading {}", args.weights.join(name).display()))?;
        Ok(Some(generator))
    };
    let Some(traj) = load("traj")? else {
        bail!("{} has no traj/weights.bpk", args.weights.display());
    };
    let no_mass = load("traj_no_mass")?;
    let frames = truth.first().map_or(120, Clip::frames);
    let fps = truth.first().map_or(30.0, Clip::fps);
    let masses: Vec<f64> = group_by_mass(&truth, Clip::mass_kg)
        .into_iter()
        .map(|(mass, _)| mass)
        .collect();
    let requests = condition_grid(&masses, args.samples);
    let generate = |model: &TrajGenerator| -> anyhow::Result<Vec<Vec<DVec3>>> {
        let sample = model.sample(&requests, frames, args.seed, &sampler, &device)?;
        let poses = model.poses(sample)?;
        Ok(poses
            .iter()
            .map(|track| track.iter().map(|pose| pose.translation).collect())
            .collect())
    };
    let generated = generate(&traj)?;
    let generated_no_mass = no_mass.as_ref().map(generate).transpose()?;

    let mut rows = Vec::new();
    for &mass in &masses {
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
        let acc_dist_no_mass = match &generated_no_mass {
            Some(tracks) => Some(wasserstein_1(
                &summarise(&of_mass(tracks), fps)?.1,
                &truth_acc,
            )?),
            None => None,
        };
        rows.push(TrajRow {
            mass_kg: mass,
            samples: ours.len(),
            truth_clips: truth_tracks.len(),
            truth_peak_speed_m_s: truth_motion.peak_speed_m_s,
            generated_peak_speed_m_s: our_motion.peak_speed_m_s,
            truth_peak_acceleration_m_s2: truth_motion.peak_held_acceleration_m_s2,
            generated_peak_acceleration_m_s2: our_motion.peak_held_acceleration_m_s2,
            acc_dist_m_s2: wasserstein_1(&our_acc, &truth_acc)?,
            acc_dist_no_mass_m_s2: acc_dist_no_mass,
        });
    }
    let (cascade, cascade_networks) = if args.cascade {
        let choice = match args.sampler {
            SamplerArg::Ddpm => SamplerChoice::Ddpm,
            SamplerArg::Fast => SamplerChoice::Fast,
        };
        let settings = (args.samples, args.seed, choice);
        let (rows, sources) = eval_cascade::evaluate(&truth, &masses, &args.weights, settings)?;
        (Some(rows), sources)
    } else {
        (None, Vec::new())
    };
    let variety = if args.variety {
        let settings = VarietySettings {
            weights: &args.weights,
            samples: args.samples,
            seed: args.seed,
            sampler,
            options: Default::default(),
        };
        Some(eval_variety::evaluate(&truth, &masses, &settings)?)
    } else {
        None
    };
    let report = Report {
        data: args.data.display().to_string(),
        weights: args.weights.display().to_string(),
        seed: args.seed,
        sampler,
        samples_per_condition: args.samples,
        trajectories: rows,
        cascade,
        cascade_networks,
        variety,
    };
    let mut markdown = markdown(&report);
    if let Some(rows) = &report.cascade {
        markdown.push_str(&eval_cascade::markdown(rows, &report.cascade_networks));
    }
    if let Some(variety) = &report.variety {
        markdown.push_str(&eval_variety::markdown(variety));
    }
    print!("{markdown}");
    if let Some(path) = &args.out {
        write_atomic(path, markdown.as_bytes(), true)?;
    }
    if let Some(path) = &args.json {
        write_atomic(path, &serde_json::to_vec_pretty(&report)?, true)?;
    }
    Ok(())
}

/// `samples` requests for every mass of `masses` and every action, mass-major.
pub fn condition_grid(masses: &[f64], samples: usize) -> Vec<MotionRequest> {
    masses
        .iter()
        .flat_map(|&mass_kg| {
            Action::ALL.into_iter().flat_map(move |action| {
                let request = MotionRequest {
                    mass_kg,
                    action: Some(action),
                };
                std::iter::repeat_n(request, samples)
            })
        })
        .collect()
}

/// Mean per-track peak speed and peak acceleration (over all frames: a generated trajectory
/// has no flight flags, so ground truth is measured the same way), and the pooled
/// acceleration magnitudes.
fn summarise(tracks: &[Vec<DVec3>], fps: f64) -> anyhow::Result<(ObjectMotion, Vec<f64>)> {
    let (mut speed, mut peak, mut pooled) = (0.0, 0.0, Vec::new());
    for track in tracks {
        let motion = ObjectMotion::of_track(track, &vec![false; track.len()], fps)?;
        speed += motion.peak_speed_m_s;
        peak += motion.peak_held_acceleration_m_s2;
        let flat: Vec<f32> = track
            .iter()
            .flat_map(|c| [c.x as f32, c.y as f32, c.z as f32])
            .collect();
        let view = ndarray::ArrayView2::from_shape((track.len(), 3), &flat)?;
        pooled.extend(track_accelerations(view, fps)?);
    }
    let n = tracks.len().max(1) as f64;
    let motion = ObjectMotion {
        peak_speed_m_s: speed / n,
        peak_held_acceleration_m_s2: peak / n,
    };
    Ok((motion, pooled))
}

fn markdown(report: &Report) -> String {
    let mut text = String::from("## Object trajectories (TrajDiff) per training mass\n\n");
    let _ = writeln!(
        text,
        "Held-out ground truth from `{}`; {} samples per mass and action, seed {}, {:?}.\n",
        report.data, report.samples_per_condition, report.seed, report.sampler
    );
    text.push_str(
        "| mass (kg) | peak speed GT (m/s) | peak speed ours | peak acc. GT (m/s²) | peak acc. ours \
         | acc. dist ours | acc. dist w/o mass |\n|---|---|---|---|---|---|---|\n",
    );
    for row in &report.trajectories {
        let no_mass = row
            .acc_dist_no_mass_m_s2
            .map_or_else(|| "–".to_owned(), |d| format!("{d:.3}"));
        let _ = writeln!(
            text,
            "| {} | {:.3} | {:.3} | {:.2} | {:.2} | {:.3} | {no_mass} |",
            row.mass_kg,
            row.truth_peak_speed_m_s,
            row.generated_peak_speed_m_s,
            row.truth_peak_acceleration_m_s2,
            row.generated_peak_acceleration_m_s2,
            row.acc_dist_m_s2,
        );
    }
    text
}
