//! [`NoiseSource`]: seeded Gaussian tensors and timesteps, drawn on the host.
//!
//! Burn's own `Device::seed` + `Tensor::random` is not used on purpose: on the flex backend the
//! seed is one process-wide generator behind a lock (`burn-flex` `Backend::seed`), so two
//! samplers, or two tests, running on different threads would interleave their draws and
//! neither would be reproducible. A ChaCha8 stream owned by the caller gives the same numbers
//! for the same seed whatever else runs, on every backend, and costs a few nanoseconds per
//! value, small next to a network evaluation.

use burn::tensor::{Device, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// A reproducible stream of standard-normal tensors (the ε of Eq. 4 and the noise of each
/// reverse step) and of uniform timesteps for training.
///
/// Values depend only on the seed and on the order and sizes of the draws.
///
/// # Example
///
/// ```
/// use burn::tensor::{Device, Tensor};
/// use macs_core::diffusion::NoiseSource;
///
/// let device = Device::flex();
/// let a: Tensor<3> = NoiseSource::new(7).gaussian([2, 3, 4], &device);
/// let b: Tensor<3> = NoiseSource::new(7).gaussian([2, 3, 4], &device);
/// assert_eq!(a.into_data(), b.into_data());
/// ```
#[derive(Debug, Clone)]
pub struct NoiseSource {
    rng: ChaCha8Rng,
}

impl NoiseSource {
    /// A stream determined by `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// A tensor of independent N(0, 1) values of the given shape, in the device's default
    /// float dtype.
    pub fn gaussian<const D: usize>(&mut self, shape: [usize; D], device: &Device) -> Tensor<D> {
        let count = shape.iter().product();
        let values: Vec<f32> = (0..count)
            .map(|_| self.rng.sample::<f32, _>(StandardNormal))
            .collect();
        Tensor::from_data(TensorData::new(values, shape), device)
    }

    /// `batch` timesteps drawn uniformly from `0..steps`, the t ~ U[1, T] of Eq. 6 in 0-based
    /// form. Empty when `steps` is 0 (there is nothing to draw from).
    pub fn timesteps(&mut self, batch: usize, steps: usize) -> Vec<usize> {
        if steps == 0 {
            return Vec::new();
        }
        (0..batch)
            .map(|_| self.rng.random_range(0..steps))
            .collect()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_reproducible_standard_normal_and_seed_dependent() {
        let device = Device::flex();
        let draw = |seed| {
            let tensor: Tensor<2> = NoiseSource::new(seed).gaussian([40, 50], &device);
            tensor.into_data().try_into_vec::<f32>().unwrap()
        };
        let a = draw(1);
        assert_eq!(a, draw(1));
        assert_ne!(a, draw(2));
        let n = a.len() as f64;
        let mean = a.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
        let variance = a
            .iter()
            .map(|&v| (f64::from(v) - mean).powi(2))
            .sum::<f64>()
            / n;
        assert!(mean.abs() < 0.1, "mean {mean}");
        assert!((variance - 1.0).abs() < 0.1, "variance {variance}");
    }

    #[test]
    fn timesteps_cover_the_range_and_nothing_else() {
        let mut source = NoiseSource::new(5);
        let t = source.timesteps(2000, 150);
        assert_eq!(t.len(), 2000);
        assert!(t.iter().all(|&t| t < 150));
        assert!(t.contains(&0) && t.contains(&149));
        assert!(source.timesteps(3, 0).is_empty());
    }
}
