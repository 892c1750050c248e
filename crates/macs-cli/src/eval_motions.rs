//! The cascade's own motions, synthesized once per `macs eval` run and measured by every table
//! that looks at our model (Tables 1 to 4 and the cascade table). At the paper's 500 samples
//! the DDPM sampling is most of an evaluation's time; each table drawing its own would
//! multiply it, and would measure a different draw in each table.

use std::path::Path;

use anyhow::Context;
use macs::core::action::Action;
use macs::core::burn::tensor::Device;
use macs::core::diffusion::GuidanceScale;
use macs::core::nets::{ContactPredictor, HandGenerator, MotionRequest, RatioNet, TrajGenerator};
use macs::core::rotation::RigidTransform;
use macs::{Motion, Pipeline, Request, SamplerChoice};
use rayon::prelude::*;

use crate::network_files::read_network;

/// The pipeline of `--weights` and what it synthesized for every mass, action and seed.
pub struct OurMotions {
    pub pipeline: Pipeline,
    /// Which network came from where.
    pub sources: Vec<String>,
    /// Mass-major, then action, then seed: the order of [`request_grid`].
    pub motions: Vec<Motion>,
}

impl OurMotions {
    /// Synthesizes `samples` motions (seeds from `seed`) for every mass of `masses` and every
    /// action, on all cores, with a progress bar on stderr.
    pub fn synthesize(
        (weights, guidance): (&Path, Option<GuidanceScale>),
        masses: &[f64],
        settings: (usize, u64, SamplerChoice),
    ) -> anyhow::Result<OurMotions> {
        let (pipeline, sources) = load_pipeline(weights, guidance)?;
        let requests = request_grid(masses, settings);
        let bar = crate::progress::bar(requests.len(), "motions")?;
        let motions = requests
            .par_iter()
            .map(|request| {
                let motion = pipeline.synthesize(request).with_context(|| {
                    format!(
                        "synthesizing a {} at {} kg (seed {})",
                        request.action, request.mass_kg, request.seed
                    )
                });
                bar.inc(1);
                motion
            })
            .collect::<anyhow::Result<Vec<Motion>>>()?;
        bar.finish_and_clear();
        Ok(OurMotions {
            pipeline,
            sources,
            motions,
        })
    }

    /// The motions at one mass.
    pub fn of_mass(&self, mass_kg: f64) -> impl Iterator<Item = &Motion> {
        self.motions
            .iter()
            .filter(move |m| m.request.mass_kg == mass_kg)
    }

    /// Each motion's mass and action, as the networks were conditioned.
    pub fn conditions(&self) -> Vec<MotionRequest> {
        self.motions.iter().map(|m| m.request.condition()).collect()
    }

    /// Each motion's object poses, for networks that sample along the same trajectories.
    pub fn tracks(&self) -> Vec<&[RigidTransform]> {
        self.motions
            .iter()
            .map(|m| m.object_poses.as_slice())
            .collect()
    }
}

/// `samples` requests (seeds from `seed`, wrapping past `u64::MAX` as `macs generate`'s do)
/// for every mass of `masses` and every action.
pub fn request_grid(
    masses: &[f64],
    (samples, seed, sampler): (usize, u64, SamplerChoice),
) -> Vec<Request> {
    masses
        .iter()
        .flat_map(|&mass| {
            Action::ALL.into_iter().flat_map(move |action| {
                (0..samples as u64).map(move |k| Request {
                    seed: seed.wrapping_add(k),
                    sampler,
                    ..Request::new(mass, action)
                })
            })
        })
        .collect()
}

/// `samples` conditions at `mass_kg` for every action, action by action: a batch for the
/// networks alone, whose noise the batch draws from one seed.
pub fn conditions_per_action(mass_kg: f64, samples: usize) -> Vec<MotionRequest> {
    Action::ALL
        .into_iter()
        .flat_map(|action| {
            let request = MotionRequest {
                mass_kg,
                action: Some(action),
            };
            std::iter::repeat_n(request, samples)
        })
        .collect()
}

/// The pipeline with each network from `dir/<name>/` where it has `weights.bpk`, else the
/// shipped one, TrajDiff guided by `traj_no_mass` at `guidance` (the shipped setting when
/// `None`); also says which came from where.
pub fn load_pipeline(
    dir: &Path,
    guidance: Option<GuidanceScale>,
) -> anyhow::Result<(Pipeline, Vec<String>)> {
    let device = Device::flex();
    let mut sources = Vec::new();
    let mut files = |name: &str| -> anyhow::Result<Option<(Vec<u8>, Vec<u8>)>> {
        let files = read_network(dir, name)?;
        sources.push(match files {
            Some(_) => format!("{name}: {}", dir.join(name).display()),
            None => format!("{name}: shipped"),
        });
        Ok(files)
    };
    let scale = match guidance {
        Some(scale) => scale,
        None => GuidanceScale::new(macs::weights::DEFAULT_MASS_GUIDANCE)?,
    };
    let free = mass_free_generator(&files("traj_no_mass")?, &device)?;
    let trajectories = match files("traj")? {
        Some((config, weights)) => TrajGenerator::load(&config, &weights, &device)?,
        None => macs::weights::trajectory_generator(&device)?,
    }
    .with_mass_guidance(free, scale)?;
    let hands = match files("hand")? {
        Some((config, weights)) => HandGenerator::load(&config, &weights, &device)?,
        None => macs::weights::hand_generator(&device)?,
    };
    let contacts = match files("contact")? {
        Some((config, weights)) => ContactPredictor::load(&config, &weights, &device)?,
        None => macs::weights::contact_predictor(&device)?,
    };
    let timing: RatioNet = macs::weights::ratio_net(&device)?;
    let pipeline = Pipeline::new(trajectories, hands, contacts, timing, device)?;
    sources.push(format!("mass guidance {}", scale.weight()));
    Ok((pipeline, sources))
}

/// TrajDiff trained without mass from `files` (a folder's `traj_no_mass`), else the shipped one.
fn mass_free_generator(
    files: &Option<(Vec<u8>, Vec<u8>)>,
    device: &Device,
) -> anyhow::Result<TrajGenerator> {
    Ok(match files {
        Some((config, weights)) => TrajGenerator::load(config, weights, device)
            .context("loading traj_no_mass (the mass-free TrajDiff)")?,
        None => macs::weights::mass_free_trajectory_generator(device)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_wrap_past_the_largest_instead_of_overflowing() {
        let grid = request_grid(&[1.0], (2, u64::MAX, SamplerChoice::Fast));
        let seeds: Vec<u64> = grid.iter().take(2).map(|r| r.seed).collect();
        assert_eq!(seeds, [u64::MAX, 0]);
        assert_eq!(grid.len(), 2 * Action::ALL.len());
    }
}
