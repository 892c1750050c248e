//! [`NoisePredictor`], the one thing a sampler needs from a network, and [`ClipRange`], the
//! optional bound on x̂₀ that both samplers apply to it.

use burn::tensor::Tensor;
use serde::{Deserialize, Serialize};

use super::forward::check_same_shape;
use super::{DiffusionError, NoiseSchedule};

/// ε_θ(x_t, t, c) of Eq. 6: the noise a network believes is in `x_t` at the 0-based steps
/// `t` (one per batch item; the samplers pass the same step for every item).
///
/// The conditioning c (mass, action, trajectory) is not an argument: the implementor captures
/// it, so the samplers serve every model alike. Any `FnMut(Tensor<D>, &[usize]) -> Tensor<D>`
/// is a predictor, which lets tests pass an oracle closure; a model wraps its `forward`.
/// `&mut self` so that a closure may keep state (a call counter, a cache).
pub trait NoisePredictor<const D: usize> {
    /// The predicted noise ε̂, of the same shape as `x_t`.
    fn predict_noise(&mut self, x_t: Tensor<D>, t: &[usize]) -> Tensor<D>;
}

impl<const D: usize, F> NoisePredictor<D> for F
where
    F: FnMut(Tensor<D>, &[usize]) -> Tensor<D>,
{
    fn predict_noise(&mut self, x_t: Tensor<D>, t: &[usize]) -> Tensor<D> {
        self(x_t, t)
    }
}

/// A closed interval [min, max] that x̂₀ is clamped to at every reverse step.
///
/// Data normalised to roughly unit scale cannot leave a few standard deviations, but early
/// steps, where x̂₀ = (x_t − √(1 − ᾱ_t) ε̂)/√ᾱ_t divides by a small √ᾱ_t, can overshoot wildly;
/// clamping keeps those overshoots from steering the rest of the chain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "[f32; 2]", into = "[f32; 2]")]
pub struct ClipRange {
    min: f32,
    max: f32,
}

impl ClipRange {
    /// [min, max].
    ///
    /// # Errors
    ///
    /// [`DiffusionError::InvalidClipRange`] unless both bounds are finite and min < max.
    pub fn new(min: f32, max: f32) -> Result<Self, DiffusionError> {
        if min.is_finite() && max.is_finite() && min < max {
            Ok(Self { min, max })
        } else {
            Err(DiffusionError::InvalidClipRange { min, max })
        }
    }

    /// [−limit, limit].
    ///
    /// # Errors
    ///
    /// [`DiffusionError::InvalidClipRange`] unless `limit` is finite and positive.
    pub fn symmetric(limit: f32) -> Result<Self, DiffusionError> {
        Self::new(-limit, limit)
    }

    /// The lower bound.
    pub fn min(self) -> f32 {
        self.min
    }

    /// The upper bound.
    pub fn max(self) -> f32 {
        self.max
    }

    /// `tensor` with every element clamped into the range.
    pub fn apply<const D: usize>(self, tensor: Tensor<D>) -> Tensor<D> {
        tensor.clamp(self.min, self.max)
    }
}

impl TryFrom<[f32; 2]> for ClipRange {
    type Error = DiffusionError;

    fn try_from([min, max]: [f32; 2]) -> Result<Self, Self::Error> {
        Self::new(min, max)
    }
}

impl From<ClipRange> for [f32; 2] {
    fn from(range: ClipRange) -> Self {
        [range.min, range.max]
    }
}

/// What one network evaluation tells a sampler at step `t`: the noise prediction and the
/// clean sample it implies (clipped when asked; ε̂ is then re-derived from the clipped x̂₀ so
/// that the two stay consistent with x_t).
pub(crate) struct Denoised<const D: usize> {
    /// ε̂, consistent with `x0` and x_t.
    pub eps: Tensor<D>,
    /// x̂₀.
    pub x0: Tensor<D>,
}

/// Asks `predictor` about `x_t` at step `t` (same for the whole batch) and derives x̂₀.
///
/// # Errors
///
/// [`DiffusionError::ShapeMismatch`] when the predictor returns a tensor of another shape.
pub(crate) fn denoise<const D: usize>(
    schedule: &NoiseSchedule,
    predictor: &mut impl NoisePredictor<D>,
    x_t: &Tensor<D>,
    t: usize,
    clip: Option<ClipRange>,
) -> Result<Denoised<D>, DiffusionError> {
    let batch = vec![t; x_t.dims().first().copied().unwrap_or(0)];
    let eps = predictor.predict_noise(x_t.clone(), &batch);
    check_same_shape(&x_t.dims(), &eps.dims())?;
    let x0 = schedule.predict_x0(x_t.clone(), &batch, eps.clone())?;
    match clip {
        None => Ok(Denoised { eps, x0 }),
        Some(range) => {
            let x0 = range.apply(x0);
            let eps = schedule.noise_from_x0(x_t.clone(), &batch, x0.clone())?;
            Ok(Denoised { eps, x0 })
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::tensor::Device;

    use super::*;

    #[test]
    fn clip_ranges_are_validated_clamp_and_serialize_as_pairs() {
        assert!(ClipRange::new(1.0, 1.0).is_err());
        assert!(ClipRange::new(f32::NAN, 1.0).is_err());
        assert!(ClipRange::symmetric(-1.0).is_err());
        let range = ClipRange::symmetric(1.5).unwrap();
        assert_eq!((range.min(), range.max()), (-1.5, 1.5));
        let device = Device::flex();
        let x = Tensor::<1>::from_floats([-3.0, 0.5, 2.0], &device);
        let clipped = range.apply(x).into_data().try_into_vec::<f32>().unwrap();
        assert_eq!(clipped, vec![-1.5, 0.5, 1.5]);
        let json = serde_json::to_string(&range).unwrap();
        assert_eq!(json, "[-1.5,1.5]");
        assert_eq!(serde_json::from_str::<ClipRange>(&json).unwrap(), range);
        assert!(serde_json::from_str::<ClipRange>("[2.0,1.0]").is_err());
    }

    #[test]
    fn a_predictor_of_the_wrong_shape_is_an_error() {
        let device = Device::flex();
        let schedule = NoiseSchedule::linear(10).unwrap();
        let x: Tensor<3> = Tensor::zeros([2, 3, 4], &device);
        let mut wrong = |x: Tensor<3>, _: &[usize]| x.slice([0..2, 0..3, 0..2]);
        let error = denoise(&schedule, &mut wrong, &x, 5, None).err().unwrap();
        assert_eq!(
            error,
            DiffusionError::ShapeMismatch {
                expected: vec![2, 3, 4],
                got: vec![2, 3, 2]
            }
        );
    }
}
