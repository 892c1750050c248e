//! [`Sampler`]: the choice between the two reverse processes, so a model's inference settings
//! can name one and serialise it.

use std::fmt;

use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};

use super::{
    DdimOptions, DdpmOptions, DdpmVariance, DiffusionError, NoisePredictor, NoiseSchedule,
    sample_ddim, sample_ddpm,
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
}

/// How a report or a log names the sampler: the settings that change its samples, in the
/// paper's symbols rather than Rust's field names.
impl fmt::Display for Sampler {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let clip = match self {
            Sampler::Ddpm(options) => {
                let variance = match options.variance {
                    DdpmVariance::Beta => "β",
                    DdpmVariance::Posterior => "β̃",
                };
                write!(f, "DDPM over all T steps, σ² = {variance}")?;
                options.clip_x0
            }
            Sampler::Ddim(options) => {
                write!(
                    f,
                    "DDIM, {} steps, η = {}",
                    options.sampling_steps, options.eta
                )?;
                options.clip_x0
            }
        };
        match clip {
            Some(range) => write!(f, ", x̂₀ clipped to [{}, {}]", range.min(), range.max()),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::diffusion::ClipRange;

    #[test]
    fn display_names_the_settings_that_change_samples() {
        assert_eq!(
            Sampler::default().to_string(),
            "DDPM over all T steps, σ² = β̃"
        );
        let ddpm = Sampler::Ddpm(DdpmOptions {
            variance: DdpmVariance::Beta,
            clip_x0: Some(ClipRange::symmetric(2.5).unwrap()),
        });
        assert_eq!(
            ddpm.to_string(),
            "DDPM over all T steps, σ² = β, x̂₀ clipped to [-2.5, 2.5]"
        );
        let ddim = Sampler::Ddim(DdimOptions {
            eta: 0.5,
            ..DdimOptions::default()
        });
        assert_eq!(ddim.to_string(), "DDIM, 30 steps, η = 0.5");
    }
}
