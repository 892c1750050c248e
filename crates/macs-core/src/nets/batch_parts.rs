//! [`forward_in_parts`]: one network evaluation over a batch, split into as many parts as
//! there are worker threads and evaluated side by side.
//!
//! Burn flex spreads each matrix product over the thread pool, but runs everything between the
//! products (GroupNorm, SiLU, padding, the sampler's element-wise update) on the calling thread.
//! At two threads that serial part was about half of a batch-16 sampling step (`perf`,
//! BENCHMARKS.md), so the second core idled while the first normalised. Evaluating halves of
//! the batch on separate threads keeps both busy through the whole network.
//!
//! Every layer of our networks treats the batch items independently, and a part runs the same
//! kernels on the same per-item data, so the result has the same bits as one call on the whole
//! batch: the split depends on the thread count, the numbers do not.

use std::ops::Range;

use burn::tensor::Tensor;
use rayon::prelude::*;

/// `forward(range)` for consecutive ranges of the items `0..batch`, concatenated along the
/// first dimension: the same tensor as `forward(0..batch)`, computed in parallel parts.
///
/// One part per worker thread, at least one item each; a single part (one thread, or one item)
/// is a plain call.
pub(crate) fn forward_in_parts<const D: usize, F>(batch: usize, forward: F) -> Tensor<D>
where
    F: Fn(Range<usize>) -> Tensor<D> + Sync,
{
    let parts = rayon::current_num_threads().clamp(1, batch.max(1));
    if parts == 1 {
        return forward(0..batch);
    }
    let ranges: Vec<Range<usize>> = (0..parts)
        .map(|part| part * batch / parts..(part + 1) * batch / parts)
        .collect();
    let outputs: Vec<Tensor<D>> = ranges.into_par_iter().map(&forward).collect();
    Tensor::cat(outputs, 0)
}

/// The items `range` of `tensor`, along its first dimension.
pub(crate) fn items<const D: usize>(tensor: &Tensor<D>, range: &Range<usize>) -> Tensor<D> {
    tensor.clone().narrow(0, range.start, range.len())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::tensor::{Device, Tensor};

    use super::super::test_support::on_threads;
    use super::*;

    #[test]
    fn parts_cover_every_item_once_in_order() {
        let device = Device::flex();
        let values: Vec<f32> = (0..7 * 3).map(|v| v as f32).collect();
        let x = Tensor::<1>::from_floats(values.as_slice(), &device).reshape([7, 3]);
        let seen = std::sync::Mutex::new(Vec::new());
        let y = on_threads(3, || {
            forward_in_parts(7, |range| {
                seen.lock().unwrap().push(range.clone());
                items(&x, &range).mul_scalar(2.0)
            })
        });
        let mut seen = seen.into_inner().unwrap();
        seen.sort_by_key(|range| range.start);
        assert_eq!(seen, vec![0..2, 2..4, 4..7]);
        assert_eq!(y.into_data(), x.mul_scalar(2.0).into_data());
    }
}
