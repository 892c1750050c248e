//! The DDPM core shared by TrajDiff and HandDiff (paper Sec. 3.1, Eqs. 4–7): the noise
//! schedule, forward noising and x̂₀, the ancestral (DDPM) and strided (DDIM) samplers, the
//! timestep embedding and the mass/action conditioning vector.
//!
//! Nothing here knows a network: a sampler asks a [`NoisePredictor`] (any closure
//! `FnMut(x_t, t) -> ε̂`) for the noise, so the same code samples both models and tests can
//! drive it with an oracle. Tensor code is generic over the rank, `[batch, channels, frames]`
//! (TrajDiff) and `[batch, channels, frames, joints]` (HandDiff) alike. Steps are 0-based
//! (index t is the paper's t + 1; see [`NoiseSchedule`]).
//!
//! Randomness comes from explicit `u64` seeds through a [`NoiseSource`], never from Burn's
//! process-wide generator, so the same seed gives the same bits on a given backend.
//!
//! # Example
//!
//! ```
//! use burn::tensor::{Device, Tensor};
//! use macs_core::action::Action;
//! use macs_core::diffusion::{
//!     DdpmOptions, NoiseSchedule, condition_tensor, condition_vector, sample_ddpm,
//!     timestep_embedding,
//! };
//!
//! let device = Device::flex();
//! let schedule = NoiseSchedule::linear(150)?;
//! let condition = condition_tensor(&[condition_vector(2.0, Some(Action::Lift))?], &device);
//! // A stand-in for `model.forward(x_t, timestep_embedding(t, 64, &device), condition)`.
//! let mut predictor = |x_t: Tensor<4>, t: &[usize]| {
//!     let _time = timestep_embedding(t, 64, &device); // [batch, 64]
//!     let _ = &condition; // [batch, 7]
//!     x_t.zeros_like()
//! };
//! let joints = sample_ddpm(&schedule, &mut predictor, [1, 3, 8, 42], &device, 0, &DdpmOptions::default())?;
//! assert_eq!(joints.dims(), [1, 3, 8, 42]);
//! # Ok::<(), macs_core::diffusion::DiffusionError>(())
//! ```

mod beta_schedule;
mod condition;
mod ddim;
mod ddpm;
mod embedding;
mod error;
mod forward;
mod guidance;
mod noise_source;
mod prediction;
mod predictor;
mod sampler;
mod schedule;
#[cfg(test)]
mod test_support;

pub use beta_schedule::BetaSchedule;
pub use condition::{
    CONDITION_DIM, REFERENCE_MASS_KG, condition_tensor, condition_vector, mass_feature,
    with_mass_gain, without_mass,
};
pub use ddim::{DdimOptions, ddim_timesteps, sample_ddim};
pub use ddpm::{DdpmOptions, DdpmVariance, sample_ddpm};
pub use embedding::timestep_embedding;
pub use error::DiffusionError;
pub use guidance::{GuidanceScale, Guided};
pub use noise_source::NoiseSource;
pub use prediction::Prediction;
pub use predictor::{ClipRange, NoisePredictor};
pub use sampler::Sampler;
pub use schedule::NoiseSchedule;
