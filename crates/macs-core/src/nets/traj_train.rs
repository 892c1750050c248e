//! TrajDiff's training: [`train_step`], one Adam step on Eq. 20, and [`TrajTraining`], the
//! [`Trainable`] that the training loop repeats it through (data order, logging and
//! checkpoints are the loop's).

use burn::optim::ModuleOptimizer;
use burn::tensor::Device;

use super::backward_parts::backward_in_parts;
use super::batch_parts::items;
use super::{
    NetError, Trainable, TrajBatch, TrajDataStats, TrajDiff, TrajDiffConfig, TrajLossValues,
    TrajLossWeights, traj_loss, trajectory_batch,
};
use crate::data::Clip;
use crate::diffusion::{NoiseSchedule, NoiseSource, Prediction};

/// Draws t ~ U{0…T−1} and ε ~ N(0, I) from `noise`, noises `batch.x0` (Eq. 4), predicts ε̂ or
/// x̂₀ as `prediction` says, forms x̂₀ (Eq. 7 for ε̂), takes Eq. 20 and one `optimizer` step at `learning_rate`; returns the
/// updated model and the loss parts before the step.
///
/// `model` and the batch must live on `device` with autodiff enabled (`device.autodiff()`);
/// all randomness is `noise`'s, so one seed gives one run.
///
/// # Errors
///
/// [`NetError::Diffusion`] when the batch and schedule disagree, [`NetError::ShapeMismatch`]
/// for a batch that is not `[batch, 21, frames ≥ 3]`, [`NetError::TensorData`] when the
/// loss cannot be read back.
///
/// # Example
///
/// ```
/// use burn::optim::AdamConfig;
/// use burn::tensor::Device;
/// use macs_core::data::Clip;
/// use macs_core::diffusion::{NoiseSource, Prediction};
/// use macs_core::nets::{TrajDataStats, TrajDiffConfig, TrajLossWeights, train_step, trajectory_batch};
///
/// let device = Device::flex().autodiff();
/// let clips = [Clip::example(8, 4)?];
/// let stats = TrajDataStats::from_clips(&clips)?;
/// let config = TrajDiffConfig::new(stats).with_base_channels(8).with_diffusion_steps(50);
/// let (mut model, schedule) = (config.init(&device), config.schedule()?);
/// let mut optimizer = AdamConfig::new().init();
/// let batch = trajectory_batch(&clips, &stats, &device)?;
/// let mut noise = NoiseSource::new(0);
/// let weights = TrajLossWeights::new();
/// let losses;
/// (model, losses) = train_step(
///     model, &mut optimizer, &batch, &schedule, Prediction::Sample, &mut noise, &weights, 1e-3, &device,
/// )?;
/// assert!(losses.total.is_finite());
/// # let _ = model;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[allow(clippy::too_many_arguments)] // each argument is one independent piece of a step
pub fn train_step(
    model: TrajDiff,
    optimizer: &mut ModuleOptimizer,
    batch: &TrajBatch,
    schedule: &NoiseSchedule,
    prediction: Prediction,
    noise: &mut NoiseSource,
    weights: &TrajLossWeights,
    learning_rate: f64,
    device: &Device,
) -> Result<(TrajDiff, TrajLossValues), NetError> {
    let shape = batch.x0.dims(); // [batch, 21, frames]
    let t = noise.timesteps(shape[0], schedule.steps());
    let eps = noise.gaussian(shape, device); // [batch, 21, frames]
    let x_t = schedule.noise(batch.x0.clone(), &t, eps.clone())?; // [batch, 21, frames]
    let (grads, values) = backward_in_parts(&model, shape[0], |model, range| {
        let (x_t, condition) = (items(&x_t, &range), items(&batch.condition, &range));
        let (x0, eps, t) = (items(&batch.x0, &range), items(&eps, &range), &t[range]);
        let output = model.forward(x_t.clone(), t, condition); // [part, 21, frames]
        let x0_hat = prediction.x0(schedule, x_t, t, output.clone())?; // [part, 21, frames]
        let target = prediction.target(eps, x0.clone());
        let loss = traj_loss(output, target, x0_hat, x0, t, schedule.steps(), weights)?;
        Ok(loss.into_terms())
    })?;
    Ok((optimizer.step(learning_rate, model, grads), values.into()))
}

/// TrajDiff's [`Trainable`]: the training clips, the model config (whose statistics come from
/// those clips), the schedule and the loss weights.
#[derive(Debug, Clone)]
pub struct TrajTraining {
    config: TrajDiffConfig,
    schedule: NoiseSchedule,
    weights: TrajLossWeights,
    clips: Vec<Clip>,
}

impl TrajTraining {
    /// Training on `clips` with `config`, whose `stats` are replaced by the clips' own (a model
    /// is always normalised by the data it was trained on).
    ///
    /// # Errors
    ///
    /// [`NetError::EmptyBatch`] for no clips, [`NetError::Diffusion`] for a config with no
    /// diffusion steps. Sizes no model can be built with are the training loop's to refuse.
    pub fn new(
        config: TrajDiffConfig,
        weights: TrajLossWeights,
        clips: Vec<Clip>,
    ) -> Result<Self, NetError> {
        let config = TrajDiffConfig {
            stats: TrajDataStats::from_clips(&clips)?,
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

impl Trainable for TrajTraining {
    type Model = TrajDiff;
    type Config = TrajDiffConfig;

    fn name(&self) -> &'static str {
        "traj"
    }

    fn loss_names(&self) -> &'static [&'static str] {
        &TrajLossValues::NAMES
    }

    fn examples(&self) -> usize {
        self.clips.len()
    }

    /// The config the model is trained with, statistics included.
    fn config(&self) -> &TrajDiffConfig {
        &self.config
    }

    fn loss_weights(&self) -> Option<serde_json::Value> {
        serde_json::to_value(&self.weights).ok()
    }

    fn init(&self, device: &Device) -> TrajDiff {
        self.config.init(device)
    }

    fn step(
        &self,
        model: TrajDiff,
        optimizer: &mut ModuleOptimizer,
        batch: &[usize],
        noise: &mut NoiseSource,
        learning_rate: f64,
        device: &Device,
    ) -> Result<(TrajDiff, Vec<f64>), NetError> {
        let clips = batch.iter().map(|&i| &self.clips[i]);
        let batch = trajectory_batch(clips, &self.config.stats, device)?;
        let (model, losses) = train_step(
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

    use super::super::test_support::tiny_clips;
    use super::super::{FramePadding, TrajDataStats, TrajDiffConfig, trajectory_batch};
    use super::*;
    use crate::diffusion::BetaSchedule;

    #[test]
    fn a_tiny_model_overfits_four_trajectories_in_both_parameterisations_and_paddings() {
        let device = Device::flex().autodiff();
        let clips = tiny_clips(4, 16);
        let stats = TrajDataStats::from_clips(&clips).unwrap();
        let config = TrajDiffConfig::new(stats)
            .with_base_channels(32)
            .with_diffusion_steps(50);
        // β from 0.01, not the paper's 1e-4: at √(1 − ᾱ) ≈ 0.01 an ε error of 1 is an x₀
        // error of 0.01, a precision a tiny network does not reach in seconds, so the paper's
        // schedule leaves a floor of about 0.1 from its first few steps (measured: 1.46 → 0.15
        // with 64 channels). Memorising is what is tested here, not the schedule.
        let kind = BetaSchedule::Linear {
            beta_start: 0.01,
            beta_end: 0.05,
        };
        let schedule = NoiseSchedule::new(kind, config.diffusion_steps).unwrap();
        let batch = trajectory_batch(&clips, &stats, &device).unwrap();
        let cases = [
            (Prediction::Noise, FramePadding::Zeros),
            (Prediction::Sample, FramePadding::Zeros),
            (Prediction::Sample, FramePadding::Edge),
        ];
        for (prediction, padding) in cases {
            let config = config.clone().with_frame_padding(padding);
            let (mut model, mut optimizer) = (config.init(&device), AdamConfig::new().init());
            let (mut noise, weights) = (NoiseSource::new(3), TrajLossWeights::new());
            let mut totals = Vec::new();
            for _ in 0..STEPS {
                let losses;
                (model, losses) = train_step(
                    model,
                    &mut optimizer,
                    &batch,
                    &schedule,
                    prediction,
                    &mut noise,
                    &weights,
                    3e-3,
                    &device,
                )
                .unwrap();
                totals.push(losses.total);
            }
            let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
            let (first, last) = (mean(&totals[..10]), mean(&totals[STEPS - 20..]));
            assert!(
                last * 10.0 < first,
                "{prediction:?}: loss {first} -> {last}"
            );
        }
    }

    /// Enough for a > 10× fall with margin, about 10 s in the dev profile.
    const STEPS: usize = 800;
}
