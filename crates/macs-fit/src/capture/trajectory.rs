//! The object's motion through a take: a timeline of phases, each with closed-form position,
//! velocity and acceleration, and who supports the object during it.

use glam::{DQuat, DVec3};

use super::timing::{GRAVITY_M_S2, PathShape, minimum_jerk};

/// Which hands carry the object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Support {
    /// Both hands.
    Both,
    /// The left hand alone.
    Left,
    /// The right hand alone.
    Right,
    /// Nobody: the object flies.
    Flight,
}

impl Support {
    /// How many hands share the load.
    pub fn hands(self) -> usize {
        match self {
            Support::Both => 2,
            Support::Left | Support::Right => 1,
            Support::Flight => 0,
        }
    }
}

/// How the object moves during one phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PhaseMotion {
    /// At rest.
    Still {
        /// Where.
        at: DVec3,
    },
    /// A minimum-jerk stroke along a path.
    Stroke {
        /// The path.
        shape: PathShape,
    },
    /// Speeding up from rest to `velocity` with a minimum-jerk velocity profile (the push of a
    /// throw): `v(t) = velocity·s(t/T)`.
    SpeedUp {
        /// Start point.
        from: DVec3,
        /// Velocity at the end.
        velocity: DVec3,
    },
    /// Slowing from `velocity` to rest: `v(t) = velocity·(1 − s(t/T))` (a catch).
    SlowDown {
        /// Start point.
        from: DVec3,
        /// Velocity at the start.
        velocity: DVec3,
    },
    /// Free flight under gravity.
    Ballistic {
        /// Start point.
        from: DVec3,
        /// Velocity at the start.
        velocity: DVec3,
    },
}

/// One phase of the timeline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phase {
    /// When it starts, s.
    pub start_s: f64,
    /// How long it lasts, s.
    pub duration_s: f64,
    /// The motion.
    pub motion: PhaseMotion,
    /// Who carries the object meanwhile.
    pub support: Support,
}

/// Position, velocity and acceleration of the object's centre at one instant, with its support.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectState {
    /// Centre, m.
    pub position: DVec3,
    /// m/s.
    pub velocity: DVec3,
    /// m/s².
    pub acceleration: DVec3,
    /// Who carries it.
    pub support: Support,
}

/// `∫₀^τ s(σ) dσ` of the minimum-jerk profile.
fn minimum_jerk_integral(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    let t4 = t * t * t * t;
    t4 * (2.5 - 3.0 * t + t * t)
}

impl Phase {
    /// The state `local_s` seconds into the phase (clamped to the phase).
    pub fn state(&self, local_s: f64) -> ObjectState {
        let t = local_s.clamp(0.0, self.duration_s);
        let duration = self.duration_s.max(1e-9);
        let tau = t / duration;
        let (position, velocity, acceleration) = match self.motion {
            PhaseMotion::Still { at } => (at, DVec3::ZERO, DVec3::ZERO),
            PhaseMotion::Stroke { shape } => shape.state(tau, duration),
            PhaseMotion::SpeedUp { from, velocity } => {
                let (s, ds, _) = minimum_jerk(tau);
                (
                    from + velocity * (duration * minimum_jerk_integral(tau)),
                    velocity * s,
                    velocity * (ds / duration),
                )
            }
            PhaseMotion::SlowDown { from, velocity } => {
                let (s, ds, _) = minimum_jerk(tau);
                (
                    from + velocity * (duration * (tau - minimum_jerk_integral(tau))),
                    velocity * (1.0 - s),
                    -velocity * (ds / duration),
                )
            }
            PhaseMotion::Ballistic { from, velocity } => {
                let g = DVec3::NEG_Y * GRAVITY_M_S2;
                (from + velocity * t + 0.5 * g * t * t, velocity + g * t, g)
            }
        };
        ObjectState {
            position,
            velocity,
            acceleration,
            support: self.support,
        }
    }

    /// When the phase ends, s.
    pub fn end_s(&self) -> f64 {
        self.start_s + self.duration_s
    }
}

/// The object's path through a take: consecutive phases from time 0, then at rest where the
/// last one ended.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ObjectTrajectory {
    phases: Vec<Phase>,
}

impl ObjectTrajectory {
    /// An empty timeline (use [`ObjectTrajectory::push`]).
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a phase starting where the timeline ends.
    pub fn push(&mut self, duration_s: f64, motion: PhaseMotion, support: Support) {
        let start_s = self.end_s();
        self.phases.push(Phase {
            start_s,
            duration_s: duration_s.max(0.0),
            motion,
            support,
        });
    }

    /// The phases in time order.
    pub fn phases(&self) -> &[Phase] {
        &self.phases
    }

    /// When the last phase ends, s.
    pub fn end_s(&self) -> f64 {
        self.phases.last().map_or(0.0, Phase::end_s)
    }

    /// Where the timeline ends: the start of the next phase.
    pub fn end_position(&self) -> DVec3 {
        self.phases
            .last()
            .map_or(DVec3::ZERO, |p| p.state(p.duration_s).position)
    }

    /// The velocity where the timeline ends.
    pub fn end_velocity(&self) -> DVec3 {
        self.phases
            .last()
            .map_or(DVec3::ZERO, |p| p.state(p.duration_s).velocity)
    }

    /// The phase active at `t` (the last one after the end).
    pub fn phase_at(&self, t: f64) -> Option<&Phase> {
        let index = self.phases.partition_point(|p| p.end_s() <= t);
        self.phases.get(index).or(self.phases.last())
    }

    /// The state at `t`; after the end, at rest where the last phase stopped.
    pub fn state(&self, t: f64) -> ObjectState {
        match self.phase_at(t) {
            Some(phase) if t <= phase.end_s() => phase.state(t - phase.start_s),
            Some(phase) => ObjectState {
                position: phase.state(phase.duration_s).position,
                velocity: DVec3::ZERO,
                acceleration: DVec3::ZERO,
                support: phase.support,
            },
            None => ObjectState {
                position: DVec3::ZERO,
                velocity: DVec3::ZERO,
                acceleration: DVec3::ZERO,
                support: Support::Both,
            },
        }
    }
}

/// Integrates an angular velocity `omega(t)` (world frame, rad/s) into orientations at `times`,
/// with sub-steps small enough for the spin of a thrown ball.
pub fn integrate_rotation(start: DQuat, times: &[f64], omega: impl Fn(f64) -> DVec3) -> Vec<DQuat> {
    const SUBSTEPS: usize = 8;
    let mut rotation = start;
    let mut now = times.first().copied().unwrap_or(0.0);
    times
        .iter()
        .map(|&t| {
            let h = (t - now) / SUBSTEPS as f64;
            for k in 0..SUBSTEPS {
                let mid = now + (k as f64 + 0.5) * h;
                rotation = (DQuat::from_scaled_axis(omega(mid) * h) * rotation).normalize();
            }
            now = t;
            rotation
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn finite_difference_check(trajectory: &ObjectTrajectory) {
        let h = 1e-5;
        for phase in trajectory.phases() {
            for tau in [0.2, 0.5, 0.8] {
                let t = phase.start_s + tau * phase.duration_s;
                let s = trajectory.state(t);
                let a = trajectory.state(t - h);
                let b = trajectory.state(t + h);
                let v = (b.position - a.position) / (2.0 * h);
                let acc = (b.position - 2.0 * s.position + a.position) / (h * h);
                assert!((v - s.velocity).length() < 1e-5, "{phase:?}");
                assert!((acc - s.acceleration).length() < 1e-2, "{phase:?}");
            }
        }
    }

    #[test]
    fn phases_are_continuous_and_their_derivatives_exact() {
        let start = DVec3::new(0.0, 1.0, -0.35);
        let mut trajectory = ObjectTrajectory::new();
        trajectory.push(0.4, PhaseMotion::Still { at: start }, Support::Both);
        let up = DVec3::Y * 2.0;
        trajectory.push(
            0.2,
            PhaseMotion::SpeedUp {
                from: start,
                velocity: up,
            },
            Support::Both,
        );
        let release = trajectory.end_position();
        assert!((trajectory.end_velocity() - up).length() < 1e-12);
        // Up and back down to the release height.
        let flight = 2.0 * up.y / GRAVITY_M_S2;
        trajectory.push(
            flight,
            PhaseMotion::Ballistic {
                from: release,
                velocity: up,
            },
            Support::Flight,
        );
        assert!((trajectory.end_position() - release).length() < 1e-9);
        assert!((trajectory.end_velocity() + up).length() < 1e-9);
        trajectory.push(
            0.3,
            PhaseMotion::SlowDown {
                from: release,
                velocity: -up,
            },
            Support::Both,
        );
        let caught = trajectory.end_position();
        trajectory.push(
            0.8,
            PhaseMotion::Stroke {
                shape: PathShape::Line {
                    from: caught,
                    to: start,
                },
            },
            Support::Both,
        );
        finite_difference_check(&trajectory);
        // Continuity at every boundary.
        for pair in trajectory.phases().windows(2) {
            let end = pair[0].state(pair[0].duration_s);
            let next = pair[1].state(0.0);
            assert!((end.position - next.position).length() < 1e-9);
            assert!((end.velocity - next.velocity).length() < 1e-9);
        }
        assert!((trajectory.state(100.0).position - start).length() < 1e-9);
        // The apex of the flight.
        let apex = trajectory.state(0.6 + 0.5 * flight).position.y - release.y;
        assert!((apex - 4.0 / (2.0 * GRAVITY_M_S2)).abs() < 1e-9);
    }

    #[test]
    fn constant_spin_integrates_to_the_closed_form() {
        let omega = DVec3::new(0.0, 0.0, 3.0);
        let times: Vec<f64> = (0..31).map(|i| i as f64 / 30.0).collect();
        let rotations = integrate_rotation(DQuat::IDENTITY, &times, |_| omega);
        let expected = DQuat::from_rotation_z(3.0);
        assert!(rotations[30].dot(expected).abs() > 1.0 - 1e-9);
    }
}
