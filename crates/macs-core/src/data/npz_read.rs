//! Reading a [`Clip`] from NPZ bytes, trusting nothing: every member's presence, dtype and
//! shape is checked here, every value by [`Clip::new`]. Truncated or corrupt files give a
//! [`DataError`], never a panic.

use std::io::Cursor;
use std::path::Path;

use ndarray::{Array, ArrayD, Dimension, IxDyn, OwnedRepr};
use ndarray_npy::{NpzReader, ReadNpyError, ReadNpzError, ReadableElement};

use super::check;
use super::clip::{Clip, ClipInfo, ClipParts, TWO_HAND_KEYPOINTS};
use super::contacts::{ContactMap, packed_width};
use super::error::DataError;
use super::npz_header::check_declared_sizes;
use super::npz_write::FORMAT_VERSION;
use crate::action::Action;
use crate::hand::{DOF_COUNT, SHAPE_COUNT};

impl Clip {
    /// Reads and validates the NPZ file at `path`; errors name the path and the member.
    pub fn read_npz(path: impl AsRef<Path>) -> Result<Clip, DataError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| DataError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Clip::from_npz_bytes(&bytes).map_err(|e| e.in_file(path))
    }

    /// Decodes and validates NPZ bytes as written by [`Clip::to_npz_bytes`] or `numpy.savez`.
    ///
    /// Members the format does not define are ignored, so a capture may carry extra arrays.
    pub fn from_npz_bytes(bytes: &[u8]) -> Result<Clip, DataError> {
        check_declared_sizes(bytes)?;
        let mut npz = Members::open(bytes)?;
        let version: u32 = npz.scalar("format_version")?;
        if version != FORMAT_VERSION {
            return Err(DataError::UnsupportedVersion {
                found: version.into(),
                supported: FORMAT_VERSION,
            });
        }
        let action_index: u8 = npz.scalar("action")?;
        let action = Action::from_index(action_index.into()).ok_or_else(|| {
            DataError::bad_value(
                "action",
                format!(
                    "index {action_index} names no action: 0..=5 are throw, pass, lift, move, \
                     circle, hold"
                ),
            )
        })?;
        let info = ClipInfo {
            fps: npz.scalar("fps")?,
            mass_kg: npz.scalar("mass_kg")?,
            action,
            subject: npz.scalar("subject")?,
            take: npz.scalar("take")?,
            seed: npz.scalar("seed")?,
            object_radius_m: npz.scalar("object_radius_m")?,
        };
        let vertex_count = npz.scalar::<u32>("vertex_count")? as usize;

        // The frame count comes from the keypoints; every other member must agree with it.
        let keypoints = npz.read::<f32>("keypoints")?;
        let n = keypoints.shape().first().copied().unwrap_or(0);
        let keypoints = fixed(keypoints, "keypoints", &[n, TWO_HAND_KEYPOINTS, 3])?;
        let in_flight = npz.array::<u8, _>("in_flight", &[n])?;
        if let Some(frame) = in_flight.iter().position(|&v| v > 1) {
            let reason = format!("frame {frame}: {} is not 0 or 1", in_flight[frame]);
            return Err(DataError::bad_value("in_flight", reason));
        }
        let packed = npz.array("contacts", &[n, 2, packed_width(vertex_count)])?;
        let parts = ClipParts {
            info,
            keypoints,
            hand_translation: npz.array("hand_translation", &[n, 2, 3])?,
            hand_rotation_6d: npz.array("hand_rotation_6d", &[n, 2, 6])?,
            hand_pose: npz.array("hand_pose", &[n, 2, DOF_COUNT])?,
            hand_shape: npz.array("hand_shape", &[2, SHAPE_COUNT])?,
            object_translation: npz.array("object_translation", &[n, 3])?,
            object_rotation_6d: npz.array("object_rotation_6d", &[n, 6])?,
            object_reference_vertices: npz.array("object_reference_vertices", &[n, 6, 3])?,
            contacts: ContactMap::from_packed(packed, vertex_count)?,
            in_flight: in_flight.mapv(|v| v == 1),
            support: npz.array("support", &[n])?,
        };
        Clip::new(parts)
    }
}

/// An element type of the format, with the NumPy dtype a file must store it as.
trait Element: ReadableElement + Copy {
    const DTYPE: &'static str;
}

impl Element for f32 {
    const DTYPE: &'static str = "float32 ('<f4')";
}
impl Element for f64 {
    const DTYPE: &'static str = "float64 ('<f8')";
}
impl Element for u8 {
    const DTYPE: &'static str = "uint8 ('|u1')";
}
impl Element for u32 {
    const DTYPE: &'static str = "uint32 ('<u4')";
}
impl Element for u64 {
    const DTYPE: &'static str = "uint64 ('<u8')";
}

/// The members of an open archive, read by name with the checks of the format.
struct Members<'a> {
    npz: NpzReader<Cursor<&'a [u8]>>,
    names: Vec<String>,
}

impl<'a> Members<'a> {
    fn open(bytes: &'a [u8]) -> Result<Self, DataError> {
        let mut npz =
            NpzReader::new(Cursor::new(bytes)).map_err(|source| DataError::Npz { source })?;
        let names = npz.names().map_err(|source| DataError::Npz { source })?;
        Ok(Members { npz, names })
    }

    /// A member of any shape, with its dtype checked.
    fn read<T: Element>(&mut self, member: &'static str) -> Result<ArrayD<T>, DataError> {
        if !self.names.iter().any(|name| name == member) {
            return Err(DataError::MissingMember { member });
        }
        self.npz
            .by_name::<OwnedRepr<T>, IxDyn>(member)
            .map_err(|error| match error {
                ReadNpzError::Npy(ReadNpyError::WrongDescriptor(found)) => DataError::WrongDtype {
                    member,
                    expected: T::DTYPE,
                    found: found.to_string(),
                },
                source => DataError::Member { member, source },
            })
    }

    /// A member that must have exactly the shape `expected`.
    fn array<T: Element, D: Dimension>(
        &mut self,
        member: &'static str,
        expected: &[usize],
    ) -> Result<Array<T, D>, DataError> {
        fixed(self.read(member)?, member, expected)
    }

    /// A 0-d member.
    fn scalar<T: Element>(&mut self, member: &'static str) -> Result<T, DataError> {
        let array = self.read::<T>(member)?;
        check::shape(member, &array, &[])?;
        array.first().copied().ok_or(DataError::ShapeMismatch {
            member,
            expected: Vec::new(),
            got: array.shape().to_vec(),
        })
    }
}

/// `array` with its shape checked against `expected` and its dimension made static.
fn fixed<T, D: Dimension>(
    array: ArrayD<T>,
    member: &'static str,
    expected: &[usize],
) -> Result<Array<T, D>, DataError> {
    check::shape(member, &array, expected)?;
    let got = array.shape().to_vec();
    array
        .into_dimensionality()
        .map_err(|_| DataError::ShapeMismatch {
            member,
            expected: expected.to_vec(),
            got,
        })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::super::npz_write::{Npy, encode_npz};
    use super::*;
    use ndarray::{ArrayD, arr0};

    /// 12 frames, 1339 vertices: the last contact byte is only partly used.
    fn build_clip() -> Clip {
        Clip::example(12, 1339).unwrap()
    }

    /// The example's bytes with `member` replaced by `array` (or removed, for `None`).
    fn with_member(member: &str, array: Option<Npy>) -> Vec<u8> {
        let mut members = build_clip().npz_members();
        let at = members
            .iter()
            .position(|(name, _)| *name == member)
            .unwrap();
        match array {
            Some(array) => members[at].1 = array,
            None => drop(members.remove(at)),
        }
        encode_npz(&members).unwrap()
    }

    fn f32_member(member: &str) -> ArrayD<f32> {
        match build_clip()
            .npz_members()
            .into_iter()
            .find(|(n, _)| *n == member)
        {
            Some((_, Npy::F32(a))) => a,
            _ => panic!("{member} is not an f32 member"),
        }
    }

    fn error_of(bytes: &[u8]) -> DataError {
        Clip::from_npz_bytes(bytes).expect_err("the bytes should be refused")
    }

    #[test]
    fn write_then_read_gives_the_same_clip_bit_for_bit() {
        let clip = build_clip();
        let bytes = clip.to_npz_bytes().unwrap();
        let back = Clip::from_npz_bytes(&bytes).unwrap();
        assert_eq!(back, clip);
        // Equal bytes means equal f32 bit patterns, -0.0 and all.
        assert_eq!(back.to_npz_bytes().unwrap(), bytes);
        assert_eq!(back.contacts().to_bools(), clip.contacts().to_bools());
    }

    #[test]
    fn truncated_files_are_errors_at_every_length() {
        let bytes = build_clip().to_npz_bytes().unwrap();
        let lengths = (0..bytes.len())
            .step_by(97)
            .chain(bytes.len() - 30..bytes.len());
        for length in lengths {
            assert!(
                Clip::from_npz_bytes(&bytes[..length]).is_err(),
                "length {length}"
            );
        }
    }

    #[test]
    fn flipped_bytes_never_panic() {
        let bytes = build_clip().to_npz_bytes().unwrap();
        for at in (0..bytes.len()).step_by(61) {
            let mut corrupt = bytes.clone();
            corrupt[at] ^= 0xA5;
            let _ = Clip::from_npz_bytes(&corrupt);
        }
    }

    #[test]
    fn wrong_shapes_and_frame_counts_name_the_member() {
        let pose = with_member("hand_pose", Some(Npy::F32(ArrayD::zeros(vec![12, 2, 22]))));
        assert!(matches!(
            error_of(&pose),
            DataError::ShapeMismatch { member: "hand_pose", expected, got }
                if expected == [12, 2, 23] && got == [12, 2, 22]
        ));
        let short = with_member(
            "hand_translation",
            Some(Npy::F32(ArrayD::zeros(vec![11, 2, 3]))),
        );
        assert!(matches!(
            error_of(&short),
            DataError::ShapeMismatch {
                member: "hand_translation",
                ..
            }
        ));
        let not_scalar = with_member("take", Some(Npy::U32(ArrayD::zeros(vec![1]))));
        assert!(matches!(
            error_of(&not_scalar),
            DataError::ShapeMismatch { member: "take", .. }
        ));
        // 1347 vertices need 169 bytes per row; the file has 168.
        let wider = with_member("vertex_count", Some(Npy::U32(arr0(1347).into_dyn())));
        assert!(matches!(
            error_of(&wider),
            DataError::ShapeMismatch {
                member: "contacts",
                ..
            }
        ));
    }

    #[test]
    fn bad_values_and_dtypes_are_refused() {
        let mut keypoints = f32_member("keypoints");
        keypoints[[7, 30, 2]] = f32::NAN;
        let nan = with_member("keypoints", Some(Npy::F32(keypoints)));
        assert!(matches!(
            error_of(&nan),
            DataError::NonFinite { member: "keypoints", index } if index == [7, 30, 2]
        ));
        let action = with_member("action", Some(Npy::U8(arr0(6).into_dyn())));
        assert!(matches!(
            error_of(&action),
            DataError::BadValue {
                member: "action",
                ..
            }
        ));
        let mass = with_member("mass_kg", Some(Npy::F64(arr0(0.0).into_dyn())));
        assert!(matches!(
            error_of(&mass),
            DataError::BadValue {
                member: "mass_kg",
                ..
            }
        ));
        let flight = with_member("in_flight", Some(Npy::U8(ArrayD::from_elem(vec![12], 2))));
        assert!(matches!(
            error_of(&flight),
            DataError::BadValue {
                member: "in_flight",
                ..
            }
        ));
        let as_f32 = with_member("mass_kg", Some(Npy::F32(arr0(0.175).into_dyn())));
        assert!(matches!(
            error_of(&as_f32),
            DataError::WrongDtype {
                member: "mass_kg",
                ..
            }
        ));
        let version = with_member("format_version", Some(Npy::U32(arr0(2).into_dyn())));
        assert!(matches!(
            error_of(&version),
            DataError::UnsupportedVersion { found: 2, .. }
        ));
        let missing = with_member("support", None);
        assert!(matches!(
            error_of(&missing),
            DataError::MissingMember { member: "support" }
        ));
    }

    #[test]
    fn file_errors_name_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("broken.npz");
        let missing = Clip::read_npz(&path).unwrap_err();
        assert!(matches!(missing, DataError::Io { .. }));
        std::fs::write(&path, with_member("support", None)).unwrap();
        let error = Clip::read_npz(&path).unwrap_err();
        let message = error.to_string();
        assert!(
            message.contains("broken.npz") && message.contains("support.npy"),
            "{message}"
        );
        assert!(matches!(error.innermost(), DataError::MissingMember { .. }));
        std::fs::write(&path, b"not a zip").unwrap();
        assert!(matches!(
            Clip::read_npz(&path).unwrap_err().innermost(),
            DataError::Npz { .. }
        ));
    }
}
