//! [`BetaSchedule`]: the families of forward-process variances β_t (linear, cosine) that a
//! [`super::NoiseSchedule`] is built from.

use serde::{Deserialize, Serialize};

use super::DiffusionError;

/// How the variances β_t are laid out over the steps.
///
/// Serializable so that a model's config can record which schedule it was trained with (a
/// model must be sampled with the schedule it learned).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum BetaSchedule {
    /// β_t evenly spaced from `beta_start` to `beta_end` (Ho et al. 2020; what the paper uses
    /// through Dabral et al.). With T = 1 the single β is `beta_start`.
    Linear {
        /// β at index 0.
        beta_start: f64,
        /// β at index T − 1.
        beta_end: f64,
    },
    /// Nichol & Dhariwal (2021): ᾱ(t) = f(t)/f(0), f(t) = cos²(((t/T) + s)/(1 + s) · π/2),
    /// β_t = min(1 − ᾱ(t+1)/ᾱ(t), `max_beta`). It destroys information more evenly than the
    /// linear schedule and reaches pure noise at t = T for any T, where Ho et al.'s linear
    /// endpoints, set for T = 1000, leave √ᾱ_T = 0.22 of the data at T = 300 and 0.47 at 150.
    Cosine {
        /// The offset s that keeps β_0 from being vanishingly small (0.008 in the paper).
        offset: f64,
        /// The cap on β near t = T, where the formula approaches 1 (0.999 in the paper).
        max_beta: f64,
    },
}

impl BetaSchedule {
    /// The linear schedule 1e-4 … 0.02 of Ho et al., measured here in `notes/toy-ddpm.md`.
    pub const LINEAR: BetaSchedule = BetaSchedule::linear_to(0.02);

    /// [`BetaSchedule::LINEAR`]'s first β with another last one: the one knob that sets how
    /// much of the data the last step keeps (√ᾱ_T), for a step count far from Ho et al.'s 1000.
    pub const fn linear_to(beta_end: f64) -> BetaSchedule {
        BetaSchedule::Linear {
            beta_start: 1e-4,
            beta_end,
        }
    }

    /// The cosine schedule with the constants of Nichol & Dhariwal (s = 0.008, β ≤ 0.999).
    pub const COSINE: BetaSchedule = BetaSchedule::Cosine {
        offset: 0.008,
        max_beta: 0.999,
    };

    /// The β_t of this schedule over `steps` steps, before validation.
    pub(crate) fn betas(self, steps: usize) -> Result<Vec<f64>, DiffusionError> {
        match self {
            BetaSchedule::Linear {
                beta_start,
                beta_end,
            } => {
                let last = steps.saturating_sub(1).max(1) as f64;
                Ok((0..steps)
                    .map(|t| beta_start + (beta_end - beta_start) * t as f64 / last)
                    .collect())
            }
            BetaSchedule::Cosine { offset, max_beta } => {
                if !(offset.is_finite() && offset >= 0.0) {
                    return Err(DiffusionError::InvalidScheduleParameter {
                        name: "offset",
                        value: offset,
                        reason: "must be finite and non-negative",
                    });
                }
                if !(max_beta > 0.0 && max_beta < 1.0) {
                    return Err(DiffusionError::InvalidScheduleParameter {
                        name: "max_beta",
                        value: max_beta,
                        reason: "must lie strictly between 0 and 1",
                    });
                }
                let f = |t: usize| {
                    let phase = (t as f64 / steps as f64 + offset) / (1.0 + offset);
                    (phase * std::f64::consts::FRAC_PI_2).cos().powi(2)
                };
                Ok((0..steps)
                    .map(|t| (1.0 - f(t + 1) / f(t)).min(max_beta))
                    .collect())
            }
        }
    }
}

impl Default for BetaSchedule {
    /// [`BetaSchedule::LINEAR`], the schedule the paper's models were trained with.
    fn default() -> Self {
        BetaSchedule::LINEAR
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::super::NoiseSchedule;
    use super::*;

    #[test]
    fn cosine_schedule_follows_nichol_dhariwal() {
        let steps = 300;
        let s = NoiseSchedule::cosine(steps).unwrap();
        let f = |t: f64| {
            ((t / steps as f64 + 0.008) / 1.008 * std::f64::consts::FRAC_PI_2)
                .cos()
                .powi(2)
        };
        for t in 0..steps {
            assert!(s.betas()[t] > 0.0 && s.betas()[t] <= 0.999);
            if t > 0 {
                assert!(s.alphas_cumprod()[t] < s.alphas_cumprod()[t - 1]);
            }
        }
        // Unclipped steps reproduce ᾱ(t) = f(t + 1) / f(0) exactly.
        for t in [0, 1, 50, 150, 290] {
            assert!((s.alphas_cumprod()[t] - f(t as f64 + 1.0) / f(0.0)).abs() < 1e-12);
        }
        // Only the last step hits the cap.
        assert_eq!(s.betas()[steps - 1], 0.999);
        assert!(s.betas()[steps - 2] < 0.999);
    }

    #[test]
    fn invalid_family_parameters_are_errors() {
        let linear = BetaSchedule::Linear {
            beta_start: 0.0,
            beta_end: 0.02,
        };
        assert!(matches!(
            NoiseSchedule::new(linear, 10),
            Err(DiffusionError::BetaOutOfRange { step: 0, .. })
        ));
        let cosine = BetaSchedule::Cosine {
            offset: 0.008,
            max_beta: 1.0,
        };
        assert!(matches!(
            NoiseSchedule::new(cosine, 10),
            Err(DiffusionError::InvalidScheduleParameter {
                name: "max_beta",
                ..
            })
        ));
    }

    #[test]
    fn the_schedule_family_round_trips_through_json() {
        for kind in [BetaSchedule::LINEAR, BetaSchedule::COSINE] {
            let json = serde_json::to_string(&kind).unwrap();
            assert_eq!(serde_json::from_str::<BetaSchedule>(&json).unwrap(), kind);
        }
        assert_eq!(BetaSchedule::default(), BetaSchedule::LINEAR);
    }
}
