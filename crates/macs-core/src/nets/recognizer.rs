//! [`Recognizer`]: the measuring instrument of the evaluation, a small network that recognises
//! the action of a whole motion and estimates the mass it shows, trained on ground truth only.
//!
//! Diversity and multimodality (the paper's Table 1) are distances between motion features, and
//! Guo et al. take those features from an action-recognition network; the mass probe that stands
//! in for the user study needs a judge of "which looks heavier". One architecture serves both: a
//! temporal convolution stack, a mean over time, and a feature layer with two heads.
//!
//! ```text
//! input [batch, channels, frames]  (hands 126 | trajectory 21 | both 147, see RecognizerInput)
//! conv k5 → H, ELU               @frames
//! conv k5 stride 2 → H, ELU      @frames/2
//! conv k5 stride 2 → 2H, ELU     @frames/4
//! mean over frames → linear 2H → F, ELU           = the features
//! heads: linear F → 6 (action logits), linear F → 1 (log₁₀ mass, the condition's mass feature)
//! ```
//!
//! The inputs are normalised as ConNet's ([`ContactDataStats`]): object-relative keypoints over
//! one scale, the trajectory as TrajDiff's. The mean over time makes the features independent of
//! the clip length and of where in the clip an event happens, which is what a recogniser of
//! "throw" or "lift" should be.

use burn::config::Config;
use burn::module::Module;
use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::nn::{Linear, LinearConfig, PaddingConfig1d};
use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};

use super::activation::elu;
use super::conv_matmul::conv1d;
use super::seeded::SeededInit;
use super::weights::{NetworkConfig, check_size};
use super::{ContactDataStats, KEYPOINT_CHANNELS, TRAJ_CHANNELS};
use crate::action::ACTION_COUNT;

/// What a [`Recognizer`] looks at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RecognizerInput {
    /// Both hands' 42 keypoints relative to the object (126 channels): the features of the
    /// hand-synthesis columns of Table 1.
    Hands,
    /// The object trajectory's 21 channels: the trajectory-synthesis columns.
    Trajectory,
    /// Both (147 channels): the mass probe, which judges a whole motion as a viewer would.
    Both,
}

impl RecognizerInput {
    /// All three, in the order the CLI trains them.
    pub const ALL: [RecognizerInput; 3] = [
        RecognizerInput::Hands,
        RecognizerInput::Trajectory,
        RecognizerInput::Both,
    ];

    /// Input channels per frame.
    pub fn channels(self) -> usize {
        match self {
            RecognizerInput::Hands => KEYPOINT_CHANNELS,
            RecognizerInput::Trajectory => TRAJ_CHANNELS,
            RecognizerInput::Both => KEYPOINT_CHANNELS + TRAJ_CHANNELS,
        }
    }

    /// The name of the trained network (its folder among the weights).
    pub fn network_name(self) -> &'static str {
        match self {
            RecognizerInput::Hands => "recognizer_hands",
            RecognizerInput::Trajectory => "recognizer_trajectory",
            RecognizerInput::Both => "recognizer_motion",
        }
    }
}

/// Everything that defines a [`Recognizer`] besides its weights.
#[derive(Config, Debug)]
pub struct RecognizerConfig {
    /// What the network sees.
    pub input: RecognizerInput,
    /// The normalisation of the inputs (computed from the training clips).
    pub stats: ContactDataStats,
    /// Channels H of the first two convolutions; the third has 2H.
    #[config(default = 64)]
    pub hidden_channels: usize,
    /// Length F of the feature vector.
    #[config(default = 64)]
    pub feature_dim: usize,
    /// Weight of the mass head's squared error against the action cross-entropy. The forward
    /// pass does not use it; the saved config records the objective the weights were trained
    /// for.
    #[config(default = 1.0)]
    pub mass_weight: f64,
    /// Seed of the initial weights.
    #[config(default = 0)]
    pub seed: u64,
}

/// What a [`Recognizer`] makes of a batch of motions.
#[derive(Debug, Clone)]
pub struct Recognition {
    /// `[batch, F]`: the motion features (Table 1's distances are between these).
    pub features: Tensor<2>,
    /// `[batch, 6]`: unnormalised action scores, in [`Action::ALL`](crate::action::Action::ALL)
    /// order.
    pub action_logits: Tensor<2>,
    /// `[batch]`: the estimated mass feature, log₁₀(mass / 1 kg).
    pub log10_mass: Tensor<1>,
}

/// The recogniser; see the module docs for its layout.
#[derive(Module, Debug)]
pub struct Recognizer {
    first: Conv1d,
    second: Conv1d,
    third: Conv1d,
    features: Linear,
    action: Linear,
    mass: Linear,
    sees_hands: bool,
    sees_trajectory: bool,
}

impl RecognizerConfig {
    /// Builds the network on `device` (an autodiff device to train it) with seeded weights.
    ///
    /// # Example
    ///
    /// ```
    /// use burn::tensor::{Device, Tensor};
    /// use macs_core::nets::{ContactDataStats, RecognizerConfig, RecognizerInput};
    ///
    /// let device = Device::flex();
    /// let config = RecognizerConfig::new(RecognizerInput::Both, ContactDataStats::IDENTITY)
    ///     .with_hidden_channels(8)
    ///     .with_feature_dim(4);
    /// let model = config.init(&device);
    /// let keypoints = Tensor::<3>::zeros([2, 126, 12], &device);
    /// let trajectory = Tensor::<3>::zeros([2, 21, 12], &device);
    /// let seen = model.forward(keypoints, trajectory);
    /// assert_eq!(seen.features.dims(), [2, 4]);
    /// assert_eq!(seen.action_logits.dims(), [2, 6]);
    /// assert_eq!(seen.log10_mass.dims(), [2]);
    /// ```
    pub fn init(&self, device: &Device) -> Recognizer {
        let (h, f) = (self.hidden_channels, self.feature_dim);
        let mut init = SeededInit::new(self.seed);
        let conv = |i, o, stride| {
            Conv1dConfig::new(i, o, 5)
                .with_stride(stride)
                .with_padding(PaddingConfig1d::Explicit(2, 2))
        };
        Recognizer {
            first: init.conv1d(&conv(self.input.channels(), h, 1), device),
            second: init.conv1d(&conv(h, h, 2), device),
            third: init.conv1d(&conv(h, 2 * h, 2), device),
            features: init.linear(&LinearConfig::new(2 * h, f), device),
            action: init.linear(&LinearConfig::new(f, ACTION_COUNT), device),
            mass: init.linear(&LinearConfig::new(f, 1), device),
            sees_hands: self.input != RecognizerInput::Trajectory,
            sees_trajectory: self.input != RecognizerInput::Hands,
        }
    }
}

impl Recognizer {
    /// Recognises the motions of normalised `keypoints` `[batch, 126, frames]` and
    /// `trajectory` `[batch, 21, frames]` (see [`ContactDataStats`]); a network that looks at
    /// only one of them ignores the other.
    pub fn forward(&self, keypoints: Tensor<3>, trajectory: Tensor<3>) -> Recognition {
        let x = match (self.sees_hands, self.sees_trajectory) {
            (true, true) => Tensor::cat(vec![keypoints, trajectory], 1), // [batch, 147, frames]
            (true, false) => keypoints,                                  // [batch, 126, frames]
            _ => trajectory,                                             // [batch, 21, frames]
        };
        let h = elu(conv1d(&self.first, x)); // [batch, H, frames]
        let h = elu(conv1d(&self.second, h)); // [batch, H, frames/2]
        let h = elu(conv1d(&self.third, h)); // [batch, 2H, frames/4]
        let [batch, channels, _] = h.dims();
        let pooled = h.mean_dim(2).reshape([batch, channels]); // [batch, 2H]
        let features = elu(self.features.forward(pooled)); // [batch, F]
        let log10_mass = self.mass.forward(features.clone()).reshape([batch]); // [batch]
        Recognition {
            action_logits: self.action.forward(features.clone()), // [batch, 6]
            features,
            log10_mass,
        }
    }
}

impl NetworkConfig for RecognizerConfig {
    fn check(&self) -> Result<(), String> {
        self.stats.check()?;
        check_size("hidden_channels", self.hidden_channels, 1024)?;
        check_size("feature_dim", self.feature_dim, 1024)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::diffusion::NoiseSource;

    fn tiny(input: RecognizerInput) -> RecognizerConfig {
        RecognizerConfig::new(input, ContactDataStats::IDENTITY)
            .with_hidden_channels(8)
            .with_feature_dim(6)
    }

    #[test]
    fn each_input_kind_reads_only_its_own_channels() {
        let device = Device::flex();
        let mut noise = NoiseSource::new(4);
        let keypoints: Tensor<3> = noise.gaussian([2, 126, 13], &device);
        let trajectory: Tensor<3> = noise.gaussian([2, 21, 13], &device);
        let changed = |input: RecognizerInput, hands: bool| {
            let model = tiny(input).init(&device);
            let base = model
                .forward(keypoints.clone(), trajectory.clone())
                .features;
            let (k, t) = if hands {
                (keypoints.clone() * 2.0, trajectory.clone())
            } else {
                (keypoints.clone(), trajectory.clone() * 2.0)
            };
            let other = model.forward(k, t).features;
            (other - base).abs().max().into_scalar::<f32>() > 1e-6
        };
        use RecognizerInput::{Both, Hands, Trajectory};
        assert!(changed(Hands, true) && !changed(Hands, false));
        assert!(!changed(Trajectory, true) && changed(Trajectory, false));
        assert!(changed(Both, true) && changed(Both, false));
    }

    #[test]
    fn features_do_not_depend_on_when_a_steady_motion_is_seen() {
        // The mean over time: a motionless input of any length gives the same features, up
        // to the ends the zero padding touches (which shrink in share as the clip grows).
        let device = Device::flex();
        let model = tiny(RecognizerInput::Trajectory).init(&device);
        let steady = |frames| {
            let t = Tensor::<1>::from_floats([0.4; 21], &device)
                .reshape([1, 21, 1])
                .repeat_dim(2, frames);
            model
                .forward(Tensor::zeros([1, 126, frames], &device), t)
                .features
        };
        let (a, b) = (steady(400), steady(800));
        let change = (a - b).abs().max().into_scalar::<f32>();
        assert!(change < 2e-2, "{change}");
    }
}
