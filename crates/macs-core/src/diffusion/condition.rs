//! The conditioning vector c of Eq. 6: the object's mass as a normalised feature, then the
//! action as a one-hot code (TrajDiff reads both; HandDiff reads the mass beside the
//! trajectory).
//!
//! # Why log₁₀ of the mass
//!
//! The feature is (ln m − ln 1 kg)/ln 10 = log₁₀(m / 1 kg), not an affine map of the paper's
//! training range 0.175–4.9 kg:
//! - The effect of mass on motion is multiplicative (a tenfold heavier object is lifted slower
//!   by a similar factor whatever the base), so equal mass ratios should be equal steps.
//! - It does not depend on the dataset: adding a mass to the training set would shift a
//!   range-based normalisation and silently invalidate every trained model's input; log₁₀ is a
//!   fixed contract. The offset and scale a range-based map would add are one affine layer,
//!   which the network's first layer learns anyway.
//! - That range lands on −0.757 … 0.690, already unit scale and about centred, and the
//!   map is smooth and monotone beyond it: 0.05 kg is −1.30 and 10 kg is 1.0, a short and
//!   even extrapolation on both sides rather than the saturation a squashing map would give.

use burn::tensor::{Device, Tensor, TensorData};

use super::DiffusionError;
use crate::action::{ACTION_COUNT, Action};

/// The mass at which the feature is 0.
pub const REFERENCE_MASS_KG: f64 = 1.0;

/// Length of [`condition_vector`]: the mass feature, then one entry per [`Action`].
pub const CONDITION_DIM: usize = 1 + ACTION_COUNT;

/// log₁₀(`mass_kg` / [`REFERENCE_MASS_KG`]), the network's view of the mass (see the module
/// docs for why this normalisation).
///
/// # Errors
///
/// [`DiffusionError::InvalidMass`] unless `mass_kg` is finite and positive.
pub fn mass_feature(mass_kg: f64) -> Result<f32, DiffusionError> {
    if !(mass_kg.is_finite() && mass_kg > 0.0) {
        return Err(DiffusionError::InvalidMass { mass_kg });
    }
    Ok(((mass_kg.ln() - REFERENCE_MASS_KG.ln()) / std::f64::consts::LN_10) as f32)
}

/// [mass feature, one-hot action…]: the per-sample conditioning c. `None` leaves all six
/// action entries 0, a condition no shipped network saw in training (each trained on its
/// clips' actions, with no condition dropout): the pipeline always names an action, a drawn
/// path's included, and a library caller that passes `None` gets what the networks make of
/// an input outside their data.
///
/// # Errors
///
/// [`DiffusionError::InvalidMass`] as [`mass_feature`].
///
/// # Example
///
/// ```
/// use macs_core::action::Action;
/// use macs_core::diffusion::condition_vector;
///
/// let c = condition_vector(10.0, Some(Action::Lift))?;
/// assert_eq!(c, [1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
/// # Ok::<(), macs_core::diffusion::DiffusionError>(())
/// ```
pub fn condition_vector(
    mass_kg: f64,
    action: Option<Action>,
) -> Result<[f32; CONDITION_DIM], DiffusionError> {
    let mut vector = [0.0; CONDITION_DIM];
    vector[0] = mass_feature(mass_kg)?;
    if let Some(action) = action {
        vector[1..].copy_from_slice(&action.one_hot());
    }
    Ok(vector)
}

/// `condition` `[batch, CONDITION_DIM]` with the mass feature zeroed: what a network trained
/// without mass conditioning (the ablation of the paper's Table 4) sees, whatever the mass.
pub fn without_mass(condition: Tensor<2>) -> Tensor<2> {
    with_mass_gain(condition, 0.0)
}

/// `condition` `[batch, CONDITION_DIM]` with the mass feature multiplied by `gain` and the
/// action left alone.
///
/// A network's first layer could learn any gain itself, but Adam moves each weight by about
/// the learning rate per step whatever its gradient, so the size of a feature sets how far a
/// short run can take the network's response to it. The heavy training masses (2 to 4.9 kg)
/// span only 0.39 of log₁₀ mass; a gain is how a model asks for a steeper response to them
/// without changing the feature's contract ([`mass_feature`]).
pub fn with_mass_gain(condition: Tensor<2>, gain: f32) -> Tensor<2> {
    let mut scale = [1.0f32; CONDITION_DIM];
    scale[0] = gain;
    let scale: Tensor<2> = Tensor::from_data(
        TensorData::new(scale.to_vec(), [1, CONDITION_DIM]),
        &condition.device(),
    );
    condition * scale // [batch, CONDITION_DIM]
}

/// Stacks per-sample condition vectors into the `[batch, CONDITION_DIM]` tensor a network
/// takes, in the device's default float dtype.
pub fn condition_tensor(rows: &[[f32; CONDITION_DIM]], device: &Device) -> Tensor<2> {
    let values: Vec<f32> = rows.iter().flatten().copied().collect();
    Tensor::from_data(TensorData::new(values, [rows.len(), CONDITION_DIM]), device)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn mass_feature_is_log10_and_extrapolates_smoothly() {
        assert_eq!(mass_feature(1.0).unwrap(), 0.0);
        assert!((mass_feature(10.0).unwrap() - 1.0).abs() < 1e-7);
        assert!((mass_feature(0.1).unwrap() + 1.0).abs() < 1e-7);
        // The training masses stay within unit scale.
        for mass in [0.175, 2.0, 3.6, 3.9, 4.9] {
            let f = mass_feature(mass).unwrap();
            assert!(f > -0.76 && f < 0.70, "{mass} kg -> {f}");
        }
        // Extrapolation to 0.05 and 10 kg: finite, monotone, and the step per mass ratio is
        // the same inside and outside the training range.
        let masses: Vec<f64> = (0..=40)
            .map(|i| 0.05 * 200f64.powf(f64::from(i) / 40.0))
            .collect();
        let features: Vec<f32> = masses.iter().map(|&m| mass_feature(m).unwrap()).collect();
        assert!(features.windows(2).all(|w| w[0] < w[1]));
        let steps: Vec<f32> = features.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(steps.iter().all(|s| (s - steps[0]).abs() < 1e-5));
        assert!((features[0] + 1.30103).abs() < 1e-5);
        assert!((features[40] - 1.0).abs() < 1e-5);
    }

    #[test]
    fn invalid_masses_are_errors() {
        for mass_kg in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let error = condition_vector(mass_kg, None).unwrap_err();
            assert!(matches!(error, DiffusionError::InvalidMass { .. }));
        }
    }

    #[test]
    fn condition_vector_is_mass_then_one_hot() {
        for action in Action::ALL {
            let c = condition_vector(2.0, Some(action)).unwrap();
            assert_eq!(c[0], mass_feature(2.0).unwrap());
            assert_eq!(c[1..], action.one_hot());
        }
        let none = condition_vector(2.0, None).unwrap();
        assert!(none[1..].iter().all(|&v| v == 0.0));
        let rows = [condition_vector(0.175, Some(Action::Throw)).unwrap(), none];
        let tensor = condition_tensor(&rows, &Device::flex());
        assert_eq!(tensor.dims(), [2, CONDITION_DIM]);
        let values = tensor.into_data().try_into_vec::<f32>().unwrap();
        assert_eq!(values[..CONDITION_DIM], rows[0]);
        assert_eq!(values[CONDITION_DIM..], rows[1]);
    }
}
