//! The rigid transform that stores every object pose: `world = R · local + t`.

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// A rotation followed by a translation, mapping an object's local frame into the world.
///
/// A quaternion rather than a matrix because poses are composed, interpolated and stored per
/// frame, and a quaternion stays a rotation after renormalising. `rotation` is expected to be
/// unit length, as glam's rotation formulas assume; nothing here renormalises it.
///
/// # Example
///
/// ```
/// use glam::{DQuat, DVec3};
/// use macs_core::rotation::RigidTransform;
///
/// let pose = RigidTransform::new(DQuat::from_rotation_z(0.5), DVec3::new(0.0, 1.2, -0.3));
/// let local = DVec3::new(0.1, 0.0, 0.0);
/// let world = pose.transform_point(local);
/// assert!((pose.inverse_transform_point(world) - local).length() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RigidTransform {
    /// Orientation of the local frame in the world (unit quaternion).
    pub rotation: DQuat,
    /// Position of the local origin in the world, in metres.
    pub translation: DVec3,
}

impl RigidTransform {
    /// The transform that leaves every point where it is.
    pub const IDENTITY: Self = Self {
        rotation: DQuat::IDENTITY,
        translation: DVec3::ZERO,
    };

    /// Bundles a rotation and a translation; the rotation acts first.
    pub const fn new(rotation: DQuat, translation: DVec3) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// Maps a point from the local frame into the world: `R · p + t`.
    pub fn transform_point(&self, local: DVec3) -> DVec3 {
        self.rotation * local + self.translation
    }

    /// Maps a direction (a normal, a velocity, an offset) into the world: only `R` applies,
    /// since directions have no position to translate.
    pub fn transform_vector(&self, local: DVec3) -> DVec3 {
        self.rotation * local
    }

    /// Maps a world point into the local frame: `Rᵀ · (p − t)`. Cheaper and more accurate
    /// than building [`RigidTransform::inverse`] first, which is why it exists.
    pub fn inverse_transform_point(&self, world: DVec3) -> DVec3 {
        self.rotation.conjugate() * (world - self.translation)
    }

    /// Maps a world direction into the local frame: `Rᵀ · v`.
    pub fn inverse_transform_vector(&self, world: DVec3) -> DVec3 {
        self.rotation.conjugate() * world
    }

    /// The transform that undoes this one: `(Rᵀ, −Rᵀ t)`.
    pub fn inverse(&self) -> Self {
        // The conjugate is the inverse of a unit quaternion, without glam's division.
        let rotation = self.rotation.conjugate();
        Self {
            rotation,
            translation: -(rotation * self.translation),
        }
    }

    /// The transform that applies `other` first and then `self`, like matrix products:
    /// `a.compose(b).transform_point(p) == a.transform_point(b.transform_point(p))`.
    ///
    /// So a parent's pose composed with a child's local pose gives the child's world pose.
    pub fn compose(&self, other: Self) -> Self {
        Self {
            rotation: self.rotation * other.rotation,
            translation: self.rotation * other.translation + self.translation,
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rand_distr::StandardNormal;

    const TOL: f64 = 1e-12;

    fn random_vec(rng: &mut ChaCha8Rng) -> DVec3 {
        DVec3::new(
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
        )
    }

    fn random_transform(rng: &mut ChaCha8Rng) -> RigidTransform {
        let v: [f64; 4] = std::array::from_fn(|_| rng.sample(StandardNormal));
        let rotation = DQuat::from_xyzw(v[0], v[1], v[2], v[3]).normalize();
        RigidTransform::new(rotation, random_vec(rng))
    }

    #[test]
    fn identity_leaves_points_alone() {
        assert_eq!(RigidTransform::default(), RigidTransform::IDENTITY);
        let p = DVec3::new(0.3, -1.0, 2.5);
        assert_eq!(RigidTransform::IDENTITY.transform_point(p), p);
        assert_eq!(RigidTransform::IDENTITY.transform_vector(p), p);
        assert_eq!(RigidTransform::IDENTITY.inverse(), RigidTransform::IDENTITY);
    }

    #[test]
    fn point_is_rotated_then_translated() {
        let pose = RigidTransform::new(
            DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2),
            DVec3::new(1.0, 0.0, 0.0),
        );
        // x rotates onto y, then shifts by +x.
        let world = pose.transform_point(DVec3::X);
        assert!((world - DVec3::new(1.0, 1.0, 0.0)).length() < TOL);
        assert!((pose.transform_vector(DVec3::X) - DVec3::Y).length() < TOL);
    }

    #[test]
    fn inverse_undoes_the_transform() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..500 {
            let pose = random_transform(&mut rng);
            let p = random_vec(&mut rng);
            let world = pose.transform_point(p);
            assert!((pose.inverse().transform_point(world) - p).length() < TOL);
            assert!((pose.inverse_transform_point(world) - p).length() < TOL);
            let v = pose.transform_vector(p);
            assert!((pose.inverse_transform_vector(v) - p).length() < TOL);
            let round = pose.compose(pose.inverse());
            assert!(round.translation.length() < TOL);
            assert!(round.rotation.dot(DQuat::IDENTITY).abs() > 1.0 - TOL);
        }
    }

    #[test]
    fn compose_applies_the_argument_first() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        for _ in 0..500 {
            let a = random_transform(&mut rng);
            let b = random_transform(&mut rng);
            let p = random_vec(&mut rng);
            let chained = a.transform_point(b.transform_point(p));
            assert!((a.compose(b).transform_point(p) - chained).length() < 1e-11);
        }
        // Order matters: a translation then a turn differs from a turn then a translation.
        let turn = RigidTransform::new(DQuat::from_rotation_z(1.0), DVec3::ZERO);
        let shift = RigidTransform::new(DQuat::IDENTITY, DVec3::X);
        let p = DVec3::ZERO;
        assert!(
            (turn.compose(shift).transform_point(p) - shift.compose(turn).transform_point(p))
                .length()
                > 0.1
        );
    }

    #[test]
    fn vectors_ignore_translation() {
        let pose = RigidTransform::new(DQuat::IDENTITY, DVec3::new(5.0, 6.0, 7.0));
        assert_eq!(pose.transform_vector(DVec3::Y), DVec3::Y);
        assert_eq!(pose.inverse_transform_vector(DVec3::Y), DVec3::Y);
    }

    #[test]
    fn serde_round_trip() {
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let pose = random_transform(&mut rng);
        let json = serde_json::to_string(&pose).unwrap();
        let back: RigidTransform = serde_json::from_str(&json).unwrap();
        // serde_json's default float parsing may differ in the last bit.
        assert!((back.rotation - pose.rotation).length() < TOL);
        assert!((back.translation - pose.translation).length() < TOL);
    }
}
