//! The geometry of the normalised target trajectory (NTT, Sec. 3.3.2): a user's path resampled
//! uniformly in arc length ([`resample_path`]), the per-frame ratios of the path travelled that
//! RatioNet learns ([`ratio_targets`]), and the trajectory those ratios put on the path
//! ([`assemble_ntt`], Eq. 24).
//!
//! Plain `f64` host code: paths are a few hundred points, and the ratios are exact functions of
//! arc length that the tests check to 1e-9.
//!
//! # Length, not Eq. 22's sum of squares
//!
//! Eq. 22 defines d_user = Σ‖Φⁱ − Φⁱ⁺¹‖², a sum of *squared* steps. That is not a length: for a
//! path of length L resampled to n equal steps it is L²/(n − 1), so it depends on the resampling
//! density and shrinks as the path is sampled more finely. [`path_length`] is the true length
//! Σ‖Φⁱ − Φⁱ⁺¹‖, in metres, which is what "the total path length" of the text means and what a
//! network can relate to speed and mass.
//!
//! # Why `N_fix − 1` in Eq. 24
//!
//! Eq. 24 takes id = round(r_cuml · N_fix). With 0-based indices a cumulative ratio of 1 (the
//! end of the path) would then be index N_fix, one past the last point. [`assemble_ntt`] uses
//! id = round(r_cuml · (N_fix − 1)): 0 maps to the first point, 1 to the last, and one index is
//! exactly one resampling step of L / (N_fix − 1), so the NTT lies within half a step of the
//! point the ratios describe.

use super::NetError;

/// N_fix, the points a user path is resampled to (the paper's 720).
pub const N_FIX: usize = 720;

/// The length Σ‖pᵢ₊₁ − pᵢ‖ of the polyline through `points`, in the points' unit (metres):
/// the d_user of RatioNet (see the module docs for why not Eq. 22's squared steps).
///
/// 0 for fewer than two points; NaN if a coordinate is.
pub fn path_length(points: &[[f64; 3]]) -> f64 {
    points.windows(2).map(|w| distance(w[0], w[1])).sum()
}

/// `count` points on the polyline through `points`, equally spaced in arc length: the first
/// and last are the input's first and last exactly, the others L·j/(count − 1) along the path.
///
/// Repeated points (zero-length steps) are fine; the spacing is along the path, so where the
/// path turns a corner between two output points their straight distance is shorter.
///
/// # Errors
///
/// [`NetError::TooFewPathPoints`] for fewer than 2 input points or a `count` below 2,
/// [`NetError::NonFinite`] for a NaN or infinite coordinate, [`NetError::ZeroLengthPath`] when
/// all points coincide.
///
/// # Example
///
/// ```
/// use macs_core::nets::{N_FIX, path_length, resample_path};
///
/// let user = [[0.0, 1.0, 0.0], [0.3, 1.0, 0.0], [0.3, 1.4, 0.0]];
/// let path = resample_path(&user, N_FIX)?;
/// assert_eq!((path.len(), path[0], path[N_FIX - 1]), (N_FIX, user[0], user[2]));
/// assert!((path_length(&path) - 0.7).abs() < 1e-3); // the corner is cut by < one step
/// # Ok::<(), macs_core::nets::NetError>(())
/// ```
pub fn resample_path(points: &[[f64; 3]], count: usize) -> Result<Vec<[f64; 3]>, NetError> {
    let arc = arc_lengths(points)?;
    if count < 2 {
        return Err(NetError::TooFewPathPoints { got: count });
    }
    let (length, last) = (arc[arc.len() - 1], points.len() - 1);
    let mut segment = 0;
    let mut path: Vec<[f64; 3]> = (0..count)
        .map(|j| {
            let target = length * j as f64 / (count - 1) as f64;
            while segment + 1 < last && arc[segment + 1] < target {
                segment += 1;
            }
            let step = arc[segment + 1] - arc[segment];
            let t = if step > 0.0 {
                ((target - arc[segment]) / step).clamp(0.0, 1.0)
            } else {
                0.0
            };
            lerp(points[segment], points[segment + 1], t)
        })
        .collect();
    // Exact ends: interpolation at t = 1 can miss the last point by a rounding.
    path[0] = points[0];
    path[count - 1] = points[last];
    Ok(path)
}

/// RatioNet's targets r̂ for an object moving through `positions` (one per frame): r⁰ = 0 and
/// rᵗ = ‖pᵗ − pᵗ⁻¹‖ / L, the share of the whole path travelled during frame t. They sum to 1
/// and their running sum is the fraction of the path covered by frame t.
///
/// # Errors
///
/// As [`resample_path`]'s for the points: [`NetError::TooFewPathPoints`],
/// [`NetError::NonFinite`], [`NetError::ZeroLengthPath`].
pub fn ratio_targets(positions: &[[f64; 3]]) -> Result<Vec<f64>, NetError> {
    let arc = arc_lengths(positions)?;
    let length = arc[arc.len() - 1];
    let steps = arc.windows(2).map(|w| (w[1] - w[0]) / length);
    Ok(std::iter::once(0.0).chain(steps).collect())
}

/// The running sums of `ratios`, each clamped to [0, 1]: r_cuml of Eq. 24, the fraction of the
/// path reached by each frame. Monotone whenever the ratios are ≥ 0 (RatioNet's sigmoid makes
/// them so); the clamp keeps a net whose ratios sum past 1 at the end of the path.
pub fn cumulative_ratios(ratios: &[f64]) -> Vec<f64> {
    ratios
        .iter()
        .scan(0.0, |sum, r| {
            *sum += r;
            Some(sum.clamp(0.0, 1.0))
        })
        .collect()
}

/// Eq. 24: the NTT, one point of `path_fix` per ratio, Φᵗ = Φ_fix[round(r_cumlᵗ · (n − 1))] for
/// a path of n points (see the module docs for the − 1).
///
/// # Errors
///
/// [`NetError::TooFewPathPoints`] for a path of fewer than 2 points, [`NetError::NonFinite`]
/// for a NaN or infinite ratio.
///
/// # Example
///
/// ```
/// use macs_core::nets::{assemble_ntt, ratio_targets, resample_path};
///
/// // Half the path in the first step, then a pause, then the rest.
/// let frames = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
/// let ratios = ratio_targets(&frames)?;
/// assert_eq!(ratios, [0.0, 0.5, 0.0, 0.5]);
/// let ntt = assemble_ntt(&resample_path(&frames, 5)?, &ratios)?;
/// assert_eq!(ntt, frames);
/// # Ok::<(), macs_core::nets::NetError>(())
/// ```
pub fn assemble_ntt(path_fix: &[[f64; 3]], ratios: &[f64]) -> Result<Vec<[f64; 3]>, NetError> {
    if path_fix.len() < 2 {
        return Err(NetError::TooFewPathPoints {
            got: path_fix.len(),
        });
    }
    if let Some(&bad) = ratios.iter().find(|r| !r.is_finite()) {
        return Err(NetError::NonFinite {
            quantity: "ratio",
            value: bad,
        });
    }
    let last = path_fix.len() - 1;
    Ok(cumulative_ratios(ratios)
        .iter()
        .map(|c| path_fix[((c * last as f64).round() as usize).min(last)])
        .collect())
}

/// The arc length from the first point to each point, after checking the path: ≥ 2 points,
/// finite coordinates, positive length.
fn arc_lengths(points: &[[f64; 3]]) -> Result<Vec<f64>, NetError> {
    if points.len() < 2 {
        return Err(NetError::TooFewPathPoints { got: points.len() });
    }
    if let Some(&bad) = points.iter().flatten().find(|v| !v.is_finite()) {
        return Err(NetError::NonFinite {
            quantity: "path coordinate",
            value: bad,
        });
    }
    let mut arc = Vec::with_capacity(points.len());
    arc.push(0.0);
    for w in points.windows(2) {
        arc.push(arc[arc.len() - 1] + distance(w[0], w[1]));
    }
    if arc[arc.len() - 1] <= 0.0 {
        return Err(NetError::ZeroLengthPath);
    }
    Ok(arc)
}

/// ‖b − a‖.
fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|c| (b[c] - a[c]).powi(2)).sum::<f64>().sqrt()
}

/// a + (b − a) t.
fn lerp(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    std::array::from_fn(|c| a[c] + (b[c] - a[c]) * t)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    /// A helix swept with an ease-in-out speed and a pause: curved, unevenly timed, with
    /// repeated points.
    fn helix_frames(frames: usize) -> Vec<[f64; 3]> {
        (0..frames)
            .map(|f| {
                let s = (f as f64 / (frames - 1) as f64).min(0.999);
                let s = (s * s * (3.0 - 2.0 * s)).min(0.9); // holds still at the end
                let angle = 4.0 * s;
                [0.3 * angle.cos(), 0.9 + 0.2 * s, 0.3 * angle.sin()]
            })
            .collect()
    }

    /// Arc length along `polyline` to `point`, which must lie on it (found by its nearest
    /// segment at or after `from`).
    fn arc_to(polyline: &[[f64; 3]], point: [f64; 3], from: &mut usize) -> f64 {
        let mut best = (f64::INFINITY, 0.0);
        for k in *from..polyline.len() - 1 {
            let (a, b) = (polyline[k], polyline[k + 1]);
            let ab = distance(a, b);
            let t = if ab > 0.0 {
                ((0..3)
                    .map(|c| (point[c] - a[c]) * (b[c] - a[c]))
                    .sum::<f64>()
                    / ab.powi(2))
                .clamp(0.0, 1.0)
            } else {
                0.0
            };
            let off = distance(lerp(a, b, t), point);
            if off < best.0 - 1e-15 {
                best = (off, path_length(&polyline[..=k]) + t * ab);
                *from = k;
            }
        }
        assert!(best.0 < 1e-12, "point is {} off the path", best.0);
        best.1
    }

    #[test]
    fn resampling_keeps_the_ends_and_spaces_points_equally_along_the_path() {
        let user = helix_frames(57);
        let length = path_length(&user);
        for count in [2, 3, 100, N_FIX] {
            let path = resample_path(&user, count).unwrap();
            assert_eq!(path.len(), count);
            assert_eq!((path[0], path[count - 1]), (user[0], user[56]));
            let mut from = 0;
            for (j, &point) in path.iter().enumerate() {
                let expected = length * j as f64 / (count - 1) as f64;
                let along = arc_to(&user, point, &mut from);
                assert!((along - expected).abs() <= 1e-9 * length, "{j}: {along}");
            }
        }
        // On a straight line the straight spacing is the arc spacing.
        let line = [
            [0.0, 0.0, 0.0],
            [0.1, 0.2, 0.0],
            [0.1, 0.2, 0.0],
            [0.5, 1.0, 0.0],
        ];
        let path = resample_path(&line, 11).unwrap();
        let step = path_length(&line) / 10.0;
        for w in path.windows(2) {
            assert!((distance(w[0], w[1]) - step).abs() <= 1e-9 * step);
        }
    }

    #[test]
    fn constant_speed_on_a_line_gives_uniform_ratios() {
        let frames: Vec<[f64; 3]> = (0..120)
            .map(|f| [0.01 * f as f64, 1.0, -0.005 * f as f64])
            .collect();
        let ratios = ratio_targets(&frames).unwrap();
        assert_eq!((ratios.len(), ratios[0]), (120, 0.0));
        for &r in &ratios[1..] {
            assert!((r - 1.0 / 119.0).abs() < 1e-12);
        }
    }

    #[test]
    fn the_ntt_of_a_trajectorys_own_ratios_is_that_trajectory_within_half_a_step() {
        let frames = helix_frames(120);
        let ratios = ratio_targets(&frames).unwrap();
        assert!((ratios.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let cumulative = cumulative_ratios(&ratios);
        assert!(cumulative.windows(2).all(|w| w[0] <= w[1]));
        assert!((cumulative[119] - 1.0).abs() < 1e-12 && cumulative[0] == 0.0);
        // Each frame is at arc s on the resampled path's polyline, the nearest index is at most
        // half a step L / (2 (N_fix − 1)) of arc away, and a chord is no longer than its arc.
        let path = resample_path(&frames, N_FIX).unwrap();
        let ntt = assemble_ntt(&path, &ratios).unwrap();
        let bound = path_length(&frames) / (2.0 * (N_FIX - 1) as f64) + 1e-12;
        for (a, b) in ntt.iter().zip(&frames) {
            assert!(distance(*a, *b) <= bound, "{} > {bound}", distance(*a, *b));
        }
    }

    #[test]
    fn cumulative_ratios_are_clamped_to_the_path() {
        let cumulative = cumulative_ratios(&[0.0, 0.6, 0.6, -2.0, 0.1]);
        assert_eq!(cumulative[..3], [0.0, 0.6, 1.0]);
        assert_eq!(cumulative[3], 0.0); // the running sum, 0.2 − 2, is clamped
        let path = [[0.0; 3], [1.0, 0.0, 0.0]];
        let ntt = assemble_ntt(&path, &[0.2, 0.2, 5.0]).unwrap();
        assert_eq!(ntt, [path[0], path[0], path[1]]);
    }

    #[test]
    fn bad_paths_and_ratios_are_errors() {
        let one = [[0.0, 1.0, 2.0]];
        assert_eq!(
            resample_path(&one, 10),
            Err(NetError::TooFewPathPoints { got: 1 })
        );
        assert_eq!(
            ratio_targets(&[]),
            Err(NetError::TooFewPathPoints { got: 0 })
        );
        let line = [[0.0; 3], [1.0, 0.0, 0.0]];
        assert_eq!(
            resample_path(&line, 1),
            Err(NetError::TooFewPathPoints { got: 1 })
        );
        let still = [[0.5, 1.0, 0.0]; 4];
        assert_eq!(resample_path(&still, 10), Err(NetError::ZeroLengthPath));
        assert_eq!(ratio_targets(&still), Err(NetError::ZeroLengthPath));
        let nan = [[0.0; 3], [f64::NAN, 0.0, 0.0]];
        assert!(matches!(
            resample_path(&nan, 10),
            Err(NetError::NonFinite { .. })
        ));
        assert!(matches!(
            ratio_targets(&[[0.0; 3], [0.0, f64::INFINITY, 0.0]]),
            Err(NetError::NonFinite { .. })
        ));
        assert_eq!(
            assemble_ntt(&one, &[0.5]),
            Err(NetError::TooFewPathPoints { got: 1 })
        );
        assert!(matches!(
            assemble_ntt(&line, &[0.5, f64::NAN]),
            Err(NetError::NonFinite { .. })
        ));
    }
}
