//! What each hand does over a take: grasping the object, opening to let it fly, or resting,
//! and the smooth transitions between them.

use glam::{DMat3, DQuat, DVec3};
use macs_core::hand::{HandParams, HandPose, Side};

use super::grasp::HandGrasp;
use super::timing::minimum_jerk;

/// What a hand is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HandRole {
    /// Holding the object with its planned grasp.
    Grasp,
    /// The grasp placement, fingers open and backed off: the object is free to leave.
    Open,
    /// Away from the object, relaxed beside the body.
    Free,
}

/// From `time_s` on, the hand takes `role` (the change takes [`TRANSITION_S`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandKey {
    /// When the change starts, s.
    pub time_s: f64,
    /// The new role.
    pub role: HandRole,
}

/// How long a change of role takes, s.
pub const TRANSITION_S: f64 = 0.3;
/// Opening the hand at a throw's release is quicker.
pub const RELEASE_TRANSITION_S: f64 = 0.12;

/// One hand's roles over a take, in time order; the first key holds from time 0.
#[derive(Debug, Clone, PartialEq)]
pub struct HandSchedule {
    keys: Vec<(HandKey, f64)>,
}

impl HandSchedule {
    /// A schedule that starts in `role`.
    pub fn starting(role: HandRole) -> Self {
        Self {
            keys: vec![(HandKey { time_s: 0.0, role }, 0.0)],
        }
    }

    /// Changes to `role` at `time_s` over `transition_s` (later than every earlier key).
    pub fn then(&mut self, time_s: f64, role: HandRole, transition_s: f64) {
        self.keys.push((HandKey { time_s, role }, transition_s));
    }

    /// The role at `t` blended with the one before: `(previous, current, weight of current)`.
    pub fn at(&self, t: f64) -> (HandRole, HandRole, f64) {
        let index = self.keys.partition_point(|(k, _)| k.time_s <= t).max(1) - 1;
        let (key, transition) = self.keys[index];
        let previous = if index > 0 {
            self.keys[index - 1].0.role
        } else {
            key.role
        };
        let weight = if transition <= 0.0 {
            1.0
        } else {
            minimum_jerk((t - key.time_s) / transition).0
        };
        (previous, key.role, weight)
    }

    /// Whether the hand firmly holds with its grasp at `t` (no transition under way).
    pub fn is_grasping(&self, t: f64) -> bool {
        matches!(self.at(t), (_, HandRole::Grasp, w) if w >= 1.0)
    }
}

/// Where a hand rests when it is not needed: beside and below the object's start, palm turned
/// in, fingers relaxed.
pub fn free_params(side: Side, start: DVec3) -> HandParams {
    let outward = match side {
        Side::Left => -1.0,
        Side::Right => 1.0,
    };
    let palm_direction = DVec3::new(outward, 0.0, 0.0);
    let fingers = DVec3::new(0.0, -0.45, -1.0).normalize();
    let rotation = DQuat::from_mat3(&DMat3::from_cols(
        fingers.cross(palm_direction),
        fingers,
        palm_direction,
    ))
    .normalize();
    let mut pose = HandPose::REST;
    for name in ["index", "middle", "ring", "pinky"] {
        for (joint, degrees) in [
            ("mcp_flexion", 20.0),
            ("pip_flexion", 30.0),
            ("dip_flexion", 15.0),
        ] {
            if let Some(k) = HandPose::index_of(&format!("{name}_{joint}")) {
                pose.set_angle_clamped(k, f64::to_radians(degrees));
            }
        }
    }
    HandParams {
        translation: start + DVec3::new(outward * 0.24, -0.2, 0.06),
        rotation,
        pose,
    }
}

/// The parameters of a role at an instant: grasp placements ride on `anchor`, the free pose is
/// fixed in the world.
pub fn role_params(
    role: HandRole,
    grasp: &HandGrasp,
    anchor: DVec3,
    free: &HandParams,
) -> HandParams {
    match role {
        HandRole::Grasp => HandParams {
            translation: grasp.relative.translation + anchor,
            ..grasp.relative
        },
        HandRole::Open => HandParams {
            translation: grasp.open.translation + anchor,
            ..grasp.open
        },
        HandRole::Free => *free,
    }
}

/// Blends two hand parameter sets: translation and angles linearly, rotation by slerp.
pub fn blend(a: &HandParams, b: &HandParams, w: f64) -> HandParams {
    let angles: [f64; macs_core::hand::DOF_COUNT] =
        std::array::from_fn(|k| a.pose.angle(k) + (b.pose.angle(k) - a.pose.angle(k)) * w);
    HandParams {
        translation: a.translation.lerp(b.translation, w),
        rotation: a.rotation.slerp(b.rotation, w).normalize(),
        pose: HandPose::clamped(angles),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn schedules_blend_between_roles() {
        let mut schedule = HandSchedule::starting(HandRole::Free);
        schedule.then(1.0, HandRole::Grasp, TRANSITION_S);
        assert_eq!(schedule.at(0.5), (HandRole::Free, HandRole::Free, 1.0));
        let (from, to, w) = schedule.at(1.0 + 0.5 * TRANSITION_S);
        assert_eq!((from, to), (HandRole::Free, HandRole::Grasp));
        assert!((w - 0.5).abs() < 1e-12);
        assert!(!schedule.is_grasping(1.1));
        assert!(schedule.is_grasping(1.0 + TRANSITION_S));
        let a = free_params(Side::Left, DVec3::ZERO);
        let b = free_params(Side::Right, DVec3::ONE);
        assert_eq!(blend(&a, &b, 0.0), a);
        let end = blend(&a, &b, 1.0);
        assert!((end.translation - b.translation).length() < 1e-12);
        assert!(end.rotation.dot(b.rotation).abs() > 1.0 - 1e-12);
    }
}
