//! [`UNet1d`]: the temporal UNet of TrajDiff (supplementary B: "two sets of residual blocks of
//! 1D convolution layers"), over `[batch, channels, frames]`.
//!
//! Layout with base width C (frames for the 120-frame clips of the dataset):
//!
//! ```text
//! in conv k3 → C                                              @120
//! level 0: ResBlock C→C ──────────────── skip 0 ─────┐        @120
//! down conv k3 stride 2 → C                          │        @60
//! level 1: ResBlock C→2C ─────── skip 1 ──┐          │        @60
//! down conv k3 stride 2 → 2C              │          │        @30
//! middle: ResBlock 2C→2C                  │          │        @30
//! nearest ×2, conv k3 → 2C, concat ───────┘          │        @60
//! up 1: ResBlock 4C→2C                               │        @60
//! nearest ×2, conv k3 → C, concat ───────────────────┘        @120
//! up 0: ResBlock 2C→C; GroupNorm, SiLU, out conv k3 → channels_out
//! ```
//!
//! Every block adds a projection of one step-and-condition embedding (width 4C, see
//! [`StepConditionEmbedding`]). Any frame count works: a stride-2 convolution gives ⌈L/2⌉
//! frames and the upsampled tensor is cut back to its skip's length.
//!
//! # Cost of the default (C = 64, 21 channels in and out, 120 frames)
//!
//! 36.1 M multiply–accumulates per sample forward in the convolutions ([`UNet1dConfig::
//! conv_macs`]; norms, activations and the embedding are < 1 % on top), so a train step
//! (forward + 2× backward) of batch 32 is ≈ 3.5 GMAC: ≈ 0.12 s at the 28 GMAC/s measured in
//! `notes/compute-budget.md`, some 25 000 steps per hour. 0.79 M parameters (checked by a
//! test). C = 128 is 4× the MACs (≈ 0.5 s per step, 7 000 steps per hour), the size the
//! budget note plans for hand motion; a trajectory is 21 numbers per frame, so 64 is the
//! default.
//!
//! Measured (dev profile, flex, 2 cores, `train::tests::time_a_default_train_step`, with other
//! tests and a background build running): 1.06 s per train step at batch 32 × 120 frames,
//! about 9× the MAC estimate; norms, element-wise ops and autodiff bookkeeping dominate at this
//! width. Measure a release build before sizing a run.

use super::activation::silu;
use burn::config::Config;
use burn::module::Module;
use burn::nn::conv::Conv1d;
use burn::nn::{GroupNorm, GroupNormConfig};
use burn::tensor::{Device, Tensor};

use super::embedding::StepConditionEmbedding;
use super::residual1d::{BlockConditioning, FramePadding, ResidualBlock1d, conv_frames, conv3};
use super::seeded::SeededInit;
use super::upsample::upsample_to;

/// How to build a [`UNet1d`].
#[derive(Config, Debug)]
pub struct UNet1dConfig {
    /// Channels per frame of the input (21 for TrajDiff).
    pub channels_in: usize,
    /// Channels per frame of the output (21: the predicted noise ε̂).
    pub channels_out: usize,
    /// Width C of level 0; level 1 and the middle are 2C. Must be a multiple of `norm_groups`.
    #[config(default = 64)]
    pub base_channels: usize,
    /// Groups of every GroupNorm.
    #[config(default = 8)]
    pub norm_groups: usize,
    /// Seed of the initial weights: one config gives one network.
    #[config(default = 0)]
    pub seed: u64,
    /// What the convolutions see beyond the clip's ends.
    #[config(default = "FramePadding::Zeros")]
    pub frame_padding: FramePadding,
    /// How each residual block takes the step-and-condition embedding.
    #[config(default = "BlockConditioning::Shift")]
    pub block_conditioning: BlockConditioning,
}

/// The 1D UNet; see the module docs for its layout.
#[derive(Module, Debug)]
pub struct UNet1d {
    embedding: StepConditionEmbedding,
    input: Conv1d,
    level0: ResidualBlock1d,
    down0: Conv1d,
    level1: ResidualBlock1d,
    down1: Conv1d,
    middle: ResidualBlock1d,
    up_conv1: Conv1d,
    up1: ResidualBlock1d,
    up_conv0: Conv1d,
    up0: ResidualBlock1d,
    out_norm: GroupNorm,
    output: Conv1d,
    edge_padding: bool,
}

impl UNet1dConfig {
    /// Builds the network on `device` with weights drawn from `self.seed`.
    ///
    /// # Panics
    ///
    /// When `norm_groups` does not divide `base_channels` (Burn's GroupNorm check): a
    /// programming error in a config, not a data error.
    pub fn init(&self, device: &Device) -> UNet1d {
        let c = self.base_channels;
        let (g, e) = (self.norm_groups, 4 * c);
        let mut init = SeededInit::new(self.seed);
        let p = self.frame_padding;
        let layout = (p, self.block_conditioning);
        let block =
            |i, o, init: &mut SeededInit| ResidualBlock1d::new((i, o), e, g, layout, init, device);
        let down = |i: usize, o: usize| conv3(i, o, p).with_stride(2);
        UNet1d {
            embedding: StepConditionEmbedding::new(c, e, &mut init, device),
            input: init.conv1d(&conv3(self.channels_in, c, p), device),
            level0: block(c, c, &mut init),
            down0: init.conv1d(&down(c, c), device),
            level1: block(c, 2 * c, &mut init),
            down1: init.conv1d(&down(2 * c, 2 * c), device),
            middle: block(2 * c, 2 * c, &mut init),
            up_conv1: init.conv1d(&conv3(2 * c, 2 * c, p), device),
            up1: block(4 * c, 2 * c, &mut init),
            up_conv0: init.conv1d(&conv3(2 * c, c, p), device),
            up0: block(2 * c, c, &mut init),
            out_norm: GroupNormConfig::new(g, c).init(device),
            output: init.conv1d(&conv3(c, self.channels_out, p), device),
            edge_padding: p == FramePadding::Edge,
        }
    }

    /// Multiply–accumulates of the convolutions for one sample of `frames` frames, forward:
    /// what the training and sampling time scales with.
    pub fn conv_macs(&self, frames: usize) -> u64 {
        let c = self.base_channels as u64;
        let l0 = frames as u64;
        let l1 = l0.div_ceil(2);
        let l2 = l1.div_ceil(2);
        let conv = |k: u64, i: u64, o: u64, l: u64| k * i * o * l;
        let block = |i: u64, o: u64, l: u64| {
            conv(3, i, o, l) + conv(3, o, o, l) + if i == o { 0 } else { conv(1, i, o, l) }
        };
        conv(3, self.channels_in as u64, c, l0)
            + block(c, c, l0)
            + conv(3, c, c, l1)
            + block(c, 2 * c, l1)
            + conv(3, 2 * c, 2 * c, l2)
            + block(2 * c, 2 * c, l2)
            + conv(3, 2 * c, 2 * c, l1)
            + block(4 * c, 2 * c, l1)
            + conv(3, 2 * c, c, l0)
            + block(2 * c, c, l0)
            + conv(3, c, self.channels_out as u64, l0)
    }
}

impl UNet1d {
    /// Maps `x` `[batch, channels_in, frames]` at the 0-based steps `t` (one per item) under
    /// the conditions `[batch, 7]` to `[batch, channels_out, frames]`.
    pub fn forward(&self, x: Tensor<3>, t: &[usize], condition: Tensor<2>) -> Tensor<3> {
        let edge = self.edge_padding;
        let conv = |conv: &Conv1d, x| conv_frames(conv, x, edge);
        let e = self.embedding.forward(t, condition); // [batch, 4C]
        let h = conv(&self.input, x); // [batch, C, L]
        let skip0 = self.level0.forward(h, e.clone()); // [batch, C, L]
        let h = conv(&self.down0, skip0.clone()); // [batch, C, L/2]
        let skip1 = self.level1.forward(h, e.clone()); // [batch, 2C, L/2]
        let h = conv(&self.down1, skip1.clone()); // [batch, 2C, L/4]
        let h = self.middle.forward(h, e.clone()); // [batch, 2C, L/4]
        let h = conv(&self.up_conv1, upsample_to(h, &skip1)); // [batch, 2C, L/2]
        let h = Tensor::cat(vec![h, skip1], 1); // [batch, 4C, L/2]
        let h = self.up1.forward(h, e.clone()); // [batch, 2C, L/2]
        let h = conv(&self.up_conv0, upsample_to(h, &skip0)); // [batch, C, L]
        let h = Tensor::cat(vec![h, skip0], 1); // [batch, 2C, L]
        let h = self.up0.forward(h, e); // [batch, C, L]
        conv(&self.output, silu(self.out_norm.forward(h))) // [batch, channels_out, L]
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::tensor::Device;

    use super::*;
    use crate::action::Action;
    use crate::diffusion::{NoiseSource, condition_tensor, condition_vector};

    fn tiny(device: &Device) -> UNet1d {
        UNet1dConfig::new(21, 21).with_base_channels(8).init(device)
    }

    #[test]
    fn output_has_the_input_shape_for_even_and_odd_frame_counts() {
        let device = Device::flex();
        let model = tiny(&device);
        for frames in [16, 13, 4] {
            let x: Tensor<3> = NoiseSource::new(1).gaussian([2, 21, frames], &device);
            let c = condition_tensor(&[condition_vector(1.0, None).unwrap(); 2], &device);
            assert_eq!(model.forward(x, &[0, 40], c).dims(), [2, 21, frames]);
        }
    }

    #[test]
    fn different_conditions_and_steps_give_different_outputs() {
        let device = Device::flex();
        let model = tiny(&device);
        let x: Tensor<3> = NoiseSource::new(2).gaussian([1, 21, 16], &device);
        let run = |mass, action, t| {
            let c = condition_tensor(&[condition_vector(mass, action).unwrap()], &device);
            model.forward(x.clone(), &[t], c)
        };
        let base = run(0.175, Some(Action::Lift), 10);
        for other in [
            run(4.9, Some(Action::Lift), 10),
            run(0.175, Some(Action::Throw), 10),
            run(0.175, Some(Action::Lift), 30),
        ] {
            let change = (other - base.clone()).abs().max().into_scalar::<f32>();
            assert!(change > 1e-4, "output changed by only {change}");
        }
        // Same inputs, same bits: the forward pass is deterministic.
        let again = run(0.175, Some(Action::Lift), 10);
        assert_eq!(again.into_data(), base.into_data());
    }

    #[test]
    fn one_config_gives_one_network_and_the_documented_cost() {
        let device = Device::flex();
        let x: Tensor<3> = NoiseSource::new(3).gaussian([1, 21, 8], &device);
        let c = condition_tensor(&[condition_vector(2.0, None).unwrap()], &device);
        let a = tiny(&device).forward(x.clone(), &[5], c.clone());
        let b = tiny(&device).forward(x.clone(), &[5], c.clone());
        assert_eq!(a.clone().into_data(), b.into_data());
        let other = UNet1dConfig::new(21, 21).with_base_channels(8).with_seed(1);
        assert_ne!(
            a.into_data(),
            other.init(&device).forward(x, &[5], c).into_data()
        );

        let default = UNet1dConfig::new(21, 21);
        assert_eq!(default.conv_macs(120), 36_111_360);
        assert_eq!(default.init(&device).num_params(), 793_621);
        let edge = default.clone().with_frame_padding(FramePadding::Edge);
        assert_eq!(
            edge.init(&device).num_params(),
            793_621,
            "padding adds no weights"
        );
        // The gain doubles each block's projection of the 4C-wide embedding: 5 blocks of
        // C, 2C, 2C, 2C and C outputs, so 8C (4C + 1) more weights; the PyTorch twin in
        // bench/torch_reference.py counts the same 925 205.
        let gained = edge.with_block_conditioning(BlockConditioning::ScaleShift);
        assert_eq!(gained.init(&device).num_params(), 793_621 + 512 * 257);
    }

    #[test]
    fn edge_padding_keeps_a_motionless_input_motionless_up_to_the_ends() {
        // A clip that does not change over time has nothing at its ends that differs from its
        // middle — unless the padding invents it. Edge padding must keep every output frame
        // equal; zero padding makes the ends differ.
        let device = Device::flex();
        let spread = |padding| {
            let model = UNet1dConfig::new(4, 4)
                .with_base_channels(8)
                .with_frame_padding(padding)
                .init(&device);
            let x = Tensor::<1>::from_floats([0.7, -1.2, 0.3, 2.0], &device)
                .reshape([1, 4, 1])
                .repeat_dim(2, 12); // [1, 4, 12]
            let c = condition_tensor(&[condition_vector(1.0, None).unwrap()], &device);
            let y = model.forward(x, &[20], c); // [1, 4, 12]
            let first = y.clone().narrow(2, 0, 1);
            (y - first).abs().max().into_scalar::<f32>()
        };
        assert!(
            spread(FramePadding::Edge) < 1e-5,
            "{}",
            spread(FramePadding::Edge)
        );
        assert!(
            spread(FramePadding::Zeros) > 1e-3,
            "{}",
            spread(FramePadding::Zeros)
        );
    }
}
