//! Shape parameters: how big the hand is and how it is proportioned.
//!
//! Four interpretable factors relative to the canonical hand of [`Anatomy`] instead of a learned
//! shape space: overall size, palm width, finger length and finger thickness. Per-subject
//! variation in the capture is a few percent on each; the limits allow children's to large adult
//! hands. Shape is applied to the rest pose only: each bone maps the canonical flesh around it
//! by an affine stretch (along the bone by the length factor, across by the thickness factor),
//! and the skinning weights blend the bones' maps, so the deformed mesh stays smooth and keeps
//! its vertex order.

use glam::{DMat3, DVec3};

use super::anatomy::Anatomy;
use super::skeleton::{Finger, JOINT_COUNT, Joint};

/// Number of shape parameters.
pub const SHAPE_COUNT: usize = 4;

/// Why a shape was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ShapeError {
    /// A factor is non-finite or outside its range.
    #[error("shape factor {name} = {value} is outside [{min}, {max}]")]
    OutOfRange {
        /// Which factor.
        name: &'static str,
        /// The value given.
        value: f64,
        /// Smallest allowed.
        min: f64,
        /// Largest allowed.
        max: f64,
    },
}

/// Hand shape as factors of the canonical hand (1.0 = canonical). Read from a file, the
/// factors are checked as [`HandShape::new`] checks them.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "ShapeFactors")]
pub struct HandShape {
    size: f64,
    palm_width: f64,
    finger_length: f64,
    finger_thickness: f64,
}

/// A [`HandShape`]'s fields as a file holds them, before their ranges are checked.
#[derive(serde::Deserialize)]
struct ShapeFactors {
    size: f64,
    palm_width: f64,
    finger_length: f64,
    finger_thickness: f64,
}

impl TryFrom<ShapeFactors> for HandShape {
    type Error = ShapeError;

    fn try_from(f: ShapeFactors) -> Result<Self, ShapeError> {
        Self::new(f.size, f.palm_width, f.finger_length, f.finger_thickness)
    }
}

const NAMES: [&str; SHAPE_COUNT] = ["size", "palm_width", "finger_length", "finger_thickness"];
const RANGES: [(f64, f64); SHAPE_COUNT] = [(0.7, 1.3), (0.8, 1.25), (0.8, 1.25), (0.75, 1.3)];

impl Default for HandShape {
    fn default() -> Self {
        Self::CANONICAL
    }
}

impl HandShape {
    /// The canonical hand.
    pub const CANONICAL: HandShape = HandShape {
        size: 1.0,
        palm_width: 1.0,
        finger_length: 1.0,
        finger_thickness: 1.0,
    };

    /// A shape from its factors: uniform scale, palm width, finger length, finger (and palm)
    /// thickness.
    pub fn new(
        size: f64,
        palm_width: f64,
        finger_length: f64,
        finger_thickness: f64,
    ) -> Result<Self, ShapeError> {
        Self::from_array([size, palm_width, finger_length, finger_thickness])
    }

    /// A shape from `[size, palm_width, finger_length, finger_thickness]`.
    pub fn from_array(factors: [f64; SHAPE_COUNT]) -> Result<Self, ShapeError> {
        for ((value, name), (min, max)) in factors.iter().zip(NAMES).zip(RANGES) {
            if !(min..=max).contains(value) {
                return Err(ShapeError::OutOfRange {
                    name,
                    value: *value,
                    min,
                    max,
                });
            }
        }
        let [size, palm_width, finger_length, finger_thickness] = factors;
        Ok(Self {
            size,
            palm_width,
            finger_length,
            finger_thickness,
        })
    }

    /// `[size, palm_width, finger_length, finger_thickness]`.
    pub fn to_array(self) -> [f64; SHAPE_COUNT] {
        [
            self.size,
            self.palm_width,
            self.finger_length,
            self.finger_thickness,
        ]
    }

    /// Overall scale factor.
    pub fn size(self) -> f64 {
        self.size
    }

    /// Rest joint positions of a right hand of this shape.
    pub fn shape_joints(self, anatomy: &Anatomy) -> [DVec3; JOINT_COUNT] {
        let mut joints = [DVec3::ZERO; JOINT_COUNT];
        for joint in Joint::ALL {
            let canonical = anatomy.joint(joint);
            joints[joint.index()] = match joint.parent() {
                Some(parent) if is_phalanx_segment(joint) => {
                    joints[parent.index()]
                        + (canonical - anatomy.joint(parent)) * self.finger_length * self.size
                }
                _ => self.palm_stretch() * canonical * self.size,
            };
        }
        joints
    }

    /// The affine map that carries canonical flesh around the bone starting at `joint` onto a
    /// hand of this shape, given that hand's shaped rest joints: `x ↦ linear·(x − p) + shaped_p`.
    pub fn bone_map(
        self,
        anatomy: &Anatomy,
        shaped_joints: &[DVec3; JOINT_COUNT],
        joint: Joint,
    ) -> (DMat3, DVec3) {
        let across_and_along = |along: f64| {
            let axis = anatomy.bone_direction(joint).unwrap_or(DVec3::Y);
            let projector = DMat3::from_cols(axis * axis.x, axis * axis.y, axis * axis.z);
            projector * along + (DMat3::IDENTITY - projector) * self.finger_thickness
        };
        let linear = match joint.child() {
            Some(child) if is_phalanx_segment(child) => across_and_along(self.finger_length),
            _ if joint == Joint::ThumbMetacarpal => self.palm_stretch() * across_and_along(1.0),
            _ => {
                self.palm_stretch()
                    * DMat3::from_diagonal(DVec3::new(1.0, 1.0, self.finger_thickness))
            }
        };
        (
            linear * self.size,
            shaped_joints[joint.index()] - linear * self.size * anatomy.joint(joint),
        )
    }

    fn palm_stretch(self) -> DMat3 {
        DMat3::from_diagonal(DVec3::new(self.palm_width, 1.0, 1.0))
    }
}

/// Whether the segment from `joint`'s parent to `joint` lies in a digit beyond the palm, so that
/// it scales with finger length rather than with the palm.
fn is_phalanx_segment(joint: Joint) -> bool {
    match joint.finger() {
        None => false,
        // The thumb's CMC and MCP sit in the palm; its phalanges are the two segments after.
        Some(Finger::Thumb) => joint.index() >= Joint::ThumbPhalanxDistal.index(),
        Some(finger) => joint.index() > finger.joints()[1].index(),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_shape_read_from_a_file_is_checked_like_a_new_one() {
        let shape = HandShape::new(1.1, 0.9, 1.2, 1.0).unwrap();
        let json = serde_json::to_string(&shape).unwrap();
        assert_eq!(serde_json::from_str::<HandShape>(&json).unwrap(), shape);
        // A negative size mirrors the hand through its wrist, inside out.
        let mirrored = json.replace("\"size\":1.1", "\"size\":-1.0");
        assert_ne!(mirrored, json);
        let error = serde_json::from_str::<HandShape>(&mirrored).unwrap_err();
        assert!(error.to_string().contains("size = -1"), "{error}");
    }

    #[test]
    fn canonical_shape_changes_nothing() {
        let anatomy = Anatomy::canonical();
        let joints = HandShape::CANONICAL.shape_joints(&anatomy);
        for joint in Joint::ALL {
            assert!(joints[joint.index()].distance(anatomy.joint(joint)) < 1e-15);
            let (linear, offset) = HandShape::CANONICAL.bone_map(&anatomy, &joints, joint);
            let x = DVec3::new(0.01, 0.05, -0.003);
            assert!((linear * x + offset).distance(x) < 1e-15);
        }
    }

    #[test]
    fn factors_act_where_they_should() {
        let anatomy = Anatomy::canonical();
        let tip = |shape: HandShape| shape.shape_joints(&anatomy)[Joint::MiddleFingerTip.index()];
        let knuckle = |shape: HandShape| {
            shape.shape_joints(&anatomy)[Joint::MiddleFingerPhalanxProximal.index()]
        };
        let base = anatomy.joint(Joint::MiddleFingerTip);
        let big = HandShape::new(1.1, 1.0, 1.0, 1.0).unwrap();
        assert!(tip(big).distance(base * 1.1) < 1e-12);
        let long = HandShape::new(1.0, 1.0, 1.2, 1.0).unwrap();
        assert!(knuckle(long).distance(anatomy.joint(Joint::MiddleFingerPhalanxProximal)) < 1e-12);
        let finger = base - anatomy.joint(Joint::MiddleFingerPhalanxProximal);
        assert!((tip(long) - knuckle(long)).distance(finger * 1.2) < 1e-12);
        let wide = HandShape::new(1.0, 1.2, 1.0, 1.0).unwrap();
        let pinky = Joint::PinkyFingerPhalanxProximal;
        assert!(
            (wide.shape_joints(&anatomy)[pinky.index()].x - anatomy.joint(pinky).x * 1.2).abs()
                < 1e-12
        );
    }

    #[test]
    fn bone_maps_carry_each_bone_onto_its_shaped_joints() {
        // The flesh of a bone must follow the joints at both of its ends, or shaped hands tear
        // at the joints.
        let anatomy = Anatomy::canonical();
        let shape = HandShape::new(1.1, 0.9, 1.15, 1.2).unwrap();
        let joints = shape.shape_joints(&anatomy);
        for joint in Joint::ALL {
            let (linear, offset) = shape.bone_map(&anatomy, &joints, joint);
            let ends = std::iter::once(joint).chain(joint.child());
            for end in ends {
                let mapped = linear * anatomy.joint(end) + offset;
                assert!(
                    mapped.distance(joints[end.index()]) < 1e-12,
                    "{joint:?} → {end:?}"
                );
            }
        }
    }

    #[test]
    fn out_of_range_factors_are_refused() {
        assert!(HandShape::new(2.0, 1.0, 1.0, 1.0).is_err());
        assert!(HandShape::new(1.0, f64::NAN, 1.0, 1.0).is_err());
        assert!(HandShape::from_array([1.0, 1.0, 1.0, 0.1]).is_err());
    }
}
