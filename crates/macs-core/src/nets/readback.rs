//! Reading small tensors (losses, counts, one sample) back to the host, with Burn's read error
//! turned into a [`NetError`].

use burn::tensor::{Int, Tensor};

use super::NetError;

/// The elements of `tensor` as `f32`, row-major.
pub(crate) fn floats<const D: usize>(tensor: Tensor<D>) -> Result<Vec<f32>, NetError> {
    tensor
        .try_into_vec_as::<f32>()
        .map_err(|error| NetError::TensorData {
            reason: format!("{error:?}"),
        })
}

/// One-element tensors (loss parts) as `f64`, detached and read in one transfer.
pub(crate) fn scalars(parts: &[&Tensor<1>]) -> Result<Vec<f64>, NetError> {
    let all = Tensor::cat(parts.iter().map(|p| (*p).clone().detach()).collect(), 0); // [parts]
    Ok(floats(all)?.into_iter().map(f64::from).collect())
}

/// One-element integer tensors (counts) as `u64`, read in one transfer; a negative count
/// (which no count is) reads as 0.
pub(crate) fn counts(parts: Vec<Tensor<1, Int>>) -> Result<Vec<u64>, NetError> {
    let all = Tensor::cat(parts, 0); // [parts]
    let values = all
        .try_into_vec_as::<i64>()
        .map_err(|error| NetError::TensorData {
            reason: format!("{error:?}"),
        })?;
    Ok(values
        .into_iter()
        .map(|v| u64::try_from(v).unwrap_or(0))
        .collect())
}
