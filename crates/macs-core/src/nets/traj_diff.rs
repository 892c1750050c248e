//! [`TrajDiff`]: the object-trajectory diffusion model of Sec. 3.3.1, a [`UNet1d`] from the
//! 21 channels of a noisy trajectory x_t (see [`TRAJ_CHANNELS`]) to its noise ε̂ (or to x̂₀,
//! see [`Prediction`]), conditioned on the step and on the mass and action.

use burn::config::Config;
use burn::module::Module;
use burn::tensor::{Device, Tensor};

use super::weights::{
    MAX_DIFFUSION_STEPS, MAX_DIFFUSION_WIDTH, NetworkConfig, check_groups, check_size,
};
use super::{BlockConditioning, FramePadding, TRAJ_CHANNELS, TrajDataStats, UNet1d, UNet1dConfig};
use crate::diffusion::{BetaSchedule, DiffusionError, NoiseSchedule, Prediction, with_mass_gain};

/// Everything that defines a TrajDiff model besides its weights: the network size, the
/// diffusion length and the data normalisation it was trained with.
///
/// Saved beside the weights, so sampling denormalises with the training statistics and uses
/// the trained number of steps.
#[derive(Config, Debug)]
pub struct TrajDiffConfig {
    /// The normalisation of the 21 channels (computed from the training clips).
    pub stats: TrajDataStats,
    /// Width C of the UNet's first level; see [`UNet1d`] for the cost.
    #[config(default = 64)]
    pub base_channels: usize,
    /// Groups of every GroupNorm; must divide `base_channels`.
    #[config(default = 8)]
    pub norm_groups: usize,
    /// Diffusion steps T (300 for TrajDiff in the paper, supplementary C).
    #[config(default = 300)]
    pub diffusion_steps: usize,
    /// The variances β_t over those steps: cosine, which ends at √ᾱ_T ≈ 1.6e-4, so training
    /// reaches the pure noise that sampling starts from. TrajDiff v6 and before were trained
    /// with the linear 1e-4 … 0.02 of Ho et al., which over 300 steps leaves √ᾱ_T = 0.22 of
    /// the clean trajectory in x_T: they varied their trajectories less than ground truth
    /// (86 %). Cosine fixed that, and at 24 000 steps (v9) also matched the light objects'
    /// accelerations that at 12 000 it had missed; a linear schedule to β = 0.04
    /// (√ᾱ_T = 0.047) fell between the two (BENCHMARKS.md). A config that names no schedule is
    /// refused, not sampled with one it did not learn.
    #[config(default = "BetaSchedule::COSINE")]
    pub beta_schedule: BetaSchedule,
    /// Seed of the initial weights.
    #[config(default = 0)]
    pub seed: u64,
    /// Whether the network sees the mass; `false` is the ablation of the paper's Table 4,
    /// trained and sampled with the mass feature zeroed.
    #[config(default = true)]
    pub mass_conditioned: bool,
    /// Whether the network outputs ε̂ (the paper's) or x̂₀; see [`Prediction`]. The shipped
    /// network, and `macs train` by default, predict x̂₀: with the cosine schedule an ε̂ model's
    /// first reverse step divides by √ᾱ_T (about 1e-4), so DDPM passes an error of ε̂ on 30
    /// times over and a 30-step DDIM jump hundreds of times.
    #[config(default = "Prediction::Noise")]
    pub prediction: Prediction,
    /// What the convolutions see beyond the clip's ends.
    #[config(default = "FramePadding::Zeros")]
    pub frame_padding: FramePadding,
    /// How each residual block takes the step, mass and action.
    #[config(default = "BlockConditioning::Shift")]
    pub block_conditioning: BlockConditioning,
    /// The factor on the mass feature before the network's condition layer (see
    /// [`with_mass_gain`]); 1 is the paper's plain feature.
    #[config(default = 1.0)]
    pub mass_gain: f32,
}

/// TrajDiff's denoiser: ε_θ(x_t, t, c), or x̂₀ when trained with [`Prediction::Sample`].
#[derive(Module, Debug)]
pub struct TrajDiff {
    unet: UNet1d,
    /// The factor on the mass feature: the config's gain, or 0 without mass conditioning.
    mass_gain: f32,
}

impl TrajDiffConfig {
    /// The UNet this config describes: 21 channels in and out.
    pub fn unet(&self) -> UNet1dConfig {
        UNet1dConfig::new(TRAJ_CHANNELS, TRAJ_CHANNELS)
            .with_base_channels(self.base_channels)
            .with_norm_groups(self.norm_groups)
            .with_seed(self.seed)
            .with_frame_padding(self.frame_padding)
            .with_block_conditioning(self.block_conditioning)
    }

    /// The `beta_schedule` over `diffusion_steps`.
    ///
    /// # Errors
    ///
    /// [`DiffusionError::NoSteps`] when `diffusion_steps` is 0, and the schedule's own errors
    /// for a family whose parameters give a β outside (0, 1).
    pub fn schedule(&self) -> Result<NoiseSchedule, DiffusionError> {
        NoiseSchedule::new(self.beta_schedule, self.diffusion_steps)
    }

    /// Builds the model on `device` (an autodiff device to train it) with seeded weights.
    ///
    /// # Panics
    ///
    /// When `norm_groups` does not divide `base_channels` (see [`UNet1dConfig::init`]).
    ///
    /// # Example
    ///
    /// ```
    /// use burn::tensor::{Device, Tensor};
    /// use macs_core::diffusion::{condition_tensor, condition_vector};
    /// use macs_core::nets::{TrajDataStats, TrajDiffConfig};
    ///
    /// let device = Device::flex();
    /// let model = TrajDiffConfig::new(TrajDataStats::IDENTITY)
    ///     .with_base_channels(8)
    ///     .init(&device);
    /// let condition = condition_tensor(&[condition_vector(2.0, None)?], &device);
    /// let x_t = Tensor::<3>::zeros([1, 21, 12], &device);
    /// assert_eq!(model.forward(x_t, &[10], condition).dims(), [1, 21, 12]);
    /// # Ok::<(), macs_core::diffusion::DiffusionError>(())
    /// ```
    pub fn init(&self, device: &Device) -> TrajDiff {
        TrajDiff {
            unet: self.unet().init(device),
            mass_gain: if self.mass_conditioned {
                self.mass_gain
            } else {
                0.0
            },
        }
    }
}

impl TrajDiff {
    /// ε̂ (or x̂₀) `[batch, 21, frames]` for the normalised noisy trajectories `x_t`
    /// `[batch, 21, frames]` at the 0-based steps `t` (one per item) under the conditions
    /// `condition` `[batch, 7]`.
    pub fn forward(&self, x_t: Tensor<3>, t: &[usize], condition: Tensor<2>) -> Tensor<3> {
        let condition = if self.mass_gain == 1.0 {
            condition
        } else {
            with_mass_gain(condition, self.mass_gain) // [batch, 7]
        };
        self.unet.forward(x_t, t, condition) // [batch, 21, frames]
    }
}

impl NetworkConfig for TrajDiffConfig {
    fn check(&self) -> Result<(), String> {
        check_size("base_channels", self.base_channels, MAX_DIFFUSION_WIDTH)?;
        check_groups(self.base_channels, self.norm_groups)?;
        self.stats.check()?;
        if !(self.mass_gain.is_finite() && self.mass_gain > 0.0) {
            return Err(format!(
                "mass_gain must be finite and positive, not {}",
                self.mass_gain
            ));
        }
        check_size("diffusion_steps", self.diffusion_steps, MAX_DIFFUSION_STEPS)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::module::Module;
    use burn::store::ModuleRecord;

    use super::*;
    use crate::action::Action;
    use crate::diffusion::{NoiseSource, condition_tensor, condition_vector};

    fn config() -> TrajDiffConfig {
        let stats = TrajDataStats {
            translation_mean_m: [0.1, 0.9, -0.2],
            translation_std_m: [0.3, 0.2, 0.1],
            vertex_scale_m: 0.03,
        };
        TrajDiffConfig::new(stats)
            .with_base_channels(8)
            .with_diffusion_steps(50)
    }

    #[test]
    fn weights_round_trip_bit_exactly_through_burnpack_bytes() {
        let device = Device::flex();
        let model = config().init(&device);
        let bytes = model.clone().into_record().into_bytes().unwrap();
        // A differently seeded model, overwritten by the record.
        let other = config().with_seed(9).init(&device);
        let loaded = other.load_record(ModuleRecord::from_bytes(bytes).unwrap());
        let x: Tensor<3> = NoiseSource::new(1).gaussian([2, 21, 12], &device);
        let c = condition_tensor(&[condition_vector(0.5, None).unwrap(); 2], &device);
        let a = model.forward(x.clone(), &[3, 30], c.clone()).into_data();
        let b = loaded.forward(x, &[3, 30], c).into_data();
        assert_eq!(a, b);
        assert_eq!(loaded.num_params(), model.num_params());
    }

    #[test]
    fn the_config_round_trips_through_json_with_its_statistics() {
        let config = config();
        let json = serde_json::to_string(&config).unwrap();
        let back: TrajDiffConfig = serde_json::from_str(&json).unwrap();
        assert_eq!(back.stats, config.stats);
        assert_eq!((back.base_channels, back.diffusion_steps), (8, 50));
        assert_eq!(back.schedule().unwrap().steps(), 50);
        // Every field is required: a config from another version is refused, not guessed.
        let mut old = serde_json::to_value(&config).unwrap();
        old.as_object_mut().unwrap().remove("frame_padding");
        assert!(serde_json::from_value::<TrajDiffConfig>(old).is_err());
    }

    /// The share of the clean trajectory left in x_T over the paper's 300 steps: the default
    /// linear schedule keeps a fifth of it, one ending at β = 0.04 a twentieth, the cosine one
    /// none.
    #[test]
    fn the_schedule_sets_how_much_trajectory_the_last_step_keeps() {
        let signal_at_t = |kind| {
            let config = config().with_diffusion_steps(300).with_beta_schedule(kind);
            *config
                .schedule()
                .unwrap()
                .sqrt_alphas_cumprod()
                .last()
                .unwrap()
        };
        assert_eq!(config().beta_schedule, BetaSchedule::COSINE);
        assert!(signal_at_t(BetaSchedule::COSINE) < 1e-3);
        let linear = signal_at_t(BetaSchedule::LINEAR);
        assert!((linear - 0.219).abs() < 0.002, "√ᾱ_T = {linear}");
        let steeper = signal_at_t(BetaSchedule::linear_to(0.04));
        assert!((steeper - 0.047).abs() < 0.001, "√ᾱ_T = {steeper}");
    }

    #[test]
    fn without_mass_conditioning_the_mass_changes_nothing() {
        let device = Device::flex();
        let model = config().with_mass_conditioned(false).init(&device);
        let x: Tensor<3> = NoiseSource::new(4).gaussian([1, 21, 12], &device);
        let run = |mass| {
            let c = condition_tensor(&[condition_vector(mass, None).unwrap()], &device);
            model.forward(x.clone(), &[7], c).into_data()
        };
        assert_eq!(run(0.175), run(4.9));
    }

    #[test]
    fn a_mass_gain_reads_the_mass_as_its_power() {
        // log₁₀ of 2 kg times 3 is log₁₀ of 8 kg: the same weights must agree.
        let device = Device::flex();
        let plain = config().init(&device);
        let gained = config().with_mass_gain(3.0).init(&device);
        let x: Tensor<3> = NoiseSource::new(5).gaussian([1, 21, 12], &device);
        let run = |model: &TrajDiff, mass| {
            let c = condition_tensor(
                &[condition_vector(mass, Some(Action::Lift)).unwrap()],
                &device,
            );
            model.forward(x.clone(), &[7], c).into_data()
        };
        let (a, b) = (run(&gained, 2.0), run(&plain, 8.0));
        let gap = (a.iter::<f32>().zip(b.iter::<f32>()))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max);
        assert!(gap < 1e-5, "{gap}");
        assert_ne!(run(&gained, 2.0), run(&plain, 2.0));
        // At 1 kg the feature is 0 whatever the gain.
        assert_eq!(run(&gained, 1.0), run(&plain, 1.0));
    }

    #[test]
    fn a_gain_no_model_could_load_is_refused() {
        for gain in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            let reason = config().with_mass_gain(gain).check().unwrap_err();
            assert!(reason.contains("mass_gain"), "{reason}");
        }
        assert!(config().with_mass_gain(4.0).check().is_ok());
    }
}
