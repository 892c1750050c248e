//! The NPZ form of a [`MotionRecord`]: the same arrays, one `.npy` member each, for numpy
//! (`np.load("clip.npz")`), written with the dataset's deterministic encoder.

use std::io::Cursor;
use std::path::Path;

use macs_core::data::{Npy, check_declared_sizes, encode_npz};
use macs_core::export::write_atomic;
use macs_core::hand::{DOF_COUNT, KEYPOINT_COUNT};
use ndarray::{ArrayD, IxDyn, arr0};
use ndarray_npy::{NpzReader, ReadableElement};

use super::record::format_error;
use super::{FORMAT_NAME, FORMAT_VERSION, HandRecord, MotionRecord};
use crate::PipelineError;

impl MotionRecord {
    /// The record as NPZ bytes. Members: `format_version`, `fps`, `frames`, `mass_kg`,
    /// `action` (index in one-hot order), `seed`, `object` and `warnings` (UTF-8 bytes, one
    /// warning per line), `object_translation_m` `[N, 3]`, `object_rotation_xyzw` `[N, 4]`,
    /// and per hand, stacked `[left, right]` on axis 1: `keypoints_m` `[N, 2, 21, 3]`,
    /// `contact_probabilities` `[N, 2, V]`, `wrist_translation_m` `[N, 2, 3]`,
    /// `wrist_rotation_xyzw` `[N, 2, 4]`, `joint_angles_rad` `[N, 2, 23]`,
    /// `keypoint_error_mm` and `max_penetration_mm` `[N, 2]`.
    ///
    /// # Errors
    ///
    /// [`PipelineError::Format`] for a record that [`MotionRecord::check`] refuses,
    /// [`PipelineError::Encode`] if a member cannot be encoded.
    pub fn to_npz_bytes(&self) -> Result<Vec<u8>, PipelineError> {
        self.check()?;
        let n = self.frames;
        let hands = self.hands();
        let vertices = hands[0].contact_probabilities.first().map_or(0, Vec::len);
        let stacked = |width: &[usize], per_frame: &dyn Fn(&HandRecord, usize) -> Vec<f32>| {
            let values: Vec<f32> = (0..n)
                .flat_map(|f| hands.iter().flat_map(move |h| per_frame(h, f)))
                .collect();
            let shape: Vec<usize> = [n, 2].iter().chain(width).copied().collect();
            array(shape, values)
        };
        let members = vec![
            ("format_version", Npy::U32(arr0(FORMAT_VERSION).into_dyn())),
            ("fps", Npy::F64(arr0(self.fps).into_dyn())),
            ("frames", Npy::U64(arr0(n as u64).into_dyn())),
            ("mass_kg", Npy::F64(arr0(self.mass_kg).into_dyn())),
            (
                "action",
                Npy::U8(arr0(self.action.index() as u8).into_dyn()),
            ),
            ("seed", Npy::U64(arr0(self.seed).into_dyn())),
            ("object", text(&self.object)),
            ("warnings", text(&self.warnings.join("\n"))),
            (
                "object_translation_m",
                Npy::F32(array(vec![n, 3], self.object_translation_m.concat())?),
            ),
            (
                "object_rotation_xyzw",
                Npy::F32(array(vec![n, 4], self.object_rotation_xyzw.concat())?),
            ),
            (
                "keypoints_m",
                Npy::F32(stacked(&[KEYPOINT_COUNT, 3], &|h, f| {
                    h.keypoints_m[f].concat()
                })?),
            ),
            (
                "contact_probabilities",
                Npy::F32(stacked(&[vertices], &|h, f| {
                    h.contact_probabilities[f].clone()
                })?),
            ),
            (
                "wrist_translation_m",
                Npy::F32(stacked(&[3], &|h, f| h.wrist_translation_m[f].to_vec())?),
            ),
            (
                "wrist_rotation_xyzw",
                Npy::F32(stacked(&[4], &|h, f| h.wrist_rotation_xyzw[f].to_vec())?),
            ),
            (
                "joint_angles_rad",
                Npy::F32(stacked(&[DOF_COUNT], &|h, f| {
                    h.joint_angles_rad[f].clone()
                })?),
            ),
            (
                "keypoint_error_mm",
                Npy::F32(stacked(&[], &|h, f| vec![h.keypoint_error_mm[f]])?),
            ),
            (
                "max_penetration_mm",
                Npy::F32(stacked(&[], &|h, f| vec![h.max_penetration_mm[f]])?),
            ),
        ];
        Ok(encode_npz(&members)?)
    }

    /// Writes the record to `path` as NPZ, atomically, refusing to replace a file unless
    /// `overwrite`.
    ///
    /// # Errors
    ///
    /// As [`MotionRecord::to_npz_bytes`], and [`PipelineError::Write`].
    pub fn write_npz(&self, path: &Path, overwrite: bool) -> Result<(), PipelineError> {
        Ok(write_atomic(path, &self.to_npz_bytes()?, overwrite)?)
    }

    /// Reads a record back from NPZ bytes, checking the format version.
    ///
    /// # Errors
    ///
    /// [`PipelineError::Format`] for a missing or ill-shaped member, a member that declares
    /// more data than the file holds, another version, or arrays [`MotionRecord::check`]
    /// refuses.
    pub fn from_npz_bytes(bytes: &[u8]) -> Result<Self, PipelineError> {
        check_declared_sizes(bytes).map_err(format_error)?;
        let mut npz = NpzReader::new(Cursor::new(bytes)).map_err(format_error)?;
        let mut read =
            |name: &str| -> Result<ArrayD<f32>, PipelineError> { member(&mut npz, name) };
        let object_translation = read("object_translation_m")?;
        let object_rotation = read("object_rotation_xyzw")?;
        let keypoints = read("keypoints_m")?;
        let contacts = read("contact_probabilities")?;
        let wrist_translation = read("wrist_translation_m")?;
        let wrist_rotation = read("wrist_rotation_xyzw")?;
        let angles = read("joint_angles_rad")?;
        let error = read("keypoint_error_mm")?;
        let penetration = read("max_penetration_mm")?;
        let version: ArrayD<u32> = member(&mut npz, "format_version")?;
        let scalar_f64 = |npz: &mut NpzReader<_>, name| -> Result<f64, PipelineError> {
            first(&member::<f64>(npz, name)?, name)
        };
        let fps = scalar_f64(&mut npz, "fps")?;
        let mass_kg = scalar_f64(&mut npz, "mass_kg")?;
        let frames = first(&member::<u64>(&mut npz, "frames")?, "frames")? as usize;
        let seed = first(&member::<u64>(&mut npz, "seed")?, "seed")?;
        let action_index = first(&member::<u8>(&mut npz, "action")?, "action")?;
        let action = macs_core::action::Action::from_index(usize::from(action_index))
            .ok_or_else(|| format_error(format!("action index {action_index}")))?;
        let object = utf8(&member::<u8>(&mut npz, "object")?)?;
        let warnings = utf8(&member::<u8>(&mut npz, "warnings")?)?;
        let hand = |side: usize| -> Result<HandRecord, PipelineError> {
            Ok(HandRecord {
                keypoints_m: rows(&keypoints, side, Some(3 * KEYPOINT_COUNT), |r| {
                    std::array::from_fn(|j| [r[3 * j], r[3 * j + 1], r[3 * j + 2]])
                })?,
                contact_probabilities: rows(&contacts, side, None, <[f32]>::to_vec)?,
                wrist_translation_m: rows(&wrist_translation, side, Some(3), |r| {
                    [r[0], r[1], r[2]]
                })?,
                wrist_rotation_xyzw: rows(&wrist_rotation, side, Some(4), |r| {
                    [r[0], r[1], r[2], r[3]]
                })?,
                joint_angles_rad: rows(&angles, side, Some(DOF_COUNT), <[f32]>::to_vec)?,
                keypoint_error_mm: rows(&error, side, Some(1), |r| r[0])?,
                max_penetration_mm: rows(&penetration, side, Some(1), |r| r[0])?,
            })
        };
        let record = MotionRecord {
            format: FORMAT_NAME.into(),
            version: first(&version, "format_version")?,
            fps,
            frames,
            mass_kg,
            action,
            seed,
            object,
            warnings: warnings.lines().map(str::to_owned).collect(),
            object_translation_m: flat_rows(&object_translation, 3, |r| [r[0], r[1], r[2]])?,
            object_rotation_xyzw: flat_rows(&object_rotation, 4, |r| [r[0], r[1], r[2], r[3]])?,
            left: hand(0)?,
            right: hand(1)?,
        };
        record.check()?;
        Ok(record)
    }
}

fn array(shape: Vec<usize>, values: Vec<f32>) -> Result<ArrayD<f32>, PipelineError> {
    ArrayD::from_shape_vec(IxDyn(&shape), values).map_err(format_error)
}

fn text(value: &str) -> Npy {
    Npy::U8(ndarray::Array1::from(value.as_bytes().to_vec()).into_dyn())
}

fn utf8(bytes: &ArrayD<u8>) -> Result<String, PipelineError> {
    String::from_utf8(bytes.iter().copied().collect()).map_err(format_error)
}

fn member<T: ReadableElement>(
    npz: &mut NpzReader<Cursor<&[u8]>>,
    name: &str,
) -> Result<ArrayD<T>, PipelineError> {
    npz.by_name(&format!("{name}.npy"))
        .map_err(|error| format_error(format!("{name}: {error}")))
}

fn first<T: Copy>(array: &ArrayD<T>, name: &str) -> Result<T, PipelineError> {
    array
        .iter()
        .next()
        .copied()
        .ok_or_else(|| format_error(format!("{name} is empty")))
}

/// Per frame of an `[N, …]` array of `width` values per row, `row` applied to them.
fn flat_rows<R>(
    array: &ArrayD<f32>,
    width: usize,
    row: impl Fn(&[f32]) -> R,
) -> Result<Vec<R>, PipelineError> {
    let n = array.shape().first().copied().unwrap_or(0);
    split_rows(array, n, width, 0, 1, row)
}

/// Per frame of an `[N, 2, …]` array, `row` applied to hand `side`'s values; `width` values
/// per hand and frame, or whatever the array holds when `None` (the vertex count).
fn rows<R>(
    array: &ArrayD<f32>,
    side: usize,
    width: Option<usize>,
    row: impl Fn(&[f32]) -> R,
) -> Result<Vec<R>, PipelineError> {
    if array.shape().get(1) != Some(&2) {
        return Err(format_error(format!(
            "expected [N, 2, …] per-hand arrays, got {:?}",
            array.shape()
        )));
    }
    let n = array.shape()[0];
    let width = width.unwrap_or_else(|| array.len().checked_div(2 * n).unwrap_or(0));
    split_rows(array, n, width, side, 2, row)
}

/// Rows `stride · f + offset` (f < n) of `width` values each.
fn split_rows<R>(
    array: &ArrayD<f32>,
    n: usize,
    width: usize,
    offset: usize,
    stride: usize,
    row: impl Fn(&[f32]) -> R,
) -> Result<Vec<R>, PipelineError> {
    if n.checked_mul(stride)
        .and_then(|rows| rows.checked_mul(width))
        != Some(array.len())
    {
        return Err(format_error(format!(
            "an array of shape {:?} does not hold {n} × {stride} rows of {width}",
            array.shape()
        )));
    }
    let values: Vec<f32> = array.iter().copied().collect();
    Ok((0..n)
        .map(|f| {
            let start = (stride * f + offset) * width;
            row(&values[start..start + width])
        })
        .collect())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn empty_arrays_of_absurd_length_are_refused_not_split() {
        // Zero values, so no size check on the file can see them, but 2⁶² rows: the row count
        // times the width overflowed, and wrapped past the length check in release builds.
        let object = ArrayD::<f32>::zeros(IxDyn(&[1 << 62, 0]));
        let error = flat_rows(&object, 4, <[f32]>::to_vec).unwrap_err();
        assert!(matches!(error, PipelineError::Format { .. }), "{error}");
        let hands = ArrayD::<f32>::zeros(IxDyn(&[1 << 61, 2, 0]));
        assert!(rows(&hands, 0, Some(4), <[f32]>::to_vec).is_err());
        // What the arrays do hold still splits.
        let object = ArrayD::from_shape_vec(IxDyn(&[2, 3]), (0..6).map(|v| v as f32).collect());
        let split = flat_rows(&object.unwrap(), 3, <[f32]>::to_vec).unwrap();
        assert_eq!(split, [vec![0.0, 1.0, 2.0], vec![3.0, 4.0, 5.0]]);
    }
}
