//! The recogniser's data and training: [`recognizer_batch`] (clips → normalised inputs and their
//! labels), [`recognizer_loss`] and [`RecognizerTraining`], the [`Trainable`] the training loop
//! repeats it through.
//!
//! The objective is the action cross-entropy plus `mass_weight` times the squared error of the
//! estimated mass feature (log₁₀ kg, the condition's first entry). Both labels come from the
//! clip's condition vector, so the recogniser learns exactly the two things the generators are
//! conditioned on. The step draws no noise: one batch gives one gradient.

use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::activation::log_softmax;
use burn::tensor::{Device, Tensor};

use super::contact_data::keypoint_batch;
use super::readback::{floats, scalars};
use super::{
    ContactDataStats, NetError, Recognition, Recognizer, RecognizerConfig, Trainable,
    trajectory_batch,
};
use crate::action::ACTION_COUNT;
use crate::data::Clip;
use crate::diffusion::NoiseSource;

/// Normalised recogniser inputs of a set of clips and their labels.
#[derive(Debug, Clone)]
pub struct RecognizerBatch {
    /// `[batch, 126, frames]`: object-relative keypoints, normalised.
    pub keypoints: Tensor<3>,
    /// `[batch, 21, frames]`: the object trajectory, normalised as TrajDiff's.
    pub trajectory: Tensor<3>,
    /// `[batch, 7]`: the clips' conditions, log₁₀ mass then the action one-hot: the labels.
    pub labels: Tensor<2>,
}

/// Stacks `clips` (all of one frame count) into a [`RecognizerBatch`] normalised with `stats`.
///
/// # Errors
///
/// [`NetError::EmptyBatch`] for no clips, [`NetError::FrameMismatch`] when frame counts
/// differ, and [`NetError::Diffusion`] for a mass the condition cannot encode.
pub fn recognizer_batch<'a>(
    clips: impl IntoIterator<Item = &'a Clip>,
    stats: &ContactDataStats,
    device: &Device,
) -> Result<RecognizerBatch, NetError> {
    let clips: Vec<&Clip> = clips.into_iter().collect();
    // Checks the clips and frame counts for the keypoints too.
    let trajectory = trajectory_batch(clips.iter().copied(), &stats.trajectory, device)?;
    Ok(RecognizerBatch {
        keypoints: keypoint_batch(&clips, stats, device),
        trajectory: trajectory.x0,
        labels: trajectory.condition,
    })
}

/// The recogniser's loss and its parts, each a one-element tensor.
#[derive(Debug, Clone)]
pub struct RecognizerLoss {
    /// Cross-entropy + `mass_weight` · mass error: what to call `backward` on.
    pub total: Tensor<1>,
    /// Mean cross-entropy of the action logits against the labels' one-hot.
    pub cross_entropy: Tensor<1>,
    /// Mean squared error of the estimated log₁₀ mass.
    pub mass_error: Tensor<1>,
}

/// The loss of `seen` against `labels` `[batch, 7]` (see [`RecognizerBatch::labels`]).
///
/// # Errors
///
/// [`NetError::ShapeMismatch`] when the labels are not one 7-vector per recognised motion.
pub fn recognizer_loss(
    seen: &Recognition,
    labels: Tensor<2>,
    mass_weight: f64,
) -> Result<RecognizerLoss, NetError> {
    let [batch, width] = labels.dims();
    if width != 1 + ACTION_COUNT || seen.action_logits.dims() != [batch, ACTION_COUNT] {
        return Err(NetError::ShapeMismatch {
            expected: "labels [batch, 7] for logits [batch, 6]",
            got: vec![batch, width],
        });
    }
    let one_hot = labels.clone().narrow(1, 1, ACTION_COUNT); // [batch, 6]
    let log_p = log_softmax(seen.action_logits.clone(), 1); // [batch, 6]
    let cross_entropy = -(one_hot * log_p).sum_dim(1).mean(); // [1]
    let mass = labels.narrow(1, 0, 1).reshape([batch]); // [batch]
    let mass_error = (seen.log10_mass.clone() - mass).powi_scalar(2).mean(); // [1]
    Ok(RecognizerLoss {
        total: cross_entropy.clone() + mass_error.clone() * mass_weight,
        cross_entropy,
        mass_error,
    })
}

/// Share of `logits` `[batch, 6]` whose largest entry is the labelled action, read back.
///
/// # Errors
///
/// [`NetError::TensorData`] when the tensors cannot be read.
pub fn action_accuracy(logits: Tensor<2>, labels: Tensor<2>) -> Result<f64, NetError> {
    let [batch, _] = logits.dims();
    let logits = floats(logits)?;
    let labels = floats(labels.narrow(1, 1, ACTION_COUNT))?;
    let argmax =
        |row: &[f32]| (0..row.len()).fold(0, |best, i| if row[i] > row[best] { i } else { best });
    let right = logits
        .chunks(ACTION_COUNT)
        .zip(labels.chunks(ACTION_COUNT))
        .filter(|(l, y)| argmax(l) == argmax(y))
        .count();
    Ok(right as f64 / batch.max(1) as f64)
}

/// The recogniser's [`Trainable`]: the training clips and the config, whose normalisation comes
/// from those clips.
#[derive(Debug, Clone)]
pub struct RecognizerTraining {
    config: RecognizerConfig,
    clips: Vec<Clip>,
}

impl RecognizerTraining {
    /// Training on `clips` with `config`, its `stats` replaced by the clips' own.
    ///
    /// # Errors
    ///
    /// [`NetError::EmptyBatch`] for no clips.
    pub fn new(config: RecognizerConfig, clips: Vec<Clip>) -> Result<Self, NetError> {
        if clips.is_empty() {
            return Err(NetError::EmptyBatch);
        }
        let config = RecognizerConfig {
            stats: ContactDataStats::from_clips(&clips)?,
            ..config
        };
        Ok(Self { config, clips })
    }
}

impl Trainable for RecognizerTraining {
    type Model = Recognizer;
    type Config = RecognizerConfig;

    fn name(&self) -> &'static str {
        self.config.input.network_name()
    }

    fn loss_names(&self) -> &'static [&'static str] {
        &["total", "cross_entropy", "mass_error", "accuracy"]
    }

    fn examples(&self) -> usize {
        self.clips.len()
    }

    /// The config the model is trained with, statistics included.
    fn config(&self) -> &RecognizerConfig {
        &self.config
    }

    fn init(&self, device: &Device) -> Recognizer {
        self.config.init(device)
    }

    fn step(
        &self,
        model: Recognizer,
        optimizer: &mut ModuleOptimizer,
        batch: &[usize],
        _noise: &mut NoiseSource,
        learning_rate: f64,
        device: &Device,
    ) -> Result<(Recognizer, Vec<f64>), NetError> {
        let clips = batch.iter().map(|&i| &self.clips[i]);
        let batch = recognizer_batch(clips, &self.config.stats, device)?;
        let seen = model.forward(batch.keypoints, batch.trajectory);
        let accuracy = action_accuracy(seen.action_logits.clone(), batch.labels.clone())?;
        let loss = recognizer_loss(&seen, batch.labels, self.config.mass_weight)?;
        let values = scalars(&[&loss.total, &loss.cross_entropy, &loss.mass_error])?;
        let grads = GradientsParams::from_grads(loss.total.backward(), &model);
        let model = optimizer.step(learning_rate, model, grads);
        Ok((model, vec![values[0], values[1], values[2], accuracy]))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::optim::AdamConfig;

    use super::super::RecognizerInput;
    use super::super::test_support::tiny_clips;
    use super::*;

    #[test]
    fn the_loss_is_the_cross_entropy_and_the_mass_error_by_hand() {
        let device = Device::flex();
        // Two motions, logits favouring action 0 and 2; labels action 0 and 1.
        let seen = Recognition {
            features: Tensor::zeros([2, 3], &device),
            action_logits: Tensor::<1>::from_floats(
                [2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
                &device,
            )
            .reshape([2, 6]),
            log10_mass: Tensor::from_floats([0.5, -0.25], &device),
        };
        let labels = Tensor::<1>::from_floats(
            [
                0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.25, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0,
            ],
            &device,
        )
        .reshape([2, 7]);
        let loss = recognizer_loss(&seen, labels.clone(), 2.0).unwrap();
        let got = scalars(&[&loss.total, &loss.cross_entropy, &loss.mass_error]).unwrap();
        let z0 = 2f64.exp() + 5.0;
        let z1 = 1f64.exp() + 5.0;
        let ce = ((z0.ln() - 2.0) + z1.ln()) / 2.0;
        let mass = (0.25 + 0.25) / 2.0; // (0.5 − 0)², (−0.25 − 0.25)²
        for (g, e) in got.iter().zip([ce + 2.0 * mass, ce, mass]) {
            assert!((g - e).abs() < 1e-5, "{got:?}");
        }
        let accuracy = action_accuracy(seen.action_logits.clone(), labels).unwrap();
        assert_eq!(accuracy, 0.5);

        let wrong = Tensor::<2>::zeros([2, 5], &device);
        assert!(matches!(
            recognizer_loss(&seen, wrong, 1.0),
            Err(NetError::ShapeMismatch { .. })
        ));
    }

    #[test]
    fn a_small_model_learns_the_actions_and_masses_of_six_clips() {
        let device = Device::flex().autodiff();
        let config = RecognizerConfig::new(RecognizerInput::Both, ContactDataStats::IDENTITY)
            .with_hidden_channels(16)
            .with_feature_dim(16);
        let training = RecognizerTraining::new(config, tiny_clips(6, 16)).unwrap();
        assert_ne!(training.config().stats, ContactDataStats::IDENTITY);
        let (mut model, mut optimizer) = (training.init(&device), AdamConfig::new().init());
        let mut noise = NoiseSource::new(0);
        let batch: Vec<usize> = (0..6).collect();
        let mut log = Vec::new();
        for _ in 0..150 {
            let losses;
            (model, losses) = training
                .step(model, &mut optimizer, &batch, &mut noise, 3e-3, &device)
                .unwrap();
            log.push(losses);
        }
        let (first, last) = (&log[0], &log[log.len() - 1]);
        assert!(last[0] * 10.0 < first[0], "{first:?} -> {last:?}");
        assert_eq!(last[3], 1.0, "all six actions recognised: {last:?}");
        assert!(last[2] < 0.01, "mass error {last:?}");
    }
}
