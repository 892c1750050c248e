//! The mass probe: a stand-in for the paper's user study question "which of these two objects
//! is heavier?" (supplementary, Table 6 text: 92.8 % of answers right for motions conditioned
//! on 1.0 and 5.0 kg).
//!
//! A judge that never saw generated motion (a network trained on ground truth only) scores each
//! motion of a pair with the mass it believes the motion shows; it picks the heavier one
//! correctly when the motion generated for the heavier mass gets the higher score. A tie is
//! half right, as a coin flip would be.

use super::MetricsError;

/// Share of pairs, in percent, in which `heavy_scores[i]` exceeds `light_scores[i]` (ties
/// count one half): how often the judge names the motion generated for the heavier mass.
///
/// # Errors
///
/// [`MetricsError::Empty`] for no pairs, [`MetricsError::SizeMismatch`] when the two lists
/// differ in length, [`MetricsError::NonFinite`] for a NaN or infinite score.
pub fn heavier_choice_percent(
    light_scores: &[f64],
    heavy_scores: &[f64],
) -> Result<f64, MetricsError> {
    if light_scores.is_empty() {
        return Err(MetricsError::Empty {
            what: "the pairs of the mass probe",
        });
    }
    if heavy_scores.len() != light_scores.len() {
        return Err(MetricsError::SizeMismatch {
            what: "heavy scores per light score",
            expected: light_scores.len(),
            got: heavy_scores.len(),
        });
    }
    let mut right = 0.0;
    for (index, (light, heavy)) in light_scores.iter().zip(heavy_scores).enumerate() {
        if !(light.is_finite() && heavy.is_finite()) {
            return Err(MetricsError::NonFinite {
                what: "mass probe scores",
                index,
            });
        }
        right += match heavy.partial_cmp(light) {
            Some(std::cmp::Ordering::Greater) => 1.0,
            Some(std::cmp::Ordering::Equal) => 0.5,
            _ => 0.0,
        };
    }
    Ok(100.0 * right / light_scores.len() as f64)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn counts_right_wrong_and_tied_pairs() {
        let light = [0.1, 0.5, 0.3, 0.2];
        let heavy = [0.6, 0.4, 0.3, 0.9];
        // right, wrong, tie, right: 2.5 of 4.
        assert_eq!(heavier_choice_percent(&light, &heavy).unwrap(), 62.5);
        assert_eq!(heavier_choice_percent(&heavy, &light).unwrap(), 37.5);
        assert_eq!(heavier_choice_percent(&light, &light).unwrap(), 50.0);
    }

    #[test]
    fn refuses_what_it_cannot_judge() {
        assert!(matches!(
            heavier_choice_percent(&[], &[]),
            Err(MetricsError::Empty { .. })
        ));
        assert!(matches!(
            heavier_choice_percent(&[1.0], &[1.0, 2.0]),
            Err(MetricsError::SizeMismatch { .. })
        ));
        assert_eq!(
            heavier_choice_percent(&[1.0, f64::NAN], &[2.0, 3.0]),
            Err(MetricsError::NonFinite {
                what: "mass probe scores",
                index: 1
            })
        );
    }
}
