//! The JSON form of a [`MotionRecord`]: serde's, documented in `docs/formats.md`.

use std::path::Path;

use macs_core::export::write_atomic;

use super::MotionRecord;
use crate::PipelineError;

impl MotionRecord {
    /// The record as compact JSON.
    ///
    /// # Errors
    ///
    /// [`PipelineError::Format`] for a record that [`MotionRecord::check`] refuses (serde
    /// would write a NaN as `null`, which no reader takes back), [`PipelineError::Json`] if
    /// serde cannot encode it.
    pub fn to_json_bytes(&self) -> Result<Vec<u8>, PipelineError> {
        self.check()?;
        Ok(serde_json::to_vec(self)?)
    }

    /// Writes the record to `path` as JSON, atomically, refusing to replace a file unless
    /// `overwrite`.
    ///
    /// # Errors
    ///
    /// As [`MotionRecord::to_json_bytes`], and [`PipelineError::Write`].
    pub fn write_json(&self, path: &Path, overwrite: bool) -> Result<(), PipelineError> {
        Ok(write_atomic(path, &self.to_json_bytes()?, overwrite)?)
    }

    /// Parses a JSON record, checking its format name and version.
    ///
    /// # Errors
    ///
    /// [`PipelineError::Json`] for malformed JSON, [`PipelineError::Format`] for another
    /// format or version, or arrays [`MotionRecord::check`] refuses.
    pub fn from_json_bytes(bytes: &[u8]) -> Result<Self, PipelineError> {
        let record: MotionRecord = serde_json::from_slice(bytes)?;
        record.check()?;
        Ok(record)
    }
}
