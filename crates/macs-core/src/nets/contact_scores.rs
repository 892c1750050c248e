//! [`ContactScores`]: how well predicted contacts match the labels at the fitter's threshold,
//! as counts that add up over batches and the precision, recall and F1 they give.

use std::ops::Add;

use burn::tensor::Tensor;

use super::NetError;
use super::readback::counts;

/// The confusion counts of contact predictions at probability > 0.5 (logit > 0: the fitter's
/// "exceeds the threshold"), over every vertex, hand and frame scored.
///
/// Counts, not ratios, so scores of several batches combine exactly with `+`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ContactScores {
    /// Predicted contact, labelled contact.
    pub true_positives: u64,
    /// Predicted contact, labelled free.
    pub false_positives: u64,
    /// Predicted free, labelled contact.
    pub false_negatives: u64,
    /// Predicted free, labelled free.
    pub true_negatives: u64,
}

impl ContactScores {
    /// The share of predicted contacts that are labelled contacts; 1 when nothing is predicted
    /// (no false claims were made; recall then shows what was missed).
    pub fn precision(&self) -> f64 {
        ratio_or_one(
            self.true_positives,
            self.true_positives + self.false_positives,
        )
    }

    /// The share of labelled contacts that are predicted; 1 when there are none to find.
    pub fn recall(&self) -> f64 {
        ratio_or_one(
            self.true_positives,
            self.true_positives + self.false_negatives,
        )
    }

    /// The harmonic mean of precision and recall, 2 TP / (2 TP + FP + FN); 1 when there is
    /// nothing to predict and nothing was predicted.
    pub fn f1(&self) -> f64 {
        let wrong = self.false_positives + self.false_negatives;
        ratio_or_one(2 * self.true_positives, 2 * self.true_positives + wrong)
    }
}

impl Add for ContactScores {
    type Output = ContactScores;

    fn add(self, other: ContactScores) -> ContactScores {
        ContactScores {
            true_positives: self.true_positives + other.true_positives,
            false_positives: self.false_positives + other.false_positives,
            false_negatives: self.false_negatives + other.false_negatives,
            true_negatives: self.true_negatives + other.true_negatives,
        }
    }
}

/// `part / whole`, or 1 for an empty whole.
fn ratio_or_one(part: u64, whole: u64) -> f64 {
    if whole == 0 {
        1.0
    } else {
        part as f64 / whole as f64
    }
}

/// The [`ContactScores`] of `logits` against labels `targets` (> 0.5 is a contact), both
/// `[batch, 2V, frames]`. Counted on the device; three integers come back.
///
/// # Errors
///
/// [`NetError::ShapeMismatch`] unless the shapes agree, [`NetError::TensorData`] when the
/// counts cannot be read back.
///
/// # Example
///
/// ```
/// use burn::tensor::{Device, Tensor};
/// use macs_core::nets::contact_scores;
///
/// let device = Device::flex();
/// let logits = Tensor::<1>::from_floats([2.0, -1.0, 0.5, -3.0], &device).reshape([1, 2, 2]);
/// let labels = Tensor::<1>::from_floats([1.0, 1.0, 0.0, 0.0], &device).reshape([1, 2, 2]);
/// let scores = contact_scores(logits, labels)?;
/// assert_eq!((scores.precision(), scores.recall()), (0.5, 0.5));
/// # Ok::<(), macs_core::nets::NetError>(())
/// ```
pub fn contact_scores(logits: Tensor<3>, targets: Tensor<3>) -> Result<ContactScores, NetError> {
    if logits.dims() != targets.dims() {
        let got = targets.dims().to_vec();
        let expected = "[batch, 2V, frames] for the logits and the targets alike";
        return Err(NetError::ShapeMismatch { expected, got });
    }
    let total = logits.dims().iter().product::<usize>() as u64;
    let predicted = logits.detach().greater_elem(0.0); // [batch, 2V, frames]
    let labelled = targets.greater_elem(0.5); // [batch, 2V, frames]
    let hits = predicted.clone().bool_and(labelled.clone()); // [batch, 2V, frames]
    let sums = counts(vec![
        hits.int().sum(),
        predicted.int().sum(),
        labelled.int().sum(),
    ])?;
    let (tp, predicted, labelled) = (sums[0], sums[1], sums[2]);
    Ok(ContactScores {
        true_positives: tp,
        false_positives: predicted - tp,
        false_negatives: labelled - tp,
        true_negatives: total - predicted - labelled + tp,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::tensor::{Device, TensorData};

    use super::*;

    #[test]
    fn counts_and_ratios_of_a_hand_built_case() {
        let device = Device::flex();
        // Two items, 2 channels, 3 frames: 3 TP, 2 FP, 2 FN, 5 TN. A logit of exactly 0 is
        // p = 0.5, which does not exceed the threshold.
        let logits = [
            4.0, 1.0, -2.0, /* */ 0.0, 3.0, -1.0, //
            -5.0, 2.0, -1.0, /* */ -3.0, -0.5, 0.2f32,
        ];
        let labels = [
            1.0, 1.0, 0.0, /* */ 1.0, 0.0, 0.0, //
            0.0, 1.0, 0.0, /* */ 0.0, 1.0, 0.0f32,
        ];
        let make =
            |v: &[f32]| Tensor::<3>::from_data(TensorData::new(v.to_vec(), [2, 2, 3]), &device);
        let scores = contact_scores(make(&logits), make(&labels)).unwrap();
        let expected = ContactScores {
            true_positives: 3,
            false_positives: 2,
            false_negatives: 2,
            true_negatives: 5,
        };
        assert_eq!(scores, expected);
        assert_eq!((scores.precision(), scores.recall()), (0.6, 0.6));
        assert!((scores.f1() - 0.6).abs() < 1e-12);
        let twice = scores + scores;
        assert_eq!(twice.true_positives, 6);
        assert_eq!(twice.precision(), scores.precision());
        // Nothing to find and nothing claimed is perfect; claiming nothing finds nothing.
        let empty = ContactScores {
            true_negatives: 10,
            ..ContactScores::default()
        };
        assert_eq!(
            (empty.precision(), empty.recall(), empty.f1()),
            (1.0, 1.0, 1.0)
        );
        let silent = ContactScores {
            false_negatives: 4,
            ..empty
        };
        assert_eq!(
            (silent.precision(), silent.recall(), silent.f1()),
            (1.0, 0.0, 0.0)
        );
        assert!(contact_scores(make(&logits), Tensor::zeros([2, 3, 2], &device)).is_err());
    }
}
