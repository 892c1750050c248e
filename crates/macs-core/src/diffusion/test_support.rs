//! What the samplers' tests share.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use burn::tensor::Tensor;

/// The tensor's elements, row-major.
pub(crate) fn values<const D: usize>(tensor: Tensor<D>) -> Vec<f32> {
    tensor.into_data().try_into_vec::<f32>().unwrap()
}
