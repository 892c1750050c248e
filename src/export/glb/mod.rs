//! The binary glTF (`.glb`) form of a [`Motion`](crate::Motion): both hands as skinned meshes
//! on the WebXR skeleton and the object as a rigid mesh, with one animation clip, so that
//! Blender, three.js or a game engine plays a synthesized clip without knowing anything about
//! MACS.
//!
//! The layout is documented on [`motion_to_glb`], where rustdoc shows it.

mod container;
mod document;
mod mesh;
mod scene;
#[cfg(test)]
mod tests;

pub use document::{motion_to_glb, write_glb};
