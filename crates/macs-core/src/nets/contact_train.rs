//! ConNet's training: [`contact_train_step`], one optimiser step on Eq. 8, and
//! [`ContactTraining`], the [`Trainable`] the training loop repeats it through.
//!
//! The step is deterministic (no noise is drawn): ConNet learns from ground-truth keypoints and
//! trajectories (Eq. 8's J⁽⁰⁾ and Φ⁽⁰⁾), so one batch gives one gradient.

use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::Device;

use super::contact_data::check_vertex_counts;
use super::readback::scalars;
use super::{
    ConNet, ConNetConfig, ContactBatch, ContactDataStats, ContactScores, NetError, Trainable,
    contact_batch, contact_bce, contact_positive_weight, contact_scores, positive_fraction,
};
use crate::data::Clip;
use crate::diffusion::NoiseSource;

/// What one ConNet step measured, before its update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactStepValues {
    /// The weighted BCE of Eq. 8.
    pub bce: f64,
    /// The batch's predictions at the 0.5 threshold.
    pub scores: ContactScores,
}

/// Predicts the batch's contact logits, takes the positive-weighted BCE and one `optimizer` step
/// at `learning_rate`; returns the updated model and what the batch scored before the step.
///
/// `model` and the batch must live on one autodiff device (`device.autodiff()`).
///
/// # Errors
///
/// [`NetError::ShapeMismatch`] when the batch's labels do not have the model's 2V channels,
/// [`NetError::TensorData`] when the loss cannot be read back.
pub fn contact_train_step(
    model: ConNet,
    optimizer: &mut ModuleOptimizer,
    batch: &ContactBatch,
    positive_weight: f64,
    learning_rate: f64,
) -> Result<(ConNet, ContactStepValues), NetError> {
    let b = batch.clone();
    let logits = model.forward(b.keypoints, b.trajectory, b.condition); // [batch, 2V, frames]
    let scores = contact_scores(logits.clone(), b.targets.clone())?;
    let loss = contact_bce(logits, b.targets, positive_weight)?; // [1]
    let bce = scalars(&[&loss])?[0];
    let grads = GradientsParams::from_grads(loss.backward(), &model);
    let model = optimizer.step(learning_rate, model, grads);
    Ok((model, ContactStepValues { bce, scores }))
}

/// ConNet's [`Trainable`]: the training clips and the model config, whose vertex count,
/// normalisation and positive weight come from those clips.
#[derive(Debug, Clone)]
pub struct ContactTraining {
    config: ConNetConfig,
    positive_fraction: f64,
    clips: Vec<Clip>,
}

impl ContactTraining {
    /// Training on `clips` with `config`, whose `vertex_count`, `stats` and `positive_weight`
    /// are replaced by the clips' own: V of the first clip, their normalisation, and
    /// [`contact_positive_weight`] of their [`positive_fraction`].
    ///
    /// # Errors
    ///
    /// [`NetError::EmptyBatch`] for no clips, [`NetError::VertexCountMismatch`] when the clips
    /// disagree on V (they could never share a batch).
    pub fn new(config: ConNetConfig, clips: Vec<Clip>) -> Result<Self, NetError> {
        let vertex_count = clips.first().ok_or(NetError::EmptyBatch)?.vertex_count();
        check_vertex_counts(&clips, vertex_count)?;
        let positive_fraction = positive_fraction(&clips)?;
        let config = ConNetConfig {
            vertex_count,
            stats: ContactDataStats::from_clips(&clips)?,
            positive_weight: contact_positive_weight(positive_fraction),
            ..config
        };
        Ok(Self {
            config,
            positive_fraction,
            clips,
        })
    }

    /// The share of the training labels that are contacts, which set the positive weight.
    pub fn positive_fraction(&self) -> f64 {
        self.positive_fraction
    }
}

impl Trainable for ContactTraining {
    type Model = ConNet;
    type Config = ConNetConfig;

    fn name(&self) -> &'static str {
        "contact"
    }

    fn loss_names(&self) -> &'static [&'static str] {
        &["bce", "precision", "recall", "f1"]
    }

    fn examples(&self) -> usize {
        self.clips.len()
    }

    /// The config the model is trained with, statistics and weight included.
    fn config(&self) -> &ConNetConfig {
        &self.config
    }

    fn init(&self, device: &Device) -> ConNet {
        self.config.init(device)
    }

    fn step(
        &self,
        model: ConNet,
        optimizer: &mut ModuleOptimizer,
        batch: &[usize],
        _noise: &mut NoiseSource,
        learning_rate: f64,
        device: &Device,
    ) -> Result<(ConNet, Vec<f64>), NetError> {
        let clips = batch.iter().map(|&i| &self.clips[i]);
        let c = &self.config;
        let batch = contact_batch(clips, &c.stats, c.vertex_count, device)?;
        let (model, v) =
            contact_train_step(model, optimizer, &batch, c.positive_weight, learning_rate)?;
        let s = v.scores;
        Ok((model, vec![v.bce, s.precision(), s.recall(), s.f1()]))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::optim::AdamConfig;

    use super::super::test_support::tiny_clips;
    use super::*;

    #[test]
    fn a_small_model_overfits_four_clips_of_contacts() {
        let device = Device::flex().autodiff();
        let config = ConNetConfig::new(0, ContactDataStats::IDENTITY).with_hidden_channels(64);
        let training = ContactTraining::new(config, tiny_clips(4, 16)).unwrap();
        let c = training.config();
        assert_eq!(c.vertex_count, 4);
        let expected = contact_positive_weight(training.positive_fraction());
        assert_eq!(c.positive_weight, expected);
        let (mut model, mut optimizer) = (training.init(&device), AdamConfig::new().init());
        let mut noise = NoiseSource::new(0);
        let mut log = Vec::new();
        for _ in 0..STEPS {
            let losses;
            (model, losses) = training
                .step(
                    model,
                    &mut optimizer,
                    &[0, 1, 2, 3],
                    &mut noise,
                    3e-3,
                    &device,
                )
                .unwrap();
            log.push(losses);
        }
        let (first, last) = (&log[0], &log[STEPS - 1]);
        assert!(last[0] * 10.0 < first[0], "bce {} -> {}", first[0], last[0]);
        assert!(last[3] > 0.95, "F1 {} after training", last[3]);
    }

    /// Enough for a > 10× fall with margin.
    const STEPS: usize = 450;
}
