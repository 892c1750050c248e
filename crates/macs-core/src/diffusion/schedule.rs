//! [`NoiseSchedule`]: the variances β_t of the forward process and every quantity derived from
//! them, precomputed once in `f64`.
//!
//! # Index convention
//!
//! Steps are **0-based**: index `t` in `0..T` is the paper's step t + 1 (Eq. 4 counts 1..=T).
//! The same index is what a network is conditioned on ([`super::timestep_embedding`]) and
//! what [`NoiseSchedule::noise`] takes. Quantities "at t − 1" use ᾱ_{−1} = 1, so the posterior
//! variance β̃ at index 0 is exactly 0: the last reverse step adds no noise.

use super::{BetaSchedule, DiffusionError};

/// The forward-process variances β_t over T steps and the quantities the forward process
/// (Eq. 4), x̂₀ (Eq. 7) and the samplers (Eq. 5) need, all `f64` and indexed by the 0-based
/// step (see the module docs).
///
/// Built once per model and shared: it is plain data, cheap to clone, and independent of any
/// device, so the same schedule serves training and every sampler.
///
/// # Example
///
/// ```
/// use macs_core::diffusion::NoiseSchedule;
///
/// let schedule = NoiseSchedule::linear(300)?; // TrajDiff's T
/// assert_eq!(schedule.steps(), 300);
/// let product: f64 = schedule.betas().iter().map(|b| 1.0 - b).product();
/// assert!((schedule.alphas_cumprod()[299] - product).abs() < 1e-12);
/// assert_eq!(schedule.posterior_variance()[0], 0.0);
/// # Ok::<(), macs_core::diffusion::DiffusionError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseSchedule {
    betas: Vec<f64>,
    alphas: Vec<f64>,
    alphas_cumprod: Vec<f64>,
    alphas_cumprod_prev: Vec<f64>,
    sqrt_alphas_cumprod: Vec<f64>,
    sqrt_one_minus_alphas_cumprod: Vec<f64>,
    posterior_variance: Vec<f64>,
    posterior_mean_coef_x0: Vec<f64>,
    posterior_mean_coef_xt: Vec<f64>,
}

impl NoiseSchedule {
    /// A schedule of the given family over `steps` steps (T).
    ///
    /// # Errors
    ///
    /// [`DiffusionError::NoSteps`] for T = 0, [`DiffusionError::InvalidScheduleParameter`] for
    /// bad family parameters, and whatever [`NoiseSchedule::from_betas`] rejects.
    pub fn new(kind: BetaSchedule, steps: usize) -> Result<Self, DiffusionError> {
        if steps == 0 {
            return Err(DiffusionError::NoSteps);
        }
        Self::from_betas(kind.betas(steps)?)
    }

    /// The default linear schedule (β from 1e-4 to 0.02) over `steps` steps.
    ///
    /// # Errors
    ///
    /// [`DiffusionError::NoSteps`] for T = 0.
    pub fn linear(steps: usize) -> Result<Self, DiffusionError> {
        Self::new(BetaSchedule::LINEAR, steps)
    }

    /// The cosine schedule of Nichol & Dhariwal over `steps` steps.
    ///
    /// # Errors
    ///
    /// [`DiffusionError::NoSteps`] for T = 0.
    pub fn cosine(steps: usize) -> Result<Self, DiffusionError> {
        Self::new(BetaSchedule::COSINE, steps)
    }

    /// A schedule from explicit β_t, one per step, for schedules outside the two families.
    ///
    /// # Errors
    ///
    /// [`DiffusionError::NoSteps`] for no betas, [`DiffusionError::NonFinite`] for a NaN or
    /// infinite β (or a ᾱ_t so small that 1/√ᾱ_t is no f32, which would make x̂₀ infinite),
    /// [`DiffusionError::BetaOutOfRange`] for a β outside (0, 1).
    pub fn from_betas(betas: Vec<f64>) -> Result<Self, DiffusionError> {
        if betas.is_empty() {
            return Err(DiffusionError::NoSteps);
        }
        for (step, &beta) in betas.iter().enumerate() {
            if !beta.is_finite() {
                return Err(DiffusionError::NonFinite {
                    quantity: "beta",
                    step,
                    value: beta,
                });
            }
            if !(beta > 0.0 && beta < 1.0) {
                return Err(DiffusionError::BetaOutOfRange { step, beta });
            }
        }
        let alphas: Vec<f64> = betas.iter().map(|b| 1.0 - b).collect();
        let alphas_cumprod: Vec<f64> = alphas
            .iter()
            .scan(1.0, |product, a| {
                *product *= a;
                Some(*product)
            })
            .collect();
        // The networks compute in f32: 1/√ᾱ (x̂₀ from ε̂) must be an f32 number too, which
        // fails from ᾱ < 8.6e-78 on, long before ᾱ itself underflows f64.
        let usable = |a: f64| a > 0.0 && a.is_finite() && ((1.0 / a.sqrt()) as f32).is_finite();
        if let Some((step, &value)) = alphas_cumprod
            .iter()
            .enumerate()
            .find(|(_, a)| !usable(**a))
        {
            return Err(DiffusionError::NonFinite {
                quantity: "alpha_bar",
                step,
                value,
            });
        }
        let alphas_cumprod_prev: Vec<f64> = std::iter::once(1.0)
            .chain(alphas_cumprod.iter().copied())
            .take(betas.len())
            .collect();
        let one_minus = |a: f64| 1.0 - a;
        let zip = || {
            betas
                .iter()
                .zip(&alphas)
                .zip(alphas_cumprod.iter().zip(&alphas_cumprod_prev))
                .map(|((&b, &a), (&ab, &ab_prev))| (b, a, ab, ab_prev))
        };
        let schedule = Self {
            sqrt_alphas_cumprod: alphas_cumprod.iter().map(|a| a.sqrt()).collect(),
            sqrt_one_minus_alphas_cumprod: alphas_cumprod
                .iter()
                .map(|&a| one_minus(a).sqrt())
                .collect(),
            posterior_variance: zip()
                .map(|(b, _, ab, ab_prev)| b * one_minus(ab_prev) / one_minus(ab))
                .collect(),
            posterior_mean_coef_x0: zip()
                .map(|(b, _, ab, ab_prev)| b * ab_prev.sqrt() / one_minus(ab))
                .collect(),
            posterior_mean_coef_xt: zip()
                .map(|(_, a, ab, ab_prev)| one_minus(ab_prev) * a.sqrt() / one_minus(ab))
                .collect(),
            betas,
            alphas,
            alphas_cumprod,
            alphas_cumprod_prev,
        };
        schedule.check_derived()?;
        Ok(schedule)
    }

    /// Rejects a β so small that 1 − β rounds to 1: 1 − ᾱ_0 is then 0 and the posterior
    /// quantities divide by it.
    fn check_derived(&self) -> Result<(), DiffusionError> {
        let derived: [(&'static str, &[f64]); 3] = [
            ("posterior_variance", &self.posterior_variance),
            ("posterior_mean_coef_x0", &self.posterior_mean_coef_x0),
            ("posterior_mean_coef_xt", &self.posterior_mean_coef_xt),
        ];
        for (quantity, values) in derived {
            if let Some((step, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(DiffusionError::NonFinite {
                    quantity,
                    step,
                    value,
                });
            }
        }
        Ok(())
    }

    /// The number of diffusion steps T.
    pub fn steps(&self) -> usize {
        self.betas.len()
    }

    /// β_t, the variance the forward process adds at step t.
    pub fn betas(&self) -> &[f64] {
        &self.betas
    }

    /// α_t = 1 − β_t.
    pub fn alphas(&self) -> &[f64] {
        &self.alphas
    }

    /// ᾱ_t = ∏_{s ≤ t} α_s: how much of x₀ survives in x_t (the paper writes α_t for this).
    pub fn alphas_cumprod(&self) -> &[f64] {
        &self.alphas_cumprod
    }

    /// ᾱ_{t−1}, with ᾱ_{−1} = 1 at index 0.
    pub fn alphas_cumprod_prev(&self) -> &[f64] {
        &self.alphas_cumprod_prev
    }

    /// √ᾱ_t, the weight of x₀ in x_t (Eq. 4).
    pub fn sqrt_alphas_cumprod(&self) -> &[f64] {
        &self.sqrt_alphas_cumprod
    }

    /// √(1 − ᾱ_t), the weight of ε in x_t (Eq. 4).
    pub fn sqrt_one_minus_alphas_cumprod(&self) -> &[f64] {
        &self.sqrt_one_minus_alphas_cumprod
    }

    /// β̃_t = β_t (1 − ᾱ_{t−1}) / (1 − ᾱ_t), the variance of q(x_{t−1} | x_t, x₀); exactly 0 at
    /// index 0. The default reverse-step variance of [`super::sample_ddpm`].
    pub fn posterior_variance(&self) -> &[f64] {
        &self.posterior_variance
    }

    /// The weight of x₀ in the posterior mean μ̃_t = c₀ x₀ + c_t x_t:
    /// c₀ = β_t √ᾱ_{t−1} / (1 − ᾱ_t) (1 at index 0).
    pub fn posterior_mean_coef_x0(&self) -> &[f64] {
        &self.posterior_mean_coef_x0
    }

    /// The weight of x_t in the posterior mean: c_t = (1 − ᾱ_{t−1}) √α_t / (1 − ᾱ_t) (0 at
    /// index 0).
    pub fn posterior_mean_coef_xt(&self) -> &[f64] {
        &self.posterior_mean_coef_xt
    }

    /// `Ok(())` when `t` is a step of this schedule.
    pub(crate) fn check_timestep(&self, t: usize) -> Result<(), DiffusionError> {
        if t < self.steps() {
            Ok(())
        } else {
            Err(DiffusionError::TimestepOutOfRange {
                t,
                steps: self.steps(),
            })
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * (1.0 + b.abs())
    }

    #[test]
    fn linear_schedule_matches_the_closed_forms() {
        for steps in [1, 2, 150, 300] {
            let s = NoiseSchedule::linear(steps).unwrap();
            assert_eq!(s.steps(), steps);
            assert_eq!(s.betas()[0], 1e-4);
            if steps > 1 {
                assert!(close(s.betas()[steps - 1], 0.02));
                assert!(close(
                    s.betas()[1] - s.betas()[0],
                    0.0199 / (steps - 1) as f64
                ));
            }
            let mut product = 1.0;
            for t in 0..steps {
                let beta = s.betas()[t];
                product *= 1.0 - beta;
                let prev = if t == 0 {
                    1.0
                } else {
                    s.alphas_cumprod()[t - 1]
                };
                assert!(close(s.alphas()[t], 1.0 - beta));
                assert!(close(s.alphas_cumprod()[t], product));
                assert_eq!(s.alphas_cumprod_prev()[t], prev);
                assert!(close(s.sqrt_alphas_cumprod()[t], product.sqrt()));
                assert!(close(
                    s.sqrt_one_minus_alphas_cumprod()[t],
                    (1.0 - product).sqrt()
                ));
                let tilde = beta * (1.0 - prev) / (1.0 - product);
                assert!(close(s.posterior_variance()[t], tilde));
                assert!(s.posterior_variance()[t] <= beta);
                assert!(close(
                    s.posterior_mean_coef_x0()[t],
                    beta * prev.sqrt() / (1.0 - product)
                ));
            }
            // ᾱ_{−1} = 1: no posterior noise at the last reverse step, whose mean is x̂₀.
            assert_eq!(s.posterior_variance()[0], 0.0);
            assert!(close(s.posterior_mean_coef_x0()[0], 1.0));
            assert_eq!(s.posterior_mean_coef_xt()[0], 0.0);
        }
    }

    #[test]
    fn invalid_schedules_are_errors() {
        assert_eq!(NoiseSchedule::linear(0), Err(DiffusionError::NoSteps));
        assert_eq!(NoiseSchedule::cosine(0), Err(DiffusionError::NoSteps));
        assert_eq!(
            NoiseSchedule::from_betas(vec![]),
            Err(DiffusionError::NoSteps)
        );
        for beta in [0.0, 1.0, -0.1, 1.5] {
            assert_eq!(
                NoiseSchedule::from_betas(vec![0.1, beta]),
                Err(DiffusionError::BetaOutOfRange { step: 1, beta })
            );
        }
        let error = NoiseSchedule::from_betas(vec![f64::NAN]).unwrap_err();
        assert!(matches!(
            error,
            DiffusionError::NonFinite {
                quantity: "beta",
                step: 0,
                ..
            }
        ));
        assert!(NoiseSchedule::from_betas(vec![0.1, f64::INFINITY]).is_err());
        // 2 000 steps of β = 0.9999 underflow ᾱ to 0: x̂₀ would divide by zero.
        let error = NoiseSchedule::from_betas(vec![0.9999; 2000]).unwrap_err();
        assert!(matches!(
            error,
            DiffusionError::NonFinite {
                quantity: "alpha_bar",
                ..
            }
        ));
        assert!(error.to_string().contains("alpha_bar"));
        // 80 steps of β = 0.9 leave ᾱ = 1e-80, a fine f64 whose 1/√ᾱ is no f32.
        assert!(matches!(
            NoiseSchedule::from_betas(vec![0.9; 80]),
            Err(DiffusionError::NonFinite {
                quantity: "alpha_bar",
                step: 77..,
                ..
            })
        ));
        // 1 − 1e-20 rounds to 1: the posterior would divide 0 by 0.
        assert!(matches!(
            NoiseSchedule::from_betas(vec![1e-20, 0.1]),
            Err(DiffusionError::NonFinite { step: 0, .. })
        ));
    }
}
