//! [`elu`]: the ELU of ConNet and RatioNet, written so that its gradient stays finite.
//!
//! Burn 0.22's `activation::elu` evaluates e^x for every element and masks the positive half
//! away afterwards; once a pre-activation passes ~88, e^x is infinite in f32 and the backward
//! pass multiplies that infinity by the mask's zero, so the gradient (and then every weight)
//! becomes NaN. ConNet's training hit this after ~270 steps.

use burn::tensor::Tensor;

/// ELU with α = 1: x for x > 0, e^x − 1 otherwise, as max(x, 0) + e^min(x, 0) − 1 (the
/// exponential never sees a positive argument).
pub(crate) fn elu<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    x.clone().clamp_min(0.0) + x.clamp_max(0.0).exp() - 1.0 // same shape as x
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::tensor::{Device, TensorData};

    use super::*;

    #[test]
    fn matches_elu_and_keeps_gradients_finite_for_huge_inputs() {
        let device = Device::flex().autodiff();
        let values = [-3.0f32, -0.5, 0.0, 0.5, 200.0];
        let x =
            Tensor::<1>::from_data(TensorData::new(values.to_vec(), [5]), &device).require_grad();
        let y = elu(x.clone());
        let got = y.clone().into_data().try_into_vec::<f32>().unwrap();
        for (v, g) in values.iter().zip(&got) {
            let expected = if *v > 0.0 { *v } else { v.exp() - 1.0 };
            assert!((g - expected).abs() < 1e-6, "{v}: {g} vs {expected}");
        }
        let grads = y.sum().backward();
        let grad = x
            .grad(&grads)
            .unwrap()
            .into_data()
            .try_into_vec::<f32>()
            .unwrap();
        assert!(grad.iter().all(|g| g.is_finite()), "{grad:?}");
        assert!((grad[0] - (-3.0f32).exp()).abs() < 1e-6 && grad[4] == 1.0);
    }
}
