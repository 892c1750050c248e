//! Writing a [`Clip`] as an NPZ archive: one `.npy` member per field, stored uncompressed, the
//! same bytes for the same clip every time.
//!
//! Determinism: members are written in one fixed order, arrays in standard layout, and the zip
//! entries carry the DOS epoch (1980-01-01 00:00) as their time, because the `zip` crate is
//! built without its `time` feature (nothing else in the workspace enables it; the test
//! `zip_entries_carry_no_clock_time` fails if something ever does).

use std::io::Cursor;
use std::path::Path;

use ndarray::{ArrayD, arr0};
use ndarray_npy::NpzWriter;

use super::clip::Clip;
use super::error::DataError;
use crate::export::write_atomic;

/// Version of the clip file layout, stored as `format_version.npy`; readers refuse others.
pub const FORMAT_VERSION: u32 = 1;

/// One NPZ member's array, by element type. Scalars are 0-d arrays.
///
/// Public so that other files in numpy form (the pipeline's motion export) are written the
/// same deterministic way as clips.
#[derive(Debug, Clone)]
pub enum Npy {
    /// `float32`.
    F32(ArrayD<f32>),
    /// `float64`.
    F64(ArrayD<f64>),
    /// `uint8` (also booleans and small enums).
    U8(ArrayD<u8>),
    /// `uint32`.
    U32(ArrayD<u32>),
    /// `uint64`.
    U64(ArrayD<u64>),
}

impl Clip {
    /// Encodes the clip as NPZ bytes, as [`Clip::write_npz`] would write them.
    pub fn to_npz_bytes(&self) -> Result<Vec<u8>, DataError> {
        encode_npz(&self.npz_members())
    }

    /// Writes the clip to `path` as an NPZ file, atomically (a temporary file renamed over
    /// the target), refusing to replace an existing file unless `overwrite`.
    ///
    /// # Example
    /// ```
    /// # fn main() -> Result<(), Box<dyn std::error::Error>> {
    /// use macs_core::data::Clip;
    /// let dir = tempfile::tempdir()?;
    /// let path = dir.path().join("s0_m0.175_throw_t00.npz");
    /// let clip = Clip::example(120, 1336)?;
    /// clip.write_npz(&path, false)?;
    /// assert_eq!(Clip::read_npz(&path)?, clip);
    /// # Ok(()) }
    /// ```
    pub fn write_npz(&self, path: impl AsRef<Path>, overwrite: bool) -> Result<(), DataError> {
        let bytes = self.to_npz_bytes()?;
        write_atomic(path.as_ref(), &bytes, overwrite)?;
        Ok(())
    }

    /// The members in file order: the version first, then the scalars, then the arrays.
    pub(crate) fn npz_members(&self) -> Vec<(&'static str, Npy)> {
        let info = self.info();
        let scalar_f64 = |v: f64| Npy::F64(arr0(v).into_dyn());
        let in_flight = self.in_flight().mapv(u8::from);
        let vertex_count = u32::try_from(self.vertex_count()).unwrap_or(u32::MAX);
        vec![
            ("format_version", Npy::U32(arr0(FORMAT_VERSION).into_dyn())),
            ("fps", scalar_f64(info.fps)),
            ("mass_kg", scalar_f64(info.mass_kg)),
            (
                "action",
                Npy::U8(arr0(info.action.index() as u8).into_dyn()),
            ),
            ("subject", Npy::U32(arr0(info.subject).into_dyn())),
            ("take", Npy::U32(arr0(info.take).into_dyn())),
            ("seed", Npy::U64(arr0(info.seed).into_dyn())),
            ("object_radius_m", scalar_f64(info.object_radius_m)),
            ("vertex_count", Npy::U32(arr0(vertex_count).into_dyn())),
            (
                "keypoints",
                Npy::F32(self.keypoints().into_dyn().to_owned()),
            ),
            (
                "hand_translation",
                Npy::F32(self.hand_translation().into_dyn().to_owned()),
            ),
            (
                "hand_rotation_6d",
                Npy::F32(self.hand_rotation_6d().into_dyn().to_owned()),
            ),
            (
                "hand_pose",
                Npy::F32(self.hand_pose().into_dyn().to_owned()),
            ),
            (
                "hand_shape",
                Npy::F32(self.hand_shape().into_dyn().to_owned()),
            ),
            (
                "object_translation",
                Npy::F32(self.object_translation().into_dyn().to_owned()),
            ),
            (
                "object_rotation_6d",
                Npy::F32(self.object_rotation_6d().into_dyn().to_owned()),
            ),
            (
                "object_reference_vertices",
                Npy::F32(self.object_reference_vertices().into_dyn().to_owned()),
            ),
            (
                "contacts",
                Npy::U8(self.contacts().packed().into_dyn().to_owned()),
            ),
            ("in_flight", Npy::U8(in_flight.into_dyn())),
            ("support", Npy::F32(self.support().into_dyn().to_owned())),
        ]
    }
}

/// Writes `members` in order into an uncompressed NPZ archive in memory: the same bytes for
/// the same members every time.
///
/// # Errors
///
/// [`DataError::Encode`] naming the member that could not be written.
pub fn encode_npz(members: &[(&'static str, Npy)]) -> Result<Vec<u8>, DataError> {
    let mut npz = NpzWriter::new(Cursor::new(Vec::new()));
    for (member, array) in members {
        let member = *member;
        let added = match array {
            Npy::F32(a) => npz.add_array(member, a),
            Npy::F64(a) => npz.add_array(member, a),
            Npy::U8(a) => npz.add_array(member, a),
            Npy::U32(a) => npz.add_array(member, a),
            Npy::U64(a) => npz.add_array(member, a),
        };
        added.map_err(|source| DataError::Encode { member, source })?;
    }
    let cursor = npz.finish().map_err(|source| DataError::Encode {
        member: "(zip directory)",
        source,
    })?;
    Ok(cursor.into_inner())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    /// Walks the local file headers of an uncompressed, non-zip64 archive:
    /// `(name, dos_time, dos_date)` per entry.
    fn local_headers(bytes: &[u8]) -> Vec<(String, u16, u16)> {
        let u16_at = |at: usize| u16::from_le_bytes([bytes[at], bytes[at + 1]]);
        let u32_at = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
        let mut entries = Vec::new();
        let mut at = 0;
        while bytes[at..].starts_with(b"PK\x03\x04") {
            let (name_len, extra_len) = (u16_at(at + 26) as usize, u16_at(at + 28) as usize);
            let name = String::from_utf8(bytes[at + 30..at + 30 + name_len].to_vec()).unwrap();
            entries.push((name, u16_at(at + 10), u16_at(at + 12)));
            at += 30 + name_len + extra_len + u32_at(at + 18) as usize;
        }
        entries
    }

    #[test]
    fn the_same_clip_gives_the_same_bytes() {
        let clip = Clip::example(30, 1336).unwrap();
        let first = clip.to_npz_bytes().unwrap();
        // A zip time has two-second resolution: wait past a tick, then write again.
        std::thread::sleep(std::time::Duration::from_millis(2100));
        assert_eq!(clip.clone().to_npz_bytes().unwrap(), first);

        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("clip.npz");
        clip.write_npz(&path, false).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), first);
        assert!(matches!(
            clip.write_npz(&path, false),
            Err(DataError::Write(_))
        ));
        clip.write_npz(&path, true).unwrap();
    }

    #[test]
    fn zip_entries_carry_no_clock_time() {
        let bytes = Clip::example(3, 9).unwrap().to_npz_bytes().unwrap();
        let entries = local_headers(&bytes);
        let names: Vec<&str> = entries.iter().map(|(n, _, _)| n.as_str()).collect();
        assert_eq!(names.len(), 20);
        assert_eq!(names[0], "format_version.npy");
        assert!(names.contains(&"contacts.npy") && names.contains(&"support.npy"));
        // DOS time 00:00:00 and date 1980-01-01 = (0 << 9) | (1 << 5) | 1.
        for (name, time, date) in entries {
            assert_eq!((time, date), (0, 0x21), "{name} carries a clock time");
        }
    }
}
