//! [`DataError`]: everything that can be wrong with a clip, a manifest or a dataset directory.

use std::path::PathBuf;

use ndarray_npy::{ReadNpzError, WriteNpzError};

use crate::export::WriteError;

/// Why a clip, an NPZ file, a manifest or a dataset could not be built, read or written.
///
/// Errors about one NPZ member name the member (`keypoints.npy`); errors from reading a file
/// are wrapped in [`DataError::InFile`], which names the path, so a message always says where
/// to look.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DataError {
    /// An error inside the file at `path`.
    #[error("{}: {source}", path.display())]
    InFile {
        /// The file that was being read.
        path: PathBuf,
        /// What was wrong with it.
        source: Box<DataError>,
    },
    /// The operating system refused to read a file.
    #[error("could not read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// Writing an output file failed (it is left untouched: writes are atomic).
    #[error(transparent)]
    Write(#[from] WriteError),
    /// The bytes are not a readable zip archive: truncated, corrupt, or compressed with a method
    /// the reader lacks (write with `numpy.savez`, not `savez_compressed`).
    #[error(
        "not a readable NPZ archive (truncated, corrupt, or written by numpy.savez_compressed?): \
         {source}"
    )]
    Npz {
        /// What the zip reader said.
        source: ReadNpzError,
    },
    /// A required member is absent.
    #[error("member {member}.npy is missing")]
    MissingMember {
        /// The member's name, without `.npy`.
        member: &'static str,
    },
    /// A member exists but its bytes cannot be decoded (truncated data, bad header, CRC).
    #[error("member {member}.npy cannot be read: {source}")]
    Member {
        /// The member's name.
        member: &'static str,
        /// What the NPY reader said.
        source: ReadNpzError,
    },
    /// A member holds a different element type than the format prescribes.
    #[error("member {member}.npy has dtype {found}, but the format stores it as {expected}")]
    WrongDtype {
        /// The member's name.
        member: &'static str,
        /// The NumPy dtype the format prescribes (`'<f4'`).
        expected: &'static str,
        /// The dtype found in the file.
        found: String,
    },
    /// An array has the wrong shape, or its frame count disagrees with the other members.
    #[error("member {member}.npy has shape {got:?}, expected {expected:?}")]
    ShapeMismatch {
        /// The member's name.
        member: &'static str,
        /// The shape the format and the other members require.
        expected: Vec<usize>,
        /// The shape found.
        got: Vec<usize>,
    },
    /// An array holds a NaN or an infinity.
    #[error("member {member}.npy has a non-finite value at index {index:?}")]
    NonFinite {
        /// The member's name.
        member: &'static str,
        /// The index of the first offending element.
        index: Vec<usize>,
    },
    /// A value is out of its allowed range or breaks a convention of the format.
    #[error("member {member}.npy: {reason}")]
    BadValue {
        /// The member's name (or the field of the clip).
        member: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// An array header in the file declares more elements than the whole file could hold.
    ///
    /// Checked before any member is decoded, so that a corrupt header cannot make the reader
    /// allocate terabytes and abort.
    #[error("an array header declares {declared}, more than the {file_bytes}-byte file holds")]
    Oversized {
        /// What the header declares: a shape, or the length of the header itself.
        declared: String,
        /// The size of the whole NPZ file.
        file_bytes: usize,
    },
    /// The file or manifest is of a format version this reader does not know.
    #[error("format version {found} is not supported (this reader knows version {supported})")]
    UnsupportedVersion {
        /// The version found.
        found: u64,
        /// The version this code reads and writes.
        supported: u32,
    },
    /// Encoding an array into NPZ bytes failed (only on an internal error or out of memory).
    #[error("could not encode member {member}.npy: {source}")]
    Encode {
        /// The member's name.
        member: &'static str,
        /// What the NPZ writer said.
        source: WriteNpzError,
    },
    /// A manifest is not valid JSON or lacks a field.
    #[error("{} is not a valid manifest: {source}", path.display())]
    Json {
        /// The manifest file.
        path: PathBuf,
        /// What the JSON parser said.
        source: serde_json::Error,
    },
    /// A manifest parses but breaks a rule of the format (duplicate files, escaping paths, ...).
    #[error("invalid manifest {}: {reason}", path.display())]
    BadManifest {
        /// The manifest file.
        path: PathBuf,
        /// Which rule is broken.
        reason: String,
    },
    /// A clip file disagrees with what the manifest says about it.
    #[error("{}: {field} is {clip} in the clip but {manifest} in the manifest", file.display())]
    ManifestMismatch {
        /// The clip file.
        file: PathBuf,
        /// Which field disagrees.
        field: &'static str,
        /// The manifest's value.
        manifest: String,
        /// The clip's value.
        clip: String,
    },
}

impl DataError {
    /// Wraps an error found inside the file at `path` so that its message names the path.
    pub(crate) fn in_file(self, path: impl Into<PathBuf>) -> DataError {
        DataError::InFile {
            path: path.into(),
            source: Box::new(self),
        }
    }

    /// Shorthand for [`DataError::BadValue`].
    pub(crate) fn bad_value(member: &'static str, reason: impl Into<String>) -> DataError {
        DataError::BadValue {
            member,
            reason: reason.into(),
        }
    }

    /// The innermost error: `self` with every [`DataError::InFile`] wrapper removed.
    ///
    /// Lets callers match on what went wrong without caring which file it was in.
    pub fn innermost(&self) -> &DataError {
        match self {
            DataError::InFile { source, .. } => source.innermost(),
            other => other,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_can_cross_threads_and_name_the_file() {
        fn assert_send_sync<T: Send + Sync + 'static>() {}
        assert_send_sync::<DataError>();
        let error = DataError::MissingMember {
            member: "keypoints",
        }
        .in_file("clips/a.npz");
        let message = error.to_string();
        assert!(message.contains("clips/a.npz") && message.contains("keypoints.npy"));
        assert!(matches!(
            error.innermost(),
            DataError::MissingMember {
                member: "keypoints"
            }
        ));
    }
}
