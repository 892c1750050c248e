//! The shipped networks load from the library alone and behave as trained models; broken or
//! mismatched weight files are errors.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use macs::core::action::Action;
use macs::core::burn::tensor::Device;
use macs::core::diffusion::{BetaSchedule, DdimOptions, Sampler};
use macs::core::nets::{MotionRequest, NetError};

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
fn the_shipped_mass_free_model_guides_the_trajectories() {
    use macs::core::diffusion::GuidanceScale;
    let device = Device::flex();
    let free = macs::weights::mass_free_trajectory_generator(&device).unwrap();
    assert!(!free.config().mass_conditioned);
    let shipped = macs::weights::trajectory_generator(&device).unwrap();
    assert_eq!(
        shipped.mass_guidance().weight(),
        macs::weights::DEFAULT_MASS_GUIDANCE
    );
    let fast = Sampler::Ddim(DdimOptions {
        sampling_steps: 5,
        ..DdimOptions::default()
    });
    let draw = |generator: &macs::core::nets::TrajGenerator, mass_kg| {
        let request = MotionRequest {
            mass_kg,
            action: Some(Action::Pass),
        };
        generator
            .sample(&[request], 60, 11, &fast, &device)
            .unwrap()
            .into_data()
    };
    // The free model does not see the mass; guidance at w = 0 is that model.
    assert_eq!(draw(&free, 0.175), draw(&free, 4.9));
    let scaled = |weight| {
        let scale = GuidanceScale::new(weight).unwrap();
        shipped.clone().with_guidance_scale(scale).unwrap()
    };
    assert_eq!(draw(&scaled(0.0), 0.5), draw(&free, 0.5));
    assert_ne!(draw(&scaled(1.0), 0.5), draw(&scaled(2.0), 0.5));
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
fn the_shipped_hand_and_contact_models_give_keypoints_and_probabilities_for_both_hands() {
    use macs::core::glam::DVec3;
    use macs::core::rotation::RigidTransform;
    let device = Device::flex();
    let hands = macs::weights::hand_generator(&device).unwrap();
    assert_eq!(hands.config().diffusion_steps, 150);
    // Trained to start from pure noise, as its sampling does (`HandDiffConfig::beta_schedule`).
    assert_eq!(hands.config().beta_schedule, BetaSchedule::COSINE);
    let contacts = macs::weights::contact_predictor(&device).unwrap();
    let v = contacts.config().vertex_count;
    assert!(v > 500, "{v} vertices per hand");
    let centre = DVec3::new(0.0, 1.1, -0.35);
    let track = vec![RigidTransform::new(Default::default(), centre); 16];
    let request = MotionRequest {
        mass_kg: 3.6,
        action: Some(Action::Hold),
    };
    let ddim = Sampler::Ddim(DdimOptions {
        sampling_steps: 5,
        ..DdimOptions::default()
    });
    let keypoints = hands
        .sample(&[&track], &[request], 1, &ddim, &device)
        .unwrap()
        .remove(0);
    assert_eq!(keypoints.len(), 16);
    // Both hands are within arm's reach of the object they hold.
    for frame in &keypoints {
        for hand in frame {
            let distance = (hand[0] - centre).length();
            assert!(distance < 0.5, "wrist {distance} m from the object");
        }
    }
    let p = contacts
        .predict(&[&track], &[&keypoints], &[request], &device)
        .unwrap()
        .remove(0);
    assert_eq!(p.len(), 16);
    for frame in &p {
        assert_eq!((frame[0].len(), frame[1].len()), (v, v));
        assert!(frame.iter().flatten().all(|p| (0.0..=1.0).contains(p)));
    }
}

#[test]
fn the_shipped_diffusion_models_sample_the_same_bits_on_any_number_of_threads() {
    use macs::core::glam::DVec3;
    use macs::core::rotation::RigidTransform;
    // A batch is evaluated in one part per worker thread; at the shipped widths the parts must
    // still add up to the bits of one call, or a seed would mean different clips on
    // different machines.
    let on_threads = |threads: usize, run: &(dyn Fn() -> Vec<u8> + Sync)| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(run)
    };
    let device = Device::flex();
    let requests: Vec<MotionRequest> = [
        (0.3, Action::Throw),
        (2.0, Action::Lift),
        (4.9, Action::Hold),
    ]
    .map(|(mass_kg, action)| MotionRequest {
        mass_kg,
        action: Some(action),
    })
    .to_vec();
    let two_steps = Sampler::Ddim(DdimOptions {
        sampling_steps: 2,
        ..DdimOptions::default()
    });
    let trajectories = macs::weights::trajectory_generator(&device).unwrap();
    let draw_trajectories = || {
        let sample = trajectories.sample(&requests, 120, 9, &two_steps, &device);
        sample.unwrap().into_data().into_bytes().to_vec()
    };
    let whole = on_threads(1, &draw_trajectories);
    assert_eq!(on_threads(2, &draw_trajectories), whole);
    assert_eq!(on_threads(3, &draw_trajectories), whole);

    let hands = macs::weights::hand_generator(&device).unwrap();
    let tracks: Vec<Vec<RigidTransform>> = (0..3)
        .map(|k| {
            let centre = DVec3::new(0.2 * k as f64, 1.1, -0.35);
            vec![RigidTransform::new(Default::default(), centre); 24]
        })
        .collect();
    let views: Vec<&[RigidTransform]> = tracks.iter().map(Vec::as_slice).collect();
    let draw_hands = || {
        let keypoints = hands
            .sample(&views, &requests, 4, &two_steps, &device)
            .unwrap();
        let flat = keypoints.iter().flatten().flatten().flatten();
        flat.flat_map(|point| point.to_array().map(f64::to_le_bytes))
            .flatten()
            .collect()
    };
    let whole = on_threads(1, &draw_hands);
    assert_eq!(on_threads(2, &draw_hands), whole);
    assert_eq!(on_threads(3, &draw_hands), whole);
}

/// The shipped files of one network, read from the repository.
fn shipped(name: &str, file: &str) -> Vec<u8> {
    std::fs::read(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("assets/weights")
            .join(name)
            .join(file),
    )
    .unwrap()
}

#[test]
fn broken_or_mismatched_weight_files_are_errors_not_panics() {
    use macs::core::nets::{ContactPredictor, HandGenerator, TrajGenerator};
    let device = Device::flex();
    let (config, weights) = (
        shipped("traj", "config.json"),
        shipped("traj", "weights.bpk"),
    );
    assert!(TrajGenerator::load(&config, &weights, &device).is_ok());
    let truncated = &weights[..weights.len() / 2];
    assert!(
        TrajGenerator::load(&config, truncated, &device).is_err(),
        "truncated weights"
    );
    assert!(
        TrajGenerator::load(&config, b"", &device).is_err(),
        "empty weights"
    );
    assert!(
        TrajGenerator::load(b"{not json", &weights, &device).is_err(),
        "broken config"
    );
    // Another network's weights under this config, and this config's under another network.
    let hand = (
        shipped("hand", "config.json"),
        shipped("hand", "weights.bpk"),
    );
    assert!(
        TrajGenerator::load(&config, &hand.1, &device).is_err(),
        "hand weights as traj"
    );
    assert!(
        HandGenerator::load(&config, &weights, &device).is_err(),
        "traj config as hand"
    );
    assert!(
        ContactPredictor::load(&hand.0, &hand.1, &device).is_err(),
        "hand files as contact"
    );
    // A config that asks for another size than the weights hold.
    let wider = String::from_utf8(config.clone()).unwrap().replacen(
        "\"base_channels\": 64",
        "\"base_channels\": 96",
        1,
    );
    assert_ne!(
        wider.as_bytes(),
        config.as_slice(),
        "the config names its channel count"
    );
    assert!(
        TrajGenerator::load(wider.as_bytes(), &weights, &device).is_err(),
        "shape mismatch"
    );
    // Sizes no network can be built with are config errors, before anything is allocated
    // (the fuzzers found a panic on groups that do not divide the channels).
    let config_text = String::from_utf8(config).unwrap();
    for (from, to, expected) in [
        (
            "\"base_channels\": 64",
            "\"base_channels\": 60",
            "norm groups",
        ),
        (
            "\"base_channels\": 64",
            "\"base_channels\": 1000000000",
            "base_channels",
        ),
        (
            "\"base_channels\": 64",
            "\"base_channels\": 0",
            "base_channels",
        ),
        (
            "\"diffusion_steps\": 300",
            "\"diffusion_steps\": 0",
            "diffusion_steps",
        ),
    ] {
        let bad = config_text.replacen(from, to, 1);
        assert_ne!(bad, config_text, "{to}");
        let error = TrajGenerator::load(bad.as_bytes(), &weights, &device).unwrap_err();
        assert!(
            matches!(&error, NetError::Config { reason } if reason.contains(expected)),
            "{to}: {error}"
        );
    }
}
