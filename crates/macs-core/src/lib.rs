//! The MACS model: rotations, the articulated hand, object geometry and nearest-point queries,
//! the clips and their batches, diffusion, the four networks and their training, the metrics,
//! and the exports.
//!
//! Everything here is deterministic and free of global state. Geometry is `f64` so that analytic
//! Jacobians and exact nearest-point queries can be checked to tight tolerances; the networks
//! work in `f32`.
#![warn(missing_docs)]

pub mod action;
pub mod bvh;
pub mod data;
pub mod diffusion;
pub mod export;
mod gltf_guard;
pub mod hand;
pub mod mesh;
pub mod metrics;
pub mod nets;
pub mod object;
pub mod rotation;
pub mod seed;
pub mod shading;
pub mod training;

pub use burn;
pub use glam;
