//! Tiny synthetic clips for the networks' tests, built in memory.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use glam::{DQuat, DVec3};
use ndarray::{Array2, Array3};

use crate::action::Action;
use crate::data::{Clip, object_reference_vertices};
use crate::rotation::Rotation6d;

/// The pose of clip `k` at frame `f`: a distinct sweep and spin per clip.
pub(crate) fn pose(k: usize, f: usize, frames: usize) -> (DQuat, DVec3) {
    let s = f as f64 / frames as f64;
    let spin = DQuat::from_axis_angle(
        DVec3::new(1.0, 2.0, k as f64).normalize(),
        1.5 * s + k as f64,
    );
    let centre = DVec3::new(
        0.3 * s - 0.1 * k as f64,
        0.8 + 0.2 * (3.0 * s + k as f64).sin(),
        0.05 * k as f64,
    );
    (spin, centre)
}

/// `count` clips of `frames` frames, each with its own mass, action, path and spin.
pub(crate) fn tiny_clips(count: usize, frames: usize) -> Vec<Clip> {
    (0..count)
        .map(|k| {
            let mut parts = Clip::example(frames, 4).unwrap().into_parts();
            parts.info.mass_kg = [0.175, 2.0, 3.6, 4.9][k % 4];
            parts.info.action = Action::ALL[k % Action::ALL.len()];
            let radius = parts.info.object_radius_m;
            let mut translation = Array2::zeros((frames, 3));
            let mut six = Array2::zeros((frames, 6));
            let mut vertices = Array3::zeros((frames, 6, 3));
            for f in 0..frames {
                let (rotation, centre) = pose(k, f, frames);
                let r6: [f32; 6] = Rotation6d::from_quat(rotation).as_array().map(|v| v as f32);
                for c in 0..3 {
                    translation[[f, c]] = centre[c] as f32;
                }
                for (c, &v) in r6.iter().enumerate() {
                    six[[f, c]] = v;
                }
                for (v, point) in object_reference_vertices(r6, radius).iter().enumerate() {
                    for c in 0..3 {
                        vertices[[f, v, c]] = point[c];
                    }
                }
            }
            parts.object_translation = translation;
            parts.object_rotation_6d = six;
            parts.object_reference_vertices = vertices;
            Clip::new(parts).unwrap()
        })
        .collect()
}
