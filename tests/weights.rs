//! The shipped networks load from the library alone and behave as trained models.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use macs::core::action::Action;
use macs::core::burn::tensor::Device;
use macs::core::diffusion::{DdimOptions, Sampler};
use macs::core::nets::MotionRequest;

#[test]
fn the_shipped_trajectory_model_samples_reproducibly() {
    let device = Device::flex();
    let generator = macs::weights::trajectory_generator(&device).unwrap();
    let requests = [
        MotionRequest {
            mass_kg: 0.175,
            action: Some(Action::Lift),
        },
        MotionRequest {
            mass_kg: 4.9,
            action: Some(Action::Move),
        },
    ];
    let fast = Sampler::Ddim(DdimOptions {
        sampling_steps: 10,
        ..DdimOptions::default()
    });
    let sample = |seed| {
        generator
            .sample(&requests, 120, seed, &fast, &device)
            .unwrap()
    };
    let a = sample(5);
    assert_eq!(a.clone().into_data(), sample(5).into_data());
    assert_ne!(a.clone().into_data(), sample(6).into_data());
    let poses = generator.poses(a).unwrap();
    assert_eq!((poses.len(), poses[0].len()), (2, 120));
    // The object stays in the capture's working volume (the world frame is metres, Y up).
    for pose in poses.iter().flatten() {
        assert!(pose.translation.is_finite());
        assert!(pose.translation.length() < 3.0, "{:?}", pose.translation);
    }
}

#[test]
fn the_shipped_ratio_net_moves_a_heavy_object_off_slower() {
    let device = Device::flex();
    let net = macs::weights::ratio_net(&device).unwrap();
    let path: Vec<[f64; 3]> = (0..=50)
        .map(|i| [0.4 * i as f64 / 50.0, 1.0, 0.3])
        .collect();
    let light = net.ntt(&path, 0.175, &device).unwrap();
    let heavy = net.ntt(&path, 4.9, &device).unwrap();
    assert_eq!(light.len(), 120);
    assert_eq!(light[0], path[0]);
    let progress = |track: &[[f64; 3]], frame: usize| track[frame][0] / 0.4;
    // Along the path the whole way, never backwards.
    for track in [&light, &heavy] {
        assert!(track.windows(2).all(|w| w[1][0] >= w[0][0] - 1e-12));
        assert!(
            progress(track, 119) > 0.9,
            "ends at {}",
            progress(track, 119)
        );
    }
    assert!(
        progress(&heavy, 15) < progress(&light, 15),
        "after 0.5 s: heavy {} vs light {}",
        progress(&heavy, 15),
        progress(&light, 15)
    );
}

#[test]
fn the_shipped_contact_net_gives_probabilities_for_every_vertex_of_both_hands() {
    use macs::core::burn::tensor::Tensor;
    use macs::core::diffusion::{condition_tensor, condition_vector};
    let device = Device::flex();
    let (config, net) = macs::weights::contact_net(&device).unwrap();
    let v = config.vertex_count;
    assert!(v > 500, "{v} vertices per hand");
    let keypoints = Tensor::<3>::zeros([1, 126, 12], &device);
    let trajectory = Tensor::<3>::zeros([1, 21, 12], &device);
    let condition = condition_tensor(
        &[condition_vector(2.0, Some(Action::Lift)).unwrap()],
        &device,
    );
    let p = net.probabilities(keypoints, trajectory, condition);
    assert_eq!(p.dims(), [1, 2 * v, 12]);
    let values = p.into_data().try_into_vec::<f32>().unwrap();
    assert!(values.iter().all(|p| (0.0..=1.0).contains(p)));
}

#[test]
fn the_shipped_hand_model_predicts_noise_for_both_hands() {
    use macs::core::burn::tensor::Tensor;
    use macs::core::diffusion::{NoiseSource, condition_tensor, condition_vector};
    let device = Device::flex();
    let (config, net) = macs::weights::hand_diff(&device).unwrap();
    assert_eq!(config.diffusion_steps, 150);
    let x_t: Tensor<3> = NoiseSource::new(1).gaussian([1, 126, 16], &device);
    let trajectory = Tensor::<3>::zeros([1, 21, 16], &device);
    let condition = condition_tensor(
        &[condition_vector(3.6, Some(Action::Pass)).unwrap()],
        &device,
    );
    let eps = net.forward(x_t, &[100], trajectory, condition);
    assert_eq!(eps.dims(), [1, 126, 16]);
    let values = eps.into_data().try_into_vec::<f32>().unwrap();
    assert!(values.iter().all(|v| v.is_finite()));
}
