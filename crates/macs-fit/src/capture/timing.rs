//! How long a stroke takes: the minimum-jerk time law, and the duration a subject picks for a
//! path given the object's mass.
//!
//! A stroke is a path shape `q(u)`, `u ∈ [0, 1]`, traversed with the minimum-jerk law
//! `u = s(t/T)`, `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵` (Flash and Hogan 1985). Its duration `T` is the largest
//! of three bounds, each from the subject's limits rather than from a per-mass table:
//!
//! - **speed**: the peak hand speed stays below the subject's comfortable speed;
//! - **force**: the force the hands apply, `m·(a + g·ŷ)`, stays within the force budget at every
//!   instant (the hard limit);
//! - **effort**: `T` minimises `T + w·∫|m·a|² dt / F²`, a trade of time against dynamic effort
//!   (squared force relative to the budget `F`, weighted by the subject's effort aversion `w`).
//!   For a path with `Q = ∫|q''|² dτ` the integral is `m²·Q/T³`, so the optimum is
//!   `T = (3·w·m²·Q / F²)^¼`: heavier objects move more slowly even below the force limit, as
//!   people do.
//!
//! Light objects end up speed-bound (timing nearly independent of mass), heavy ones effort- and
//! force-bound (`T` grows like `√m`): the regime change of the paper's Fig. 4.

use glam::DVec3;

/// Standard gravity, m/s².
pub const GRAVITY_M_S2: f64 = 9.81;

/// The minimum-jerk profile `s(τ)` and its first two derivatives with respect to `τ`.
pub fn minimum_jerk(tau: f64) -> (f64, f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let t2 = t * t;
    let t3 = t2 * t;
    (
        t3 * (10.0 - 15.0 * t + 6.0 * t2),
        t2 * (30.0 - 60.0 * t + 30.0 * t2),
        t * (60.0 - 180.0 * t + 120.0 * t2),
    )
}

/// A path the object follows during one stroke, parameterised by `u ∈ [0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PathShape {
    /// A straight move.
    Line {
        /// Start point.
        from: DVec3,
        /// End point.
        to: DVec3,
    },
    /// Whole turns of a circle that start and end at `centre + radius·first`.
    Circle {
        /// Centre of the circle.
        centre: DVec3,
        /// Unit vector from the centre to the start point.
        first: DVec3,
        /// Unit vector a quarter turn further along.
        second: DVec3,
        /// Radius in metres.
        radius_m: f64,
        /// Number of turns.
        turns: f64,
    },
}

impl PathShape {
    /// Position and first two derivatives with respect to `u`.
    pub fn at(&self, u: f64) -> (DVec3, DVec3, DVec3) {
        match *self {
            PathShape::Line { from, to } => (from + (to - from) * u, to - from, DVec3::ZERO),
            PathShape::Circle {
                centre,
                first,
                second,
                radius_m,
                turns,
            } => {
                let w = std::f64::consts::TAU * turns;
                let (sin, cos) = (w * u).sin_cos();
                let radial = first * cos + second * sin;
                let tangent = second * cos - first * sin;
                (
                    centre + radial * radius_m,
                    tangent * (radius_m * w),
                    -radial * (radius_m * w * w),
                )
            }
        }
    }

    /// Where the path starts.
    pub fn start(&self) -> DVec3 {
        self.at(0.0).0
    }

    /// Where the path ends.
    pub fn end(&self) -> DVec3 {
        self.at(1.0).0
    }

    /// Position, velocity and acceleration at `tau = t/T` of a stroke of duration `T`: the
    /// minimum-jerk law composed with the shape.
    pub fn state(&self, tau: f64, duration_s: f64) -> (DVec3, DVec3, DVec3) {
        let (s, ds, dds) = minimum_jerk(tau);
        let (q, dq, ddq) = self.at(s);
        (
            q,
            dq * ds / duration_s,
            (ddq * ds * ds + dq * dds) / (duration_s * duration_s),
        )
    }
}

/// What limits a subject's strokes with a particular load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrokeLimits {
    /// Mass moved, kg.
    pub mass_kg: f64,
    /// Largest force the supporting hand(s) comfortably apply, N.
    pub force_budget_n: f64,
    /// Comfortable peak speed, m/s.
    pub speed_m_s: f64,
    /// Effort aversion `w`, s.
    pub effort_weight_s: f64,
}

/// Which bound decided a stroke's duration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// The comfortable speed.
    Speed,
    /// The time–effort optimum.
    Effort,
    /// The force budget.
    Force,
}

/// Samples of `τ` used to take maxima and integrals over a stroke.
const SAMPLES: usize = 256;

/// Why a stroke cannot be planned.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TimingError {
    /// The budget does not even hold the object still.
    #[error("a {mass_kg} kg object weighs more than the {force_budget_n:.0} N force budget allows")]
    TooHeavy {
        /// The mass.
        mass_kg: f64,
        /// The budget.
        force_budget_n: f64,
    },
}

impl StrokeLimits {
    /// The duration of a stroke along `shape` and which bound set it.
    pub fn duration(&self, shape: &PathShape) -> Result<(f64, Bound), TimingError> {
        let specific = self.force_budget_n / self.mass_kg;
        if specific <= GRAVITY_M_S2 * 1.02 {
            return Err(TimingError::TooHeavy {
                mass_kg: self.mass_kg,
                force_budget_n: self.force_budget_n,
            });
        }
        // Speed: the peak of |q'(s(τ))·s'(τ)| over the unit-time stroke.
        let mut peak_unit_speed: f64 = 0.0;
        let mut jerk_energy = 0.0;
        for i in 0..=SAMPLES {
            let tau = i as f64 / SAMPLES as f64;
            let (_, v, a) = shape.state(tau, 1.0);
            peak_unit_speed = peak_unit_speed.max(v.length());
            jerk_energy += a.length_squared() / (SAMPLES + 1) as f64;
        }
        let speed = peak_unit_speed / self.speed_m_s;
        let effort = (3.0 * self.effort_weight_s * (self.mass_kg * self.mass_kg) * jerk_energy
            / (self.force_budget_n * self.force_budget_n))
            .powf(0.25);
        // Force: the feasible durations are those above a threshold (the unit acceleration
        // shrinks like 1/T²), so bisect between a surely infeasible and a feasible duration.
        let feasible = |duration: f64| self.peak_force_n(shape, duration) <= self.force_budget_n;
        let mut lo = 1e-3;
        let mut hi = speed.max(effort).max(1e-2);
        while !feasible(hi) {
            hi *= 2.0;
        }
        let force = if feasible(lo) {
            lo
        } else {
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if feasible(mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            hi
        };
        Ok(if force >= speed && force >= effort {
            (force, Bound::Force)
        } else if effort >= speed {
            (effort, Bound::Effort)
        } else {
            (speed, Bound::Speed)
        })
    }

    /// The largest supporting force along a stroke of the given duration.
    pub fn peak_force_n(&self, shape: &PathShape, duration_s: f64) -> f64 {
        (0..=SAMPLES)
            .map(|i| {
                let (_, _, a) = shape.state(i as f64 / SAMPLES as f64, duration_s);
                supporting_force_n(self.mass_kg, a)
            })
            .fold(0.0, f64::max)
    }
}

/// The force the hands apply to hold an object of `mass_kg` on an acceleration `a`:
/// `m·(a + g·ŷ)`, Y up.
pub fn supporting_force_n(mass_kg: f64, acceleration: DVec3) -> f64 {
    (mass_kg * (acceleration + DVec3::Y * GRAVITY_M_S2)).length()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn minimum_jerk_has_its_textbook_peaks() {
        let n = 10_000;
        let (mut peak_v, mut peak_a) = (0.0f64, 0.0f64);
        for i in 0..=n {
            let (_, v, a) = minimum_jerk(i as f64 / n as f64);
            peak_v = peak_v.max(v);
            peak_a = peak_a.max(a.abs());
        }
        assert!((peak_v - 1.875).abs() < 1e-6);
        assert!((peak_a - 5.7735).abs() < 1e-3);
        assert_eq!(minimum_jerk(0.0), (0.0, 0.0, 0.0));
        let (s, v, a) = minimum_jerk(1.0);
        assert!((s - 1.0).abs() < 1e-12 && v.abs() < 1e-12 && a.abs() < 1e-12);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let shape = PathShape::Circle {
            centre: DVec3::new(0.0, 1.0, -0.3),
            first: DVec3::X,
            second: DVec3::Y,
            radius_m: 0.12,
            turns: 1.5,
        };
        let duration = 1.7;
        let h = 1e-5;
        for tau in [0.1, 0.37, 0.5, 0.81] {
            let (p0, _, _) = shape.state(tau - h, duration);
            let (p, v, a) = shape.state(tau, duration);
            let (p1, _, _) = shape.state(tau + h, duration);
            let dt = h * duration;
            assert!(((p1 - p0) / (2.0 * dt) - v).length() < 1e-6);
            assert!(((p1 - 2.0 * p + p0) / (dt * dt) - a).length() < 1e-3);
        }
    }

    fn limits(mass_kg: f64) -> StrokeLimits {
        StrokeLimits {
            mass_kg,
            force_budget_n: 80.0,
            speed_m_s: 1.5,
            effort_weight_s: 100.0,
        }
    }

    #[test]
    fn light_strokes_are_speed_bound_and_heavy_ones_slower() {
        let lift = PathShape::Line {
            from: DVec3::ZERO,
            to: DVec3::Y * 0.3,
        };
        let (light, bound) = limits(0.175).duration(&lift).unwrap();
        assert_eq!(bound, Bound::Speed);
        assert!((light - 1.875 * 0.3 / 1.5).abs() < 1e-2);
        let mut previous = light;
        for mass in [2.0, 3.6, 3.9, 4.9, 7.0] {
            let (t, bound) = limits(mass).duration(&lift).unwrap();
            assert!(t > previous, "{mass} kg: {t} s after {previous} s");
            assert_ne!(bound, Bound::Speed, "{mass} kg");
            assert!(limits(mass).peak_force_n(&lift, t) <= 80.0 + 1e-9);
            previous = t;
        }
    }

    #[test]
    fn the_force_budget_is_a_hard_limit() {
        // A weak subject with a heavy load: the force bound decides, and is met exactly.
        let weak = StrokeLimits {
            force_budget_n: 55.0,
            effort_weight_s: 1.0,
            ..limits(4.9)
        };
        let lift = PathShape::Line {
            from: DVec3::ZERO,
            to: DVec3::Y * 0.2,
        };
        let (t, bound) = weak.duration(&lift).unwrap();
        assert_eq!(bound, Bound::Force);
        assert!((weak.peak_force_n(&lift, t) - 55.0).abs() < 1e-6);
        assert!(weak.peak_force_n(&lift, 0.95 * t) > 55.0);
        let too_heavy = StrokeLimits {
            force_budget_n: 40.0,
            ..limits(4.9)
        };
        assert!(matches!(
            too_heavy.duration(&lift),
            Err(TimingError::TooHeavy { .. })
        ));
    }
}
