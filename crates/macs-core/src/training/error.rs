//! [`TrainError`]: why a training run could not start, continue or write its files.

use std::path::PathBuf;

use crate::export::WriteError;
use crate::nets::NetError;

/// Why [`train`](super::train) stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrainError {
    /// The settings cannot describe a run (no steps, an empty batch, a non-positive rate).
    #[error("bad training settings: {reason}")]
    BadSettings {
        /// What is wrong, in words.
        reason: String,
    },
    /// There is nothing to train on.
    #[error("the {model} training set is empty")]
    NoExamples {
        /// Which network.
        model: &'static str,
    },
    /// A file could not be read or a directory created.
    #[error("{path}: {source}")]
    Io {
        /// The path involved.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// An output file could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// A checkpoint or log file is not what this version writes.
    #[error("{path} is not a valid checkpoint file: {reason}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What did not parse.
        reason: String,
    },
    /// The folder holds trained weights but no checkpoint: a finished run whose checkpoint
    /// was removed, or shipped weights. Training there would replace them.
    #[error(
        "{path} holds trained weights and no checkpoint to resume from; \
         start over with --restart to replace them"
    )]
    WeightsWithoutCheckpoint {
        /// The weights file.
        path: PathBuf,
    },
    /// The checkpoint belongs to another model or another run's settings.
    #[error(
        "the checkpoint in {dir} was made with a different {what}; \
         start over with --restart, or use the original settings"
    )]
    Mismatch {
        /// The checkpoint directory.
        dir: PathBuf,
        /// What differs (`"model config"`, `"run settings"`).
        what: &'static str,
    },
    /// Model or optimiser state could not be encoded or decoded.
    #[error("{what}: {reason}")]
    Record {
        /// Which state.
        what: &'static str,
        /// What Burn reported.
        reason: String,
    },
    /// The network refused a batch, or its loss diverged (the cause is the `source`).
    #[error("step {step} failed")]
    Step {
        /// The 0-based step that failed.
        step: usize,
        /// What the network reported.
        source: NetError,
    },
    /// The network's config could not be written.
    #[error(transparent)]
    Net(#[from] NetError),
}

/// `std::io::Error` at `path` as a [`TrainError`].
pub(crate) fn io_error(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> TrainError {
    let path = path.into();
    move |source| TrainError::Io { path, source }
}
