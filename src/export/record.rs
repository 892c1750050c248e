//! [`MotionRecord`]: a motion as plain arrays, the one layout behind the JSON and NPZ files.

use macs_core::action::Action;
use macs_core::hand::{DOF_COUNT, KEYPOINT_COUNT};
use serde::{Deserialize, Serialize};

use super::rotation_track::sign_continuous;
use crate::{Motion, PipelineError};

/// The value of the `format` field: what kind of file this is.
pub const FORMAT_NAME: &str = "macs-motion";

/// The layout version; readers refuse others.
pub const FORMAT_VERSION: u32 = 1;

/// One synthesized clip as arrays (per frame, outermost), in the units the names say.
///
/// Rotations are unit quaternions in `[x, y, z, w]` order (glTF's); positions are world
/// metres, Y up. The keypoints are HandDiff's (the fit's targets); the wrist pose and joint
/// angles are the fitted hand model's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MotionRecord {
    /// Always [`FORMAT_NAME`].
    pub format: String,
    /// Always [`FORMAT_VERSION`].
    pub version: u32,
    /// Frames per second.
    pub fps: f64,
    /// Number of frames N.
    pub frames: usize,
    /// Object mass.
    pub mass_kg: f64,
    /// The action.
    pub action: Action,
    /// The request's seed.
    pub seed: u64,
    /// The object's name (`sphere`, `cuboid`, … or the mesh file's stem).
    pub object: String,
    /// Warnings of the synthesis (e.g. an extrapolated mass).
    pub warnings: Vec<String>,
    /// `[N][3]`: object centre.
    pub object_translation_m: Vec<[f32; 3]>,
    /// `[N][4]`: object rotation.
    pub object_rotation_xyzw: Vec<[f32; 4]>,
    /// The left hand.
    pub left: HandRecord,
    /// The right hand.
    pub right: HandRecord,
}

/// One hand's arrays.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandRecord {
    /// `[N][21][3]`: the 21 keypoints in MediaPipe order.
    pub keypoints_m: Vec<[[f32; 3]; KEYPOINT_COUNT]>,
    /// `[N][V]`: contact probability of each mesh vertex.
    pub contact_probabilities: Vec<Vec<f32>>,
    /// `[N][3]`: fitted wrist position.
    pub wrist_translation_m: Vec<[f32; 3]>,
    /// `[N][4]`: fitted hand orientation.
    pub wrist_rotation_xyzw: Vec<[f32; 4]>,
    /// `[N][23]`: fitted joint angles in the order of `macs_core::hand::DOFS`.
    pub joint_angles_rad: Vec<Vec<f32>>,
    /// `[N]`: mean distance of the fitted keypoints to the targets.
    pub keypoint_error_mm: Vec<f32>,
    /// `[N]`: deepest penetration of the hand into the object.
    pub max_penetration_mm: Vec<f32>,
}

impl MotionRecord {
    /// The record of `motion`.
    pub fn of(motion: &Motion) -> Self {
        let hand = |side: usize| HandRecord {
            keypoints_m: motion
                .keypoints
                .iter()
                .map(|frame| frame[side].map(|p| p.as_vec3().to_array()))
                .collect(),
            contact_probabilities: motion.contacts.iter().map(|f| f[side].clone()).collect(),
            wrist_translation_m: motion
                .hands
                .iter()
                .map(|f| f.params[side].translation.as_vec3().to_array())
                .collect(),
            wrist_rotation_xyzw: xyzw(sign_continuous(
                motion.hands.iter().map(|f| f.params[side].rotation),
            )),
            joint_angles_rad: motion
                .hands
                .iter()
                .map(|f| f.params[side].pose.angles().map(|a| a as f32).to_vec())
                .collect(),
            keypoint_error_mm: motion
                .hands
                .iter()
                .map(|f| f.diagnostics[side].keypoint_error_mm as f32)
                .collect(),
            max_penetration_mm: motion
                .hands
                .iter()
                .map(|f| f.diagnostics[side].max_penetration_mm as f32)
                .collect(),
        };
        Self {
            format: FORMAT_NAME.into(),
            version: FORMAT_VERSION,
            fps: motion.fps,
            frames: motion.frame_count(),
            mass_kg: motion.request.mass_kg,
            action: motion.request.action,
            seed: motion.request.seed,
            object: motion.object.name().into(),
            warnings: motion.warnings.clone(),
            object_translation_m: motion
                .object_poses
                .iter()
                .map(|p| p.translation.as_vec3().to_array())
                .collect(),
            object_rotation_xyzw: xyzw(sign_continuous(
                motion.object_poses.iter().map(|p| p.rotation),
            )),
            left: hand(0),
            right: hand(1),
        }
    }

    /// Both hands, `[left, right]`.
    pub fn hands(&self) -> [&HandRecord; 2] {
        [&self.left, &self.right]
    }

    /// Whether this is a record of this version: its format name and version, a positive
    /// `fps` and `mass_kg`, `frames` rows in every per-frame array, one vertex count, 23 angles
    /// a frame, only finite numbers, rotations of unit length (within
    /// [`QUATERNION_LENGTH_TOLERANCE`]), and warnings of one non-empty line each. The writers
    /// check it as the readers do, so that a record edited or trimmed by hand fails with the
    /// array's name before any file is written, rather than as a panic or as a JSON file whose
    /// NaN became `null`.
    ///
    /// # Errors
    ///
    /// [`PipelineError::Format`] naming the first value that does not fit.
    pub fn check(&self) -> Result<(), PipelineError> {
        if self.format != FORMAT_NAME || self.version != FORMAT_VERSION {
            return Err(format_error(format!(
                "expected {FORMAT_NAME} version {FORMAT_VERSION}, got {} version {}",
                self.format, self.version
            )));
        }
        for (name, value) in [("fps", self.fps), ("mass_kg", self.mass_kg)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(format_error(format!("{name} is {value}, not positive")));
            }
        }
        // The NPZ stores the warnings one per line: a line break inside one, or an empty one,
        // would come back as other warnings.
        if let Some(index) = self
            .warnings
            .iter()
            .position(|w| w.is_empty() || w.contains(['\n', '\r']))
        {
            return Err(format_error(format!(
                "warning {index} is empty or spans lines; each warning is one line of text"
            )));
        }
        let columns = Columns {
            frames: self.frames,
        };
        columns.check(
            "object_translation_m",
            &self.object_translation_m,
            None,
            |r| *r,
        )?;
        columns.check(
            "object_rotation_xyzw",
            &self.object_rotation_xyzw,
            None,
            |r| *r,
        )?;
        check_unit_length("object_rotation_xyzw", &self.object_rotation_xyzw)?;
        let vertices = self.left.contact_probabilities.first().map(Vec::len);
        for (side, hand) in ["left", "right"].into_iter().zip(self.hands()) {
            let name = |array: &str| format!("{side}.{array}");
            columns.check(&name("keypoints_m"), &hand.keypoints_m, None, |r| {
                r.as_flattened().iter().copied()
            })?;
            columns.check(
                &name("contact_probabilities"),
                &hand.contact_probabilities,
                vertices,
                |r| r.iter().copied(),
            )?;
            columns.check(
                &name("wrist_translation_m"),
                &hand.wrist_translation_m,
                None,
                |r| *r,
            )?;
            columns.check(
                &name("wrist_rotation_xyzw"),
                &hand.wrist_rotation_xyzw,
                None,
                |r| *r,
            )?;
            check_unit_length(&name("wrist_rotation_xyzw"), &hand.wrist_rotation_xyzw)?;
            columns.check(
                &name("joint_angles_rad"),
                &hand.joint_angles_rad,
                Some(DOF_COUNT),
                |r| r.iter().copied(),
            )?;
            columns.check(
                &name("keypoint_error_mm"),
                &hand.keypoint_error_mm,
                None,
                |r| [*r],
            )?;
            columns.check(
                &name("max_penetration_mm"),
                &hand.max_penetration_mm,
                None,
                |r| [*r],
            )?;
        }
        Ok(())
    }
}

/// How far a stored rotation's length may be from 1. The writers leave f32 rounding (about
/// 1e-7); the slack admits quaternions typed by hand to four decimals, and refuses a zero, a
/// scaled or a half-edited one, which every consumer would read as some other rotation or none.
pub const QUATERNION_LENGTH_TOLERANCE: f64 = 1e-3;

/// Every row of `rows` is a unit quaternion, to [`QUATERNION_LENGTH_TOLERANCE`].
fn check_unit_length(name: &str, rows: &[[f32; 4]]) -> Result<(), PipelineError> {
    for (frame, xyzw) in rows.iter().enumerate() {
        let length = xyzw
            .iter()
            .map(|&v| f64::from(v).powi(2))
            .sum::<f64>()
            .sqrt();
        if (length - 1.0).abs() > QUATERNION_LENGTH_TOLERANCE {
            return Err(format_error(format!(
                "{name} in frame {frame} has length {length:.4}; a rotation is a unit quaternion"
            )));
        }
    }
    Ok(())
}

/// Rotations as stored: f32 `[x, y, z, w]`.
fn xyzw(rotations: Vec<macs_core::glam::DQuat>) -> Vec<[f32; 4]> {
    rotations
        .into_iter()
        .map(|q| q.as_quat().to_array())
        .collect()
}

pub(super) fn format_error(error: impl std::fmt::Display) -> PipelineError {
    PipelineError::Format {
        reason: error.to_string(),
    }
}

/// The checks every per-frame array of a record shares.
struct Columns {
    frames: usize,
}

impl Columns {
    /// `rows` has one row a frame, each of `width` values when given, all finite.
    fn check<'a, R, I: IntoIterator<Item = f32>>(
        &self,
        name: &str,
        rows: &'a [R],
        width: Option<usize>,
        values: impl Fn(&'a R) -> I,
    ) -> Result<(), PipelineError> {
        if rows.len() != self.frames {
            return Err(format_error(format!(
                "{name} has {} frames, not {}",
                rows.len(),
                self.frames
            )));
        }
        for (frame, row) in rows.iter().enumerate() {
            let mut count = 0;
            for value in values(row) {
                if !value.is_finite() {
                    return Err(format_error(format!(
                        "{name} holds {value} in frame {frame}"
                    )));
                }
                count += 1;
            }
            if let Some(width) = width
                && width != count
            {
                return Err(format_error(format!(
                    "{name} has {count} values in frame {frame}, not {width}"
                )));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::PipelineError;
    use crate::test_support::tiny_motion;

    #[test]
    fn a_record_holds_every_frame_in_the_documented_units() {
        let motion = tiny_motion(4, 6);
        let record = MotionRecord::of(&motion);
        assert_eq!((record.frames, record.fps, record.seed), (4, 30.0, 7));
        assert_eq!(
            (record.format.as_str(), record.version),
            (FORMAT_NAME, FORMAT_VERSION)
        );
        assert_eq!(record.object, "sphere");
        let [x, y, z, w] = record.object_rotation_xyzw[3];
        let turn = (0.3f64 / 2.0).sin() as f32;
        assert!((y - turn).abs() < 1e-6 && x == 0.0 && z == 0.0 && w > 0.9);
        assert!((record.object_translation_m[2][1] - 1.02).abs() < 1e-6);
        assert_eq!(record.right.contact_probabilities[1].len(), 6);
        assert_eq!(
            record.left.joint_angles_rad[0].len(),
            macs_core::hand::DOF_COUNT
        );
        assert_eq!(record.right.keypoint_error_mm, vec![2.0, 3.0, 4.0, 5.0]);
        let wrist = record.left.wrist_translation_m[2];
        assert!((wrist[0] + 0.15).abs() < 1e-6 && (wrist[2] - (-0.3 + 0.04)).abs() < 1e-6);
    }

    #[test]
    fn stored_quaternions_keep_their_sign_from_frame_to_frame() {
        // q and −q are one rotation; the fit and the trajectory may give either. The record
        // picks each frame's sign nearest the last, so that a reader interpolating the arrays
        // does not see a turn the long way round.
        let mut motion = tiny_motion(4, 6);
        motion.object_poses[2].rotation = -motion.object_poses[2].rotation;
        motion.hands[1].params[0].rotation = -motion.hands[1].params[0].rotation;
        let record = MotionRecord::of(&motion);
        let dot = |a: &[f32; 4], b: &[f32; 4]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f32>();
        for rows in [
            &record.object_rotation_xyzw,
            &record.left.wrist_rotation_xyzw,
        ] {
            for pair in rows.windows(2) {
                assert!(dot(&pair[0], &pair[1]) > 0.0, "{pair:?}");
            }
        }
        let stored =
            macs_core::glam::DQuat::from_array(record.object_rotation_xyzw[2].map(f64::from));
        assert!(stored.angle_between(motion.object_poses[2].rotation) < 1e-6);
    }

    #[test]
    fn json_and_npz_round_trip_and_refuse_other_formats() {
        let record = MotionRecord::of(&tiny_motion(3, 5));
        let json = record.to_json_bytes().unwrap();
        assert_eq!(MotionRecord::from_json_bytes(&json).unwrap(), record);
        let npz = record.to_npz_bytes().unwrap();
        assert_eq!(npz, record.to_npz_bytes().unwrap(), "deterministic bytes");
        assert_eq!(MotionRecord::from_npz_bytes(&npz).unwrap(), record);

        let other = MotionRecord {
            version: FORMAT_VERSION + 1,
            ..record.clone()
        };
        assert!(
            other.to_json_bytes().is_err(),
            "no writer writes another version"
        );
        let bytes = serde_json::to_vec(&other).unwrap();
        let error = MotionRecord::from_json_bytes(&bytes).unwrap_err();
        assert!(matches!(error, PipelineError::Format { .. }), "{error}");
        assert!(MotionRecord::from_json_bytes(b"{}").is_err());
        assert!(MotionRecord::from_npz_bytes(b"not a zip").is_err());
    }

    #[test]
    fn an_npz_member_declaring_more_than_the_file_holds_is_refused_before_it_is_read() {
        // The NPY reader allocates a member's declared size before reading it: without the
        // check, this 2³⁸-row header aborts the process asking for 3.3 TB (no panic to catch).
        let mut bytes = MotionRecord::of(&tiny_motion(3, 5)).to_npz_bytes().unwrap();
        let at = bytes.windows(7).position(|w| w == b"(3, 3)}").unwrap();
        // The longer shape takes 18 of the spaces that pad the header to its length.
        let huge = b"(274877906944, 3)}";
        assert!(bytes[at + 7..at + huge.len()].iter().all(|&b| b == b' '));
        bytes[at..at + huge.len()].copy_from_slice(huge);
        let error = MotionRecord::from_npz_bytes(&bytes).unwrap_err();
        assert!(matches!(error, PipelineError::Format { .. }), "{error}");
        assert!(error.to_string().contains("274877906944"), "{error}");
    }

    #[test]
    fn records_that_do_not_fit_are_refused_by_the_writers_and_the_readers() {
        let record = MotionRecord::of(&tiny_motion(3, 5));
        let refused = |edit: &dyn Fn(&mut MotionRecord), says: &str| {
            let mut bad = record.clone();
            edit(&mut bad);
            for error in [bad.to_json_bytes(), bad.to_npz_bytes()].map(Result::unwrap_err) {
                assert!(matches!(error, PipelineError::Format { .. }), "{error}");
                assert!(error.to_string().contains(says), "{error}");
            }
            bad
        };
        // A hand trimmed by one frame: indexing it by frame used to panic in the NPZ writer,
        // and the JSON reader took it in.
        let trimmed = refused(
            &|r| {
                r.right.keypoint_error_mm.pop();
            },
            "right.keypoint_error_mm has 2 frames, not 3",
        );
        let written_elsewhere = serde_json::to_vec(&trimmed).unwrap();
        let error = MotionRecord::from_json_bytes(&written_elsewhere).unwrap_err();
        assert!(error.to_string().contains("2 frames, not 3"), "{error}");
        // serde_json would have written the NaN as null.
        refused(
            &|r| r.left.keypoints_m[1][4][2] = f32::NAN,
            "left.keypoints_m holds NaN in frame 1",
        );
        refused(
            &|r| {
                r.right.joint_angles_rad[2].pop();
            },
            "right.joint_angles_rad has 22 values in frame 2, not 23",
        );
        refused(
            &|r| r.right.contact_probabilities[1].push(0.5),
            "right.contact_probabilities has 6 values in frame 1, not 5",
        );
        refused(&|r| r.fps = 0.0, "fps is 0, not positive");
        // A rotation scaled, or zeroed, is some other rotation or none for every consumer.
        refused(
            &|r| r.object_rotation_xyzw[2] = r.object_rotation_xyzw[2].map(|v| 2.0 * v),
            "object_rotation_xyzw in frame 2 has length 2.0000",
        );
        refused(
            &|r| r.left.wrist_rotation_xyzw[1] = [0.0; 4],
            "left.wrist_rotation_xyzw in frame 1 has length 0.0000",
        );
        refused(
            &|r| r.warnings = vec!["two\nlines".into()],
            "warning 0 is empty or spans lines",
        );
        refused(
            &|r| r.warnings = vec!["fine".into(), String::new()],
            "warning 1 is empty",
        );
        // Four decimals typed by hand (a length of 1.00008) are a rotation still.
        let mut typed = record.clone();
        typed.right.wrist_rotation_xyzw[0] = [0.0, 0.6, 0.0, 0.8001];
        assert!(typed.to_json_bytes().is_ok());
    }

    #[test]
    fn writes_are_atomic_and_do_not_replace_files_unless_asked() {
        let dir = tempfile::tempdir().unwrap();
        let record = MotionRecord::of(&tiny_motion(2, 3));
        let path = dir.path().join("clip.npz");
        record.write_npz(&path, false).unwrap();
        assert!(record.write_npz(&path, false).is_err());
        record.write_npz(&path, true).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(MotionRecord::from_npz_bytes(&bytes).unwrap(), record);
        let missing = dir.path().join("no/such/dir/clip.json");
        assert!(record.write_json(&missing, false).is_err());
        assert!(!missing.exists());
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "no temporary files left behind");
    }
}
