//! [`UNet2d`]: HandDiff's UNet (supplementary B: "four sets of 2D convolutional residual
//! blocks for the encoder and decoder"), over `[batch, channels, frames, joints]`.
//!
//! Layout with base width C, for the 120-frame clips and 42 keypoints of the dataset; level i
//! has width wᵢ = C, 2C, 2C, 4C:
//!
//! ```text
//! in conv 3×3 → C                                                      @120×42
//! level 0: ResBlock C→C ───────────────────────────── skip 0 ─────┐     @120×42
//! down 3×3 stride 2 → C                                           │     @60×21
//! level 1: ResBlock C→2C ─────────────────────── skip 1 ──┐       │     @60×21
//! down → 2C                                               │       │     @30×11
//! level 2: ResBlock 2C→2C ───────────────── skip 2 ──┐    │       │     @30×11
//! down → 2C                                          │    │       │     @15×6
//! level 3: ResBlock 2C→4C ─────────── skip 3 ──┐     │    │       │     @15×6
//! down → 4C                                    │     │    │       │     @8×3
//! middle: ResBlock 4C→4C                       │     │    │       │     @8×3
//! nearest ×2, conv 3×3 → 4C, concat ───────────┘     │    │       │     @15×6
//! up 3: ResBlock 8C→4C; nearest ×2, conv → 2C, concat┘    │       │     @30×11
//! up 2: ResBlock 4C→2C; nearest ×2, conv → 2C, concat ────┘       │     @60×21
//! up 1: ResBlock 4C→2C; nearest ×2, conv → C, concat ─────────────┘     @120×42
//! up 0: ResBlock 2C→C; GroupNorm, SiLU, out conv 3×3 → channels_out
//! ```
//!
//! Every block adds a projection of one step-and-condition embedding (width 4C, see
//! [`StepConditionEmbedding`]), computed once per forward pass. Any frame and joint count
//! works: a stride-2 convolution gives ⌈n/2⌉ and the up-sampled tensor is cut back to its
//! skip's size (`upsample_to`).
//!
//! # Cost of the default (C = 16, 24 channels in, 3 out, 120 frames × 42 joints)
//!
//! 221 M multiply–accumulates per sample forward in the convolutions
//! ([`UNet2dConfig::conv_macs`]; norms, activations and the embedding come on top), so a train
//! step (forward + 2× backward) of batch 32 is ≈ 21 GMAC, 0.52 M parameters (both checked by a
//! test). Four fifths of the MACs are at the two finest levels (5 040 and 1 260 positions),
//! which is why the widths grow only at the coarse ones.
//!
//! Measured (release, flex, 2 cores shared with another release build, `benches/
//! hand_train_step.rs`): 4.8 s per train step at batch 32 × 120 frames, ≈ 4.4 GMAC/s, six
//! times slower than `notes/compute-budget.md` plans from 64-channel layers: with 16 channels
//! the convolutions' matrix products are too narrow to run at speed (one 16 → 16 convolution
//! at this size measured 1.9 GMAC/s forward). That is some 750 steps per hour, against ≈ 1 750
//! for the temporal 1D UNet at C = 128 under the same load.

use super::activation::silu;
use burn::config::Config;
use burn::module::Module;
use burn::nn::conv::Conv2d;
use burn::nn::{GroupNorm, GroupNormConfig};
use burn::tensor::{Device, Tensor};

use super::embedding::StepConditionEmbedding;
use super::residual2d::{ResidualBlock2d, conv3x3};
use super::seeded::SeededInit;
use super::upsample::upsample_to;

/// Width of each level in units of the base width C (the middle keeps the last).
const LEVEL_WIDTHS: [usize; 4] = [1, 2, 2, 4];

/// How to build a [`UNet2d`].
#[derive(Config, Debug)]
pub struct UNet2dConfig {
    /// Channels per (frame, joint) of the input (24 for HandDiff: xyz and the trajectory).
    pub channels_in: usize,
    /// Channels per (frame, joint) of the output (3: the predicted noise ε̂ of x, y, z).
    pub channels_out: usize,
    /// Width C of level 0; the levels are C, 2C, 2C, 4C. Must be a multiple of `norm_groups`.
    #[config(default = 16)]
    pub base_channels: usize,
    /// Groups of every GroupNorm.
    #[config(default = 8)]
    pub norm_groups: usize,
    /// Seed of the initial weights: one config gives one network.
    #[config(default = 0)]
    pub seed: u64,
}

/// The 2D UNet; see the module docs for its layout.
#[derive(Module, Debug)]
pub struct UNet2d {
    embedding: StepConditionEmbedding,
    input: Conv2d,
    /// The encoder's residual block of each level, finest first.
    levels: Vec<ResidualBlock2d>,
    /// The stride-2 convolution after each level.
    downs: Vec<Conv2d>,
    middle: ResidualBlock2d,
    /// The convolution after each level's up-sampling, to that level's width (finest first).
    up_convs: Vec<Conv2d>,
    /// The decoder's residual block of each level, on the concatenation with its skip.
    ups: Vec<ResidualBlock2d>,
    out_norm: GroupNorm,
    output: Conv2d,
}

impl UNet2dConfig {
    /// The width of each level, C·[`LEVEL_WIDTHS`].
    fn widths(&self) -> [usize; 4] {
        LEVEL_WIDTHS.map(|w| w * self.base_channels)
    }

    /// Builds the network on `device` with weights drawn from `self.seed`.
    ///
    /// # Panics
    ///
    /// When `norm_groups` does not divide `base_channels` (Burn's GroupNorm check): a
    /// programming error in a config, not a data error.
    pub fn init(&self, device: &Device) -> UNet2d {
        let (c, g) = (self.base_channels, self.norm_groups);
        let e = 4 * c;
        let widths = self.widths();
        let deepest = widths[widths.len() - 1];
        let mut init = SeededInit::new(self.seed);
        let block = |i, o, init: &mut SeededInit| ResidualBlock2d::new(i, o, e, g, init, device);
        let embedding = StepConditionEmbedding::new(c, e, &mut init, device);
        let input = init.conv2d(&conv3x3(self.channels_in, c), device);
        let (mut levels, mut downs) = (Vec::new(), Vec::new());
        let mut previous = c;
        for &w in &widths {
            levels.push(block(previous, w, &mut init));
            downs.push(init.conv2d(&conv3x3(w, w).with_stride([2, 2]), device));
            previous = w;
        }
        let middle = block(deepest, deepest, &mut init);
        let (mut up_convs, mut ups) = (Vec::new(), Vec::new());
        for (level, &w) in widths.iter().enumerate() {
            let below = widths.get(level + 1).copied().unwrap_or(deepest);
            up_convs.push(init.conv2d(&conv3x3(below, w), device));
            ups.push(block(2 * w, w, &mut init));
        }
        UNet2d {
            embedding,
            input,
            levels,
            downs,
            middle,
            up_convs,
            ups,
            out_norm: GroupNormConfig::new(g, c).init(device),
            output: init.conv2d(&conv3x3(c, self.channels_out), device),
        }
    }

    /// Multiply–accumulates of the convolutions for one sample of `frames` × `joints`, forward:
    /// what the training and sampling time scales with.
    pub fn conv_macs(&self, frames: usize, joints: usize) -> u64 {
        let widths = self.widths().map(|w| w as u64);
        let c = self.base_channels as u64;
        let deepest = widths[widths.len() - 1];
        // Positions (frames × joints) of level 0…4, the last the middle's.
        let mut size = (frames as u64, joints as u64);
        let positions: Vec<u64> = (0..=widths.len())
            .map(|_| {
                let here = size.0 * size.1;
                size = (size.0.div_ceil(2), size.1.div_ceil(2));
                here
            })
            .collect();
        let conv = |k: u64, i: u64, o: u64, p: u64| k * i * o * p;
        let block = |i: u64, o: u64, p: u64| {
            conv(9, i, o, p) + conv(9, o, o, p) + if i == o { 0 } else { conv(1, i, o, p) }
        };
        let mut macs = conv(9, self.channels_in as u64, c, positions[0]);
        let mut previous = c;
        for (level, &w) in widths.iter().enumerate() {
            let below = widths.get(level + 1).copied().unwrap_or(deepest);
            macs += block(previous, w, positions[level]) // encoder block
                + conv(9, w, w, positions[level + 1]) // down-sampling
                + conv(9, below, w, positions[level]) // after up-sampling
                + block(2 * w, w, positions[level]); // decoder block
            previous = w;
        }
        macs + block(deepest, deepest, positions[widths.len()])
            + conv(9, c, self.channels_out as u64, positions[0])
    }
}

impl UNet2d {
    /// Maps `x` `[batch, channels_in, frames, joints]` at the 0-based steps `t` (one per item)
    /// under the conditions `[batch, 7]` to `[batch, channels_out, frames, joints]`.
    pub fn forward(&self, x: Tensor<4>, t: &[usize], condition: Tensor<2>) -> Tensor<4> {
        let e = self.embedding.forward(t, condition); // [batch, 4C]
        let mut h = self.input.forward(x); // [batch, C, F, J]
        let mut skips = Vec::with_capacity(self.levels.len());
        for (block, down) in self.levels.iter().zip(&self.downs) {
            let skip = block.forward(h, e.clone()); // [batch, wᵢ, Fᵢ, Jᵢ]
            h = down.forward(skip.clone()); // [batch, wᵢ, Fᵢ₊₁, Jᵢ₊₁]
            skips.push(skip);
        }
        let mut h = self.middle.forward(h, e.clone()); // [batch, 4C, F₄, J₄]
        let decoder = self.up_convs.iter().zip(&self.ups).zip(skips);
        for ((up_conv, block), skip) in decoder.rev() {
            let up = up_conv.forward(upsample_to(h, &skip)); // [batch, wᵢ, Fᵢ, Jᵢ]
            h = block.forward(Tensor::cat(vec![up, skip], 1), e.clone()); // [batch, wᵢ, Fᵢ, Jᵢ]
        }
        self.output.forward(silu(self.out_norm.forward(h))) // [batch, channels_out, F, J]
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::diffusion::{NoiseSource, condition_tensor, condition_vector};

    #[test]
    fn output_has_the_input_size_for_even_and_odd_sizes() {
        let device = Device::flex();
        let model = UNet2dConfig::new(5, 3).with_base_channels(8).init(&device);
        for (frames, joints) in [(16, 42), (13, 42), (3, 7), (1, 1)] {
            let x: Tensor<4> = NoiseSource::new(1).gaussian([2, 5, frames, joints], &device);
            let c = condition_tensor(&[condition_vector(1.0, None).unwrap(); 2], &device);
            let dims = model.forward(x, &[0, 40], c).dims();
            assert_eq!(dims, [2, 3, frames, joints]);
        }
    }

    #[test]
    fn the_default_costs_what_the_docs_say() {
        let default = UNet2dConfig::new(24, 3);
        assert_eq!(default.conv_macs(120, 42), 221_115_648);
        assert_eq!(default.init(&Device::flex()).num_params(), 516_179);
    }
}
