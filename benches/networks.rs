//! The learned stages one at a time, with the shipped weights on Burn's flex CPU backend:
//! one denoising step of TrajDiff and HandDiff at batch 1 and 16 (the network evaluation plus
//! the DDIM update, from fresh noise), a whole fast (DDIM-30) sample of each for one 120-frame
//! clip, ConNet's contacts for one clip and RatioNet's timing of one drawn path.
//!
//! `cargo bench --workspace --bench networks`; `bench/compare.sh` puts the denoising steps
//! beside PyTorch's. Results in BENCHMARKS.md.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use macs::core::action::Action;
use macs::core::burn::tensor::Device;
use macs::core::diffusion::{DdimOptions, Sampler};
use macs::core::nets::MotionRequest;
use macs::core::rotation::RigidTransform;

const FRAMES: usize = 120;

/// One step of DDIM: the first (and only) step of a one-step schedule.
fn one_step() -> Sampler {
    Sampler::Ddim(DdimOptions {
        sampling_steps: 1,
        ..DdimOptions::default()
    })
}

fn lift(mass_kg: f64) -> MotionRequest {
    MotionRequest {
        mass_kg,
        action: Some(Action::Lift),
    }
}

fn bench_networks(c: &mut Criterion) {
    let device = Device::flex();
    let traj = macs::weights::trajectory_generator(&device).unwrap();
    let hands = macs::weights::hand_generator(&device).unwrap();
    let contacts = macs::weights::contact_predictor(&device).unwrap();
    let ratio = macs::weights::ratio_net(&device).unwrap();
    let fast = Sampler::Ddim(DdimOptions::default());
    let request = lift(2.0);
    let sample = traj.sample(&[request], FRAMES, 1, &fast, &device).unwrap();
    let track: Vec<RigidTransform> = traj.poses(sample).unwrap().remove(0);
    let tracks = [track.as_slice()];

    let mut traj_group = c.benchmark_group("traj_diff");
    traj_group.sample_size(10);
    for batch in [1, 16] {
        let requests = vec![request; batch];
        traj_group.bench_function(BenchmarkId::new("sample_step", format!("b{batch}")), |b| {
            b.iter(|| {
                let x = traj.sample(&requests, FRAMES, 2, &one_step(), &device);
                x.unwrap().into_data()
            })
        });
    }
    traj_group.bench_function("sample_fast_120_frames", |b| {
        b.iter(|| {
            traj.sample(&[request], FRAMES, 3, &fast, &device)
                .unwrap()
                .into_data()
        })
    });
    traj_group.finish();

    let mut hand_group = c.benchmark_group("hand_diff");
    hand_group.sample_size(10);
    for batch in [1, 16] {
        let requests = vec![request; batch];
        let batch_tracks = vec![track.as_slice(); batch];
        hand_group.bench_function(BenchmarkId::new("sample_step", format!("b{batch}")), |b| {
            b.iter(|| {
                let sampler = one_step();
                hands
                    .sample(&batch_tracks, &requests, 4, &sampler, &device)
                    .unwrap()
            })
        });
    }
    hand_group.bench_function("sample_fast_120_frames", |b| {
        b.iter(|| {
            hands
                .sample(&tracks, &[request], 5, &fast, &device)
                .unwrap()
        })
    });
    hand_group.finish();

    let keypoints = hands
        .sample(&tracks, &[request], 6, &fast, &device)
        .unwrap()
        .remove(0);
    let mut other = c.benchmark_group("networks");
    other.sample_size(20);
    other.bench_function("con_net_120_frames", |b| {
        b.iter(|| {
            contacts
                .predict(&tracks, &[&keypoints], &[request], &device)
                .unwrap()
        })
    });
    let path: Vec<[f64; 3]> = (0..50)
        .map(|i| {
            let s = f64::from(i) / 49.0;
            [0.3 * s - 0.15, 1.05 + 0.1 * (3.0 * s).sin(), -0.35]
        })
        .collect();
    other.bench_function("ratio_net_ntt", |b| {
        b.iter(|| ratio.ntt(&path, 2.0, &device).unwrap())
    });
    other.finish();
}

criterion_group!(benches, bench_networks);
criterion_main!(benches);
