//! Gaussian smoothing along time, which the paper applies to the hands and the object for
//! objects other than the training spheres (σ = 3 frames).
//!
//! The paper smooths the vertices. Here the parameters they are skinned from (the hands'
//! placements and joint angles, the object's pose) are smoothed instead, and the vertices
//! skinned again: a game that plays the clip from its parameters (`Motion::sample_at`, a glTF
//! skeleton) then sees the very hands the contact measures and the viewer see. Hands and
//! object go through one kernel, so a hand that carries the object stays on it: smoothing the
//! hands alone moved them off a thrown box by up to 87 mm and 18 mm into it.

use glam::{DQuat, DVec3};
use macs_core::hand::{DOF_COUNT, HandParams, HandPose};
use macs_core::rotation::RigidTransform;

/// Smooths a hand's parameters over time with a Gaussian of `sigma_frames`, in place:
/// translations and joint angles as weighted means, rotations as the normalised weighted mean
/// of quaternions turned into one hemisphere (close to the spherical mean for the few degrees
/// a hand turns within 3σ).
///
/// The kernel is truncated at 3σ and renormalised near the clip's ends (the ends are not
/// padded), so a still hand stays exactly still and the clip keeps its length. Angles stay
/// within their limits, being weighted means of angles within them.
pub fn smooth_params(params: &mut [HandParams], sigma_frames: f64) {
    smooth_each(params, sigma_frames, |original, i, window| {
        let mut placement = PlacementMean::around(original[i].rotation);
        let mut angles = [0.0; DOF_COUNT];
        for (j, weight) in window {
            let frame = &original[j];
            placement.add(frame.translation, frame.rotation, weight);
            for (sum, angle) in angles.iter_mut().zip(frame.pose.angles()) {
                *sum += angle * weight;
            }
        }
        let (translation, rotation) = placement.mean();
        HandParams {
            translation,
            rotation,
            pose: HandPose::clamped(angles.map(|a| a / placement.total)),
        }
    });
}

/// Smooths an object's poses over time exactly as [`smooth_params`] smooths a hand's
/// placement, so that hands and object smoothed together keep their relative placement.
pub fn smooth_poses(poses: &mut [RigidTransform], sigma_frames: f64) {
    smooth_each(poses, sigma_frames, |original, i, window| {
        let mut placement = PlacementMean::around(original[i].rotation);
        for (j, weight) in window {
            placement.add(original[j].translation, original[j].rotation, weight);
        }
        let (translation, rotation) = placement.mean();
        RigidTransform::new(rotation, translation)
    });
}

/// Replaces every item by `mean(original, i, window)`, the window being the frames within 3σ
/// of `i` with their Gaussian weights; nothing to do for a NaN, zero or negative σ or a single
/// frame.
fn smooth_each<T: Clone>(
    items: &mut [T],
    sigma_frames: f64,
    mean: impl Fn(&[T], usize, &mut dyn Iterator<Item = (usize, f64)>) -> T,
) {
    if sigma_frames.is_nan() || sigma_frames <= 0.0 || items.len() < 2 {
        return;
    }
    let original = items.to_vec();
    for (i, out) in items.iter_mut().enumerate() {
        *out = mean(
            &original,
            i,
            &mut gaussian_window(i, original.len(), sigma_frames),
        );
    }
}

/// A weighted mean of placements: translations averaged, quaternions summed in the hemisphere
/// of a reference rotation (a quaternion and its negation are one rotation) and normalised.
struct PlacementMean {
    reference: DQuat,
    translation: DVec3,
    rotation: DQuat,
    total: f64,
}

impl PlacementMean {
    fn around(reference: DQuat) -> Self {
        Self {
            reference,
            translation: DVec3::ZERO,
            rotation: DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0),
            total: 0.0,
        }
    }

    fn add(&mut self, translation: DVec3, rotation: DQuat, weight: f64) {
        let aligned = if rotation.dot(self.reference) < 0.0 {
            -rotation
        } else {
            rotation
        };
        self.translation += translation * weight;
        self.rotation += aligned * weight;
        self.total += weight;
    }

    fn mean(&self) -> (DVec3, DQuat) {
        (self.translation / self.total, self.rotation.normalize())
    }
}

/// The frames within 3σ of frame `i` of `count`, with their unnormalised Gaussian weights.
fn gaussian_window(
    i: usize,
    count: usize,
    sigma_frames: f64,
) -> impl Iterator<Item = (usize, f64)> {
    let radius = (3.0 * sigma_frames).ceil() as usize;
    let first = i.saturating_sub(radius);
    let last = (i + radius).min(count - 1);
    (first..=last).map(move |j| {
        let d = j as f64 - i as f64;
        (j, (-0.5 * (d / sigma_frames).powi(2)).exp())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(translation: DVec3, angle_rad: f64, joint_angle: f64) -> HandParams {
        let mut angles = [0.0; DOF_COUNT];
        angles[3] = joint_angle;
        HandParams {
            translation,
            rotation: DQuat::from_rotation_y(angle_rad),
            pose: HandPose::clamped(angles),
        }
    }

    #[test]
    fn keeps_still_hands_and_uniform_motion_and_damps_jitter() {
        let still = params(DVec3::ONE, 0.4, 0.3);
        let mut constant = vec![still; 20];
        smooth_params(&mut constant, 3.0);
        for p in &constant {
            assert!(p.translation.distance(DVec3::ONE) < 1e-12);
            assert!((p.rotation - still.rotation).length() < 1e-12);
            assert!((p.pose.angles()[3] - 0.3).abs() < 1e-12);
        }

        // A uniform motion (translation, turn, joint angle) is unchanged away from the ends:
        // the kernel is symmetric. A quaternion stored with the other sign counts the same.
        let mut line: Vec<HandParams> = (0..40)
            .map(|i| {
                let mut p = params(DVec3::X * i as f64, 0.01 * i as f64, 0.005 * i as f64);
                if i % 3 == 0 {
                    p.rotation = -p.rotation;
                }
                p
            })
            .collect();
        smooth_params(&mut line, 3.0);
        for (i, p) in line.iter().enumerate().skip(10).take(20) {
            assert!((p.translation.x - i as f64).abs() < 1e-9);
            let expected = DQuat::from_rotation_y(0.01 * i as f64);
            assert!(p.rotation.angle_between(expected) < 1e-6, "{i}");
            assert!((p.pose.angles()[3] - 0.005 * i as f64).abs() < 1e-9);
        }

        // Alternating jitter shrinks by orders of magnitude.
        let mut jitter: Vec<HandParams> = (0..40)
            .map(|i| {
                let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                params(DVec3::Y * 1e-3 * sign, 0.0, 0.0)
            })
            .collect();
        smooth_params(&mut jitter, 3.0);
        assert!(jitter[20].translation.y.abs() < 1e-6);
    }

    #[test]
    fn an_object_smoothed_with_its_hand_keeps_the_grip() {
        // A hand rigidly attached to an object that turns and accelerates: smoothed with one
        // kernel, the hand is still where the grip puts it on the smoothed object.
        let grip = RigidTransform::new(DQuat::from_rotation_x(0.3), DVec3::new(0.0, -0.05, 0.1));
        let mut poses: Vec<RigidTransform> = (0..30)
            .map(|i| {
                let t = i as f64 / 30.0;
                RigidTransform::new(
                    DQuat::from_rotation_y(2.0 * t * t),
                    DVec3::new(0.0, 1.0 + 0.5 * 9.81 * t * t, -0.35),
                )
            })
            .collect();
        let mut hands: Vec<HandParams> = poses
            .iter()
            .map(|pose| {
                let held = pose.compose(grip);
                HandParams {
                    translation: held.translation,
                    rotation: held.rotation,
                    pose: HandPose::clamped([0.0; DOF_COUNT]),
                }
            })
            .collect();
        let raw = poses.clone();
        smooth_poses(&mut poses, 3.0);
        smooth_params(&mut hands, 3.0);
        let moved = poses[15].translation.distance(raw[15].translation);
        assert!(moved > 1e-3, "the object itself is smoothed ({moved} m)");
        for (i, (pose, hand)) in poses.iter().zip(&hands).enumerate() {
            let held = pose.compose(grip);
            // Not exactly: the mean of the grip's turned 11 cm lever is shorter than the lever
            // turned by the mean rotation (the paper's vertex smoothing has the same chord).
            // Turning at 3–4 rad/s, that is 4.1 mm at most.
            let off = held.translation.distance(hand.translation);
            assert!(off < 4.5e-3, "frame {i}: {off} m");
            assert!(held.rotation.angle_between(hand.rotation) < 1e-6);
        }
        // Smoothed alone, the hand leaves the object that accelerates at 1 g by ½·g·σ² (4.8 cm).
        let alone = raw[15]
            .compose(grip)
            .translation
            .distance(hands[15].translation);
        assert!(alone > 4e-2, "{alone}");
    }
}
