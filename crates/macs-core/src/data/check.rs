//! The checks a clip passes before it exists: shapes, finiteness, ranges and the conventions of
//! the rotation and reference-vertex members. Shared by [`Clip::new`](super::Clip::new) and the
//! NPZ reader, so a clip read from disk is held to the same rules as one built in memory.

use ndarray::{ArrayBase, ArrayView1, Data, Dimension, IntoDimension};

use super::error::DataError;
use crate::hand::{DOF_COUNT, HandPose, HandShape, SHAPE_COUNT};

/// How far a stored 6D rotation may be from orthonormal (column lengths and their dot
/// product), and how far a reference vertex may be from the one its rotation implies, as a
/// fraction of the radius. Loose enough for `f32` data that was normalised, tight enough to
/// catch a wrong convention (row-major, quaternion, degrees).
pub const ROTATION_TOLERANCE: f32 = 1e-3;

/// The shape `array` must have, or a [`DataError::ShapeMismatch`] naming `member`.
pub(crate) fn shape<S: Data, D: Dimension>(
    member: &'static str,
    array: &ArrayBase<S, D>,
    expected: &[usize],
) -> Result<(), DataError> {
    if array.shape() == expected {
        Ok(())
    } else {
        Err(DataError::ShapeMismatch {
            member,
            expected: expected.to_vec(),
            got: array.shape().to_vec(),
        })
    }
}

/// Every element of `array` is finite, or a [`DataError::NonFinite`] at the first that is not.
pub(crate) fn finite<S, D>(member: &'static str, array: &ArrayBase<S, D>) -> Result<(), DataError>
where
    S: Data<Elem = f32>,
    D: Dimension,
{
    match array.indexed_iter().find(|(_, v)| !v.is_finite()) {
        None => Ok(()),
        Some((index, _)) => Err(DataError::NonFinite {
            member,
            index: index.into_dimension().slice().to_vec(),
        }),
    }
}

/// A scalar that must be finite and positive (frame rate, mass, radius).
pub(crate) fn positive(member: &'static str, value: f64) -> Result<(), DataError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(DataError::bad_value(
            member,
            format!("{value} must be finite and positive"),
        ))
    }
}

/// Every element lies in `[0, 1]` (the support variable).
pub(crate) fn unit_interval(
    member: &'static str,
    values: ArrayView1<'_, f32>,
) -> Result<(), DataError> {
    match values.iter().position(|v| !(0.0..=1.0).contains(v)) {
        None => Ok(()),
        Some(frame) => Err(DataError::bad_value(
            member,
            format!("frame {frame}: {} is outside [0, 1]", values[frame]),
        )),
    }
}

/// The two columns of a stored 6D rotation are unit length and orthogonal.
///
/// `at` describes where the rotation is (`"frame 3, hand 1"`) for the message.
pub(crate) fn orthonormal_6d(
    member: &'static str,
    at: impl FnOnce() -> String,
    six: [f32; 6],
) -> Result<(), DataError> {
    let [c0, c1] = columns(six);
    let worst = (norm(c0) - 1.0)
        .abs()
        .max((norm(c1) - 1.0).abs())
        .max(dot(c0, c1).abs());
    if worst <= ROTATION_TOLERANCE {
        Ok(())
    } else {
        Err(DataError::bad_value(
            member,
            format!(
                "{}: {six:?} is not two orthonormal columns (off by {worst:e}, tolerance \
                 {ROTATION_TOLERANCE:e}); store the first two columns of the rotation matrix",
                at()
            ),
        ))
    }
}

/// How far (radians, or shape factor) a stored joint angle or shape factor may lie outside its
/// limit: an `f64` value exactly at a limit can round outward when stored as `f32`.
pub const LIMIT_TOLERANCE: f64 = 1e-5;

/// The joint angles of one hand lie within the limits of [`crate::hand::DOFS`].
pub(crate) fn hand_pose(
    frame: usize,
    hand: usize,
    angles: [f32; DOF_COUNT],
) -> Result<(), DataError> {
    // Zero (the rest pose) is within every limit.
    let nudged = angles.map(|a| towards(a.into(), 0.0));
    HandPose::new(nudged).map(drop).map_err(|error| {
        DataError::bad_value("hand_pose", format!("frame {frame}, hand {hand}: {error}"))
    })
}

/// The shape factors of one hand lie within the ranges of [`HandShape`].
pub(crate) fn hand_shape(hand: usize, factors: [f32; SHAPE_COUNT]) -> Result<(), DataError> {
    // One (the canonical hand) is within every range.
    let nudged = factors.map(|f| towards(f.into(), 1.0));
    HandShape::from_array(nudged)
        .map(drop)
        .map_err(|error| DataError::bad_value("hand_shape", format!("hand {hand}: {error}")))
}

/// `value` moved [`LIMIT_TOLERANCE`] towards `inside`, a value within the limits.
fn towards(value: f64, inside: f64) -> f64 {
    if (value - inside).abs() <= LIMIT_TOLERANCE {
        inside
    } else {
        value - (value - inside).signum() * LIMIT_TOLERANCE
    }
}

/// The six reference vertices of the object: the template points ±x, ±y, ±z at `radius_m`,
/// rotated by `rotation_6d`, relative to the object centre, in the order +x, −x, +y, −y, +z, −z.
///
/// TrajDiff predicts these instead of a rotation; the rotation is recovered by Procrustes. A
/// producer of `object_reference_vertices.npy` should compute them with this function: the
/// reader checks them against the stored rotation.
pub fn object_reference_vertices(rotation_6d: [f32; 6], radius_m: f64) -> [[f32; 3]; 6] {
    let [x, y] = columns(rotation_6d);
    let z = cross(x, y);
    let r = radius_m as f32;
    let scaled = |axis: [f32; 3], sign: f32| axis.map(|c| c * r * sign);
    [
        scaled(x, 1.0),
        scaled(x, -1.0),
        scaled(y, 1.0),
        scaled(y, -1.0),
        scaled(z, 1.0),
        scaled(z, -1.0),
    ]
}

/// The stored reference vertices agree with the rotation and radius of the same frame.
pub(crate) fn reference_vertices(
    member: &'static str,
    frame: usize,
    stored: [[f32; 3]; 6],
    rotation_6d: [f32; 6],
    radius_m: f64,
) -> Result<(), DataError> {
    let expected = object_reference_vertices(rotation_6d, radius_m);
    let limit = ROTATION_TOLERANCE * radius_m as f32 * 2.0;
    for (k, (s, e)) in stored.iter().zip(&expected).enumerate() {
        let distance = norm([s[0] - e[0], s[1] - e[1], s[2] - e[2]]);
        // A radius past f32's range makes the limit infinite and the distance infinite or NaN:
        // `distance > limit` alone would let every stored vertex pass.
        if distance.is_nan() || !limit.is_finite() || distance > limit {
            return Err(DataError::bad_value(
                member,
                format!(
                    "frame {frame}, vertex {k}: {s:?} is {distance:e} m from {e:?}, the point \
                     the object rotation and radius imply (order +x, -x, +y, -y, +z, -z)"
                ),
            ));
        }
    }
    Ok(())
}

/// Column 0 and column 1 of a 6D rotation.
fn columns(six: [f32; 6]) -> [[f32; 3]; 2] {
    [[six[0], six[1], six[2]], [six[3], six[4], six[5]]]
}

fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f32; 3]) -> f32 {
    dot(a, a).sqrt()
}

fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_vertices_follow_the_rotation_columns() {
        // A quarter turn about +Y: x -> -z, y -> y, z -> x.
        let six = [0.0, 0.0, -1.0, 0.0, 1.0, 0.0];
        let v = object_reference_vertices(six, 0.5);
        assert_eq!(v[0], [0.0, 0.0, -0.5]);
        assert_eq!(v[2], [0.0, 0.5, 0.0]);
        assert_eq!(v[4], [0.5, 0.0, 0.0]);
        assert_eq!(v[5], [-0.5, 0.0, 0.0]);
        assert!(orthonormal_6d("r", String::new, six).is_ok());
        assert!(orthonormal_6d("r", String::new, [1.0, 0.0, 0.0, 1.0, 0.0, 0.0]).is_err());
        assert!(orthonormal_6d("r", String::new, [2.0, 0.0, 0.0, 0.0, 1.0, 0.0]).is_err());

        let stored = object_reference_vertices(six, 0.05);
        assert!(reference_vertices("v", 0, stored, six, 0.05).is_ok());
        // A radius past f32's range made the tolerance infinite: anything was taken.
        assert!(reference_vertices("v", 0, stored, six, 1e39).is_err());
    }
}
