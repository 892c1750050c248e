//! [`HandGenerator`]: a trained HandDiff with the config it was trained with, ready to sample
//! both hands' keypoints along object trajectories.

use burn::tensor::{Device, Tensor};
use glam::DVec3;

use super::batch_parts::{forward_in_parts, items};
use super::readback::floats;
use super::traj_generate::request_conditions;
use super::weights::{load_weights, parse_config};
use super::{
    HAND_CHANNELS, HandDiff, HandDiffConfig, MotionRequest, NetError, trajectory_from_poses,
};
use crate::diffusion::{NoiseSchedule, Sampler};
use crate::hand::KEYPOINT_COUNT;
use crate::rotation::RigidTransform;

/// Both hands' 21 keypoints (left first, MediaPipe order) in one frame, world metres.
pub type FrameKeypoints = [[DVec3; KEYPOINT_COUNT]; 2];

/// A trained HandDiff and its config (normalisations, diffusion length).
#[derive(Debug, Clone)]
pub struct HandGenerator {
    config: HandDiffConfig,
    model: HandDiff,
    schedule: NoiseSchedule,
}

impl HandGenerator {
    /// Pairs a model with the config it was built from.
    ///
    /// # Errors
    ///
    /// [`NetError::Diffusion`] for a config without diffusion steps.
    pub fn new(config: HandDiffConfig, model: HandDiff) -> Result<Self, NetError> {
        let schedule = config.schedule()?;
        Ok(Self {
            config,
            model,
            schedule,
        })
    }

    /// Loads a trained model from the `config.json` and `weights.bpk` bytes that
    /// `macs train hand` writes, onto `device`.
    ///
    /// # Errors
    ///
    /// [`NetError::Config`] for a malformed config, [`NetError::Weights`] for weights that do
    /// not fit it.
    pub fn load(config_json: &[u8], weights: &[u8], device: &Device) -> Result<Self, NetError> {
        let config: HandDiffConfig = parse_config(config_json, "hand")?;
        let model = load_weights(config.init(device), weights, "hand")?;
        Self::new(config, model)
    }

    /// The config the model was trained with.
    pub fn config(&self) -> &HandDiffConfig {
        &self.config
    }

    /// The radius of the reference vertices the model was trained with (the training sphere):
    /// the size in which any object's orientation is shown to it.
    pub fn reference_radius_m(&self) -> f64 {
        f64::from(self.config.traj_stats.vertex_scale_m) * 3f64.sqrt()
    }

    /// One two-hand keypoint sequence per request, along the object poses of the matching
    /// track (all tracks of one length), drawn with `sampler` from `seed`: per item, per frame,
    /// world metres (the network works relative to the object centre; the centre is added
    /// back here).
    ///
    /// # Errors
    ///
    /// [`NetError::EmptyBatch`] for no requests, [`NetError::ShapeMismatch`] when tracks and
    /// requests differ in number, [`NetError::FrameMismatch`] for tracks of different lengths,
    /// [`NetError::Diffusion`] for a mass the condition cannot encode, and
    /// [`NetError::NonFinite`] when a sample is not finite.
    pub fn sample(
        &self,
        tracks: &[&[RigidTransform]],
        requests: &[MotionRequest],
        seed: u64,
        sampler: &Sampler,
        device: &Device,
    ) -> Result<Vec<Vec<FrameKeypoints>>, NetError> {
        if requests.is_empty() {
            return Err(NetError::EmptyBatch);
        }
        if tracks.len() != requests.len() {
            return Err(NetError::ShapeMismatch {
                expected: "one object track per request",
                got: vec![tracks.len(), requests.len()],
            });
        }
        let radius_m = self.reference_radius_m();
        let trajectory = trajectory_from_poses(tracks, radius_m, &self.config.traj_stats, device)?;
        let frames = trajectory.dims()[2];
        let condition = request_conditions(requests, device)?; // [batch, 7]
        let network = |x_t: Tensor<3>, t: &[usize]| {
            forward_in_parts(t.len(), |range| {
                let x_t = items(&x_t, &range);
                let (trajectory, condition) =
                    (items(&trajectory, &range), items(&condition, &range));
                self.model.forward(x_t, &t[range], trajectory, condition) // [part, 126, frames]
            })
        };
        let mut predictor = self.config.prediction.predictor(&self.schedule, network);
        let shape = [requests.len(), HAND_CHANNELS, frames];
        let sample = sampler.sample(&self.schedule, &mut predictor, shape, device, seed)?;
        keypoints_along(self.config.hand_stats.denormalise(sample), tracks)
    }
}

/// The world keypoints per track and frame of object-relative keypoints `relative`
/// `[tracks, 126, frames]` in metres: each frame's object centre added back.
///
/// # Errors
///
/// [`NetError::NonFinite`] when a value is not finite, [`NetError::TensorData`] when the
/// tensor cannot be read.
pub(crate) fn keypoints_along(
    relative: Tensor<3>,
    tracks: &[&[RigidTransform]],
) -> Result<Vec<Vec<FrameKeypoints>>, NetError> {
    let frames = relative.dims()[2];
    let values = floats(relative)?; // [batch, 126, frames]
    if let Some(&bad) = values.iter().find(|v| !v.is_finite()) {
        return Err(NetError::NonFinite {
            quantity: "sampled keypoints",
            value: bad.into(),
        });
    }
    let at = |b: usize, channel: usize, f: usize| {
        f64::from(values[(b * HAND_CHANNELS + channel) * frames + f])
    };
    Ok(tracks
        .iter()
        .enumerate()
        .map(|(b, track)| {
            track
                .iter()
                .enumerate()
                .map(|(f, pose)| {
                    std::array::from_fn(|side| {
                        std::array::from_fn(|j| {
                            let k = 3 * (side * KEYPOINT_COUNT + j);
                            let local = DVec3::new(at(b, k, f), at(b, k + 1, f), at(b, k + 2, f));
                            pose.translation + local
                        })
                    })
                })
                .collect()
        })
        .collect())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::module::Module;

    use super::*;
    use crate::action::Action;
    use crate::diffusion::{DdimOptions, Prediction};
    use crate::nets::test_support::on_threads;
    use crate::nets::{HandArchitecture, HandDataStats, TrajDataStats};

    fn config(prediction: Prediction) -> HandDiffConfig {
        let hand_stats = HandDataStats {
            mean_m: [0.0, -0.05, 0.1],
            scale_m: 0.08,
        };
        let traj_stats = TrajDataStats {
            translation_mean_m: [0.0, 1.0, -0.3],
            translation_std_m: [0.1, 0.1, 0.02],
            vertex_scale_m: 0.05,
        };
        HandDiffConfig::new(hand_stats, traj_stats)
            .with_architecture(HandArchitecture::Temporal1d { base_channels: 16 })
            .with_diffusion_steps(10)
            .with_prediction(prediction)
    }

    fn track(frames: usize, x: f64) -> Vec<RigidTransform> {
        (0..frames)
            .map(|f| RigidTransform {
                translation: DVec3::new(x + 0.01 * f as f64, 1.0, -0.3),
                ..RigidTransform::IDENTITY
            })
            .collect()
    }

    #[test]
    fn a_loaded_generator_samples_world_keypoints_like_the_original() {
        let device = Device::flex();
        for prediction in [Prediction::Noise, Prediction::Sample] {
            let config = config(prediction);
            let model = config.init(&device);
            let weights = model.clone().into_record().into_bytes().unwrap().to_vec();
            let json = serde_json::to_vec(&config).unwrap();
            let original = HandGenerator::new(config, model).unwrap();
            let loaded = HandGenerator::load(&json, &weights, &device).unwrap();
            assert!((original.reference_radius_m() - 0.05 * 3f64.sqrt()).abs() < 1e-6);
            let (a, b) = (track(8, 0.0), track(8, 5.0));
            let requests = [
                MotionRequest {
                    mass_kg: 0.5,
                    action: Some(Action::Lift),
                },
                MotionRequest {
                    mass_kg: 4.0,
                    action: None,
                },
            ];
            let ddim = Sampler::Ddim(DdimOptions {
                sampling_steps: 3,
                ..DdimOptions::default()
            });
            let run = |generator: &HandGenerator| {
                generator
                    .sample(&[&a, &b], &requests, 7, &ddim, &device)
                    .unwrap()
            };
            let (first, second) = (run(&original), run(&loaded));
            assert_eq!(first, second, "{prediction:?}");
            assert_eq!((first.len(), first[0].len()), (2, 8));
            // The second track is 5 m further along x: its hands are around it, not the first.
            let wrist_x = |item: usize| first[item][0][1][0].x;
            assert!(
                wrist_x(1) - wrist_x(0) > 3.0,
                "{} {}",
                wrist_x(0),
                wrist_x(1)
            );
        }
    }

    #[test]
    fn a_batch_samples_the_same_bits_on_any_number_of_threads() {
        let device = Device::flex();
        let config = config(Prediction::Sample);
        let generator = HandGenerator::new(config.clone(), config.init(&device)).unwrap();
        let tracks: Vec<Vec<RigidTransform>> = (0..5).map(|k| track(8, k as f64)).collect();
        let views: Vec<&[RigidTransform]> = tracks.iter().map(Vec::as_slice).collect();
        let requests: Vec<MotionRequest> = [0.3, 1.0, 2.0, 4.0, 6.0]
            .into_iter()
            .map(|mass_kg| MotionRequest {
                mass_kg,
                action: Some(Action::Move),
            })
            .collect();
        let ddim = Sampler::Ddim(DdimOptions {
            sampling_steps: 3,
            ..DdimOptions::default()
        });
        let draw = |threads| {
            on_threads(threads, || {
                generator
                    .sample(&views, &requests, 7, &ddim, &device)
                    .unwrap()
            })
        };
        let whole = draw(1);
        assert_eq!(draw(3), whole);
        assert_eq!(draw(2), whole);
    }

    #[test]
    fn requests_and_tracks_must_pair_up() {
        let device = Device::flex();
        let config = config(Prediction::Noise);
        let generator = HandGenerator::new(config.clone(), config.init(&device)).unwrap();
        let request = MotionRequest {
            mass_kg: 1.0,
            action: None,
        };
        let one = track(4, 0.0);
        let sampler = Sampler::default();
        let error = generator
            .sample(&[&one, &one], &[request], 0, &sampler, &device)
            .unwrap_err();
        assert!(matches!(error, NetError::ShapeMismatch { .. }));
        let error = generator
            .sample(&[], &[], 0, &sampler, &device)
            .unwrap_err();
        assert_eq!(error, NetError::EmptyBatch);
    }
}
