//! [`Sampler`]: the choice between the two reverse processes, so a model's inference settings
//! can name one and serialise it.

use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};

use super::{
    DdimOptions, DdpmOptions, DiffusionError, NoisePredictor, NoiseSchedule, sample_ddim,
    sample_ddpm,
};

/// How to draw samples from a trained noise predictor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sampler {
    /// Ancestral sampling over all T steps (Eq. 5): the paper's, and the quality reference.
    Ddpm(DdpmOptions),
    /// Strided DDIM: a fraction of the network evaluations, for interactive use.
    Ddim(DdimOptions),
}

impl Default for Sampler {
    /// Full ancestral sampling with the posterior variance.
    fn default() -> Self {
        Sampler::Ddpm(DdpmOptions::default())
    }
}

impl Sampler {
    /// Draws `shape` samples with `predictor` (see [`sample_ddpm`] and [`sample_ddim`]).
    ///
    /// # Errors
    ///
    /// Whatever the chosen sampler reports.
    pub fn sample<const D: usize>(
        &self,
        schedule: &NoiseSchedule,
        predictor: &mut impl NoisePredictor<D>,
        shape: [usize; D],
        device: &Device,
        seed: u64,
    ) -> Result<Tensor<D>, DiffusionError> {
        match self {
            Sampler::Ddpm(options) => {
                sample_ddpm(schedule, predictor, shape, device, seed, options)
            }
            Sampler::Ddim(options) => {
                sample_ddim(schedule, predictor, shape, device, seed, options)
            }
        }
    }

    /// Network evaluations per sample for a `steps`-step schedule.
    pub fn evaluations(&self, steps: usize) -> usize {
        match self {
            Sampler::Ddpm(_) => steps,
            Sampler::Ddim(options) => options.sampling_steps.min(steps),
        }
    }
}
