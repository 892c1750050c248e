//! Files other tools open: [`MotionRecord`], the arrays of a [`Motion`](crate::Motion) in one
//! documented layout (`docs/formats.md`), written as JSON or NPZ; and [`write_glb`], the clip as
//! an animated glTF scene for Blender, three.js or a game engine.
//!
//! Every writer goes through a temporary file renamed over the target, so a failed or
//! interrupted export never leaves half a file.

mod glb;
mod json;
mod npz;
mod record;
mod rotation_track;

pub use glb::{motion_to_glb, write_glb};
pub use record::{
    FORMAT_NAME, FORMAT_VERSION, HandRecord, MotionRecord, QUATERNION_LENGTH_TOLERANCE,
};
