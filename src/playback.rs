//! [`Playback`]: a clip reduced to what a game plays, from a [`Motion`] or from a file that
//! `macs generate` wrote, so clips can be baked offline and played without the networks.

use macs_core::glam::{DQuat, DVec3};
use macs_core::hand::{HandParams, HandPose};
use macs_core::rotation::RigidTransform;

use crate::export::MotionRecord;
use crate::{Motion, MotionSample, PipelineError};

/// The object's pose and both hands' parameters per frame, at a frame rate. Built only from a
/// [`Motion`] or a checked [`MotionRecord`], so it always has a frame, one pair of hands per
/// object pose and a positive frame rate: [`Playback::sample_at`] cannot fail.
#[derive(Debug, Clone, PartialEq)]
pub struct Playback {
    fps: f64,
    object_poses: Vec<RigidTransform>,
    hands: Vec<[HandParams; 2]>,
}

impl Playback {
    /// The playback of a synthesized motion.
    ///
    /// # Errors
    ///
    /// [`PipelineError::Export`] for a motion without frames, with a number of fitted hands
    /// other than of object poses, or with a frame rate that is not finite and positive, none
    /// of which come from [`Pipeline`](crate::Pipeline), only from editing its public fields.
    pub fn of(motion: &Motion) -> Result<Self, PipelineError> {
        motion.check_playable()?;
        Ok(Self {
            fps: motion.fps,
            object_poses: motion.object_poses.clone(),
            hands: motion.hands.iter().map(|frame| frame.params).collect(),
        })
    }

    /// The playback of a record read back from `.json` or `.npz`
    /// ([`MotionRecord::from_json_bytes`], [`MotionRecord::from_npz_bytes`]). Quaternions are
    /// normalised (the file stores them as f32) and joint angles clamped into their limits.
    ///
    /// # Errors
    ///
    /// [`PipelineError::Format`] for a record [`MotionRecord::check`] refuses (which includes
    /// a rotation far from unit length), or one without frames.
    pub fn from_record(record: &MotionRecord) -> Result<Self, PipelineError> {
        record.check()?;
        if record.frames == 0 {
            return Err(PipelineError::Format {
                reason: "the record has no frames".into(),
            });
        }
        let rotation = |xyzw: [f32; 4]| DQuat::from_array(xyzw.map(f64::from)).normalize();
        let point = |p: [f32; 3]| DVec3::from(p.map(f64::from));
        let object_poses = (0..record.frames)
            .map(|f| {
                RigidTransform::new(
                    rotation(record.object_rotation_xyzw[f]),
                    point(record.object_translation_m[f]),
                )
            })
            .collect();
        let hand = |hand: &crate::export::HandRecord, f: usize| {
            let mut angles = [0.0; macs_core::hand::DOF_COUNT];
            for (angle, stored) in angles.iter_mut().zip(&hand.joint_angles_rad[f]) {
                *angle = f64::from(*stored);
            }
            HandParams {
                translation: point(hand.wrist_translation_m[f]),
                rotation: rotation(hand.wrist_rotation_xyzw[f]),
                pose: HandPose::clamped(angles),
            }
        };
        let hands = (0..record.frames)
            .map(|f| [hand(&record.left, f), hand(&record.right, f)])
            .collect();
        Ok(Self {
            fps: record.fps,
            object_poses,
            hands,
        })
    }

    /// Frames per second.
    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// Number of frames (at least one).
    pub fn frame_count(&self) -> usize {
        self.object_poses.len()
    }

    /// Length of the clip in seconds: the time of the last frame.
    pub fn duration_s(&self) -> f64 {
        (self.frame_count() - 1) as f64 / self.fps
    }

    /// The state at `time_s`, exactly as [`Motion::sample_at`] gives it.
    pub fn sample_at(&self, time_s: f64) -> MotionSample {
        sample(&self.object_poses, |f| &self.hands[f], self.fps, time_s)
    }
}

/// The state at `time_s` of a clip of `object_poses` and `hands(frame)` at `fps`: see
/// [`Motion::sample_at`].
pub(crate) fn sample<'a>(
    object_poses: &[RigidTransform],
    hands: impl Fn(usize) -> &'a [HandParams; 2],
    fps: f64,
    time_s: f64,
) -> MotionSample {
    let last = object_poses.len().saturating_sub(1);
    // `max` before `min`, not `clamp`: `f64::max` drops a NaN, `clamp` passes it on.
    let position = (time_s * fps).max(0.0).min(last as f64);
    let before = (position.floor() as usize).min(last);
    let after = (before + 1).min(last);
    let w = position - before as f64;
    let (a, b) = (hands(before), hands(after));
    MotionSample {
        object_pose: lerp_pose(&object_poses[before], &object_poses[after], w),
        hands: [lerp_hand(&a[0], &b[0], w), lerp_hand(&a[1], &b[1], w)],
    }
}

fn lerp_pose(a: &RigidTransform, b: &RigidTransform, w: f64) -> RigidTransform {
    RigidTransform::new(
        a.rotation.slerp(b.rotation, w),
        a.translation.lerp(b.translation, w),
    )
}

fn lerp_hand(a: &HandParams, b: &HandParams, w: f64) -> HandParams {
    let angles = std::array::from_fn(|i| {
        let (x, y) = (a.pose.angles()[i], b.pose.angles()[i]);
        x + (y - x) * w
    });
    HandParams {
        translation: a.translation.lerp(b.translation, w),
        rotation: a.rotation.slerp(b.rotation, w),
        // Between two poses within the limits, so clamping changes nothing but rounding.
        pose: HandPose::clamped(angles),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::test_support::tiny_motion;

    #[test]
    fn a_motion_edited_into_an_unplayable_state_is_refused_with_what_is_wrong() {
        let refused = |edit: fn(&mut Motion), reason: &str| {
            let mut motion = tiny_motion(4, 2);
            edit(&mut motion);
            let error = Playback::of(&motion).unwrap_err().to_string();
            assert!(error.contains(reason), "{error}");
        };
        refused(|m| m.object_poses.clear(), "has no frames");
        refused(|m| m.hands.truncate(3), "3 hand frames for 4 object poses");
        refused(|m| m.fps = 0.0, "frame rate is 0 fps");
        refused(|m| m.fps = f64::NAN, "frame rate is NaN fps");
    }

    #[test]
    fn a_clip_read_back_from_its_files_plays_as_the_motion_does() {
        let motion = tiny_motion(5, 2);
        let record = MotionRecord::of(&motion);
        let from_json = MotionRecord::from_json_bytes(&record.to_json_bytes().unwrap()).unwrap();
        let from_npz = MotionRecord::from_npz_bytes(&record.to_npz_bytes().unwrap()).unwrap();
        let live = Playback::of(&motion).unwrap();
        assert_eq!(live.duration_s(), motion.duration_s());
        for read in [&from_json, &from_npz] {
            let baked = Playback::from_record(read).unwrap();
            assert_eq!((baked.frame_count(), baked.fps()), (5, 30.0));
            for t in [0.0, 0.021, 0.07, 1.0, f64::NAN] {
                let (a, b) = (motion.sample_at(t), baked.sample_at(t));
                assert_eq!(live.sample_at(t), a);
                // The files hold f32.
                assert!(
                    a.object_pose
                        .translation
                        .distance(b.object_pose.translation)
                        < 1e-6
                );
                assert!(a.object_pose.rotation.angle_between(b.object_pose.rotation) < 1e-3);
                for (x, y) in a.hands.iter().zip(&b.hands) {
                    assert!(x.translation.distance(y.translation) < 1e-6);
                    assert!(x.rotation.angle_between(y.rotation) < 1e-3);
                    for (p, q) in x.pose.angles().iter().zip(y.pose.angles()) {
                        assert!((p - q).abs() < 1e-6);
                    }
                }
            }
        }
        let mut broken = record;
        broken.right.wrist_rotation_xyzw[3] = [0.0; 4];
        let error = Playback::from_record(&broken).unwrap_err();
        assert!(
            error
                .to_string()
                .contains("right.wrist_rotation_xyzw in frame 3 has length 0"),
            "{error}"
        );
        broken.frames = 4;
        assert!(Playback::from_record(&broken).is_err());
    }
}
