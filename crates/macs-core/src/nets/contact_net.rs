//! [`ConNet`]: per-vertex contact probabilities from hand keypoints, the object trajectory and
//! the condition (Sec. 3.2, supplementary B: "three 1D convolutional layers with ELU and a
//! sigmoid").
//!
//! ```text
//! [keypoints 126 | trajectory 21 | condition 7 on every frame] = 154 channels
//! conv k → H, ELU, conv k → H, ELU, per-frame linear → 2V          logits, left hand then right
//! ```
//!
//! The two hidden convolutions run over the frames with length-preserving zero padding, so
//! each frame's contacts see k − 1 frames around it per layer (5 frames, ⅙ s, for the default
//! k = 3): enough to tell an approaching hand from one that leaves. The output layer is a
//! per-frame readout (a `Linear` over the channels, i.e. a 1 × 1 convolution): it holds most
//! of the weights (2V outputs), and a kernel of 3 there would triple the size of the shipped
//! file and the cost of a step for context the hidden layers already have.
//!
//! # Cost of the default (H = 256, k = 3, V = 1336, 120 frames)
//!
//! 1.00 M parameters (checked by a test), 68 % of them in the output layer; 120 M
//! multiply–accumulates per clip forward, so a train step of batch 32 (forward + 2× backward) is
//! ≈ 11.5 GMAC, about 0.4 s at the 28 GMAC/s of `notes/compute-budget.md` (release build).

use burn::config::Config;
use burn::module::Module;
use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::nn::{Linear, LinearConfig, PaddingConfig1d};
use burn::tensor::activation::sigmoid;
use burn::tensor::{Device, Tensor};

use super::activation::elu;
use super::conv_matmul::conv1d;
use super::readback::floats;
use super::seeded::SeededInit;
use super::weights::{NetworkConfig, check_size};
use super::{CONTACT_INPUT_CHANNELS, ContactDataStats, NetError};

/// Everything that defines a ConNet besides its weights: the hand mesh it predicts for, its
/// size, the input normalisation and the loss weight it was trained with.
#[derive(Config, Debug)]
pub struct ConNetConfig {
    /// Vertices per hand mesh, V (from the training clips); the output has 2V channels.
    pub vertex_count: usize,
    /// The normalisation of the inputs (computed from the training clips).
    pub stats: ContactDataStats,
    /// Weight of the positive labels in the loss (see
    /// [`contact_positive_weight`](super::contact_positive_weight)). The forward pass does not
    /// use it; it is kept here so the saved config records the objective the weights were
    /// trained for, and a resumed run cannot continue another one.
    #[config(default = 1.0)]
    pub positive_weight: f64,
    /// Channels H of the two hidden layers.
    #[config(default = 256)]
    pub hidden_channels: usize,
    /// Kernel size of the two hidden convolutions (frames); the readout has kernel 1.
    #[config(default = 3)]
    pub kernel_size: usize,
    /// Seed of the initial weights: one config gives one network.
    #[config(default = 0)]
    pub seed: u64,
}

/// ConNet's contact predictor f(J, Φ, c) of Eq. 8.
#[derive(Module, Debug)]
pub struct ConNet {
    /// `154 → H`.
    input: Conv1d,
    /// `H → H`.
    hidden: Conv1d,
    /// `H → 2V`.
    output: Linear,
}

impl ConNetConfig {
    /// A convolution of this config's kernel with zero padding that keeps the frame count:
    /// (k − 1)/2 frames before and k/2 after (so even kernels work too, one frame lopsided).
    fn conv(&self, channels_in: usize, channels_out: usize) -> Conv1dConfig {
        let k = self.kernel_size;
        Conv1dConfig::new(channels_in, channels_out, k)
            .with_padding(PaddingConfig1d::Explicit((k - 1) / 2, k / 2))
    }

    /// Builds the network on `device` (an autodiff device to train it) with seeded weights.
    ///
    /// # Panics
    ///
    /// When `kernel_size` is 0 (a programming error in a config, not a data error).
    ///
    /// # Example
    ///
    /// ```
    /// use burn::tensor::{Device, Tensor};
    /// use macs_core::diffusion::{condition_tensor, condition_vector};
    /// use macs_core::nets::{ConNetConfig, ContactDataStats};
    ///
    /// let device = Device::flex();
    /// let model = ConNetConfig::new(10, ContactDataStats::IDENTITY)
    ///     .with_hidden_channels(16)
    ///     .init(&device);
    /// let keypoints = Tensor::<3>::zeros([1, 126, 12], &device);
    /// let trajectory = Tensor::<3>::zeros([1, 21, 12], &device);
    /// let condition = condition_tensor(&[condition_vector(2.0, None)?], &device);
    /// let p = model.probabilities(keypoints, trajectory, condition);
    /// assert_eq!(p.dims(), [1, 20, 12]);
    /// # Ok::<(), macs_core::diffusion::DiffusionError>(())
    /// ```
    pub fn init(&self, device: &Device) -> ConNet {
        let (h, mut init) = (self.hidden_channels, SeededInit::new(self.seed));
        ConNet {
            input: init.conv1d(&self.conv(CONTACT_INPUT_CHANNELS, h), device),
            hidden: init.conv1d(&self.conv(h, h), device),
            output: init.linear(&LinearConfig::new(h, 2 * self.vertex_count), device),
        }
    }
}

impl ConNet {
    /// Contact logits `[batch, 2V, frames]` (left hand's V vertices, then the right's) for
    /// normalised `keypoints` `[batch, 126, frames]` and `trajectory` `[batch, 21, frames]`
    /// (see [`ContactDataStats`]) under the conditions `condition` `[batch, 7]`.
    pub fn forward(
        &self,
        keypoints: Tensor<3>,
        trajectory: Tensor<3>,
        condition: Tensor<2>,
    ) -> Tensor<3> {
        let frames = keypoints.dims()[2];
        let condition = condition.unsqueeze_dim::<3>(2).repeat_dim(2, frames); // [batch, 7, frames]
        let x = Tensor::cat(vec![keypoints, trajectory, condition], 1); // [batch, 154, frames]
        let h = elu(conv1d(&self.input, x)); // [batch, H, frames]
        let h = elu(conv1d(&self.hidden, h)); // [batch, H, frames]
        let h = h.swap_dims(1, 2); // [batch, frames, H]
        self.output.forward(h).swap_dims(1, 2) // [batch, 2V, frames]
    }

    /// Contact probabilities b `[batch, 2V, frames]`: the sigmoid of [`ConNet::forward`].
    pub fn probabilities(
        &self,
        keypoints: Tensor<3>,
        trajectory: Tensor<3>,
        condition: Tensor<2>,
    ) -> Tensor<3> {
        sigmoid(self.forward(keypoints, trajectory, condition)) // [batch, 2V, frames]
    }
}

/// Probabilities `[batch, 2V, frames]` regrouped per item, per frame, as `[left, right]` lists
/// of V values: the layout the fitter takes (`macs_fit`'s `contact_probabilities`).
///
/// # Errors
///
/// [`NetError::ShapeMismatch`] when the channel count is odd, [`NetError::TensorData`] when
/// the values cannot be read back.
pub fn frame_probabilities(probabilities: Tensor<3>) -> Result<Vec<Vec<[Vec<f32>; 2]>>, NetError> {
    let [batch, channels, frames] = probabilities.dims();
    if channels % 2 != 0 {
        let got = vec![batch, channels, frames];
        let expected = "[batch, 2V, frames]";
        return Err(NetError::ShapeMismatch { expected, got });
    }
    let v = channels / 2;
    let values = floats(probabilities)?;
    let hand = |b: usize, f: usize, side: usize| -> Vec<f32> {
        (0..v)
            .map(|k| values[(b * channels + side * v + k) * frames + f])
            .collect()
    };
    Ok((0..batch)
        .map(|b| {
            (0..frames)
                .map(|f| [hand(b, f, 0), hand(b, f, 1)])
                .collect()
        })
        .collect())
}

impl NetworkConfig for ConNetConfig {
    fn check(&self) -> Result<(), String> {
        self.stats.check()?;
        check_size("vertex_count", self.vertex_count, 10_000)?;
        check_size("hidden_channels", self.hidden_channels, 1024)?;
        check_size("kernel_size", self.kernel_size, 31)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::module::Module;
    use burn::store::ModuleRecord;

    use super::super::test_support::tiny_clips;
    use super::super::{ContactBatch, contact_batch};
    use super::*;

    fn config(clips: &[crate::data::Clip]) -> ConNetConfig {
        let stats = ContactDataStats::from_clips(clips).unwrap();
        ConNetConfig::new(4, stats).with_hidden_channels(16)
    }

    fn run(model: &ConNet, batch: &ContactBatch) -> Tensor<3> {
        let b = batch.clone();
        model.forward(b.keypoints, b.trajectory, b.condition)
    }

    #[test]
    fn shapes_kernels_and_seeds() {
        let device = Device::flex();
        let clips = tiny_clips(2, 9);
        let batch = contact_batch(&clips, &config(&clips).stats, 4, &device).unwrap();
        for k in [1, 3, 4, 5] {
            let model = config(&clips).with_kernel_size(k).init(&device);
            assert_eq!(run(&model, &batch).dims(), [2, 8, 9], "kernel {k}");
        }
        let a = run(&config(&clips).init(&device), &batch).into_data();
        let b = run(&config(&clips).init(&device), &batch).into_data();
        assert_eq!(a, b);
        let other = config(&clips).with_seed(1).init(&device);
        assert_ne!(a, run(&other, &batch).into_data());
        // The paper's sigmoid, and the fitter's layout of it.
        let model = config(&clips).init(&device);
        let b = batch.clone();
        let p = model.probabilities(b.keypoints, b.trajectory, b.condition);
        let logits = floats(run(&model, &batch)).unwrap();
        let per_frame = frame_probabilities(p).unwrap();
        assert_eq!((per_frame.len(), per_frame[1].len()), (2, 9));
        let (item, frame, vertex) = (1, 7, 2);
        let logit = logits[(item * 8 + 4 + vertex) * 9 + frame];
        let expected = 1.0 / (1.0 + (-logit).exp());
        assert!((per_frame[item][frame][1][vertex] - expected).abs() < 1e-6);
    }

    #[test]
    fn weights_round_trip_bit_exactly_through_burnpack_bytes() {
        let device = Device::flex();
        let clips = tiny_clips(2, 8);
        let batch = contact_batch(&clips, &config(&clips).stats, 4, &device).unwrap();
        let model = config(&clips).init(&device);
        let bytes = model.clone().into_record().into_bytes().unwrap();
        let other = config(&clips).with_seed(9).init(&device);
        let loaded = other.load_record(ModuleRecord::from_bytes(bytes).unwrap());
        assert_eq!(
            run(&model, &batch).into_data(),
            run(&loaded, &batch).into_data()
        );
        let paper = ConNetConfig::new(1336, ContactDataStats::IDENTITY).init(&device);
        assert_eq!(paper.num_params(), 1_002_096);
        let json = serde_json::to_string(&config(&clips)).unwrap();
        let back: ConNetConfig = serde_json::from_str(&json).unwrap();
        assert_eq!(back.stats, config(&clips).stats);
    }
}
