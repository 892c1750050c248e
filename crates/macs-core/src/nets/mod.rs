//! The networks: TrajDiff (Sec. 3.3.1), its 1D UNet and the blocks it is made of, its data
//! layout and normalisation, its loss (Eq. 20–21) and one training step.
//!
//! Burn 0.22 modules without a backend parameter: build on `Device::flex()` to sample and on
//! `Device::flex().autodiff()` to train. Weights are initialised from the config's seed, not
//! Burn's process-wide generator, so one config gives one network. Save weights with Burn's
//! record (`model.into_record().into_bytes()`, burnpack) beside the config (JSON via
//! `burn::config::Config::save`).

mod embedding;
mod error;
mod residual1d;
mod seeded;
#[cfg(test)]
mod test_support;
mod train;
mod traj_data;
mod traj_diff;
mod traj_loss;
mod traj_sample;
mod unet1d;

pub use embedding::StepConditionEmbedding;
pub use error::NetError;
pub use residual1d::ResidualBlock1d;
pub use train::train_step;
pub use traj_data::{MIN_SCALE_M, TRAJ_CHANNELS, TrajBatch, TrajDataStats, trajectory_batch};
pub use traj_diff::{TrajDiff, TrajDiffConfig};
pub use traj_loss::{TrajLoss, TrajLossValues, TrajLossWeights, geo_weight, traj_loss};
pub use traj_sample::traj_from_sample;
pub use unet1d::{UNet1d, UNet1dConfig};
