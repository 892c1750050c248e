//! The physical-plausibility metrics of the paper's Table 2 — m_col, m_dist and m_touch —
//! summed over any number of clips.
//!
//! # Definitions
//!
//! Every frame of every clip is first reduced to a [`FrameContact`]
//! (deepest penetration and smallest distance of any hand vertex, both hands together). Then:
//!
//! - **m_col** (%, higher is better): the share of all frames that are not *collision*
//!   frames, a collision frame being one with some vertex more than
//!   [`COLLISION_DEPTH_MM`](super::COLLISION_DEPTH_MM) (5 mm) inside the object.
//! - **m_dist** (mm, lower is better): the mean over all frames of the frame's *maximum*
//!   penetration depth, a frame without any penetrating vertex counting 0. Every penetration
//!   counts, also one shallower than 5 mm. The paper leaves open whether the per-frame value
//!   is the maximum or the mean over penetrating vertices; we take the maximum (it is what a
//!   viewer sees). The paper's own Table 2 cannot come from the maximum: its 2.16 % of
//!   collision frames (m_col 97.84 %), each deeper than 5 mm, alone would give m_dist ≥
//!   0.108 mm, not 0.041 mm; it presumably averaged over vertices. So our m_dist is larger
//!   than the paper's for the same motion and the two are not directly comparable.
//! - **m_touch** (%, lower is better): the share of frames that do not *touch*, a touching
//!   frame being one with some vertex within [`TOUCH_DISTANCE_MM`](super::TOUCH_DISTANCE_MM)
//!   (5 mm) of the surface or inside it, counted only over the clips the caller says count:
//!   in the paper every action except throws, in which the object legitimately flies
//!   ([`counts_for_touch`]). The paper words it per sample; we count frames, as the project's
//!   metric definitions ask, so a clip that loses contact for a tenth of its frames weighs a
//!   tenth of a clip.
//!
//! All frames weigh the same, whichever clip they come from.

use super::contact::FrameContact;
use super::error::MetricsError;
use crate::action::Action;

/// Whether clips of `action` count for m_touch: every action but [`Action::Throw`], whose
/// object is meant to leave the hands.
pub fn counts_for_touch(action: Action) -> bool {
    action != Action::Throw
}

/// Running sums of the Table 2 metrics over many clips (defined in the
/// [module docs](crate::metrics::plausibility)); [`PlausibilityTally::report`] turns them into
/// percentages and a mean.
///
/// Tallies of disjoint sets of clips [`merge`](PlausibilityTally::merge) into the tally of their
/// union, so clips can be measured in parallel.
///
/// # Example
/// ```
/// use macs_core::metrics::{FrameContact, PlausibilityTally};
///
/// let deep = FrameContact { max_penetration_mm: 8.0, min_distance_mm: 0.0 };
/// let floating = FrameContact { max_penetration_mm: 0.0, min_distance_mm: 20.0 };
/// let mut tally = PlausibilityTally::new();
/// tally.add_clip(&[deep, floating], true);
/// let report = tally.report()?;
/// assert_eq!(report.m_col_percent, 50.0);
/// assert_eq!(report.m_dist_mm, 4.0);
/// assert_eq!(report.m_touch_percent, Some(50.0));
/// # Ok::<(), macs_core::metrics::MetricsError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlausibilityTally {
    frames: usize,
    collision_frames: usize,
    penetration_sum_mm: f64,
    touch_frames: usize,
    non_touching_frames: usize,
}

/// The Table 2 metrics of a set of clips (see the [module docs](crate::metrics::plausibility)
/// for their definitions).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plausibility {
    /// Percentage of frames without a penetration deeper than 5 mm (higher is better).
    pub m_col_percent: f64,
    /// Mean over frames of the deepest penetration, 0 for frames without one, mm (lower is
    /// better).
    pub m_dist_mm: f64,
    /// Percentage of the counted frames in which no hand vertex is within 5 mm of the object
    /// (lower is better); `None` when no clip counted (all throws).
    pub m_touch_percent: Option<f64>,
    /// Frames behind m_col and m_dist.
    pub frames: usize,
    /// Frames behind m_touch.
    pub touch_frames: usize,
}

impl PlausibilityTally {
    /// An empty tally.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one frame; `counts_for_touch` says whether its clip enters m_touch (see
    /// [`counts_for_touch`]).
    pub fn add_frame(&mut self, frame: FrameContact, counts_for_touch: bool) {
        self.frames += 1;
        self.collision_frames += usize::from(frame.is_collision());
        self.penetration_sum_mm += frame.max_penetration_mm;
        if counts_for_touch {
            self.touch_frames += 1;
            self.non_touching_frames += usize::from(!frame.touches());
        }
    }

    /// Adds every frame of one clip.
    pub fn add_clip(&mut self, frames: &[FrameContact], counts_for_touch: bool) {
        for &frame in frames {
            self.add_frame(frame, counts_for_touch);
        }
    }

    /// Adds another tally's frames, as if they had been added to this one.
    pub fn merge(&mut self, other: &Self) {
        self.frames += other.frames;
        self.collision_frames += other.collision_frames;
        self.penetration_sum_mm += other.penetration_sum_mm;
        self.touch_frames += other.touch_frames;
        self.non_touching_frames += other.non_touching_frames;
    }

    /// Frames added so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The metrics over every frame added.
    ///
    /// # Errors
    /// [`MetricsError::Empty`] when no frame was added: a percentage of nothing is not 100 %.
    pub fn report(&self) -> Result<Plausibility, MetricsError> {
        if self.frames == 0 {
            return Err(MetricsError::Empty {
                what: "plausibility tally",
            });
        }
        let percent = |part: usize, whole: usize| 100.0 * part as f64 / whole as f64;
        Ok(Plausibility {
            m_col_percent: percent(self.frames - self.collision_frames, self.frames),
            m_dist_mm: self.penetration_sum_mm / self.frames as f64,
            m_touch_percent: (self.touch_frames > 0)
                .then(|| percent(self.non_touching_frames, self.touch_frames)),
            frames: self.frames,
            touch_frames: self.touch_frames,
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use glam::DQuat;

    use super::*;
    use crate::metrics::contact::tests::{ball, build_hand, build_sphere_centre};
    use crate::metrics::measure_frame;
    use crate::rotation::RigidTransform;

    /// Frames of a real hand around a real ball: sunk 8 mm, floating 2 cm away, resting on it.
    fn build_frames() -> [FrameContact; 3] {
        let hand = build_hand();
        let object = ball();
        [0.008, -0.02, 0.0].map(|depth_m| {
            let pose = RigidTransform::new(DQuat::IDENTITY, build_sphere_centre(&hand, depth_m));
            measure_frame(&object, &pose, &[&hand]).unwrap()
        })
    }

    #[test]
    fn sunk_floating_and_resting_hands_give_the_expected_metrics() {
        let [sunk, floating, resting] = build_frames();
        let mut tally = PlausibilityTally::new();
        tally.add_clip(&[sunk, floating, resting], true);
        let report = tally.report().unwrap();
        assert_eq!(report.frames, 3);
        assert!((report.m_col_percent - 200.0 / 3.0).abs() < 1e-9);
        // Only the sunk frame penetrates (the resting one by at most the facets' sag).
        assert!(
            (report.m_dist_mm - 8.0 / 3.0).abs() < 0.1 / 3.0,
            "{report:?}"
        );
        // The floating frame is the one frame of three that does not touch.
        assert!((report.m_touch_percent.unwrap() - 100.0 / 3.0).abs() < 1e-9);
    }

    #[test]
    fn throws_enter_m_col_and_m_dist_but_not_m_touch() {
        let [sunk, floating, _] = build_frames();
        let mut tally = PlausibilityTally::new();
        tally.add_clip(&[floating, floating], counts_for_touch(Action::Throw));
        let only_throws = tally.report().unwrap();
        assert_eq!(only_throws.m_touch_percent, None);
        assert_eq!(only_throws.m_col_percent, 100.0);
        assert_eq!(only_throws.m_dist_mm, 0.0);
        let mut lifts = PlausibilityTally::new();
        lifts.add_clip(&[sunk], counts_for_touch(Action::Lift));
        tally.merge(&lifts);
        let report = tally.report().unwrap();
        assert_eq!((report.frames, report.touch_frames), (3, 1));
        assert_eq!(report.m_touch_percent, Some(0.0));
        assert!((report.m_col_percent - 200.0 / 3.0).abs() < 1e-9);
        assert!(
            Action::ALL
                .iter()
                .filter(|a| !counts_for_touch(**a))
                .count()
                == 1
        );
    }

    #[test]
    fn shallow_penetration_counts_for_m_dist_not_m_col() {
        let shallow = FrameContact {
            max_penetration_mm: 3.0,
            min_distance_mm: 0.0,
        };
        let mut tally = PlausibilityTally::new();
        tally.add_clip(&[shallow, shallow], true);
        let report = tally.report().unwrap();
        assert_eq!(report.m_col_percent, 100.0);
        assert_eq!(report.m_dist_mm, 3.0);
    }

    #[test]
    fn an_empty_tally_has_no_report() {
        assert_eq!(
            PlausibilityTally::new().report(),
            Err(MetricsError::Empty {
                what: "plausibility tally"
            })
        );
    }
}
