//! Gaussian smoothing along time, which the paper applies to hand and object vertices for objects
//! other than the training spheres (σ = 3 frames).

use glam::DVec3;

/// Smooths each vertex's track over time with a Gaussian of `sigma_frames`, in place.
///
/// The kernel is truncated at 3σ and renormalised near the clip's ends (the ends are not
/// padded), so a static track stays exactly static and the clip keeps its length.
pub fn smooth_sequence(frames: &mut [Vec<DVec3>], sigma_frames: f64) {
    if sigma_frames.is_nan() || sigma_frames <= 0.0 || frames.len() < 2 {
        return;
    }
    let radius = (3.0 * sigma_frames).ceil() as isize;
    let kernel: Vec<f64> = (-radius..=radius)
        .map(|d| (-0.5 * (d as f64 / sigma_frames).powi(2)).exp())
        .collect();
    let original = frames.to_vec();
    let count = original.len() as isize;
    for (i, frame) in frames.iter_mut().enumerate() {
        for (v, out) in frame.iter_mut().enumerate() {
            let mut sum = DVec3::ZERO;
            let mut total = 0.0;
            for (k, weight) in kernel.iter().enumerate() {
                let j = i as isize + k as isize - radius;
                if (0..count).contains(&j) {
                    sum += original[j as usize][v] * *weight;
                    total += weight;
                }
            }
            *out = sum / total;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_constants_and_straight_lines_and_damps_jitter() {
        let mut constant = vec![vec![DVec3::ONE]; 20];
        smooth_sequence(&mut constant, 3.0);
        assert!(constant.iter().all(|f| f[0].distance(DVec3::ONE) < 1e-12));

        // A uniform motion is unchanged away from the ends (the kernel is symmetric).
        let mut line: Vec<Vec<DVec3>> = (0..40).map(|i| vec![DVec3::X * i as f64]).collect();
        smooth_sequence(&mut line, 3.0);
        for (i, f) in line.iter().enumerate().skip(10).take(20) {
            assert!((f[0].x - i as f64).abs() < 1e-9);
        }

        // Alternating jitter shrinks by orders of magnitude.
        let mut jitter: Vec<Vec<DVec3>> = (0..40)
            .map(|i| vec![DVec3::Y * if i % 2 == 0 { 1e-3 } else { -1e-3 }])
            .collect();
        smooth_sequence(&mut jitter, 3.0);
        assert!(jitter[20][0].y.abs() < 1e-6);
    }
}
