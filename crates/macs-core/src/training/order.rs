//! [`BatchOrder`]: which examples step `s` trains on.
//!
//! Epochs are permutations of all examples drawn from `(seed, epoch)`; the batches are
//! consecutive slices of the concatenated epochs, so every example is seen once per epoch and a
//! batch may straddle two epochs. The batch of a step is a pure function of the seed and the
//! step, which is what lets a resumed run repeat the original one.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use crate::seed::derive_seed;

/// Tag that separates the data-order draws from the other draws of a run.
const ORDER_STREAM: u64 = 0x0bde;

/// The data order of a run.
#[derive(Debug, Clone)]
pub struct BatchOrder {
    examples: usize,
    batch_size: usize,
    seed: u64,
    /// The epoch whose permutation is cached, and that permutation.
    cached: Option<(usize, Vec<usize>)>,
}

impl BatchOrder {
    /// The order of `examples` examples in batches of `batch_size` for `seed`.
    pub fn new(examples: usize, batch_size: usize, seed: u64) -> Self {
        Self {
            examples,
            batch_size,
            seed,
            cached: None,
        }
    }

    /// The example indices of the 0-based `step` (empty when there are no examples).
    pub fn batch(&mut self, step: usize) -> Vec<usize> {
        if self.examples == 0 {
            return Vec::new();
        }
        (0..self.batch_size)
            .map(|i| {
                let position = step * self.batch_size + i;
                let (epoch, within) = (position / self.examples, position % self.examples);
                self.permutation(epoch)[within]
            })
            .collect()
    }

    fn permutation(&mut self, epoch: usize) -> &[usize] {
        if self.cached.as_ref().is_none_or(|(e, _)| *e != epoch) {
            let mut order: Vec<usize> = (0..self.examples).collect();
            let seed = derive_seed(self.seed, &[ORDER_STREAM, epoch as u64]);
            order.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
            self.cached = Some((epoch, order));
        }
        self.cached
            .as_ref()
            .map_or(&[], |(_, order)| order.as_slice())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_epoch_visits_every_example_once_and_steps_are_pure() {
        let mut order = BatchOrder::new(10, 4, 3);
        let batches: Vec<Vec<usize>> = (0..5).map(|s| order.batch(s)).collect();
        let flat: Vec<usize> = batches.concat();
        for epoch in flat.chunks(10) {
            let mut sorted = epoch.to_vec();
            sorted.sort_unstable();
            assert_eq!(sorted, (0..10).collect::<Vec<_>>());
        }
        assert_ne!(&flat[..10], &flat[10..]);
        // Asking out of order, from a fresh order, gives the same batches.
        let mut fresh = BatchOrder::new(10, 4, 3);
        assert_eq!(fresh.batch(4), batches[4]);
        assert_eq!(fresh.batch(1), batches[1]);
        assert_ne!(BatchOrder::new(10, 4, 4).batch(0), batches[0]);
        assert!(BatchOrder::new(0, 4, 3).batch(0).is_empty());
    }
}
