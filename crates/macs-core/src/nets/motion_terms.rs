//! The pieces the two diffusion objectives share (TrajDiff's Eq. 20, HandDiff's Eq. 9–14):
//! per-item squared errors, the position, velocity and acceleration terms on x̂₀, distances
//! between points of one frame, λ_geo per item, the input check and the read-back of the parts.
//!
//! Both networks lay their data out channels-first, `[batch, channels, frames]`, with points
//! as three consecutive channels (3k + c is coordinate c of point k), so one implementation
//! serves both: TrajDiff's 15 reference-vertex distances and HandDiff's 40 bone lengths are
//! [`point_distances`] over different pairs.

use burn::tensor::{Int, Tensor, TensorData};

use super::readback::scalars;
use super::{NetError, geo_weight};

/// Added under the square root of each distance: the gradient of √x is infinite at 0, which a
/// prediction with two coinciding points would otherwise hit.
pub(crate) const DISTANCE_EPSILON: f32 = 1e-8;

/// L_rec, L_vel and L_acc of one batch, each `[batch]`: mean squared errors of x̂₀ and of its
/// first and second differences along the frames (per frame, not per second: the paper's
/// weights were set for that).
#[derive(Debug, Clone)]
pub(crate) struct MotionTerms {
    /// Error of the positions.
    pub(crate) rec: Tensor<1>,
    /// Error of the first differences.
    pub(crate) vel: Tensor<1>,
    /// Error of the second differences.
    pub(crate) acc: Tensor<1>,
}

impl MotionTerms {
    /// The three terms of `x0_hat` against `x0`, both `[batch, channels, frames ≥ 3]`.
    pub(crate) fn new(x0_hat: Tensor<3>, x0: Tensor<3>) -> Self {
        let rec = per_item_mse(x0_hat.clone(), x0.clone()); // [batch]
        let (vel_hat, vel) = (difference(x0_hat), difference(x0)); // [batch, channels, frames − 1]
        let acc = per_item_mse(difference(vel_hat.clone()), difference(vel.clone())); // [batch]
        let vel = per_item_mse(vel_hat, vel); // [batch]
        Self { rec, vel, acc }
    }
}

/// Refuses a loss input unless `eps_hat`, `eps`, `x0_hat` and `x0` are all `[batch, channels,
/// frames]` with frames ≥ 3 (an acceleration needs three) and `t` has one step per item.
pub(crate) fn check_loss_inputs(
    tensors: [&Tensor<3>; 4],
    t: &[usize],
    channels: usize,
    expected: &'static str,
) -> Result<(), NetError> {
    let dims = tensors[3].dims();
    let [batch, got_channels, frames] = dims;
    if got_channels != channels
        || frames < 3
        || t.len() != batch
        || tensors.iter().any(|x| x.dims() != dims)
    {
        let got = vec![batch, got_channels, frames, t.len()];
        return Err(NetError::ShapeMismatch { expected, got });
    }
    Ok(())
}

/// λ_geo of each item's 0-based step `t` in a `steps`-step schedule, `[batch]`, on the device
/// of `like`.
pub(crate) fn geo_weights(t: &[usize], steps: usize, like: &Tensor<1>) -> Tensor<1> {
    let lambda: Vec<f32> = t.iter().map(|&t| geo_weight(t, steps) as f32).collect();
    Tensor::from_data(TensorData::new(lambda, [t.len()]), &like.device()) // [batch]
}

/// Mean squared difference per batch item, `[batch, …] → [batch]`.
pub(crate) fn per_item_mse<const D: usize>(a: Tensor<D>, b: Tensor<D>) -> Tensor<1> {
    let dims = a.dims();
    let batch = dims[0];
    let elements = dims.iter().skip(1).product::<usize>();
    let error = (a - b).square(); // [batch, …]
    let per_item: Tensor<2> = error.reshape([batch, elements]); // [batch, elements]
    per_item.mean_dim(1).reshape([batch]) // [batch]
}

/// First difference along the frames, `[batch, channels, frames] → [.., frames − 1]`.
pub(crate) fn difference(x: Tensor<3>) -> Tensor<3> {
    let frames = x.dims()[2];
    x.clone().narrow(2, 1, frames - 1) - x.narrow(2, 0, frames - 1) // [batch, channels, frames − 1]
}

/// The distance √(|a − b|² + ε) of each pair (a, b) of point indices per frame,
/// `[batch, points, 3, frames] → [batch, pairs, frames]`, pairs in the order given.
pub(crate) fn point_distances(points: Tensor<4>, pairs: &[(usize, usize)]) -> Tensor<3> {
    let [batch, _, _, frames] = points.dims();
    let device = points.device();
    let index = |pick: fn(&(usize, usize)) -> usize| {
        let values: Vec<i32> = pairs.iter().map(|p| pick(p) as i32).collect();
        Tensor::<1, Int>::from_ints(TensorData::new(values, [pairs.len()]), &device)
    };
    let first = points.clone().select(1, index(|p| p.0)); // [batch, pairs, 3, frames]
    let second = points.select(1, index(|p| p.1)); // [batch, pairs, 3, frames]
    let squared = (first - second).square().sum_dim(2); // [batch, pairs, 1, frames]
    (squared + DISTANCE_EPSILON)
        .sqrt()
        .reshape([batch, pairs.len(), frames]) // [batch, pairs, frames]
}

/// Reads one-element tensors (loss parts) back in one transfer, detached from the graph, as
/// an array to destructure.
///
/// # Errors
///
/// [`NetError::TensorData`] when the values cannot be read back.
pub(crate) fn read_values<const N: usize>(parts: [&Tensor<1>; N]) -> Result<[f64; N], NetError> {
    let values = scalars(&parts)?;
    Ok(std::array::from_fn(|i| {
        values.get(i).copied().unwrap_or(f64::NAN)
    }))
}
