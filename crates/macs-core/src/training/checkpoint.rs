//! [`Checkpoint`]: the state a run resumes from, in `checkpoint/` of the output directory.
//!
//! The model and optimiser records go to files named by their step; `state.json`, written
//! last and atomically, names the step. A crash at any point leaves `state.json` pointing at a
//! complete pair (the previous one is deleted only after the new `state.json` is in place).

use std::fs;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::error::io_error;
use super::{RunSettings, TrainError};
use crate::export::write_atomic;

/// Bumped when the checkpoint layout changes.
const FORMAT_VERSION: u32 = 1;

/// What `state.json` records about a checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Layout version of the checkpoint.
    pub format_version: u32,
    /// Steps completed; the run continues with this 0-based step.
    pub step: usize,
    /// Training seconds spent up to the checkpoint, over all calls.
    pub seconds: f64,
    /// The model config the checkpoint was made with ([`Trainable::config`], as JSON).
    ///
    /// [`Trainable::config`]: crate::nets::Trainable::config
    pub config_json: String,
    /// The run settings it was made with.
    pub settings: RunSettings,
    /// How many training examples the run saw ([`Trainable::examples`]): a network whose
    /// config holds no data statistics (RatioNet) would otherwise resume on another dataset
    /// without a word, its batch order indexing the new examples. A count, not a hash: two
    /// datasets of one size pass. `None` in checkpoints written before it was recorded.
    ///
    /// [`Trainable::examples`]: crate::nets::Trainable::examples
    #[serde(default)]
    pub examples: Option<usize>,
    /// The loss weights it was made with, where the config does not hold them
    /// ([`Trainable::loss_weights`]). `None` for the other networks, and in checkpoints
    /// written before it was recorded (not compared then).
    ///
    /// [`Trainable::loss_weights`]: crate::nets::Trainable::loss_weights
    #[serde(default)]
    pub loss_weights: Option<serde_json::Value>,
}

/// The model and optimiser bytes of a checkpoint.
#[derive(Debug, Clone)]
pub(crate) struct CheckpointState {
    pub(crate) model: Vec<u8>,
    pub(crate) optimizer: Vec<u8>,
    /// The averaged weights, when the run keeps an average.
    pub(crate) average: Option<Vec<u8>>,
}

impl Checkpoint {
    /// The checkpoint directory inside a run's output directory.
    pub fn dir(out_dir: &Path) -> PathBuf {
        out_dir.join("checkpoint")
    }

    /// A new checkpoint record.
    pub(crate) fn new(
        step: usize,
        seconds: f64,
        config_json: String,
        settings: RunSettings,
        examples: usize,
        loss_weights: Option<serde_json::Value>,
    ) -> Self {
        Self {
            format_version: FORMAT_VERSION,
            step,
            seconds,
            config_json,
            settings,
            examples: Some(examples),
            loss_weights,
        }
    }

    fn files(dir: &Path, step: usize) -> [PathBuf; 3] {
        ["model", "optimizer", "average"].map(|name| dir.join(format!("{name}-{step:08}.bpk")))
    }

    /// Writes the checkpoint into `dir` and removes older state files, and the temporary
    /// files of a save that a kill interrupted.
    pub(crate) fn save(&self, dir: &Path, state: &CheckpointState) -> Result<(), TrainError> {
        fs::create_dir_all(dir).map_err(io_error(dir))?;
        let [model, optimizer, average] = Self::files(dir, self.step);
        write_atomic(&model, &state.model, true)?;
        write_atomic(&optimizer, &state.optimizer, true)?;
        if let Some(bytes) = &state.average {
            write_atomic(&average, bytes, true)?;
        }
        let json = serde_json::to_vec_pretty(self).map_err(|error| TrainError::Corrupt {
            path: dir.join("state.json"),
            reason: error.to_string(),
        })?;
        write_atomic(&dir.join("state.json"), &json, true)?;
        let keep = [model, optimizer, average];
        for entry in fs::read_dir(dir).map_err(io_error(dir))?.flatten() {
            let path = entry.path();
            let stale = path.extension().is_some_and(|e| e == "tmp")
                || (path.extension().is_some_and(|e| e == "bpk") && !keep.contains(&path));
            if stale {
                fs::remove_file(&path).map_err(io_error(&path))?;
            }
        }
        Ok(())
    }

    /// The checkpoint in `dir`, or `None` when there is none.
    pub(crate) fn load(dir: &Path) -> Result<Option<(Self, CheckpointState)>, TrainError> {
        let path = dir.join("state.json");
        if !path.exists() {
            return Ok(None);
        }
        let text = fs::read(&path).map_err(io_error(&path))?;
        let checkpoint: Checkpoint =
            serde_json::from_slice(&text).map_err(|error| TrainError::Corrupt {
                path: path.clone(),
                reason: error.to_string(),
            })?;
        if checkpoint.format_version != FORMAT_VERSION {
            return Err(TrainError::Corrupt {
                path,
                reason: format!(
                    "format version {} (this build reads {FORMAT_VERSION})",
                    checkpoint.format_version
                ),
            });
        }
        let [model, optimizer, average] = Self::files(dir, checkpoint.step);
        let state = CheckpointState {
            model: fs::read(&model).map_err(io_error(&model))?,
            optimizer: fs::read(&optimizer).map_err(io_error(&optimizer))?,
            average: match checkpoint.settings.ema_decay {
                Some(_) => Some(fs::read(&average).map_err(io_error(&average))?),
                None => None,
            },
        };
        Ok(Some((checkpoint, state)))
    }
}
