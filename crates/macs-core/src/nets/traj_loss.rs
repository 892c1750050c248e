//! TrajDiff's objective, Eq. 20: L_simple + λ_geo(t)·(λ_rec L_rec + λ_vel L_vel + λ_acc L_acc
//! + λ_ref L_ref), the geometric terms on x̂₀ of Eq. 7.
//!
//! Every term is a mean of squared errors over its elements, so the weights of the paper
//! (supplementary C: 1, 5, 5, 1) compare terms of one scale. L_rec, L_vel and L_acc cover all
//! 21 channels, on positions and on their first and second differences along the frames (per
//! frame, not per second: the weights were set for that). L_ref (Eq. 21) is the error of the
//! reference vertices plus the error of their 15 pairwise distances per frame; the vertex block
//! of the normalised tensor is the object in uniformly scaled metres (see
//! [`TrajDataStats`](super::TrajDataStats)), so those distances are true distances / scale.
//! λ_geo weighs each batch item by its own step.

use burn::config::Config;
use burn::tensor::Tensor;

use super::loss_parts::loss_parts;
use super::motion_terms::{
    MotionTerms, check_loss_inputs, geo_weights, per_item_mse, point_distances,
};
use super::{NetError, TRAJ_CHANNELS};

/// The weights inside λ_geo(·) of Eq. 20; the defaults are the paper's.
#[derive(Config, Debug)]
pub struct TrajLossWeights {
    /// λ_rec, on positions.
    #[config(default = 1.0)]
    pub rec: f64,
    /// λ_vel, on first differences.
    #[config(default = 5.0)]
    pub vel: f64,
    /// λ_acc, on second differences.
    #[config(default = 5.0)]
    pub acc: f64,
    /// λ_ref, on the reference vertices and their distances.
    #[config(default = 1.0)]
    pub reference: f64,
}

/// λ_geo = 10 / exp(10 t / T) (supplementary Eq. 27) for the 0-based step `t` of a `steps`-step
/// schedule; the paper's 1-based t is `t + 1`. Large near the data (10 at t → 0), negligible
/// in the noisy half, where x̂₀ is a poor guess anyway.
pub fn geo_weight(t: usize, steps: usize) -> f64 {
    10.0 / (10.0 * (t + 1) as f64 / steps.max(1) as f64).exp()
}

loss_parts! {
    /// The loss and its parts, each a one-element tensor; `total` is what to call `backward`
    /// on.
    ///
    /// The parts are batch means without λ_geo and without the λ weights, for logging.
    TrajLoss,
    /// [`TrajLoss`] read back to the host.
    TrajLossValues,
    7 parts {
        /// The objective of Eq. 20.
        total,
        /// L_simple: MSE of ε̂ against ε (of x̂₀ against x₀ for an x₀-predicting model).
        simple,
        /// L_rec: MSE of x̂₀.
        rec,
        /// L_vel: MSE of the first frame differences of x̂₀.
        vel,
        /// L_acc: MSE of the second frame differences of x̂₀.
        acc,
        /// First term of L_ref: MSE of the reference vertices.
        ref_position,
        /// Second term of L_ref: MSE of the 15 pairwise vertex distances per frame.
        ref_distance,
    }
}

/// Eq. 20 for a batch: `eps_hat`/`eps` the network output and its L_simple target (the
/// noise, or x₀ for a [`Prediction::Sample`](crate::diffusion::Prediction) model), `x0_hat`/`x0` the x̂₀ of
/// Eq. 7 and the clean normalised trajectories, all `[batch, 21, frames]`; `t` the 0-based
/// step of each item in a `steps`-step schedule.
///
/// # Errors
///
/// [`NetError::ShapeMismatch`] unless all four tensors are `[batch, 21, frames]` with
/// frames ≥ 3 (an acceleration needs three) and `t` has one entry per item.
pub fn traj_loss(
    eps_hat: Tensor<3>,
    eps: Tensor<3>,
    x0_hat: Tensor<3>,
    x0: Tensor<3>,
    t: &[usize],
    steps: usize,
    weights: &TrajLossWeights,
) -> Result<TrajLoss, NetError> {
    let expected = "[batch, 21, frames ≥ 3] for all four, and one step per item";
    check_loss_inputs([&eps_hat, &eps, &x0_hat, &x0], t, TRAJ_CHANNELS, expected)?;
    let simple = per_item_mse(eps_hat, eps); // [batch]
    let vertices_hat = reference_vertices(x0_hat.clone()); // [batch, 6, 3, frames]
    let vertices = reference_vertices(x0.clone()); // [batch, 6, 3, frames]
    let MotionTerms { rec, vel, acc } = MotionTerms::new(x0_hat, x0); // [batch] each
    let ref_position = per_item_mse(vertices_hat.clone(), vertices.clone()); // [batch]
    let ref_distance = per_item_mse(pair_distances(vertices_hat), pair_distances(vertices)); // [batch]

    let lambda = geo_weights(t, steps, &simple); // [batch]
    let geometric = rec.clone() * weights.rec
        + vel.clone() * weights.vel
        + acc.clone() * weights.acc
        + (ref_position.clone() + ref_distance.clone()) * weights.reference; // [batch]
    let total = (simple.clone() + geometric * lambda).mean(); // [1]
    Ok(TrajLoss {
        total,
        simple: simple.mean(),
        rec: rec.mean(),
        vel: vel.mean(),
        acc: acc.mean(),
        ref_position: ref_position.mean(),
        ref_distance: ref_distance.mean(),
    })
}

/// The reference-vertex block, `[batch, 21, frames] → [batch, 6, 3, frames]`.
fn reference_vertices(x: Tensor<3>) -> Tensor<4> {
    let [batch, _, frames] = x.dims();
    x.narrow(1, 3, 18).reshape([batch, 6, 3, frames]) // [batch, 6, 3, frames]
}

/// The 15 distances between the 6 vertices per frame, `[batch, 6, 3, frames] →
/// [batch, 15, frames]`, pairs (i, j) with i < j in lexicographic order.
pub(crate) fn pair_distances(vertices: Tensor<4>) -> Tensor<3> {
    let pairs: Vec<(usize, usize)> = (0..6)
        .flat_map(|i| (i + 1..6).map(move |j| (i, j)))
        .collect();
    point_distances(vertices, &pairs) // [batch, 15, frames]
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::tensor::{Device, TensorData};
    use glam::{DQuat, DVec3};

    use super::*;
    use crate::diffusion::{NoiseSchedule, NoiseSource};

    fn loss_of(
        eps_hat: Tensor<3>,
        eps: Tensor<3>,
        x0_hat: Tensor<3>,
        x0: Tensor<3>,
        t: &[usize],
    ) -> TrajLossValues {
        traj_loss(eps_hat, eps, x0_hat, x0, t, 50, &TrajLossWeights::new())
            .unwrap()
            .values()
            .unwrap()
    }

    #[test]
    fn perfect_predictions_give_zero_parts() {
        let device = Device::flex();
        let mut source = NoiseSource::new(4);
        let x0: Tensor<3> = source.gaussian([4, 21, 16], &device);
        let eps: Tensor<3> = source.gaussian([4, 21, 16], &device);
        let t = [0, 10, 25, 49];
        let exact = loss_of(eps.clone(), eps.clone(), x0.clone(), x0.clone(), &t);
        assert_eq!(exact.to_array(), [0.0; 7]);
        // Through Eq. 4 and Eq. 7, ε̂ = ε reproduces x₀ up to f32 rounding.
        let schedule = NoiseSchedule::linear(50).unwrap();
        let x_t = schedule.noise(x0.clone(), &t, eps.clone()).unwrap();
        let x0_hat = schedule.predict_x0(x_t, &t, eps.clone()).unwrap();
        let via = loss_of(eps.clone(), eps, x0_hat, x0.clone(), &t);
        assert!(via.total < 1e-9, "{via:?}");
        // And a wrong prediction is not free.
        let wrong = loss_of(x0.clone(), x0.clone() * 0.5, x0.clone() * 1.1, x0, &t);
        assert!(wrong.simple > 0.1 && wrong.rec > 1e-3 && wrong.ref_distance > 1e-4);
    }

    /// The log's columns, the array the loop backpropagates and logs, and the fields agree.
    #[test]
    fn the_parts_keep_one_order_in_names_arrays_and_fields() {
        let values = TrajLossValues::from([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        assert_eq!(
            (values.total, values.vel, values.ref_distance),
            (1.0, 4.0, 7.0)
        );
        assert_eq!(values.to_array(), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        assert_eq!(TrajLossValues::NAMES[0], "total");
        assert_eq!(TrajLossValues::NAMES[3], "vel");
        assert_eq!(TrajLossValues::NAMES[6], "ref_distance");
        let device = Device::flex();
        let part = |v: f32| Tensor::<1>::from_data(TensorData::new(vec![v], [1]), &device);
        let loss = TrajLoss {
            total: part(1.0),
            simple: part(2.0),
            rec: part(3.0),
            vel: part(4.0),
            acc: part(5.0),
            ref_position: part(6.0),
            ref_distance: part(7.0),
        };
        assert_eq!(loss.values().unwrap(), values);
    }

    #[test]
    fn geo_weight_is_ten_over_exp_of_ten_t_over_steps() {
        let steps = 300;
        for t in [1usize, 2, 30, 150, 300] {
            let paper = 10.0 / (10.0 * t as f64 / steps as f64).exp();
            assert!((geo_weight(t - 1, steps) - paper).abs() < 1e-12);
        }
        assert!(geo_weight(0, steps) > 9.6 && geo_weight(299, steps) < 5e-4);
    }

    #[test]
    fn the_total_weighs_each_item_by_its_own_step() {
        let device = Device::flex();
        let mut source = NoiseSource::new(6);
        let x0: Tensor<3> = source.gaussian([2, 21, 8], &device);
        let x0_hat = x0.clone() + source.gaussian([2, 21, 8], &device).mul_scalar(0.1);
        let eps: Tensor<3> = source.gaussian([2, 21, 8], &device);
        let weights = TrajLossWeights::new();
        let item = |b: usize, t: usize| {
            let pick = |x: &Tensor<3>| x.clone().narrow(0, b, 1);
            let loss = traj_loss(
                pick(&eps),
                pick(&eps),
                pick(&x0_hat),
                pick(&x0),
                &[t],
                50,
                &weights,
            )
            .unwrap();
            loss.values().unwrap()
        };
        let (a, b) = (item(0, 3), item(1, 40));
        let both = traj_loss(eps.clone(), eps, x0_hat, x0, &[3, 40], 50, &weights).unwrap();
        let expected = (a.total + b.total) / 2.0;
        assert!((both.values().unwrap().total - expected).abs() < 1e-5 * expected);
        let geometric =
            |v: TrajLossValues| v.rec + 5.0 * v.vel + 5.0 * v.acc + v.ref_position + v.ref_distance;
        assert!((a.total - geo_weight(3, 50) * geometric(a)).abs() < 1e-5 * a.total);
    }

    #[test]
    fn pair_distances_ignore_a_common_rotation() {
        let device = Device::flex();
        let mut source = NoiseSource::new(8);
        let (frames, batch) = (5, 2);
        let a: Tensor<3> = source.gaussian([batch, 21, frames], &device);
        let b: Tensor<3> = source.gaussian([batch, 21, frames], &device);
        let rotation = DQuat::from_axis_angle(DVec3::new(0.3, -1.0, 0.5).normalize(), 2.1);
        let rotate = |x: &Tensor<3>| {
            let mut v = x.clone().into_data().try_into_vec::<f32>().unwrap();
            for item in 0..batch {
                for k in 0..6 {
                    for f in 0..frames {
                        let at = |c: usize| (item * 21 + 3 + 3 * k + c) * frames + f;
                        let p = rotation
                            * DVec3::new(v[at(0)].into(), v[at(1)].into(), v[at(2)].into());
                        for (c, value) in p.to_array().iter().enumerate() {
                            v[at(c)] = *value as f32;
                        }
                    }
                }
            }
            Tensor::<3>::from_data(TensorData::new(v, [batch, 21, frames]), &device)
        };
        let eps: Tensor<3> = Tensor::zeros([batch, 21, frames], &device);
        let before = loss_of(eps.clone(), eps.clone(), a.clone(), b.clone(), &[0, 0]);
        let after = loss_of(eps.clone(), eps, rotate(&a), rotate(&b), &[0, 0]);
        assert!((before.ref_distance - after.ref_distance).abs() < 1e-5 * before.ref_distance);
        // A common rotation keeps the length of every vertex error too.
        assert!((before.ref_position - after.ref_position).abs() < 1e-4 * before.ref_position);
        assert!(before.ref_distance > 0.1);
    }
}
