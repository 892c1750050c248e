//! [`TrajGenerator`]: a trained TrajDiff with the config it was trained with, ready to sample
//! object trajectories for masses and actions.

use burn::tensor::{Device, Tensor};

use super::weights::{load_weights, parse_config};
use super::{NetError, TRAJ_CHANNELS, TrajDiff, TrajDiffConfig, traj_from_sample};
use crate::action::Action;
use crate::diffusion::{CONDITION_DIM, NoiseSchedule, Sampler, condition_tensor, condition_vector};
use crate::rotation::RigidTransform;

/// What to generate: the object's mass and, optionally, the action (`None` gives the
/// unconditioned-action embedding, a zero one-hot).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionRequest {
    /// Object mass in kilograms.
    pub mass_kg: f64,
    /// The action, or `None` for any.
    pub action: Option<Action>,
}

/// The `[requests, 7]` condition tensor of `requests` (log-mass and action one-hot each).
///
/// # Errors
///
/// [`NetError::Diffusion`] for a mass the condition cannot encode.
pub(crate) fn request_conditions(
    requests: &[MotionRequest],
    device: &Device,
) -> Result<Tensor<2>, NetError> {
    let rows = requests
        .iter()
        .map(|r| condition_vector(r.mass_kg, r.action))
        .collect::<Result<Vec<[f32; CONDITION_DIM]>, _>>()?;
    Ok(condition_tensor(&rows, device)) // [requests, 7]
}

/// A trained TrajDiff and its config (normalisation, diffusion length).
#[derive(Debug, Clone)]
pub struct TrajGenerator {
    config: TrajDiffConfig,
    model: TrajDiff,
    schedule: NoiseSchedule,
}

impl TrajGenerator {
    /// Pairs a model with the config it was built from.
    ///
    /// # Errors
    ///
    /// [`NetError::Diffusion`] for a config without diffusion steps.
    pub fn new(config: TrajDiffConfig, model: TrajDiff) -> Result<Self, NetError> {
        let schedule = config.schedule()?;
        Ok(Self {
            config,
            model,
            schedule,
        })
    }

    /// Loads a trained model from the `config.json` and `weights.bpk` bytes that
    /// `macs train traj` writes, onto `device`.
    ///
    /// # Errors
    ///
    /// [`NetError::Config`] for a malformed config, [`NetError::Weights`] for weights that do
    /// not fit it.
    pub fn load(config_json: &[u8], weights: &[u8], device: &Device) -> Result<Self, NetError> {
        let config: TrajDiffConfig = parse_config(config_json, "traj")?;
        let model = load_weights(config.init(device), weights, "traj")?;
        Self::new(config, model)
    }

    /// The config the model was trained with.
    pub fn config(&self) -> &TrajDiffConfig {
        &self.config
    }

    /// One normalised sample `[requests, 21, frames]` per request, drawn with `sampler` from
    /// `seed` (the same seed gives the same bits).
    ///
    /// # Errors
    ///
    /// [`NetError::EmptyBatch`] for no requests, [`NetError::Diffusion`] for a mass the
    /// condition cannot encode or a sampler setting that does not fit the schedule.
    pub fn sample(
        &self,
        requests: &[MotionRequest],
        frames: usize,
        seed: u64,
        sampler: &Sampler,
        device: &Device,
    ) -> Result<Tensor<3>, NetError> {
        if requests.is_empty() {
            return Err(NetError::EmptyBatch);
        }
        let condition = request_conditions(requests, device)?; // [batch, 7]
        let network = |x_t: Tensor<3>, t: &[usize]| {
            self.model.forward(x_t, t, condition.clone()) // [batch, 21, frames]
        };
        let mut predictor = self.config.prediction.predictor(&self.schedule, network);
        let shape = [requests.len(), TRAJ_CHANNELS, frames];
        Ok(sampler.sample(&self.schedule, &mut predictor, shape, device, seed)?)
    }

    /// The object poses per request and frame of a normalised `sample` (see
    /// [`traj_from_sample`]).
    ///
    /// # Errors
    ///
    /// As [`traj_from_sample`].
    pub fn poses(&self, sample: Tensor<3>) -> Result<Vec<Vec<RigidTransform>>, NetError> {
        traj_from_sample(sample, &self.config.stats)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::module::Module;

    use super::*;
    use crate::diffusion::DdimOptions;
    use crate::nets::TrajDataStats;

    #[test]
    fn a_loaded_generator_samples_what_the_original_samples() {
        let device = Device::flex();
        let config = TrajDiffConfig::new(TrajDataStats::IDENTITY)
            .with_base_channels(8)
            .with_diffusion_steps(12);
        let model = config.init(&device);
        let weights = model.clone().into_record().into_bytes().unwrap().to_vec();
        let json = serde_json::to_vec(&config).unwrap();
        let original = TrajGenerator::new(config, model).unwrap();
        let loaded = TrajGenerator::load(&json, &weights, &device).unwrap();
        let requests = [
            MotionRequest {
                mass_kg: 0.5,
                action: Some(Action::Lift),
            },
            MotionRequest {
                mass_kg: 4.0,
                action: None,
            },
        ];
        let ddim = Sampler::Ddim(DdimOptions {
            sampling_steps: 4,
            ..DdimOptions::default()
        });
        let a = original.sample(&requests, 10, 3, &ddim, &device).unwrap();
        let b = loaded.sample(&requests, 10, 3, &ddim, &device).unwrap();
        assert_eq!(a.dims(), [2, 21, 10]);
        assert_eq!(a.clone().into_data(), b.into_data());
        assert_eq!(original.poses(a).unwrap()[1].len(), 10);
        assert!(matches!(
            original.sample(&[], 10, 3, &ddim, &device),
            Err(NetError::EmptyBatch)
        ));
    }
}
