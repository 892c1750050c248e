//! The UNets' k = 3 convolution over frames, forward and forward + backward, at the training
//! batch (32 × 120 frames), computed two ways on Burn's flex CPU backend:
//!
//! - `conv1d`: Burn's `conv1d` (what `nn::conv::Conv1d` runs). Its backward goes through
//!   Burn's generic rules: ∂x is a transposed convolution, ∂W a convolution of the input
//!   with the output gradient over a 120-frame "kernel", one small matrix product per input
//!   channel.
//! - `im2col_matmul`: the three shifted copies of the padded input stacked as 3·C channels,
//!   folded with the batch into one `[3C, batch · frames]` matrix, times `W` `[C_out, 3C]`: one
//!   large matrix product forward, two in the backward (∂W = ∂y · colsᵀ, ∂cols = Wᵀ · ∂y).
//!
//! Then every convolution of the two UNets at its real shape (TrajDiff C = 64, HandDiff's
//! temporal network C = 128: 19 each, k = 3 with stride 1 or 2 and the 1 × 1 shortcuts),
//! forward + backward at batch 32, both ways: the convolution share of a training step and
//! what the matrix-product layout would make of it.
//!
//! And SiLU, the UNets' activation, on a `[32, 256, 120]` tensor: Burn's `silu` (x · σ(x), σ a
//! scalar `expf` per element) against the same function written as x · (½ tanh(x/2) + ½),
//! and against hard-swish (x · clamp(x + 3, 0, 6) / 6: no transcendental at all), forward and
//! forward + backward.
//!
//! The measurement behind `nets::conv_matmul` (BENCHMARKS.md, issue 9), kept as it was run:
//! its `im2col_*` functions take a ready `[C_out, k·C_in]` weight and apply to every layer,
//! where the networks' `conv1d` permutes Burn's `[C_out, C_in, k]` weight and takes the product
//! only for trained layers with k·C_in ≥ 256, the ones this bench found faster that way.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use burn::tensor::module::conv1d;
use burn::tensor::ops::ConvOptions;
use burn::tensor::{Device, Tensor, TensorData};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use macs_core::diffusion::NoiseSource;

const BATCH: usize = 32;
const FRAMES: usize = 120;

/// Burn's convolution, zero padding 1.
fn burn_conv(x: Tensor<3>, weight: Tensor<3>, bias: Tensor<1>) -> Tensor<3> {
    conv1d(x, weight, Some(bias), ConvOptions::new([1], [1], [1], 1)) // [batch, out, frames]
}

/// The same convolution as one matrix product; `weight` is `[out, 3·in]`, tap-major
/// (column k·C + c holds the old `weight[:, c, k]`).
fn im2col_conv(x: Tensor<3>, weight: Tensor<2>, bias: Tensor<1>) -> Tensor<3> {
    let [batch, channels, frames] = x.dims();
    let out = weight.dims()[0];
    let padded = x.pad([(1, 1)], burn::tensor::ops::PadMode::Constant(0.0)); // [batch, in, frames + 2]
    let taps: Vec<Tensor<3>> = (0..3)
        .map(|k| padded.clone().narrow(2, k, frames))
        .collect();
    let cols = Tensor::cat(taps, 1) // [batch, 3·in, frames]
        .swap_dims(0, 1) // [3·in, batch, frames]
        .reshape([3 * channels, batch * frames]); // [3·in, batch·frames]
    let y = weight.matmul(cols) + bias.unsqueeze_dim::<2>(1); // [out, batch·frames]
    y.reshape([out, batch, frames]).swap_dims(0, 1) // [batch, out, frames]
}

/// One convolution layer of a UNet: channels in and out, kernel (1 or 3), stride (1 or 2),
/// input frames.
type Layer = (usize, usize, usize, usize, usize);

/// The 19 convolutions of [`UNet1d`](macs_core::nets::UNet1d) at base width `c` with
/// `cin`/`cout` channels at the ends, over 120 frames, in forward order.
fn unet_layers(c: usize, cin: usize, cout: usize) -> Vec<Layer> {
    let (l0, l1, l2) = (FRAMES, FRAMES / 2, FRAMES / 4);
    vec![
        (cin, c, 3, 1, l0),
        (c, c, 3, 1, l0),
        (c, c, 3, 1, l0),
        (c, c, 3, 2, l0),
        (c, 2 * c, 3, 1, l1),
        (2 * c, 2 * c, 3, 1, l1),
        (c, 2 * c, 1, 1, l1),
        (2 * c, 2 * c, 3, 2, l1),
        (2 * c, 2 * c, 3, 1, l2),
        (2 * c, 2 * c, 3, 1, l2),
        (2 * c, 2 * c, 3, 1, l1),
        (4 * c, 2 * c, 3, 1, l1),
        (2 * c, 2 * c, 3, 1, l1),
        (4 * c, 2 * c, 1, 1, l1),
        (2 * c, c, 3, 1, l0),
        (2 * c, c, 3, 1, l0),
        (c, c, 3, 1, l0),
        (2 * c, c, 1, 1, l0),
        (c, cout, 3, 1, l0),
    ]
}

/// [`im2col_conv`] for kernel 1 or 3 and stride 1 or 2 (even frame counts); `weight` is
/// `[out, k·in]`.
fn im2col_layer(
    x: Tensor<3>,
    weight: Tensor<2>,
    bias: Tensor<1>,
    k: usize,
    stride: usize,
) -> Tensor<3> {
    let [batch, channels, frames] = x.dims();
    let out = weight.dims()[0];
    let frames_out = frames / stride;
    let padded = if k == 3 {
        x.pad([(1, 1)], burn::tensor::ops::PadMode::Constant(0.0)) // [batch, in, frames + 2]
    } else {
        x
    };
    let taps: Vec<Tensor<3>> = (0..k)
        .map(|tap| {
            let shifted = padded.clone().narrow(2, tap, frames); // [batch, in, frames]
            if stride == 1 {
                shifted
            } else {
                shifted
                    .reshape([batch, channels, frames_out, 2])
                    .narrow(3, 0, 1)
                    .reshape([batch, channels, frames_out]) // [batch, in, frames / 2]
            }
        })
        .collect();
    let cols = Tensor::cat(taps, 1) // [batch, k·in, frames_out]
        .swap_dims(0, 1)
        .reshape([k * channels, batch * frames_out]); // [k·in, batch·frames_out]
    let y = weight.matmul(cols) + bias.unsqueeze_dim::<2>(1); // [out, batch·frames_out]
    y.reshape([out, batch, frames_out]).swap_dims(0, 1) // [batch, out, frames_out]
}

fn bench_unet_convs(c: &mut Criterion) {
    let mut group = c.benchmark_group("unet_convs");
    group.sample_size(10);
    let device = Device::flex().autodiff();
    for (name, layers) in [
        ("traj_c64", unet_layers(64, 21, 21)),
        ("hand_temporal_c128", unet_layers(128, 147, 126)),
    ] {
        let mut noise = NoiseSource::new(7);
        let inputs: Vec<_> = layers
            .iter()
            .map(|&(cin, cout, k, _, frames)| {
                let x: Tensor<3> = noise.gaussian([BATCH, cin, frames], &device);
                let w3: Tensor<3> = noise.gaussian([cout, cin, k], &device).mul_scalar(0.05);
                let w2: Tensor<2> = noise.gaussian([cout, k * cin], &device).mul_scalar(0.05);
                (x, w3, w2, Tensor::<1>::zeros([cout], &device))
            })
            .collect();
        group.bench_function(BenchmarkId::new("conv1d_forward_backward", name), |b| {
            b.iter(|| {
                let outputs =
                    layers
                        .iter()
                        .zip(&inputs)
                        .map(|(&(_, _, k, stride, _), (x, w3, _, bias))| {
                            let w = w3.clone().require_grad();
                            let options = ConvOptions::new([stride], [k / 2], [1], 1);
                            let y = conv1d(
                                x.clone().require_grad(),
                                w.clone(),
                                Some(bias.clone()),
                                options,
                            );
                            (y, w)
                        });
                weight_gradients(outputs.collect(), &device)
            })
        });
        group.bench_function(
            BenchmarkId::new("im2col_matmul_forward_backward", name),
            |b| {
                b.iter(|| {
                    let outputs = layers.iter().zip(&inputs).map(
                        |(&(_, _, k, stride, _), (x, _, w2, bias))| {
                            let w = w2.clone().require_grad();
                            let y = im2col_layer(
                                x.clone().require_grad(),
                                w.clone(),
                                bias.clone(),
                                k,
                                stride,
                            );
                            (y, w)
                        },
                    );
                    weight_gradients(outputs.collect(), &device)
                })
            },
        );
    }
    group.finish();
}

/// Back-propagates the sum of every layer output's mean square; the gradient of each weight.
fn weight_gradients<const D: usize>(
    outputs: Vec<(Tensor<3>, Tensor<D>)>,
    device: &Device,
) -> Vec<TensorData> {
    let loss = outputs
        .iter()
        .fold(Tensor::<1>::zeros([1], device), |loss, (y, _)| {
            loss + y.clone().square().mean()
        });
    let grads = loss.backward();
    outputs
        .iter()
        .map(|(_, w)| w.grad(&grads).unwrap().into_data())
        .collect()
}

fn bench_conv_layout(c: &mut Criterion) {
    let mut group = c.benchmark_group("conv_layout");
    group.sample_size(10);
    for channels in [64, 128, 256] {
        let plain = Device::flex();
        let device = Device::flex().autodiff();
        let inputs = |device: &Device| {
            let mut noise = NoiseSource::new(channels as u64);
            let x: Tensor<3> = noise.gaussian([BATCH, channels, FRAMES], device);
            let w3: Tensor<3> = noise
                .gaussian([channels, channels, 3], device)
                .mul_scalar(0.05);
            let w2: Tensor<2> = noise
                .gaussian([channels, 3 * channels], device)
                .mul_scalar(0.05);
            let bias: Tensor<1> = Tensor::zeros([channels], device);
            (x, w3, w2, bias)
        };
        let (x, w3, w2, bias) = inputs(&plain);
        let (xa, w3a, w2a, ba) = inputs(&device);
        let id = |name: &str| BenchmarkId::new(name, format!("c{channels}"));

        group.bench_function(id("conv1d_forward"), |b| {
            b.iter(|| burn_conv(x.clone(), w3.clone(), bias.clone()).into_data())
        });
        group.bench_function(id("im2col_matmul_forward"), |b| {
            b.iter(|| im2col_conv(x.clone(), w2.clone(), bias.clone()).into_data())
        });
        group.bench_function(id("conv1d_forward_backward"), |b| {
            b.iter(|| {
                let (x, w) = (xa.clone().require_grad(), w3a.clone().require_grad());
                let y = burn_conv(x.clone(), w.clone(), ba.clone().require_grad());
                let grads = y.square().mean().backward();
                (
                    x.grad(&grads).unwrap().into_data(),
                    w.grad(&grads).unwrap().into_data(),
                )
            })
        });
        group.bench_function(id("im2col_matmul_forward_backward"), |b| {
            b.iter(|| {
                let (x, w) = (xa.clone().require_grad(), w2a.clone().require_grad());
                let y = im2col_conv(x.clone(), w.clone(), ba.clone().require_grad());
                let grads = y.square().mean().backward();
                (
                    x.grad(&grads).unwrap().into_data(),
                    w.grad(&grads).unwrap().into_data(),
                )
            })
        });
    }
    group.finish();
}

/// An element-wise activation under test.
type Activation = fn(Tensor<3>) -> Tensor<3>;

fn bench_activation(c: &mut Criterion) {
    use burn::tensor::activation::silu;
    let mut group = c.benchmark_group("activation");
    group.sample_size(20);
    let plain = Device::flex();
    let device = Device::flex().autodiff();
    let shape = [BATCH, 256, FRAMES];
    let x: Tensor<3> = NoiseSource::new(1).gaussian(shape, &plain);
    let xa: Tensor<3> = NoiseSource::new(1).gaussian(shape, &device);
    let tanh_silu =
        |x: Tensor<3>| x.clone() * (x.mul_scalar(0.5).tanh().mul_scalar(0.5).add_scalar(0.5));
    let hard_swish = |x: Tensor<3>| x.clone() * x.add_scalar(3.0).clamp(0.0, 6.0).div_scalar(6.0);
    let cases: [(&str, Activation); 3] = [
        ("silu", silu),
        ("silu_via_tanh", tanh_silu),
        ("hard_swish", hard_swish),
    ];
    for (name, f) in cases {
        group.bench_function(BenchmarkId::new(name, "forward"), |b| {
            b.iter(|| f(x.clone()).into_data())
        });
        group.bench_function(BenchmarkId::new(name, "forward_backward"), |b| {
            b.iter(|| {
                let x = xa.clone().require_grad();
                let grads = f(x.clone()).sum().backward();
                x.grad(&grads).unwrap().into_data()
            })
        });
    }
    group.finish();
}

criterion_group!(
    benches,
    bench_conv_layout,
    bench_unet_convs,
    bench_activation
);
criterion_main!(benches);
