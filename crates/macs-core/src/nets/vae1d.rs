//! [`Vae1d`]: the paper's VAE baseline (Sec. 4): "the same diffusion model architecture … with
//! a reparameterization layer and without the skip connections between the encoder and the
//! decoder", here the [`UNet1d`](super::UNet1d) that TrajDiff and the shipped HandDiff use.
//!
//! ```text
//! encoder: in conv k3 (x ⊕ side) → C; ResBlock C→C; down → C; ResBlock C→2C; down → 2C
//!          1×1 convs → μ, log σ²  (Z channels)                                  @⌈⌈L/2⌉/2⌉
//! z = μ + σ·ε
//! decoder: conv k3 z → 2C; middle ResBlock 2C→2C;
//!          nearest ×2, conv → 2C; ResBlock 2C→2C                                @⌈L/2⌉
//!          nearest ×2, conv → C; [⊕ conv k3 side → C]; ResBlock (C or 2C)→C     @L
//!          GroupNorm, SiLU, out conv k3 → channels
//! ```
//!
//! The UNet's levels, blocks and widths are kept; its two skips are gone. Where HandDiff feeds
//! the trajectory in with x_t, the VAE's encoder sees it beside x and its decoder gets a
//! projection of it at full resolution in place of the last skip: a decoder that did not see
//! the trajectory could not put the hands where the object is. The condition (mass, action)
//! enters every block through the same embedding as the diffusion models', at step 0.

use super::activation::silu;
use burn::config::Config;
use burn::module::Module;
use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::nn::{GroupNorm, GroupNormConfig};
use burn::tensor::{Device, Tensor};

use super::conv_matmul::conv1d;
use super::embedding::StepConditionEmbedding;
use super::residual1d::{BlockConditioning, FramePadding, ResidualBlock1d, conv_frames, conv3};
use super::seeded::SeededInit;
use super::upsample::upsample_frames;

/// How to build a [`Vae1d`].
#[derive(Config, Debug)]
pub struct Vae1dConfig {
    /// Channels per frame of the data (21 for trajectories, 126 for keypoints).
    pub channels: usize,
    /// Channels per frame of the side input both halves see (21, the trajectory, for hands;
    /// 0 for none).
    #[config(default = 0)]
    pub side_channels: usize,
    /// Width C of level 0; level 1 and the middle are 2C.
    #[config(default = 64)]
    pub base_channels: usize,
    /// Channels Z of the latent per latent frame.
    #[config(default = 16)]
    pub latent_channels: usize,
    /// Groups of every GroupNorm; must divide `base_channels`.
    #[config(default = 8)]
    pub norm_groups: usize,
    /// Seed of the initial weights.
    #[config(default = 0)]
    pub seed: u64,
    /// What the convolutions see beyond the clip's ends.
    #[config(default = "FramePadding::Zeros")]
    pub frame_padding: FramePadding,
}

/// The posterior of a batch: mean and log-variance of the latent, each `[batch, Z, frames/4]`.
#[derive(Debug, Clone)]
pub struct Posterior {
    /// μ.
    pub mean: Tensor<3>,
    /// log σ².
    pub log_variance: Tensor<3>,
}

/// The VAE; see the module docs for its layout.
#[derive(Module, Debug)]
pub struct Vae1d {
    embedding: StepConditionEmbedding,
    input: Conv1d,
    level0: ResidualBlock1d,
    down0: Conv1d,
    level1: ResidualBlock1d,
    down1: Conv1d,
    mean: Conv1d,
    log_variance: Conv1d,
    from_latent: Conv1d,
    middle: ResidualBlock1d,
    up_conv1: Conv1d,
    up1: ResidualBlock1d,
    up_conv0: Conv1d,
    side: Option<Conv1d>,
    up0: ResidualBlock1d,
    out_norm: GroupNorm,
    output: Conv1d,
    latent_channels: usize,
    edge_padding: bool,
}

impl Vae1dConfig {
    /// Builds the network on `device` with weights drawn from `self.seed`.
    ///
    /// # Panics
    ///
    /// When `norm_groups` does not divide `base_channels` (Burn's GroupNorm check): a
    /// programming error in a config, not a data error.
    pub fn init(&self, device: &Device) -> Vae1d {
        let (c, z, s) = (self.base_channels, self.latent_channels, self.side_channels);
        let (g, e, p) = (self.norm_groups, 4 * c, self.frame_padding);
        let mut init = SeededInit::new(self.seed);
        let layout = (p, BlockConditioning::Shift);
        let block =
            |i, o, init: &mut SeededInit| ResidualBlock1d::new((i, o), e, g, layout, init, device);
        let down = |i: usize, o: usize| conv3(i, o, p).with_stride(2);
        let point = |i: usize, o: usize| Conv1dConfig::new(i, o, 1);
        Vae1d {
            embedding: StepConditionEmbedding::new(c, e, &mut init, device),
            input: init.conv1d(&conv3(self.channels + s, c, p), device),
            level0: block(c, c, &mut init),
            down0: init.conv1d(&down(c, c), device),
            level1: block(c, 2 * c, &mut init),
            down1: init.conv1d(&down(2 * c, 2 * c), device),
            mean: init.conv1d(&point(2 * c, z), device),
            log_variance: init.conv1d(&point(2 * c, z), device),
            from_latent: init.conv1d(&conv3(z, 2 * c, p), device),
            middle: block(2 * c, 2 * c, &mut init),
            up_conv1: init.conv1d(&conv3(2 * c, 2 * c, p), device),
            up1: block(2 * c, 2 * c, &mut init),
            up_conv0: init.conv1d(&conv3(2 * c, c, p), device),
            side: (s > 0).then(|| init.conv1d(&conv3(s, c, p), device)),
            up0: block(if s > 0 { 2 * c } else { c }, c, &mut init),
            out_norm: GroupNormConfig::new(g, c).init(device),
            output: init.conv1d(&conv3(c, self.channels, p), device),
            latent_channels: z,
            edge_padding: p == FramePadding::Edge,
        }
    }
}

impl Vae1d {
    /// Frames of the latent for a clip of `frames` frames: two stride-2 halvings, rounded up.
    pub fn latent_frames(frames: usize) -> usize {
        frames.div_ceil(2).div_ceil(2)
    }

    /// The latent's shape for `batch` clips of `frames` frames, `[batch, Z, latent frames]`:
    /// what to draw z from when sampling.
    pub fn latent_shape(&self, batch: usize, frames: usize) -> [usize; 3] {
        [batch, self.latent_channels, Self::latent_frames(frames)]
    }

    /// Whether it reads a side input (the hand half's object trajectory).
    pub fn takes_side(&self) -> bool {
        self.side.is_some()
    }

    /// The posterior q(z | x, side, c) of the normalised data `x` `[batch, channels, frames]`
    /// with its side input `[batch, side, frames]` (`None` for a VAE without one) under the
    /// conditions `[batch, 7]`.
    pub fn encode(&self, x: Tensor<3>, side: Option<Tensor<3>>, condition: Tensor<2>) -> Posterior {
        let e = self.step_condition(&x, condition);
        let conv = |conv: &Conv1d, x| conv_frames(conv, x, self.edge_padding);
        let x = match side {
            Some(side) => Tensor::cat(vec![x, side], 1), // [batch, channels + side, L]
            None => x,
        };
        let h = self.level0.forward(conv(&self.input, x), e.clone()); // [batch, C, L]
        let h = self.level1.forward(conv(&self.down0, h), e); // [batch, 2C, L/2]
        let h = conv(&self.down1, h); // [batch, 2C, L/4]
        Posterior {
            mean: conv1d(&self.mean, h.clone()),         // [batch, Z, L/4]
            log_variance: conv1d(&self.log_variance, h), // [batch, Z, L/4]
        }
    }

    /// The normalised data `[batch, channels, frames]` the latent `z` `[batch, Z, latent
    /// frames]` decodes to, with the side input and conditions as for [`Vae1d::encode`].
    pub fn decode(
        &self,
        z: Tensor<3>,
        frames: usize,
        side: Option<Tensor<3>>,
        condition: Tensor<2>,
    ) -> Tensor<3> {
        let e = self.step_condition(&z, condition);
        let conv = |conv: &Conv1d, x| conv_frames(conv, x, self.edge_padding);
        let h = conv(&self.from_latent, z); // [batch, 2C, L/4]
        let h = self.middle.forward(h, e.clone()); // [batch, 2C, L/4]
        let h = conv(&self.up_conv1, upsample_frames(h, frames.div_ceil(2))); // [batch, 2C, L/2]
        let h = self.up1.forward(h, e.clone()); // [batch, 2C, L/2]
        let h = conv(&self.up_conv0, upsample_frames(h, frames)); // [batch, C, L]
        let h = match (&self.side, side) {
            (Some(project), Some(side)) => Tensor::cat(vec![h, conv(project, side)], 1), // [batch, 2C, L]
            _ => h,
        };
        let h = self.up0.forward(h, e); // [batch, C, L]
        conv(&self.output, silu(self.out_norm.forward(h))) // [batch, channels, L]
    }

    /// The embedding of the conditions at step 0 (a VAE has no steps), on `like`'s device.
    fn step_condition(&self, like: &Tensor<3>, condition: Tensor<2>) -> Tensor<2> {
        let batch = like.dims()[0];
        self.embedding.forward(&vec![0; batch], condition) // [batch, 4C]
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::action::Action;
    use crate::diffusion::{NoiseSource, condition_tensor, condition_vector};

    #[test]
    fn shapes_round_trip_for_odd_frame_counts_with_and_without_a_side_input() {
        let device = Device::flex();
        for (side_channels, frames) in [(0, 13), (5, 16), (5, 7)] {
            let model = Vae1dConfig::new(6)
                .with_side_channels(side_channels)
                .with_base_channels(8)
                .with_latent_channels(3)
                .init(&device);
            let mut noise = NoiseSource::new(1);
            let x: Tensor<3> = noise.gaussian([2, 6, frames], &device);
            let side =
                (side_channels > 0).then(|| noise.gaussian([2, side_channels, frames], &device));
            let c = condition_tensor(
                &[condition_vector(1.0, Some(Action::Move)).unwrap(); 2],
                &device,
            );
            let posterior = model.encode(x, side.clone(), c.clone());
            assert_eq!(posterior.mean.dims(), model.latent_shape(2, frames));
            assert_eq!(posterior.log_variance.dims(), model.latent_shape(2, frames));
            let y = model.decode(posterior.mean, frames, side, c);
            assert_eq!(y.dims(), [2, 6, frames]);
        }
    }

    #[test]
    fn the_decoder_follows_the_latent_the_side_input_and_the_condition() {
        let device = Device::flex();
        let model = Vae1dConfig::new(6)
            .with_side_channels(4)
            .with_base_channels(8)
            .with_latent_channels(3)
            .init(&device);
        let mut noise = NoiseSource::new(2);
        let z: Tensor<3> = noise.gaussian(model.latent_shape(1, 12), &device);
        let side: Tensor<3> = noise.gaussian([1, 4, 12], &device);
        let c = |mass| {
            condition_tensor(
                &[condition_vector(mass, Some(Action::Lift)).unwrap()],
                &device,
            )
        };
        let base = model.decode(z.clone(), 12, Some(side.clone()), c(1.0));
        for other in [
            model.decode(z.clone() * 2.0, 12, Some(side.clone()), c(1.0)),
            model.decode(z.clone(), 12, Some(side.clone() * 2.0), c(1.0)),
            model.decode(z, 12, Some(side), c(4.9)),
        ] {
            let change = (other - base.clone()).abs().max().into_scalar::<f32>();
            assert!(change > 1e-4, "output changed by only {change}");
        }
    }
}
