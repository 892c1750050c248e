//! HandDiff's objective, Eq. 9–14: L_simple + λ_geo(t)·(λ_rec L_rec + λ_vel L_vel +
//! λ_acc L_acc + λ_blen L_blen), the geometric terms on the x̂₀ of Eq. 7.
//!
//! Every term is a mean of squared errors over its elements, so the paper's weights
//! (supplementary C: 1, 5, 5, 10) compare terms of one scale. L_rec, L_vel and L_acc cover all
//! 126 keypoint channels, on positions and on their first and second differences along the
//! frames (shared with TrajDiff's loss). L_blen compares the 40 bone lengths per frame, 20 per
//! hand ([`hand_bones`]): the normalised tensor is the hands in uniformly scaled metres (see
//! [`HandDataStats`](super::HandDataStats)), so these are true lengths / scale and L_blen is
//! the error in metres² / scale². λ_geo weighs each batch item by its own step.

use burn::config::Config;
use burn::tensor::Tensor;

use super::loss_parts::loss_parts;
use super::motion_terms::{
    MotionTerms, check_loss_inputs, geo_weights, per_item_mse, point_distances,
};
use super::{HAND_CHANNELS, NetError};
use crate::data::TWO_HAND_KEYPOINTS;
use crate::hand::{KEYPOINT_COUNT, KEYPOINTS};

/// Bones per hand: one per keypoint but the wrist.
pub const BONES_PER_HAND: usize = KEYPOINT_COUNT - 1;

/// The 40 bones of both hands as (keypoint, parent keypoint) pairs in the 42-keypoint order,
/// left hand first, each hand's in keypoint order 1…20: wrist → thumb CMC → MCP → IP → tip and
/// wrist → MCP → PIP → DIP → tip of each finger (the MediaPipe hand tree).
///
/// Derived from the WebXR skeleton ([`Joint::parent`](crate::hand::Joint::parent)): a
/// keypoint's parent is its nearest ancestor joint that is a keypoint, which skips the finger
/// metacarpal joints MediaPipe does not track.
pub fn hand_bones() -> [(usize, usize); 2 * BONES_PER_HAND] {
    let one_hand = keypoint_parents();
    std::array::from_fn(|bone| {
        let (hand, child) = (bone / BONES_PER_HAND, bone % BONES_PER_HAND + 1);
        let offset = hand * KEYPOINT_COUNT;
        (offset + child, offset + one_hand[child])
    })
}

/// The parent keypoint of each of one hand's keypoints (the wrist's own index for the wrist).
fn keypoint_parents() -> [usize; KEYPOINT_COUNT] {
    std::array::from_fn(|k| {
        let mut joint = KEYPOINTS[k].parent();
        while let Some(j) = joint {
            if let Some(parent) = KEYPOINTS.iter().position(|&p| p == j) {
                return parent;
            }
            joint = j.parent();
        }
        k
    })
}

/// The weights inside λ_geo(·) of Eq. 10; the defaults are the paper's.
#[derive(Config, Debug)]
pub struct HandLossWeights {
    /// λ_rec, on positions.
    #[config(default = 1.0)]
    pub rec: f64,
    /// λ_vel, on first differences.
    #[config(default = 5.0)]
    pub vel: f64,
    /// λ_acc, on second differences.
    #[config(default = 5.0)]
    pub acc: f64,
    /// λ_blen, on bone lengths.
    #[config(default = 10.0)]
    pub blen: f64,
}

loss_parts! {
    /// The loss and its parts, each a one-element tensor; `total` is what to call `backward`
    /// on.
    ///
    /// The parts are batch means without λ_geo and without the λ weights, for logging.
    HandLoss,
    /// [`HandLoss`] read back to the host.
    HandLossValues,
    6 parts {
        /// The objective of Eq. 9.
        total,
        /// L_simple: MSE of ε̂ against ε (of x̂₀ against x₀ for an x₀-predicting model).
        simple,
        /// L_rec (Eq. 11): MSE of x̂₀.
        rec,
        /// L_vel (Eq. 12): MSE of the first frame differences of x̂₀.
        vel,
        /// L_acc (Eq. 13): MSE of the second frame differences of x̂₀.
        acc,
        /// L_blen (Eq. 14): MSE of the 40 bone lengths per frame.
        blen,
    }
}

/// Eq. 9 for a batch: `eps_hat`/`eps` the network output and its L_simple target (the noise,
/// or x₀ for a [`Prediction::Sample`](crate::diffusion::Prediction) model), `x0_hat`/`x0` the x̂₀ of
/// Eq. 7 and the clean normalised keypoints, all `[batch, 126, frames]`; `t` the 0-based step
/// of each item in a `steps`-step schedule.
///
/// # Errors
///
/// [`NetError::ShapeMismatch`] unless all four tensors are `[batch, 126, frames]` with
/// frames ≥ 3 (an acceleration needs three) and `t` has one entry per item.
pub fn hand_loss(
    eps_hat: Tensor<3>,
    eps: Tensor<3>,
    x0_hat: Tensor<3>,
    x0: Tensor<3>,
    t: &[usize],
    steps: usize,
    weights: &HandLossWeights,
) -> Result<HandLoss, NetError> {
    let expected = "[batch, 126, frames ≥ 3] for all four, and one step per item";
    check_loss_inputs([&eps_hat, &eps, &x0_hat, &x0], t, HAND_CHANNELS, expected)?;
    let simple = per_item_mse(eps_hat, eps); // [batch]
    let blen = per_item_mse(bone_lengths(x0_hat.clone()), bone_lengths(x0.clone())); // [batch]
    let MotionTerms { rec, vel, acc } = MotionTerms::new(x0_hat, x0); // [batch] each

    let lambda = geo_weights(t, steps, &simple); // [batch]
    let geometric = rec.clone() * weights.rec
        + vel.clone() * weights.vel
        + acc.clone() * weights.acc
        + blen.clone() * weights.blen; // [batch]
    let total = (simple.clone() + geometric * lambda).mean(); // [1]
    Ok(HandLoss {
        total,
        simple: simple.mean(),
        rec: rec.mean(),
        vel: vel.mean(),
        acc: acc.mean(),
        blen: blen.mean(),
    })
}

/// d_blen of Eq. 14: the lengths of the 40 [`hand_bones`] per frame,
/// `[batch, 126, frames] → [batch, 40, frames]`, in the tensor's units.
pub(crate) fn bone_lengths(x: Tensor<3>) -> Tensor<3> {
    let [batch, _, frames] = x.dims();
    let points = x.reshape([batch, TWO_HAND_KEYPOINTS, 3, frames]); // [batch, 42, 3, frames]
    point_distances(points, &hand_bones()) // [batch, 40, frames]
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::tensor::{Device, TensorData};

    use super::super::geo_weight;
    use super::*;
    use crate::diffusion::{NoiseSchedule, NoiseSource};

    fn loss_of(x0_hat: Tensor<3>, x0: Tensor<3>, t: &[usize]) -> HandLossValues {
        let eps = x0.zeros_like();
        hand_loss(eps.clone(), eps, x0_hat, x0, t, 50, &HandLossWeights::new())
            .unwrap()
            .values()
            .unwrap()
    }

    #[test]
    fn bones_follow_the_mediapipe_tree_in_both_hands() {
        let parents = [
            0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 10, 11, 0, 13, 14, 15, 0, 17, 18, 19,
        ];
        for (bone, (child, parent)) in hand_bones().into_iter().enumerate() {
            let (hand, k) = (bone / 20, bone % 20 + 1);
            assert_eq!(child, 21 * hand + k);
            assert_eq!(parent, 21 * hand + parents[k - 1], "bone {bone}");
        }
    }

    #[test]
    fn perfect_predictions_give_zero_parts_and_wrong_ones_do_not() {
        let device = Device::flex();
        let mut source = NoiseSource::new(4);
        let x0: Tensor<3> = source.gaussian([3, 126, 8], &device);
        let eps: Tensor<3> = source.gaussian([3, 126, 8], &device);
        let t = [0, 20, 49];
        let weights = HandLossWeights::new();
        let exact = hand_loss(
            eps.clone(),
            eps.clone(),
            x0.clone(),
            x0.clone(),
            &t,
            50,
            &weights,
        )
        .unwrap()
        .values()
        .unwrap();
        assert_eq!(
            exact,
            HandLossValues {
                total: 0.0,
                simple: 0.0,
                rec: 0.0,
                vel: 0.0,
                acc: 0.0,
                blen: 0.0,
            }
        );
        // Through Eq. 4 and Eq. 7, ε̂ = ε reproduces x₀ up to f32 rounding.
        let schedule = NoiseSchedule::linear(50).unwrap();
        let x_t = schedule.noise(x0.clone(), &t, eps.clone()).unwrap();
        let x0_hat = schedule.predict_x0(x_t, &t, eps.clone()).unwrap();
        let via = hand_loss(eps.clone(), eps, x0_hat, x0.clone(), &t, 50, &weights).unwrap();
        assert!(via.values().unwrap().total < 1e-9);
        // A wrong x̂₀ costs in every term, weighted by λ_geo of the item's step.
        let first = x0.narrow(0, 0, 1); // [1, 126, 8]
        let wrong = loss_of(first.clone() * 1.1, first, &[20]);
        assert!(wrong.rec > 1e-3 && wrong.vel > 1e-3 && wrong.acc > 1e-3 && wrong.blen > 1e-3);
        let geometric = wrong.rec + 5.0 * wrong.vel + 5.0 * wrong.acc + 10.0 * wrong.blen;
        let expected = geo_weight(20, 50) * geometric;
        assert!(
            (wrong.total - expected).abs() < 1e-5 * expected,
            "{wrong:?}"
        );
    }

    #[test]
    fn the_bone_term_matches_a_hand_computed_case() {
        let device = Device::flex();
        let frames = 3;
        // All keypoints at the origin, except the right wrist (keypoint 21) moved by
        // (0, 0.3, 0.4) in frame 1 of the prediction: its five bones (thumb CMC and the four
        // finger MCPs) are 0.5 long there instead of 0, up to the √ε of both.
        let x0: Tensor<3> = Tensor::zeros([1, 126, frames], &device);
        let mut moved = vec![0.0f32; 126 * frames];
        moved[(3 * 21 + 1) * frames + 1] = 0.3;
        moved[(3 * 21 + 2) * frames + 1] = 0.4;
        let x0_hat = Tensor::<3>::from_data(TensorData::new(moved, [1, 126, frames]), &device);
        let lengths = bone_lengths(x0_hat.clone())
            .into_data()
            .try_into_vec::<f32>()
            .unwrap();
        let long: Vec<usize> = (0..40 * frames).filter(|&i| lengths[i] > 0.1).collect();
        let expected: Vec<usize> = [20, 24, 28, 32, 36].map(|b| b * frames + 1).to_vec();
        assert_eq!(long, expected);

        let epsilon = f64::from(super::super::motion_terms::DISTANCE_EPSILON).sqrt();
        let bone = (0.25f64 + epsilon.powi(2)).sqrt() - epsilon;
        let blen = 5.0 * bone.powi(2) / (40.0 * frames as f64);
        let got = loss_of(x0_hat, x0.clone(), &[0]);
        assert!(
            (got.blen - blen).abs() < 1e-5 * blen,
            "{} vs {blen}",
            got.blen
        );
        assert_eq!(loss_of(x0.clone(), x0, &[0]).blen, 0.0);
    }

    #[test]
    fn bad_shapes_are_errors() {
        let device = Device::flex();
        let weights = HandLossWeights::new();
        let short: Tensor<3> = Tensor::zeros([1, 126, 2], &device);
        let error = hand_loss(
            short.clone(),
            short.clone(),
            short.clone(),
            short,
            &[0],
            50,
            &weights,
        )
        .unwrap_err();
        assert!(matches!(error, NetError::ShapeMismatch { .. }));
        let traj: Tensor<3> = Tensor::zeros([2, 21, 8], &device);
        let error = hand_loss(
            traj.clone(),
            traj.clone(),
            traj.clone(),
            traj,
            &[0, 1],
            50,
            &weights,
        )
        .unwrap_err();
        assert!(matches!(error, NetError::ShapeMismatch { .. }));
    }
}
