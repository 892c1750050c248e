//! [`wrist_opening_m`]: how much farther the hands are from an object at the end of a motion
//! than at its start, the measure of whether a throw ends away from the hands.
//!
//! Diversity, multimodality and acc. dist are blind to a generator whose hands ride along with a
//! thrown object: such hands move smoothly and differ from sample to sample. HandDiff v4 was one
//! (both wrists within a centimetre of their grip for the whole of every throw), and only the
//! wrists' distance from the object showed it. In the held-out captured throws the wrists are
//! 13 cm off the object's centre at the start, up to 26 cm while it is in the air, and the
//! nearer one ends 8 cm further off than it started, on average.
//!
//! # Definition
//!
//! Per frame, the nearer wrist's distance from the object's centre: the smaller of the lengths
//! of keypoints 0 (left wrist) and 21 (right wrist) of an object-relative 42-keypoint frame. The
//! opening is the mean of that distance over the last `window` frames minus its mean over the
//! first `window`, in metres: about 0 for hands that keep their grip, positive for hands the
//! object leaves, negative for hands that close in on it.

use ndarray::ArrayView3;

use super::bones::two_hand_frames;
use super::error::MetricsError;
use crate::data::TWO_HAND_KEYPOINTS;
use crate::hand::KEYPOINT_COUNT;

/// The opening of one motion, m (see the module documentation), from its keypoints relative to
/// the object's centre, `[frame, 42, xyz]` in metres (a clip's
/// [`keypoints`](crate::data::Clip::keypoints), or generated ones made object-relative).
///
/// # Errors
/// [`MetricsError::ShapeMismatch`] unless the shape is `[N, 42, 3]`, [`MetricsError::Empty`]
/// when `window` is 0 or the motion is shorter than `window` frames, [`MetricsError::NonFinite`]
/// for a NaN or infinite wrist coordinate.
pub fn wrist_opening_m(keypoints: ArrayView3<'_, f32>, window: usize) -> Result<f64, MetricsError> {
    let frames = two_hand_frames(keypoints)?;
    if window == 0 || frames < window {
        return Err(MetricsError::Empty {
            what: "the opening's window of frames",
        });
    }
    let wrist = |frame: usize, k: usize| -> Result<f64, MetricsError> {
        let coordinates = [0, 1, 2].map(|c| f64::from(keypoints[[frame, k, c]]));
        match coordinates.iter().position(|x| !x.is_finite()) {
            Some(c) => Err(MetricsError::NonFinite {
                what: "wrist keypoints",
                index: (frame * TWO_HAND_KEYPOINTS + k) * 3 + c,
            }),
            None => Ok(coordinates.iter().map(|x| x * x).sum::<f64>().sqrt()),
        }
    };
    let nearer = |frame| Ok::<_, MetricsError>(wrist(frame, 0)?.min(wrist(frame, KEYPOINT_COUNT)?));
    let mean = |range: std::ops::Range<usize>| -> Result<f64, MetricsError> {
        let sum = range.map(nearer).sum::<Result<f64, _>>()?;
        Ok(sum / window as f64)
    };
    Ok(mean(frames - window..frames)? - mean(0..window)?)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use ndarray::Array3;

    use super::*;

    /// 120 frames whose left wrist is `left(f)` and right wrist `right(f)` metres along +x from
    /// the object's centre; every other keypoint sits on the centre.
    fn motion(left: impl Fn(usize) -> f64, right: impl Fn(usize) -> f64) -> Array3<f32> {
        let mut keypoints = Array3::zeros((120, TWO_HAND_KEYPOINTS, 3));
        for f in 0..120 {
            keypoints[[f, 0, 0]] = left(f) as f32;
            keypoints[[f, KEYPOINT_COUNT, 0]] = right(f) as f32;
        }
        keypoints
    }

    #[test]
    fn hands_that_keep_their_grip_do_not_open() {
        let held = motion(|_| 0.13, |_| -0.14);
        assert!(wrist_opening_m(held.view(), 12).unwrap().abs() < 1e-7);
    }

    #[test]
    fn both_wrists_receding_open_by_the_distance_between_the_windows() {
        // From 13 to 26 cm in a straight line, as the captured throws' wrists go on average:
        // the windows' centres are 108 frames apart, so 0.13 · 108 / 119 m.
        let recede = |f: usize| 0.13 + 0.13 * f as f64 / 119.0;
        let thrown = motion(recede, |f| recede(f) + 0.02);
        let opening = wrist_opening_m(thrown.view(), 12).unwrap();
        assert!((opening - 0.13 * 108.0 / 119.0).abs() < 1e-6, "{opening}");
    }

    #[test]
    fn the_nearer_wrist_decides() {
        // One hand lets go while the other keeps holding: the object has not flown free.
        let handed = motion(|_| 0.13, |f| 0.13 + 0.002 * f as f64);
        assert!(wrist_opening_m(handed.view(), 12).unwrap().abs() < 1e-7);
    }

    #[test]
    fn what_it_cannot_measure_is_an_error() {
        let held = motion(|_| 0.13, |_| 0.13);
        assert!(matches!(
            wrist_opening_m(held.view(), 0),
            Err(MetricsError::Empty { .. })
        ));
        assert!(matches!(
            wrist_opening_m(held.view(), 121),
            Err(MetricsError::Empty { .. })
        ));
        let mut broken = held.clone();
        broken[[110, KEYPOINT_COUNT, 1]] = f32::NAN;
        assert_eq!(
            wrist_opening_m(broken.view(), 12),
            Err(MetricsError::NonFinite {
                what: "wrist keypoints",
                index: (110 * TWO_HAND_KEYPOINTS + KEYPOINT_COUNT) * 3 + 1
            })
        );
        let one_hand = Array3::<f32>::zeros((120, KEYPOINT_COUNT, 3));
        assert!(matches!(
            wrist_opening_m(one_hand.view(), 12),
            Err(MetricsError::ShapeMismatch { .. })
        ));
    }
}
