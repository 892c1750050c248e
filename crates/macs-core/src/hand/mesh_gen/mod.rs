//! The procedural rest mesh of the hand: surface nets over a signed distance function made of
//! tapered capsules, a palm slab, the thenar and the hypothenar.
//!
//! The mesh is the project's own (GHUM and MANO are not redistributable): about 1300 vertices,
//! closed, manifold, free of self-intersections and wound outward, in the hand frame of
//! [`crate::hand::anatomy`]. Its vertex order is part of the model's interface (see
//! [`try_build_rest_mesh`]).

mod rest_mesh;
mod sdf;
mod surface_nets;

pub use rest_mesh::{RestMeshError, build_rest_mesh, try_build_rest_mesh};
