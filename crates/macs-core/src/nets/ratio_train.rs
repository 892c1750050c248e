//! RatioNet's training: [`ratio_train_step`], one optimiser step on Eq. 25, and
//! [`RatioTraining`], the [`Trainable`] the training loop repeats it through.
//!
//! The examples are the clips' own object-centre paths and timings ([`ratio_example`]): each
//! clip shows how a subject moved an object of its mass along that path, which is exactly the
//! mapping RatioNet is to learn. Clips that barely move are skipped ([`MIN_RATIO_PATH_M`](super::MIN_RATIO_PATH_M)).

use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::Device;

use super::{
    NetError, RatioBatch, RatioExample, RatioLossValues, RatioNet, RatioNetConfig, Trainable,
    ratio_batch, ratio_example, ratio_loss,
};
use crate::data::Clip;
use crate::diffusion::NoiseSource;

/// Predicts the batch's ratios, takes Eq. 25 and one `optimizer` step at `learning_rate`;
/// returns the updated model and the loss parts before the step.
///
/// `model` and the batch must live on one autodiff device (`device.autodiff()`).
///
/// # Errors
///
/// [`NetError::ShapeMismatch`] when the targets do not have the model's N frames (N ≥ 3),
/// [`NetError::TensorData`] when the loss cannot be read back.
pub fn ratio_train_step(
    model: RatioNet,
    optimizer: &mut ModuleOptimizer,
    batch: &RatioBatch,
    learning_rate: f64,
) -> Result<(RatioNet, RatioLossValues), NetError> {
    let r = model.forward(batch.input.clone()); // [batch, N]
    let loss = ratio_loss(r, batch.targets.clone())?;
    let values = loss.values()?;
    let grads = GradientsParams::from_grads(loss.total.backward(), &model);
    Ok((optimizer.step(learning_rate, model, grads), values))
}

/// RatioNet's [`Trainable`]: the examples made from the training clips that move far enough,
/// and the model config.
#[derive(Debug, Clone)]
pub struct RatioTraining {
    config: RatioNetConfig,
    examples: Vec<RatioExample>,
    skipped: usize,
}

impl RatioTraining {
    /// Training on the object paths of `clips`, resampled to `config.path_points`; clips whose
    /// object travels less than [`MIN_RATIO_PATH_M`](super::MIN_RATIO_PATH_M) are left out (see
    /// [`RatioTraining::skipped`]). The clips are borrowed, unlike the other trainings': the
    /// examples are built once here and nothing else of a clip is needed.
    ///
    /// # Errors
    ///
    /// [`NetError::FrameMismatch`] for a clip without `config.frames` frames (its index among
    /// `clips`), [`NetError::EmptyBatch`] when no clip moves far enough, and the errors of
    /// [`ratio_example`].
    pub fn new(config: RatioNetConfig, clips: &[Clip]) -> Result<Self, NetError> {
        let mut examples = Vec::with_capacity(clips.len());
        for (index, clip) in clips.iter().enumerate() {
            if clip.frames() != config.frames {
                let (expected, got) = (config.frames, clip.frames());
                return Err(NetError::FrameMismatch {
                    clip: index,
                    expected,
                    got,
                });
            }
            examples.extend(ratio_example(clip, config.path_points)?);
        }
        if examples.is_empty() {
            return Err(NetError::EmptyBatch);
        }
        let skipped = clips.len() - examples.len();
        Ok(Self {
            config,
            examples,
            skipped,
        })
    }

    /// How many of the clips were left out for moving less than [`MIN_RATIO_PATH_M`](super::MIN_RATIO_PATH_M).
    pub fn skipped(&self) -> usize {
        self.skipped
    }
}

impl Trainable for RatioTraining {
    type Model = RatioNet;
    type Config = RatioNetConfig;

    fn name(&self) -> &'static str {
        "ratio"
    }

    fn loss_names(&self) -> &'static [&'static str] {
        &["total", "ratio", "vel", "acc", "one"]
    }

    fn examples(&self) -> usize {
        self.examples.len()
    }

    /// The config the model is trained with.
    fn config(&self) -> &RatioNetConfig {
        &self.config
    }

    fn init(&self, device: &Device) -> RatioNet {
        self.config.init(device)
    }

    fn step(
        &self,
        model: RatioNet,
        optimizer: &mut ModuleOptimizer,
        batch: &[usize],
        _noise: &mut NoiseSource,
        learning_rate: f64,
        device: &Device,
    ) -> Result<(RatioNet, Vec<f64>), NetError> {
        let batch = ratio_batch(batch.iter().map(|&i| &self.examples[i]), device)?;
        let (model, l) = ratio_train_step(model, optimizer, &batch, learning_rate)?;
        Ok((model, vec![l.total, l.ratio, l.vel, l.acc, l.one]))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::optim::AdamConfig;
    use glam::DVec3;

    use super::super::test_support::clip_along;
    use super::*;
    use crate::action::Action;

    const FRAMES: usize = 24;

    /// One quarter circle of 40 cm radius for every clip, travelled with a timing that eases in
    /// and out more the heavier the object: s(τ) blends τ with smoothstep by `ease`.
    fn timed_clip(mass_kg: f64, ease: f64) -> Clip {
        let centres: Vec<DVec3> = (0..FRAMES)
            .map(|f| {
                let tau = f as f64 / (FRAMES - 1) as f64;
                let s = (1.0 - ease) * tau + ease * tau * tau * (3.0 - 2.0 * tau);
                let angle = std::f64::consts::FRAC_PI_2 * s;
                DVec3::new(0.4 * angle.cos(), 1.0, 0.4 * angle.sin())
            })
            .collect();
        clip_along(mass_kg, Action::Move, &centres)
    }

    #[test]
    fn a_small_model_overfits_and_slows_the_start_for_a_heavy_object() {
        let device = Device::flex().autodiff();
        let mut clips: Vec<Clip> = [(0.175, 0.0), (2.0, 0.5), (3.6, 0.8), (4.9, 1.0)]
            .iter()
            .map(|&(mass, ease)| timed_clip(mass, ease))
            .collect();
        let still = vec![DVec3::new(0.0, 1.0, 0.0); FRAMES];
        clips.push(clip_along(1.0, Action::Hold, &still));
        let config = RatioNetConfig::new()
            .with_frames(FRAMES)
            .with_path_points(120)
            .with_first_hidden(128)
            .with_second_hidden(64);
        let training = RatioTraining::new(config, &clips).unwrap();
        assert_eq!((training.examples(), training.skipped()), (4, 1));
        let (mut model, mut optimizer) = (training.init(&device), AdamConfig::new().init());
        let mut noise = NoiseSource::new(0);
        let mut totals = Vec::new();
        for _ in 0..STEPS {
            let losses;
            (model, losses) = training
                .step(
                    model,
                    &mut optimizer,
                    &[0, 1, 2, 3],
                    &mut noise,
                    1e-3,
                    &device,
                )
                .unwrap();
            totals.push(losses[0]);
        }
        let (first, last) = (totals[0], totals[STEPS - 1]);
        assert!(last * 10.0 < first, "loss {first} -> {last}");
        // The paths are identical, so only the mass can tell the timings apart: by a quarter
        // of the frames the heavy object must be nearer its own slow start than the light
        // one's constant speed.
        let angle_at_quarter = |clip: &Clip| {
            let centre = clip.object_translation().row(FRAMES / 4).to_owned();
            f64::from(centre[2]).atan2(f64::from(centre[0]))
        };
        let (light_true, heavy_true) = (angle_at_quarter(&clips[0]), angle_at_quarter(&clips[3]));
        let points: Vec<[f64; 3]> = clips[0]
            .object_translation()
            .rows()
            .into_iter()
            .map(|r| [r[0], r[1], r[2]].map(f64::from))
            .collect();
        let predicted = |mass: f64| {
            let [x, _, z] = model.ntt(&points, mass, &device).unwrap()[FRAMES / 4];
            z.atan2(x)
        };
        let (light, heavy) = (predicted(0.175), predicted(4.9));
        let middle = (light_true + heavy_true) / 2.0;
        assert!(
            heavy < middle && light > middle,
            "angle at ¼: light {light} (true {light_true}), heavy {heavy} (true {heavy_true})"
        );
    }

    /// Enough for a > 10× fall with margin.
    const STEPS: usize = 400;

    #[test]
    fn clips_of_another_length_or_none_that_move_are_refused() {
        let config = RatioNetConfig::new()
            .with_frames(FRAMES)
            .with_path_points(20);
        let ten: Vec<DVec3> = (0..10)
            .map(|f| DVec3::new(0.1 * f as f64, 1.0, 0.0))
            .collect();
        let clips = [timed_clip(1.0, 0.0), clip_along(1.0, Action::Lift, &ten)];
        let error = RatioTraining::new(config.clone(), &clips);
        assert!(matches!(
            error,
            Err(NetError::FrameMismatch {
                clip: 1,
                expected: FRAMES,
                got: 10
            })
        ));
        let still = vec![DVec3::new(0.0, 1.0, 0.0); FRAMES];
        let hold = clip_along(1.0, Action::Hold, &still);
        assert_eq!(
            RatioTraining::new(config, &[hold]).unwrap_err(),
            NetError::EmptyBatch
        );
    }
}
