//! Forward kinematics of one hand and analytic Jacobians of its joints and skinned vertices.
//!
//! The parameter vector of a hand has [`PARAM_COUNT`] entries: the global translation (3), a
//! rotation increment (3) and the [`DOF_COUNT`] joint angles. The rotation increment is a
//! world-frame rotation vector δ applied on the left, `R ← exp(δ)·R`: Gauss–Newton solves for a
//! small δ around the current rotation, which avoids the singularities of Euler angles and the
//! constraint of quaternions. Each joint angle is a revolute joint, so the derivative of a point
//! carried by bone `b` with respect to angle `k` is `u_k × (x − p_k)` when `b` hangs below the
//! joint of `k` (axis `u_k` and pivot `p_k` in world space), and zero otherwise.

use glam::{DMat3, DQuat, DVec3};

use super::dof::{DOF_COUNT, DOFS, HandPose};
use super::skeleton::{JOINT_COUNT, Joint, KEYPOINT_COUNT, KEYPOINTS};
use super::skin::Influence;

/// Number of parameters of one hand: translation (3), rotation increment (3), joint angles.
pub const PARAM_COUNT: usize = 6 + DOF_COUNT;

/// Index of the first joint angle in the parameter vector.
pub const FIRST_ANGLE: usize = 6;

/// The derivative of a 3-D point with respect to every hand parameter (one column each).
pub type PointJacobian = [DVec3; PARAM_COUNT];

/// The full pose of one hand in the world: where its wrist is, how it is turned, and its joint
/// angles.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HandParams {
    /// Position of the wrist joint in metres.
    pub translation: DVec3,
    /// Orientation of the hand frame (see [`crate::hand::Anatomy`]) in the world.
    pub rotation: DQuat,
    /// Joint angles.
    pub pose: HandPose,
}

impl Default for HandParams {
    fn default() -> Self {
        Self {
            translation: DVec3::ZERO,
            rotation: DQuat::IDENTITY,
            pose: HandPose::REST,
        }
    }
}

impl HandParams {
    /// These parameters moved by a step in parameter space: translation added, rotation turned by
    /// the world rotation vector `step[3..6]`, angles added and clamped into their limits.
    pub fn stepped(&self, step: &[f64; PARAM_COUNT]) -> Self {
        let delta = DVec3::new(step[3], step[4], step[5]);
        let mut angles = *self.pose.angles();
        for (angle, d) in angles.iter_mut().zip(&step[FIRST_ANGLE..]) {
            *angle += d;
        }
        Self {
            translation: self.translation + DVec3::new(step[0], step[1], step[2]),
            rotation: (DQuat::from_scaled_axis(delta) * self.rotation).normalize(),
            pose: HandPose::clamped(angles),
        }
    }
}

/// The rigid data forward kinematics needs: rest joints and rest rotation axes of one hand.
#[derive(Debug, Clone, PartialEq)]
pub struct Rig {
    /// Rest joint positions in the hand frame.
    pub rest_joints: [DVec3; JOINT_COUNT],
    /// Rest rotation axes of the degrees of freedom in the hand frame.
    pub rest_axes: [DVec3; DOF_COUNT],
}

/// Bit `b` of `moves[k]` is set when angle `k` moves bone `b`.
fn moved_bones() -> [u32; DOF_COUNT] {
    DOFS.map(|dof| {
        Joint::ALL
            .iter()
            .filter(|b| b.is_descendant_of(dof.joint))
            .fold(0u32, |mask, b| mask | (1 << b.index()))
    })
}

/// A hand after forward kinematics: world transforms of all bones and world axes of all
/// degrees of freedom, from which joints, vertices and their Jacobians follow.
#[derive(Debug, Clone)]
pub struct PosedSkeleton {
    rest_joints: [DVec3; JOINT_COUNT],
    positions: [DVec3; JOINT_COUNT],
    rotations: [DMat3; JOINT_COUNT],
    axes: [DVec3; DOF_COUNT],
    translation: DVec3,
    moves: [u32; DOF_COUNT],
}

impl PosedSkeleton {
    /// Runs forward kinematics for `params` on `rig`.
    pub fn new(rig: &Rig, params: &HandParams) -> Self {
        let root = DMat3::from_quat(params.rotation.normalize());
        let mut positions = [DVec3::ZERO; JOINT_COUNT];
        let mut rotations = [DMat3::IDENTITY; JOINT_COUNT];
        let mut axes = [DVec3::ZERO; DOF_COUNT];
        let rest = &rig.rest_joints;
        positions[0] = params.translation + root * rest[0];
        rotations[0] = root;
        for joint in &Joint::ALL[1..] {
            let j = joint.index();
            let parent = joint.parent().map_or(0, Joint::index);
            positions[j] = positions[parent] + rotations[parent] * (rest[j] - rest[parent]);
            let mut local = DMat3::IDENTITY;
            for k in (0..DOF_COUNT).filter(|&k| DOFS[k].joint == *joint) {
                axes[k] = rotations[parent] * local * rig.rest_axes[k];
                local *= DMat3::from_axis_angle(rig.rest_axes[k], params.pose.angle(k));
            }
            rotations[j] = rotations[parent] * local;
        }
        Self {
            rest_joints: *rest,
            positions,
            rotations,
            axes,
            translation: params.translation,
            moves: moved_bones(),
        }
    }

    /// World positions of the 25 joints.
    pub fn joint_positions(&self) -> &[DVec3; JOINT_COUNT] {
        &self.positions
    }

    /// World orientation of each joint's bone (the hand frame turned by every rotation above).
    pub fn joint_rotations(&self) -> &[DMat3; JOINT_COUNT] {
        &self.rotations
    }

    /// World positions of the 21 keypoints, in MediaPipe order.
    pub fn keypoints(&self) -> [DVec3; KEYPOINT_COUNT] {
        KEYPOINTS.map(|j| self.positions[j.index()])
    }

    /// Where bone `joint` carries a rest-pose point `x` (hand frame).
    pub fn transform_rest_point(&self, joint: Joint, x: DVec3) -> DVec3 {
        let j = joint.index();
        self.positions[j] + self.rotations[j] * (x - self.rest_joints[j])
    }

    /// The skinned position of a rest vertex with the given bone influences.
    pub fn skin_point(&self, rest: DVec3, influences: &[Influence]) -> DVec3 {
        influences
            .iter()
            .map(|i| i.weight * self.transform_rest_point(i.joint, rest))
            .sum()
    }

    /// A rest-pose direction (such as a vertex normal) turned by the blended bone rotations,
    /// renormalised. Blending rotations is what skinning does to the surface around a vertex,
    /// so this follows the posed mesh's normal closely and has a simple analytic derivative.
    pub fn skin_direction(&self, rest: DVec3, influences: &[Influence]) -> DVec3 {
        self.blended_direction(rest, influences).normalize_or(rest)
    }

    /// Jacobian of [`Self::skin_direction`]: that of the blended direction `d`, projected off
    /// `n = d/|d|` and divided by `|d|`. The blend is far from unit length on a flexed crease
    /// (|d| = 0.92 for two bones 45° apart, 0.57 at 110°), and its raw derivative has a part
    /// along `n`: used as the normal's derivative, it was 39 % off at 45°.
    pub fn skin_direction_jacobian(&self, rest: DVec3, influences: &[Influence]) -> PointJacobian {
        let blended = self.blended_jacobian(rest, influences);
        let d = self.blended_direction(rest, influences);
        let length = d.length();
        if length < 1e-9 {
            // skin_direction falls back to the rest direction here; nothing to differentiate.
            return [DVec3::ZERO; PARAM_COUNT];
        }
        let n = d / length;
        blended.map(|column| (column - n * n.dot(column)) / length)
    }

    /// Jacobian of the blended, unnormalised direction `Σ wᵢ Rᵢ r`.
    fn blended_jacobian(&self, rest: DVec3, influences: &[Influence]) -> PointJacobian {
        let mut jacobian = [DVec3::ZERO; PARAM_COUNT];
        for influence in influences {
            let turned = self.rotations[influence.joint.index()] * rest * influence.weight;
            jacobian[3] += DVec3::X.cross(turned);
            jacobian[4] += DVec3::Y.cross(turned);
            jacobian[5] += DVec3::Z.cross(turned);
            let bit = 1u32 << influence.joint.index();
            for k in (0..DOF_COUNT).filter(|&k| self.moves[k] & bit != 0) {
                jacobian[FIRST_ANGLE + k] += self.axes[k].cross(turned);
            }
        }
        jacobian
    }

    fn blended_direction(&self, rest: DVec3, influences: &[Influence]) -> DVec3 {
        influences
            .iter()
            .map(|i| i.weight * (self.rotations[i.joint.index()] * rest))
            .sum()
    }

    /// Jacobian of joint `joint`'s world position.
    pub fn joint_jacobian(&self, joint: Joint) -> PointJacobian {
        // A joint sits on its parent's bone: its own angles turn only what lies beyond it.
        let carrier = joint.parent().unwrap_or(joint);
        self.rigid_jacobian(carrier, self.positions[joint.index()], 1.0)
    }

    /// Jacobians of the 21 keypoints, in MediaPipe order.
    pub fn keypoint_jacobians(&self) -> [PointJacobian; KEYPOINT_COUNT] {
        KEYPOINTS.map(|j| self.joint_jacobian(j))
    }

    /// Jacobian of a skinned vertex: the weighted sum of the Jacobians of the positions each of
    /// its bones gives it (linear blend skinning is linear in those positions).
    pub fn skin_jacobian(&self, rest: DVec3, influences: &[Influence]) -> PointJacobian {
        let mut jacobian = [DVec3::ZERO; PARAM_COUNT];
        for influence in influences {
            let x = self.transform_rest_point(influence.joint, rest);
            let part = self.rigid_jacobian(influence.joint, x, influence.weight);
            for (column, p) in jacobian.iter_mut().zip(part) {
                *column += p;
            }
        }
        jacobian
    }

    /// Jacobian of `weight · x` for a point `x` rigidly carried by bone `bone`.
    fn rigid_jacobian(&self, bone: Joint, x: DVec3, weight: f64) -> PointJacobian {
        let mut jacobian = [DVec3::ZERO; PARAM_COUNT];
        jacobian[0] = DVec3::X * weight;
        jacobian[1] = DVec3::Y * weight;
        jacobian[2] = DVec3::Z * weight;
        let arm = (x - self.translation) * weight;
        jacobian[3] = DVec3::X.cross(arm);
        jacobian[4] = DVec3::Y.cross(arm);
        jacobian[5] = DVec3::Z.cross(arm);
        let bit = 1u32 << bone.index();
        for (k, dof) in DOFS.iter().enumerate() {
            if self.moves[k] & bit != 0 {
                let pivot = self.positions[dof.joint.index()];
                jacobian[FIRST_ANGLE + k] = self.axes[k].cross(x - pivot) * weight;
            }
        }
        jacobian
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::hand::anatomy::Anatomy;
    use crate::hand::dof::rest_axes;
    use crate::hand::side::Side;

    pub(crate) fn canonical_rig(side: Side) -> Rig {
        let anatomy = Anatomy::canonical();
        Rig {
            rest_joints: anatomy.joints.map(|p| side.mirror_point(p)),
            rest_axes: rest_axes(&anatomy).map(|a| side.mirror_axis(a)),
        }
    }

    /// Random parameters whose angles keep `margin` radians away from the limits, so that
    /// finite differences do not hit the clamp.
    pub(crate) fn random_params(rng: &mut ChaCha8Rng, margin: f64) -> HandParams {
        let angles = std::array::from_fn(|k| {
            let dof = &DOFS[k];
            rng.random_range(dof.min_rad + margin..dof.max_rad - margin)
        });
        let axis = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        HandParams {
            translation: DVec3::new(
                rng.random_range(-0.5..0.5),
                rng.random_range(0.5..1.5),
                rng.random_range(-0.5..0.5),
            ),
            rotation: DQuat::from_scaled_axis(
                axis.normalize_or(DVec3::X) * rng.random_range(0.0..3.0),
            ),
            pose: HandPose::clamped(angles),
        }
    }

    /// Central finite differences of `f` along every parameter.
    pub(crate) fn numeric_jacobian(
        params: &HandParams,
        f: impl Fn(&HandParams) -> DVec3,
    ) -> PointJacobian {
        let h = 1e-6;
        std::array::from_fn(|i| {
            let mut step = [0.0; PARAM_COUNT];
            step[i] = h;
            let plus = f(&params.stepped(&step));
            step[i] = -h;
            let minus = f(&params.stepped(&step));
            (plus - minus) / (2.0 * h)
        })
    }

    /// Asserts that every column agrees to a relative error below 1e-4 (columns that should be
    /// zero must be zero to 1e-9 m/unit).
    pub(crate) fn assert_jacobians_agree(
        analytic: &PointJacobian,
        numeric: &PointJacobian,
        what: &str,
    ) {
        for (i, (a, n)) in analytic.iter().zip(numeric).enumerate() {
            let error = (*a - *n).length();
            let scale = n.length().max(1e-5);
            assert!(
                error / scale < 1e-4,
                "{what}, parameter {i}: analytic {a:?}, numeric {n:?}"
            );
        }
    }

    #[test]
    fn rest_parameters_reproduce_the_rest_skeleton() {
        for side in Side::BOTH {
            let rig = canonical_rig(side);
            let posed = PosedSkeleton::new(&rig, &HandParams::default());
            for (p, r) in posed.joint_positions().iter().zip(&rig.rest_joints) {
                assert!(p.distance(*r) < 1e-15);
            }
        }
    }

    #[test]
    fn joint_jacobians_match_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for side in Side::BOTH {
            let rig = canonical_rig(side);
            for _ in 0..20 {
                let params = random_params(&mut rng, 1e-3);
                let posed = PosedSkeleton::new(&rig, &params);
                for joint in Joint::ALL {
                    let numeric = numeric_jacobian(&params, |p| {
                        PosedSkeleton::new(&rig, p).joint_positions()[joint.index()]
                    });
                    assert_jacobians_agree(&posed.joint_jacobian(joint), &numeric, joint.name());
                }
            }
        }
    }

    #[test]
    fn blended_point_jacobians_match_finite_differences() {
        // Points blended between up to four bones anywhere on the hand, as skinning does.
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let rig = canonical_rig(Side::Right);
        let bones: Vec<Joint> = Joint::ALL.into_iter().filter(|j| !j.is_tip()).collect();
        for _ in 0..200 {
            let params = random_params(&mut rng, 1e-3);
            let count = rng.random_range(1..=4);
            let raw: Vec<f64> = (0..count).map(|_| rng.random_range(0.1..1.0)).collect();
            let total: f64 = raw.iter().sum();
            let influences: Vec<Influence> = raw
                .iter()
                .map(|w| Influence {
                    joint: bones[rng.random_range(0..bones.len())],
                    weight: w / total,
                })
                .collect();
            let rest = DVec3::new(
                rng.random_range(-0.05..0.05),
                rng.random_range(0.0..0.18),
                rng.random_range(-0.02..0.02),
            );
            let posed = PosedSkeleton::new(&rig, &params);
            let numeric = numeric_jacobian(&params, |p| {
                PosedSkeleton::new(&rig, p).skin_point(rest, &influences)
            });
            assert_jacobians_agree(&posed.skin_jacobian(rest, &influences), &numeric, "blend");
        }
    }

    #[test]
    fn skinned_direction_jacobians_match_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let rig = canonical_rig(Side::Left);
        let influences = [
            Influence {
                joint: Joint::IndexFingerPhalanxIntermediate,
                weight: 0.6,
            },
            Influence {
                joint: Joint::IndexFingerPhalanxProximal,
                weight: 0.4,
            },
        ];
        let rest = DVec3::new(0.3, -0.2, -0.9).normalize();
        for _ in 0..20 {
            let params = random_params(&mut rng, 1e-3);
            let posed = PosedSkeleton::new(&rig, &params);
            // The derivative of the normal itself, which the fitter's L_touch differentiates;
            // and of the blend before normalising, which it is built from.
            let numeric = numeric_jacobian(&params, |p| {
                PosedSkeleton::new(&rig, p).skin_direction(rest, &influences)
            });
            assert_jacobians_agree(
                &posed.skin_direction_jacobian(rest, &influences),
                &numeric,
                "normal",
            );
            let numeric = numeric_jacobian(&params, |p| {
                PosedSkeleton::new(&rig, p).blended_direction(rest, &influences)
            });
            assert_jacobians_agree(
                &posed.blended_jacobian(rest, &influences),
                &numeric,
                "blend",
            );
            assert!((posed.skin_direction(rest, &influences).length() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn left_hand_mirrors_right_hand() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (left, right) = (canonical_rig(Side::Left), canonical_rig(Side::Right));
        for _ in 0..20 {
            let params = random_params(&mut rng, 0.0);
            // Mirror the global pose: M·R·M for the rotation, M·t for the translation.
            let m = |v: DVec3| Side::Left.mirror_point(v);
            let (axis, angle) = params.rotation.to_axis_angle();
            let mirrored = HandParams {
                translation: m(params.translation),
                rotation: DQuat::from_axis_angle(Side::Left.mirror_axis(axis), angle),
                pose: params.pose,
            };
            let r = PosedSkeleton::new(&right, &params);
            let l = PosedSkeleton::new(&left, &mirrored);
            for (pl, pr) in l.joint_positions().iter().zip(r.joint_positions()) {
                assert!(pl.distance(m(*pr)) < 1e-12);
            }
        }
    }

    #[test]
    fn flexing_a_finger_curls_it_towards_the_palm_and_keeps_bone_lengths() {
        let rig = canonical_rig(Side::Right);
        let params = HandParams {
            pose: HandPose::fist(),
            ..HandParams::default()
        };
        let posed = PosedSkeleton::new(&rig, &params);
        let joints = posed.joint_positions();
        for joint in Joint::ALL.iter().filter(|j| j.parent().is_some()) {
            let parent = joint.parent().map_or(0, Joint::index);
            let rest = rig.rest_joints[joint.index()].distance(rig.rest_joints[parent]);
            let posed_length = joints[joint.index()].distance(joints[parent]);
            assert!((rest - posed_length).abs() < 1e-12, "{joint:?}");
        }
        // In a fist the fingertips come back below the palm (−Z), near the palm's middle.
        for tip in [
            Joint::IndexFingerTip,
            Joint::MiddleFingerTip,
            Joint::RingFingerTip,
        ] {
            let p = joints[tip.index()];
            assert!(p.z < -0.01 && p.y < 0.09, "{tip:?} at {p:?}");
        }
    }
}
