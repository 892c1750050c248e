//! [`RunSettings`]: what defines a training run besides the model, and the limits of one call.

use serde::{Deserialize, Serialize};

use super::{LearningRate, TrainError};

/// The largest batch a run accepts (the shipped networks train on 32).
pub const MAX_BATCH_SIZE: usize = 1024;

/// The largest peak learning rate a run accepts (the default peak is 5e-4).
pub const MAX_LEARNING_RATE: f64 = 1.0;

/// How to train: steps, batch, seed, learning rate, and how often to checkpoint.
///
/// `steps`, `batch_size`, `seed`, `learning_rate` and `ema_decay` define the run (a checkpoint only resumes
/// under the same values); `checkpoint_every_s`, `stop_after_s` and `stop_at_step` only say how this call
/// spends its time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSettings {
    /// Optimiser steps of the whole run.
    pub steps: usize,
    /// Examples per step.
    pub batch_size: usize,
    /// Seed of the data order and of every step's noise (the model's initial weights have
    /// their own seed, in its config).
    pub seed: u64,
    /// The learning-rate schedule.
    pub learning_rate: LearningRate,
    /// Decay of the exponential moving average of the weights that `weights.bpk` holds
    /// (`None`: the last step's weights).
    pub ema_decay: Option<f64>,
    /// Seconds between checkpoints (one is also written at the end and when stopping early).
    pub checkpoint_every_s: f64,
    /// Stop this call (with a checkpoint) after this many seconds; resume later.
    pub stop_after_s: Option<f64>,
    /// Stop this call (with a checkpoint) once this many steps of the run are done.
    pub stop_at_step: Option<usize>,
}

impl RunSettings {
    /// `steps` steps of `batch_size` with the default rate, an average of the weights over
    /// the last ~1000 steps, checkpoints every 2 minutes.
    pub fn new(steps: usize, batch_size: usize, seed: u64) -> Self {
        Self {
            steps,
            batch_size,
            seed,
            learning_rate: LearningRate::default(),
            ema_decay: Some(0.999),
            checkpoint_every_s: 120.0,
            stop_after_s: None,
            stop_at_step: None,
        }
    }

    /// Whether `other` describes the same run (everything but the per-call limits).
    pub fn same_run(&self, other: &RunSettings) -> bool {
        (self.steps, self.batch_size, self.seed) == (other.steps, other.batch_size, other.seed)
            && self.learning_rate == other.learning_rate
            && self.ema_decay == other.ema_decay
    }

    /// Refuses settings that cannot describe a run.
    ///
    /// The batch size must be at most [`MAX_BATCH_SIZE`] and the peak learning rate at most
    /// [`MAX_LEARNING_RATE`].
    pub(crate) fn check(&self) -> Result<(), TrainError> {
        let rate = &self.learning_rate;
        let reason = if self.steps == 0 {
            "steps must be at least 1"
        } else if !(1..=MAX_BATCH_SIZE).contains(&self.batch_size) {
            // The top keeps a typo from asking for a batch vector of 2^64 entries (a panic)
            // or activations no machine holds (an abort); the shipped runs use 32.
            "the batch size must be 1–1024"
        } else if !(rate.peak.is_finite() && rate.peak > 0.0 && rate.peak <= MAX_LEARNING_RATE) {
            // Adam moves each weight by up to about the rate a step: above 1 there is no
            // training left, and above f32's range the weights become infinite after a
            // step whose loss (computed before it) still looked fine.
            "the learning rate must be positive and at most 1"
        } else if !(0.0..=1.0).contains(&rate.floor_fraction) {
            "the learning-rate floor must be a fraction in [0, 1]"
        } else if self.ema_decay.is_some_and(|d| !(0.0..1.0).contains(&d)) {
            "the weight-average decay must be in [0, 1)"
        } else if !(self.checkpoint_every_s.is_finite() && self.checkpoint_every_s > 0.0) {
            "the checkpoint interval must be positive"
        } else if self.stop_after_s.is_some_and(|s| s.is_nan() || s <= 0.0) {
            // A NaN budget never compares as spent (the run would ignore it) and one of zero
            // or less would stop before the first step.
            "the time budget must be positive"
        } else {
            return Ok(());
        };
        Err(TrainError::BadSettings {
            reason: reason.to_owned(),
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn settings_that_cannot_describe_a_run_are_refused_with_the_reason() {
        let reason = |settings: RunSettings| match settings.check() {
            Ok(()) => None,
            Err(TrainError::BadSettings { reason }) => Some(reason),
            Err(other) => panic!("{other}"),
        };
        let run = RunSettings::new(10, 4, 0);
        assert_eq!(reason(run.clone()), None);
        let with_budget = |s: f64| RunSettings {
            stop_after_s: Some(s),
            ..run.clone()
        };
        assert_eq!(reason(with_budget(f64::INFINITY)), None);
        assert_eq!(reason(with_budget(0.5)), None);
        for budget in [f64::NAN, 0.0, -60.0] {
            let refused = reason(with_budget(budget));
            assert_eq!(refused.as_deref(), Some("the time budget must be positive"));
        }
        let every = |s: f64| RunSettings {
            checkpoint_every_s: s,
            ..run.clone()
        };
        for interval in [f64::NAN, f64::INFINITY, 0.0] {
            assert!(
                reason(every(interval))
                    .unwrap()
                    .contains("checkpoint interval")
            );
        }
        for peak in [f64::NAN, 0.0, 1.5, 1e39] {
            let mut fast = run.clone();
            fast.learning_rate.peak = peak;
            assert!(reason(fast).unwrap().contains("learning rate"), "{peak}");
        }
        let mut top = run.clone();
        top.learning_rate.peak = MAX_LEARNING_RATE;
        assert_eq!(reason(top), None);
        for batch in [0, MAX_BATCH_SIZE + 1, usize::MAX] {
            assert!(
                reason(RunSettings::new(10, batch, 0))
                    .unwrap()
                    .contains("batch size"),
                "{batch}"
            );
        }
        assert_eq!(reason(RunSettings::new(10, MAX_BATCH_SIZE, 0)), None);
    }
}
