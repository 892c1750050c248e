//! Acceleration magnitudes of motions, pooled over frames and clips, and the distance between
//! two pools: the "acc. dist." of the paper's Tables 3–5.
//!
//! # Definition
//!
//! A track of positions `x_0 … x_{N−1}` (metres) sampled at `fps` has the second-difference
//! accelerations `a_i = (x_{i+1} − 2·x_i + x_{i−1}) · fps²` (m/s²) for `1 ≤ i ≤ N − 2`; a
//! track shorter than three frames has none. The metric pools the magnitudes `|a_i|` of every
//! frame of every track of every clip into one sample, separately for the object centre (the
//! trajectory rows: Tables 4 and 5) and for the 42 hand keypoints (Table 3), and compares a
//! generated pool with a ground-truth pool by [`wasserstein_1`], in m/s².
//!
//! Nothing is left out: flight frames of throws accelerate at g and belong to the
//! distribution as much as a catch does.

use glam::DVec3;
use ndarray::{ArrayView2, ArrayView3, Axis};

use super::error::{MetricsError, check_fps};
use super::wasserstein::wasserstein_1;
use crate::data::Clip;

/// Magnitudes of the second-difference accelerations of `positions[frame, point, xyz]`
/// (metres) at `fps`, in m/s², frame-major: the `P` points of frame 1, then of frame 2, …;
/// empty for fewer than three frames.
///
/// # Errors
/// [`MetricsError::InvalidFps`], [`MetricsError::ShapeMismatch`] unless the last axis has
/// length 3, [`MetricsError::NonFinite`] for a NaN or infinite coordinate.
///
/// # Example
/// ```
/// use macs_core::metrics::point_accelerations;
/// use ndarray::Array3;
/// // A point falling freely at 30 fps: x = −g t² / 2.
/// let fall = Array3::from_shape_fn((5, 1, 3), |(i, _, c)| {
///     let t = i as f32 / 30.0;
///     if c == 1 { -0.5 * 9.81 * t * t } else { 0.0 }
/// });
/// for a in point_accelerations(fall.view(), 30.0)? {
///     assert!((a - 9.81).abs() < 1e-3);
/// }
/// # Ok::<(), macs_core::metrics::MetricsError>(())
/// ```
pub fn point_accelerations(
    positions: ArrayView3<'_, f32>,
    fps: f64,
) -> Result<Vec<f64>, MetricsError> {
    check_fps(fps)?;
    let (frames, points, axes) = positions.dim();
    if axes != 3 {
        return Err(MetricsError::ShapeMismatch {
            what: "positions [frame, point, xyz]",
            expected: vec![frames, points, 3],
            got: positions.shape().to_vec(),
        });
    }
    if let Some(index) = positions.iter().position(|x| !x.is_finite()) {
        return Err(MetricsError::NonFinite {
            what: "positions",
            index,
        });
    }
    Ok(accelerations_of(frames, points, fps, |i, p| {
        let at = |c| f64::from(positions[[i, p, c]]);
        DVec3::new(at(0), at(1), at(2))
    }))
}

/// [`point_accelerations`] of one track, `centres[frame, xyz]` (e.g. the object centre).
///
/// # Errors
/// As [`point_accelerations`].
pub fn track_accelerations(
    centres: ArrayView2<'_, f32>,
    fps: f64,
) -> Result<Vec<f64>, MetricsError> {
    point_accelerations(centres.insert_axis(Axis(1)), fps)
}

/// The `|a_i|` of `points` tracks of `frames` frames read through `position(frame, point)`.
fn accelerations_of(
    frames: usize,
    points: usize,
    fps: f64,
    position: impl Fn(usize, usize) -> DVec3,
) -> Vec<f64> {
    let fps2 = fps * fps;
    let mut out = Vec::with_capacity(frames.saturating_sub(2) * points);
    for i in 1..frames.saturating_sub(1) {
        for p in 0..points {
            let second = position(i + 1, p) - 2.0 * position(i, p) + position(i - 1, p);
            out.push(second.length() * fps2);
        }
    }
    out
}

/// In which frame hand keypoints are differentiated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KeypointFrame {
    /// As stored in clips and produced by HandDiff: relative to the object centre of the same
    /// frame. The default, because it is the quantity HandDiff's velocity and acceleration
    /// losses act on (Table 3 ablates those losses).
    #[default]
    ObjectRelative,
    /// In the world: the stored keypoints plus the object centre.
    World,
}

/// Pooled acceleration magnitudes of many clips, object and hands apart.
///
/// # Example
/// ```
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// use macs_core::data::Clip;
/// use macs_core::metrics::{AccelerationPool, KeypointFrame};
///
/// let (mut generated, mut truth) = (AccelerationPool::new(), AccelerationPool::new());
/// generated.add_clip(&Clip::example(10, 8)?, KeypointFrame::ObjectRelative);
/// truth.add_clip(&Clip::example(10, 8)?, KeypointFrame::ObjectRelative);
/// assert_eq!(generated.object_distance(&truth)?, 0.0);
/// # Ok(()) }
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AccelerationPool {
    object_m_s2: Vec<f64>,
    hands_m_s2: Vec<f64>,
}

impl AccelerationPool {
    /// An empty pool.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a clip's object-centre accelerations and its 42 keypoints' accelerations,
    /// differentiated in `keypoints`' frame. A clip is valid by construction (finite, positive
    /// fps), so this cannot fail; a clip of fewer than three frames adds nothing.
    pub fn add_clip(&mut self, clip: &Clip, keypoints: KeypointFrame) {
        let (frames, points, fps) = (clip.frames(), clip.keypoints().dim().1, clip.fps());
        let centres = clip.object_translation();
        let centre = |i: usize| {
            DVec3::new(
                centres[[i, 0]].into(),
                centres[[i, 1]].into(),
                centres[[i, 2]].into(),
            )
        };
        self.object_m_s2
            .extend(accelerations_of(frames, 1, fps, |i, _| centre(i)));
        let stored = clip.keypoints();
        let offset = |i| match keypoints {
            KeypointFrame::ObjectRelative => DVec3::ZERO,
            KeypointFrame::World => centre(i),
        };
        self.hands_m_s2
            .extend(accelerations_of(frames, points, fps, |i, k| {
                let at = |c| f64::from(stored[[i, k, c]]);
                DVec3::new(at(0), at(1), at(2)) + offset(i)
            }));
    }

    /// Adds an object track `centres[frame, xyz]` (metres) at `fps`, e.g. a TrajDiff sample
    /// or a RatioNet retiming that is not a clip.
    ///
    /// # Errors
    /// As [`track_accelerations`]; the pool is unchanged on error.
    pub fn add_object_track(
        &mut self,
        centres: ArrayView2<'_, f32>,
        fps: f64,
    ) -> Result<(), MetricsError> {
        self.object_m_s2.extend(track_accelerations(centres, fps)?);
        Ok(())
    }

    /// Adds keypoint tracks `keypoints[frame, keypoint, xyz]` (metres) at `fps`, in whatever
    /// frame the caller chose (use the same for both pools of a comparison).
    ///
    /// # Errors
    /// As [`point_accelerations`]; the pool is unchanged on error.
    pub fn add_keypoint_tracks(
        &mut self,
        keypoints: ArrayView3<'_, f32>,
        fps: f64,
    ) -> Result<(), MetricsError> {
        self.hands_m_s2.extend(point_accelerations(keypoints, fps)?);
        Ok(())
    }

    /// Adds every value of `other`.
    pub fn merge(&mut self, other: &Self) {
        self.object_m_s2.extend_from_slice(&other.object_m_s2);
        self.hands_m_s2.extend_from_slice(&other.hands_m_s2);
    }

    /// The pooled object-centre acceleration magnitudes, m/s², in the order added.
    pub fn object_m_s2(&self) -> &[f64] {
        &self.object_m_s2
    }

    /// The pooled hand-keypoint acceleration magnitudes, m/s², in the order added.
    pub fn hands_m_s2(&self) -> &[f64] {
        &self.hands_m_s2
    }

    /// acc. dist. of the object centre: W1 between this pool's and `reference`'s object
    /// accelerations, m/s².
    ///
    /// # Errors
    /// [`MetricsError::Empty`] when either pool has no object accelerations.
    pub fn object_distance(&self, reference: &Self) -> Result<f64, MetricsError> {
        wasserstein_1(&self.object_m_s2, &reference.object_m_s2)
    }

    /// acc. dist. of the hand keypoints: W1 between this pool's and `reference`'s keypoint
    /// accelerations, m/s².
    ///
    /// # Errors
    /// [`MetricsError::Empty`] when either pool has no keypoint accelerations.
    pub fn hand_distance(&self, reference: &Self) -> Result<f64, MetricsError> {
        wasserstein_1(&self.hands_m_s2, &reference.hands_m_s2)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use ndarray::{Array2, Array3};

    use super::*;
    use crate::data::TWO_HAND_KEYPOINTS;

    /// A parabola `x(t) = x0 + v t + a t² / 2` has second differences of exactly `a·dt²`,
    /// whatever the frame rate: its accelerations are the constant `|a|`.
    #[test]
    fn accelerations_of_a_parabola_are_its_constant() {
        let a = DVec3::new(1.5, -9.81, 0.5);
        let v = DVec3::new(0.3, 2.0, -1.0);
        for fps in [30.0, 50.0] {
            let track = Array3::from_shape_fn((40, 2, 3), |(i, p, c)| {
                let t = i as f64 / fps;
                let x = DVec3::splat(p as f64 * 0.1) + v * t + 0.5 * a * t * t;
                x[c] as f32
            });
            let got = point_accelerations(track.view(), fps).unwrap();
            assert_eq!(got.len(), 38 * 2);
            for value in got {
                // Positions of up to 8 m in f32 are off by half an ulp (5e-7 m) each, so a
                // second difference is off by at most 2e-6 m · fps² ≈ 5e-3 m/s².
                assert!((value - a.length()).abs() < 1e-2, "{value}");
            }
        }
        // In f64 through the private path the constant is exact to rounding.
        let exact = accelerations_of(20, 1, 30.0, |i, _| {
            let t = i as f64 / 30.0;
            v * t + 0.5 * a * t * t
        });
        for value in exact {
            assert!((value - a.length()).abs() < 1e-9, "{value}");
        }
    }

    #[test]
    fn short_tracks_have_no_accelerations_and_bad_input_is_rejected() {
        let two = Array2::<f32>::zeros((2, 3));
        assert!(track_accelerations(two.view(), 30.0).unwrap().is_empty());
        let three = Array2::<f32>::zeros((3, 3));
        assert_eq!(track_accelerations(three.view(), 30.0).unwrap(), vec![0.0]);
        assert_eq!(
            track_accelerations(three.view(), 0.0),
            Err(MetricsError::InvalidFps { fps: 0.0 })
        );
        let flat = Array3::<f32>::zeros((3, 2, 2));
        assert!(matches!(
            point_accelerations(flat.view(), 30.0),
            Err(MetricsError::ShapeMismatch { .. })
        ));
        let mut nan = Array2::<f32>::zeros((3, 3));
        nan[[1, 2]] = f32::NAN;
        assert_eq!(
            track_accelerations(nan.view(), 30.0),
            Err(MetricsError::NonFinite {
                what: "positions",
                index: 5
            })
        );
    }

    #[test]
    fn a_clip_pools_its_object_and_its_keypoints() {
        let clip = Clip::example(12, 8).unwrap();
        let mut pool = AccelerationPool::new();
        pool.add_clip(&clip, KeypointFrame::ObjectRelative);
        assert_eq!(pool.object_m_s2().len(), 10);
        assert_eq!(pool.hands_m_s2().len(), 10 * TWO_HAND_KEYPOINTS);
        let mut tracks = AccelerationPool::new();
        tracks
            .add_object_track(clip.object_translation(), clip.fps())
            .unwrap();
        tracks
            .add_keypoint_tracks(clip.keypoints(), clip.fps())
            .unwrap();
        assert_eq!(tracks, pool);
        // World keypoints add the object's motion to the hands'.
        let mut world = AccelerationPool::new();
        world.add_clip(&clip, KeypointFrame::World);
        let world_keypoints = Array3::from_shape_fn(clip.keypoints().dim(), |(i, k, c)| {
            clip.keypoints()[[i, k, c]] + clip.object_translation()[[i, c]]
        });
        let expected = point_accelerations(world_keypoints.view(), clip.fps()).unwrap();
        for (got, expected) in world.hands_m_s2().iter().zip(expected) {
            assert!(
                (got - expected).abs() < 1e-3 * (1.0 + expected),
                "{got} vs {expected}"
            );
        }
        assert_eq!(pool.object_distance(&world).unwrap(), 0.0);
        assert!(pool.hand_distance(&AccelerationPool::new()).is_err());
        let mut merged = AccelerationPool::new();
        merged.merge(&pool);
        merged.merge(&pool);
        assert_eq!(merged.object_m_s2().len(), 20);
        assert_eq!(merged.hand_distance(&pool).unwrap(), 0.0);
    }
}
