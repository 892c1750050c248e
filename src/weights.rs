//! The trained networks that ship with MACS, embedded in the library so that a game or tool
//! needs no files at run time and can never fall back to untrained weights.
//!
//! Each network is the `config.json` and f16 `weights.bpk` under `assets/weights/<name>/`,
//! produced by the command recorded in `assets/weights/README.md`. Loading checks every
//! tensor against the config; a mismatch is an error, not a silently different model.

use macs_core::burn::tensor::Device;
use macs_core::nets::{
    ContactPredictor, HandGenerator, NetError, RatioNet, RatioNetConfig, TrajGenerator,
    load_weights, parse_config,
};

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
    TrajGenerator::load(
        include_bytes!("../assets/weights/traj/config.json"),
        include_bytes!("../assets/weights/traj/weights.bpk"),
        device,
    )
}

/// The shipped RatioNet: the mass-dependent timing of a drawn path ([`RatioNet::ntt`]).
///
/// # Errors
///
/// [`NetError`] if the embedded files do not load.
pub fn ratio_net(device: &Device) -> Result<RatioNet, NetError> {
    let config: RatioNetConfig = parse_config(
        include_bytes!("../assets/weights/ratio/config.json"),
        "ratio",
    )?;
    load_weights(
        config.init(device),
        include_bytes!("../assets/weights/ratio/weights.bpk"),
        "ratio",
    )
}

/// The shipped ConNet: per-vertex contact probabilities of both hands from their keypoints
/// along the object's poses.
///
/// # Errors
///
/// [`NetError`] if the embedded files do not load.
pub fn contact_predictor(device: &Device) -> Result<ContactPredictor, NetError> {
    ContactPredictor::load(
        include_bytes!("../assets/weights/contact/config.json"),
        include_bytes!("../assets/weights/contact/weights.bpk"),
        device,
    )
}

/// The shipped HandDiff: both hands' keypoints along an object trajectory, for a mass and
/// action.
///
/// # Errors
///
/// [`NetError`] if the embedded files do not load.
pub fn hand_generator(device: &Device) -> Result<HandGenerator, NetError> {
    HandGenerator::load(
        include_bytes!("../assets/weights/hand/config.json"),
        include_bytes!("../assets/weights/hand/weights.bpk"),
        device,
    )
}
