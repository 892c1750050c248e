//! The forward process q(x_t | x₀) (Eq. 4) and its inversion x̂₀ (Eq. 7), batched with one
//! timestep per batch item and generic over the tensor rank: `[batch, channels, frames]` for
//! TrajDiff and `[batch, channels, frames, joints]` for HandDiff use the same code.
//!
//! The per-item coefficients (√ᾱ_t, ...) are looked up on the host, where the timesteps are
//! anyway, and sent as one `[batch, 1, …, 1]` tensor that broadcasts over the other axes. That
//! needs no index tensor and no device-side gather, and is the same on every backend.

use burn::tensor::{Tensor, TensorData};

use super::{DiffusionError, NoiseSchedule};

impl NoiseSchedule {
    /// x_t = √ᾱ_t x₀ + √(1 − ᾱ_t) ε (Eq. 4), with `t[b]` the 0-based step of batch item b.
    ///
    /// Training draws ε and t, noises x₀ with this and asks the network for ε back (Eq. 6).
    ///
    /// # Errors
    ///
    /// [`DiffusionError::ShapeMismatch`] if `x0` and `eps` differ in shape,
    /// [`DiffusionError::BatchMismatch`] if `t` does not have one entry per batch item,
    /// [`DiffusionError::TimestepOutOfRange`] for a t ≥ T.
    pub fn noise<const D: usize>(
        &self,
        x0: Tensor<D>,
        t: &[usize],
        eps: Tensor<D>,
    ) -> Result<Tensor<D>, DiffusionError> {
        self.check_pair(&x0, t, &eps)?;
        let signal = self.per_item(self.sqrt_alphas_cumprod(), t, &x0);
        let spread = self.per_item(self.sqrt_one_minus_alphas_cumprod(), t, &x0);
        Ok(x0 * signal + eps * spread)
    }

    /// x̂₀ = (x_t − √(1 − ᾱ_t) ε̂) / √ᾱ_t (Eq. 7): the clean sample that a noise prediction
    /// `eps_hat` implies. The geometric losses are computed on it, and the samplers step
    /// through it.
    ///
    /// Exact (up to rounding) when `eps_hat` is the noise that made `x_t`; near t = T, where ᾱ_t
    /// is small, it amplifies prediction errors by 1/√ᾱ_t, which is what x̂₀ clipping tames.
    ///
    /// # Errors
    ///
    /// As [`NoiseSchedule::noise`].
    pub fn predict_x0<const D: usize>(
        &self,
        x_t: Tensor<D>,
        t: &[usize],
        eps_hat: Tensor<D>,
    ) -> Result<Tensor<D>, DiffusionError> {
        self.check_pair(&x_t, t, &eps_hat)?;
        let spread = self.per_item(self.sqrt_one_minus_alphas_cumprod(), t, &x_t);
        let inverse_signal = self.per_item_map(self.sqrt_alphas_cumprod(), t, &x_t, |s| 1.0 / s);
        Ok((x_t - eps_hat * spread) * inverse_signal)
    }

    /// ε = (x_t − √ᾱ_t x₀) / √(1 − ᾱ_t): the noise that takes `x0` to `x_t`, the inverse of
    /// [`NoiseSchedule::noise`] in its other argument.
    ///
    /// DDIM uses it to re-derive ε̂ after clipping x̂₀; with the true x₀ it is the oracle noise
    /// predictor that makes any sampler return x₀.
    ///
    /// # Errors
    ///
    /// As [`NoiseSchedule::noise`].
    pub fn noise_from_x0<const D: usize>(
        &self,
        x_t: Tensor<D>,
        t: &[usize],
        x0: Tensor<D>,
    ) -> Result<Tensor<D>, DiffusionError> {
        self.check_pair(&x_t, t, &x0)?;
        let signal = self.per_item(self.sqrt_alphas_cumprod(), t, &x_t);
        let inverse_spread =
            self.per_item_map(self.sqrt_one_minus_alphas_cumprod(), t, &x_t, |s| 1.0 / s);
        Ok((x_t - x0 * signal) * inverse_spread)
    }

    /// Checks that `a` and `b` share a shape, that `t` has one entry per batch item and that
    /// every entry is a step of this schedule.
    pub(crate) fn check_pair<const D: usize>(
        &self,
        a: &Tensor<D>,
        t: &[usize],
        b: &Tensor<D>,
    ) -> Result<(), DiffusionError> {
        check_same_shape(&a.dims(), &b.dims())?;
        let batch = a.dims().first().copied().unwrap_or(0);
        if t.len() != batch {
            return Err(DiffusionError::BatchMismatch {
                expected: batch,
                got: t.len(),
            });
        }
        t.iter().try_for_each(|&t| self.check_timestep(t))
    }

    /// `values[t[b]]` for each batch item b, as a `[batch, 1, …, 1]` tensor with the dtype and
    /// device of `like`, to broadcast against it. The timesteps must be checked already.
    fn per_item<const D: usize>(&self, values: &[f64], t: &[usize], like: &Tensor<D>) -> Tensor<D> {
        self.per_item_map(values, t, like, |v| v)
    }

    /// [`Self::per_item`] of `map(values[t[b]])`, the map applied in `f64` before rounding.
    fn per_item_map<const D: usize>(
        &self,
        values: &[f64],
        t: &[usize],
        like: &Tensor<D>,
        map: impl Fn(f64) -> f64,
    ) -> Tensor<D> {
        let column: Vec<f32> = t.iter().map(|&t| map(values[t]) as f32).collect();
        let mut shape = [1; D];
        if let Some(first) = shape.first_mut() {
            *first = t.len();
        }
        Tensor::from_data(
            TensorData::new(column, shape),
            (&like.device(), like.dtype()),
        )
    }
}

/// `Ok(())` when the two shapes are equal.
pub(crate) fn check_same_shape(expected: &[usize], got: &[usize]) -> Result<(), DiffusionError> {
    if expected == got {
        Ok(())
    } else {
        Err(DiffusionError::ShapeMismatch {
            expected: expected.to_vec(),
            got: got.to_vec(),
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::super::test_support::values;
    use burn::tensor::Device;

    use super::super::NoiseSource;
    use super::*;

    #[test]
    fn noising_matches_the_formula_elementwise_for_rank_3_and_4() {
        let device = Device::flex();
        let schedule = NoiseSchedule::linear(300).unwrap();
        let mut source = NoiseSource::new(3);
        let t = [0, 150, 299];
        // Rank 3, TrajDiff's [batch, channels, frames].
        let x0: Tensor<3> = source.gaussian([3, 2, 5], &device);
        let eps: Tensor<3> = source.gaussian([3, 2, 5], &device);
        check_noise(&schedule, &t, x0, eps, 10);
        // Rank 4, HandDiff's [batch, channels, frames, joints].
        let x0: Tensor<4> = source.gaussian([3, 3, 4, 2], &device);
        let eps: Tensor<4> = source.gaussian([3, 3, 4, 2], &device);
        check_noise(&schedule, &t, x0, eps, 24);
    }

    fn check_noise<const D: usize>(
        schedule: &NoiseSchedule,
        t: &[usize],
        x0: Tensor<D>,
        eps: Tensor<D>,
        per_item: usize,
    ) {
        let x_t = values(schedule.noise(x0.clone(), t, eps.clone()).unwrap());
        let (x0, eps) = (values(x0), values(eps));
        for (i, &got) in x_t.iter().enumerate() {
            let step = t[i / per_item];
            let want = schedule.sqrt_alphas_cumprod()[step] * f64::from(x0[i])
                + schedule.sqrt_one_minus_alphas_cumprod()[step] * f64::from(eps[i]);
            assert!(
                (f64::from(got) - want).abs() < 1e-6,
                "element {i}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn x0_prediction_inverts_noising_with_the_true_noise() {
        let device = Device::flex();
        for schedule in [
            NoiseSchedule::linear(150).unwrap(),
            NoiseSchedule::cosine(150).unwrap(),
        ] {
            let mut source = NoiseSource::new(11);
            let x0: Tensor<4> = source.gaussian([4, 3, 6, 2], &device);
            let eps: Tensor<4> = source.gaussian([4, 3, 6, 2], &device);
            let t = [0, 1, 75, 149];
            let x_t = schedule.noise(x0.clone(), &t, eps.clone()).unwrap();
            let back = schedule.predict_x0(x_t.clone(), &t, eps.clone()).unwrap();
            // The f32 rounding of x_t is amplified by 1/√ᾱ_t (≈ 3 000 at the cosine's last
            // step, 2.1 at the linear one's), and in ε by 1/√(1 − ᾱ_t) (100 at t = 0).
            let x0_tolerance = 1e-6 / schedule.sqrt_alphas_cumprod()[149];
            let eps_tolerance = 1e-6 / schedule.sqrt_one_minus_alphas_cumprod()[0];
            assert!(back.all_close(x0.clone(), Some(0.0), Some(x0_tolerance)));
            let eps_back = schedule.noise_from_x0(x_t, &t, x0).unwrap();
            assert!(eps_back.all_close(eps, Some(0.0), Some(eps_tolerance)));
        }
    }

    #[test]
    fn bad_batches_are_errors() {
        let device = Device::flex();
        let schedule = NoiseSchedule::linear(10).unwrap();
        let x: Tensor<3> = Tensor::zeros([2, 3, 4], &device);
        assert_eq!(
            schedule.noise(x.clone(), &[1], x.clone()).unwrap_err(),
            DiffusionError::BatchMismatch {
                expected: 2,
                got: 1
            }
        );
        assert_eq!(
            schedule
                .predict_x0(x.clone(), &[1, 10], x.clone())
                .unwrap_err(),
            DiffusionError::TimestepOutOfRange { t: 10, steps: 10 }
        );
        let other: Tensor<3> = Tensor::zeros([2, 3, 5], &device);
        assert_eq!(
            schedule.noise(x, &[0, 0], other).unwrap_err(),
            DiffusionError::ShapeMismatch {
                expected: vec![2, 3, 4],
                got: vec![2, 3, 5]
            }
        );
    }
}
