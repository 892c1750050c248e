//! Rotations and rigid poses: the 6D representation the networks speak, the rigid transform
//! every object pose is stored as, and Procrustes alignment, which turns TrajDiff's six
//! reference vertices back into a rotation.

mod procrustes;
mod rigid;
mod six_d;

pub use procrustes::{procrustes, procrustes_weighted};
pub use rigid::RigidTransform;
pub use six_d::{MIN_COLUMN_SINE, Rotation6d, RotationError, gram_schmidt};
