//! Procrustes alignment: the proper rigid transform that best maps one point set onto another.
//!
//! TrajDiff does not output rotations: it outputs six reference vertices on the object's
//! surface (Sec. 3.3.1), because points and translations then share one Cartesian space.
//! Aligning the template vertices onto them recovers the rotation. The same fit serves any
//! "which pose explains these points" question (markers, fitted joints).
//!
//! The optimum is Kabsch's (Umeyama's without scale): centre both sets, form their weighted
//! 3×3 cross-covariance, and take the best *proper* rotation — the SVD solution with its
//! determinant correction. It is computed here in Horn's equivalent quaternion form, as the
//! top eigenvector of a symmetric 4×4 matrix built from the covariance, for two reasons:
//!
//! - Accuracy. nalgebra 0.34's SVD loses accuracy when a singular value is small but not zero
//!   (dimforge/nalgebra#1172), which is what planar or nearly collinear point sets produce:
//!   on exact data it left residuals up to 1e-4 where a perfect fit exists. Its symmetric
//!   eigen-solver keeps them near 1e-12 on the same inputs.
//! - Properness for free. A unit quaternion cannot encode a reflection, so when the best
//!   orthogonal map would mirror the set, the top eigenvalue is `σ₁ + σ₂ − σ₃`: the same
//!   answer as flipping the SVD's weakest direction, with no sign test to get wrong.

use glam::{DQuat, DVec3};
use nalgebra::{Matrix3, Matrix4, SymmetricEigen, Vector3};

use super::{RigidTransform, RotationError};

/// Iteration budget of the 4×4 eigen-solver; it converges in a few dozen, so this only
/// guards against a hang.
const MAX_EIGEN_ITERATIONS: usize = 10_000;

/// The least-squares proper rigid transform mapping `source` onto `target`, pairing points by
/// index: it minimises `Σ |R · sᵢ + t − tᵢ|²` over rotations `R` (det = +1) and translations.
///
/// The result is always a proper rotation, even when the target is a mirror image of the
/// source and the best orthogonal map would be a reflection; that case returns the best
/// rotation instead. The quaternion is returned with `w ≥ 0`, so equal inputs give equal
/// bits. This is [`procrustes_weighted`] with all weights 1.
///
/// # Degenerate input
///
/// With fewer than three non-collinear points the rotation is not fully determined: points on
/// one line leave the spin about that line free, and a single point (or any set whose points
/// all coincide) leaves the whole rotation free. A valid rotation is returned anyway — one of
/// the equally good ones, identity when a set collapses to a point — and the translation
/// still maps the source centroid onto the target centroid.
///
/// # Errors
///
/// [`RotationError::SizeMismatch`] when the sets differ in length, [`RotationError::Empty`]
/// when they are empty, and [`RotationError::NonFinitePoint`] for a NaN or infinite coordinate.
///
/// # Example
///
/// Recovering an object's pose from its six reference vertices:
///
/// ```
/// use glam::{DQuat, DVec3};
/// use macs_core::rotation::{RigidTransform, procrustes};
///
/// let r = 0.1;
/// let template = [DVec3::X, -DVec3::X, DVec3::Y, -DVec3::Y, DVec3::Z, -DVec3::Z].map(|v| v * r);
/// let pose = RigidTransform::new(DQuat::from_rotation_x(1.0), DVec3::new(0.0, 1.0, -0.4));
/// let observed: Vec<DVec3> = template.iter().map(|&p| pose.transform_point(p)).collect();
///
/// let fit = procrustes(&template, &observed)?;
/// assert!(fit.rotation.dot(pose.rotation).abs() > 1.0 - 1e-12);
/// assert!((fit.translation - pose.translation).length() < 1e-12);
/// # Ok::<(), macs_core::rotation::RotationError>(())
/// ```
pub fn procrustes(source: &[DVec3], target: &[DVec3]) -> Result<RigidTransform, RotationError> {
    let weights = vec![1.0; source.len()];
    procrustes_weighted(source, target, &weights)
}

/// Weighted Procrustes: minimises `Σ wᵢ |R · sᵢ + t − tᵢ|²`, so trusted pairs count more and
/// pairs of weight 0 are ignored entirely (their points may be anything finite).
///
/// Only the ratios of the weights matter. Everything in [`procrustes`] about reflections and
/// degenerate sets holds here for the pairs of positive weight.
///
/// # Errors
///
/// As [`procrustes`], plus [`RotationError::WeightCountMismatch`] when there is not one weight
/// per pair, [`RotationError::InvalidWeight`] for a negative or non-finite weight, and
/// [`RotationError::ZeroTotalWeight`] when every weight is zero. Coordinates near `f64::MAX`
/// can give [`RotationError::Overflow`].
pub fn procrustes_weighted(
    source: &[DVec3],
    target: &[DVec3],
    weights: &[f64],
) -> Result<RigidTransform, RotationError> {
    let weights = validate(source, target, weights)?;

    let source_centroid = weighted_centroid(source, &weights, "source centroid")?;
    let target_centroid = weighted_centroid(target, &weights, "target centroid")?;

    let rotation = best_rotation(source, target, &weights, source_centroid, target_centroid)?;
    let translation = target_centroid - rotation * source_centroid;
    if !translation.is_finite() {
        return Err(RotationError::Overflow {
            quantity: "translation",
        });
    }
    Ok(RigidTransform::new(rotation, translation))
}

/// Checks the inputs and returns the weights divided by the largest one, which keeps every
/// later sum within `[0, n]` however large the caller's weights were.
fn validate(
    source: &[DVec3],
    target: &[DVec3],
    weights: &[f64],
) -> Result<Vec<f64>, RotationError> {
    if target.len() != source.len() {
        return Err(RotationError::SizeMismatch {
            expected: source.len(),
            got: target.len(),
        });
    }
    if weights.len() != source.len() {
        return Err(RotationError::WeightCountMismatch {
            expected: source.len(),
            got: weights.len(),
        });
    }
    if source.is_empty() {
        return Err(RotationError::Empty);
    }
    for (set, points) in [("source", source), ("target", target)] {
        if let Some((index, p)) = points.iter().enumerate().find(|(_, p)| !p.is_finite()) {
            return Err(RotationError::NonFinitePoint {
                set,
                index,
                point: p.to_array(),
            });
        }
    }
    if let Some((index, &weight)) = weights
        .iter()
        .enumerate()
        .find(|&(_, &w)| !(w.is_finite() && w >= 0.0))
    {
        return Err(RotationError::InvalidWeight { index, weight });
    }
    let max_weight = weights.iter().copied().fold(0.0, f64::max);
    if max_weight == 0.0 {
        return Err(RotationError::ZeroTotalWeight {
            count: weights.len(),
        });
    }
    Ok(weights.iter().map(|w| w / max_weight).collect())
}

/// The weighted mean of `points`; `weights` are already scaled into `[0, 1]` with a 1 among them.
fn weighted_centroid(
    points: &[DVec3],
    weights: &[f64],
    quantity: &'static str,
) -> Result<DVec3, RotationError> {
    let total: f64 = weights.iter().sum();
    // Dividing each term first keeps the sum near the points' own magnitude.
    let centroid = points
        .iter()
        .zip(weights)
        .fold(DVec3::ZERO, |acc, (p, w)| acc + *p * (w / total));
    if centroid.is_finite() {
        Ok(centroid)
    } else {
        Err(RotationError::Overflow { quantity })
    }
}

/// The proper rotation maximising `Σ wᵢ (tᵢ − t̄) · R (sᵢ − s̄)`, which is the least-squares
/// rotation once both sets are centred.
fn best_rotation(
    source: &[DVec3],
    target: &[DVec3],
    weights: &[f64],
    source_centroid: DVec3,
    target_centroid: DVec3,
) -> Result<DQuat, RotationError> {
    // Scaling each centred set by its own extent leaves the optimal rotation unchanged (the
    // covariance only scales by a positive factor) but keeps its entries away from overflow
    // and underflow. Only pairs that carry weight set the extent, so a zero-weight outlier
    // cannot squash the others to nothing.
    let source_extent = weighted_extent(source, weights, source_centroid, "centred source")?;
    let target_extent = weighted_extent(target, weights, target_centroid, "centred target")?;
    if source_extent == 0.0 || target_extent == 0.0 {
        // A set collapsed to one point: every rotation fits equally well.
        return Ok(DQuat::IDENTITY);
    }

    let mut covariance = Matrix3::<f64>::zeros();
    for ((s, t), &w) in source.iter().zip(target).zip(weights) {
        if w == 0.0 {
            continue; // a far-off ignored point could overflow when scaled, and 0 · ∞ is NaN
        }
        let s = to_na((*s - source_centroid) / source_extent);
        let t = to_na((*t - target_centroid) / target_extent);
        covariance += s * t.transpose() * w;
    }

    let eigen =
        SymmetricEigen::try_new(horn_matrix(&covariance), f64::EPSILON, MAX_EIGEN_ITERATIONS)
            .ok_or(RotationError::NotConverged {
                iterations: MAX_EIGEN_ITERATIONS,
            })?;
    let top = eigen.eigenvectors.column(eigen.eigenvalues.imax());
    let rotation = DQuat::from_xyzw(top[1], top[2], top[3], top[0]).normalize();
    // q and -q are the same rotation; a fixed sign keeps the output canonical.
    Ok(if rotation.w < 0.0 {
        -rotation
    } else {
        rotation
    })
}

/// Horn's symmetric 4×4 matrix for the cross-covariance `c = Σ wᵢ sᵢ tᵢᵀ` (centred sets):
/// for a unit quaternion `q = (w, x, y, z)`, `qᵀ N q = tr(R(q) c)`, the quantity the
/// least-squares rotation maximises, so the best rotation is N's top eigenvector.
#[rustfmt::skip]
fn horn_matrix(c: &Matrix3<f64>) -> Matrix4<f64> {
    let [xx, xy, xz] = [c[(0, 0)], c[(0, 1)], c[(0, 2)]];
    let [yx, yy, yz] = [c[(1, 0)], c[(1, 1)], c[(1, 2)]];
    let [zx, zy, zz] = [c[(2, 0)], c[(2, 1)], c[(2, 2)]];
    Matrix4::new(
        xx + yy + zz, yz - zy, zx - xz, xy - yx,
        yz - zy, xx - yy - zz, xy + yx, zx + xz,
        zx - xz, xy + yx, yy - xx - zz, yz + zy,
        xy - yx, zx + xz, yz + zy, zz - xx - yy,
    )
}

/// The largest coordinate magnitude among the centred points of positive weight.
fn weighted_extent(
    points: &[DVec3],
    weights: &[f64],
    centroid: DVec3,
    quantity: &'static str,
) -> Result<f64, RotationError> {
    let extent = points
        .iter()
        .zip(weights)
        .filter(|(_, w)| **w > 0.0)
        .map(|(p, _)| (*p - centroid).abs().max_element())
        .fold(0.0, f64::max);
    if extent.is_finite() {
        Ok(extent)
    } else {
        Err(RotationError::Overflow { quantity })
    }
}

fn to_na(v: DVec3) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use glam::DMat3;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rand_distr::StandardNormal;

    fn random_vec(rng: &mut ChaCha8Rng) -> DVec3 {
        DVec3::new(
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
        )
    }

    fn random_quat(rng: &mut ChaCha8Rng) -> DQuat {
        let v: [f64; 4] = std::array::from_fn(|_| rng.sample(StandardNormal));
        DQuat::from_xyzw(v[0], v[1], v[2], v[3]).normalize()
    }

    fn random_points(rng: &mut ChaCha8Rng, n: usize) -> Vec<DVec3> {
        (0..n).map(|_| random_vec(rng)).collect()
    }

    fn apply(pose: &RigidTransform, points: &[DVec3]) -> Vec<DVec3> {
        points.iter().map(|&p| pose.transform_point(p)).collect()
    }

    /// The angle of the rotation taking `a` to `b`, stable near zero.
    fn rotation_angle(a: DQuat, b: DQuat) -> f64 {
        let d = a.conjugate() * b;
        2.0 * d.xyz().length().atan2(d.w.abs())
    }

    fn residual(pose: &RigidTransform, source: &[DVec3], target: &[DVec3]) -> f64 {
        source
            .iter()
            .zip(target)
            .map(|(&s, &t)| (pose.transform_point(s) - t).length_squared())
            .sum()
    }

    fn assert_proper(q: DQuat) {
        assert!((q.length() - 1.0).abs() < 1e-12);
        let m = DMat3::from_quat(q);
        assert!((m.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn recovers_exact_rotation_and_translation() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        for n in [3, 4, 6, 10, 50, 200] {
            for _ in 0..50 {
                let pose = RigidTransform::new(random_quat(&mut rng), random_vec(&mut rng) * 2.0);
                let source = random_points(&mut rng, n);
                let target = apply(&pose, &source);
                let fit = procrustes(&source, &target).unwrap();
                assert_proper(fit.rotation);
                assert!(fit.rotation.w >= 0.0, "the sign is canonical");
                assert!(
                    rotation_angle(fit.rotation, pose.rotation) < 1e-10,
                    "n = {n}"
                );
                assert!((fit.translation - pose.translation).length() < 1e-10);
                for (s, t) in source.iter().zip(&target) {
                    assert!((fit.transform_point(*s) - *t).length() < 1e-10);
                }
            }
        }
    }

    /// The ratio of the smaller to the larger spread of points lying in the z = 0 plane:
    /// near zero when they are nearly collinear and the spin about their line is ill-posed.
    fn planar_spread_ratio(points: &[DVec3]) -> f64 {
        let n = points.len() as f64;
        let c = points.iter().copied().sum::<DVec3>() / n;
        let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
        for p in points {
            let d = *p - c;
            xx += d.x * d.x;
            xy += d.x * d.y;
            yy += d.y * d.y;
        }
        let mean = 0.5 * (xx + yy);
        let half_gap = (0.25 * (xx - yy) * (xx - yy) + xy * xy).sqrt();
        (mean - half_gap) / (mean + half_gap)
    }

    #[test]
    fn recovers_coplanar_sets_including_three_points() {
        // Coplanar points give a rank-2 covariance: the fit must pick the right plane normal
        // rather than mirror the plane, and stay exact when the set is thin.
        let mut rng = ChaCha8Rng::seed_from_u64(22);
        for n in [3, 4, 8] {
            for _ in 0..500 {
                let source: Vec<DVec3> = (0..n)
                    .map(|_| {
                        DVec3::new(rng.sample(StandardNormal), rng.sample(StandardNormal), 0.0)
                    })
                    .collect();
                let pose = RigidTransform::new(random_quat(&mut rng), random_vec(&mut rng));
                let target = apply(&pose, &source);
                let fit = procrustes(&source, &target).unwrap();
                assert_proper(fit.rotation);
                for (s, t) in source.iter().zip(&target) {
                    assert!((fit.transform_point(*s) - *t).length() < 1e-10, "n = {n}");
                }
                // The pose itself is only well determined when the set is not nearly a line.
                if planar_spread_ratio(&source) > 1e-4 {
                    assert!(
                        rotation_angle(fit.rotation, pose.rotation) < 1e-10,
                        "n = {n}"
                    );
                    assert!((fit.translation - pose.translation).length() < 1e-10);
                }
            }
        }
    }

    #[test]
    fn thin_triangle_fits_exactly() {
        // A nearly collinear triangle on which an SVD-based fit (nalgebra 0.34) left residuals
        // of about 1e-6: the reason this module uses Horn's eigenvector form.
        let source = [
            DVec3::new(-0.6056120787980596, 0.6531984416261329, 0.0),
            DVec3::new(1.3501529599002247, -0.7886032309996092, 0.0),
            DVec3::new(-0.8968355075818661, 0.8693470758901529, 0.0),
        ];
        for i in 0..20 {
            let axis_angle = DVec3::new(0.3 * f64::from(i), -0.2, 1.0 + 0.1 * f64::from(i));
            let pose = RigidTransform::new(DQuat::from_scaled_axis(axis_angle), DVec3::ONE);
            let target = apply(&pose, &source);
            let fit = procrustes(&source, &target).unwrap();
            for (s, t) in source.iter().zip(&target) {
                let miss = (fit.transform_point(*s) - *t).length();
                assert!(miss < 1e-10, "pose {i}: {miss:e}");
            }
        }
    }

    #[test]
    fn recovers_approximately_under_small_noise() {
        let mut rng = ChaCha8Rng::seed_from_u64(23);
        let noise_m = 1e-4;
        for _ in 0..100 {
            let pose = RigidTransform::new(random_quat(&mut rng), random_vec(&mut rng));
            let source = random_points(&mut rng, 30);
            let target: Vec<DVec3> = apply(&pose, &source)
                .into_iter()
                .map(|p| p + random_vec(&mut rng) * noise_m)
                .collect();
            let fit = procrustes(&source, &target).unwrap();
            assert_proper(fit.rotation);
            assert!(rotation_angle(fit.rotation, pose.rotation) < 1e-3);
            assert!((fit.translation - pose.translation).length() < 1e-3);
            // The fit explains the data at least as well as the truth does.
            assert!(residual(&fit, &source, &target) <= residual(&pose, &source, &target) + 1e-15);
        }
    }

    #[test]
    fn mirrored_target_still_gives_a_proper_rotation() {
        let mut rng = ChaCha8Rng::seed_from_u64(24);
        for _ in 0..100 {
            let source = random_points(&mut rng, 12);
            let pose = RigidTransform::new(random_quat(&mut rng), random_vec(&mut rng));
            // Mirror through the x = 0 plane, then move: no rotation can match this exactly.
            let target: Vec<DVec3> = source
                .iter()
                .map(|p| pose.transform_point(DVec3::new(-p.x, p.y, p.z)))
                .collect();
            let fit = procrustes(&source, &target).unwrap();
            assert_proper(fit.rotation);
            let best = residual(&fit, &source, &target);
            assert!(best > 1e-6, "a rotation cannot reproduce a mirror image");
            assert_no_nearby_rotation_does_better(&mut rng, &fit, &source, &target);
        }
    }

    /// Brute-force optimality: perturbing the fitted rotation (and re-centring the translation,
    /// or perturbing it) never lowers the residual.
    fn assert_no_nearby_rotation_does_better(
        rng: &mut ChaCha8Rng,
        fit: &RigidTransform,
        source: &[DVec3],
        target: &[DVec3],
    ) {
        let best = residual(fit, source, target);
        let n = source.len() as f64;
        let source_centroid = source.iter().copied().sum::<DVec3>() / n;
        let target_centroid = target.iter().copied().sum::<DVec3>() / n;
        for step in [1e-1, 1e-2, 1e-3, 1e-4] {
            for _ in 0..50 {
                let nudge = DQuat::from_scaled_axis(random_vec(rng) * step);
                let rotation = (nudge * fit.rotation).normalize();
                let recentred =
                    RigidTransform::new(rotation, target_centroid - rotation * source_centroid);
                let shifted =
                    RigidTransform::new(rotation, fit.translation + random_vec(rng) * step);
                let slack = 1e-12 * (1.0 + best);
                assert!(residual(&recentred, source, target) >= best - slack);
                assert!(residual(&shifted, source, target) >= best - slack);
            }
        }
    }

    #[test]
    fn residual_is_no_larger_than_nearby_rotations() {
        let mut rng = ChaCha8Rng::seed_from_u64(25);
        for _ in 0..50 {
            let source = random_points(&mut rng, 15);
            let pose = RigidTransform::new(random_quat(&mut rng), random_vec(&mut rng));
            let target: Vec<DVec3> = apply(&pose, &source)
                .into_iter()
                .map(|p| p + random_vec(&mut rng) * 0.05)
                .collect();
            let fit = procrustes(&source, &target).unwrap();
            assert_no_nearby_rotation_does_better(&mut rng, &fit, &source, &target);
        }
    }

    #[test]
    fn six_reference_vertices_recover_the_object_pose() {
        let radius_m = 0.1;
        let template = [
            DVec3::X * radius_m,
            -DVec3::X * radius_m,
            DVec3::Y * radius_m,
            -DVec3::Y * radius_m,
            DVec3::Z * radius_m,
            -DVec3::Z * radius_m,
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(26);
        for _ in 0..500 {
            let pose = RigidTransform::new(random_quat(&mut rng), random_vec(&mut rng));
            let reference = apply(&pose, &template);
            let fit = procrustes(&template, &reference).unwrap();
            assert_proper(fit.rotation);
            assert!(rotation_angle(fit.rotation, pose.rotation) < 1e-10);
            assert!((fit.translation - pose.translation).length() < 1e-10);

            // The network's output is noisy; the recovered pose should degrade gracefully.
            let noisy: Vec<DVec3> = reference
                .iter()
                .map(|&p| p + random_vec(&mut rng) * 1e-3)
                .collect();
            let fit = procrustes(&template, &noisy).unwrap();
            assert_proper(fit.rotation);
            assert!(rotation_angle(fit.rotation, pose.rotation) < 0.05);
            assert!((fit.translation - pose.translation).length() < 5e-3);
        }
    }

    #[test]
    fn equal_weights_match_unweighted() {
        let mut rng = ChaCha8Rng::seed_from_u64(27);
        for _ in 0..100 {
            let source = random_points(&mut rng, 10);
            let pose = RigidTransform::new(random_quat(&mut rng), random_vec(&mut rng));
            let target: Vec<DVec3> = apply(&pose, &source)
                .into_iter()
                .map(|p| p + random_vec(&mut rng) * 0.1)
                .collect();
            let plain = procrustes(&source, &target).unwrap();
            let weight = rng.random_range(0.01..100.0);
            let weighted = procrustes_weighted(&source, &target, &[weight; 10]).unwrap();
            assert!(rotation_angle(plain.rotation, weighted.rotation) < 1e-12);
            assert!((plain.translation - weighted.translation).length() < 1e-12);
        }
    }

    #[test]
    fn zero_weight_pairs_are_ignored() {
        let mut rng = ChaCha8Rng::seed_from_u64(28);
        for _ in 0..50 {
            let pose = RigidTransform::new(random_quat(&mut rng), random_vec(&mut rng));
            let mut source = random_points(&mut rng, 8);
            let mut target = apply(&pose, &source);
            let mut weights: Vec<f64> = (0..8).map(|_| rng.random_range(0.5..2.0)).collect();
            // Outliers, one of them enormous, that must not disturb the fit.
            source.extend([
                DVec3::splat(1e12),
                DVec3::new(3.0, -2.0, 1.0),
                DVec3::splat(1e300),
            ]);
            target.extend([
                DVec3::splat(-1e12),
                DVec3::new(-50.0, 4.0, 9.0),
                DVec3::splat(-1e300),
            ]);
            weights.extend([0.0, 0.0, 0.0]);
            let fit = procrustes_weighted(&source, &target, &weights).unwrap();
            assert!(rotation_angle(fit.rotation, pose.rotation) < 1e-10);
            assert!((fit.translation - pose.translation).length() < 1e-10);
        }
    }

    #[test]
    fn heavier_weights_pull_the_fit_closer() {
        let mut rng = ChaCha8Rng::seed_from_u64(29);
        let source = random_points(&mut rng, 10);
        let pose = RigidTransform::new(random_quat(&mut rng), random_vec(&mut rng));
        let mut target = apply(&pose, &source);
        target[0] += DVec3::new(0.3, 0.0, 0.0);
        let light = procrustes(&source, &target).unwrap();
        let mut weights = [1.0; 10];
        weights[0] = 50.0;
        let heavy = procrustes_weighted(&source, &target, &weights).unwrap();
        let miss = |fit: &RigidTransform| (fit.transform_point(source[0]) - target[0]).length();
        assert!(miss(&heavy) < miss(&light));
    }

    #[test]
    fn degenerate_sets_return_a_valid_rotation() {
        let pose = RigidTransform::new(DQuat::from_rotation_y(0.8), DVec3::new(1.0, 2.0, 3.0));

        // One point: only the translation is determined.
        let source = [DVec3::new(0.5, -0.5, 0.2)];
        let target = apply(&pose, &source);
        let fit = procrustes(&source, &target).unwrap();
        assert_eq!(fit.rotation, DQuat::IDENTITY);
        assert!((fit.transform_point(source[0]) - target[0]).length() < 1e-12);

        // Collinear points: the spin about the line is free, but the points still map exactly.
        let source: Vec<DVec3> = (0..5)
            .map(|i| DVec3::new(1.0, 2.0, -1.0) * f64::from(i))
            .collect();
        let target = apply(&pose, &source);
        let fit = procrustes(&source, &target).unwrap();
        assert_proper(fit.rotation);
        for (s, t) in source.iter().zip(&target) {
            assert!((fit.transform_point(*s) - *t).length() < 1e-10);
        }

        // A target collapsed to one point.
        let source = [DVec3::X, DVec3::Y, DVec3::Z];
        let target = [DVec3::ONE; 3];
        let fit = procrustes(&source, &target).unwrap();
        assert_proper(fit.rotation);
        assert!((fit.transform_point(DVec3::ONE / 3.0) - DVec3::ONE).length() < 1e-12);
    }

    #[test]
    fn huge_and_tiny_coordinates_do_not_overflow() {
        let mut rng = ChaCha8Rng::seed_from_u64(30);
        let pose = RigidTransform::new(random_quat(&mut rng), DVec3::ZERO);
        let base = random_points(&mut rng, 6);
        for scale in [1e-150, 1e150] {
            let source: Vec<DVec3> = base.iter().map(|p| *p * scale).collect();
            let target = apply(&pose, &source);
            let fit = procrustes(&source, &target).unwrap();
            assert!(
                rotation_angle(fit.rotation, pose.rotation) < 1e-10,
                "scale {scale}"
            );
        }
        let source = [DVec3::splat(f64::MAX), DVec3::splat(-f64::MAX)];
        let target = [DVec3::splat(-f64::MAX), DVec3::splat(f64::MAX)];
        match procrustes(&source, &target) {
            Ok(fit) => assert!(fit.rotation.is_finite() && fit.translation.is_finite()),
            Err(err) => assert!(matches!(err, RotationError::Overflow { .. })),
        }
    }

    #[test]
    fn invalid_input_is_rejected() {
        let three = [DVec3::X, DVec3::Y, DVec3::Z];
        assert_eq!(
            procrustes(&three, &three[..2]),
            Err(RotationError::SizeMismatch {
                expected: 3,
                got: 2
            })
        );
        assert_eq!(procrustes(&[], &[]), Err(RotationError::Empty));
        assert_eq!(
            procrustes_weighted(&three, &three, &[1.0, 1.0]),
            Err(RotationError::WeightCountMismatch {
                expected: 3,
                got: 2
            })
        );

        let mut bad = three;
        bad[1].y = f64::NAN;
        match procrustes(&three, &bad) {
            Err(RotationError::NonFinitePoint { set, index, .. }) => {
                assert_eq!((set, index), ("target", 1));
            }
            other => panic!("expected NonFinitePoint, got {other:?}"),
        }
        bad[1].y = f64::INFINITY;
        assert!(matches!(
            procrustes(&bad, &three),
            Err(RotationError::NonFinitePoint {
                set: "source",
                index: 1,
                ..
            })
        ));

        for weight in [-1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                procrustes_weighted(&three, &three, &[1.0, weight, 1.0]),
                Err(RotationError::InvalidWeight { index: 1, .. })
            ));
        }
        assert_eq!(
            procrustes_weighted(&three, &three, &[0.0; 3]),
            Err(RotationError::ZeroTotalWeight { count: 3 })
        );
        let message = procrustes(&three, &three[..1]).unwrap_err().to_string();
        assert!(
            message.contains("1 points") && message.contains('3'),
            "{message}"
        );
    }
}
