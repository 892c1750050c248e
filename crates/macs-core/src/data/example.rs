//! A made-up but valid clip ([`Clip::example`](super::Clip::example)), and the tests that break
//! it one member at a time to see [`Clip::new`](super::Clip::new) refuse.

use ndarray::{Array1, Array2, Array3};

use super::check::object_reference_vertices;
use super::clip::{ClipInfo, ClipParts, TWO_HAND_KEYPOINTS};
use super::contacts::ContactMap;
use crate::action::Action;
use crate::hand::{DOF_COUNT, HandPose, KEYPOINT_COUNT, SHAPE_COUNT, Side};

/// The parts of the example clip: a 5 cm ball swinging sideways and spinning about Y, thrown
/// up during the middle third, held between two hands otherwise. Smooth functions of the frame
/// index, no randomness, so it is the same on every machine.
pub(crate) fn example_parts(frames: usize, vertex_count: usize) -> ClipParts {
    let info = ClipInfo {
        fps: 30.0,
        mass_kg: 0.175,
        action: Action::Throw,
        subject: 0,
        take: 0,
        seed: 7,
        object_radius_m: 0.05,
    };
    let t = |f: usize| f as f32 / info.fps as f32;
    let in_flight = Array1::from_shape_fn(frames, |f| 3 * f >= frames && 3 * f < 2 * frames);
    let object_rotation_6d = Array2::from_shape_fn((frames, 6), |(f, c)| {
        let (sin, cos) = (2.0 * t(f)).sin_cos();
        [cos, 0.0, -sin, 0.0, 1.0, 0.0][c]
    });
    let object_reference_vertices = Array3::from_shape_fn((frames, 6, 3), |(f, k, c)| {
        let six = std::array::from_fn(|i| object_rotation_6d[[f, i]]);
        object_reference_vertices(six, info.object_radius_m)[k][c]
    });
    // Each wrist sits 2 cm outside the ball on its side, bobbing a little.
    let wrist = |f: usize, hand: usize, c: usize| {
        let side = if hand == 0 { -1.0 } else { 1.0 };
        [side * 0.07, 0.01 * (3.0 * t(f)).sin(), -0.02][c]
    };
    let mut contacts = ContactMap::new(frames, vertex_count);
    for f in (0..frames).filter(|&f| !in_flight[f]) {
        for side in Side::BOTH {
            for v in (f % 5..vertex_count).step_by(5) {
                contacts.set(f, side, v, true);
            }
        }
    }
    ClipParts {
        info,
        keypoints: Array3::from_shape_fn((frames, TWO_HAND_KEYPOINTS, 3), |(f, k, c)| {
            let (hand, joint) = (k / KEYPOINT_COUNT, k % KEYPOINT_COUNT);
            wrist(f, hand, c) + [0.004, 0.003, 0.001][c] * joint as f32
        }),
        hand_translation: Array3::from_shape_fn((frames, 2, 3), |(f, h, c)| wrist(f, h, c)),
        hand_rotation_6d: Array3::from_shape_fn((frames, 2, 6), |(f, _, c)| {
            let (sin, cos) = (0.3 * (t(f)).sin()).sin_cos();
            [cos, sin, 0.0, -sin, cos, 0.0][c]
        }),
        hand_pose: Array3::from_shape_fn((frames, 2, DOF_COUNT), |(f, h, j)| {
            let wave = |j: usize| 0.3 * (f64::from(t(f)) + j as f64 + h as f64).sin();
            HandPose::clamped(std::array::from_fn(wave)).angles()[j] as f32
        }),
        hand_shape: Array2::from_shape_fn((2, SHAPE_COUNT), |(h, s)| 1.0 + 0.01 * (h + s) as f32),
        object_translation: Array2::from_shape_fn((frames, 3), |(f, c)| {
            [0.1 * t(f).sin(), 1.0 + 0.05 * t(f).cos(), 0.3][c]
        }),
        object_rotation_6d,
        object_reference_vertices,
        contacts,
        in_flight,
        support: Array1::from_shape_fn(frames, |f| 0.5 + 0.5 * t(f).sin()),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::super::{Clip, DataError};
    use super::*;

    /// `Clip::new` of the example after `edit`, expected to fail.
    fn refused(edit: impl FnOnce(&mut ClipParts)) -> DataError {
        let mut parts = example_parts(6, 13);
        edit(&mut parts);
        Clip::new(parts).expect_err("the edited clip should be refused")
    }

    #[test]
    fn the_example_is_valid_and_consistent() {
        let clip = Clip::example(9, 13).unwrap();
        assert_eq!((clip.frames(), clip.vertex_count()), (9, 13));
        assert_eq!(clip.duration_s(), 9.0 / 30.0);
        assert!(clip.in_flight()[4] && !clip.in_flight()[0]);
        assert_eq!(clip.contacts().count(4, Side::Left), 0);
        assert!(clip.contact(0, Side::Right, 0) && !clip.contact(0, Side::Right, 1));
        assert_eq!(
            clip.frame_keypoints(2)[0],
            [-0.07, clip.hand_translation()[[2, 0, 1]], -0.02]
        );
        let right: [f32; 4] = std::array::from_fn(|s| 1.0 + 0.01 * (1 + s) as f32);
        assert_eq!(clip.shape_of(Side::Right), right);
    }

    #[test]
    fn each_broken_member_is_named() {
        let cases: Vec<(&str, DataError)> = vec![
            ("mass_kg", refused(|p| p.info.mass_kg = 0.0)),
            ("mass_kg", refused(|p| p.info.mass_kg = f64::NAN)),
            ("fps", refused(|p| p.info.fps = -30.0)),
            (
                "object_radius_m",
                refused(|p| p.info.object_radius_m = f64::INFINITY),
            ),
            (
                "keypoints",
                refused(|p| p.keypoints = Array3::zeros((6, 21, 3))),
            ),
            ("keypoints", refused(|p| p.keypoints[[3, 5, 1]] = f32::NAN)),
            (
                "hand_pose",
                refused(|p| p.hand_pose = Array3::zeros((6, 2, 22))),
            ),
            ("hand_pose", refused(|p| p.hand_pose[[2, 1, 7]] = 4.0)),
            ("hand_shape", refused(|p| p.hand_shape[[0, 0]] = 2.0)),
            (
                "hand_translation",
                refused(|p| p.hand_translation = Array3::zeros((5, 2, 3))),
            ),
            ("support", refused(|p| p.support[2] = 1.5)),
            (
                "in_flight",
                refused(|p| p.in_flight = Array1::from_elem(7, false)),
            ),
            ("contacts", refused(|p| p.contacts = ContactMap::new(5, 13))),
            (
                "vertex_count",
                refused(|p| p.contacts = ContactMap::new(6, 0)),
            ),
            (
                "hand_rotation_6d",
                refused(|p| p.hand_rotation_6d[[1, 1, 4]] = 0.5),
            ),
            (
                "object_rotation_6d",
                refused(|p| p.object_rotation_6d[[0, 0]] = 2.0),
            ),
            (
                "object_reference_vertices",
                refused(|p| {
                    p.object_reference_vertices[[2, 3, 1]] += 0.01;
                }),
            ),
        ];
        for (member, error) in cases {
            let named = match &error {
                DataError::BadValue { member, .. }
                | DataError::ShapeMismatch { member, .. }
                | DataError::NonFinite { member, .. } => *member,
                other => panic!("unexpected error kind {other:?}"),
            };
            assert_eq!(named, member, "{error}");
        }
        let nan = refused(|p| p.keypoints[[3, 5, 1]] = f32::NAN);
        assert!(matches!(nan, DataError::NonFinite { index, .. } if index == [3, 5, 1]));
    }

    #[test]
    fn non_standard_layouts_are_normalised() {
        let mut parts = example_parts(4, 8);
        let transposed = parts
            .object_translation
            .t()
            .as_standard_layout()
            .into_owned();
        parts.object_translation = transposed.reversed_axes();
        assert!(!parts.object_translation.is_standard_layout());
        let clip = Clip::new(parts.clone()).unwrap();
        assert!(clip.object_translation().is_standard_layout());
        assert_eq!(clip.object_translation(), parts.object_translation);
    }
}
