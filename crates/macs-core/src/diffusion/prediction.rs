//! [`Prediction`]: what a denoising network's output means, ε̂ (the paper's, Eq. 6) or x̂₀
//! directly, and how each becomes the other so that training and both samplers treat the two
//! alike.

use burn::tensor::Tensor;
use serde::{Deserialize, Serialize};

use super::{DiffusionError, NoiseSchedule};

/// The quantity a diffusion network is trained to output.
///
/// The paper predicts the noise and puts its geometric losses on the x̂₀ that Eq. 7 derives
/// from it. Near the data (small t) that x̂₀ is x_t minus a tiny multiple of ε̂, so the
/// velocity and acceleration terms barely reach the network there, and whatever
/// high-frequency error its ε̂ keeps lands in the sample as jitter. Predicting x₀ itself (as
/// MDM does for motion) puts those terms straight on the output at every step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Prediction {
    /// The network outputs ε̂; L_simple is the MSE of ε̂ against ε (paper Eq. 6).
    #[default]
    Noise,
    /// The network outputs x̂₀; L_simple is the MSE of x̂₀ against x₀ (the ε form would weigh
    /// x₀ errors by ᾱ_t/(1 − ᾱ_t), about 10⁴ at the first step, and swamp the rest).
    Sample,
}

impl Prediction {
    /// x̂₀ for the network `output` on `x_t` at the steps `t`.
    ///
    /// # Errors
    ///
    /// As [`NoiseSchedule::predict_x0`].
    pub fn x0<const D: usize>(
        self,
        schedule: &NoiseSchedule,
        x_t: Tensor<D>,
        t: &[usize],
        output: Tensor<D>,
    ) -> Result<Tensor<D>, DiffusionError> {
        match self {
            Prediction::Noise => schedule.predict_x0(x_t, t, output),
            Prediction::Sample => {
                schedule.check_pair(&x_t, t, &output)?;
                Ok(output)
            }
        }
    }

    /// ε̂ for the network `output` on `x_t` at the steps `t`: what the samplers step with.
    ///
    /// # Errors
    ///
    /// As [`NoiseSchedule::noise_from_x0`].
    pub fn noise<const D: usize>(
        self,
        schedule: &NoiseSchedule,
        x_t: Tensor<D>,
        t: &[usize],
        output: Tensor<D>,
    ) -> Result<Tensor<D>, DiffusionError> {
        match self {
            Prediction::Noise => {
                schedule.check_pair(&x_t, t, &output)?;
                Ok(output)
            }
            Prediction::Sample => schedule.noise_from_x0(x_t, t, output),
        }
    }

    /// The [`NoisePredictor`](super::NoisePredictor) a sampler needs, from a `network` that
    /// outputs this parameterisation's quantity for `(x_t, t)`.
    pub fn predictor<'a, const D: usize>(
        self,
        schedule: &'a NoiseSchedule,
        mut network: impl FnMut(Tensor<D>, &[usize]) -> Tensor<D> + 'a,
    ) -> impl FnMut(Tensor<D>, &[usize]) -> Tensor<D> + 'a {
        move |x_t: Tensor<D>, t: &[usize]| {
            let output = network(x_t.clone(), t);
            // Only a wrong shape can fail here; passed on unchanged, the sampler reports it.
            self.noise(schedule, x_t, t, output.clone())
                .unwrap_or(output)
        }
    }

    /// What the output is compared with in L_simple: the noise `eps` or the clean `x0`.
    pub fn target<const D: usize>(self, eps: Tensor<D>, x0: Tensor<D>) -> Tensor<D> {
        match self {
            Prediction::Noise => eps,
            Prediction::Sample => x0,
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::tensor::Device;

    use super::super::test_support::values;
    use super::super::{DdpmOptions, NoiseSource, sample_ddpm};
    use super::*;

    fn max_error(a: Tensor<3>, b: Tensor<3>) -> f32 {
        (a - b).abs().max().into_scalar::<f32>()
    }

    #[test]
    fn both_parameterisations_describe_the_same_pair() {
        let device = Device::flex();
        let schedule = NoiseSchedule::linear(100).unwrap();
        let mut source = NoiseSource::new(5);
        let x0: Tensor<3> = source.gaussian([3, 4, 10], &device);
        let eps: Tensor<3> = source.gaussian([3, 4, 10], &device);
        let t = [0, 40, 99];
        let x_t = schedule.noise(x0.clone(), &t, eps.clone()).unwrap();
        for (prediction, output) in [
            (Prediction::Noise, eps.clone()),
            (Prediction::Sample, x0.clone()),
        ] {
            let x0_hat = prediction
                .x0(&schedule, x_t.clone(), &t, output.clone())
                .unwrap();
            let eps_hat = prediction
                .noise(&schedule, x_t.clone(), &t, output)
                .unwrap();
            // x̂₀ at t = 99 divides by √ᾱ ≈ 0.47; ε̂ at t = 0 by √(1 − ᾱ) = 0.01.
            assert!(max_error(x0_hat, x0.clone()) < 1e-4, "{prediction:?}");
            assert!(max_error(eps_hat, eps.clone()) < 2e-3, "{prediction:?}");
        }
        assert_eq!(
            values(Prediction::Sample.target(eps.clone(), x0.clone())),
            values(x0)
        );
        assert_eq!(
            values(Prediction::Noise.target(eps.clone(), eps.clone())),
            values(eps)
        );
    }

    #[test]
    fn an_oracle_of_x0_samples_the_data_through_the_noise_view() {
        let device = Device::flex();
        let schedule = NoiseSchedule::linear(60).unwrap();
        let x0: Tensor<3> = NoiseSource::new(8).gaussian([2, 3, 12], &device);
        let mut oracle = Prediction::Sample.predictor(&schedule, |_, _| x0.clone());
        let shape = [2, 3, 12];
        let x = sample_ddpm(
            &schedule,
            &mut oracle,
            shape,
            &device,
            1,
            &DdpmOptions::default(),
        );
        assert!(max_error(x.unwrap(), x0.clone()) < 1e-4);
    }

    #[test]
    fn a_wrong_shape_is_an_error_in_both_views() {
        let device = Device::flex();
        let schedule = NoiseSchedule::linear(10).unwrap();
        let x_t: Tensor<3> = Tensor::zeros([2, 3, 4], &device);
        let short: Tensor<3> = Tensor::zeros([2, 3, 2], &device);
        for prediction in [Prediction::Noise, Prediction::Sample] {
            let t = [1, 2];
            assert!(
                prediction
                    .x0(&schedule, x_t.clone(), &t, short.clone())
                    .is_err()
            );
            assert!(
                prediction
                    .noise(&schedule, x_t.clone(), &t, short.clone())
                    .is_err()
            );
        }
        let json = serde_json::to_string(&Prediction::Sample).unwrap();
        assert_eq!(json, "\"sample\"");
    }
}
