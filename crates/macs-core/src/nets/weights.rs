//! Loading a trained network: its config from JSON and its weights from a Burn record, with
//! every way a file can be wrong turned into a [`NetError`] that names the network; and
//! packing weights at half precision for shipping.
//!
//! # Why the shipped weights are f16
//!
//! The four networks hold about 8 M parameters, 31 MB as f32, over the size a repository
//! should carry. Stored as IEEE half precision (11-bit significand, a relative rounding error
//! of at most 2⁻¹¹ ≈ 4.9·10⁻⁴ per weight) they take half that, and the networks still compute
//! in f32: loading casts every tensor to the dtype of the model it is loaded into. Training
//! checkpoints stay f32, so a resumed run is still bit-exact.

use burn::module::{Module, ModuleMapper, Param};
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, FloatDType, Tensor};
use serde::Serialize;
use serde::de::DeserializeOwned;

use super::NetError;

/// A network config as read from a file: data, so checked before a network is built from it.
///
/// Building a network from a config asserts what Burn asserts (a GroupNorm's groups divide
/// its channels, kernels are not empty) and allocates what the sizes say; a config file with
/// a width of 10⁹ or 7 groups for 64 channels must be an error, not a panic or an
/// out-of-memory abort (both found by the `weights` fuzz target).
pub trait NetworkConfig: DeserializeOwned {
    /// Why these sizes cannot build a network, if they cannot.
    ///
    /// # Errors
    ///
    /// The reason, in words.
    fn check(&self) -> Result<(), String>;
}

/// The most parameters the largest config of any network may describe: 512 MB at f32 (the
/// largest, a VAE-GAN baseline at its limits, has 81 M; the shipped networks 0.08–3.2 M). Each
/// network's size limits keep its largest accepted config below it (a test builds every one
/// at its limits), so that a hand-edited `config.json` cannot make loading allocate
/// gigabytes before the weights are even read.
pub const MAX_PARAMETERS: usize = 128 << 20;

/// The widest 1D UNet base width a config may ask for: 4× the shipped HandDiff's.
pub const MAX_DIFFUSION_WIDTH: usize = 512;

/// The widest base width of HandDiff's 2D UNet, whose size grows with the square of it
/// (8× the paper's C = 16).
pub const MAX_CONV2D_WIDTH: usize = 128;

/// The longest diffusion a config may ask for.
pub const MAX_DIFFUSION_STEPS: usize = 10_000;

/// `value` (named `what`) is between 1 and `max`: a size a network can be built with here.
pub(crate) fn check_size(what: &str, value: usize, max: usize) -> Result<(), String> {
    if (1..=max).contains(&value) {
        Ok(())
    } else {
        Err(format!("{what} is {value}, outside 1..={max}"))
    }
}

/// `groups` GroupNorm groups divide `channels`.
pub(crate) fn check_groups(channels: usize, groups: usize) -> Result<(), String> {
    if groups > 0 && channels.is_multiple_of(groups) {
        Ok(())
    } else {
        Err(format!(
            "{groups} norm groups do not divide {channels} channels"
        ))
    }
}

/// Parses and checks the `config.json` of the network `model`.
///
/// # Errors
///
/// [`NetError::Config`] when the JSON is malformed, lacks a field, or describes sizes no
/// network can be built with ([`NetworkConfig::check`]).
pub fn parse_config<C: NetworkConfig>(json: &[u8], model: &'static str) -> Result<C, NetError> {
    let config: C = serde_json::from_slice(json).map_err(|error| NetError::Config {
        reason: format!("{model}: {error}"),
    })?;
    check_config(&config, model)?;
    Ok(config)
}

/// [`NetworkConfig::check`] as a [`NetError::Config`] naming `model`: loading and training
/// refuse the same configs with the same words.
pub(crate) fn check_config<C: NetworkConfig>(config: &C, model: &str) -> Result<(), NetError> {
    config.check().map_err(|reason| NetError::Config {
        reason: format!("{model}: {reason}"),
    })
}

/// The `config.json` text of a network config, the inverse of [`parse_config`].
///
/// # Errors
///
/// [`NetError::Config`] when serde cannot encode it (a non-finite statistic).
pub(crate) fn config_json(config: &impl Serialize) -> Result<String, NetError> {
    serde_json::to_string_pretty(config).map_err(|error| NetError::Config {
        reason: error.to_string(),
    })
}

/// `skeleton` (built from the config) with its parameters replaced by the record `weights`.
///
/// Burn checks every tensor's presence and shape, so weights of another config are refused
/// rather than half-loaded.
///
/// # Errors
///
/// [`NetError::Weights`] when the bytes are not a record, or a tensor is missing, unused or
/// of another shape.
pub fn load_weights<M: Module>(
    skeleton: M,
    weights: &[u8],
    model: &'static str,
) -> Result<M, NetError> {
    let fail = |error: burn::store::RecordError| NetError::Weights {
        model,
        reason: format!("{error}"),
    };
    let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(weights.to_vec()))
        .map_err(fail)?
        .cast_to_module_dtype();
    skeleton.try_load_record(record).map_err(fail)
}

/// The Burn record of `model` with every float parameter stored as f16 (see the module docs).
///
/// # Errors
///
/// [`NetError::Weights`] when the record cannot be encoded.
pub fn half_precision_weights<M: Module>(
    model: M,
    name: &'static str,
) -> Result<Vec<u8>, NetError> {
    struct Half;
    impl ModuleMapper for Half {
        fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
            param.map(|tensor| tensor.cast(FloatDType::F16))
        }
    }
    let bytes = model
        .map(&mut Half)
        .into_record()
        .into_bytes()
        .map_err(|error| NetError::Weights {
            model: name,
            reason: format!("{error}"),
        })?;
    Ok(bytes.to_vec())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::tensor::Device;

    use burn::module::Module;

    use super::*;
    use crate::nets::{
        BaselineConfig, BaselineKind, BaselineTarget, ConNetConfig, ContactDataStats,
        HandArchitecture, HandDataStats, HandDiffConfig, RatioNetConfig, RecognizerConfig,
        RecognizerInput, TrajDataStats, TrajDiffConfig,
    };

    /// `widest` (every size at its limit) passes its check, one more of each is refused, and
    /// the network it builds stays under [`MAX_PARAMETERS`].
    fn within_budget<C: NetworkConfig + Clone, M: Module>(
        widest: C,
        one_more: &[&dyn Fn(C) -> C],
        init: impl Fn(&C) -> M,
    ) -> usize {
        widest.check().unwrap();
        for grow in one_more {
            assert!(grow(widest.clone()).check().is_err(), "a limit moved");
        }
        let parameters = init(&widest).num_params();
        assert!(parameters <= MAX_PARAMETERS, "{parameters} parameters");
        parameters
    }

    #[test]
    fn statistics_no_data_could_give_are_refused() {
        let still = TrajDataStats {
            translation_std_m: [0.0; 3],
            ..TrajDataStats::IDENTITY
        };
        let mirrored = HandDataStats {
            scale_m: -0.09,
            ..HandDataStats::IDENTITY
        };
        let blank = ContactDataStats {
            keypoint_scale_m: 0.0,
            ..ContactDataStats::IDENTITY
        };
        let lost = TrajDataStats {
            translation_mean_m: [0.0, f32::NAN, 0.0],
            ..TrajDataStats::IDENTITY
        };
        let refusals = [
            TrajDiffConfig::new(still).check(),
            HandDiffConfig::new(mirrored, TrajDataStats::IDENTITY).check(),
            ConNetConfig::new(1336, blank).check(),
            RecognizerConfig::new(RecognizerInput::Both, blank).check(),
            BaselineConfig::new(
                BaselineKind::Vae,
                BaselineTarget::Trajectory,
                lost,
                HandDataStats::IDENTITY,
            )
            .check(),
        ];
        for (refusal, says) in refusals.into_iter().zip([
            "trajectory statistics: a scale of 0 m",
            "keypoint statistics: a scale of -0.09 m",
            "keypoint statistics: a scale of 0 m",
            "keypoint statistics: a scale of 0 m",
            "trajectory statistics: a mean of NaN m",
        ]) {
            let reason = refusal.unwrap_err();
            assert!(reason.contains(says), "{reason}");
        }
        TrajDiffConfig::new(TrajDataStats::IDENTITY)
            .check()
            .unwrap();
    }

    #[test]
    fn the_largest_config_of_every_network_stays_within_the_parameter_budget() {
        let device = Device::flex();
        let traj =
            TrajDiffConfig::new(TrajDataStats::IDENTITY).with_base_channels(MAX_DIFFUSION_WIDTH);
        within_budget(
            traj,
            &[&|c| c.with_base_channels(MAX_DIFFUSION_WIDTH + 8)],
            |c| c.init(&device),
        );
        let hand = HandDiffConfig::new(HandDataStats::IDENTITY, TrajDataStats::IDENTITY);
        for (architecture, max) in [
            (HandArchitecture::TEMPORAL1D, MAX_DIFFUSION_WIDTH),
            (HandArchitecture::CONV2D, MAX_CONV2D_WIDTH),
        ] {
            let widest = hand
                .clone()
                .with_architecture(architecture.with_base_channels(max));
            within_budget(
                widest,
                &[&|c| {
                    let wider = architecture.with_base_channels(max + 8);
                    c.with_architecture(wider)
                }],
                |c| c.init(&device),
            );
        }
        let contact = ConNetConfig::new(10_000, ContactDataStats::IDENTITY)
            .with_hidden_channels(1024)
            .with_kernel_size(31);
        within_budget(
            contact,
            &[
                &|c| ConNetConfig {
                    vertex_count: c.vertex_count + 1,
                    ..c
                },
                &|c| c.with_hidden_channels(1025),
                &|c| c.with_kernel_size(32),
            ],
            |c| c.init(&device),
        );
        let ratio = RatioNetConfig::new()
            .with_frames(2000)
            .with_path_points(2000)
            .with_first_hidden(2048)
            .with_second_hidden(2048);
        within_budget(
            ratio,
            &[
                &|c| c.with_frames(2001),
                &|c| c.with_path_points(2001),
                &|c| c.with_first_hidden(2049),
                &|c| c.with_second_hidden(2049),
            ],
            |c| c.init(&device),
        );
        let recognizer = RecognizerConfig::new(RecognizerInput::Both, ContactDataStats::IDENTITY)
            .with_hidden_channels(1024)
            .with_feature_dim(1024);
        within_budget(
            recognizer,
            &[&|c| c.with_hidden_channels(1025), &|c| {
                c.with_feature_dim(1025)
            }],
            |c| c.init(&device),
        );
        for target in [BaselineTarget::Trajectory, BaselineTarget::Hands] {
            let baseline = BaselineConfig::new(
                BaselineKind::VaeGan,
                target,
                TrajDataStats::IDENTITY,
                HandDataStats::IDENTITY,
            )
            .with_base_channels(MAX_DIFFUSION_WIDTH)
            .with_latent_channels(256)
            .with_discriminator_channels(1024);
            within_budget(
                baseline,
                &[
                    &|c| c.with_base_channels(MAX_DIFFUSION_WIDTH + 8),
                    &|c| c.with_latent_channels(257),
                    &|c| c.with_discriminator_channels(1025),
                ],
                |c| c.init(&device),
            );
        }
    }

    #[test]
    fn wrong_shapes_and_corrupt_bytes_are_named_errors() {
        let device = Device::flex();
        let small = TrajDiffConfig::new(TrajDataStats::IDENTITY).with_base_channels(8);
        let bytes = small
            .init(&device)
            .into_record()
            .into_bytes()
            .unwrap()
            .to_vec();
        assert!(load_weights(small.init(&device), &bytes, "traj").is_ok());

        let wider = small.clone().with_base_channels(16);
        let error = load_weights(wider.init(&device), &bytes, "traj").unwrap_err();
        assert!(
            matches!(error, NetError::Weights { model: "traj", .. }),
            "{error}"
        );
        let truncated = &bytes[..bytes.len() / 2];
        assert!(load_weights(small.init(&device), truncated, "traj").is_err());
        let garbage = load_weights(small.init(&device), b"not a record", "traj").unwrap_err();
        assert!(garbage.to_string().contains("traj"), "{garbage}");

        let config: Result<TrajDiffConfig, _> = parse_config(b"{\"base_channels\": 8}", "traj");
        assert!(matches!(config, Err(NetError::Config { .. })));
    }

    #[test]
    fn half_precision_weights_are_half_the_size_and_compute_the_same_to_f16_rounding() {
        use crate::diffusion::{NoiseSource, condition_tensor, condition_vector};
        let device = Device::flex();
        let config = TrajDiffConfig::new(TrajDataStats::IDENTITY).with_base_channels(16);
        let model = config.init(&device);
        let full = model.clone().into_record().into_bytes().unwrap().len();
        let half = half_precision_weights(model.clone(), "traj").unwrap();
        assert!(half.len() * 10 < full * 6, "{} of {full} bytes", half.len());
        let loaded = load_weights(config.init(&device), &half, "traj").unwrap();
        let x: Tensor<3> = NoiseSource::new(2).gaussian([1, 21, 8], &device);
        let c = condition_tensor(&[condition_vector(1.0, None).unwrap()], &device);
        let a = model.forward(x.clone(), &[3], c.clone());
        let b = loaded.forward(x, &[3], c);
        let scale = a.clone().abs().max().into_scalar::<f32>();
        let error = (a - b).abs().max().into_scalar::<f32>();
        assert!(error < 5e-3 * scale, "error {error} at scale {scale}");
        assert!(error > 0.0, "f16 rounding should be visible");
    }
}
