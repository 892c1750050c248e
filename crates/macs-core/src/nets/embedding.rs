//! [`StepConditionEmbedding`]: one vector per batch item that tells every residual block which
//! diffusion step it is at and what to generate (mass, action).
//!
//! The step goes through the sinusoidal encoding of [`timestep_embedding`] and a two-layer MLP
//! (Ho et al.); the 7-value condition c (log₁₀ mass, action one-hot) through one `Linear`; the
//! two are summed. It is computed once per forward pass and each block projects it to its own
//! width, so the conditioning costs two small matrix products per step, not per layer.

use super::activation::silu;
use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::{Device, Tensor};

use super::seeded::SeededInit;
use crate::diffusion::{CONDITION_DIM, timestep_embedding};

/// The step-and-condition embedding `e = MLP(sin(t)) + W c`, `[batch, dim]`.
#[derive(Module, Debug)]
pub struct StepConditionEmbedding {
    /// Width of the sinusoidal encoding fed to the MLP.
    sinusoid_dim: usize,
    /// First MLP layer, `sinusoid_dim → dim`.
    time_hidden: Linear,
    /// Second MLP layer, `dim → dim`.
    time_out: Linear,
    /// The condition's projection, `CONDITION_DIM → dim`.
    condition: Linear,
}

impl StepConditionEmbedding {
    /// Builds the layers with seeded weights (see [`SeededInit`]).
    pub(crate) fn new(
        sinusoid_dim: usize,
        dim: usize,
        init: &mut SeededInit,
        device: &Device,
    ) -> Self {
        Self {
            sinusoid_dim,
            time_hidden: init.linear(&LinearConfig::new(sinusoid_dim, dim), device),
            time_out: init.linear(&LinearConfig::new(dim, dim), device),
            condition: init.linear(&LinearConfig::new(CONDITION_DIM, dim), device),
        }
    }

    /// `[batch, dim]` embeddings of the 0-based steps `t` and the `[batch, 7]` conditions.
    pub fn forward(&self, t: &[usize], condition: Tensor<2>) -> Tensor<2> {
        let device = condition.device();
        let sinusoid = timestep_embedding(t, self.sinusoid_dim, &device); // [batch, sinusoid_dim]
        let hidden = silu(self.time_hidden.forward(sinusoid)); // [batch, dim]
        let time = self.time_out.forward(hidden); // [batch, dim]
        time + self.condition.forward(condition) // [batch, dim]
    }
}
