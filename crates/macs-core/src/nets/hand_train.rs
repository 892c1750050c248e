//! HandDiff's training: [`hand_train_step`], one Adam step on Eq. 9, and [`HandTraining`], the
//! [`Trainable`] that the training loop repeats it through (data order, logging and
//! checkpoints are the loop's).

use burn::optim::ModuleOptimizer;
use burn::tensor::{Device, Tensor};

use super::backward_parts::backward_in_parts;
use super::batch_parts::items;
use super::{
    HandBatch, HandDataStats, HandDiff, HandDiffConfig, HandLoss, HandLossValues, HandLossWeights,
    NetError, Trainable, TrajDataStats, hand_batch, hand_loss,
};
use crate::data::Clip;
use crate::diffusion::{NoiseSchedule, NoiseSource, Prediction};

/// Draws t ~ U{0…T−1} and ε ~ N(0, I) from `noise`, noises `batch.x0` (Eq. 4), predicts ε̂ or
/// x̂₀ (as `prediction` says) along the batch's trajectories, forms x̂₀ (Eq. 7 for ε̂), takes Eq. 9 and one `optimizer` step at
/// `learning_rate`; returns the updated model and the loss parts before the step.
///
/// `model` and the batch must live on `device` with autodiff enabled (`device.autodiff()`);
/// all randomness is `noise`'s, so one seed gives one run.
///
/// # Errors
///
/// [`NetError::Diffusion`] when the batch and schedule disagree, [`NetError::ShapeMismatch`]
/// for a batch that is not `[batch, 126, frames ≥ 3]`, [`NetError::TensorData`] when the
/// loss cannot be read back.
///
/// # Example
///
/// ```
/// use burn::optim::AdamConfig;
/// use burn::tensor::{Device, Tensor};
/// use macs_core::data::Clip;
/// use macs_core::diffusion::{NoiseSource, Prediction};
/// use macs_core::nets::{
///     HandArchitecture, HandDataStats, HandDiffConfig, HandLossWeights, TrajDataStats,
///     hand_batch, hand_train_step,
/// };
///
/// let device = Device::flex().autodiff();
/// let clips = [Clip::example(8, 4)?];
/// let hand_stats = HandDataStats::from_clips(&clips)?;
/// let traj_stats = TrajDataStats::from_clips(&clips)?;
/// let config = HandDiffConfig::new(hand_stats, traj_stats)
///     .with_architecture(HandArchitecture::Conv2d { base_channels: 8 });
/// let (mut model, schedule) = (config.init(&device), config.schedule()?);
/// let mut optimizer = AdamConfig::new().init();
/// let batch = hand_batch(&clips, &hand_stats, &traj_stats, &device)?;
/// let mut noise = NoiseSource::new(0);
/// let weights = HandLossWeights::new();
/// let losses;
/// (model, losses) = hand_train_step(
///     model, &mut optimizer, &batch, &schedule, Prediction::Sample, &mut noise, &weights, 1e-3, &device,
/// )?;
/// assert!(losses.total.is_finite());
/// # let _ = model;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[allow(clippy::too_many_arguments)] // each argument is one independent piece of a step
pub fn hand_train_step(
    model: HandDiff,
    optimizer: &mut ModuleOptimizer,
    batch: &HandBatch,
    schedule: &NoiseSchedule,
    prediction: Prediction,
    noise: &mut NoiseSource,
    weights: &HandLossWeights,
    learning_rate: f64,
    device: &Device,
) -> Result<(HandDiff, HandLossValues), NetError> {
    let shape = batch.x0.dims(); // [batch, 126, frames]
    let t = noise.timesteps(shape[0], schedule.steps());
    let eps = noise.gaussian(shape, device); // [batch, 126, frames]
    let (grads, values) = backward_in_parts(&model, shape[0], |model, range| {
        let part = HandBatch {
            x0: items(&batch.x0, &range),
            trajectory: items(&batch.trajectory, &range),
            condition: items(&batch.condition, &range),
        };
        let (t, eps) = (&t[range.clone()], items(&eps, &range));
        let loss = hand_objective(model, &part, (schedule, prediction), t, eps, weights)?;
        Ok(loss.into_terms())
    })?;
    Ok((optimizer.step(learning_rate, model, grads), values.into()))
}

/// Eq. 9 of `model` on `batch` at the steps `t` (one per item) with the noise `eps`
/// `[batch, 126, frames]`: x_t by Eq. 4, the model's ε̂ or x̂₀ (as `prediction` says), x̂₀ by
/// Eq. 7 from ε̂.
pub(crate) fn hand_objective(
    model: &HandDiff,
    batch: &HandBatch,
    (schedule, prediction): (&NoiseSchedule, Prediction),
    t: &[usize],
    eps: Tensor<3>,
    weights: &HandLossWeights,
) -> Result<HandLoss, NetError> {
    let x_t = schedule.noise(batch.x0.clone(), t, eps.clone())?; // [batch, 126, frames]
    let (trajectory, condition) = (batch.trajectory.clone(), batch.condition.clone());
    let output = model.forward(x_t.clone(), t, trajectory, condition); // [batch, 126, frames]
    let x0_hat = prediction.x0(schedule, x_t, t, output.clone())?; // [batch, 126, frames]
    let x0 = batch.x0.clone(); // [batch, 126, frames]
    let target = prediction.target(eps, x0.clone());
    hand_loss(output, target, x0_hat, x0, t, schedule.steps(), weights)
}

/// HandDiff's [`Trainable`]: the training clips, the model config (whose statistics come from
/// those clips), the schedule and the loss weights.
#[derive(Debug, Clone)]
pub struct HandTraining {
    config: HandDiffConfig,
    schedule: NoiseSchedule,
    weights: HandLossWeights,
    clips: Vec<Clip>,
}

impl HandTraining {
    /// Training on `clips` with `config`, whose `hand_stats` and `traj_stats` are replaced by
    /// the clips' own (a model is always normalised by the data it was trained on).
    ///
    /// # Errors
    ///
    /// [`NetError::EmptyBatch`] for no clips, [`NetError::Diffusion`] for a config with no
    /// diffusion steps.
    pub fn new(
        config: HandDiffConfig,
        weights: HandLossWeights,
        clips: Vec<Clip>,
    ) -> Result<Self, NetError> {
        let config = HandDiffConfig {
            hand_stats: HandDataStats::from_clips(&clips)?,
            traj_stats: TrajDataStats::from_clips(&clips)?,
            ..config
        };
        let schedule = config.schedule()?;
        Ok(Self {
            config,
            schedule,
            weights,
            clips,
        })
    }
}

impl Trainable for HandTraining {
    type Model = HandDiff;
    type Config = HandDiffConfig;

    fn name(&self) -> &'static str {
        "hand"
    }

    fn loss_names(&self) -> &'static [&'static str] {
        &HandLossValues::NAMES
    }

    fn examples(&self) -> usize {
        self.clips.len()
    }

    /// The config the model is trained with, statistics included.
    fn config(&self) -> &HandDiffConfig {
        &self.config
    }

    fn loss_weights(&self) -> Option<serde_json::Value> {
        serde_json::to_value(&self.weights).ok()
    }

    fn init(&self, device: &Device) -> HandDiff {
        self.config.init(device)
    }

    fn step(
        &self,
        model: HandDiff,
        optimizer: &mut ModuleOptimizer,
        batch: &[usize],
        noise: &mut NoiseSource,
        learning_rate: f64,
        device: &Device,
    ) -> Result<(HandDiff, Vec<f64>), NetError> {
        let clips = batch.iter().map(|&i| &self.clips[i]);
        let stats = (&self.config.hand_stats, &self.config.traj_stats);
        let batch = hand_batch(clips, stats.0, stats.1, device)?;
        let (model, losses) = hand_train_step(
            model,
            optimizer,
            &batch,
            &self.schedule,
            self.config.prediction,
            noise,
            &self.weights,
            learning_rate,
            device,
        )?;
        Ok((model, losses.to_array().to_vec()))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::optim::AdamConfig;

    use super::super::HandArchitecture;
    use super::super::test_support::tiny_hand_clips;
    use super::*;
    use crate::diffusion::BetaSchedule;

    /// The loss of `architecture` on four 16-frame clips before and after `STEPS` Adam steps at
    /// `learning_rate`, each the mean over the same 8 draws of (t, ε): a fixed yardstick, where
    /// the training loss of one step swings with the steps it happens to draw.
    fn overfit(architecture: HandArchitecture, learning_rate: f64) -> (f64, f64) {
        let device = Device::flex().autodiff();
        let clips = tiny_hand_clips(4, 16);
        let (hand_stats, traj_stats) = (
            HandDataStats::from_clips(&clips).unwrap(),
            TrajDataStats::from_clips(&clips).unwrap(),
        );
        let config = HandDiffConfig::new(hand_stats, traj_stats)
            .with_architecture(architecture)
            .with_diffusion_steps(50);
        // β from 0.02, not the paper's 1e-4, for the reason the TrajDiff overfit test gives:
        // near t = 0 an ε error of 1 is an x₀ error of √(1 − ᾱ), which λ_geo ≈ 8 and the
        // bone, velocity and acceleration terms multiply; a tiny network does not reach that
        // precision in seconds (measured from 0.01: a floor near 0.6 after 150–350 steps, a fall
        // of only 10×). Memorising is what is tested, not the schedule.
        let kind = BetaSchedule::Linear {
            beta_start: 0.02,
            beta_end: 0.05,
        };
        let schedule = NoiseSchedule::new(kind, config.diffusion_steps).unwrap();
        let batch = hand_batch(&clips, &hand_stats, &traj_stats, &device).unwrap();
        let weights = HandLossWeights::new();
        let yardstick = |model: &HandDiff| {
            let mut draws = NoiseSource::new(99);
            let totals: Vec<f64> = (0..8)
                .map(|_| {
                    let t = draws.timesteps(clips.len(), schedule.steps());
                    let eps = draws.gaussian(batch.x0.dims(), &device);
                    let objective = (&schedule, Prediction::Noise);
                    let loss = hand_objective(model, &batch, objective, &t, eps, &weights);
                    loss.unwrap().values().unwrap().total
                })
                .collect();
            totals.iter().sum::<f64>() / totals.len() as f64
        };
        let (mut model, mut optimizer) = (config.init(&device), AdamConfig::new().init());
        let before = yardstick(&model);
        let mut noise = NoiseSource::new(3);
        for _ in 0..STEPS {
            (model, _) = hand_train_step(
                model,
                &mut optimizer,
                &batch,
                &schedule,
                Prediction::Noise,
                &mut noise,
                &weights,
                learning_rate,
                &device,
            )
            .unwrap();
        }
        (before, yardstick(&model))
    }

    /// Steps of both overfit tests (measured: ≈ 13× for the 2D network; ≈ 20 s each in the dev
    /// profile on the loaded 2-core machine, most of it in Burn's Conv2d weight gradients).
    const STEPS: usize = 150;

    #[test]
    fn a_tiny_2d_model_overfits_four_hand_motions() {
        let (before, after) = overfit(HandArchitecture::Conv2d { base_channels: 8 }, 1e-2);
        assert!(after * 10.0 < before, "loss {before} -> {after}");
    }

    /// The temporal network learns, but an order of magnitude slower per step than the 2D one:
    /// measured 10.3 → 6.9 in these 150 steps (1e-3; 3e-3 and 1e-2 are no better), and in a
    /// 2000-step run L_simple fell from 1.1 to 0.31 by step 1600 and then diverged. Its 126
    /// output channels of independent noise each need their own path through the network,
    /// where the 2D network learns one 3-channel map shared by all 42 keypoints. A > 10× fall
    /// does not fit a unit test's budget, so this only checks that it learns at all; the
    /// architecture comparison belongs to full training runs.
    #[test]
    fn a_tiny_temporal_model_learns_four_hand_motions() {
        let (before, after) = overfit(HandArchitecture::Temporal1d { base_channels: 128 }, 1e-3);
        assert!(after * 1.25 < before, "loss {before} -> {after}");
    }

    #[test]
    fn the_trainable_takes_its_statistics_from_the_clips() {
        let clips = tiny_hand_clips(3, 8);
        let config = HandDiffConfig::new(HandDataStats::IDENTITY, TrajDataStats::IDENTITY)
            .with_architecture(HandArchitecture::Conv2d { base_channels: 8 });
        let training = HandTraining::new(config, HandLossWeights::new(), clips.clone()).unwrap();
        assert_eq!(
            training.config().hand_stats,
            HandDataStats::from_clips(&clips).unwrap()
        );
        assert_eq!(training.examples(), 3);
        let json = super::super::config_json(training.config()).unwrap();
        let back: HandDiffConfig = serde_json::from_str(&json).unwrap();
        assert_eq!(back.traj_stats, training.config().traj_stats);

        let device = Device::flex().autodiff();
        let mut optimizer = AdamConfig::new().init();
        let mut noise = NoiseSource::new(1);
        let model = training.init(&device);
        let (_, losses) = training
            .step(model, &mut optimizer, &[2, 0], &mut noise, 1e-3, &device)
            .unwrap();
        assert_eq!(losses.len(), training.loss_names().len());
        assert!(losses.iter().all(|l| l.is_finite()), "{losses:?}");
        let empty = HandTraining::new(
            HandDiffConfig::new(HandDataStats::IDENTITY, TrajDataStats::IDENTITY),
            HandLossWeights::new(),
            Vec::new(),
        );
        assert_eq!(empty.unwrap_err(), NetError::EmptyBatch);
    }
}
