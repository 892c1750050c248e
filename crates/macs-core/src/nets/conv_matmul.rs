//! [`conv1d`]: a `Conv1d` that trains through one large matrix product.
//!
//! Burn 0.22 computes a 1D convolution's weight gradient as one small product per input
//! channel (`[3 taps] × [batch · frames] × [C_out]`), which fills 3 of the 16 rows of the
//! AVX-512 gemm tile; in a HandDiff train step that backward is the largest single cost
//! (BENCHMARKS.md, "Where our time goes"). Written as im2col — the k shifted copies of the
//! padded input stacked as k·C_in rows of a `[k·C_in, batch · frames]` matrix, times the
//! weight seen as `[C_out, k·C_in]` — the forward is one product and autodiff derives ∂W and
//! ∂x as two more, each the shape gemm is fast at.
//!
//! The weight stays Burn's `[C_out, C_in, k]` parameter (the product reads a permuted view of
//! it), so records, checkpoints and shipped weights are unchanged. Only layers whose weights
//! are being trained, and wide enough to gain, take this path: Burn's own forward
//! convolution is faster without a backward to pay for (`conv_layout` bench: a 64-channel layer
//! is 23 → 32 ms slower, 128 channels 138 → 70 ms, 256 channels 418 → 164 ms forward +
//! backward), so sampling is bit-for-bit what it was.

use burn::nn::PaddingConfig1d;
use burn::nn::conv::Conv1d;
use burn::tensor::Tensor;
use burn::tensor::ops::PadMode;

/// Input width (k · C_in) from which a trained convolution goes through the matrix product:
/// 3 × 64 measured slower, 3 × 128 twice as fast.
const MIN_PRODUCT_ROWS: usize = 256;

/// `conv.forward(x)` for `x` `[batch, C_in, frames]`; the same function, computed as one
/// matrix product when `conv`'s weights are trained and the layer is wide (module docs).
pub(crate) fn conv1d(conv: &Conv1d, x: Tensor<3>) -> Tensor<3> {
    let [_, channels_in, _] = x.dims();
    let padding = match conv.padding {
        PaddingConfig1d::Explicit(left, right) => Some((left, right)),
        PaddingConfig1d::Valid => Some((0, 0)),
        _ => None,
    };
    let product_form = conv.groups == 1
        && conv.dilation == 1
        && conv.kernel_size * channels_in >= MIN_PRODUCT_ROWS
        && conv.weight.val().is_require_grad();
    match padding {
        Some(padding) if product_form => as_product(conv, x, padding),
        _ => conv.forward(x), // [batch, C_out, frames_out]
    }
}

/// The im2col form of `conv` (groups 1, dilation 1) with `padding` zero frames each side.
fn as_product(conv: &Conv1d, x: Tensor<3>, (left, right): (usize, usize)) -> Tensor<3> {
    let [batch, channels_in, frames] = x.dims();
    let (k, stride) = (conv.kernel_size, conv.stride);
    let padded_frames = frames + left + right;
    let frames_out = (padded_frames - k) / stride + 1;
    // Every tap reads `stride · frames_out` frames from its offset and keeps each stride-th;
    // the zeros added past the end are never kept.
    let span = stride * frames_out;
    // Channels first, so that the taps stack into the column matrix without a transpose of
    // the k-times larger result; the padding's copy does the transpose.
    let x = x
        .swap_dims(0, 1) // [C_in, batch, frames]
        .pad(
            [(left, right + (k - 1 + span).saturating_sub(padded_frames))],
            PadMode::Constant(0.0),
        ); // [C_in, batch, ≥ k − 1 + span]
    let taps: Vec<Tensor<3>> = (0..k)
        .map(|tap| {
            let shifted = x.clone().narrow(2, tap, span); // [C_in, batch, span]
            if stride == 1 {
                shifted
            } else {
                shifted
                    .reshape([channels_in, batch, frames_out, stride])
                    .narrow(3, 0, 1)
                    .reshape([channels_in, batch, frames_out]) // [C_in, batch, frames_out]
            }
        })
        .collect();
    let columns = Tensor::cat(taps, 0) // [k·C_in, batch, frames_out], row tap·C_in + c
        .reshape([k * channels_in, batch * frames_out]);
    let channels_out = conv.weight.dims()[0];
    let weight = conv
        .weight
        .val() // [C_out, C_in, k]
        .swap_dims(1, 2) // [C_out, k, C_in]
        .reshape([channels_out, k * channels_in]);
    let mut y = weight.matmul(columns); // [C_out, batch·frames_out]
    if let Some(bias) = &conv.bias {
        y = y + bias.val().unsqueeze_dim::<2>(1);
    }
    y.reshape([channels_out, batch, frames_out]).swap_dims(0, 1) // [batch, C_out, frames_out]
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::nn::conv::Conv1dConfig;
    use burn::tensor::Device;

    use super::*;
    use crate::diffusion::NoiseSource;
    use crate::nets::seeded::SeededInit;

    /// Largest absolute difference between two tensors of one shape.
    fn max_difference(a: Tensor<3>, b: Tensor<3>) -> f32 {
        (a - b).abs().max().into_scalar::<f32>()
    }

    #[test]
    fn the_product_form_matches_burns_convolution_and_its_gradients() {
        // Every kernel, stride and padding the networks use, at even and odd frame counts,
        // wide enough to take the product path: the outputs and the gradients of input,
        // weight and bias must agree with Burn's convolution up to float rounding.
        let device = Device::flex().autodiff();
        let cases = [
            (3, 1, PaddingConfig1d::Explicit(1, 1)),
            (3, 2, PaddingConfig1d::Explicit(1, 1)),
            (3, 1, PaddingConfig1d::Valid),
            (3, 2, PaddingConfig1d::Valid),
            (1, 1, PaddingConfig1d::Valid),
            (5, 2, PaddingConfig1d::Explicit(2, 2)),
        ];
        let mut noise = NoiseSource::new(11);
        for (k, stride, padding) in cases {
            for frames in [12, 13] {
                let channels_in = MIN_PRODUCT_ROWS.div_ceil(k);
                let config = Conv1dConfig::new(channels_in, 7, k)
                    .with_stride(stride)
                    .with_padding(padding.clone());
                let conv = SeededInit::new(5).conv1d(&config, &device);
                assert!(
                    conv.weight.val().is_require_grad(),
                    "the product path is taken"
                );
                let x: Tensor<3> = noise
                    .gaussian([2, channels_in, frames], &device)
                    .require_grad();
                let target: Tensor<3> = conv.forward(x.clone().detach()).detach();
                let weights = |y: Tensor<3>| y.clone() * target.clone();

                let ours = conv1d(&conv, x.clone());
                let burns = conv.forward(x.clone());
                assert_eq!(ours.dims(), burns.dims(), "k {k} stride {stride} {frames}");
                let difference = max_difference(ours.clone(), burns.clone());
                assert!(
                    difference < 1e-4,
                    "k {k} stride {stride}: output {difference}"
                );

                let ours_grads = weights(ours).sum().backward();
                let burns_grads = weights(burns).sum().backward();
                let grad = |g| x.grad(g).unwrap();
                let dx = max_difference(grad(&ours_grads), grad(&burns_grads));
                let weight = |g| conv.weight.val().grad(g).unwrap();
                let dw = max_difference(weight(&ours_grads), weight(&burns_grads));
                let bias = |g| conv.bias.as_ref().unwrap().val().grad(g).unwrap();
                let db = (bias(&ours_grads) - bias(&burns_grads))
                    .abs()
                    .max()
                    .into_scalar::<f32>();
                assert!(
                    dx < 1e-3 && dw < 1e-3 && db < 1e-3,
                    "k {k} stride {stride} frames {frames}: ∂x {dx}, ∂W {dw}, ∂b {db}"
                );
            }
        }
    }

    #[test]
    fn sampling_and_narrow_layers_keep_burns_convolution() {
        // Without trained weights (sampling) the product path must not be taken, so shipped
        // networks sample bit-for-bit as before; nor for a layer narrower than the threshold.
        let device = Device::flex();
        let wide = Conv1dConfig::new(128, 8, 3).with_padding(PaddingConfig1d::Explicit(1, 1));
        let conv = SeededInit::new(6).conv1d(&wide, &device);
        let x: Tensor<3> = NoiseSource::new(3).gaussian([1, 128, 10], &device);
        assert_eq!(
            conv1d(&conv, x.clone()).into_data(),
            conv.forward(x).into_data()
        );

        let trained = Device::flex().autodiff();
        let config = Conv1dConfig::new(16, 8, 3).with_padding(PaddingConfig1d::Explicit(1, 1));
        let narrow = SeededInit::new(7).conv1d(&config, &trained);
        let x: Tensor<3> = NoiseSource::new(4).gaussian([1, 16, 10], &trained);
        assert_eq!(
            conv1d(&narrow, x.clone()).into_data(),
            narrow.forward(x).into_data()
        );
    }
}
