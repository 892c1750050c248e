//! [`SeededInit`]: layer initialisation from an explicit seed.
//!
//! Burn's initialisers draw from the backend's process-wide generator (`Device::seed`), which
//! tests and samplers on other threads share, so two runs of the same config would start from
//! different weights. This draws the same distribution as Burn's defaults for `Conv1d`,
//! `Conv2d` and `Linear`, U(−k, k) with k = 1/√fan_in for weights and biases alike (PyTorch's
//! default too), from a ChaCha8 stream owned by the caller: one config and seed give one set of
//! weights.

use burn::module::Param;
use burn::nn::conv::{Conv1d, Conv1dConfig, Conv2d, Conv2dConfig};
use burn::nn::{Linear, LinearConfig};
use burn::tensor::{Device, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A reproducible source of initial weights.
#[derive(Debug, Clone)]
pub(crate) struct SeededInit {
    rng: ChaCha8Rng,
}

impl SeededInit {
    /// A stream determined by `seed`.
    pub(crate) fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// A trainable `shape` tensor of U(−k, k) values with k = 1/√`fan_in`.
    fn uniform<const D: usize>(
        &mut self,
        shape: [usize; D],
        fan_in: usize,
        device: &Device,
    ) -> Param<Tensor<D>> {
        let bound = 1.0 / (fan_in.max(1) as f32).sqrt();
        let count = shape.iter().product();
        let values: Vec<f32> = (0..count)
            .map(|_| self.rng.random_range(-bound..=bound))
            .collect();
        Param::from_tensor(Tensor::from_data(TensorData::new(values, shape), device))
    }

    /// `config.init(device)` with seeded weights and bias (groups are not used here).
    pub(crate) fn conv1d(&mut self, config: &Conv1dConfig, device: &Device) -> Conv1d {
        let mut conv = config.init(device);
        let fan_in = config.channels_in * config.kernel_size;
        let shape = [config.channels_out, config.channels_in, config.kernel_size];
        conv.weight = self.uniform(shape, fan_in, device);
        if config.bias {
            conv.bias = Some(self.uniform([config.channels_out], fan_in, device));
        }
        conv
    }

    /// `config.init(device)` with seeded weights (`[out, in, kernel rows, kernel columns]`)
    /// and bias (groups are not used here).
    pub(crate) fn conv2d(&mut self, config: &Conv2dConfig, device: &Device) -> Conv2d {
        let mut conv = config.init(device);
        let [channels_in, channels_out] = config.channels;
        let [rows, columns] = config.kernel_size;
        let fan_in = channels_in * rows * columns;
        conv.weight = self.uniform([channels_out, channels_in, rows, columns], fan_in, device);
        if config.bias {
            conv.bias = Some(self.uniform([channels_out], fan_in, device));
        }
        conv
    }

    /// `config.init(device)` with seeded weight (`[d_input, d_output]`, Burn's row layout) and
    /// bias.
    pub(crate) fn linear(&mut self, config: &LinearConfig, device: &Device) -> Linear {
        let mut linear = config.init(device);
        let fan_in = config.d_input;
        linear.weight = self.uniform([config.d_input, config.d_output], fan_in, device);
        if config.bias {
            linear.bias = Some(self.uniform([config.d_output], fan_in, device));
        }
        linear
    }
}
