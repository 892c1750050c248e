//! Activations where Burn 0.22's own fall short.
//!
//! - [`elu`], the ELU of ConNet and RatioNet, written so that its gradient stays finite.
//!   Burn's `activation::elu` evaluates e^x for every element and masks the positive half
//!   away afterwards; once a pre-activation passes ~88, e^x is infinite in f32 and the
//!   backward pass multiplies that infinity by the mask's zero, so the gradient (and then
//!   every weight) becomes NaN. ConNet's training hit this after ~270 steps.
//! - [`silu`], the SiLU of the diffusion UNets, vectorised for sampling. Burn flex computes
//!   the sigmoid one element at a time through libm's `exp`, a quarter of a HandDiff sampling
//!   step (BENCHMARKS.md, "Where our time goes").

use burn::tensor::activation;
use burn::tensor::{DType, Device, Tensor};
use wide::f32x8;

/// ELU with α = 1: x for x > 0, e^x − 1 otherwise, as max(x, 0) + e^min(x, 0) − 1 (the
/// exponential never sees a positive argument).
pub(crate) fn elu<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    x.clone().clamp_min(0.0) + x.clamp_max(0.0).exp() - 1.0 // same shape as x
}

/// SiLU, x·σ(x) = x / (1 + e^−x).
///
/// For `f32` tensors on the flex CPU device without autodiff (sampling) it runs over the
/// tensor's values on the host, eight at a time, with `wide`'s SIMD exponential instead of a
/// libm call per element. Everywhere else (training, whose backward autodiff must record;
/// GPU devices, where a host round trip would cost more than it saves; other float types) it
/// is Burn's `activation::silu`.
pub(crate) fn silu<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    if !runs_on_the_host(&x) {
        return activation::silu(x);
    }
    let device = x.device();
    let mut data = x.into_data();
    match data.as_mut_slice::<f32>() {
        Ok(values) => {
            silu_in_place(values);
            Tensor::from_data(data, &device)
        }
        // The values could not be viewed as f32 after all: Burn's op handles them.
        Err(_) => activation::silu(Tensor::from_data(data, &device)),
    }
}

/// Whether [`silu`] computes `x`'s values itself rather than through Burn's op.
fn runs_on_the_host<const D: usize>(x: &Tensor<D>) -> bool {
    !x.is_autodiff() && x.device() == Device::flex() && x.dtype() == DType::F32
}

/// `v ← v·σ(v)` for every value, eight lanes at a time. σ is taken as 1 / (1 + e^−|v|) or
/// e^−|v| / (1 + e^−|v|) by sign, as Burn does, so the exponential never overflows and
/// large negative inputs keep their tiny, nonzero SiLU.
fn silu_in_place(values: &mut [f32]) {
    let silu8 = |v: f32x8| {
        let e = (-v.abs()).exp();
        v * (v.simd_ge(f32x8::ZERO).select(f32x8::ONE, e) / (f32x8::ONE + e))
    };
    let mut lanes = values.chunks_exact_mut(8);
    for chunk in &mut lanes {
        chunk.copy_from_slice(&silu8(f32x8::from(&*chunk)).to_array());
    }
    // The last few values go through the same formula, zero-padded to eight lanes.
    let rest = lanes.into_remainder();
    let mut padded = [0.0f32; 8];
    padded[..rest.len()].copy_from_slice(rest);
    rest.copy_from_slice(&silu8(f32x8::from(padded)).to_array()[..rest.len()]);
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::tensor::{Device, TensorData};

    use super::*;

    #[test]
    fn fast_silu_matches_burns_within_float_rounding() {
        // Wide values, the ±88 edges where e^−x overflows or vanishes, and a length that
        // leaves a remainder after the eight-lane chunks.
        let values: Vec<f32> = (0..202)
            .map(|i| (i as f32 - 101.0) * 0.97)
            .chain([-200.0, 200.0, 0.0, -0.0, 1e-30])
            .collect();
        let n = values.len();
        assert_ne!(
            n % 8,
            0,
            "the values should leave a remainder after the 8-lane chunks"
        );
        let flex = Device::flex();
        let x = Tensor::<1>::from_data(TensorData::new(values.clone(), [n]), &flex);
        assert!(
            runs_on_the_host(&x),
            "sampling tensors should take the vectorised path"
        );
        let fast = silu(x.clone()).into_data().try_into_vec::<f32>().unwrap();
        let burn = activation::silu(x)
            .into_data()
            .try_into_vec::<f32>()
            .unwrap();
        for ((v, f), b) in values.iter().zip(&fast).zip(&burn) {
            let tolerance = 4.0 * f32::EPSILON * b.abs() + f32::MIN_POSITIVE;
            assert!((f - b).abs() <= tolerance, "silu({v}): {f} vs Burn's {b}");
        }
        // The autodiff device keeps Burn's op, so training still differentiates it.
        let tracked =
            Tensor::<1>::from_data(TensorData::new(values, [n]), &flex.autodiff()).require_grad();
        let grads = silu(tracked.clone()).sum().backward();
        assert!(tracked.grad(&grads).is_some());
    }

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
