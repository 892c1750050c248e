//! [`LearningRate`]: linear warm-up, then a cosine decay to a floor.
//!
//! A fixed rate either crawls at the start of a short CPU run or jitters at its end; the
//! warm-up protects the freshly initialised normalisation layers from Adam's large first
//! steps, and the decay lets the last few thousand steps settle, which is where a diffusion
//! model's small-t accuracy (and so its accelerations) is decided.

use serde::{Deserialize, Serialize};

/// The learning rate as a function of the step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LearningRate {
    /// The rate after the warm-up.
    pub peak: f64,
    /// Steps of linear warm-up to `peak`, at most a quarter of the run's (see [`Self::at`]).
    pub warmup_steps: usize,
    /// The final rate as a fraction of `peak`, reached at the last step.
    pub floor_fraction: f64,
}

impl Default for LearningRate {
    /// 5·10⁻⁴ after 200 warm-up steps, decaying to a tenth.
    fn default() -> Self {
        Self {
            peak: 5e-4,
            warmup_steps: 200,
            floor_fraction: 0.1,
        }
    }
}

impl LearningRate {
    /// The rate of the 0-based `step` of a run of `steps` steps.
    ///
    /// The warm-up is cut to a quarter of a run shorter than four times `warmup_steps`: a
    /// quick 100-step run would otherwise spend all of it climbing towards the peak and never
    /// decay. Runs of 800 steps or more (every shipped one) keep the full 200.
    pub fn at(&self, step: usize, steps: usize) -> f64 {
        let warmup_steps = self.warmup_steps.min(steps / 4);
        if step < warmup_steps {
            return self.peak * (step + 1) as f64 / warmup_steps as f64;
        }
        let span = steps.saturating_sub(warmup_steps).max(1) as f64;
        let progress = ((step - warmup_steps) as f64 / span).min(1.0);
        let floor = self.peak * self.floor_fraction;
        floor + (self.peak - floor) * 0.5 * (1.0 + (std::f64::consts::PI * progress).cos())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warms_up_linearly_then_decays_to_the_floor() {
        let rate = LearningRate {
            peak: 1e-3,
            warmup_steps: 10,
            floor_fraction: 0.1,
        };
        assert!((rate.at(0, 110) - 1e-4).abs() < 1e-12);
        assert!((rate.at(9, 110) - 1e-3).abs() < 1e-12);
        assert!((rate.at(10, 110) - 1e-3).abs() < 1e-12);
        assert!(
            (rate.at(60, 110) - 0.55e-3).abs() < 1e-12,
            "half-way is the mean"
        );
        assert!((rate.at(110, 110) - 1e-4).abs() < 1e-12);
        let rates: Vec<f64> = (10..110).map(|s| rate.at(s, 110)).collect();
        assert!(rates.windows(2).all(|w| w[1] <= w[0]));
    }

    #[test]
    fn a_short_run_warms_up_over_a_quarter_of_it_and_still_decays() {
        let rate = LearningRate::default();
        // 100 steps: 25 of warm-up, then the whole cosine down to the floor.
        assert!((rate.at(0, 100) - 5e-4 / 25.0).abs() < 1e-15);
        assert!((rate.at(24, 100) - 5e-4).abs() < 1e-15);
        assert!((rate.at(99, 100) - 5e-5).abs() < 1e-6);
        // From 800 steps on the warm-up is the configured 200, as the shipped runs had it.
        assert!((rate.at(199, 800) - 5e-4).abs() < 1e-15);
        assert!((rate.at(99, 800) - 5e-4 * 100.0 / 200.0).abs() < 1e-15);
        // Fewer than four steps: no warm-up at all, and no division by zero.
        assert_eq!(rate.at(0, 3), 5e-4);
        assert!(rate.at(2, 3).is_finite());
    }
}
