//! [`backward_in_parts`]: the gradient of a batch objective, computed over fixed parts of the
//! batch on separate threads and summed.
//!
//! Burn flex parallelises inside each matrix product only; the element-wise work of a training
//! step (GroupNorm, SiLU, the losses, and their backward steps) runs on the thread that called
//! it, so a second core sat idle for about half of a step. Each part here gets its own copy of
//! the model whose parameters are fresh autodiff leaves (the same [`ParamId`]s, new graph
//! nodes): Burn keeps one autodiff graph per set of connected nodes, and parts that shared the
//! model's leaves would share one graph and one lock through the backward pass.
//!
//! The batch is always cut into [`TRAINING_PARTS`] parts, however many threads there are, so a
//! seed gives the same run on any machine; with one thread the parts run one after the other.
//!
//! [`ParamId`]: burn::module::ParamId

use std::ops::Range;

use burn::module::{Module, ModuleMapper, Param};
use burn::optim::{GradientsAccumulator, GradientsParams};
use burn::tensor::Tensor;
use rayon::prelude::*;

use super::NetError;
use super::motion_terms::read_values;

/// How many parts a training batch is cut into (fewer when it has fewer items).
///
/// Two parts give both cores of the machine this was tuned on a part each; more parts cost
/// per-part overhead on every machine for cores most users do not train on.
pub const TRAINING_PARTS: usize = 2;

/// The gradient of the batch objective and the batch's loss terms, where `objective(model,
/// items)` gives the loss terms of the items `items` (the objective first), each a mean over
/// those items.
///
/// A batch mean is the parts' means weighted by their share of the items, so each part's
/// objective is scaled by that share before its backward pass, and the summed gradients are
/// those of the whole batch (up to the order of the floating-point sums). The terms are
/// weighted the same way.
///
/// # Errors
///
/// The first error of any part's `objective`, or [`NetError::TensorData`] when its terms
/// cannot be read back.
pub(crate) fn backward_in_parts<M, F, const N: usize>(
    model: &M,
    batch: usize,
    objective: F,
) -> Result<(GradientsParams, [f64; N]), NetError>
where
    M: Module + Sync,
    F: Fn(&M, Range<usize>) -> Result<[Tensor<1>; N], NetError> + Sync,
{
    const { assert!(N > 0, "the terms start with the objective") };
    let parts = TRAINING_PARTS.clamp(1, batch.max(1));
    if parts == 1 {
        let terms = objective(model, 0..batch)?;
        let values = read_values(terms.each_ref())?;
        let grads = GradientsParams::from_grads(terms[0].backward(), model);
        return Ok((grads, values));
    }
    let ranges: Vec<Range<usize>> = (0..parts)
        .map(|part| part * batch / parts..(part + 1) * batch / parts)
        .collect();
    let gradients: Vec<PartGradient<N>> = ranges
        .into_par_iter()
        .map(|range| {
            let share = range.len() as f64 / batch as f64;
            let part_model = model.clone().map(&mut FreshLeaves);
            let terms = objective(&part_model, range)?;
            let values = read_values(terms.each_ref())?;
            let gradient = terms[0].clone().mul_scalar(share).backward();
            let grads = GradientsParams::from_grads(gradient, &part_model);
            Ok(PartGradient {
                grads,
                values,
                share,
            })
        })
        .collect::<Result<_, NetError>>()?;
    let mut accumulator = GradientsAccumulator::new();
    let mut values = [0.0; N];
    for part in gradients {
        accumulator.accumulate(model, part.grads);
        for (value, part_value) in values.iter_mut().zip(part.values) {
            *value += part.share * part_value;
        }
    }
    Ok((accumulator.grads(), values))
}

/// One part's gradient (of its objective already scaled by `share`), its unscaled terms, and
/// its share of the batch's items.
struct PartGradient<const N: usize> {
    grads: GradientsParams,
    values: [f64; N],
    share: f64,
}

/// Replaces every float parameter by a new autodiff leaf with the same value, id and
/// gradient setting, cut from the graph of the original.
struct FreshLeaves;

impl ModuleMapper for FreshLeaves {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        param.map(|tensor| {
            let require_grad = tensor.is_require_grad();
            tensor.detach().set_require_grad(require_grad)
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::nn::{Linear, LinearConfig};
    use burn::tensor::{Device, Tensor};

    use super::super::test_support::on_threads;
    use super::*;

    /// ‖W x + b − y‖² averaged over items, split into parts on one and on two threads: the
    /// whole batch's gradient and mean terms.
    #[test]
    fn parts_give_the_whole_batchs_gradient_and_loss() {
        let device = Device::flex().autodiff();
        let layer: Linear = LinearConfig::new(3, 2).init(&device);
        let x = Tensor::<1>::from_floats(
            [
                0.5, -1.0, 2.0, 1.5, 0.25, -0.75, -2.0, 1.0, 0.0, 0.3, 0.6, 0.9, 1.2, -0.4, 0.8,
            ],
            &device,
        )
        .reshape([5, 3]);
        let y = Tensor::<1>::from_floats(
            [1.0, 0.0, -1.0, 2.0, 0.5, 0.5, 0.0, -2.0, 1.5, 1.0],
            &device,
        )
        .reshape([5, 2]);
        let objective = |layer: &Linear, items: Range<usize>| {
            let (x, y) = (x.clone().slice([items.clone()]), y.clone().slice([items]));
            let squared = (layer.forward(x) - y).square().sum_dim(1); // [items, 1]
            let total = squared.clone().mean(); // [1]
            Ok([total, squared.sqrt().mean()])
        };
        let whole = objective(&layer, 0..5).unwrap();
        let want_distance = f64::from(whole[1].clone().into_scalar::<f32>());
        let want_total = whole[0].clone().into_scalar::<f32>();
        let want = GradientsParams::from_grads(whole[0].clone().backward(), &layer);
        let want_weight: Tensor<2> = want.get(layer.weight.id).unwrap();
        for threads in [1, 2] {
            let (grads, [total, distance]) =
                on_threads(threads, || backward_in_parts(&layer, 5, objective)).unwrap();
            assert!((total - f64::from(want_total)).abs() < 1e-5, "{total}");
            assert!((distance - want_distance).abs() < 1e-5, "{distance}");
            let weight: Tensor<2> = grads.get(layer.weight.id).unwrap();
            let bias: Tensor<1> = grads.get(layer.bias.as_ref().unwrap().id).unwrap();
            let want_bias: Tensor<1> = want.get(layer.bias.as_ref().unwrap().id).unwrap();
            let error = (weight - want_weight.clone())
                .abs()
                .max()
                .into_scalar::<f32>();
            let bias_error = (bias - want_bias).abs().max().into_scalar::<f32>();
            assert!(error < 1e-5 && bias_error < 1e-5, "{error} {bias_error}");
        }
        let (_, [total, _]) = backward_in_parts(&layer, 1, |layer: &Linear, items| {
            assert_eq!(items, 0..1, "one item is one part");
            objective(layer, items)
        })
        .unwrap();
        assert!(total.is_finite());
    }
}
