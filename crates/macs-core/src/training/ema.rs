//! [`ExponentialAverage`]: the running average of a model's weights that a diffusion model is
//! sampled with (Ho et al. sample with an EMA of the weights, as most DDPMs since).
//!
//! The weights of a model trained with Adam wander from step to step by about the learning
//! rate; a noise predictor evaluated hundreds of times per sample turns that wander into
//! high-frequency error, which a motion shows as jitter. The average over the last ~1/(1 − d)
//! steps removes the wander at no cost to training.

use std::collections::HashMap;

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param, ParamId};
use burn::tensor::Tensor;

/// The averaged copy of a model, without autodiff.
#[derive(Debug, Clone)]
pub(crate) struct ExponentialAverage<M: Module> {
    model: M,
    decay: f64,
}

impl<M: Module> ExponentialAverage<M> {
    /// Starts the average at `model`'s weights, averaging with `decay` per step.
    pub(crate) fn new(model: &M, decay: f64) -> Self {
        Self {
            model: model.valid(),
            decay,
        }
    }

    /// Resumes an average whose current weights are `model`.
    pub(crate) fn resume(model: M, decay: f64) -> Self {
        Self { model, decay }
    }

    /// The averaged model.
    pub(crate) fn model(&self) -> &M {
        &self.model
    }

    /// Folds in the weights of `trained` after the 0-based `step`, with the decay warmed up
    /// as min(d, (1 + s)/(10 + s)) so the average is not dominated by the initial weights.
    pub(crate) fn update(&mut self, trained: &M, step: usize) {
        let s = step as f64;
        let decay = self.decay.min((1.0 + s) / (10.0 + s));
        let mut current = Collect(HashMap::new());
        trained.visit(&mut current);
        let mut blend = Blend {
            current: current.0,
            decay,
        };
        self.model = self.model.clone().map(&mut blend);
    }
}

/// Gathers each parameter's current value, flattened and without autodiff, by id.
struct Collect(HashMap<ParamId, Tensor<1>>);

impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let value = param.val();
        let count: usize = value.dims().iter().product();
        let plain = if value.is_autodiff() {
            value.inner()
        } else {
            value
        };
        self.0.insert(param.id, plain.reshape([count]));
    }
}

/// average ← d · average + (1 − d) · current, per parameter id.
struct Blend {
    current: HashMap<ParamId, Tensor<1>>,
    decay: f64,
}

impl ModuleMapper for Blend {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let Some(current) = self.current.remove(&param.id) else {
            return param;
        };
        let decay = self.decay;
        param.map(|average| {
            let dims = average.dims();
            average * decay + current.reshape(dims) * (1.0 - decay)
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::nn::{Linear, LinearConfig};
    use burn::tensor::{Device, TensorData};

    use super::*;

    fn weights(linear: &Linear) -> Vec<f32> {
        linear
            .weight
            .val()
            .into_data()
            .try_into_vec::<f32>()
            .unwrap()
    }

    #[test]
    fn the_average_moves_by_one_minus_the_warmed_up_decay() {
        let device = Device::flex().autodiff();
        let start = LinearConfig::new(2, 1).init(&device);
        let mut average = ExponentialAverage::new(&start, 0.9);
        let moved = start.clone().map(&mut Shift(1.0));
        // Step 0: decay min(0.9, 1/10) = 0.1, so the average moves 90 % of the way.
        average.update(&moved, 0);
        let (a, m, s) = (weights(average.model()), weights(&moved), weights(&start));
        for i in 0..2 {
            assert!((a[i] - (0.1 * s[i] + 0.9 * m[i])).abs() < 1e-6);
        }
        // Late steps use the decay itself.
        let before = weights(average.model());
        average.update(&moved, 1000);
        let after = weights(average.model());
        for i in 0..2 {
            assert!((after[i] - (0.9 * before[i] + 0.1 * m[i])).abs() < 1e-6);
        }
        assert!(!average.model().weight.val().is_autodiff());
    }

    /// Adds a constant to every weight.
    struct Shift(f32);

    impl ModuleMapper for Shift {
        fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
            let shift = self.0;
            param.map(|t| {
                let device = t.device();
                let dims = t.dims();
                let ones = Tensor::<D>::from_data(
                    TensorData::new(vec![shift; dims.iter().product()], dims),
                    &device,
                );
                t + ones
            })
        }
    }
}
