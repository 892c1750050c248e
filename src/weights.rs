//! The trained networks that ship with MACS, embedded in the library so that a game or tool
//! needs no files at run time and can never fall back to untrained weights.
//!
//! Each network is the `config.json` and f16 `weights.bpk` under `assets/weights/<name>/`,
//! produced by the command recorded in `assets/weights/README.md`. Loading checks every
//! tensor against the config; a mismatch is an error, not a silently different model.

use macs_core::burn::tensor::Device;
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
const HAND: NetworkFiles = shipped!("hand");
const CONTACT: NetworkFiles = shipped!("contact");
const RATIO: NetworkFiles = shipped!("ratio");

/// The four shipped networks' files, for tools that handle them as bytes (the fuzz targets
/// pair a mutated file with its valid partner).
pub const FILES: [NetworkFiles; 4] = [TRAJ, HAND, CONTACT, RATIO];

/// The shipped TrajDiff: object trajectories from mass and action.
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
    TrajGenerator::load(TRAJ.config_json, TRAJ.weights, device)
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
