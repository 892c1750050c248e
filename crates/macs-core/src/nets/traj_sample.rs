//! [`traj_from_sample`]: a sampled `[batch, 21, frames]` tensor back to object poses, the
//! rotation recovered by Procrustes from the six reference vertices (Sec. 3.3.1), and its
//! inverse [`trajectory_from_poses`], which turns poses (sampled, or from a user's path) into
//! the conditioning input of HandDiff and ConNet.

use burn::tensor::{Device, Tensor, TensorData};
use glam::DVec3;

use super::readback::floats;
use super::{NetError, TRAJ_CHANNELS, TrajDataStats};
use crate::rotation::{RigidTransform, procrustes};

/// The template directions of the reference vertices, order +x, −x, +y, −y, +z, −z.
///
/// Unit length on purpose: the best rotation does not depend on the template's scale, so the
/// radius of the object is not needed to recover its orientation.
const TEMPLATE: [DVec3; 6] = [
    DVec3::X,
    DVec3::NEG_X,
    DVec3::Y,
    DVec3::NEG_Y,
    DVec3::Z,
    DVec3::NEG_Z,
];

/// Per sample, per frame, the object pose the (normalised) `sample` encodes: its rotation the
/// Procrustes fit of the template onto the denormalised reference vertices, its translation
/// the predicted centre (channels 0–2), not the fit's: the vertices are relative to the centre,
/// so the fit's own translation only measures how far their centroid strays from zero.
///
/// # Errors
///
/// [`NetError::ShapeMismatch`] unless `sample` is `[batch, 21, frames]`,
/// [`NetError::NonFinite`] for a NaN or infinite value, and [`NetError::Rotation`] when the
/// vertices of a frame determine no rotation (Procrustes failed).
///
/// # Example
///
/// ```
/// use burn::tensor::{Device, Tensor};
/// use macs_core::nets::{TrajDataStats, traj_from_sample};
///
/// let device = Device::flex();
/// // One frame at the origin with the unrotated template as its reference vertices.
/// let values = [
///     0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0,
///     1.0, 0.0, 0.0, -1.0f32,
/// ];
/// let sample = Tensor::<1>::from_floats(values, &device).reshape([1, 21, 1]);
/// let poses = traj_from_sample(sample, &TrajDataStats::IDENTITY)?;
/// assert!(poses[0][0].rotation.abs_diff_eq(glam::DQuat::IDENTITY, 1e-9));
/// # Ok::<(), macs_core::nets::NetError>(())
/// ```
pub fn traj_from_sample(
    sample: Tensor<3>,
    stats: &TrajDataStats,
) -> Result<Vec<Vec<RigidTransform>>, NetError> {
    let [batch, channels, frames] = sample.dims();
    if channels != TRAJ_CHANNELS {
        let got = vec![batch, channels, frames];
        return Err(NetError::ShapeMismatch {
            expected: "[batch, 21, frames]",
            got,
        });
    }
    let metres = stats.denormalise(sample); // [batch, 21, frames]
    let values = floats(metres)?;
    if let Some(&bad) = values.iter().find(|v| !v.is_finite()) {
        return Err(NetError::NonFinite {
            quantity: "sampled trajectory",
            value: bad.into(),
        });
    }
    let at = |b: usize, channel: usize, f: usize| {
        f64::from(values[(b * TRAJ_CHANNELS + channel) * frames + f])
    };
    (0..batch)
        .map(|b| {
            (0..frames)
                .map(|f| {
                    let point = |first: usize| {
                        DVec3::new(at(b, first, f), at(b, first + 1, f), at(b, first + 2, f))
                    };
                    let vertices: [DVec3; 6] = std::array::from_fn(|k| point(3 + 3 * k));
                    let fit =
                        procrustes(&TEMPLATE, &vertices).map_err(|source| NetError::Rotation {
                            sample: b,
                            frame: f,
                            source,
                        })?;
                    Ok(RigidTransform::new(fit.rotation, point(0)))
                })
                .collect()
        })
        .collect()
}

/// The normalised `[tracks, 21, frames]` tensor of object poses: channels 0–2 each pose's
/// translation, the rest the template of [`traj_from_sample`] at `radius_m`, rotated.
///
/// The networks were trained on one object size, so a caller passes the training radius
/// (√3 · `stats.vertex_scale_m` for a sphere) whatever the real object is: the reference
/// vertices then carry the orientation in the form the network knows, and the real geometry
/// enters only the fit.
///
/// # Errors
///
/// [`NetError::EmptyBatch`] for no tracks or an empty one, [`NetError::FrameMismatch`] when
/// the tracks differ in length, [`NetError::NonFinite`] for a NaN or infinite pose.
pub fn trajectory_from_poses(
    tracks: &[&[RigidTransform]],
    radius_m: f64,
    stats: &TrajDataStats,
    device: &Device,
) -> Result<Tensor<3>, NetError> {
    let frames = tracks.first().map_or(0, |track| track.len());
    if frames == 0 {
        return Err(NetError::EmptyBatch);
    }
    let mut values = Vec::with_capacity(tracks.len() * TRAJ_CHANNELS * frames);
    for (index, track) in tracks.iter().enumerate() {
        if track.len() != frames {
            let got = track.len();
            return Err(NetError::FrameMismatch {
                clip: index,
                expected: frames,
                got,
            });
        }
        let rows: Vec<[f64; TRAJ_CHANNELS]> = track
            .iter()
            .map(|pose| {
                let mut row = [0.0; TRAJ_CHANNELS];
                row[..3].copy_from_slice(&pose.translation.to_array());
                for (k, direction) in TEMPLATE.iter().enumerate() {
                    let vertex = pose.rotation * (*direction * radius_m);
                    row[3 + 3 * k..6 + 3 * k].copy_from_slice(&vertex.to_array());
                }
                row
            })
            .collect();
        if let Some(&bad) = rows.iter().flatten().find(|v| !v.is_finite()) {
            return Err(NetError::NonFinite {
                quantity: "object pose",
                value: bad,
            });
        }
        for channel in 0..TRAJ_CHANNELS {
            values.extend(rows.iter().map(|row| row[channel] as f32));
        }
    }
    let shape = [tracks.len(), TRAJ_CHANNELS, frames];
    let metres: Tensor<3> = Tensor::from_data(TensorData::new(values, shape), device);
    Ok(stats.normalise(metres)) // [tracks, 21, frames]
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use burn::tensor::Device;

    use super::super::test_support::{pose, tiny_clips};
    use super::super::trajectory_batch;
    use super::*;

    #[test]
    fn exact_reference_vertices_give_back_the_known_poses() {
        let device = Device::flex();
        let frames = 12;
        let clips = tiny_clips(3, frames);
        let stats = TrajDataStats::from_clips(&clips).unwrap();
        assert!(stats.translation_mean_m[1] > 0.5, "{stats:?}");
        assert!(
            (stats.vertex_scale_m - 0.05 / 3f32.sqrt()).abs() < 1e-4,
            "{stats:?}"
        );
        let batch = trajectory_batch(&clips, &stats, &device).unwrap();
        assert_eq!(batch.x0.dims(), [3, 21, frames]);
        assert_eq!(batch.condition.dims(), [3, 7]);
        let poses = traj_from_sample(batch.x0, &stats).unwrap();
        assert_eq!(poses.len(), 3);
        for (k, clip_poses) in poses.iter().enumerate() {
            assert_eq!(clip_poses.len(), frames);
            for (f, got) in clip_poses.iter().enumerate() {
                let (rotation, centre) = pose(k, f, frames);
                // f32 storage and normalisation: a few 1e-6 rad and µm.
                assert!(
                    got.rotation.dot(rotation).abs() > 1.0 - 1e-9,
                    "clip {k} frame {f}"
                );
                assert!(
                    (got.translation - centre).length() < 1e-5,
                    "clip {k} frame {f}"
                );
            }
        }
    }

    #[test]
    fn poses_become_the_clips_own_channels_and_come_back() {
        let device = Device::flex();
        let frames = 9;
        let clips = tiny_clips(2, frames);
        let stats = TrajDataStats::from_clips(&clips).unwrap();
        let tracks: Vec<Vec<RigidTransform>> = (0..2)
            .map(|k| {
                (0..frames)
                    .map(|f| {
                        let (rotation, centre) = pose(k, f, frames);
                        RigidTransform::new(rotation, centre)
                    })
                    .collect()
            })
            .collect();
        let views: Vec<&[RigidTransform]> = tracks.iter().map(Vec::as_slice).collect();
        let from_poses = trajectory_from_poses(&views, 0.05, &stats, &device).unwrap();
        let from_clips = trajectory_batch(&clips, &stats, &device).unwrap().x0;
        let error = (from_poses.clone() - from_clips)
            .abs()
            .max()
            .into_scalar::<f32>();
        assert!(error < 1e-4, "{error}");
        let back = traj_from_sample(from_poses, &stats).unwrap();
        for (got, want) in back.iter().flatten().zip(tracks.iter().flatten()) {
            assert!(got.rotation.dot(want.rotation).abs() > 1.0 - 1e-9);
            assert!((got.translation - want.translation).length() < 1e-5);
        }
        let short = [views[0], &views[1][..4]];
        let error = trajectory_from_poses(&short, 0.05, &stats, &device).unwrap_err();
        assert!(matches!(error, NetError::FrameMismatch { clip: 1, .. }));
        assert_eq!(
            trajectory_from_poses(&[], 0.05, &stats, &device).unwrap_err(),
            NetError::EmptyBatch
        );
    }

    #[test]
    fn bad_samples_are_errors() {
        let device = Device::flex();
        let wrong: Tensor<3> = Tensor::zeros([1, 20, 4], &device);
        let error = traj_from_sample(wrong, &TrajDataStats::IDENTITY).unwrap_err();
        assert!(matches!(error, NetError::ShapeMismatch { .. }));
        let nan: Tensor<3> = Tensor::zeros([1, 21, 4], &device).div_scalar(0.0);
        let error = traj_from_sample(nan, &TrajDataStats::IDENTITY).unwrap_err();
        assert!(matches!(error, NetError::NonFinite { .. }));
        assert_eq!(
            TrajDataStats::from_clips(&[]).unwrap_err(),
            NetError::EmptyBatch
        );
        let mut clips = tiny_clips(2, 6);
        clips.push(tiny_clips(1, 5).remove(0));
        let error = trajectory_batch(&clips, &TrajDataStats::IDENTITY, &device).unwrap_err();
        assert_eq!(
            error,
            NetError::FrameMismatch {
                clip: 2,
                expected: 6,
                got: 5
            }
        );
    }
}
