//! [`upsample_to`]: the UNets' nearest-neighbour up-sampling, shared by the 1D and the 2D one.
//!
//! A stride-2 convolution turns L samples into ⌈L/2⌉, so doubling does not always give the
//! skip connection's size back (15 → 30 frames, but 6 → 12 joints for a skip of 11); the
//! doubled tensor is cut to the skip's size, which drops the one sample that the padded
//! down-sampling invented.

use burn::tensor::Tensor;

/// Nearest-neighbour ×2 along every axis after batch and channels, cut to the sizes of `skip`:
/// `[batch, channels, n₁, …] → [batch, channels, skip n₁, …]`.
pub(crate) fn upsample_to<const D: usize>(x: Tensor<D>, skip: &Tensor<D>) -> Tensor<D> {
    let target = skip.dims();
    (2..D).fold(x, |x, axis| double_axis(x, axis, target[axis]))
}

/// Nearest-neighbour ×2 along the frames of `[batch, channels, n]`, cut to `frames`: for a
/// decoder that has no skip tensor to take the size from.
pub(crate) fn upsample_frames(x: Tensor<3>, frames: usize) -> Tensor<3> {
    double_axis(x, 2, frames) // [batch, channels, frames]
}

/// Repeats each sample along `axis` twice and keeps the first `target` of the 2n.
fn double_axis<const D: usize>(x: Tensor<D>, axis: usize, target: usize) -> Tensor<D> {
    let dims = x.dims();
    let outer: usize = dims[..=axis].iter().product();
    let inner: usize = dims[axis + 1..].iter().product();
    let mut doubled = dims;
    doubled[axis] *= 2;
    x.reshape([outer, 1, inner]) // [… n, 1, rest]
        .repeat_dim(1, 2) // [… n, 2, rest]
        .reshape(doubled) // [… 2n …]
        .narrow(axis, 0, target.min(doubled[axis])) // [… target …]
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::tensor::{Device, TensorData};

    use super::*;

    #[test]
    fn each_sample_is_repeated_along_both_axes_and_cut_to_the_skip() {
        let device = Device::flex();
        // [1, 1, 2, 3]: rows (1 2 3), (4 5 6).
        let x =
            Tensor::<1>::from_floats([1.0, 2.0, 3.0, 4.0, 5.0, 6.0], &device).reshape([1, 1, 2, 3]);
        let skip: Tensor<4> = Tensor::zeros([1, 1, 3, 5], &device);
        let up = upsample_to(x, &skip);
        let expected = [
            1.0, 1.0, 2.0, 2.0, 3.0, //
            1.0, 1.0, 2.0, 2.0, 3.0, //
            4.0, 4.0, 5.0, 5.0, 6.0f32,
        ];
        assert_eq!(
            up.into_data(),
            TensorData::new(expected.to_vec(), [1, 1, 3, 5])
        );
    }
}
