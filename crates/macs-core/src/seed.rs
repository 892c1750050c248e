//! Independent seeds for every random choice (a capture's takes, a training run's batches),
//! derived from the one seed the user gives.

/// Mixes a base seed with a path of integers (what is being drawn, for which subject, take …)
/// into an independent seed. SplitMix64 finalisation per step: cheap, and adjacent inputs give
/// unrelated outputs, so take 3 of subject 1 never shares draws with take 1 of subject 3.
pub fn derive_seed(base: u64, path: &[u64]) -> u64 {
    path.iter()
        .fold(mix(base), |state, &part| mix(state ^ mix(part)))
}

fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_give_distinct_seeds() {
        let mut seen = std::collections::HashSet::new();
        for a in 0..20 {
            for b in 0..20 {
                assert!(seen.insert(derive_seed(1, &[a, b])));
            }
        }
        assert_ne!(derive_seed(1, &[1, 3]), derive_seed(1, &[3, 1]));
        assert_eq!(derive_seed(9, &[4]), derive_seed(9, &[4]));
    }
}
