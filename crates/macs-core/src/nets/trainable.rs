//! [`Trainable`]: what the training loop ([`crate::training`]) needs from each network, so that
//! one loop with one checkpoint format, one data order and one log trains all four.
//!
//! A `Trainable` owns its prepared training examples and its config; the loop owns the
//! optimiser, the step counter, the data order and the files. Every random draw of a step comes
//! from the [`NoiseSource`] the loop hands in (seeded from the run's seed and the step index),
//! so a run resumed from a checkpoint repeats the uninterrupted run's losses exactly.

use burn::module::Module;
use burn::optim::ModuleOptimizer;
use burn::tensor::Device;
use serde::Serialize;

use super::{NetError, NetworkConfig};
use crate::diffusion::NoiseSource;

/// One network's training: its examples, how to build the model, and one optimiser step.
pub trait Trainable {
    /// The network (built on an autodiff device while training).
    type Model: Module;

    /// What defines the model besides its weights.
    type Config: NetworkConfig + Serialize;

    /// Short name, used for the output folder and in messages (`"traj"`, `"hand"` …).
    fn name(&self) -> &'static str;

    /// Labels of the numbers [`Trainable::step`] returns, in order; the first is the objective
    /// that is minimised, the others are its parts for the log.
    fn loss_names(&self) -> &'static [&'static str];

    /// How many training examples there are; batches are lists of indices below this.
    fn examples(&self) -> usize;

    /// The config the model is trained with. The loop checks it before building a model (so
    /// training refuses, with loading's words, any config loading would refuse, instead of
    /// panicking in a layer's constructor or failing hours later), writes it beside the
    /// weights as JSON, and compares that JSON when a run resumes, so a checkpoint never
    /// continues another model.
    fn config(&self) -> &Self::Config;

    /// The loss weights, for a network whose config does not hold them (TrajDiff's and
    /// HandDiff's λ, which the Table 3 ablations change): the checkpoint and `run.json` record
    /// them, and a resume under other weights is refused, as one under another config is.
    /// `None` (the default) where the config says it all.
    fn loss_weights(&self) -> Option<serde_json::Value> {
        None
    }

    /// The model with its seeded initial weights, on `device`.
    fn init(&self, device: &Device) -> Self::Model;

    /// One optimiser step at `learning_rate` on the examples `batch`, with every random draw
    /// (diffusion steps, noise) taken from `noise`; returns the updated model and the losses
    /// before the step, labelled by [`Trainable::loss_names`].
    ///
    /// # Errors
    ///
    /// Whatever the network's batching or loss refuses, as a [`NetError`].
    fn step(
        &self,
        model: Self::Model,
        optimizer: &mut ModuleOptimizer,
        batch: &[usize],
        noise: &mut NoiseSource,
        learning_rate: f64,
        device: &Device,
    ) -> Result<(Self::Model, Vec<f64>), NetError>;
}
