//! [`HandDiff`]: the hand-motion diffusion model of Sec. 3.2, from the 126 channels of noisy
//! keypoints x_t (see [`HAND_CHANNELS`]) to their noise ε̂ (or to the clean keypoints x̂₀, as
//! the shipped network is trained: [`Prediction::Sample`]), conditioned on the object's
//! trajectory (TrajDiff's 21 channels), the step, and the mass and action.
//!
//! Two networks behind one interface, chosen by [`HandArchitecture`], because the budget of
//! this project is two CPU cores (`notes/compute-budget.md`) and which reaches the quality
//! bars in it is measured, not assumed:
//!
//! - [`HandArchitecture::Conv2d`], the paper's: a [`UNet2d`] over the frame × keypoint plane,
//!   each keypoint a column of 3 channels (x, y, z) with the 21 trajectory channels repeated
//!   beside it (24 in, 3 out). Kernels see neighbouring keypoints of the MediaPipe order, so
//!   one filter serves every finger; 0.22 GMAC per 120-frame sample and 0.52 M parameters at
//!   C = 16.
//! - [`HandArchitecture::Temporal1d`]: a [`UNet1d`] over the frames with the 126 keypoint
//!   channels and the 21 trajectory channels as one 147-channel signal (126 out); every layer
//!   mixes all keypoints, none shares weights across them; 0.15 GMAC and 3.2 M parameters at
//!   C = 128.
//!
//! [`HandDiff::forward`] takes and returns `[batch, 126, frames]` whichever it is; the 2D
//! network reshapes internally.
//!
//! First measurements (release, 2 loaded cores, batch 32 × 120 frames): a train step takes
//! 4.8 s for the 2D network at C = 16 and 2.0 s for the 1D one at C = 128, but per step the 2D
//! network learns an order of magnitude faster on the overfit tests of `hand_train`, because
//! the 1D one must learn a separate path for each of its 126 noise channels.

use burn::config::Config;
use burn::module::Module;
use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};

use super::weights::{
    MAX_CONV2D_WIDTH, MAX_DIFFUSION_STEPS, MAX_DIFFUSION_WIDTH, NetworkConfig, check_groups,
    check_size,
};
use super::{
    FramePadding, HAND_CHANNELS, HandDataStats, TRAJ_CHANNELS, TrajDataStats, UNet1d, UNet1dConfig,
    UNet2d, UNet2dConfig,
};
use crate::data::TWO_HAND_KEYPOINTS;
use crate::diffusion::{BetaSchedule, DiffusionError, NoiseSchedule, Prediction, without_mass};

/// Which network HandDiff is, with its base width (see the module docs for the two).
///
/// The width lives in the variant, not in a config field of its own, because the sensible
/// widths differ by 8× between the two and a saved config must name the width it was trained
/// with, not rely on a default that might change.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind")]
pub enum HandArchitecture {
    /// The paper's 2D UNet ([`UNet2d`]) over frames × keypoints.
    Conv2d {
        /// Width C of its first level (levels C, 2C, 2C, 4C).
        base_channels: usize,
    },
    /// The temporal 1D UNet ([`UNet1d`]) with keypoints and trajectory as channels.
    Temporal1d {
        /// Width C of its first level (levels C, 2C).
        base_channels: usize,
    },
}

impl HandArchitecture {
    /// The paper's architecture at the width the budget note plans for (C = 16).
    pub const CONV2D: HandArchitecture = HandArchitecture::Conv2d { base_channels: 16 };

    /// The temporal variant at the width the budget note plans for (C = 128).
    pub const TEMPORAL1D: HandArchitecture = HandArchitecture::Temporal1d { base_channels: 128 };

    /// The base width C.
    pub fn base_channels(self) -> usize {
        match self {
            Self::Conv2d { base_channels } | Self::Temporal1d { base_channels } => base_channels,
        }
    }

    /// The same architecture at base width `base_channels`.
    pub fn with_base_channels(self, base_channels: usize) -> Self {
        match self {
            Self::Conv2d { .. } => Self::Conv2d { base_channels },
            Self::Temporal1d { .. } => Self::Temporal1d { base_channels },
        }
    }
}

impl Default for HandArchitecture {
    /// [`HandArchitecture::CONV2D`], the paper's.
    fn default() -> Self {
        Self::CONV2D
    }
}

/// Everything that defines a HandDiff model besides its weights: the network, the diffusion
/// length and the normalisations of its data and its conditioning trajectory.
///
/// Saved beside the weights, so sampling denormalises with the training statistics and uses
/// the trained number of steps.
#[derive(Config, Debug)]
pub struct HandDiffConfig {
    /// The normalisation of the 126 keypoint channels (from the training clips).
    pub hand_stats: HandDataStats,
    /// The normalisation of the 21 trajectory channels (from the training clips; at sampling
    /// time TrajDiff's samples or a user's trajectory are normalised with these).
    pub traj_stats: TrajDataStats,
    /// Which network, with its width.
    #[config(default = "HandArchitecture::CONV2D")]
    pub architecture: HandArchitecture,
    /// Groups of every GroupNorm; must divide the base width.
    #[config(default = 8)]
    pub norm_groups: usize,
    /// Diffusion steps T (150 for HandDiff in the paper, supplementary C).
    #[config(default = 150)]
    pub diffusion_steps: usize,
    /// The variances β_t over those steps: cosine, which ends at √ᾱ_T ≈ 3e-4, so training
    /// reaches the pure noise that sampling starts from. Every HandDiff before v5 was trained
    /// with the linear 1e-4 … 0.02 of Ho et al., whose endpoints were chosen for T = 1000:
    /// over 150 steps they leave √ᾱ_T = 0.47 of the clean keypoints in x_T, and such a network
    /// learned to read the keypoints out of x_t rather than to make them; from pure noise it
    /// drew hands that stayed on the object whatever the action. Their configs name no
    /// schedule and are refused, not sampled with one they did not learn.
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
    /// What the temporal network's convolutions see beyond the clip's ends (the 2D network
    /// always pads with zeros).
    #[config(default = "FramePadding::Zeros")]
    pub frame_padding: FramePadding,
}

/// HandDiff's denoiser: ε_θ(x_t, t, Φ, c), or x̂₀ when trained with [`Prediction::Sample`].
#[derive(Module, Debug)]
pub struct HandDiff {
    network: HandNetwork,
    mass_conditioned: bool,
}

/// The network behind [`HandDiff`], one variant per [`HandArchitecture`].
#[derive(Module, Debug)]
#[expect(
    clippy::large_enum_variant,
    reason = "one per model, never in a collection; Burn modules cannot be boxed"
)]
enum HandNetwork {
    /// See [`HandArchitecture::Conv2d`].
    Conv2d(UNet2d),
    /// See [`HandArchitecture::Temporal1d`].
    Temporal1d(UNet1d),
}

/// Input channels per (frame, keypoint) of the 2D network: x, y, z and the trajectory.
const CONV2D_CHANNELS_IN: usize = 3 + TRAJ_CHANNELS;

impl HandDiffConfig {
    /// The 2D UNet this config describes when its architecture is `Conv2d` at width
    /// `base_channels`: 24 channels in, 3 out.
    fn unet2d(&self, base_channels: usize) -> UNet2dConfig {
        UNet2dConfig::new(CONV2D_CHANNELS_IN, 3)
            .with_base_channels(base_channels)
            .with_norm_groups(self.norm_groups)
            .with_seed(self.seed)
    }

    /// The 1D UNet this config describes when its architecture is `Temporal1d` at width
    /// `base_channels`: 147 channels in, 126 out.
    fn unet1d(&self, base_channels: usize) -> UNet1dConfig {
        UNet1dConfig::new(HAND_CHANNELS + TRAJ_CHANNELS, HAND_CHANNELS)
            .with_base_channels(base_channels)
            .with_norm_groups(self.norm_groups)
            .with_seed(self.seed)
            .with_frame_padding(self.frame_padding)
    }

    /// The `beta_schedule` over `diffusion_steps`.
    ///
    /// # Errors
    ///
    /// [`DiffusionError::NoSteps`] when `diffusion_steps` is 0.
    pub fn schedule(&self) -> Result<NoiseSchedule, DiffusionError> {
        NoiseSchedule::new(self.beta_schedule, self.diffusion_steps)
    }

    /// Multiply–accumulates of the network's convolutions for one sample of `frames` frames,
    /// forward: what training and sampling time scale with, comparable across architectures.
    pub fn conv_macs(&self, frames: usize) -> u64 {
        match self.architecture {
            HandArchitecture::Conv2d { base_channels } => self
                .unet2d(base_channels)
                .conv_macs(frames, TWO_HAND_KEYPOINTS),
            HandArchitecture::Temporal1d { base_channels } => {
                self.unet1d(base_channels).conv_macs(frames)
            }
        }
    }

    /// Builds the model on `device` (an autodiff device to train it) with seeded weights.
    ///
    /// # Panics
    ///
    /// When `norm_groups` does not divide the base width (Burn's GroupNorm check).
    ///
    /// # Example
    ///
    /// ```
    /// use burn::tensor::{Device, Tensor};
    /// use macs_core::diffusion::{condition_tensor, condition_vector};
    /// use macs_core::nets::{HandArchitecture, HandDataStats, HandDiffConfig, TrajDataStats};
    ///
    /// let device = Device::flex();
    /// let model = HandDiffConfig::new(HandDataStats::IDENTITY, TrajDataStats::IDENTITY)
    ///     .with_architecture(HandArchitecture::Conv2d { base_channels: 8 })
    ///     .init(&device);
    /// let condition = condition_tensor(&[condition_vector(2.0, None)?], &device);
    /// let x_t = Tensor::<3>::zeros([1, 126, 12], &device);
    /// let trajectory = Tensor::<3>::zeros([1, 21, 12], &device);
    /// assert_eq!(model.forward(x_t, &[10], trajectory, condition).dims(), [1, 126, 12]);
    /// # Ok::<(), macs_core::diffusion::DiffusionError>(())
    /// ```
    pub fn init(&self, device: &Device) -> HandDiff {
        let network = match self.architecture {
            HandArchitecture::Conv2d { base_channels } => {
                HandNetwork::Conv2d(self.unet2d(base_channels).init(device))
            }
            HandArchitecture::Temporal1d { base_channels } => {
                HandNetwork::Temporal1d(self.unet1d(base_channels).init(device))
            }
        };
        HandDiff {
            network,
            mass_conditioned: self.mass_conditioned,
        }
    }
}

impl HandDiff {
    /// ε̂ (or x̂₀, per the config's `prediction`) `[batch, 126, frames]` for the normalised
    /// noisy keypoints `x_t` `[batch, 126, frames]`
    /// at the 0-based steps `t` (one per item), along the normalised object trajectories
    /// `trajectory` `[batch, 21, frames]`, under the conditions `condition` `[batch, 7]`.
    pub fn forward(
        &self,
        x_t: Tensor<3>,
        t: &[usize],
        trajectory: Tensor<3>,
        condition: Tensor<2>,
    ) -> Tensor<3> {
        let condition = if self.mass_conditioned {
            condition
        } else {
            without_mass(condition) // [batch, 7]
        };
        match &self.network {
            HandNetwork::Conv2d(unet) => forward_conv2d(unet, x_t, t, trajectory, condition),
            HandNetwork::Temporal1d(unet) => {
                let x = Tensor::cat(vec![x_t, trajectory], 1); // [batch, 147, frames]
                unet.forward(x, t, condition) // [batch, 126, frames]
            }
        }
    }
}

/// The 2D network on the channels-first layout: each keypoint becomes a column of its x, y, z
/// beside a copy of the trajectory, and the 3 output channels go back to channel 3k + c.
fn forward_conv2d(
    unet: &UNet2d,
    x_t: Tensor<3>,
    t: &[usize],
    trajectory: Tensor<3>,
    condition: Tensor<2>,
) -> Tensor<3> {
    let [batch, _, frames] = x_t.dims();
    let keypoints = x_t
        .reshape([batch, TWO_HAND_KEYPOINTS, 3, frames]) // [batch, 42, 3, frames]
        .permute([0, 2, 3, 1]); // [batch, 3, frames, 42]
    let trajectory = trajectory
        .unsqueeze_dim::<4>(3) // [batch, 21, frames, 1]
        .repeat_dim(3, TWO_HAND_KEYPOINTS); // [batch, 21, frames, 42]
    let x = Tensor::cat(vec![keypoints, trajectory], 1); // [batch, 24, frames, 42]
    unet.forward(x, t, condition) // [batch, 3, frames, 42]
        .permute([0, 3, 1, 2]) // [batch, 42, 3, frames]
        .reshape([batch, HAND_CHANNELS, frames]) // [batch, 126, frames]
}

impl NetworkConfig for HandDiffConfig {
    fn check(&self) -> Result<(), String> {
        let (base_channels, max) = match self.architecture {
            HandArchitecture::Conv2d { base_channels } => (base_channels, MAX_CONV2D_WIDTH),
            HandArchitecture::Temporal1d { base_channels } => (base_channels, MAX_DIFFUSION_WIDTH),
        };
        check_size("base_channels", base_channels, max)?;
        self.hand_stats.check()?;
        self.traj_stats.check()?;
        check_groups(base_channels, self.norm_groups)?;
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
    use crate::nets::{NetError, parse_config};

    const TINY: [HandArchitecture; 2] = [
        HandArchitecture::Conv2d { base_channels: 8 },
        HandArchitecture::Temporal1d { base_channels: 8 },
    ];

    fn config(architecture: HandArchitecture) -> HandDiffConfig {
        let hand_stats = HandDataStats {
            mean_m: [0.0, 0.02, -0.03],
            scale_m: 0.07,
        };
        let traj_stats = TrajDataStats {
            translation_mean_m: [0.1, 0.9, -0.2],
            translation_std_m: [0.3, 0.2, 0.1],
            vertex_scale_m: 0.03,
        };
        HandDiffConfig::new(hand_stats, traj_stats)
            .with_architecture(architecture)
            .with_diffusion_steps(50)
    }

    /// Random inputs of `frames` frames for `batch` items.
    fn inputs(batch: usize, frames: usize, seed: u64) -> (Tensor<3>, Tensor<3>, Tensor<2>) {
        let device = Device::flex();
        let mut source = NoiseSource::new(seed);
        let x: Tensor<3> = source.gaussian([batch, HAND_CHANNELS, frames], &device);
        let trajectory: Tensor<3> = source.gaussian([batch, TRAJ_CHANNELS, frames], &device);
        let c = condition_tensor(&vec![condition_vector(1.0, None).unwrap(); batch], &device);
        (x, trajectory, c)
    }

    #[test]
    fn both_architectures_keep_the_shape_for_even_and_odd_frame_counts() {
        let device = Device::flex();
        for architecture in TINY {
            let model = config(architecture).init(&device);
            for frames in [16, 13, 3] {
                let (x, trajectory, c) = inputs(2, frames, 1);
                let dims = model.forward(x, &[0, 40], trajectory, c).dims();
                assert_eq!(dims, [2, HAND_CHANNELS, frames], "{architecture:?}");
            }
        }
    }

    #[test]
    fn the_trajectory_condition_and_step_change_the_output() {
        let device = Device::flex();
        for architecture in TINY {
            let model = config(architecture).init(&device);
            let (x, trajectory, _) = inputs(1, 12, 2);
            let run = |trajectory: Tensor<3>, mass, action, t| {
                let c = condition_tensor(&[condition_vector(mass, action).unwrap()], &device);
                model.forward(x.clone(), &[t], trajectory, c)
            };
            let lift = Some(Action::Lift);
            let base = run(trajectory.clone(), 0.175, lift, 10);
            for other in [
                run(trajectory.clone() * 0.5, 0.175, lift, 10),
                run(trajectory.clone(), 4.9, lift, 10),
                run(trajectory.clone(), 0.175, Some(Action::Throw), 10),
                run(trajectory.clone(), 0.175, lift, 30),
            ] {
                let change = (other - base.clone()).abs().max().into_scalar::<f32>();
                assert!(
                    change > 1e-4,
                    "{architecture:?}: output changed by {change}"
                );
            }
            let again = run(trajectory, 0.175, lift, 10);
            assert_eq!(again.into_data(), base.into_data());
        }
    }

    #[test]
    fn one_seed_gives_one_network_per_architecture() {
        let device = Device::flex();
        for architecture in TINY {
            let (x, trajectory, c) = inputs(1, 8, 3);
            let run = |config: HandDiffConfig| {
                let model = config.init(&device);
                model
                    .forward(x.clone(), &[5], trajectory.clone(), c.clone())
                    .into_data()
            };
            let a = run(config(architecture));
            assert_eq!(a, run(config(architecture)));
            assert_ne!(a, run(config(architecture).with_seed(1)));
        }
    }

    #[test]
    fn weights_round_trip_bit_exactly_through_burnpack_bytes() {
        let device = Device::flex();
        for architecture in TINY {
            let model = config(architecture).init(&device);
            let bytes = model.clone().into_record().into_bytes().unwrap();
            let other = config(architecture).with_seed(9).init(&device);
            let loaded = other.load_record(ModuleRecord::from_bytes(bytes).unwrap());
            let (x, trajectory, c) = inputs(2, 12, 4);
            let a = model.forward(x.clone(), &[3, 30], trajectory.clone(), c.clone());
            let b = loaded.forward(x, &[3, 30], trajectory, c);
            assert_eq!(a.into_data(), b.into_data(), "{architecture:?}");
            assert_eq!(loaded.num_params(), model.num_params());
        }
    }

    #[test]
    fn the_config_round_trips_through_json_with_its_architecture_and_statistics() {
        let config = config(HandArchitecture::TEMPORAL1D.with_base_channels(64));
        let json = serde_json::to_string(&config).unwrap();
        assert!(
            json.contains(r#""kind":"Temporal1d","base_channels":64"#),
            "{json}"
        );
        let back: HandDiffConfig = serde_json::from_str(&json).unwrap();
        assert_eq!(
            (back.hand_stats, back.traj_stats),
            (config.hand_stats, config.traj_stats)
        );
        assert_eq!(back.architecture, config.architecture);
        assert_eq!(back.schedule().unwrap().steps(), 50);
        let paper = HandDiffConfig::new(HandDataStats::IDENTITY, TrajDataStats::IDENTITY);
        assert_eq!(
            (paper.architecture, paper.diffusion_steps),
            (HandArchitecture::CONV2D, 150)
        );
    }

    /// How much of the clean keypoints x_T still holds at the last step: what separates the
    /// two schedules (see `beta_schedule`), and why a config that names none is refused.
    #[test]
    fn only_the_cosine_schedule_leaves_hand_diff_pure_noise_at_its_last_step() {
        let signal_at_t = |config: &HandDiffConfig| {
            *config
                .schedule()
                .unwrap()
                .sqrt_alphas_cumprod()
                .last()
                .unwrap()
        };
        let config = HandDiffConfig::new(HandDataStats::IDENTITY, TrajDataStats::IDENTITY);
        assert_eq!(config.beta_schedule, BetaSchedule::COSINE);
        let cosine = signal_at_t(&config);
        assert!(cosine < 1e-3, "√ᾱ_T = {cosine}");
        let linear = signal_at_t(&config.clone().with_beta_schedule(BetaSchedule::LINEAR));
        assert!((linear - 0.468).abs() < 0.002, "√ᾱ_T = {linear}");

        let json = serde_json::to_string(&config.clone().with_beta_schedule(BetaSchedule::LINEAR));
        let back: HandDiffConfig = parse_config(json.unwrap().as_bytes(), "hand").unwrap();
        assert_eq!(back.beta_schedule, BetaSchedule::LINEAR);
        let mut legacy: serde_json::Value = serde_json::to_value(&config).unwrap();
        legacy
            .as_object_mut()
            .unwrap()
            .remove("beta_schedule")
            .unwrap();
        let refused = parse_config::<HandDiffConfig>(legacy.to_string().as_bytes(), "hand");
        assert!(
            matches!(&refused, Err(NetError::Config { reason }) if reason.contains("beta_schedule")),
            "{refused:?}"
        );
    }

    #[test]
    fn the_defaults_cost_what_the_docs_say() {
        let device = Device::flex();
        let conv2d = config(HandArchitecture::CONV2D);
        assert_eq!(conv2d.conv_macs(120), 221_115_648);
        assert_eq!(conv2d.init(&device).num_params(), 516_179);
        let temporal = config(HandArchitecture::TEMPORAL1D);
        assert_eq!(temporal.conv_macs(120), 153_154_560);
        assert_eq!(temporal.init(&device).num_params(), 3_232_510);
    }
}
