//! RatioNet's objective, Eq. 25–26 with the paper's equal weights:
//! ‖r − r̂‖² + ‖r_vel − r̂_vel‖² + ‖r_acc − r̂_acc‖² + (Σr − 1)², per example, averaged over the
//! batch; vel and acc are the first and second differences along the frames.
//!
//! # Squared norms, not means
//!
//! Each term is the squared L2 norm over the frames that Eq. 25 writes, not a mean over them.
//! L_one is one number per example; with means, the three shape terms would be divided by
//! N ≈ 120 and L_one would outweigh them 120-fold, a weighting the paper's "same weights" does
//! not intend. As norms, a timing error δ per frame costs about N δ² in the shape terms and up
//! to (N δ)² in L_one when it accumulates along the path, which is the error that moves the
//! object off its target.

use burn::tensor::Tensor;

use super::NetError;
use super::readback::scalars;

/// The loss and its parts, each a one-element tensor; `total` is what to call `backward` on.
/// The parts are batch means of the per-example terms.
#[derive(Debug, Clone)]
pub struct RatioLoss {
    /// The objective of Eq. 25.
    pub total: Tensor<1>,
    /// ‖r − r̂‖².
    pub ratio: Tensor<1>,
    /// ‖r_vel − r̂_vel‖², on first differences.
    pub vel: Tensor<1>,
    /// ‖r_acc − r̂_acc‖², on second differences.
    pub acc: Tensor<1>,
    /// L_one of Eq. 26, (Σr − 1)².
    pub one: Tensor<1>,
}

/// [`RatioLoss`] read back to the host.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RatioLossValues {
    /// The objective of Eq. 25.
    pub total: f64,
    /// ‖r − r̂‖².
    pub ratio: f64,
    /// ‖r_vel − r̂_vel‖².
    pub vel: f64,
    /// ‖r_acc − r̂_acc‖².
    pub acc: f64,
    /// (Σr − 1)².
    pub one: f64,
}

impl RatioLoss {
    /// Reads all parts in one transfer.
    ///
    /// # Errors
    ///
    /// [`NetError::TensorData`] when the values cannot be read back.
    pub fn values(&self) -> Result<RatioLossValues, NetError> {
        let v = scalars(&[&self.total, &self.ratio, &self.vel, &self.acc, &self.one])?;
        Ok(RatioLossValues {
            total: v[0],
            ratio: v[1],
            vel: v[2],
            acc: v[3],
            one: v[4],
        })
    }
}

/// Eq. 25 for predicted ratios `r` and targets `r_hat`, both `[batch, frames]`.
///
/// # Errors
///
/// [`NetError::ShapeMismatch`] unless both are `[batch, frames ≥ 3]` (an acceleration needs
/// three frames).
pub fn ratio_loss(r: Tensor<2>, r_hat: Tensor<2>) -> Result<RatioLoss, NetError> {
    let [batch, frames] = r.dims();
    if r_hat.dims() != [batch, frames] || frames < 3 {
        let got = r_hat.dims().to_vec();
        let expected = "[batch, frames ≥ 3] for the ratios and their targets alike";
        return Err(NetError::ShapeMismatch { expected, got });
    }
    let one = (r.clone().sum_dim(1) - 1.0).square().reshape([batch]); // [batch]
    let (vel, vel_hat) = (frame_difference(r.clone()), frame_difference(r_hat.clone())); // [batch, frames − 1]
    let acc = squared_norm(frame_difference(vel.clone()) - frame_difference(vel_hat.clone())); // [batch]
    let vel = squared_norm(vel - vel_hat); // [batch]
    let ratio = squared_norm(r - r_hat); // [batch]
    let total = (ratio.clone() + vel.clone() + acc.clone() + one.clone()).mean(); // [1]
    Ok(RatioLoss {
        total,
        ratio: ratio.mean(),
        vel: vel.mean(),
        acc: acc.mean(),
        one: one.mean(),
    })
}

/// Σ over the frames of the squares, `[batch, frames] → [batch]`.
fn squared_norm(x: Tensor<2>) -> Tensor<1> {
    let batch = x.dims()[0];
    x.square().sum_dim(1).reshape([batch]) // [batch]
}

/// First difference along the frames, `[batch, frames] → [batch, frames − 1]`.
fn frame_difference(x: Tensor<2>) -> Tensor<2> {
    let frames = x.dims()[1];
    x.clone().narrow(1, 1, frames - 1) - x.narrow(1, 0, frames - 1) // [batch, frames − 1]
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::tensor::{Device, TensorData};

    use super::*;

    #[test]
    fn each_term_matches_a_hand_computed_value() {
        let device = Device::flex();
        let make = |v: Vec<f32>| Tensor::<2>::from_data(TensorData::new(v, [2, 4]), &device);
        let r = make(vec![0.1, 0.2, 0.3, 0.5, 0.0, 0.25, 0.25, 0.5]);
        let r_hat = make(vec![0.0, 0.2, 0.3, 0.5, 0.0, 0.25, 0.25, 0.5]);
        let v = ratio_loss(r, r_hat).unwrap().values().unwrap();
        // Item 0 is off by 0.1 in frame 0: error (0.1, 0, 0, 0), vel error (−0.1, 0, 0), acc
        // error (0.1, 0); it sums to 1.1. Item 1 is exact and sums to 1.
        let close = |a: f64, b: f64| (a - b).abs() < 1e-6;
        assert!(close(v.ratio, 0.01 / 2.0) && close(v.vel, 0.01 / 2.0));
        assert!(close(v.acc, 0.01 / 2.0) && close(v.one, 0.01 / 2.0));
        assert!(close(v.total, 0.02));
        let short = Tensor::<2>::zeros([2, 2], &device);
        assert!(ratio_loss(short.clone(), short).is_err());
        assert!(ratio_loss(make(vec![0.0; 8]), Tensor::zeros([2, 5], &device)).is_err());
    }
}
