//! [`ContactPredictor`]: a trained ConNet with its config, taking world-space keypoints and
//! object poses to the per-vertex contact probabilities the fitter wants.

use burn::tensor::{Device, Tensor, TensorData};

use super::traj_generate::request_conditions;
use super::weights::{load_weights, parse_config};
use super::{
    ConNet, ConNetConfig, FrameKeypoints, KEYPOINT_CHANNELS, MotionRequest, NetError,
    TrajDataStats, frame_probabilities, trajectory_from_poses,
};
use crate::hand::KEYPOINT_COUNT;
use crate::rotation::RigidTransform;

/// Per frame, the contact probability of every vertex, `[left, right]`.
pub type FrameContacts = [Vec<f32>; 2];

/// How far a track's centre may lie from the mean object position of ConNet's training
/// frames, in their standard deviations per axis, before the network is shown the track
/// moved. The centres of all 5592 clips of the default capture lie within 2.5 of them on
/// every axis, so captured tracks, and generated ones like them, are shown as they are.
pub const WORKSPACE_SIGMAS: f64 = 4.0;

/// A trained ConNet and its config (input normalisation, vertex count).
#[derive(Debug, Clone)]
pub struct ContactPredictor {
    config: ConNetConfig,
    model: ConNet,
}

impl ContactPredictor {
    /// Pairs a model with the config it was built from.
    pub fn new(config: ConNetConfig, model: ConNet) -> Self {
        Self { config, model }
    }

    /// Loads a trained model from the `config.json` and `weights.bpk` bytes that
    /// `macs train contact` writes, onto `device`.
    ///
    /// # Errors
    ///
    /// [`NetError::Config`] for a malformed config, [`NetError::Weights`] for weights that do
    /// not fit it.
    pub fn load(config_json: &[u8], weights: &[u8], device: &Device) -> Result<Self, NetError> {
        let config: ConNetConfig = parse_config(config_json, "contact")?;
        let model = load_weights(config.init(device), weights, "contact")?;
        Ok(Self::new(config, model))
    }

    /// The config the model was trained with.
    pub fn config(&self) -> &ConNetConfig {
        &self.config
    }

    /// Contact probabilities per item and frame for the world-space `keypoints` of both hands
    /// along the object poses of the matching track, under each request's mass and action.
    ///
    /// The object is shown to the network as the training sphere in the track's pose (see
    /// [`trajectory_from_poses`]); the keypoints are taken relative to its centre, as in
    /// training. A track centred outside the box of [`WORKSPACE_SIGMAS`] around the capture's
    /// mean object position (a game's world coordinates, say) is shown moved as a whole to the
    /// nearest centre inside it: the network reads the object's position as well as the hands'
    /// relative ones, and was trained only there, while contacts do not depend on where a
    /// motion happens.
    ///
    /// # Errors
    ///
    /// [`NetError::EmptyBatch`] for no requests, [`NetError::ShapeMismatch`] when tracks,
    /// keypoints and requests differ in number, [`NetError::FrameMismatch`] when a keypoint
    /// sequence and its track differ in length, [`NetError::Diffusion`] for a mass the
    /// condition cannot encode.
    pub fn predict(
        &self,
        tracks: &[&[RigidTransform]],
        keypoints: &[&[FrameKeypoints]],
        requests: &[MotionRequest],
        device: &Device,
    ) -> Result<Vec<Vec<FrameContacts>>, NetError> {
        if requests.is_empty() {
            return Err(NetError::EmptyBatch);
        }
        if tracks.len() != requests.len() || keypoints.len() != requests.len() {
            return Err(NetError::ShapeMismatch {
                expected: "one object track and one keypoint sequence per request",
                got: vec![tracks.len(), keypoints.len(), requests.len()],
            });
        }
        let stats = &self.config.stats;
        let radius_m = f64::from(stats.trajectory.vertex_scale_m) * 3f64.sqrt();
        let shown: Vec<Vec<RigidTransform>> = tracks
            .iter()
            .map(|track| into_workspace(track, &stats.trajectory))
            .collect();
        let shown: Vec<&[RigidTransform]> = shown.iter().map(Vec::as_slice).collect();
        let trajectory = trajectory_from_poses(&shown, radius_m, &stats.trajectory, device)?;
        let frames = trajectory.dims()[2];
        let mut values = Vec::with_capacity(requests.len() * KEYPOINT_CHANNELS * frames);
        for (index, (track, points)) in tracks.iter().zip(keypoints).enumerate() {
            if points.len() != frames {
                return Err(NetError::FrameMismatch {
                    clip: index,
                    expected: frames,
                    got: points.len(),
                });
            }
            for channel in 0..KEYPOINT_CHANNELS {
                let (point, axis) = (channel / 3, channel % 3);
                let (side, joint) = (point / KEYPOINT_COUNT, point % KEYPOINT_COUNT);
                values.extend(
                    track
                        .iter()
                        .zip(points.iter())
                        .map(|(pose, frame)| (frame[side][joint] - pose.translation)[axis] as f32),
                );
            }
        }
        let shape = [requests.len(), KEYPOINT_CHANNELS, frames];
        let keypoints_m: Tensor<3> = Tensor::from_data(TensorData::new(values, shape), device);
        let probabilities = self.model.probabilities(
            stats.normalise_keypoints(keypoints_m), // [batch, 126, frames]
            trajectory,                             // [batch, 21, frames]
            request_conditions(requests, device)?,  // [batch, 7]
        ); // [batch, 2V, frames]
        frame_probabilities(probabilities)
    }
}

/// `track` moved the least distance that puts its mean position inside the box of
/// [`WORKSPACE_SIGMAS`] standard deviations around the training frames' mean (not at all when
/// it is there already).
fn into_workspace(track: &[RigidTransform], stats: &TrajDataStats) -> Vec<RigidTransform> {
    let centre =
        track.iter().map(|p| p.translation).sum::<glam::DVec3>() / track.len().max(1) as f64;
    let mean = glam::DVec3::from(stats.translation_mean_m.map(f64::from));
    let reach = WORKSPACE_SIGMAS * glam::DVec3::from(stats.translation_std_m.map(f64::from));
    let shift = centre.clamp(mean - reach, mean + reach) - centre;
    track
        .iter()
        .map(|p| RigidTransform::new(p.rotation, p.translation + shift))
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::module::Module;
    use glam::DVec3;

    use super::super::test_support::tiny_clips;
    use super::super::{ContactDataStats, contact_batch};
    use super::*;
    use crate::data::Clip;

    /// The poses and world keypoints of a clip, as the pipeline would hand them over.
    fn world(clip: &Clip) -> (Vec<RigidTransform>, Vec<FrameKeypoints>) {
        let translation = clip.object_translation();
        let vertices = clip.object_reference_vertices();
        let poses: Vec<RigidTransform> = (0..clip.frames())
            .map(|f| {
                let point = |k: usize| {
                    DVec3::new(
                        f64::from(vertices[[f, k, 0]]),
                        f64::from(vertices[[f, k, 1]]),
                        f64::from(vertices[[f, k, 2]]),
                    )
                };
                let x = point(0).normalize();
                let y = point(2).normalize();
                let rotation = glam::DQuat::from_mat3(&glam::DMat3::from_cols(x, y, x.cross(y)));
                let centre = DVec3::new(
                    f64::from(translation[[f, 0]]),
                    f64::from(translation[[f, 1]]),
                    f64::from(translation[[f, 2]]),
                );
                RigidTransform::new(rotation, centre)
            })
            .collect();
        let keypoints = poses
            .iter()
            .enumerate()
            .map(|(f, pose)| {
                let local = clip.frame_keypoints(f);
                std::array::from_fn(|side| {
                    std::array::from_fn(|j| {
                        let p = local[side * KEYPOINT_COUNT + j];
                        pose.translation
                            + DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))
                    })
                })
            })
            .collect();
        (poses, keypoints)
    }

    /// `track` moved by `by`.
    fn translated(track: &[RigidTransform], by: DVec3) -> Vec<RigidTransform> {
        track
            .iter()
            .map(|p| RigidTransform::new(p.rotation, p.translation + by))
            .collect()
    }

    #[test]
    fn world_inputs_give_what_the_training_batch_gives() {
        let device = Device::flex();
        let clips = tiny_clips(2, 7);
        let stats = ContactDataStats::from_clips(&clips).unwrap();
        let config = ConNetConfig::new(4, stats).with_hidden_channels(16);
        let model = config.init(&device);
        let weights = model.clone().into_record().into_bytes().unwrap().to_vec();
        let json = serde_json::to_vec(&config).unwrap();
        let predictor = ContactPredictor::load(&json, &weights, &device).unwrap();

        let batch = contact_batch(&clips, &stats, 4, &device).unwrap();
        let expected = frame_probabilities(model.probabilities(
            batch.keypoints,
            batch.trajectory,
            batch.condition,
        ))
        .unwrap();
        let inputs: Vec<_> = clips.iter().map(world).collect();
        let tracks: Vec<&[RigidTransform]> = inputs.iter().map(|(p, _)| p.as_slice()).collect();
        let points: Vec<&[FrameKeypoints]> = inputs.iter().map(|(_, k)| k.as_slice()).collect();
        let requests: Vec<MotionRequest> = clips
            .iter()
            .map(|c| MotionRequest {
                mass_kg: c.mass_kg(),
                action: Some(c.action()),
            })
            .collect();
        let got = predictor
            .predict(&tracks, &points, &requests, &device)
            .unwrap();
        for (a, b) in got.iter().flatten().zip(expected.iter().flatten()) {
            for side in 0..2 {
                for (p, q) in a[side].iter().zip(&b[side]) {
                    assert!((p - q).abs() < 1e-4, "{p} vs {q}");
                }
            }
        }
        let error = predictor
            .predict(&tracks, &points[..1], &requests, &device)
            .unwrap_err();
        assert!(matches!(error, NetError::ShapeMismatch { .. }));

        // The same motions 20 m and 50 m away (a game's world coordinates): the network sees
        // both at the edge of its workspace, so they get one answer, which is that of the
        // motions moved to that edge.
        let moved = |by: DVec3| -> Vec<Vec<FrameContacts>> {
            let inputs: Vec<_> = inputs
                .iter()
                .map(|(poses, keypoints)| {
                    let poses = translated(poses, by);
                    let keypoints: Vec<FrameKeypoints> = keypoints
                        .iter()
                        .map(|f| f.map(|hand| hand.map(|k| k + by)))
                        .collect();
                    (poses, keypoints)
                })
                .collect();
            let tracks: Vec<&[RigidTransform]> = inputs.iter().map(|(p, _)| p.as_slice()).collect();
            let points: Vec<&[FrameKeypoints]> = inputs.iter().map(|(_, k)| k.as_slice()).collect();
            predictor
                .predict(&tracks, &points, &requests, &device)
                .unwrap()
        };
        let far = moved(DVec3::new(20.0, 0.0, -3.0));
        let farther = moved(DVec3::new(50.0, 0.0, -9.0));
        let biggest_difference = |a: &[Vec<FrameContacts>], b: &[Vec<FrameContacts>]| {
            let pairs = a.iter().flatten().zip(b.iter().flatten());
            pairs
                .flat_map(|(p, q)| (0..2).flat_map(move |s| p[s].iter().zip(&q[s])))
                .map(|(x, y)| (x - y).abs())
                .fold(0.0f32, f32::max)
        };
        assert!(biggest_difference(&far, &farther) < 1e-5);
        assert!(
            biggest_difference(&far, &got) > 1e-3,
            "the shift changes what the network sees, so the test can tell"
        );
        let stats = &predictor.config().stats.trajectory;
        for (track, _) in &inputs {
            let edge = into_workspace(&translated(track, DVec3::new(20.0, 0.0, -3.0)), stats);
            let centre = edge.iter().map(|p| p.translation).sum::<DVec3>() / edge.len() as f64;
            let x_edge = f64::from(stats.translation_mean_m[0])
                + WORKSPACE_SIGMAS * f64::from(stats.translation_std_m[0]);
            assert!((centre.x - x_edge).abs() < 1e-9, "{centre}");
            assert_eq!(
                into_workspace(track, stats),
                *track,
                "inside: shown as it is"
            );
        }
    }
}
