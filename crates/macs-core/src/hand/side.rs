//! Left and right: the left hand is the mirror image of the right one.

use glam::DVec3;

/// Which hand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// The left hand (first in two-hand arrays, as in the learned stages' K = 42 layout).
    Left,
    /// The right hand.
    Right,
}

impl Side {
    /// Both hands, left first.
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    /// The other hand.
    pub fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }

    /// Lower-case name, as used in files.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    /// Maps a point of the right hand's frame to this hand's frame: the left hand reflects x.
    pub fn mirror_point(self, p: DVec3) -> DVec3 {
        match self {
            Side::Left => DVec3::new(-p.x, p.y, p.z),
            Side::Right => p,
        }
    }

    /// Maps a rotation axis of the right hand to this hand so that the same angle gives the
    /// mirrored motion. A reflection M turns a rotation about `a` into one about `−M·a`
    /// (rotation axes are pseudovectors), hence the extra sign.
    pub fn mirror_axis(self, a: DVec3) -> DVec3 {
        match self {
            Side::Left => DVec3::new(a.x, -a.y, -a.z),
            Side::Right => a,
        }
    }

    /// Whether triangles must be re-wound to keep normals outwards after mirroring.
    pub fn flips_winding(self) -> bool {
        self == Side::Left
    }
}
