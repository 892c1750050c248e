//! [`Guided`]: classifier-free guidance (Ho & Salimans) from two noise predictors, one that sees
//! a condition and one that does not, ε̂ = ε̂_free + w (ε̂_cond − ε̂_free).
//!
//! # Why
//!
//! A conditioned diffusion model trained with a squared loss regresses towards the average of
//! its conditions where the data leave it unsure: our TrajDiff's light objects move slower and
//! its heavy ones faster than the capture's (peak speed 1.21 against 1.42 m/s at 0.175 kg,
//! 0.59 against 0.44 m/s at 4.9 kg). The difference between the conditioned and the free
//! prediction is the direction the condition pushes in; a weight w > 1 follows it further.
//! w = 1 is the conditioned model alone and w = 0 the free one.
//!
//! The two predictors may be separate networks: the free one is then the model trained
//! without the condition (for mass, the ablation of the paper's Table 4), not one network with
//! the condition dropped during training. Combining ε̂ is the same as combining x̂₀, since for a
//! given x_t and step the two are affine in each other with the same coefficients.

use burn::tensor::Tensor;
use serde::{Deserialize, Serialize};

use super::{DiffusionError, NoisePredictor};

/// The guidance weight w: finite and ≥ 0 (0 is the free model, 1 the conditioned one).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "f32", into = "f32")]
pub struct GuidanceScale(f32);

impl GuidanceScale {
    /// The conditioned model alone.
    pub const OFF: GuidanceScale = GuidanceScale(1.0);

    /// w.
    ///
    /// # Errors
    ///
    /// [`DiffusionError::InvalidGuidance`] unless `weight` is finite and ≥ 0.
    pub fn new(weight: f32) -> Result<Self, DiffusionError> {
        if weight.is_finite() && weight >= 0.0 {
            Ok(Self(weight))
        } else {
            Err(DiffusionError::InvalidGuidance { weight })
        }
    }

    /// w.
    pub fn weight(self) -> f32 {
        self.0
    }

    /// Whether guiding changes anything (w ≠ 1), so a caller can skip the free network.
    pub fn is_active(self) -> bool {
        self.0 != 1.0
    }
}

impl TryFrom<f32> for GuidanceScale {
    type Error = DiffusionError;

    fn try_from(weight: f32) -> Result<Self, Self::Error> {
        Self::new(weight)
    }
}

impl From<GuidanceScale> for f32 {
    fn from(scale: GuidanceScale) -> Self {
        scale.0
    }
}

/// A predictor that asks both `conditioned` and `free` at every step and extrapolates from the
/// free prediction through the conditioned one by `scale`.
pub struct Guided<C, F> {
    /// ε̂ with the condition.
    pub conditioned: C,
    /// ε̂ without it.
    pub free: F,
    /// w.
    pub scale: GuidanceScale,
}

impl<const D: usize, C, F> NoisePredictor<D> for Guided<C, F>
where
    C: NoisePredictor<D>,
    F: NoisePredictor<D>,
{
    fn predict_noise(&mut self, x_t: Tensor<D>, t: &[usize]) -> Tensor<D> {
        let expected = x_t.dims();
        let conditioned = self.conditioned.predict_noise(x_t.clone(), t);
        let free = self.free.predict_noise(x_t, t);
        // A shape mismatch is passed on for the sampler to report (the sum would panic): the
        // wrong one of the two, or sampling would go on unguided without a word.
        if conditioned.dims() != expected {
            return conditioned;
        }
        if free.dims() != expected {
            return free;
        }
        free.clone() + (conditioned - free).mul_scalar(self.scale.weight())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::tensor::Device;

    use super::super::test_support::values;
    use super::super::{DdpmOptions, NoiseSchedule, NoiseSource, sample_ddpm};
    use super::*;

    #[test]
    fn scales_are_validated_and_serialize_as_numbers() {
        for bad in [-0.1, f32::NAN, f32::INFINITY] {
            assert!(matches!(
                GuidanceScale::new(bad),
                Err(DiffusionError::InvalidGuidance { .. })
            ));
        }
        assert!(!GuidanceScale::OFF.is_active());
        let scale = GuidanceScale::new(2.5).unwrap();
        assert!(scale.is_active());
        assert_eq!(serde_json::to_string(&scale).unwrap(), "2.5");
        assert_eq!(serde_json::from_str::<GuidanceScale>("2.5").unwrap(), scale);
        assert!(serde_json::from_str::<GuidanceScale>("-1.0").is_err());
    }

    #[test]
    fn the_guided_noise_extrapolates_from_the_free_through_the_conditioned() {
        let device = Device::flex();
        let x: Tensor<3> = NoiseSource::new(3).gaussian([2, 3, 5], &device);
        let conditioned = |x: Tensor<3>, _: &[usize]| x.mul_scalar(2.0).add_scalar(1.0);
        let free = |x: Tensor<3>, _: &[usize]| x.mul_scalar(-1.0);
        for (weight, slope, offset) in [(0.0, -1.0, 0.0), (1.0, 2.0, 1.0), (2.5, 6.5, 2.5)] {
            let mut guided = Guided {
                conditioned,
                free,
                scale: GuidanceScale::new(weight).unwrap(),
            };
            let got = values(guided.predict_noise(x.clone(), &[4, 4]));
            for (g, x) in got.iter().zip(values(x.clone())) {
                // free + w (cond − free) = −x + w (3x + 1).
                assert!((g - (slope * x + offset)).abs() < 1e-5, "w {weight}");
            }
        }
    }

    #[test]
    fn at_weight_one_a_guided_chain_is_the_conditioned_chain() {
        let device = Device::flex();
        let schedule = NoiseSchedule::linear(20).unwrap();
        let conditioned = |x: Tensor<3>, _: &[usize]| x.mul_scalar(0.3);
        let free = |x: Tensor<3>, _: &[usize]| x.mul_scalar(-0.7);
        let options = DdpmOptions::default();
        let mut alone = conditioned;
        let plain = sample_ddpm(&schedule, &mut alone, [1, 2, 6], &device, 5, &options).unwrap();
        let mut guided = Guided {
            conditioned,
            free,
            scale: GuidanceScale::OFF,
        };
        let both = sample_ddpm(&schedule, &mut guided, [1, 2, 6], &device, 5, &options).unwrap();
        for (a, b) in values(plain).iter().zip(values(both)) {
            assert!((a - b).abs() < 1e-5);
        }
    }

    #[test]
    fn a_predictor_of_the_wrong_shape_is_reported_whichever_of_the_two_it_is() {
        fn reported(
            schedule: &NoiseSchedule,
            conditioned: impl NoisePredictor<3>,
            free: impl NoisePredictor<3>,
        ) -> bool {
            let mut guided = Guided {
                conditioned,
                free,
                scale: GuidanceScale::new(2.0).unwrap(),
            };
            let options = DdpmOptions::default();
            let result = sample_ddpm(
                schedule,
                &mut guided,
                [1, 2, 4],
                &Device::flex(),
                0,
                &options,
            );
            matches!(result, Err(DiffusionError::ShapeMismatch { .. }))
        }
        let schedule = NoiseSchedule::linear(10).unwrap();
        let right = |x_t: Tensor<3>, _: &[usize]| x_t.zeros_like();
        let wrong = |x_t: Tensor<3>, _: &[usize]| x_t.slice([0..1, 0..1, 0..2]);
        assert!(
            reported(&schedule, wrong, right),
            "a wrong conditioned prediction"
        );
        assert!(reported(&schedule, right, wrong), "a wrong free prediction");
    }
}
