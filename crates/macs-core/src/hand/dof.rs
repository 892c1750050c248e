//! Anatomical degrees of freedom of one hand, their axes and limits, and the pose vector.
//!
//! 23 revolute degrees of freedom: the thumb's carpometacarpal joint (flexion across the palm,
//! palmar abduction, axial roll for opposition), thumb MCP and IP flexion, MCP abduction and
//! flexion plus PIP and DIP flexion of the four fingers, and a small cupping of the ring and
//! pinky metacarpals that lets the palm wrap around an object. All angles are zero in the rest
//! pose of [`Anatomy`]; flexion is positive towards the palm, abduction positive towards the
//! thumb. Several degrees of freedom on one joint act as a gimbal in table order: the first is
//! the outermost (its axis is fixed to the parent bone), later ones turn with the earlier ones.

use glam::DVec3;

use super::anatomy::Anatomy;
use super::skeleton::Joint;

/// Number of joint angles of one hand.
pub const DOF_COUNT: usize = 23;

/// What a degree of freedom does, which decides how its axis follows from the rest bones.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DofKind {
    /// Bending of a finger bone towards the palm.
    Flexion,
    /// Sideways swing of a finger at its knuckle, about the palm normal.
    Abduction,
    /// Thumb carpometacarpal swing across the palm, about the palm normal.
    ThumbFlexion,
    /// Thumb carpometacarpal lift away from the palm plane.
    ThumbAbduction,
    /// Thumb metacarpal rotation about its own axis (opposition).
    ThumbRoll,
    /// Thumb MCP and IP bending, curling the thumb towards the palm centre.
    ThumbCurl,
    /// Ring/pinky metacarpal folding that hollows the palm.
    Cupping,
}

/// One degree of freedom: which joint it turns, how, and within which limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dof {
    /// A stable name used in files and messages.
    pub name: &'static str,
    /// The joint at which the rotation happens; it turns that joint's bone and all below it.
    pub joint: Joint,
    /// What the rotation does.
    pub kind: DofKind,
    /// Lower limit in radians.
    pub min_rad: f64,
    /// Upper limit in radians.
    pub max_rad: f64,
}

const fn dof(name: &'static str, joint: Joint, kind: DofKind, min_deg: f64, max_deg: f64) -> Dof {
    Dof {
        name,
        joint,
        kind,
        min_rad: min_deg * std::f64::consts::PI / 180.0,
        max_rad: max_deg * std::f64::consts::PI / 180.0,
    }
}

/// The degrees of freedom in pose-vector order. Limits are active ranges of motion of adult
/// hands (clinical goniometry norms, narrowed where the procedural flesh would interpenetrate).
pub const DOFS: [Dof; DOF_COUNT] = {
    use DofKind::*;
    use Joint::*;
    [
        dof(
            "thumb_cmc_flexion",
            ThumbMetacarpal,
            ThumbFlexion,
            -15.0,
            50.0,
        ),
        dof(
            "thumb_cmc_abduction",
            ThumbMetacarpal,
            ThumbAbduction,
            -10.0,
            60.0,
        ),
        dof("thumb_cmc_roll", ThumbMetacarpal, ThumbRoll, -15.0, 45.0),
        dof(
            "thumb_mcp_flexion",
            ThumbPhalanxProximal,
            ThumbCurl,
            -10.0,
            65.0,
        ),
        dof(
            "thumb_ip_flexion",
            ThumbPhalanxDistal,
            ThumbCurl,
            -20.0,
            85.0,
        ),
        dof(
            "index_mcp_abduction",
            IndexFingerPhalanxProximal,
            Abduction,
            -15.0,
            15.0,
        ),
        dof(
            "index_mcp_flexion",
            IndexFingerPhalanxProximal,
            Flexion,
            -25.0,
            90.0,
        ),
        dof(
            "index_pip_flexion",
            IndexFingerPhalanxIntermediate,
            Flexion,
            -5.0,
            110.0,
        ),
        dof(
            "index_dip_flexion",
            IndexFingerPhalanxDistal,
            Flexion,
            -10.0,
            85.0,
        ),
        dof(
            "middle_mcp_abduction",
            MiddleFingerPhalanxProximal,
            Abduction,
            -12.0,
            12.0,
        ),
        dof(
            "middle_mcp_flexion",
            MiddleFingerPhalanxProximal,
            Flexion,
            -25.0,
            90.0,
        ),
        dof(
            "middle_pip_flexion",
            MiddleFingerPhalanxIntermediate,
            Flexion,
            -5.0,
            110.0,
        ),
        dof(
            "middle_dip_flexion",
            MiddleFingerPhalanxDistal,
            Flexion,
            -10.0,
            85.0,
        ),
        dof(
            "ring_cmc_cupping",
            RingFingerMetacarpal,
            Cupping,
            -5.0,
            12.0,
        ),
        dof(
            "ring_mcp_abduction",
            RingFingerPhalanxProximal,
            Abduction,
            -12.0,
            12.0,
        ),
        dof(
            "ring_mcp_flexion",
            RingFingerPhalanxProximal,
            Flexion,
            -25.0,
            90.0,
        ),
        dof(
            "ring_pip_flexion",
            RingFingerPhalanxIntermediate,
            Flexion,
            -5.0,
            110.0,
        ),
        dof(
            "ring_dip_flexion",
            RingFingerPhalanxDistal,
            Flexion,
            -10.0,
            85.0,
        ),
        dof(
            "pinky_cmc_cupping",
            PinkyFingerMetacarpal,
            Cupping,
            -5.0,
            20.0,
        ),
        dof(
            "pinky_mcp_abduction",
            PinkyFingerPhalanxProximal,
            Abduction,
            -15.0,
            18.0,
        ),
        dof(
            "pinky_mcp_flexion",
            PinkyFingerPhalanxProximal,
            Flexion,
            -25.0,
            90.0,
        ),
        dof(
            "pinky_pip_flexion",
            PinkyFingerPhalanxIntermediate,
            Flexion,
            -5.0,
            110.0,
        ),
        dof(
            "pinky_dip_flexion",
            PinkyFingerPhalanxDistal,
            Flexion,
            -10.0,
            85.0,
        ),
    ]
};

/// The rest-pose rotation axes of a right hand with the given anatomy, in the hand frame.
///
/// Axes follow the bones, so a hand of other proportions (or an imported rig) still flexes
/// towards its own palm.
pub fn rest_axes(anatomy: &Anatomy) -> [DVec3; DOF_COUNT] {
    let palmar = DVec3::NEG_Z;
    let bone = |joint: Joint| anatomy.bone_direction(joint).unwrap_or(DVec3::Y);
    // The axis that turns `direction` towards `towards` (the part of it across the bone).
    let turning_towards = |direction: DVec3, towards: DVec3| {
        let across = (towards - towards.dot(direction) * direction).normalize_or(palmar);
        direction.cross(across).normalize_or(DVec3::X)
    };
    DOFS.map(|dof| {
        let d = bone(dof.joint);
        match dof.kind {
            DofKind::Flexion => turning_towards(d, palmar),
            DofKind::Abduction => DVec3::Z,
            DofKind::ThumbFlexion => palmar,
            DofKind::ThumbAbduction => turning_towards(d, palmar),
            DofKind::ThumbRoll => d,
            DofKind::ThumbCurl => turning_towards(d, DVec3::new(0.55, 0.0, -0.85)),
            DofKind::Cupping => (turning_towards(d, palmar) + 0.5 * d).normalize(),
        }
    })
}

/// Why a pose was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PoseError {
    /// A pose vector has the wrong number of angles.
    #[error("a hand pose has {expected} angles, got {got}")]
    SizeMismatch {
        /// [`DOF_COUNT`].
        expected: usize,
        /// What was given.
        got: usize,
    },
    /// An angle index past the last degree of freedom.
    #[error("a hand pose has {DOF_COUNT} angles, so there is no angle {index}")]
    NoSuchAngle {
        /// The index given.
        index: usize,
    },
    /// An angle is NaN or infinite.
    #[error("angle {name} is not finite ({value})")]
    NonFinite {
        /// The degree of freedom.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// An angle lies outside its joint limits.
    #[error("angle {name} = {value_rad} rad is outside [{min_rad}, {max_rad}]")]
    OutOfLimits {
        /// The degree of freedom.
        name: &'static str,
        /// The value given.
        value_rad: f64,
        /// Its lower limit.
        min_rad: f64,
        /// Its upper limit.
        max_rad: f64,
    },
}

/// The 23 joint angles of one hand in radians, always within the joint limits.
///
/// A fixed-size array rather than a slice: every hand of the model has the same degrees of
/// freedom, so a pose of the wrong length cannot be built. Read from a file, it is checked as
/// [`HandPose::new`] checks it.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "[f64; DOF_COUNT]")]
pub struct HandPose([f64; DOF_COUNT]);

impl TryFrom<[f64; DOF_COUNT]> for HandPose {
    type Error = PoseError;

    fn try_from(angles_rad: [f64; DOF_COUNT]) -> Result<Self, PoseError> {
        Self::new(angles_rad)
    }
}

impl HandPose {
    /// The rest pose (all angles zero).
    pub const REST: HandPose = HandPose([0.0; DOF_COUNT]);

    /// A pose from angles that must be finite and within limits.
    pub fn new(angles_rad: [f64; DOF_COUNT]) -> Result<Self, PoseError> {
        let mut pose = Self::REST;
        for (i, angle) in angles_rad.into_iter().enumerate() {
            pose.set_angle(i, angle)?;
        }
        Ok(pose)
    }

    /// A pose from a slice, as read from a file or a network output.
    pub fn from_slice(angles_rad: &[f64]) -> Result<Self, PoseError> {
        let angles: [f64; DOF_COUNT] =
            angles_rad.try_into().map_err(|_| PoseError::SizeMismatch {
                expected: DOF_COUNT,
                got: angles_rad.len(),
            })?;
        Self::new(angles)
    }

    /// A pose with every angle clamped into its limits; non-finite angles become zero.
    pub fn clamped(angles_rad: [f64; DOF_COUNT]) -> Self {
        let mut pose = Self::REST;
        for (i, angle) in angles_rad.into_iter().enumerate() {
            pose.set_angle_clamped(i, angle);
        }
        pose
    }

    /// The angles in [`DOFS`] order.
    pub fn angles(&self) -> &[f64; DOF_COUNT] {
        &self.0
    }

    /// Angle `i` in radians.
    ///
    /// # Panics
    ///
    /// If `i` ≥ [`DOF_COUNT`], as indexing [`HandPose::angles`] would.
    pub fn angle(&self, i: usize) -> f64 {
        self.0[i]
    }

    /// Sets angle `i`, refusing an index past [`DOF_COUNT`], non-finite values and values
    /// outside the limits.
    pub fn set_angle(&mut self, i: usize, angle_rad: f64) -> Result<(), PoseError> {
        let dof = DOFS.get(i).ok_or(PoseError::NoSuchAngle { index: i })?;
        if !angle_rad.is_finite() {
            return Err(PoseError::NonFinite {
                name: dof.name,
                value: angle_rad,
            });
        }
        if angle_rad < dof.min_rad || angle_rad > dof.max_rad {
            return Err(PoseError::OutOfLimits {
                name: dof.name,
                value_rad: angle_rad,
                min_rad: dof.min_rad,
                max_rad: dof.max_rad,
            });
        }
        self.0[i] = angle_rad;
        Ok(())
    }

    /// Sets angle `i`, clamped into its limits (a non-finite value leaves it unchanged).
    ///
    /// # Panics
    ///
    /// If `i` ≥ [`DOF_COUNT`].
    pub fn set_angle_clamped(&mut self, i: usize, angle_rad: f64) {
        if angle_rad.is_finite() {
            self.0[i] = angle_rad.clamp(DOFS[i].min_rad, DOFS[i].max_rad);
        }
    }

    /// The index of the degree of freedom called `name`.
    pub fn index_of(name: &str) -> Option<usize> {
        DOFS.iter().position(|d| d.name == name)
    }

    /// A closed power fist: fingers and thumb curled in.
    pub fn fist() -> Self {
        Self::preset(&[
            ("thumb_cmc_flexion", 40.0),
            ("thumb_cmc_abduction", 25.0),
            ("thumb_cmc_roll", 30.0),
            ("thumb_mcp_flexion", 45.0),
            ("thumb_ip_flexion", 60.0),
            ("index_mcp_flexion", 85.0),
            ("index_pip_flexion", 100.0),
            ("index_dip_flexion", 60.0),
            ("middle_mcp_flexion", 85.0),
            ("middle_pip_flexion", 100.0),
            ("middle_dip_flexion", 60.0),
            ("ring_cmc_cupping", 8.0),
            ("ring_mcp_flexion", 85.0),
            ("ring_pip_flexion", 100.0),
            ("ring_dip_flexion", 60.0),
            ("pinky_cmc_cupping", 12.0),
            ("pinky_mcp_flexion", 85.0),
            ("pinky_pip_flexion", 100.0),
            ("pinky_dip_flexion", 60.0),
            ("index_mcp_abduction", -5.0),
            ("ring_mcp_abduction", 5.0),
            ("pinky_mcp_abduction", 10.0),
        ])
    }

    /// A precision pinch: thumb and index tips meet, the other fingers relaxed.
    pub fn pinch() -> Self {
        Self::preset(&[
            ("thumb_cmc_flexion", 30.0),
            ("thumb_cmc_abduction", 45.0),
            ("thumb_cmc_roll", 35.0),
            ("thumb_mcp_flexion", 15.0),
            ("thumb_ip_flexion", 20.0),
            ("index_mcp_flexion", 45.0),
            ("index_pip_flexion", 50.0),
            ("index_dip_flexion", 25.0),
            ("middle_mcp_flexion", 25.0),
            ("middle_pip_flexion", 30.0),
            ("middle_dip_flexion", 15.0),
            ("ring_mcp_flexion", 30.0),
            ("ring_pip_flexion", 35.0),
            ("ring_dip_flexion", 15.0),
            ("pinky_mcp_flexion", 35.0),
            ("pinky_pip_flexion", 40.0),
            ("pinky_dip_flexion", 20.0),
        ])
    }

    fn preset(angles_deg: &[(&str, f64)]) -> Self {
        let mut pose = Self::REST;
        for &(name, degrees) in angles_deg {
            if let Some(i) = Self::index_of(name) {
                pose.set_angle_clamped(i, degrees.to_radians());
            }
        }
        pose
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_limits_contain_rest() {
        for (i, dof) in DOFS.iter().enumerate() {
            assert_eq!(HandPose::index_of(dof.name), Some(i));
            assert!(dof.min_rad <= 0.0 && 0.0 <= dof.max_rad, "{}", dof.name);
            assert!(!dof.joint.is_tip() && dof.joint != Joint::Wrist);
        }
    }

    #[test]
    fn poses_refuse_bad_angles_and_clamp_on_request() {
        let mut pose = HandPose::REST;
        let i = HandPose::index_of("index_pip_flexion").unwrap();
        assert!(pose.set_angle(i, 1.0).is_ok());
        assert!(matches!(
            pose.set_angle(i, 3.0),
            Err(PoseError::OutOfLimits { .. })
        ));
        assert!(matches!(
            pose.set_angle(i, f64::NAN),
            Err(PoseError::NonFinite { .. })
        ));
        assert_eq!(pose.angle(i), 1.0);
        pose.set_angle_clamped(i, 3.0);
        assert_eq!(pose.angle(i), DOFS[i].max_rad);
        assert!(matches!(
            HandPose::from_slice(&[0.0; 5]),
            Err(PoseError::SizeMismatch { got: 5, .. })
        ));
        for preset in [HandPose::fist(), HandPose::pinch()] {
            assert!(HandPose::new(*preset.angles()).is_ok());
        }
        assert_eq!(
            pose.set_angle(DOF_COUNT, 0.0),
            Err(PoseError::NoSuchAngle { index: DOF_COUNT })
        );
    }

    #[test]
    fn a_pose_read_from_a_file_keeps_its_limits() {
        let pose = HandPose::fist();
        let json = serde_json::to_string(&pose).unwrap();
        assert_eq!(serde_json::from_str::<HandPose>(&json).unwrap(), pose);
        let i = HandPose::index_of("index_pip_flexion").unwrap();
        let mut angles = *pose.angles();
        angles[i] = 3.0;
        let error =
            serde_json::from_str::<HandPose>(&serde_json::to_string(&angles).unwrap()).unwrap_err();
        assert!(error.to_string().contains("index_pip_flexion"), "{error}");
    }

    #[test]
    fn axes_are_unit_and_flexion_turns_bones_towards_the_palm() {
        let anatomy = Anatomy::canonical();
        let axes = rest_axes(&anatomy);
        for (dof, axis) in DOFS.iter().zip(axes) {
            assert!((axis.length() - 1.0).abs() < 1e-12, "{}", dof.name);
            if dof.kind == DofKind::Flexion {
                let d = anatomy.bone_direction(dof.joint).unwrap();
                // A small positive rotation moves the bone's end towards −Z (palmar).
                assert!(axis.cross(d).z < -0.9, "{}", dof.name);
            }
        }
    }
}
