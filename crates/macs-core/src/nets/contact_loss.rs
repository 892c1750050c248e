//! ConNet's objective, Eq. 8: binary cross entropy of the contact labels, computed from logits
//! and with the rare positive labels weighted up ([`contact_positive_weight`]).
//!
//! # Why √(neg/pos), capped at 10
//!
//! Contacts are rare: 7.42 % of the labels of the procedural training split are 1 (all 2160
//! clips, 120 frames × 2 hands × 1336 vertices each; 0 while the object flies, 11.0 % of the
//! labels for throws, 5.9 % for moves). With equal weights the negatives carry 93 % of the
//! gradient and an early network learns "never touching".
//!
//! A weight w on the positives moves the optimum, though: for a vertex that touches with
//! probability q given its input, weighted BCE is minimised by p = w q / (w q + 1 − q), so the
//! fitter's threshold p > 0.5 selects q > 1/(1 + w). The balanced weight neg/pos = 12.5 would
//! mark every vertex that touches in more than 7 % of similar situations, and the fitter would
//! pull all those vertices onto the surface: a precision problem that shows as sticky,
//! over-wrapped grasps. w = √(neg/pos) = 3.53 is the geometric middle between the calibrated
//! w = 1 and the balanced w: the positives get 3.53 × 7.42 / (3.53 × 7.42 + 92.58) = 22 % of the
//! gradient weight instead of 7 % (enough not to collapse), and the threshold corresponds to
//! q > 0.22, which still demands that a vertex touch in a fair share of similar poses. The cap
//! keeps a split with almost no contacts from turning every label it has into a certain
//! contact, and the floor of 1 keeps frequent contacts unweighted.

use burn::tensor::Tensor;

use super::NetError;

/// The largest positive weight [`contact_positive_weight`] gives.
pub const MAX_POSITIVE_WEIGHT: f64 = 10.0;

/// The loss weight of a positive label for data whose labels are positive with frequency
/// `positive_fraction`: √((1 − p)/p), within [1, [`MAX_POSITIVE_WEIGHT`]] (see the module docs
/// for why). A fraction of 0 or one that is not finite gives the cap.
///
/// ```
/// use macs_core::nets::contact_positive_weight;
///
/// let w = contact_positive_weight(0.0742); // the procedural training split
/// assert!((w - 3.53).abs() < 1e-2);
/// assert_eq!(contact_positive_weight(0.7), 1.0);
/// ```
pub fn contact_positive_weight(positive_fraction: f64) -> f64 {
    if !(positive_fraction.is_finite() && positive_fraction > 0.0) {
        return MAX_POSITIVE_WEIGHT;
    }
    let odds = (1.0 - positive_fraction) / positive_fraction;
    odds.sqrt().clamp(1.0, MAX_POSITIVE_WEIGHT)
}

/// Eq. 8 with positive weighting: the mean over all elements of
/// −[w y log σ(x) + (1 − y) log σ(−x)] for `logits` x and labels y in [0, 1], both
/// `[batch, 2V, frames]`; a one-element tensor to call `backward` on.
///
/// log σ is evaluated without forming σ (Burn's `log_sigmoid` subtracts max(−x, 0) first), so
/// confident logits of either sign give finite values and gradients, where log of a sigmoid that
/// rounded to 0 or 1 would not. The mean is over elements, not over the weights, so w = 1 is
/// plain BCE.
///
/// # Errors
///
/// [`NetError::ShapeMismatch`] unless `logits` and `targets` have one shape.
pub fn contact_bce(
    logits: Tensor<3>,
    targets: Tensor<3>,
    positive_weight: f64,
) -> Result<Tensor<1>, NetError> {
    if logits.dims() != targets.dims() {
        let got = targets.dims().to_vec();
        let expected = "[batch, 2V, frames] for the logits and the targets alike";
        return Err(NetError::ShapeMismatch { expected, got });
    }
    let positive = targets.clone() * stable_log_sigmoid(logits.clone()) * positive_weight; // [batch, 2V, frames]
    let negative = (targets.neg() + 1.0) * stable_log_sigmoid(logits.neg()); // [batch, 2V, frames]
    Ok((positive + negative).mean().neg()) // [1]
}

/// ln σ(x) = min(x, 0) − ln(1 + e^−|x|), finite with a finite gradient for every x (the
/// exponential never sees a positive argument); Burn's `log_sigmoid` gave NaN gradients once
/// a trained readout's logits grew large.
fn stable_log_sigmoid(x: Tensor<3>) -> Tensor<3> {
    x.clone().clamp_max(0.0) - x.abs().neg().exp().log1p() // [batch, 2V, frames]
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::tensor::{Device, TensorData};

    use super::super::readback::floats;
    use super::*;

    fn tensor(values: &[f32], device: &Device) -> Tensor<3> {
        Tensor::from_data(TensorData::new(values.to_vec(), [1, 2, 2]), device)
    }

    #[test]
    fn bce_matches_a_hand_computed_value_with_and_without_the_weight() {
        let device = Device::flex();
        let (x, y) = ([2.0f32, -1.0, 0.5, -30.0], [1.0f32, 0.0, 0.0, 1.0]);
        let sigma = |v: f64| 1.0 / (1.0 + (-v).exp());
        // −log σ(2), −log(1 − σ(−1)), −log(1 − σ(0.5)), −log σ(−30) ≈ 30.
        let terms = [
            -sigma(2.0).ln(),
            -(1.0 - sigma(-1.0)).ln(),
            -(1.0 - sigma(0.5)).ln(),
            30.0 + (-30f64).exp().ln_1p(),
        ];
        for w in [1.0, 3.5] {
            let expected = (w * terms[0] + terms[1] + terms[2] + w * terms[3]) / 4.0;
            let loss = contact_bce(tensor(&x, &device), tensor(&y, &device), w).unwrap();
            let got = f64::from(floats(loss).unwrap()[0]);
            assert!(
                (got - expected).abs() < 1e-5 * expected,
                "w {w}: {got} vs {expected}"
            );
        }
        assert!(contact_bce(tensor(&x, &device), Tensor::zeros([1, 4, 1], &device), 1.0).is_err());
    }

    #[test]
    fn the_gradient_raises_positive_logits_and_lowers_negative_ones() {
        let device = Device::flex().autodiff();
        let logits = tensor(&[0.3, 0.3, -40.0, 40.0], &device).require_grad();
        let targets = tensor(&[1.0, 0.0, 1.0, 0.0], &device);
        let loss = contact_bce(logits.clone(), targets, 3.0).unwrap();
        let grads = loss.backward();
        let g = floats(logits.grad(&grads).unwrap()).unwrap();
        // d/dx of −w log σ(x) is −w (1 − σ(x)); of −log σ(−x) it is σ(x); both / 4.
        let s = 1.0 / (1.0 + (-0.3f32).exp());
        assert!((g[0] + 3.0 * (1.0 - s) / 4.0).abs() < 1e-6 && g[0] < 0.0);
        assert!((g[1] - s / 4.0).abs() < 1e-6 && g[1] > 0.0);
        // Confidently wrong logits still get finite, saturated gradients.
        assert!((g[2] + 0.75).abs() < 1e-6 && (g[3] - 0.25).abs() < 1e-6);
    }

    #[test]
    fn the_positive_weight_is_the_capped_root_of_the_odds() {
        assert!((contact_positive_weight(0.1) - 3.0).abs() < 1e-12);
        assert_eq!(contact_positive_weight(0.5), 1.0);
        assert_eq!(contact_positive_weight(0.001), MAX_POSITIVE_WEIGHT);
        assert_eq!(contact_positive_weight(0.0), MAX_POSITIVE_WEIGHT);
        assert_eq!(contact_positive_weight(f64::NAN), MAX_POSITIVE_WEIGHT);
    }
}
