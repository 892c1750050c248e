//! [`timestep_embedding`]: the sinusoidal encoding of the diffusion step that the networks are
//! conditioned on (Ho et al. 2020, after the transformer's position encoding).

use burn::tensor::{Device, Tensor, TensorData};

/// The longest period of the encoding, in steps: the lowest frequency is 1/10 000, as in the
/// transformer. Far above any T used here (150, 300), so no two steps share an encoding.
const MAX_PERIOD: f64 = 10_000.0;

/// `[batch, dim]` encodings of the 0-based steps `t`: row b is
/// [sin(t_b ω_0), …, sin(t_b ω_{h−1}), cos(t_b ω_0), …, cos(t_b ω_{h−1})] with h = ⌊dim/2⌋ and
/// ω_k = 10 000^(−k/h), plus a zero column when `dim` is odd.
///
/// Frequencies spread geometrically from 1 (neighbouring steps differ clearly) to 1/10 000
/// (smooth over the whole chain), so a small MLP on top can read both the exact step and its
/// coarse position. Computed on the host in `f64`, where t·ω is exact enough, then sent as one
/// tensor in the device's default float dtype. `dim` = 0 gives a `[batch, 0]` tensor.
///
/// # Example
///
/// ```
/// use burn::tensor::Device;
/// use macs_core::diffusion::timestep_embedding;
///
/// let embedding = timestep_embedding(&[0, 149], 64, &Device::flex());
/// assert_eq!(embedding.dims(), [2, 64]);
/// ```
pub fn timestep_embedding(t: &[usize], dim: usize, device: &Device) -> Tensor<2> {
    let half = dim / 2;
    let frequencies: Vec<f64> = (0..half)
        .map(|k| (-MAX_PERIOD.ln() * k as f64 / half as f64).exp())
        .collect();
    let mut values = Vec::with_capacity(t.len() * dim);
    for &step in t {
        let step = step as f64;
        values.extend(frequencies.iter().map(|w| (step * w).sin() as f32));
        values.extend(frequencies.iter().map(|w| (step * w).cos() as f32));
        if dim % 2 == 1 {
            values.push(0.0);
        }
    }
    Tensor::from_data(TensorData::new(values, [t.len(), dim]), device)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn rows(t: &[usize], dim: usize) -> Vec<Vec<f32>> {
        let embedding = timestep_embedding(t, dim, &Device::flex());
        assert_eq!(embedding.dims(), [t.len(), dim]);
        let values = embedding.into_data().try_into_vec::<f32>().unwrap();
        values.chunks(dim).map(<[f32]>::to_vec).collect()
    }

    #[test]
    fn embedding_has_the_shape_and_the_closed_form() {
        let rows = rows(&[0, 1, 7], 8);
        // t = 0: all sines 0, all cosines 1.
        assert_eq!(rows[0], vec![0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0]);
        // The first frequency is 1: sin(1), cos(1); the others 10^(−4k/4).
        assert!((rows[1][0] - 1f32.sin()).abs() < 1e-6);
        assert!((rows[1][4] - 1f32.cos()).abs() < 1e-6);
        assert!((rows[2][1] - (7.0f64 * 0.1).sin() as f32).abs() < 1e-6);
        assert!((rows[2][7] - (7.0f64 * 1e-3).cos() as f32).abs() < 1e-6);
        for row in &rows {
            assert!(row.iter().all(|v| (-1.0..=1.0).contains(v)));
        }
    }

    #[test]
    fn different_steps_give_different_rows() {
        let t: Vec<usize> = (0..300).collect();
        let rows = rows(&t, 32);
        for a in 0..t.len() {
            for b in a + 1..t.len() {
                let distance: f32 = rows[a]
                    .iter()
                    .zip(&rows[b])
                    .map(|(x, y)| (x - y).powi(2))
                    .sum();
                assert!(distance > 1e-6, "steps {a} and {b} collide");
            }
        }
    }

    #[test]
    fn odd_and_empty_sizes_are_handled() {
        let odd = rows(&[3, 4], 5);
        assert!(odd.iter().all(|row| row[4] == 0.0));
        assert_eq!(rows(&[], 6).len(), 0);
    }
}
