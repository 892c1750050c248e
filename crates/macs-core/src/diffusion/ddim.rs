//! [`sample_ddim`]: the strided sampler of Song et al. (DDIM), for interactive use.
//!
//! It visits only a subsequence τ of the T trained steps and jumps between them through x̂₀,
//! so 30 network evaluations stand in for 300 (10× faster in `notes/toy-ddpm.md`). The price,
//! measured there: more high-frequency jitter than ancestral DDPM. Check accelerations, not
//! only positions, before relying on it.

use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};

use super::predictor::denoise;
use super::{ClipRange, DiffusionError, NoisePredictor, NoiseSchedule, NoiseSource};

/// Settings of [`sample_ddim`]. Serializable so that an inference config can record them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DdimOptions {
    /// How many of the T steps to visit (network evaluations); 30 by default.
    pub sampling_steps: usize,
    /// η ∈ [0, 1]: 0 (the default) is the deterministic DDIM, where the seed only chooses the
    /// starting noise; 1 with every step visited is ancestral DDPM with σ² = β̃.
    pub eta: f64,
    /// Clamp x̂₀ into this range at every step; off by default.
    pub clip_x0: Option<ClipRange>,
}

impl Default for DdimOptions {
    fn default() -> Self {
        Self {
            sampling_steps: 30,
            eta: 0.0,
            clip_x0: None,
        }
    }
}

/// The visited steps τ, ascending: `sampling_steps` indices spread evenly over `0..steps`,
/// always including T − 1 (so the chain starts where x is closest to the pure noise it is
/// initialised with) and, from two steps on, 0 (a single step jumps from T − 1 straight to
/// x̂₀). For T = 300 and 30 steps: 0, 10, 21, …, 289, 299.
///
/// # Errors
///
/// [`DiffusionError::InvalidSamplingSteps`] unless 1 ≤ `sampling_steps` ≤ `steps`.
pub fn ddim_timesteps(steps: usize, sampling_steps: usize) -> Result<Vec<usize>, DiffusionError> {
    if sampling_steps == 0 || sampling_steps > steps {
        return Err(DiffusionError::InvalidSamplingSteps {
            sampling_steps,
            steps,
        });
    }
    if sampling_steps == 1 {
        return Ok(vec![steps - 1]);
    }
    // Rounded i (T − 1)/(S − 1): strictly increasing because the spacing is at least 1.
    let (span, intervals) = (steps - 1, sampling_steps - 1);
    Ok((0..sampling_steps)
        .map(|i| (i * span + intervals / 2) / intervals)
        .collect())
}

/// Draws samples of `shape` (`[batch, …]`) with DDIM over [`ddim_timesteps`].
///
/// From x ~ N(0, I) at τ_k = T − 1 it goes, for each visited step τ_k to the previous one τ_{k−1}
/// (ᾱ = 1 past the first), through x̂₀ (Eq. 7, clipped if asked; ε̂ is then re-derived from it):
/// x ← √ᾱ_{τ_{k−1}} x̂₀ + √(1 − ᾱ_{τ_{k−1}} − σ²) ε̂ + σ z, with
/// σ = η √((1 − ᾱ_{τ_{k−1}})/(1 − ᾱ_{τ_k})) √(1 − ᾱ_{τ_k}/ᾱ_{τ_{k−1}}). The last update
/// returns x̂₀ itself. Noise z is drawn only where σ > 0; all of it comes from `seed`.
///
/// # Errors
///
/// [`DiffusionError::InvalidSamplingSteps`] for a step count outside 1..=T,
/// [`DiffusionError::InvalidEta`] for η outside [0, 1], and
/// [`DiffusionError::ShapeMismatch`] when the predictor returns a tensor of another shape.
///
/// # Example
///
/// ```
/// use burn::tensor::{Device, Tensor};
/// use macs_core::diffusion::{DdimOptions, NoiseSchedule, sample_ddim};
///
/// let device = Device::flex();
/// let schedule = NoiseSchedule::linear(300)?;
/// let mut calls = 0;
/// // A stand-in for a trained network: predicts no noise at all.
/// let mut predictor = |x_t: Tensor<3>, _t: &[usize]| {
///     calls += 1;
///     x_t.zeros_like()
/// };
/// let x = sample_ddim(&schedule, &mut predictor, [1, 9, 120], &device, 1, &DdimOptions::default())?;
/// assert_eq!(x.dims(), [1, 9, 120]);
/// assert_eq!(calls, 30);
/// # Ok::<(), macs_core::diffusion::DiffusionError>(())
/// ```
pub fn sample_ddim<const D: usize>(
    schedule: &NoiseSchedule,
    predictor: &mut impl NoisePredictor<D>,
    shape: [usize; D],
    device: &Device,
    seed: u64,
    options: &DdimOptions,
) -> Result<Tensor<D>, DiffusionError> {
    let eta = options.eta;
    if !(0.0..=1.0).contains(&eta) {
        return Err(DiffusionError::InvalidEta { eta });
    }
    let visited = ddim_timesteps(schedule.steps(), options.sampling_steps)?;
    let alpha_bar = schedule.alphas_cumprod();
    let mut source = NoiseSource::new(seed);
    let mut x = source.gaussian(shape, device); // [batch, …]
    for k in (0..visited.len()).rev() {
        let t = visited[k];
        let now = alpha_bar[t];
        let prev = if k == 0 {
            1.0
        } else {
            alpha_bar[visited[k - 1]]
        };
        let denoised = denoise(schedule, predictor, &x, t, options.clip_x0)?;
        let sigma = eta * ((1.0 - prev) / (1.0 - now) * (1.0 - now / prev)).sqrt();
        let direction = (1.0 - prev - sigma * sigma).max(0.0).sqrt();
        x = denoised.x0 * prev.sqrt() + denoised.eps * direction;
        if sigma > 0.0 {
            x = x + source.gaussian(shape, device) * sigma;
        }
    }
    Ok(x)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::super::test_support::values;
    use super::super::{DdpmOptions, sample_ddpm};
    use super::*;

    #[test]
    fn timesteps_are_spread_evenly_and_include_both_ends() {
        let taus = ddim_timesteps(300, 30).unwrap();
        assert_eq!(taus.len(), 30);
        assert_eq!((taus[0], taus[1], taus[29]), (0, 10, 299));
        assert!(taus.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(ddim_timesteps(5, 5).unwrap(), vec![0, 1, 2, 3, 4]);
        assert_eq!(ddim_timesteps(150, 1).unwrap(), vec![149]);
        for steps in 1..40 {
            for sampling in 1..=steps {
                let taus = ddim_timesteps(steps, sampling).unwrap();
                assert_eq!(taus.len(), sampling);
                assert!(taus.windows(2).all(|w| w[0] < w[1]));
                assert_eq!(taus.last(), Some(&(steps - 1)));
            }
        }
        for sampling in [0, 301] {
            assert_eq!(
                ddim_timesteps(300, sampling),
                Err(DiffusionError::InvalidSamplingSteps {
                    sampling_steps: sampling,
                    steps: 300
                })
            );
        }
    }

    #[test]
    fn an_oracle_predictor_makes_ddim_reproduce_x0() {
        let device = Device::flex();
        let shape = [3, 4, 12];
        let x0: Tensor<3> = NoiseSource::new(5).gaussian(shape, &device).mul_scalar(0.5);
        for schedule in [
            NoiseSchedule::linear(300).unwrap(),
            NoiseSchedule::cosine(300).unwrap(),
        ] {
            for (sampling_steps, eta) in [(30, 0.0), (30, 1.0), (1, 0.0), (300, 0.5)] {
                for clip_x0 in [None, Some(ClipRange::symmetric(4.0).unwrap())] {
                    let mut oracle = |x_t: Tensor<3>, t: &[usize]| {
                        schedule.noise_from_x0(x_t, t, x0.clone()).unwrap()
                    };
                    let options = DdimOptions {
                        sampling_steps,
                        eta,
                        clip_x0,
                    };
                    let x = sample_ddim(&schedule, &mut oracle, shape, &device, 8, &options);
                    // One step jumps from T − 1 straight to x̂₀, multiplying the f32 rounding
                    // of x_t by 1/√ᾱ_{T−1} (≈ 6 000 for the cosine schedule); with more steps
                    // the last update starts from t = 0 and the error stays near 1e-7.
                    let tolerance = if sampling_steps == 1 {
                        1e-6 / schedule.sqrt_alphas_cumprod()[299]
                    } else {
                        1e-5
                    };
                    let error = (x.unwrap() - x0.clone()).abs().max().into_scalar::<f32>();
                    assert!(
                        f64::from(error) < tolerance,
                        "{sampling_steps} steps, eta {eta}, clip {clip_x0:?}: {error}"
                    );
                }
            }
        }
    }

    #[test]
    fn ddim_is_deterministic_per_seed_and_differs_across_seeds() {
        let device = Device::flex();
        let schedule = NoiseSchedule::linear(100).unwrap();
        let mut prior =
            |x_t: Tensor<3>, t: &[usize]| x_t * schedule.sqrt_one_minus_alphas_cumprod()[t[0]];
        for eta in [0.0, 1.0] {
            let options = DdimOptions {
                sampling_steps: 20,
                eta,
                clip_x0: None,
            };
            let mut run = |seed| {
                values(
                    sample_ddim(&schedule, &mut prior, [2, 3, 10], &device, seed, &options)
                        .unwrap(),
                )
            };
            let a = run(4);
            assert_eq!(a, run(4), "same seed, same bits (eta {eta})");
            assert_ne!(a, run(5));
        }
    }

    #[test]
    fn ddim_with_every_step_and_eta_1_is_ancestral_ddpm_with_the_posterior_variance() {
        // Song et al.: σ(η = 1) is √β̃_t and the mean equals the posterior mean; both samplers
        // draw their noise in the same order, so even a non-oracle predictor agrees.
        let device = Device::flex();
        let schedule = NoiseSchedule::linear(60).unwrap();
        let mut prior = |x_t: Tensor<3>, t: &[usize]| {
            x_t.clone().sin() * schedule.sqrt_one_minus_alphas_cumprod()[t[0]]
        };
        let options = DdimOptions {
            sampling_steps: 60,
            eta: 1.0,
            clip_x0: None,
        };
        let ddim = sample_ddim(&schedule, &mut prior, [2, 3, 10], &device, 9, &options).unwrap();
        let ddpm = sample_ddpm(
            &schedule,
            &mut prior,
            [2, 3, 10],
            &device,
            9,
            &DdpmOptions::default(),
        )
        .unwrap();
        assert!(ddim.all_close(ddpm, Some(1e-4), Some(1e-4)));
    }

    #[test]
    fn bad_options_are_errors() {
        let device = Device::flex();
        let schedule = NoiseSchedule::linear(10).unwrap();
        let mut zero = |x_t: Tensor<3>, _: &[usize]| x_t.zeros_like();
        for eta in [-0.1, 1.5, f64::NAN] {
            let options = DdimOptions {
                eta,
                sampling_steps: 5,
                clip_x0: None,
            };
            let error = sample_ddim(&schedule, &mut zero, [1, 1, 4], &device, 0, &options);
            assert!(matches!(error, Err(DiffusionError::InvalidEta { .. })));
        }
        // The default 30 steps do not fit a 10-step schedule.
        let error = sample_ddim(
            &schedule,
            &mut zero,
            [1, 1, 4],
            &device,
            0,
            &DdimOptions::default(),
        );
        assert!(matches!(
            error,
            Err(DiffusionError::InvalidSamplingSteps {
                sampling_steps: 30,
                steps: 10
            })
        ));
        let options: DdimOptions = serde_json::from_str(r#"{"eta":0.5}"#).unwrap();
        assert_eq!((options.sampling_steps, options.eta), (30, 0.5));
    }

    /// Under a Gaussian prior (x₀ ~ N(0, I), whose best noise guess is ε̂ = √(1 − ᾱ_t)·x_t),
    /// deterministic DDIM multiplies x by √(ᾱ_prev·ᾱ_t) + √((1 − ᾱ_prev)(1 − ᾱ_t)) at each
    /// visited step: strided jumps are checked against their own ᾱ pairs, which an oracle
    /// predictor (right whatever x_t) cannot do.
    #[test]
    fn strided_ddim_under_a_gaussian_prior_scales_the_noise_by_each_jump() {
        let device = Device::flex();
        let shape = [2, 3, 8];
        for schedule in [
            NoiseSchedule::linear(300).unwrap(),
            NoiseSchedule::cosine(300).unwrap(),
        ] {
            let mut prior =
                |x_t: Tensor<3>, t: &[usize]| x_t * schedule.sqrt_one_minus_alphas_cumprod()[t[0]];
            let options = DdimOptions::default();
            let x = sample_ddim(&schedule, &mut prior, shape, &device, 4, &options).unwrap();
            let alpha_bar = schedule.alphas_cumprod();
            let taus = ddim_timesteps(300, 30).unwrap();
            let mut expected = 1.0;
            for k in (0..taus.len()).rev() {
                let now = alpha_bar[taus[k]];
                let prev = if k == 0 { 1.0 } else { alpha_bar[taus[k - 1]] };
                expected *= (prev * now).sqrt() + ((1.0 - prev) * (1.0 - now)).sqrt();
            }
            let start = NoiseSource::new(4).gaussian(shape, &device);
            for (got, noise) in values(x).into_iter().zip(values(start)) {
                // f32 over 30 steps: a few parts in 10⁶ (a jump from the wrong ᾱ moves the
                // product by 3 %).
                let want = expected * f64::from(noise);
                assert!(
                    (f64::from(got) - want).abs() < 1e-5 * (1.0 + want.abs()),
                    "{got} against {want}"
                );
            }
        }
    }

    /// A clamped x̂₀ is what the chain continues from: the next x is built from it and from
    /// the noise re-derived from it, and the result is the clamped x₀.
    #[test]
    fn clipping_clamps_x0_and_the_chain_goes_on_from_the_clamped_value() {
        let device = Device::flex();
        let shape = [1, 2, 6];
        let schedule = NoiseSchedule::linear(100).unwrap();
        let x0: Tensor<3> = NoiseSource::new(3).gaussian(shape, &device).mul_scalar(3.0);
        let range = ClipRange::symmetric(1.0).unwrap();
        let mut seen = Vec::new();
        let mut oracle = |x_t: Tensor<3>, t: &[usize]| {
            seen.push(x_t.clone());
            schedule.noise_from_x0(x_t, t, x0.clone()).unwrap()
        };
        let options = DdimOptions {
            sampling_steps: 2,
            eta: 0.0,
            clip_x0: Some(range),
        };
        let x = sample_ddim(&schedule, &mut oracle, shape, &device, 6, &options).unwrap();
        let clamped = values(range.apply(x0.clone()));
        assert!(
            values(x0.clone()).iter().any(|v| v.abs() > 1.0),
            "something to clamp"
        );
        for (got, want) in values(x).into_iter().zip(&clamped) {
            assert!((got - want).abs() < 1e-5, "{got} against {want}");
        }
        // The second network call sees √ᾱ_0·clamp(x₀) + √(1 − ᾱ_0)·ε̂, with ε̂ re-derived from
        // x_T and the clamped x̂₀.
        let (now, prev) = (schedule.alphas_cumprod()[99], schedule.alphas_cumprod()[0]);
        let start = values(NoiseSource::new(6).gaussian(shape, &device));
        let second = values(seen[1].clone());
        for ((got, x_t), c) in second.into_iter().zip(start).zip(&clamped) {
            let (x_t, c) = (f64::from(x_t), f64::from(*c));
            let eps = (x_t - now.sqrt() * c) / (1.0 - now).sqrt();
            let want = prev.sqrt() * c + (1.0 - prev).sqrt() * eps;
            assert!((f64::from(got) - want).abs() < 1e-4, "{got} against {want}");
        }
    }
}
