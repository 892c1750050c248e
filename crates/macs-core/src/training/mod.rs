//! The training loop shared by all networks: [`train`] repeats a [`Trainable`]'s step with
//! Adam, a warm-up + cosine learning rate, a seeded data order, a loss log, checkpoints and
//! resume.
//!
//! # Determinism
//!
//! Everything random in step `s` is derived from the run's seed and `s` alone: the batch is the
//! next slice of a per-epoch permutation drawn from `(seed, epoch)`, and the step's noise and
//! diffusion steps come from a [`NoiseSource`](crate::diffusion::NoiseSource) seeded with
//! `(seed, s)`. No generator state lives between steps, so a run stopped after any checkpoint
//! and resumed produces the same losses, and the same weights, as one that never stopped.
//!
//! # Files in the output directory
//!
//! | file | what |
//! |---|---|
//! | `config.json` | the model config ([`Trainable::config`], as JSON) |
//! | `weights.bpk` | the trained weights (Burn record, no autodiff state), written at the end: the
//! exponential moving average of the weights unless the settings turn it off |
//! | `losses.csv` | one row per step: step, learning rate, seconds, then each loss part |
//! | `run.json` | the [`RunSettings`], steps done and seconds spent |
//! | `checkpoint/` | model and optimiser state of the last checkpoint, for `resume` |
//!
//! [`Trainable`]: crate::nets::Trainable
//! [`Trainable::config`]: crate::nets::Trainable::config

mod checkpoint;
mod ema;
mod error;
mod learning_rate;
mod loss_log;
mod order;
mod run;
mod settings;

pub use checkpoint::Checkpoint;
pub use error::TrainError;
pub use learning_rate::LearningRate;
pub use loss_log::LossLog;
pub use order::BatchOrder;
pub use run::{RunSummary, StepReport, train};
pub use settings::{MAX_BATCH_SIZE, MAX_LEARNING_RATE, RunSettings};
