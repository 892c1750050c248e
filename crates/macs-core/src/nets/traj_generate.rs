//! [`TrajGenerator`]: a trained TrajDiff with the config it was trained with, ready to sample
//! object trajectories for masses and actions.

use burn::tensor::{Device, Tensor};

use super::batch_parts::{forward_in_parts, items};
use super::weights::{load_weights, parse_config};
use super::{NetError, TRAJ_CHANNELS, TrajDiff, TrajDiffConfig, traj_from_sample};
use crate::action::Action;
use crate::diffusion::{
    CONDITION_DIM, GuidanceScale, Guided, NoiseSchedule, Sampler, condition_tensor,
    condition_vector,
};
use crate::rotation::RigidTransform;

/// What to generate: the object's mass and, optionally, the action (`None` gives the
/// unconditioned-action embedding, a zero one-hot).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionRequest {
    /// Object mass in kilograms.
    pub mass_kg: f64,
    /// The action. `None` zeroes the action one-hot, which no shipped network was trained on
    /// (see [`condition_vector`](crate::diffusion::condition_vector)): it is not "any action".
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

/// A trained TrajDiff and its config (normalisation, diffusion length), optionally with the
/// mass-free model that guides it (see [`TrajGenerator::with_mass_guidance`]).
#[derive(Debug, Clone)]
pub struct TrajGenerator {
    config: TrajDiffConfig,
    model: TrajDiff,
    schedule: NoiseSchedule,
    mass_guidance: Option<MassGuidance>,
}

/// The model trained without mass, and how far to follow the mass beyond the conditioned
/// model's prediction.
#[derive(Debug, Clone)]
struct MassGuidance {
    free: Box<TrajGenerator>,
    scale: GuidanceScale,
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
            mass_guidance: None,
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

    /// This model guided by `free`, the same data's model trained without mass
    /// (`macs train traj --no-mass`), with weight `scale` (see
    /// [`Guided`](crate::diffusion::Guided)): ε̂ = ε̂_free + w (ε̂_mass − ε̂_free) at every step,
    /// so the mass's effect is followed w times as far. Sampling then evaluates both
    /// networks, twice the cost, unless the scale is [`GuidanceScale::OFF`].
    ///
    /// # Errors
    ///
    /// [`NetError::GuidanceMismatch`] unless this model sees the mass and `free` does not,
    /// and both were trained with the same diffusion steps, β schedule and data statistics.
    pub fn with_mass_guidance(
        mut self,
        free: TrajGenerator,
        scale: GuidanceScale,
    ) -> Result<Self, NetError> {
        let requirement = if !self.config.mass_conditioned {
            Some("a mass-conditioned model to guide")
        } else if free.config.mass_conditioned {
            Some("a guiding model trained without mass (--no-mass)")
        } else if free.config.diffusion_steps != self.config.diffusion_steps
            || free.config.beta_schedule != self.config.beta_schedule
        {
            // ε̂_free and ε̂_mass are only comparable at the same noise level.
            Some("both models trained with the same diffusion steps and β schedule")
        } else if free.config.stats != self.config.stats {
            Some("both models trained on the same data statistics")
        } else {
            None
        };
        if let Some(requirement) = requirement {
            return Err(NetError::GuidanceMismatch { requirement });
        }
        let free = Box::new(Self {
            mass_guidance: None,
            ..free
        });
        self.mass_guidance = Some(MassGuidance { free, scale });
        Ok(self)
    }

    /// The same models with another guidance weight.
    ///
    /// # Errors
    ///
    /// [`NetError::GuidanceMismatch`] for a weight other than [`GuidanceScale::OFF`] when no
    /// mass-free model is attached ([`TrajGenerator::with_mass_guidance`]).
    pub fn with_guidance_scale(mut self, scale: GuidanceScale) -> Result<Self, NetError> {
        match &mut self.mass_guidance {
            Some(guidance) => guidance.scale = scale,
            None if scale.is_active() => {
                return Err(NetError::GuidanceMismatch {
                    requirement: "a model trained without mass to guide with",
                });
            }
            None => {}
        }
        Ok(self)
    }

    /// The mass-free model attached by [`TrajGenerator::with_mass_guidance`], if any.
    pub fn mass_free(&self) -> Option<&TrajGenerator> {
        self.mass_guidance.as_ref().map(|guidance| &*guidance.free)
    }

    /// The mass guidance weight in use ([`GuidanceScale::OFF`] when unguided).
    pub fn mass_guidance(&self) -> GuidanceScale {
        self.mass_guidance
            .as_ref()
            .map_or(GuidanceScale::OFF, |guidance| guidance.scale)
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
        let shape = [requests.len(), TRAJ_CHANNELS, frames];
        let mut conditioned = self.predictor(condition.clone());
        let sample = match self.mass_guidance.as_ref().filter(|g| g.scale.is_active()) {
            None => sampler.sample(&self.schedule, &mut conditioned, shape, device, seed),
            Some(guidance) => {
                let mut guided = Guided {
                    conditioned,
                    free: guidance.free.predictor(condition),
                    scale: guidance.scale,
                };
                sampler.sample(&self.schedule, &mut guided, shape, device, seed)
            }
        };
        Ok(sample?)
    }

    /// This model's ε̂ under `condition` `[batch, 7]`, whatever it was trained to output.
    fn predictor(&self, condition: Tensor<2>) -> impl FnMut(Tensor<3>, &[usize]) -> Tensor<3> + '_ {
        let network = move |x_t: Tensor<3>, t: &[usize]| {
            forward_in_parts(t.len(), |range| {
                let (x_t, condition) = (items(&x_t, &range), items(&condition, &range));
                self.model.forward(x_t, &t[range], condition) // [part, 21, frames]
            })
        };
        self.config.prediction.predictor(&self.schedule, network)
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
    use crate::diffusion::{BetaSchedule, DdimOptions};
    use crate::nets::TrajDataStats;
    use crate::nets::test_support::on_threads;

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

    #[test]
    fn a_batch_samples_the_same_bits_on_any_number_of_threads() {
        let device = Device::flex();
        let config = TrajDiffConfig::new(TrajDataStats::IDENTITY)
            .with_base_channels(8)
            .with_diffusion_steps(12);
        let generator = TrajGenerator::new(config.clone(), config.init(&device)).unwrap();
        let requests: Vec<MotionRequest> = [0.2, 0.9, 2.0, 3.6, 7.5]
            .into_iter()
            .zip(Action::ALL.into_iter().cycle())
            .map(|(mass_kg, action)| MotionRequest {
                mass_kg,
                action: Some(action),
            })
            .collect();
        let ddim = Sampler::Ddim(DdimOptions {
            sampling_steps: 4,
            ..DdimOptions::default()
        });
        let draw = |threads| {
            on_threads(threads, || {
                generator
                    .sample(&requests, 10, 3, &ddim, &device)
                    .unwrap()
                    .into_data()
            })
        };
        let whole = draw(1);
        // Three workers split five items 1 + 2 + 2.
        assert_eq!(draw(3), whole);
        assert_eq!(draw(2), whole);
    }

    #[test]
    fn mass_guidance_interpolates_between_the_free_and_the_conditioned_model() {
        let device = Device::flex();
        let config = || {
            TrajDiffConfig::new(TrajDataStats::IDENTITY)
                .with_base_channels(8)
                .with_diffusion_steps(12)
        };
        let generator = |config: TrajDiffConfig| {
            let model = config.init(&device);
            TrajGenerator::new(config, model).unwrap()
        };
        let conditioned = generator(config());
        let free = generator(config().with_mass_conditioned(false).with_seed(5));
        let requests = [0.3, 4.0].map(|mass_kg| MotionRequest {
            mass_kg,
            action: Some(Action::Move),
        });
        let ddim = Sampler::Ddim(DdimOptions {
            sampling_steps: 4,
            ..DdimOptions::default()
        });
        let draw = |generator: &TrajGenerator| {
            generator
                .sample(&requests, 10, 3, &ddim, &device)
                .unwrap()
                .into_data()
        };
        let guide = |weight: f32| {
            let scale = GuidanceScale::new(weight).unwrap();
            conditioned
                .clone()
                .with_mass_guidance(free.clone(), scale)
                .unwrap()
        };
        // w = 0 is the free model exactly, w = 1 the conditioned one.
        assert_eq!(draw(&guide(0.0)), draw(&free));
        assert_eq!(guide(1.0).mass_guidance(), GuidanceScale::OFF);
        assert_eq!(draw(&guide(1.0)), draw(&conditioned));
        let guided = guide(2.0);
        assert_eq!(guided.mass_guidance().weight(), 2.0);
        assert_ne!(draw(&guided), draw(&conditioned));
        let off = guided.with_guidance_scale(GuidanceScale::OFF).unwrap();
        assert_eq!(draw(&off), draw(&conditioned));
        let again = off.with_guidance_scale(GuidanceScale::new(2.0).unwrap());
        assert_ne!(draw(&again.unwrap()), draw(&conditioned));
        let unguided = conditioned.clone();
        assert!(matches!(
            unguided.with_guidance_scale(GuidanceScale::new(2.0).unwrap()),
            Err(NetError::GuidanceMismatch { .. })
        ));

        let refused = |guided: TrajGenerator, free: TrajGenerator| match guided
            .with_mass_guidance(free, GuidanceScale::OFF)
        {
            Err(NetError::GuidanceMismatch { requirement }) => requirement,
            other => panic!("{other:?}"),
        };
        assert!(refused(free.clone(), free.clone()).contains("mass-conditioned"));
        assert!(refused(conditioned.clone(), conditioned.clone()).contains("without mass"));
        let longer = generator(
            config()
                .with_mass_conditioned(false)
                .with_diffusion_steps(13),
        );
        assert!(refused(conditioned.clone(), longer).contains("diffusion steps"));
        let linear = generator(
            config()
                .with_mass_conditioned(false)
                .with_beta_schedule(BetaSchedule::LINEAR),
        );
        assert!(refused(conditioned.clone(), linear).contains("β schedule"));
        let stats = TrajDataStats {
            vertex_scale_m: 0.5,
            ..TrajDataStats::IDENTITY
        };
        let other_data = generator(
            TrajDiffConfig::new(stats)
                .with_base_channels(8)
                .with_diffusion_steps(12)
                .with_mass_conditioned(false),
        );
        assert!(refused(conditioned, other_data).contains("data statistics"));
    }
}
