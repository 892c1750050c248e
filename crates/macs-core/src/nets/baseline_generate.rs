//! [`BaselineGenerator`]: a trained [`Baseline`] with its config, sampling in the same terms as
//! [`TrajGenerator`](super::TrajGenerator) and [`HandGenerator`](super::HandGenerator), so the
//! evaluation can put a baseline where a diffusion model was.

use burn::tensor::Device;

use super::hand_generate::keypoints_along;
use super::traj_generate::request_conditions;
use super::weights::{load_weights, parse_config};
use super::{
    Baseline, BaselineConfig, BaselineTarget, FrameKeypoints, MotionRequest, NetError,
    traj_from_sample, trajectory_from_poses,
};
use crate::diffusion::NoiseSource;
use crate::rotation::RigidTransform;

/// A trained baseline and its config.
#[derive(Debug, Clone)]
pub struct BaselineGenerator {
    config: BaselineConfig,
    model: Baseline,
}

impl BaselineGenerator {
    /// Pairs a model with the config it was built from.
    pub fn new(config: BaselineConfig, model: Baseline) -> Self {
        Self { config, model }
    }

    /// Loads a trained baseline from the `config.json` and `weights.bpk` bytes that `macs train
    /// vae|vaegan` writes, onto `device`.
    ///
    /// # Errors
    ///
    /// [`NetError::Config`] for a malformed config, [`NetError::Weights`] for weights that do
    /// not fit it.
    pub fn load(config_json: &[u8], weights: &[u8], device: &Device) -> Result<Self, NetError> {
        let config: BaselineConfig = parse_config(config_json, "baseline")?;
        let model = load_weights(config.init(device), weights, "baseline")?;
        Ok(Self::new(config, model))
    }

    /// The config the model was trained with.
    pub fn config(&self) -> &BaselineConfig {
        &self.config
    }

    /// One object track of `frames` frames per request, z drawn from `seed`.
    ///
    /// # Errors
    ///
    /// [`NetError::WrongBaseline`] for a hand baseline, [`NetError::EmptyBatch`] for no
    /// requests, [`NetError::Diffusion`] for a mass the condition cannot encode, and the errors
    /// of [`traj_from_sample`].
    pub fn trajectories(
        &self,
        requests: &[MotionRequest],
        frames: usize,
        seed: u64,
        device: &Device,
    ) -> Result<Vec<Vec<RigidTransform>>, NetError> {
        self.expect(BaselineTarget::Trajectory)?;
        if requests.is_empty() {
            return Err(NetError::EmptyBatch);
        }
        let condition = request_conditions(requests, device)?; // [batch, 7]
        let mut noise = NoiseSource::new(seed);
        let sample = self.model.sample(condition, None, frames, &mut noise)?; // [batch, 21, frames]
        traj_from_sample(sample, &self.config.traj_stats)
    }

    /// One two-hand keypoint sequence per request along its object track (world metres, as
    /// [`HandGenerator::sample`](super::HandGenerator::sample)), z drawn from `seed`.
    ///
    /// # Errors
    ///
    /// [`NetError::WrongBaseline`] for a trajectory baseline, [`NetError::ShapeMismatch`] when
    /// tracks and requests differ in number, and the errors of [`trajectory_from_poses`].
    pub fn hands(
        &self,
        tracks: &[&[RigidTransform]],
        requests: &[MotionRequest],
        seed: u64,
        device: &Device,
    ) -> Result<Vec<Vec<FrameKeypoints>>, NetError> {
        self.expect(BaselineTarget::Hands)?;
        if tracks.len() != requests.len() {
            return Err(NetError::ShapeMismatch {
                expected: "one object track per request",
                got: vec![tracks.len(), requests.len()],
            });
        }
        let stats = &self.config.traj_stats;
        let radius_m = f64::from(stats.vertex_scale_m) * 3f64.sqrt();
        let trajectory = trajectory_from_poses(tracks, radius_m, stats, device)?;
        let frames = trajectory.dims()[2];
        let condition = request_conditions(requests, device)?; // [batch, 7]
        let mut noise = NoiseSource::new(seed);
        let sample = self
            .model
            .sample(condition, Some(trajectory), frames, &mut noise)?;
        keypoints_along(self.config.hand_stats.denormalise(sample), tracks)
    }

    fn expect(&self, target: BaselineTarget) -> Result<(), NetError> {
        if self.config.target == target {
            Ok(())
        } else {
            Err(NetError::WrongBaseline {
                expected: target.name(),
                got: self.config.target.name(),
            })
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::module::Module;

    use super::super::test_support::tiny_baseline;
    use super::*;
    use crate::action::Action;
    use crate::nets::BaselineKind;

    fn generator(target: BaselineTarget) -> (BaselineGenerator, Vec<u8>, Vec<u8>) {
        let device = Device::flex();
        let config = tiny_baseline(BaselineKind::Vae, target);
        let model = config.init(&device);
        let weights = model.clone().into_record().into_bytes().unwrap().to_vec();
        let json = serde_json::to_vec(&config).unwrap();
        (BaselineGenerator::new(config, model), json, weights)
    }

    #[test]
    fn a_loaded_baseline_samples_what_the_original_samples_and_keeps_to_its_target() {
        let device = Device::flex();
        let requests = [MotionRequest {
            mass_kg: 0.5,
            action: Some(Action::Throw),
        }; 2];
        let (original, json, weights) = generator(BaselineTarget::Trajectory);
        let loaded = BaselineGenerator::load(&json, &weights, &device).unwrap();
        let a = original.trajectories(&requests, 9, 4, &device).unwrap();
        let b = loaded.trajectories(&requests, 9, 4, &device).unwrap();
        assert_eq!(a, b);
        assert_eq!((a.len(), a[0].len()), (2, 9));
        assert_ne!(a[0], a[1], "two requests draw two latents");
        let tracks: Vec<&[RigidTransform]> = a.iter().map(Vec::as_slice).collect();
        assert!(matches!(
            original.hands(&tracks, &requests, 1, &device),
            Err(NetError::WrongBaseline { .. })
        ));

        let (hands, _, _) = generator(BaselineTarget::Hands);
        let keypoints = hands.hands(&tracks, &requests, 1, &device).unwrap();
        assert_eq!((keypoints.len(), keypoints[0].len()), (2, 9));
        assert!(matches!(
            hands.trajectories(&requests, 9, 4, &device),
            Err(NetError::WrongBaseline { .. })
        ));
    }
}
