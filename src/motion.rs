//! [`Motion`]: one synthesized clip, everything every stage produced, and sampling it at an
//! arbitrary time for a game loop.

use macs_core::glam::DVec3;
use macs_core::hand::{HandParams, HandRegion};
use macs_core::metrics::{
    FrameContact, MetricsError, ObjectMotion, RegionContacts, check_frame_counts, measure_frames,
};
use macs_core::nets::{FrameContacts, FrameKeypoints};
use macs_core::object::Object;
use macs_core::rotation::RigidTransform;
use macs_fit::capture::touching;
use macs_fit::{FittedFrame, FrameDiagnostics};

use crate::{PipelineError, Request};

/// One synthesized clip: the object's motion, both hands fitted to it, and the intermediate
/// results (keypoints, contact probabilities, fit diagnostics), with the request that made it.
#[derive(Debug, Clone)]
pub struct Motion {
    /// The request that produced this motion.
    pub request: Request,
    /// Frames per second.
    pub fps: f64,
    /// The object, as built for the request (its mesh is what the hands were fitted against).
    pub object: Object,
    /// The object's pose per frame, world frame (for objects other than the training sphere,
    /// synthesized without a drawn path, smoothed over time with the hands).
    pub object_poses: Vec<RigidTransform>,
    /// HandDiff's keypoints per frame (`[left, right]`, MediaPipe order, world metres): the
    /// targets of the fit.
    pub keypoints: Vec<FrameKeypoints>,
    /// ConNet's contact probability of every hand vertex per frame, `[left, right]`.
    pub contacts: Vec<FrameContacts>,
    /// The fitted hands per frame: parameters (temporally smoothed with the object's poses for
    /// objects other than the training sphere, as the paper does, unless the object follows a
    /// drawn path or came through [`Pipeline::complete`](crate::Pipeline::complete)), the
    /// vertices skinned from them, and diagnostics measured on those vertices.
    pub hands: Vec<FittedFrame>,
    /// What the caller should know about this result (e.g. a mass outside
    /// [`TRUSTED_MASS_KG`](crate::TRUSTED_MASS_KG)).
    pub warnings: Vec<String>,
    /// Wall-clock seconds each stage took (not part of the result proper: exports leave it out).
    pub timings: StageTimings,
}

/// Wall-clock seconds per stage of one synthesis.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct StageTimings {
    /// TrajDiff, or RatioNet and the NTT for a drawn path.
    pub trajectory_s: f64,
    /// HandDiff.
    pub hands_s: f64,
    /// ConNet.
    pub contacts_s: f64,
    /// The fit.
    pub fit_s: f64,
}

/// Where everything is at one instant of a [`Motion`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionSample {
    /// The object's pose.
    pub object_pose: RigidTransform,
    /// Both hands' parameters, `[left, right]`.
    pub hands: [HandParams; 2],
}

impl Motion {
    /// Number of frames.
    pub fn frame_count(&self) -> usize {
        self.object_poses.len()
    }

    /// Length of the clip in seconds: the time of the last frame.
    pub fn duration_s(&self) -> f64 {
        self.frame_count().saturating_sub(1) as f64 / self.fps
    }

    /// The fit diagnostics per frame, `[left, right]`.
    pub fn diagnostics(&self) -> impl Iterator<Item = &[FrameDiagnostics; 2]> {
        self.hands.iter().map(|frame| &frame.diagnostics)
    }

    /// The skinned vertices of both hands at `frame`, world metres.
    ///
    /// # Panics
    ///
    /// If `frame >= self.frame_count()`, like slice indexing.
    pub fn hand_vertices(&self, frame: usize) -> &[Vec<DVec3>; 2] {
        &self.hands[frame].vertices
    }

    /// Per frame, how deep the fitted hands reach into the object and how close they come to
    /// its surface (the evaluation's measure: a frame touches within 5 mm).
    ///
    /// # Errors
    ///
    /// [`MetricsError`] for an empty or non-finite motion.
    pub fn measured_contacts(&self) -> Result<Vec<FrameContact>, MetricsError> {
        let hands: Vec<&[Vec<DVec3>; 2]> = self.hands.iter().map(|f| &f.vertices).collect();
        let hands: Vec<[&[DVec3]; 2]> = hands
            .iter()
            .map(|[l, r]| [l.as_slice(), r.as_slice()])
            .collect();
        measure_frames(&self.object, &self.object_poses, &hands)
    }

    /// The object's peak speed and acceleration over the clip (0 for both with fewer than
    /// three frames, too few for central differences). A motion has no flight flags, so every
    /// frame counts, as the evaluation measures generated trajectories.
    ///
    /// # Errors
    ///
    /// [`MetricsError`] for a non-finite pose or a frame rate that is not positive.
    pub fn object_motion(&self) -> Result<ObjectMotion, MetricsError> {
        let centres: Vec<DVec3> = self.object_poses.iter().map(|p| p.translation).collect();
        ObjectMotion::of_track(&centres, &vec![false; centres.len()], self.fps)
    }

    /// The fitted hands' vertices that touch the object (within 5 mm, or inside), counted by
    /// hand region over all frames and both hands: the measure of the capture's contact labels,
    /// so generated and captured palm shares compare directly. `regions` gives each vertex's
    /// region (`HandRegion::of_vertices` of the hand template). A motion has no flight flags,
    /// so every frame counts as held.
    ///
    /// # Errors
    ///
    /// [`MetricsError::SizeMismatch`] when `regions` has not one entry per vertex of the
    /// fitted hands, or the hands not one frame per object pose (either would be zipped short
    /// and undercount without a word); [`MetricsError::Empty`] without frames;
    /// [`MetricsError::NonFinite`] for a pose or vertex that is not finite (it would count as
    /// touching nothing).
    pub fn region_contacts(&self, regions: &[HandRegion]) -> Result<RegionContacts, MetricsError> {
        check_frame_counts(self.object_poses.len(), self.hands.len())?;
        let mut counts = RegionContacts::default();
        for (index, (frame, pose)) in self.hands.iter().zip(&self.object_poses).enumerate() {
            let finite = pose.translation.is_finite()
                && pose.rotation.is_finite()
                && frame.vertices.iter().flatten().all(|v| v.is_finite());
            if !finite {
                return Err(MetricsError::NonFinite {
                    what: "frame data (object pose or hand vertices)",
                    index,
                });
            }
            for vertices in &frame.vertices {
                if vertices.len() != regions.len() {
                    return Err(MetricsError::SizeMismatch {
                        what: "hand regions (one per hand vertex)",
                        expected: vertices.len(),
                        got: regions.len(),
                    });
                }
                let touching = touching(&self.object, pose, vertices);
                for (region, _) in regions.iter().zip(touching).filter(|(_, t)| *t) {
                    match region {
                        HandRegion::Palm => counts.palm += 1,
                        HandRegion::Finger => counts.finger += 1,
                        HandRegion::Fingertip => counts.fingertip += 1,
                    }
                }
            }
        }
        Ok(counts)
    }

    /// Refuses a motion that cannot be played or exported: one without frames, with a number of
    /// hand frames other than of object poses, or with a frame rate that is not finite and
    /// positive. None comes from [`Pipeline`](crate::Pipeline); editing the public fields can
    /// make any of them.
    pub(crate) fn check_playable(&self) -> Result<(), PipelineError> {
        let fail = |reason: String| Err(PipelineError::Export { reason });
        let frames = self.frame_count();
        if frames == 0 {
            return fail("the motion has no frames".into());
        }
        if self.hands.len() != frames {
            return fail(format!(
                "{} hand frames for {frames} object poses",
                self.hands.len()
            ));
        }
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return fail(format!("the frame rate is {} fps", self.fps));
        }
        Ok(())
    }

    /// The state at `time_s` seconds (clamped into the clip), interpolated between the two
    /// nearest frames: positions and joint angles linearly, rotations by slerp. This is what a
    /// game calls every render frame, whatever its frame rate. A NaN time (a clock that went
    /// wrong) gives the first frame rather than NaN poses that would spread through a scene.
    /// So does every time when `fps` has been edited to zero, a negative value or NaN (every
    /// motion from [`Pipeline`](crate::Pipeline) has 30).
    ///
    /// # Panics
    ///
    /// If the motion has no frames, or fewer fitted hands than object poses: neither comes
    /// from [`Pipeline`](crate::Pipeline), only from editing the public fields.
    pub fn sample_at(&self, time_s: f64) -> MotionSample {
        crate::playback::sample(
            &self.object_poses,
            |f| &self.hands[f].params,
            self.fps,
            time_s,
        )
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use crate::test_support::tiny_motion;

    #[test]
    fn sampling_between_frames_interpolates_and_clamps_at_the_ends() {
        let motion = tiny_motion(5, 2);
        assert_eq!(motion.frame_count(), 5);
        assert!((motion.duration_s() - 4.0 / 30.0).abs() < 1e-12);
        let at = |frame: f64| motion.sample_at(frame / 30.0);
        // Frame 2.5: halfway between the two frames in every component.
        let half = at(2.5);
        let y = |f: usize| motion.object_poses[f].translation.y;
        assert!((half.object_pose.translation.y - (y(2) + y(3)) / 2.0).abs() < 1e-12);
        let angle = half.object_pose.rotation.to_axis_angle().1;
        assert!((angle - 0.25).abs() < 1e-9, "{angle}");
        let a = |f: usize, i: usize| motion.hands[f].params[1].pose.angles()[i];
        for i in 0..macs_core::hand::DOF_COUNT {
            let expected = (a(2, i) + a(3, i)) / 2.0;
            assert!((half.hands[1].pose.angles()[i] - expected).abs() < 1e-12);
        }
        // Exactly on a frame, and clamped outside the clip.
        let on_frame = at(1.0).hands[0].translation - motion.hands[1].params[0].translation;
        assert!(on_frame.length() < 1e-12);
        assert_eq!(at(-3.0).object_pose, motion.object_poses[0]);
        assert_eq!(at(99.0).hands, motion.hands[4].params);
        assert_eq!(at(f64::INFINITY).hands, motion.hands[4].params);
        assert_eq!(motion.sample_at(f64::NAN), at(0.0));
    }

    #[test]
    fn region_contacts_count_touching_vertices_by_region_and_refuse_a_foreign_list() {
        use macs_core::glam::DVec3;
        use macs_core::hand::HandRegion;
        let mut motion = tiny_motion(3, 0);
        // Per hand: one vertex at the centre (inside), one a metre off, one 2 cm from the centre
        // (inside the sphere of radius 10 cm).
        for (frame, pose) in motion.hands.iter_mut().zip(&motion.object_poses) {
            let c = pose.translation;
            let vertices = vec![c, c + DVec3::Z, c + DVec3::new(0.0, 0.02, 0.0)];
            frame.vertices = [vertices.clone(), vertices];
        }
        let regions = [HandRegion::Palm, HandRegion::Finger, HandRegion::Fingertip];
        let counts = motion.region_contacts(&regions).unwrap();
        // 3 frames × 2 hands.
        assert_eq!((counts.palm, counts.finger, counts.fingertip), (6, 0, 6));
        assert_eq!(counts.in_flight, 0);
        let err = motion.region_contacts(&regions[..2]).unwrap_err();
        assert!(err.to_string().contains("hand regions"), "{err}");
        let mut short = motion.clone();
        short.hands.pop();
        let err = short.region_contacts(&regions).unwrap_err();
        assert!(err.to_string().contains("one per object pose"), "{err}");
        motion.object_poses[1].translation.x = f64::NAN;
        let err = motion.region_contacts(&regions).unwrap_err();
        assert!(err.to_string().contains("index 1"), "{err}");
    }
}
