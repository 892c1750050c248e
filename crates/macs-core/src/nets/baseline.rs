//! The paper's two baselines (Sec. 4), for trajectories and for hand keypoints:
//!
//! - **VAE**: the diffusion models' UNet as a conditional VAE ([`Vae1d`]: no skips, a
//!   reparameterisation at the bottleneck), sampled by decoding z ~ N(0, I).
//! - **VAE-GAN**: the same generator, plus a [`Discriminator`] of three 1D convolutions and two
//!   fully connected layers with ELU, conditioned by the same condition vector.
//!
//! A [`Baseline`] stands in for TrajDiff (target [`BaselineTarget::Trajectory`]: 21 channels
//! from mass and action) or for HandDiff ([`BaselineTarget::Hands`]: 126 keypoint channels
//! given the object trajectory too), so the evaluation can run either in the cascade's place.

use burn::config::Config;
use burn::module::Module;
use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::nn::{Linear, LinearConfig, PaddingConfig1d};
use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};

use super::activation::elu;
use super::conv_matmul::conv1d;
use super::seeded::SeededInit;
use super::weights::{
    MAX_DIFFUSION_STEPS, MAX_DIFFUSION_WIDTH, NetworkConfig, check_groups, check_size,
};
use super::{
    FramePadding, HAND_CHANNELS, HandDataStats, NetError, TRAJ_CHANNELS, TrajDataStats, Vae1d,
    Vae1dConfig,
};
use crate::diffusion::{CONDITION_DIM, NoiseSource, without_mass};

/// Which baseline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BaselineKind {
    /// The conditional VAE.
    Vae,
    /// The conditional VAE trained with a discriminator as well.
    VaeGan,
}

impl BaselineKind {
    /// Short name, as on the command line and in folder names (`vae`, `vaegan`).
    pub fn name(self) -> &'static str {
        match self {
            BaselineKind::Vae => "vae",
            BaselineKind::VaeGan => "vaegan",
        }
    }
}

/// What a baseline generates, i.e. which diffusion model it replaces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BaselineTarget {
    /// Object trajectories (TrajDiff's 21 channels) from mass and action.
    Trajectory,
    /// Both hands' keypoints (HandDiff's 126 channels) from the trajectory, mass and action.
    Hands,
}

impl BaselineTarget {
    /// Channels per frame of what is generated.
    pub fn channels(self) -> usize {
        match self {
            BaselineTarget::Trajectory => TRAJ_CHANNELS,
            BaselineTarget::Hands => HAND_CHANNELS,
        }
    }

    /// Channels per frame of the side input (the trajectory for hands).
    pub fn side_channels(self) -> usize {
        match self {
            BaselineTarget::Trajectory => 0,
            BaselineTarget::Hands => TRAJ_CHANNELS,
        }
    }

    /// The folder-name suffix (`traj`, `hand`), as the diffusion model's.
    pub fn name(self) -> &'static str {
        match self {
            BaselineTarget::Trajectory => "traj",
            BaselineTarget::Hands => "hand",
        }
    }
}

/// The name of a trained baseline, its folder among the weights (`vae_traj` … `vaegan_hand`).
pub fn baseline_network_name(kind: BaselineKind, target: BaselineTarget) -> &'static str {
    use BaselineKind::{Vae, VaeGan};
    use BaselineTarget::{Hands, Trajectory};
    match (kind, target) {
        (Vae, Trajectory) => "vae_traj",
        (Vae, Hands) => "vae_hand",
        (VaeGan, Trajectory) => "vaegan_traj",
        (VaeGan, Hands) => "vaegan_hand",
    }
}

/// Everything that defines a baseline besides its weights.
#[derive(Config, Debug)]
pub struct BaselineConfig {
    /// VAE or VAE-GAN.
    pub kind: BaselineKind,
    /// Trajectories or hands.
    pub target: BaselineTarget,
    /// The normalisation of the trajectory channels (computed from the training clips).
    pub traj_stats: TrajDataStats,
    /// The normalisation of the keypoint channels (unused for a trajectory baseline).
    pub hand_stats: HandDataStats,
    /// Width C of the generator's first level: the diffusion model's (64 for trajectories,
    /// 128 for hands).
    #[config(default = 64)]
    pub base_channels: usize,
    /// Latent channels Z per latent frame.
    #[config(default = 16)]
    pub latent_channels: usize,
    /// Weight of the KL term against the reconstruction (both means over their elements).
    #[config(default = 0.01)]
    pub kl_weight: f64,
    /// Weight of the adversarial term in the generator's objective (VAE-GAN only).
    #[config(default = 0.05)]
    pub adversarial_weight: f64,
    /// Width H of the discriminator (its convolutions have H, 2H, 2H channels).
    #[config(default = 64)]
    pub discriminator_channels: usize,
    /// The diffusion length whose λ_geo at step 0 weighs the reconstruction's geometric terms
    /// (see `baseline_train`): TrajDiff's 300, HandDiff's 150.
    #[config(default = 300)]
    pub reference_steps: usize,
    /// Whether the networks see the mass.
    #[config(default = true)]
    pub mass_conditioned: bool,
    /// What the generator's convolutions see beyond the clip's ends.
    #[config(default = "FramePadding::Edge")]
    pub frame_padding: FramePadding,
    /// Seed of the initial weights.
    #[config(default = 0)]
    pub seed: u64,
}

/// The discriminator of the VAE-GAN: real or generated, given the condition.
///
/// ```text
/// [data | side | condition on every frame]
/// conv k5 s2 → H, ELU; conv k5 s2 → 2H, ELU; conv k5 s2 → 2H, ELU; mean over frames
/// linear 2H → H, ELU; linear H → 1 (logit: > 0 says "real")
/// ```
#[derive(Module, Debug)]
pub struct Discriminator {
    first: Conv1d,
    second: Conv1d,
    third: Conv1d,
    hidden: Linear,
    output: Linear,
}

impl Discriminator {
    fn new(channels_in: usize, h: usize, init: &mut SeededInit, device: &Device) -> Self {
        let conv = |i, o| {
            Conv1dConfig::new(i, o, 5)
                .with_stride(2)
                .with_padding(PaddingConfig1d::Explicit(2, 2))
        };
        Self {
            first: init.conv1d(&conv(channels_in, h), device),
            second: init.conv1d(&conv(h, 2 * h), device),
            third: init.conv1d(&conv(2 * h, 2 * h), device),
            hidden: init.linear(&LinearConfig::new(2 * h, h), device),
            output: init.linear(&LinearConfig::new(h, 1), device),
        }
    }

    /// Logits `[batch]` for `x` `[batch, channels, frames]`, its side input and conditions.
    pub fn forward(
        &self,
        x: Tensor<3>,
        side: Option<Tensor<3>>,
        condition: Tensor<2>,
    ) -> Tensor<1> {
        let [batch, _, frames] = x.dims();
        let condition = condition.unsqueeze_dim::<3>(2).repeat_dim(2, frames); // [batch, 7, frames]
        let mut parts = vec![x];
        parts.extend(side);
        parts.push(condition);
        let h = elu(conv1d(&self.first, Tensor::cat(parts, 1))); // [batch, H, frames/2]
        let h = elu(conv1d(&self.second, h)); // [batch, 2H, frames/4]
        let h = elu(conv1d(&self.third, h)); // [batch, 2H, frames/8]
        let channels = h.dims()[1];
        let pooled = h.mean_dim(2).reshape([batch, channels]); // [batch, 2H]
        let h = elu(self.hidden.forward(pooled)); // [batch, H]
        self.output.forward(h).reshape([batch]) // [batch]
    }
}

/// A trained or training baseline: the generator and, for a VAE-GAN, its discriminator.
#[derive(Module, Debug)]
pub struct Baseline {
    /// The conditional VAE.
    pub generator: Vae1d,
    /// The discriminator (VAE-GAN only).
    pub discriminator: Option<Discriminator>,
    mass_conditioned: bool,
}

impl BaselineConfig {
    /// The generator's configuration.
    pub fn generator(&self) -> Vae1dConfig {
        Vae1dConfig::new(self.target.channels())
            .with_side_channels(self.target.side_channels())
            .with_base_channels(self.base_channels)
            .with_latent_channels(self.latent_channels)
            .with_frame_padding(self.frame_padding)
            .with_seed(self.seed)
    }

    /// Builds the baseline on `device` (an autodiff device to train it) with seeded weights.
    ///
    /// # Panics
    ///
    /// When 8 does not divide `base_channels` (the GroupNorm check of [`Vae1dConfig::init`]).
    pub fn init(&self, device: &Device) -> Baseline {
        let mut init = SeededInit::new(self.seed ^ 0xd15c);
        let inputs = self.target.channels() + self.target.side_channels() + CONDITION_DIM;
        Baseline {
            generator: self.generator().init(device),
            discriminator: (self.kind == BaselineKind::VaeGan).then(|| {
                Discriminator::new(inputs, self.discriminator_channels, &mut init, device)
            }),
            mass_conditioned: self.mass_conditioned,
        }
    }
}

impl Baseline {
    /// The conditions as the networks see them: with the mass zeroed for a baseline trained
    /// without it.
    pub fn condition(&self, condition: Tensor<2>) -> Tensor<2> {
        if self.mass_conditioned {
            condition
        } else {
            without_mass(condition)
        }
    }

    /// Samples `[batch, channels, frames]` (normalised) for the conditions `[batch, 7]` and,
    /// for hands, the normalised trajectories `side` `[batch, 21, frames]`, drawing z from
    /// `noise`.
    ///
    /// # Errors
    ///
    /// [`NetError::ShapeMismatch`] for a hand half without its trajectories (or with
    /// trajectories of another batch or length), or a trajectory half given some: the decoder
    /// would otherwise panic on its channel count, or ignore them.
    pub fn sample(
        &self,
        condition: Tensor<2>,
        side: Option<Tensor<3>>,
        frames: usize,
        noise: &mut NoiseSource,
    ) -> Result<Tensor<3>, NetError> {
        let batch = condition.dims()[0];
        match (&side, self.generator.takes_side()) {
            (None, false) => {}
            (Some(side), true) if side.dims()[0] == batch && side.dims()[2] == frames => {}
            (side, _) => {
                return Err(NetError::ShapeMismatch {
                    expected: "the [batch, 21, frames] trajectories a hand half reads, and none for a trajectory half",
                    got: side.as_ref().map(|s| s.dims().to_vec()).unwrap_or_default(),
                });
            }
        }
        let z = noise.gaussian(
            self.generator.latent_shape(batch, frames),
            &condition.device(),
        );
        Ok(self
            .generator
            .decode(z, frames, side, self.condition(condition)))
    }
}

impl NetworkConfig for BaselineConfig {
    fn check(&self) -> Result<(), String> {
        check_size("base_channels", self.base_channels, MAX_DIFFUSION_WIDTH)?;
        check_groups(self.base_channels, self.generator().norm_groups)?;
        self.traj_stats.check()?;
        self.hand_stats.check()?;
        check_size("latent_channels", self.latent_channels, 256)?;
        check_size("discriminator_channels", self.discriminator_channels, 1024)?;
        check_size("reference_steps", self.reference_steps, MAX_DIFFUSION_STEPS)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::action::Action;
    use crate::diffusion::{condition_tensor, condition_vector};

    use super::super::test_support::tiny_baseline as tiny;

    #[test]
    fn only_the_vae_gan_has_a_discriminator_and_samples_have_the_target_shape() {
        let device = Device::flex();
        let c = condition_tensor(
            &[condition_vector(2.0, Some(Action::Pass)).unwrap(); 3],
            &device,
        );
        for target in [BaselineTarget::Trajectory, BaselineTarget::Hands] {
            for kind in [BaselineKind::Vae, BaselineKind::VaeGan] {
                let model = tiny(kind, target).init(&device);
                assert_eq!(model.discriminator.is_some(), kind == BaselineKind::VaeGan);
                let mut noise = NoiseSource::new(5);
                let side =
                    (target == BaselineTarget::Hands).then(|| noise.gaussian([3, 21, 10], &device));
                let x = model
                    .sample(c.clone(), side.clone(), 10, &mut noise)
                    .unwrap();
                assert_eq!(x.dims(), [3, target.channels(), 10]);
                // The other half's side input, or trajectories of another length, are errors
                // (a hand half without trajectories used to panic in its decoder).
                let wrong = match &side {
                    Some(_) => [None, Some(noise.gaussian([3, 21, 9], &device))],
                    None => [Some(noise.gaussian([3, 21, 10], &device)), None],
                };
                for other in wrong.into_iter().filter(|s| s.is_some() || side.is_some()) {
                    assert!(matches!(
                        model.sample(c.clone(), other, 10, &mut noise),
                        Err(NetError::ShapeMismatch { .. })
                    ));
                }
                if let Some(d) = &model.discriminator {
                    assert_eq!(d.forward(x, side, c.clone()).dims(), [3]);
                }
            }
        }
    }

    #[test]
    fn without_mass_conditioning_the_mass_changes_nothing() {
        let device = Device::flex();
        let config =
            tiny(BaselineKind::Vae, BaselineTarget::Trajectory).with_mass_conditioned(false);
        let model = config.init(&device);
        let c = |mass| {
            condition_tensor(
                &[condition_vector(mass, Some(Action::Lift)).unwrap()],
                &device,
            )
        };
        let light = model
            .sample(c(0.2), None, 8, &mut NoiseSource::new(1))
            .unwrap();
        let heavy = model
            .sample(c(4.9), None, 8, &mut NoiseSource::new(1))
            .unwrap();
        assert_eq!(light.into_data(), heavy.into_data());
    }
}
