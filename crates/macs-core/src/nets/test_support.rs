//! Tiny synthetic clips for the networks' tests, built in memory.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use glam::{DQuat, DVec3};
use ndarray::{Array2, Array3};

use crate::action::Action;
use crate::data::{Clip, TWO_HAND_KEYPOINTS, object_reference_vertices};
use crate::hand::KEYPOINT_COUNT;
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

/// [`tiny_clips`] with hands that differ per clip and move: each finger a chain of 3 cm bones
/// from its wrist that curls and uncurls over the clip, by an amount and phase of its own per
/// clip, wrists 8 cm + 1 cm per clip either side of the object.
pub(crate) fn tiny_hand_clips(count: usize, frames: usize) -> Vec<Clip> {
    tiny_clips(count, frames)
        .into_iter()
        .enumerate()
        .map(|(k, clip)| {
            let mut parts = clip.into_parts();
            parts.keypoints =
                Array3::from_shape_fn((frames, TWO_HAND_KEYPOINTS, 3), |(f, p, c)| {
                    let (hand, point) = (p / KEYPOINT_COUNT, p % KEYPOINT_COUNT);
                    hand_keypoint(k, f, frames, hand, point)[c] as f32
                });
            Clip::new(parts).unwrap()
        })
        .collect()
}

/// MediaPipe keypoint `point` of `hand` (0 left, 1 right) in frame `f` of tiny hand clip `k`,
/// relative to the object centre.
fn hand_keypoint(k: usize, f: usize, frames: usize, hand: usize, point: usize) -> DVec3 {
    let s = f as f64 / frames as f64;
    let side = if hand == 0 { -1.0 } else { 1.0 };
    let wrist = DVec3::new(
        side * (0.08 + 0.01 * k as f64),
        0.01 * (3.0 * s + k as f64).sin(),
        -0.02,
    );
    if point == 0 {
        return wrist;
    }
    let (digit, joint) = ((point - 1) / 4, (point - 1) % 4);
    let spread = (digit as f64 - 2.0) * 0.25;
    let curl = 0.3 + 0.3 * (std::f64::consts::TAU * s + k as f64 + side).sin();
    (0..=joint).fold(wrist, |p, n| {
        let bend = n as f64 * curl;
        let towards_object = DVec3::new(
            -side * bend.cos() * spread.cos(),
            -bend.sin(),
            bend.cos() * spread.sin(),
        );
        p + 0.03 * towards_object
    })
}

/// A clip (4 vertices per hand, the example's hands and spin) whose object centre moves
/// through `centres`, one per frame, with `mass_kg` and `action`: for paths and timings chosen
/// by a test.
pub(crate) fn clip_along(mass_kg: f64, action: Action, centres: &[DVec3]) -> Clip {
    let mut parts = Clip::example(centres.len(), 4).unwrap().into_parts();
    parts.info.mass_kg = mass_kg;
    parts.info.action = action;
    parts.object_translation =
        Array2::from_shape_fn((centres.len(), 3), |(f, c)| centres[f][c] as f32);
    Clip::new(parts).unwrap()
}

/// A baseline small enough to train in a test.
pub(crate) fn tiny_baseline(
    kind: crate::nets::BaselineKind,
    target: crate::nets::BaselineTarget,
) -> crate::nets::BaselineConfig {
    use crate::nets::{BaselineConfig, HandDataStats, TrajDataStats};
    BaselineConfig::new(
        kind,
        target,
        TrajDataStats::IDENTITY,
        HandDataStats::IDENTITY,
    )
    .with_base_channels(8)
    .with_latent_channels(4)
    .with_discriminator_channels(8)
    .with_reference_steps(50)
}

/// `run` inside a pool of `threads` workers: the networks split a batch into one part per
/// worker, so this is how a test sees a batch evaluated in parts.
pub(crate) fn on_threads<R: Send>(threads: usize, run: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
        .install(run)
}
