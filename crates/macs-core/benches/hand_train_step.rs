//! One HandDiff training step (forward, backward, Adam) for each architecture at its default
//! width (2D UNet C = 16, temporal 1D UNet C = 128) at the training batch size, 32 clips × 120
//! frames, on Burn's flex CPU backend: the number that decides how many steps an hour buys.
//! Trained as `macs train hand` does by default (x₀ prediction, edge frame padding, which only
//! the temporal network uses). `bench/compare.sh` puts the temporal one beside PyTorch's.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use burn::optim::AdamConfig;
use burn::tensor::Device;
use criterion::{Criterion, criterion_group, criterion_main};
use macs_core::data::Clip;
use macs_core::diffusion::{NoiseSource, Prediction};
use macs_core::nets::{
    FramePadding, HandArchitecture, HandDataStats, HandDiffConfig, HandLossWeights, TrajDataStats,
    hand_batch, hand_train_step,
};

fn bench_train_step(c: &mut Criterion) {
    let device = Device::flex().autodiff();
    let clips: Vec<Clip> = (0..32).map(|_| Clip::example(120, 16).unwrap()).collect();
    let hand_stats = HandDataStats::from_clips(&clips).unwrap();
    let traj_stats = TrajDataStats::from_clips(&clips).unwrap();
    let batch = hand_batch(&clips, &hand_stats, &traj_stats, &device).unwrap();
    let weights = HandLossWeights::new();
    let mut group = c.benchmark_group("hand_diff");
    group.sample_size(10);
    for (name, architecture) in [
        ("conv2d_c16", HandArchitecture::CONV2D),
        ("temporal1d_c128", HandArchitecture::TEMPORAL1D),
    ] {
        let config = HandDiffConfig::new(hand_stats, traj_stats)
            .with_architecture(architecture)
            .with_prediction(Prediction::Sample)
            .with_frame_padding(FramePadding::Edge);
        let schedule = config.schedule().unwrap();
        let mut model = Some(config.init(&device));
        let mut optimizer = AdamConfig::new().init();
        let mut noise = NoiseSource::new(0);
        group.bench_function(format!("train_step_{name}_batch32_120frames"), |b| {
            b.iter(|| {
                let (next, losses) = hand_train_step(
                    model.take().unwrap(),
                    &mut optimizer,
                    &batch,
                    &schedule,
                    config.prediction,
                    &mut noise,
                    &weights,
                    1e-4,
                    &device,
                )
                .unwrap();
                model = Some(next);
                losses
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_train_step);
criterion_main!(benches);
