//! [`ResidualBlock2d`]: the 2D UNet's unit, [`ResidualBlock1d`](super::ResidualBlock1d) over
//! the frame × joint plane: two GroupNorm → SiLU → Conv2d(3 × 3) stages with the
//! step-and-condition embedding added between them as a per-channel shift, plus a 1 × 1
//! convolution on the shortcut when the width changes.
//!
//! A 3 × 3 kernel mixes three neighbouring frames and three neighbouring keypoints of the
//! MediaPipe order (a finger's consecutive joints, or the last joint of one finger and the
//! first of the next); wider relations come from the down-sampled levels.

use super::activation::silu;
use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{GroupNorm, GroupNormConfig, Linear, LinearConfig, PaddingConfig2d};
use burn::tensor::{Device, Tensor};

use super::seeded::SeededInit;

/// One residual block, `[batch, channels_in, frames, joints] → [batch, channels_out, frames,
/// joints]`.
#[derive(Module, Debug)]
pub struct ResidualBlock2d {
    /// Normalisation of the input.
    norm_in: GroupNorm,
    /// First convolution, `channels_in → channels_out`.
    conv_in: Conv2d,
    /// Projection of the embedding to a per-channel shift.
    embedding: Linear,
    /// Normalisation before the second convolution.
    norm_out: GroupNorm,
    /// Second convolution, `channels_out → channels_out`.
    conv_out: Conv2d,
    /// 1 × 1 convolution on the shortcut; `None` when the widths agree.
    shortcut: Option<Conv2d>,
}

/// A size-preserving 3 × 3 convolution (one sample of zero padding on each side of both
/// axes); `.with_stride([2, 2])` makes it the ⌈n/2⌉ down-sampling.
pub(crate) fn conv3x3(channels_in: usize, channels_out: usize) -> Conv2dConfig {
    Conv2dConfig::new([channels_in, channels_out], [3, 3])
        .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
}

impl ResidualBlock2d {
    /// Builds the block with seeded weights; `groups` must divide both widths (GroupNorm).
    pub(crate) fn new(
        channels_in: usize,
        channels_out: usize,
        embedding_dim: usize,
        groups: usize,
        init: &mut SeededInit,
        device: &Device,
    ) -> Self {
        let shortcut = (channels_in != channels_out).then(|| {
            init.conv2d(
                &Conv2dConfig::new([channels_in, channels_out], [1, 1]),
                device,
            )
        });
        Self {
            norm_in: GroupNormConfig::new(groups, channels_in).init(device),
            conv_in: init.conv2d(&conv3x3(channels_in, channels_out), device),
            embedding: init.linear(&LinearConfig::new(embedding_dim, channels_out), device),
            norm_out: GroupNormConfig::new(groups, channels_out).init(device),
            conv_out: init.conv2d(&conv3x3(channels_out, channels_out), device),
            shortcut,
        }
    }

    /// Applies the block to `x` `[batch, channels_in, frames, joints]` given the embedding
    /// `[batch, embedding_dim]` (F, J below: frames, joints).
    pub fn forward(&self, x: Tensor<4>, embedding: Tensor<2>) -> Tensor<4> {
        let h = self.conv_in.forward(silu(self.norm_in.forward(x.clone()))); // [batch, out, F, J]
        let shift = self.embedding.forward(silu(embedding)); // [batch, out]
        let [batch, channels] = shift.dims();
        let h = h + shift.reshape([batch, channels, 1, 1]); // [batch, out, F, J]
        let h = self.conv_out.forward(silu(self.norm_out.forward(h))); // [batch, out, F, J]
        let skip = match &self.shortcut {
            Some(conv) => conv.forward(x), // [batch, out, F, J]
            None => x,                     // [batch, out, F, J]
        };
        h + skip // [batch, out, F, J]
    }
}
