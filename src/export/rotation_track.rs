//! [`sign_continuous`]: a rotation track whose quaternion signs never flip between frames.

use macs_core::glam::DQuat;

/// Unit quaternions with each one's sign chosen nearest the previous. q and −q are one
/// rotation, but glTF's linear interpolation, and a reader that differentiates or
/// interpolates the record's arrays, would see a sign flip as a turn the long way round.
pub(crate) fn sign_continuous(rotations: impl Iterator<Item = DQuat>) -> Vec<DQuat> {
    let mut out: Vec<DQuat> = Vec::new();
    for q in rotations {
        let q = q.normalize();
        let q = match out.last() {
            Some(previous) if previous.dot(q) < 0.0 => -q,
            _ => q,
        };
        out.push(q);
    }
    out
}
