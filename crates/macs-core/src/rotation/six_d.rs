//! The continuous 6D rotation representation of Zhou et al. (CVPR 2019).
//!
//! Networks regress rotations as six numbers because, unlike Euler angles or quaternions,
//! this form has no discontinuity that a smooth network would have to jump across. Any six
//! numbers whose two 3-vectors are independent decode to a rotation by Gram–Schmidt, so raw
//! network outputs can be decoded without projecting them first.
//!
//! This file also holds [`RotationError`], which the rest of the module shares.

use glam::{DMat3, DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// Why a rotation or a rigid fit could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RotationError {
    /// A 6D rotation had a NaN or infinite component.
    #[error("the 6D rotation has a non-finite component: {values:?}")]
    NonFinite6d {
        /// The six components as given, `[col0, col1]`.
        values: [f64; 6],
    },
    /// One column of a 6D rotation is exactly zero, so it points nowhere.
    #[error("column {column} of the 6D rotation is zero, so it defines no axis")]
    ZeroColumn {
        /// Which column: 0 (the first axis) or 1 (the second).
        column: usize,
    },
    /// The two columns of a 6D rotation are (nearly) parallel, so the second axis is lost.
    #[error(
        "the two columns of the 6D rotation are (nearly) parallel: the sine of the angle \
         between them is {sine:e}, below {min_sine:e}, so the second axis is undefined"
    )]
    ParallelColumns {
        /// The sine of the angle between the columns.
        sine: f64,
        /// The smallest sine accepted, [`MIN_COLUMN_SINE`].
        min_sine: f64,
    },
    /// Procrustes was given point sets of different lengths.
    #[error(
        "the target has {got} points but the source has {expected}; Procrustes pairs them \
         one to one"
    )]
    SizeMismatch {
        /// Number of source points.
        expected: usize,
        /// Number of target points.
        got: usize,
    },
    /// Weighted Procrustes was given a weight count that differs from the point count.
    #[error("{got} weights were given for {expected} point pairs")]
    WeightCountMismatch {
        /// Number of point pairs.
        expected: usize,
        /// Number of weights.
        got: usize,
    },
    /// Procrustes was given no points at all.
    #[error("Procrustes needs at least one point pair, but none were given")]
    Empty,
    /// A point had a NaN or infinite coordinate.
    #[error("{set} point {index} is not finite: {point:?}")]
    NonFinitePoint {
        /// `"source"` or `"target"`.
        set: &'static str,
        /// Index of the offending point.
        index: usize,
        /// Its coordinates.
        point: [f64; 3],
    },
    /// A weight was negative, NaN or infinite.
    #[error("weight {index} is {weight}; weights must be finite and non-negative")]
    InvalidWeight {
        /// Index of the offending weight.
        index: usize,
        /// Its value.
        weight: f64,
    },
    /// Every weight was zero, so no point pair constrains the fit.
    #[error("all {count} weights are zero, so no point pair constrains the fit")]
    ZeroTotalWeight {
        /// Number of weights.
        count: usize,
    },
    /// The eigen-solver behind the rotation fit did not converge (not seen on finite input).
    #[error(
        "the rotation fit's 4x4 eigen-decomposition did not converge within {iterations} iterations"
    )]
    NotConverged {
        /// The iteration budget that was exhausted.
        iterations: usize,
    },
    /// The points are so large (near `f64::MAX`) that an intermediate value overflowed.
    #[error("the {quantity} overflowed f64; the coordinates are too large to fit")]
    Overflow {
        /// Which intermediate overflowed, e.g. `"source centroid"`.
        quantity: &'static str,
    },
}

/// The smallest sine of the angle between the two 6D columns that [`gram_schmidt`] accepts.
///
/// Below it the second axis is mostly rounding noise: removing the first column's share
/// leaves a vector of relative length `sine`, whose direction carries about `ε / sine` error.
/// At `1e-8` that is still about eight correct digits.
pub const MIN_COLUMN_SINE: f64 = 1e-8;

/// A rotation as the first two columns of its matrix, the form the networks read and write.
///
/// # Layout
///
/// The six numbers are `[col0.x, col0.y, col0.z, col1.x, col1.y, col1.z]`: the images of the
/// local x and y axes. This order is part of the network and file interface, so it does not
/// change. The components need not be orthonormal (a network's raw output never is);
/// [`Rotation6d::to_matrix`] orthonormalises them.
///
/// # Example
///
/// ```
/// use glam::DQuat;
/// use macs_core::rotation::Rotation6d;
///
/// let q = DQuat::from_rotation_y(0.7);
/// let six = Rotation6d::from_quat(q);
/// let back = six.to_quat()?;
/// assert!(back.dot(q).abs() > 1.0 - 1e-12); // q and -q are the same rotation
/// # Ok::<(), macs_core::rotation::RotationError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Rotation6d([f64; 6]);

impl Default for Rotation6d {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Rotation6d {
    /// The identity rotation: the x and y axes unchanged.
    pub const IDENTITY: Self = Self([1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);

    /// Wraps six raw numbers in the documented layout, without checking them: validity is
    /// decided when decoding, so that network outputs can be stored as they come.
    pub const fn from_array(values: [f64; 6]) -> Self {
        Self(values)
    }

    /// The six numbers in the documented layout, for feeding a network or writing a file.
    pub const fn as_array(&self) -> [f64; 6] {
        self.0
    }

    /// Builds the representation from its two columns (not checked, as in `from_array`).
    pub const fn from_columns(col0: DVec3, col1: DVec3) -> Self {
        Self([col0.x, col0.y, col0.z, col1.x, col1.y, col1.z])
    }

    /// The two stored columns, as given (not orthonormalised).
    pub const fn columns(&self) -> [DVec3; 2] {
        let v = self.0;
        [DVec3::new(v[0], v[1], v[2]), DVec3::new(v[3], v[4], v[5])]
    }

    /// Encodes a rotation matrix by keeping its first two columns; the third is implied.
    pub fn from_matrix(matrix: DMat3) -> Self {
        Self::from_columns(matrix.x_axis, matrix.y_axis)
    }

    /// Encodes a unit quaternion. Like all of glam's rotation formulas, this assumes `q` has
    /// unit length; a non-unit `q` encodes some other, distorted map.
    pub fn from_quat(q: DQuat) -> Self {
        Self::from_matrix(DMat3::from_quat(q))
    }

    /// Decodes to a proper rotation matrix by Gram–Schmidt (see [`gram_schmidt`]), failing
    /// only on non-finite, zero or parallel columns.
    pub fn to_matrix(&self) -> Result<DMat3, RotationError> {
        let [col0, col1] = self.columns();
        gram_schmidt(col0, col1).map_err(|err| match err {
            // Report all six numbers, not just the two columns gram_schmidt saw.
            RotationError::NonFinite6d { .. } => RotationError::NonFinite6d { values: self.0 },
            other => other,
        })
    }

    /// Decodes to a unit quaternion with `w ≥ 0`. `q` and `-q` are the same rotation; fixing
    /// the sign makes equal rotations give equal bits (as [`procrustes`](super::procrustes())
    /// does), but compare quaternions from elsewhere with `|q1 · q2|`.
    pub fn to_quat(&self) -> Result<DQuat, RotationError> {
        let matrix = self.to_matrix()?;
        let q = DQuat::from_mat3(&matrix).normalize();
        Ok(if q.w < 0.0 { -q } else { q })
    }
}

/// Turns two independent 3-vectors into a proper rotation matrix (det = +1).
///
/// The first column is `a1` normalised; the second is `a2` with its component along the first
/// removed, normalised; the third is their cross product. Only the directions matter: scaling
/// either input by a positive factor, or adding a multiple of `a1` to `a2`, changes nothing.
///
/// Errors rather than returning NaN when an input is non-finite, when a column is exactly zero
/// ([`RotationError::ZeroColumn`]), or when the columns are parallel to within
/// [`MIN_COLUMN_SINE`] ([`RotationError::ParallelColumns`]). Tiny but non-zero columns are
/// fine: each is rescaled by its largest component before its length is taken, so squaring
/// cannot underflow.
pub fn gram_schmidt(a1: DVec3, a2: DVec3) -> Result<DMat3, RotationError> {
    if !(a1.is_finite() && a2.is_finite()) {
        return Err(RotationError::NonFinite6d {
            values: [a1.x, a1.y, a1.z, a2.x, a2.y, a2.z],
        });
    }
    let b1 = unit_direction(a1).ok_or(RotationError::ZeroColumn { column: 0 })?;
    let u2 = unit_direction(a2).ok_or(RotationError::ZeroColumn { column: 1 })?;

    // u2 is unit, so what is left after removing its share along b1 has length sin(angle).
    let residual = u2 - b1 * b1.dot(u2);
    let sine = residual.length();
    if sine < MIN_COLUMN_SINE {
        return Err(RotationError::ParallelColumns {
            sine,
            min_sine: MIN_COLUMN_SINE,
        });
    }
    // A second pass removes what rounding left along b1 in the first; without it b1 · b2 would
    // be about ε / sine instead of ε when the columns are nearly parallel.
    let residual = residual - b1 * b1.dot(residual);
    let b2 = residual / residual.length();
    let b3 = b1.cross(b2);
    Ok(DMat3::from_cols(b1, b2, b3))
}

/// The direction of a finite vector, or `None` when it is exactly zero.
fn unit_direction(v: DVec3) -> Option<DVec3> {
    let scale = v.abs().max_element();
    if scale == 0.0 {
        return None;
    }
    // With its largest component at ±1, the squared length lies in [1, 3]: no under/overflow.
    let v = v / scale;
    Some(v / v.length())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rand_distr::StandardNormal;

    const TOL: f64 = 1e-12;

    fn random_quat(rng: &mut ChaCha8Rng) -> DQuat {
        // A normalised 4D Gaussian is uniform on the unit sphere, hence on SO(3).
        let v: [f64; 4] = std::array::from_fn(|_| rng.sample(StandardNormal));
        DQuat::from_xyzw(v[0], v[1], v[2], v[3]).normalize()
    }

    fn random_vec(rng: &mut ChaCha8Rng) -> DVec3 {
        DVec3::new(
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
        )
    }

    fn max_abs_diff(a: DMat3, b: DMat3) -> f64 {
        (a - b)
            .to_cols_array()
            .iter()
            .fold(0.0, |m, x| m.max(x.abs()))
    }

    fn assert_proper_rotation(m: DMat3) {
        let gram = m.transpose() * m;
        assert!(
            max_abs_diff(gram, DMat3::IDENTITY) < TOL,
            "not orthonormal: {m:?}"
        );
        assert!(
            (m.determinant() - 1.0).abs() < TOL,
            "det {} for {m:?}",
            m.determinant()
        );
    }

    #[test]
    fn identity_is_default_and_decodes_to_identity() {
        assert_eq!(Rotation6d::default(), Rotation6d::IDENTITY);
        let m = Rotation6d::IDENTITY.to_matrix().unwrap();
        assert!(max_abs_diff(m, DMat3::IDENTITY) < TOL);
    }

    #[test]
    fn layout_is_first_two_columns() {
        // A quarter turn about z sends x to y and y to -x.
        let six = Rotation6d::from_quat(DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2));
        let expected = [0.0, 1.0, 0.0, -1.0, 0.0, 0.0];
        for (got, want) in six.as_array().iter().zip(expected) {
            assert!((got - want).abs() < TOL, "{:?}", six.as_array());
        }
        let values = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let six = Rotation6d::from_array(values);
        assert_eq!(six.as_array(), values);
        assert_eq!(
            six.columns(),
            [DVec3::new(1.0, 2.0, 3.0), DVec3::new(4.0, 5.0, 6.0)]
        );
        assert_eq!(
            Rotation6d::from_columns(six.columns()[0], six.columns()[1]),
            six
        );
    }

    #[test]
    fn matrix_round_trip_on_random_rotations() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..1000 {
            let m = DMat3::from_quat(random_quat(&mut rng));
            let back = Rotation6d::from_matrix(m).to_matrix().unwrap();
            assert!(max_abs_diff(m, back) < TOL, "{m:?} vs {back:?}");
        }
    }

    #[test]
    fn quaternion_round_trip_on_random_rotations() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..1000 {
            let q = random_quat(&mut rng);
            let back = Rotation6d::from_quat(q).to_quat().unwrap();
            assert!((back.length() - 1.0).abs() < TOL);
            assert!(back.w >= 0.0);
            // Same rotation up to the double cover's sign.
            let sign = back.dot(q).signum();
            let diff = (back * sign - q).length();
            assert!(diff < TOL, "{q:?} vs {back:?}");
        }
    }

    #[test]
    fn six_d_matrix_quaternion_chain_agrees() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200 {
            let q = random_quat(&mut rng);
            let six = Rotation6d::from_quat(q);
            let m = six.to_matrix().unwrap();
            let from_m = Rotation6d::from_matrix(m);
            for (a, b) in six.as_array().iter().zip(from_m.as_array()) {
                assert!((a - b).abs() < TOL);
            }
            let q2 = six.to_quat().unwrap();
            assert!(max_abs_diff(DMat3::from_quat(q2), m) < TOL);
        }
    }

    #[test]
    fn perturbed_six_d_decodes_to_proper_rotation() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for _ in 0..1000 {
            let m = DMat3::from_quat(random_quat(&mut rng));
            let noise = 0.3;
            let a1 = m.x_axis + random_vec(&mut rng) * noise;
            let a2 = m.y_axis + random_vec(&mut rng) * noise;
            let Ok(r) = gram_schmidt(a1, a2) else {
                continue; // a rare draw can land parallel; the error case is tested below
            };
            assert_proper_rotation(r);
            // The first axis keeps a1's direction; the second stays in the plane of a1, a2.
            assert!(r.x_axis.cross(a1).length() < TOL * a1.length());
            assert!(r.z_axis.dot(a2).abs() < TOL * a2.length());
            assert!(r.y_axis.dot(a2) > 0.0);
        }
    }

    #[test]
    fn arbitrary_columns_decode_to_proper_rotation() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..1000 {
            let r = gram_schmidt(random_vec(&mut rng), random_vec(&mut rng)).unwrap();
            assert_proper_rotation(r);
        }
    }

    #[test]
    fn gram_schmidt_ignores_column_scale_and_shear() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        for _ in 0..500 {
            let a1 = random_vec(&mut rng);
            let a2 = random_vec(&mut rng);
            let base = gram_schmidt(a1, a2).unwrap();
            let s1 = 10f64.powf(rng.random_range(-6.0..6.0));
            let s2 = 10f64.powf(rng.random_range(-6.0..6.0));
            let scaled = gram_schmidt(a1 * s1, a2 * s2).unwrap();
            assert!(max_abs_diff(base, scaled) < TOL);
            let shear = rng.random_range(-3.0..3.0);
            let sheared = gram_schmidt(a1, a2 + a1 * shear).unwrap();
            assert!(max_abs_diff(base, sheared) < 1e-11);
        }
    }

    #[test]
    fn extreme_but_valid_scales_decode() {
        let a1 = DVec3::new(1.0, 2.0, 3.0);
        let a2 = DVec3::new(-1.0, 0.5, 2.0);
        let base = gram_schmidt(a1, a2).unwrap();
        for scale in [1e-300, 1e-200, 1e200, 1e300] {
            let r = gram_schmidt(a1 * scale, a2 * scale).unwrap();
            assert!(max_abs_diff(base, r) < TOL, "scale {scale}");
        }
    }

    #[test]
    fn nearly_parallel_columns_above_threshold_stay_orthonormal() {
        let a1 = DVec3::new(0.3, -0.2, 0.9);
        let side = a1.normalize().any_orthonormal_vector();
        let r = gram_schmidt(a1, a1 + side * (a1.length() * 1e-7)).unwrap();
        assert_proper_rotation(r);
        assert!((r.y_axis - side).length() < 1e-8);
    }

    #[test]
    fn degenerate_six_d_inputs_error() {
        let x = DVec3::X;
        let y = DVec3::Y;
        assert_eq!(
            gram_schmidt(DVec3::ZERO, y),
            Err(RotationError::ZeroColumn { column: 0 })
        );
        assert_eq!(
            gram_schmidt(x, DVec3::ZERO),
            Err(RotationError::ZeroColumn { column: 1 })
        );
        for a2 in [x * 3.0, -x, x + y * 1e-10] {
            match gram_schmidt(x, a2) {
                Err(RotationError::ParallelColumns { sine, min_sine }) => {
                    assert!(sine < min_sine);
                }
                other => panic!("expected ParallelColumns for {a2:?}, got {other:?}"),
            }
        }
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let six = Rotation6d::from_array([1.0, 0.0, 0.0, 0.0, bad, 0.0]);
            assert!(matches!(
                six.to_matrix(),
                Err(RotationError::NonFinite6d { .. })
            ));
            assert!(matches!(
                six.to_quat(),
                Err(RotationError::NonFinite6d { .. })
            ));
            assert!(gram_schmidt(DVec3::new(bad, 0.0, 0.0), y).is_err());
        }
        let all_zero = Rotation6d::from_array([0.0; 6]);
        assert_eq!(
            all_zero.to_matrix(),
            Err(RotationError::ZeroColumn { column: 0 })
        );
    }

    #[test]
    fn non_finite_error_reports_all_six_numbers() {
        let values = [1.0, 0.0, f64::INFINITY, 0.0, 1.0, 0.0];
        let err = Rotation6d::from_array(values).to_matrix().unwrap_err();
        assert_eq!(err, RotationError::NonFinite6d { values });
        assert!(err.to_string().contains("non-finite"));
    }

    #[test]
    fn serde_uses_the_plain_six_number_array() {
        let six = Rotation6d::from_array([1.0, 0.0, 0.0, 0.0, 0.5, 0.5]);
        let json = serde_json::to_string(&six).unwrap();
        assert_eq!(json, "[1.0,0.0,0.0,0.0,0.5,0.5]");
        let back: Rotation6d = serde_json::from_str(&json).unwrap();
        assert_eq!(back, six);
    }
}
