//! A small hand-built [`Motion`] for the facade's unit tests: no networks, no fit.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use macs_core::action::Action;
use macs_core::glam::{DQuat, DVec3};
use macs_core::hand::{HandParams, HandPose, KEYPOINT_COUNT};
use macs_core::object::Object;
use macs_core::rotation::RigidTransform;
use macs_fit::{FittedFrame, FrameDiagnostics};

use crate::{Motion, Request};

/// `frames` frames of a 1 kg sphere rising 1 cm a frame while turning about Y, the hands
/// beside it closing from rest, `vertices` contact probabilities per hand.
pub(crate) fn tiny_motion(frames: usize, vertices: usize) -> Motion {
    let object_poses: Vec<RigidTransform> = (0..frames)
        .map(|f| {
            RigidTransform::new(
                DQuat::from_rotation_y(0.1 * f as f64),
                DVec3::new(0.0, 1.0 + 0.01 * f as f64, -0.3),
            )
        })
        .collect();
    let hand = |f: usize, side: usize| {
        let x = if side == 0 { -0.15 } else { 0.15 };
        let angles = HandPose::fist()
            .angles()
            .map(|a| a * f as f64 / frames as f64);
        HandParams {
            translation: object_poses[f].translation + DVec3::new(x, 0.0, 0.02 * f as f64),
            rotation: DQuat::from_rotation_z(0.05 * f as f64 * (side as f64 - 0.5)),
            pose: HandPose::clamped(angles),
        }
    };
    let diagnostics = |f: usize, side: usize| FrameDiagnostics {
        keypoint_error_mm: 1.0 + f as f64 + side as f64,
        max_penetration_mm: 0.5 * f as f64,
        contact_distance_mm: 0.0,
        iterations: 3,
        converged: true,
        cost: 1.0,
    };
    Motion {
        request: Request {
            seed: 7,
            ..Request::new(1.0, Action::Lift)
        },
        fps: 30.0,
        object: Object::sphere(0.1, 1.0).unwrap(),
        keypoints: (0..frames)
            .map(|f| {
                std::array::from_fn(|side| {
                    std::array::from_fn(|j| {
                        object_poses[f].translation
                            + DVec3::new(
                                side as f64,
                                j as f64 / KEYPOINT_COUNT as f64,
                                0.001 * f as f64,
                            )
                    })
                })
            })
            .collect(),
        contacts: (0..frames)
            .map(|f| {
                std::array::from_fn(|side| {
                    (0..vertices)
                        .map(|v| ((f + v + side) % 4) as f32 / 4.0)
                        .collect()
                })
            })
            .collect(),
        hands: (0..frames)
            .map(|f| FittedFrame {
                params: [hand(f, 0), hand(f, 1)],
                vertices: [Vec::new(), Vec::new()],
                diagnostics: [diagnostics(f, 0), diagnostics(f, 1)],
            })
            .collect(),
        object_poses,
        warnings: vec!["a test".into()],
        timings: Default::default(),
    }
}
