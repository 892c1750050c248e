//! [`Stage`]: the steps of a synthesis, reported to an observer that may stop it.

use std::fmt;

/// One step of the cascade, in the order a synthesis runs them.
///
/// An interactive caller (the viewer's mass slider) shows the stage as progress and stops a
/// synthesis whose result it no longer wants, at the next stage boundary, through
/// [`crate::Pipeline::synthesize_observed`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stage {
    /// TrajDiff samples the object's path, or RatioNet times a drawn one.
    Trajectory,
    /// HandDiff samples the 42 keypoints around the object.
    Hands,
    /// ConNet predicts per-vertex contacts.
    Contacts,
    /// Gauss–Newton fits the hand meshes.
    Fit,
}

impl Stage {
    /// All stages, in order.
    pub const ALL: [Stage; 4] = [Stage::Trajectory, Stage::Hands, Stage::Contacts, Stage::Fit];

    /// Position in [`Stage::ALL`], for a progress bar.
    pub fn index(self) -> usize {
        self as usize
    }
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Stage::Trajectory => "object trajectory",
            Stage::Hands => "hand keypoints",
            Stage::Contacts => "contacts",
            Stage::Fit => "hand fit",
        })
    }
}
