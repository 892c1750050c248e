//! Files other tools open: [`MotionRecord`], the arrays of a [`Motion`](crate::Motion) in one
//! documented layout (`docs/formats.md`), written as JSON or NPZ.
//!
//! Both writers go through a temporary file renamed over the target, so a failed or
//! interrupted export never leaves half a file.

mod json;
mod npz;
mod record;

pub use record::{FORMAT_NAME, FORMAT_VERSION, HandRecord, MotionRecord};
