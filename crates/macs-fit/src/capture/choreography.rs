//! The choreography of one take: the object's timeline for the action, planned stroke by
//! stroke under the subject's limits, and each hand's roles along it.

use glam::DVec3;
use macs_core::action::Action;
use macs_core::hand::Side;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::hands::{HandRole, HandSchedule, RELEASE_TRANSITION_S, TRANSITION_S};
use super::subject::Subject;
use super::timing::{GRAVITY_M_S2, PathShape, StrokeLimits, TimingError, supporting_force_n};
use super::trajectory::{ObjectTrajectory, PhaseMotion, Support};

/// A free flight of the object, during which the hands follow a carrier path below it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flight {
    /// Release, s.
    pub start_s: f64,
    /// Catch, s.
    pub end_s: f64,
    /// The object's centre at release.
    pub from: DVec3,
    /// … and at the catch.
    pub to: DVec3,
    /// Spin in flight, rad/s (world frame).
    pub spin: DVec3,
}

/// Per-take style: what varies between takes of the same subject, independent of the mass so
/// that the masses of one take differ by physics alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TakeStyle {
    /// Multiplies the subject's speed and divides its effort aversion.
    pub tempo: f64,
    /// Multiplies the subject's preferred amplitude.
    pub amplitude: f64,
    /// Offset of the start position from the subject's usual one, m.
    pub start_offset: DVec3,
    /// Waiting before the first stroke, s.
    pub idle_s: f64,
    /// Pause between strokes, s.
    pub pause_s: f64,
    /// A unit vector in the frontal plane: direction of moves and of circles' first radius.
    pub direction: DVec3,
    /// Circles run counter-clockwise (seen from the performer) when true.
    pub counter_clockwise: bool,
    /// How much the hands roll the object as it moves (rad per radius travelled).
    pub roll_gain: f64,
    /// Spin of a thrown object per unit release speed and radius.
    pub spin_ratio: f64,
    /// Horizontal spin axis of throws (unit).
    pub spin_axis: DVec3,
    /// Horizontal drift of a throw per unit vertical release speed.
    pub throw_drift: DVec3,
    /// Placement variation of the grasp about the vertical, rad.
    pub grasp_yaw_rad: f64,
    /// Variation of the light-grasp elevation, rad.
    pub grasp_elevation_rad: f64,
    /// The hand that starts a pass.
    pub giver: Side,
}

impl TakeStyle {
    /// Draws a style from a take's seed.
    pub fn draw(subject: &Subject, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let angle = rng.random_range(0.0..std::f64::consts::TAU);
        let spin_angle = rng.random_range(0.0..std::f64::consts::TAU);
        let giver = if rng.random_bool(0.7) {
            subject.handedness
        } else {
            subject.handedness.other()
        };
        TakeStyle {
            tempo: rng.random_range(0.88..1.12),
            amplitude: rng.random_range(0.88..1.12),
            start_offset: DVec3::new(
                rng.random_range(-0.03..0.03),
                rng.random_range(-0.03..0.03),
                rng.random_range(-0.03..0.03),
            ),
            idle_s: rng.random_range(0.2..0.7),
            pause_s: rng.random_range(0.15..0.45),
            direction: DVec3::new(angle.cos(), angle.sin(), 0.0),
            counter_clockwise: rng.random_bool(0.5),
            roll_gain: rng.random_range(-0.3..0.3),
            spin_ratio: rng.random_range(0.1..0.4),
            spin_axis: DVec3::new(spin_angle.cos(), 0.0, spin_angle.sin()),
            throw_drift: DVec3::new(
                rng.random_range(-0.05..0.05),
                0.0,
                rng.random_range(-0.05..0.05),
            ),
            grasp_yaw_rad: rng.random_range(-0.15..0.15),
            grasp_elevation_rad: rng.random_range(-0.12..0.12),
            giver,
        }
    }
}

/// Everything a take's capture needs besides the hands' meshes.
#[derive(Debug, Clone, PartialEq)]
pub struct Choreography {
    /// The object's centre over time.
    pub trajectory: ObjectTrajectory,
    /// Roles of the left and right hand.
    pub schedules: [HandSchedule; 2],
    /// Free flights (throws).
    pub flights: Vec<Flight>,
    /// How many hands carry the load when it is heaviest (decides the grasp).
    pub grasp_hands: usize,
    /// The largest force the supporting hands apply, N.
    pub peak_load_n: f64,
    /// Where the take starts.
    pub start: DVec3,
    /// The style it was drawn with.
    pub style: TakeStyle,
    /// Light-grasp elevation for this action, rad.
    pub light_elevation_rad: f64,
}

impl Choreography {
    /// The flight under way at `t`, if any.
    pub fn flight_at(&self, t: f64) -> Option<&Flight> {
        self.flights
            .iter()
            .find(|f| (f.start_s..f.end_s).contains(&t))
    }
}

/// Plans `action` with an object of `mass_kg` for `subject`, filling at least `clip_s` seconds
/// of a clip sampled at `fps`.
pub fn choreograph(
    subject: &Subject,
    action: Action,
    mass_kg: f64,
    style: &TakeStyle,
    clip_s: f64,
    fps: f64,
) -> Result<Choreography, TimingError> {
    let start = DVec3::new(0.0, subject.hold_height_m, -0.35) + style.start_offset;
    let limits = |hands: usize| StrokeLimits {
        mass_kg,
        force_budget_n: subject.force_budget_n(hands),
        speed_m_s: subject.speed_m_s * style.tempo,
        effort_weight_s: subject.effort_weight_s / style.tempo,
    };
    // Work against gravity bounds the amplitude: m·g·D ≤ W.
    let amplitude =
        (subject.reach_m * style.amplitude).min(subject.stroke_work_j / (mass_kg * GRAVITY_M_S2));
    let mut plan = Planner::new(fps, [HandRole::Grasp; 2]);
    let both = limits(2);
    let mut light_elevation = style.grasp_elevation_rad;
    let mut grasp_hands = 2;
    plan.still(start, style.idle_s, Support::Both);
    match action {
        Action::Hold => plan.still(start, clip_s, Support::Both),
        Action::Lift => {
            let top = start + DVec3::Y * amplitude;
            while plan.end() < clip_s {
                plan.stroke(
                    &both,
                    PathShape::Line {
                        from: start,
                        to: top,
                    },
                    Support::Both,
                )?;
                plan.still(top, style.pause_s, Support::Both);
                plan.stroke(
                    &both,
                    PathShape::Line {
                        from: top,
                        to: start,
                    },
                    Support::Both,
                )?;
                plan.still(start, style.pause_s, Support::Both);
            }
        }
        Action::Move => {
            let side = DVec3::X * style.direction.x.signum() * amplitude;
            while plan.end() < clip_s {
                plan.stroke(
                    &both,
                    PathShape::Line {
                        from: start,
                        to: start + side,
                    },
                    Support::Both,
                )?;
                plan.still(start + side, style.pause_s, Support::Both);
                plan.stroke(
                    &both,
                    PathShape::Line {
                        from: start + side,
                        to: start,
                    },
                    Support::Both,
                )?;
                plan.still(start, style.pause_s, Support::Both);
            }
        }
        Action::Circle => {
            let radius_m = 0.5 * amplitude;
            let first = style.direction;
            let quarter = DVec3::Z.cross(first) * if style.counter_clockwise { 1.0 } else { -1.0 };
            let shape = PathShape::Circle {
                centre: start - first * radius_m,
                first,
                second: quarter,
                radius_m,
                turns: 1.0,
            };
            while plan.end() < clip_s {
                plan.stroke(&both, shape, Support::Both)?;
                plan.still(start, style.pause_s, Support::Both);
            }
        }
        Action::Pass => {
            grasp_hands = 1;
            light_elevation -= 0.5;
            let one = limits(1);
            let mut giver = style.giver;
            let outward = |side: Side| match side {
                Side::Left => DVec3::NEG_X,
                Side::Right => DVec3::X,
            };
            let half = 0.5 * amplitude.min(0.3);
            // Restart the timeline: a pass begins in the giver's hand, the other hand resting.
            let mut roles = [HandRole::Free; 2];
            roles[hand_index(giver)] = HandRole::Grasp;
            plan = Planner::new(fps, roles);
            let mut at = start + outward(giver) * half;
            plan.still(at, style.idle_s, support_of(giver));
            while plan.end() < clip_s {
                let receiver = giver.other();
                let to = start + outward(receiver) * half;
                plan.stroke(&one, PathShape::Line { from: at, to }, support_of(giver))?;
                at = to;
                let reach = plan.end();
                plan.schedules[hand_index(receiver)].then(reach, HandRole::Grasp, TRANSITION_S);
                plan.still(at, TRANSITION_S, support_of(giver));
                plan.still(at, TRANSITION_S, Support::Both);
                let hand_over = plan.end();
                plan.schedules[hand_index(giver)].then(hand_over, HandRole::Free, TRANSITION_S);
                plan.still(at, TRANSITION_S + style.pause_s, support_of(receiver));
                giver = receiver;
            }
        }
        Action::Throw => {
            light_elevation -= 0.6;
            while plan.end() < clip_s {
                plan.throw(subject, &both, mass_kg, style, start)?;
                plan.still(start, style.pause_s, Support::Both);
            }
        }
    }
    let peak_load_n = peak_load(&plan.trajectory, mass_kg);
    Ok(Choreography {
        trajectory: plan.trajectory,
        schedules: plan.schedules,
        flights: plan.flights,
        grasp_hands,
        peak_load_n,
        start,
        style: *style,
        light_elevation_rad: light_elevation,
    })
}

fn hand_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

fn support_of(side: Side) -> Support {
    match side {
        Side::Left => Support::Left,
        Side::Right => Support::Right,
    }
}

/// The largest supporting force over the held phases, sampled finely.
fn peak_load(trajectory: &ObjectTrajectory, mass_kg: f64) -> f64 {
    let mut peak: f64 = mass_kg * GRAVITY_M_S2;
    for phase in trajectory.phases() {
        if phase.support == Support::Flight {
            continue;
        }
        for i in 0..=64 {
            let state = phase.state(phase.duration_s * i as f64 / 64.0);
            peak = peak.max(supporting_force_n(mass_kg, state.acceleration));
        }
    }
    peak
}

struct Planner {
    /// Frame period of the clip, s: throws release on a frame instant.
    frame_s: f64,
    trajectory: ObjectTrajectory,
    schedules: [HandSchedule; 2],
    flights: Vec<Flight>,
}

impl Planner {
    /// An empty timeline whose hands start in `roles` (left, right).
    fn new(fps: f64, roles: [HandRole; 2]) -> Self {
        Self {
            frame_s: 1.0 / fps,
            trajectory: ObjectTrajectory::new(),
            schedules: roles.map(HandSchedule::starting),
            flights: Vec::new(),
        }
    }

    fn end(&self) -> f64 {
        self.trajectory.end_s()
    }

    fn still(&mut self, at: DVec3, duration_s: f64, support: Support) {
        self.trajectory
            .push(duration_s, PhaseMotion::Still { at }, support);
    }

    fn stroke(
        &mut self,
        limits: &StrokeLimits,
        shape: PathShape,
        support: Support,
    ) -> Result<(), TimingError> {
        let (duration, _) = limits.duration(&shape)?;
        self.trajectory
            .push(duration, PhaseMotion::Stroke { shape }, support);
        Ok(())
    }

    /// Dip, push, fly, catch, and come back to `start`. The release speed is the subject's
    /// comfortable toss unless the force budget bounds the push: the push's peak acceleration
    /// `1.875·v₀/τ` must keep `m·|a + g|` within the budget.
    fn throw(
        &mut self,
        subject: &Subject,
        limits: &StrokeLimits,
        mass_kg: f64,
        style: &TakeStyle,
        start: DVec3,
    ) -> Result<(), TimingError> {
        let push_s = subject.release_time_s;
        let direction = (DVec3::Y + style.throw_drift).normalize();
        let specific = limits.force_budget_n / mass_kg;
        let g = GRAVITY_M_S2;
        // Largest A with |A·u + g·ŷ| ≤ F/m.
        let along = -g * direction.y
            + (g * g * direction.y * direction.y - g * g + specific * specific)
                .max(0.0)
                .sqrt();
        let speed = (subject.toss_speed_m_s * style.tempo).min(along * push_s / 1.875);
        let velocity = direction * speed;
        // The dip is the push's travel, so the release happens at the start height.
        let travel = velocity * (0.5 * push_s);
        let low = start - travel;
        self.stroke(
            limits,
            PathShape::Line {
                from: start,
                to: low,
            },
            Support::Both,
        )?;
        // Release on a frame instant, so that the first frame of the flight comes a whole frame
        // after the ball left the palms (a heavy ball is then centimetres clear, not a fraction
        // of the 5 mm contact distance). The push only lengthens, so its acceleration, and the
        // force, only drop.
        // (A microsecond past the frame: that frame still shows the ball in the hands.)
        let push_start = self.end();
        let frame = ((push_start + push_s) / self.frame_s).ceil();
        let push_s = (frame * self.frame_s + 1e-6 - push_start).max(push_s);
        self.trajectory.push(
            push_s,
            PhaseMotion::SpeedUp {
                from: low,
                velocity,
            },
            Support::Both,
        );
        let release = self.trajectory.end_position();
        let release_s = self.end();
        // Back at the release height after 2·v_y/g; the hands close on it at the next frame
        // instant (a little lower), so that the last flight frame, too, is a whole frame from
        // the hands.
        let landing = ((release_s + 2.0 * velocity.y / g) / self.frame_s).ceil();
        let flight_s = landing * self.frame_s + 1e-6 - release_s;
        self.trajectory.push(
            flight_s,
            PhaseMotion::Ballistic {
                from: release,
                velocity,
            },
            Support::Flight,
        );
        let catch = self.trajectory.end_position();
        let catch_velocity = self.trajectory.end_velocity();
        let catch_s = self.end();
        self.flights.push(Flight {
            start_s: release_s,
            end_s: catch_s,
            from: release,
            to: catch,
            spin: style.spin_axis * (style.spin_ratio * speed / 0.1),
        });
        for schedule in &mut self.schedules {
            // The fingers start opening just before the ball leaves.
            schedule.then(
                release_s - 0.5 * RELEASE_TRANSITION_S,
                HandRole::Open,
                RELEASE_TRANSITION_S,
            );
            schedule.then(catch_s, HandRole::Grasp, TRANSITION_S);
        }
        // Catching: the same budget bounds the deceleration, so heavy catches sink further.
        let up = -catch_velocity.normalize_or_zero();
        let brake = -g * up.y
            + (g * g * up.y * up.y - g * g + specific * specific)
                .max(0.0)
                .sqrt();
        let catch_duration = (1.875 * catch_velocity.length() / brake).max(0.15);
        self.trajectory.push(
            catch_duration,
            PhaseMotion::SlowDown {
                from: catch,
                velocity: catch_velocity,
            },
            Support::Both,
        );
        let caught = self.trajectory.end_position();
        self.stroke(
            limits,
            PathShape::Line {
                from: caught,
                to: start,
            },
            Support::Both,
        )
    }
}
