//! Gaussian smoothing along time, which the paper applies to the hands for objects other than
//! the training spheres (σ = 3 frames).
//!
//! The paper smooths the vertices. Here the parameters they are skinned from are smoothed
//! instead, and the vertices skinned again: a game that plays the clip from its parameters
//! (`Motion::sample_at`, a glTF skeleton) then sees the very hands the contact measures and
//! the viewer see, not an unsmoothed fit beside smoothed meshes.

use glam::{DQuat, DVec3};
use macs_core::hand::{DOF_COUNT, HandParams, HandPose};

/// Smooths a hand's parameters over time with a Gaussian of `sigma_frames`, in place:
/// translations and joint angles as weighted means, rotations as the normalised weighted mean
/// of quaternions turned into one hemisphere (close to the spherical mean for the few degrees
/// a hand turns within 3σ).
///
/// The kernel is truncated at 3σ and renormalised near the clip's ends (the ends are not
/// padded), so a still hand stays exactly still and the clip keeps its length. Angles stay
/// within their limits, being weighted means of angles within them.
pub fn smooth_params(params: &mut [HandParams], sigma_frames: f64) {
    if sigma_frames.is_nan() || sigma_frames <= 0.0 || params.len() < 2 {
        return;
    }
    let original = params.to_vec();
    for (i, out) in params.iter_mut().enumerate() {
        let reference = original[i].rotation;
        let mut translation = DVec3::ZERO;
        let mut rotation = DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        let mut angles = [0.0; DOF_COUNT];
        let mut total = 0.0;
        for (j, weight) in gaussian_window(i, original.len(), sigma_frames) {
            let frame = &original[j];
            translation += frame.translation * weight;
            let q = frame.rotation;
            let aligned = if q.dot(reference) < 0.0 { -q } else { q };
            rotation += aligned * weight;
            for (sum, angle) in angles.iter_mut().zip(frame.pose.angles()) {
                *sum += angle * weight;
            }
            total += weight;
        }
        *out = HandParams {
            translation: translation / total,
            rotation: rotation.normalize(),
            pose: HandPose::clamped(angles.map(|a| a / total)),
        };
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
}
