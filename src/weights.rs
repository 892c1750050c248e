//! The trained networks that ship with MACS, embedded in the library so that a game or tool
//! needs no files at run time and can never fall back to untrained weights.
//!
//! Each network is the `config.json` and f16 `weights.bpk` under `assets/weights/<name>/`,
//! produced by the command recorded in `assets/weights/README.md`. Loading checks every
//! tensor against the config; a mismatch is an error, not a silently different model.

use macs_core::burn::tensor::Device;
use macs_core::nets::{
    ConNet, ConNetConfig, HandDiff, HandDiffConfig, NetError, RatioNet, RatioNetConfig,
    TrajGenerator, load_weights, parse_config,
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

/// The shipped ConNet and its config (input normalisation, vertex count): per-vertex contact
/// probabilities of both hands.
///
/// # Errors
///
/// [`NetError`] if the embedded files do not load.
pub fn contact_net(device: &Device) -> Result<(ConNetConfig, ConNet), NetError> {
    let config: ConNetConfig = parse_config(
        include_bytes!("../assets/weights/contact/config.json"),
        "contact",
    )?;
    let net = load_weights(
        config.init(device),
        include_bytes!("../assets/weights/contact/weights.bpk"),
        "contact",
    )?;
    Ok((config, net))
}

/// The shipped HandDiff and its config (architecture, normalisation, diffusion steps): the
/// noise predictor of both hands' keypoints given the object trajectory, mass and action.
///
/// # Errors
///
/// [`NetError`] if the embedded files do not load.
pub fn hand_diff(device: &Device) -> Result<(HandDiffConfig, HandDiff), NetError> {
    let config: HandDiffConfig =
        parse_config(include_bytes!("../assets/weights/hand/config.json"), "hand")?;
    let net = load_weights(
        config.init(device),
        include_bytes!("../assets/weights/hand/weights.bpk"),
        "hand",
    )?;
    Ok((config, net))
}
