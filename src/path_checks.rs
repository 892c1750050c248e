//! Whether a drawn path can be followed by hands that stand in one place, as the capture's
//! subjects do: the checks every [`Request::trajectory`](crate::Request::trajectory) passes
//! before RatioNet times it.

use crate::PipelineError;
use crate::error::Readable;

/// Drawn paths that reach further than this (metres) from their centre get a warning: no
/// clip of the default capture strays further from its own mean position (measured over its
/// 5592 clips: at most 0.606 m, a 3.6 kg throw; the carried actions stay within 0.28 m), so
/// HandDiff places hands along such a path as an extrapolation.
pub const TRUSTED_PATH_REACH_M: f64 = 0.61;

/// Drawn paths that reach further than this (metres) from their centre are refused: ten times
/// [`TRUSTED_PATH_REACH_M`], far beyond an arm's length, where the hands would be placed metres
/// from the body they belong to (and where a path drawn in centimetres usually lands).
pub const ACCEPTED_PATH_REACH_M: f64 = 10.0 * TRUSTED_PATH_REACH_M;

/// The warning a followable path leaves (`None` when it stays within reach of the training
/// clips).
///
/// # Errors
///
/// [`PipelineError::InvalidTrajectory`] for fewer than two distinct points, a point that is
/// not finite, or a reach beyond [`ACCEPTED_PATH_REACH_M`].
pub(crate) fn check_drawn_path(path: &[[f64; 3]]) -> Result<Option<String>, PipelineError> {
    let invalid = |reason: String| Err(PipelineError::InvalidTrajectory { reason });
    if let Some(i) = path.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
        return invalid(format!("point {i} is not finite"));
    }
    let distinct = path.windows(2).any(|w| w[0] != w[1]);
    if path.len() < 2 || !distinct {
        return invalid(format!(
            "it needs at least two distinct points, got {} point(s)",
            path.len()
        ));
    }
    let reach_m = drawn_path_reach_m(path);
    // Finite points can still sum past f64's range; such a reach is NaN or ∞ and refused.
    if reach_m.is_nan() || reach_m > ACCEPTED_PATH_REACH_M {
        return invalid(format!(
            "it reaches {} m from its centre, and hands that stand in one place follow at most \
             {ACCEPTED_PATH_REACH_M} m (is the unit metres?)",
            Readable(reach_m)
        ));
    }
    Ok((reach_m > TRUSTED_PATH_REACH_M).then(|| {
        format!(
            "the drawn path reaches {reach_m:.2} m from its centre, further than any training \
             clip's object ({TRUSTED_PATH_REACH_M} m): the hands follow it as an extrapolation"
        )
    }))
}

/// The largest distance of a point from the mean of all points (metres): how far the hands
/// must reach around the spot the pipeline moves the path's centre to, and what
/// [`TRUSTED_PATH_REACH_M`] and [`ACCEPTED_PATH_REACH_M`] are compared with (a caller can check
/// a path before asking for it). Unlike the length, it does not grow with back-and-forth
/// strokes, which standing hands can repeat at will. 0 for an empty path, NaN for one with a
/// NaN or infinite coordinate (a reach of 0 there would read as a path well within range).
pub fn drawn_path_reach_m(path: &[[f64; 3]]) -> f64 {
    if path.iter().flatten().any(|c| !c.is_finite()) {
        return f64::NAN;
    }
    let n = path.len() as f64;
    let centre: [f64; 3] = std::array::from_fn(|c| path.iter().map(|p| p[c]).sum::<f64>() / n);
    // `hypot` rather than a root of squares, which overflows for coordinates past 1e154.
    path.iter()
        .map(|p| {
            (p[0] - centre[0])
                .hypot(p[1] - centre[1])
                .hypot(p[2] - centre[2])
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_reach_is_the_furthest_point_from_the_centre() {
        // Centre (0, 1, 0); the furthest point is 0.3 m from it.
        let path = [
            [-0.1, 1.0, 0.0],
            [0.1, 1.0, 0.0],
            [0.0, 1.3, 0.0],
            [0.0, 0.7, 0.0],
        ];
        assert!((drawn_path_reach_m(&path) - 0.3).abs() < 1e-12);
        // Repeating a stroke lengthens the path, not the reach.
        let repeated: Vec<[f64; 3]> = path.iter().cycle().take(40).copied().collect();
        assert!((drawn_path_reach_m(&repeated) - 0.3).abs() < 1e-12);
        // A caller checking a broken path first must not read it as a short one.
        assert!(drawn_path_reach_m(&[path[0], [f64::NAN, 1.0, 0.0], path[1]]).is_nan());
        assert!(
            drawn_path_reach_m(&[[f64::INFINITY, 0.0, 0.0], [f64::NEG_INFINITY, 0.0, 0.0]])
                .is_nan()
        );
    }

    #[test]
    fn paths_within_reach_pass_wider_ones_warn_and_absurd_ones_are_refused() {
        let line = |half_m: f64| [[-half_m, 1.1, -0.4], [half_m, 1.1, -0.4]];
        assert_eq!(check_drawn_path(&line(0.2)).unwrap(), None);
        let warning = check_drawn_path(&line(1.5)).unwrap().unwrap();
        assert!(warning.contains("reaches 1.50 m"), "{warning}");
        let refusal = |path: &[[f64; 3]]| check_drawn_path(path).unwrap_err().to_string();
        let far = refusal(&line(20.0));
        assert!(
            far.contains("reaches 20 m") && far.contains("metres"),
            "{far}"
        );
        // Finite coordinates whose squares overflow, and ones whose sum does.
        let huge = refusal(&[[1e300, 1.0, 1.0], [0.0, 1.0, 1.0]]);
        assert!(huge.contains("reaches 5e299 m"), "{huge}");
        let overflow = refusal(&[[1e308, 0.0, 0.0], [1.7e308, 0.0, 0.0]]);
        assert!(
            overflow.contains("reaches") && overflow.contains("metres"),
            "{overflow}"
        );
        let point = [0.0, 1.1, -0.4];
        let same = refusal(&[point; 3]);
        assert!(same.contains("two distinct points"), "{same}");
        let nan = refusal(&[point, [f64::NAN, 0.0, 0.0]]);
        assert!(nan.contains("point 1 is not finite"), "{nan}");
    }
}
