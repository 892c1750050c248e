//! The 1-D Wasserstein-1 distance between two samples: the "acc. dist." of the paper's
//! Tables 3–5.

use super::error::MetricsError;

/// The Wasserstein-1 (earth mover's) distance between the empirical distributions of two
/// samples of real numbers, in the samples' unit; the samples may differ in size.
///
/// In one dimension `W1(P, Q) = ∫ |F(x) − G(x)| dx = ∫₀¹ |F⁻¹(u) − G⁻¹(u)| du`, with `F`, `G`
/// the two empirical CDFs. Both are step functions that only change at sample values, so the
/// integral is an exact finite sum over the merged sorted samples: between consecutive
/// distinct values `x_k < x_{k+1}`, `|F − G|` is constant, `|i/n − j/m|` where `i` and `j`
/// count the values of each sample up to `x_k`. The count difference is kept as the integer
/// `|i·m − j·n|` and divided by `n·m` once at the end, so no sample is subsampled or
/// interpolated and equal samples give exactly 0. Costs two sorts, `O((n + m) log(n + m))`.
///
/// # Errors
/// [`MetricsError::Empty`] when a sample is empty (its distribution is undefined),
/// [`MetricsError::NonFinite`] when a value is NaN or infinite.
///
/// # Example
/// ```
/// use macs_core::metrics::wasserstein_1;
/// // Half the mass moves by 0.5 either way.
/// assert_eq!(wasserstein_1(&[0.0, 1.0], &[0.5])?, 0.5);
/// # Ok::<(), macs_core::metrics::MetricsError>(())
/// ```
pub fn wasserstein_1(a: &[f64], b: &[f64]) -> Result<f64, MetricsError> {
    let a = sorted("first sample", a)?;
    let b = sorted("second sample", b)?;
    let (n, m) = (a.len() as u128, b.len() as u128);
    let (mut i, mut j) = (0, 0);
    let mut previous = a[0].min(b[0]);
    let mut sum = 0.0;
    loop {
        let x = match (a.get(i), b.get(j)) {
            (Some(&x), Some(&y)) => x.min(y),
            (Some(&x), None) => x,
            (None, Some(&y)) => y,
            (None, None) => break,
        };
        // |F − G| · n · m on [previous, x), exact in integers.
        let gap = (i as u128 * m).abs_diff(j as u128 * n);
        sum += gap as f64 * (x - previous);
        while a.get(i) == Some(&x) {
            i += 1;
        }
        while b.get(j) == Some(&x) {
            j += 1;
        }
        previous = x;
    }
    Ok(sum / (n * m) as f64)
}

/// A sorted copy of `sample`, which must be non-empty and finite.
fn sorted(what: &'static str, sample: &[f64]) -> Result<Vec<f64>, MetricsError> {
    if sample.is_empty() {
        return Err(MetricsError::Empty { what });
    }
    if let Some(index) = sample.iter().position(|x| !x.is_finite()) {
        return Err(MetricsError::NonFinite { what, index });
    }
    // −0.0 and 0.0 compare equal in the merge, so their order here does not matter.
    let mut sample = sample.to_vec();
    sample.sort_by(f64::total_cmp);
    Ok(sample)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    /// The quantile form, `Σ_k |F⁻¹(u_k) − G⁻¹(u_k)| / (n·m)` over the `n·m` cells of the
    /// common refinement of both quantile grids: an independent exact formula.
    fn quantile_form(a: &[f64], b: &[f64]) -> f64 {
        let (mut a, mut b) = (a.to_vec(), b.to_vec());
        a.sort_by(f64::total_cmp);
        b.sort_by(f64::total_cmp);
        let (n, m) = (a.len(), b.len());
        (0..n * m).map(|k| (a[k / m] - b[k / n]).abs()).sum::<f64>() / (n * m) as f64
    }

    #[test]
    fn identical_samples_are_at_distance_zero() {
        let a = [3.0, -1.0, 2.5, 2.5, 0.0, 7.0];
        assert_eq!(wasserstein_1(&a, &a).unwrap(), 0.0);
        let mut shuffled = a;
        shuffled.reverse();
        assert_eq!(wasserstein_1(&a, &shuffled).unwrap(), 0.0);
        // The same distribution at twice the sample size.
        let doubled: Vec<f64> = a.iter().chain(&a).copied().collect();
        assert_eq!(wasserstein_1(&a, &doubled).unwrap(), 0.0);
    }

    #[test]
    fn a_shift_by_c_is_at_distance_c() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let a: Vec<f64> = (0..257).map(|_| rng.random_range(0.0..20.0)).collect();
        for c in [0.75, -3.0, 40.0] {
            let b: Vec<f64> = a.iter().map(|x| x + c).collect();
            let got = wasserstein_1(&a, &b).unwrap();
            assert!((got - f64::abs(c)).abs() < 1e-12, "{c}: {got}");
            assert_eq!(got, wasserstein_1(&b, &a).unwrap());
        }
    }

    /// Worked by hand. {0, 1, 2} against {0, 2}: F − G is 1/3 − 1/2 on [0, 1) and
    /// 2/3 − 1/2 on [1, 2), so W1 = 1/6 + 1/6 = 1/3. {0, 1} against {0.5}: 1/2 on [0, 0.5)
    /// and on [0.5, 1), so 1/2. {1, 2, 3, 4} against {0, 10, 20}: |F − G| is 1/3, 1/12, 1/6,
    /// 5/12, 2/3 and 1/3 on [0, 1), [1, 2), [2, 3), [3, 4), [4, 10), [10, 20), so W1 =
    /// 1/3 + 1/12 + 1/6 + 5/12 + 4 + 10/3 = 25/3; the twelve quantile cells give the same,
    /// (1 + 1 + 1 + 2 + 8 + 8 + 7 + 7 + 17 + 16 + 16 + 16) / 12 = 100/12.
    #[test]
    fn small_samples_of_different_sizes_match_hand_computation() {
        let close = |a: &[f64], b: &[f64], expected: f64| {
            let got = wasserstein_1(a, b).unwrap();
            assert!((got - expected).abs() < 1e-15, "{a:?} vs {b:?}: {got}");
        };
        close(&[0.0, 1.0, 2.0], &[0.0, 2.0], 1.0 / 3.0);
        close(&[0.0, 1.0], &[0.5], 0.5);
        close(&[1.0, 2.0, 3.0, 4.0], &[0.0, 10.0, 20.0], 25.0 / 3.0);
        close(&[0.0, 10.0, 20.0], &[1.0, 2.0, 3.0, 4.0], 25.0 / 3.0);
        let quantiles = quantile_form(&[1.0, 2.0, 3.0, 4.0], &[0.0, 10.0, 20.0]);
        assert!((quantiles - 25.0 / 3.0).abs() < 1e-14);
    }

    #[test]
    fn agrees_with_the_quantile_form_on_random_samples_with_ties() {
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        for _ in 0..200 {
            let n = rng.random_range(1..40);
            let m = rng.random_range(1..40);
            // Integers in a small range force ties within and across the samples.
            let mut draw = |k| -> Vec<f64> {
                (0..k)
                    .map(|_| f64::from(rng.random_range(-5_i32..6)) * 0.5)
                    .collect()
            };
            let (a, b) = (draw(n), draw(m));
            let (got, expected) = (wasserstein_1(&a, &b).unwrap(), quantile_form(&a, &b));
            assert!(
                (got - expected).abs() < 1e-12,
                "{a:?} {b:?}: {got} vs {expected}"
            );
        }
    }

    #[test]
    fn empty_and_non_finite_samples_are_rejected() {
        assert_eq!(
            wasserstein_1(&[], &[1.0]),
            Err(MetricsError::Empty {
                what: "first sample"
            })
        );
        assert!(matches!(
            wasserstein_1(&[1.0], &[]),
            Err(MetricsError::Empty { .. })
        ));
        assert_eq!(
            wasserstein_1(&[1.0], &[0.0, f64::NAN]),
            Err(MetricsError::NonFinite {
                what: "second sample",
                index: 1
            })
        );
        assert!(wasserstein_1(&[f64::INFINITY], &[0.0]).is_err());
    }
}
