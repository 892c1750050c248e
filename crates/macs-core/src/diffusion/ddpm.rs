//! [`sample_ddpm`]: ancestral sampling (Eq. 5), T network evaluations from pure noise to x₀.

use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};

use super::predictor::denoise;
use super::{ClipRange, DiffusionError, NoisePredictor, NoiseSchedule, NoiseSource};

/// The variance σ_t² of each reverse step p(x_{t−1} | x_t) = N(μ_θ, σ_t² I).
///
/// Ho et al. found both choices give similar sample quality for images; for motion the choice
/// matters: σ² = β_t re-injects more noise at the last steps than the posterior has, and that
/// noise is what the second differences of a slow, heavy motion show as jitter.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DdpmVariance {
    /// σ_t² = β_t, the upper bound (exact when the data is itself N(0, I)).
    Beta,
    /// σ_t² = β̃_t = β_t (1 − ᾱ_{t−1}) / (1 − ᾱ_t), the lower bound (exact for a single data
    /// point). The default: in `notes/toy-ddpm.md` it roughly halved the excess acceleration of
    /// slow motions at unchanged amplitudes.
    #[default]
    Posterior,
}

/// Settings of [`sample_ddpm`]. Serializable so that an inference config can record them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DdpmOptions {
    /// The reverse-step variance; [`DdpmVariance::Posterior`] by default.
    pub variance: DdpmVariance,
    /// Clamp x̂₀ into this range at every step; off by default.
    pub clip_x0: Option<ClipRange>,
}

/// Draws samples of `shape` (`[batch, …]`) by ancestral sampling with the schedule's T steps.
///
/// Starts from x_{T−1} ~ N(0, I) and, for t = T−1 … 0, predicts ε̂, forms x̂₀ (Eq. 7, clipped
/// if asked) and steps to the posterior mean μ̃_t = c₀ x̂₀ + c_t x_t plus σ_t z. The last step
/// (t = 0) adds no noise, so the result is that step's x̂₀. All randomness comes from `seed`
/// through a [`NoiseSource`]: the same seed, predictor and device give the same bits.
///
/// # Errors
///
/// [`DiffusionError::ShapeMismatch`] when the predictor returns a tensor of another shape than
/// its input.
///
/// # Example
///
/// An oracle that knows x₀ makes the sampler return it:
///
/// ```
/// use burn::tensor::{Device, Tensor};
/// use macs_core::diffusion::{DdpmOptions, NoiseSchedule, sample_ddpm};
///
/// let device = Device::flex();
/// let schedule = NoiseSchedule::linear(20)?;
/// let x0 = Tensor::<3>::ones([2, 3, 8], &device);
/// let mut oracle = |x_t: Tensor<3>, t: &[usize]| {
///     schedule.noise_from_x0(x_t, t, x0.clone()).expect("shapes match")
/// };
/// let x = sample_ddpm(&schedule, &mut oracle, [2, 3, 8], &device, 42, &DdpmOptions::default())?;
/// assert!(x.all_close(x0, None, Some(1e-4)));
/// # Ok::<(), macs_core::diffusion::DiffusionError>(())
/// ```
pub fn sample_ddpm<const D: usize>(
    schedule: &NoiseSchedule,
    predictor: &mut impl NoisePredictor<D>,
    shape: [usize; D],
    device: &Device,
    seed: u64,
    options: &DdpmOptions,
) -> Result<Tensor<D>, DiffusionError> {
    let mut source = NoiseSource::new(seed);
    let mut x = source.gaussian(shape, device); // [batch, …]
    for t in (0..schedule.steps()).rev() {
        let denoised = denoise(schedule, predictor, &x, t, options.clip_x0)?;
        let mean = denoised.x0 * schedule.posterior_mean_coef_x0()[t]
            + x * schedule.posterior_mean_coef_xt()[t];
        x = if t == 0 {
            mean
        } else {
            let variance = match options.variance {
                DdpmVariance::Beta => schedule.betas()[t],
                DdpmVariance::Posterior => schedule.posterior_variance()[t],
            };
            mean + source.gaussian(shape, device) * variance.sqrt()
        };
    }
    Ok(x)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::super::test_support::values;
    use super::*;

    fn options(variance: DdpmVariance, clip_x0: Option<ClipRange>) -> DdpmOptions {
        DdpmOptions { variance, clip_x0 }
    }

    #[test]
    fn an_oracle_predictor_makes_ddpm_reproduce_x0() {
        let device = Device::flex();
        let shape = [2, 3, 16, 2];
        let x0: Tensor<4> = NoiseSource::new(99)
            .gaussian(shape, &device)
            .mul_scalar(0.5);
        let clip = Some(ClipRange::symmetric(5.0).unwrap());
        for schedule in [
            NoiseSchedule::linear(150).unwrap(),
            NoiseSchedule::cosine(150).unwrap(),
        ] {
            for variance in [DdpmVariance::Beta, DdpmVariance::Posterior] {
                for clip_x0 in [None, clip] {
                    let mut calls = 0;
                    let mut oracle = |x_t: Tensor<4>, t: &[usize]| {
                        calls += 1;
                        assert_eq!(t, &[150 - calls; 2]);
                        schedule.noise_from_x0(x_t, t, x0.clone()).unwrap()
                    };
                    let options = options(variance, clip_x0);
                    let x = sample_ddpm(&schedule, &mut oracle, shape, &device, 7, &options);
                    assert_eq!(calls, 150);
                    let x = x.unwrap();
                    let error = (x - x0.clone()).abs().max().into_scalar::<f32>();
                    assert!(error < 1e-5, "{variance:?}, clip {clip_x0:?}: {error}");
                }
            }
        }
    }

    #[test]
    fn ddpm_is_deterministic_per_seed_and_differs_across_seeds() {
        let device = Device::flex();
        let schedule = NoiseSchedule::linear(30).unwrap();
        // A non-oracle predictor: the exact ε̂ for data drawn from N(0, I).
        let mut gaussian_prior =
            |x_t: Tensor<3>, t: &[usize]| x_t * schedule.sqrt_one_minus_alphas_cumprod()[t[0]];
        let mut run = |seed| {
            let options = DdpmOptions::default();
            values(
                sample_ddpm(
                    &schedule,
                    &mut gaussian_prior,
                    [2, 3, 10],
                    &device,
                    seed,
                    &options,
                )
                .unwrap(),
            )
        };
        let a = run(1);
        assert_eq!(a, run(1), "same seed, same bits");
        assert_ne!(a, run(2));
    }

    #[test]
    fn beta_variance_is_exact_for_gaussian_data_and_the_posterior_one_is_smaller() {
        // For x₀ ~ N(0, I) every x_t is N(0, I), the optimal ε̂ is √(1 − ᾱ_t) x_t and the true
        // reverse step has variance β_t: the samples must come out with unit variance (times
        // α_0 from the noise-free last step). β̃_t < β_t gives less (0.971 in closed form
        // for T = 50); both runs share their noise draws, so the comparison is not noisy.
        let device = Device::flex();
        let schedule = NoiseSchedule::linear(50).unwrap();
        let mut prior =
            |x_t: Tensor<3>, t: &[usize]| x_t * schedule.sqrt_one_minus_alphas_cumprod()[t[0]];
        let mut variance_of = |variance| {
            let options = options(variance, None);
            let x = sample_ddpm(&schedule, &mut prior, [16, 2, 500], &device, 3, &options);
            let v = values(x.unwrap());
            let n = v.len() as f64;
            let mean = v.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
            assert!(mean.abs() < 0.05, "mean {mean}");
            v.iter()
                .map(|&v| (f64::from(v) - mean).powi(2))
                .sum::<f64>()
                / n
        };
        let beta = variance_of(DdpmVariance::Beta);
        // 16 000 values: the standard error of a variance estimate is about 0.011.
        assert!((beta - 1.0).abs() < 0.04, "variance with σ² = β: {beta}");
        let posterior = variance_of(DdpmVariance::Posterior);
        assert!(
            posterior < beta - 0.015,
            "variance with σ² = β̃: {posterior}"
        );
    }

    #[test]
    fn options_default_to_the_posterior_variance_without_clipping() {
        let options: DdpmOptions = serde_json::from_str("{}").unwrap();
        assert_eq!(options, DdpmOptions::default());
        assert_eq!(options.variance, DdpmVariance::Posterior);
        assert_eq!(options.clip_x0, None);
        let json = r#"{"variance":"beta","clip_x0":[-3.0,3.0]}"#;
        let options: DdpmOptions = serde_json::from_str(json).unwrap();
        assert_eq!(options.variance, DdpmVariance::Beta);
        assert_eq!(options.clip_x0, Some(ClipRange::symmetric(3.0).unwrap()));
    }
}
