//! The dataset file format: one NPZ file per captured take ([`Clip`]), and a `manifest.json`
//! ([`Manifest`]) that lists the takes of a dataset directory ([`Dataset`]).
//!
//! The format is the contract between whatever makes motion data (the procedural generator,
//! or a converter from a real capture system) and everything that learns from it, so it is
//! plain NumPy: one `.npy` member per field, readable with `numpy.load` and writable with
//! `numpy.savez`. `docs/dataset.md` ("File format") lists every member with its dtype, shape,
//! units and frame conventions.
//!
//! Everything is validated on the way in, in memory ([`Clip::new`]) and from disk
//! ([`Clip::read_npz`], [`Dataset::load`]); a bad file is a [`DataError`] naming the file and
//! the member, never a panic. Writes are atomic and byte-deterministic.

mod check;
mod clip;
mod contacts;
mod dataset;
mod error;
mod example;
mod manifest;
mod npz_header;
mod npz_read;
mod npz_write;

pub use check::{LIMIT_TOLERANCE, ROTATION_TOLERANCE, object_reference_vertices};
pub use clip::{Clip, ClipInfo, ClipParts, TWO_HAND_KEYPOINTS};
pub use contacts::{ContactMap, packed_width};
pub use dataset::Dataset;
pub use error::DataError;
pub use manifest::{
    ClipEntry, MANIFEST_FILE, MANIFEST_FORMAT, MANIFEST_VERSION, Manifest, Split, SubjectEntry,
};
pub use npz_header::check_declared_sizes;
pub use npz_write::{FORMAT_VERSION, Npy, encode_npz};

/// Frames per second of the procedural dataset.
pub const DEFAULT_FPS: f64 = 30.0;
/// Frames per clip of the procedural dataset (four seconds at [`DEFAULT_FPS`]).
pub const DEFAULT_FRAMES: usize = 120;
/// Distance from a hand vertex to the object surface under which the vertex counts as a
/// contact, in metres.
pub const CONTACT_THRESHOLD_M: f64 = 0.005;
