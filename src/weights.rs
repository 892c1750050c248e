//! The trained networks that ship with MACS, embedded in the library so that a game or tool
//! needs no files at run time and can never fall back to untrained weights.
//!
//! Each network is the `config.json` and f16 `weights.bpk` under `assets/weights/<name>/`,
//! produced by the command recorded in `assets/weights/README.md`. Loading checks every
//! tensor against the config; a mismatch is an error, not a silently different model.

use macs_core::burn::tensor::Device;
use macs_core::diffusion::GuidanceScale;
use macs_core::nets::{ContactPredictor, HandGenerator, NetError, RatioNet, TrajGenerator};

/// One shipped network's files.
#[derive(Debug, Clone, Copy)]
pub struct NetworkFiles {
    /// Its folder under `assets/weights/` (`traj`, `hand`, `contact`, `ratio`).
    pub name: &'static str,
    /// `config.json`.
    pub config_json: &'static [u8],
    /// `weights.bpk`.
    pub weights: &'static [u8],
}

macro_rules! shipped {
    ($name:literal) => {
        NetworkFiles {
            name: $name,
            config_json: include_bytes!(concat!("../assets/weights/", $name, "/config.json")),
            weights: include_bytes!(concat!("../assets/weights/", $name, "/weights.bpk")),
        }
    };
}

const TRAJ: NetworkFiles = shipped!("traj");
const TRAJ_NO_MASS: NetworkFiles = shipped!("traj_no_mass");
const HAND: NetworkFiles = shipped!("hand");
const CONTACT: NetworkFiles = shipped!("contact");
const RATIO: NetworkFiles = shipped!("ratio");

/// The shipped networks' files, for tools that handle them as bytes (the fuzz targets pair a
/// mutated file with its valid partner).
pub const FILES: [NetworkFiles; 5] = [TRAJ, HAND, CONTACT, RATIO, TRAJ_NO_MASS];

/// The masses (kg) the shipped TrajDiff and HandDiff were trained at span: the default
/// capture's five and the six it adds for training alone (assets/weights/README.md). ConNet
/// and RatioNet saw the five alone, 0.175–4.9 kg.
pub const TRAINED_MASS_KG: std::ops::RangeInclusive<f64> = 0.05..=5.5;

/// How far the shipped TrajDiff follows the mass beyond its own prediction, guided by the
/// shipped mass-free TrajDiff (see [`Guided`](macs_core::diffusion::Guided)).
///
/// 1 (off): in a 24-draw probe with the v4 pair, w = 1.5 matched the held-out clips'
/// accelerations better at 0.175, 3.6, 3.9 and 4.9 kg but worse at 2 kg, the mass the model
/// already follows least, and it doubles TrajDiff's cost (BENCHMARKS.md). It is a per-use
/// choice (`macs generate --mass-guidance`).
pub const DEFAULT_MASS_GUIDANCE: f32 = 1.0;

/// The shipped TrajDiff: object trajectories from mass and action, guided by the shipped
/// mass-free TrajDiff at [`DEFAULT_MASS_GUIDANCE`] (change it with
/// [`TrajGenerator::with_guidance_scale`]).
///
/// # Errors
///
/// [`NetError`] if the embedded files do not load (a broken build, not a user error).
///
/// # Example
///
/// ```
/// use macs::core::burn::tensor::Device;
/// use macs::core::nets::MotionRequest;
///
/// let device = Device::flex();
/// let generator = macs::weights::trajectory_generator(&device)?;
/// assert!(generator.config().mass_conditioned);
/// # Ok::<(), macs::core::nets::NetError>(())
/// ```
pub fn trajectory_generator(device: &Device) -> Result<TrajGenerator, NetError> {
    let scale = GuidanceScale::new(DEFAULT_MASS_GUIDANCE)?;
    TrajGenerator::load(TRAJ.config_json, TRAJ.weights, device)?
        .with_mass_guidance(mass_free_trajectory_generator(device)?, scale)
}

/// The shipped TrajDiff trained without mass (the ablation of the paper's Table 4), which
/// guides [`trajectory_generator`].
///
/// # Errors
///
/// [`NetError`] if the embedded files do not load.
pub fn mass_free_trajectory_generator(device: &Device) -> Result<TrajGenerator, NetError> {
    TrajGenerator::load(TRAJ_NO_MASS.config_json, TRAJ_NO_MASS.weights, device)
}

/// The shipped RatioNet: the mass-dependent timing of a drawn path ([`RatioNet::ntt`]).
///
/// # Errors
///
/// [`NetError`] if the embedded files do not load.
pub fn ratio_net(device: &Device) -> Result<RatioNet, NetError> {
    RatioNet::load(RATIO.config_json, RATIO.weights, device)
}

/// The shipped ConNet: per-vertex contact probabilities of both hands from their keypoints
/// along the object's poses.
///
/// # Errors
///
/// [`NetError`] if the embedded files do not load.
pub fn contact_predictor(device: &Device) -> Result<ContactPredictor, NetError> {
    ContactPredictor::load(CONTACT.config_json, CONTACT.weights, device)
}

/// The shipped HandDiff: both hands' keypoints along an object trajectory, for a mass and
/// action.
///
/// # Errors
///
/// [`NetError`] if the embedded files do not load.
pub fn hand_generator(device: &Device) -> Result<HandGenerator, NetError> {
    HandGenerator::load(HAND.config_json, HAND.weights, device)
}

#[cfg(test)]
mod tests {
    use macs_fit::capture::{GAP_MASSES_KG, TRAINING_MASSES_KG};

    use super::TRAINED_MASS_KG;

    #[test]
    fn the_trained_range_spans_the_default_capture() {
        let masses = || TRAINING_MASSES_KG.into_iter().chain(GAP_MASSES_KG);
        let lightest = masses().fold(f64::INFINITY, f64::min);
        let heaviest = masses().fold(0.0, f64::max);
        assert_eq!(TRAINED_MASS_KG, lightest..=heaviest);
    }
}
