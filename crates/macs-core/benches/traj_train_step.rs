//! One TrajDiff training step (forward, backward, Adam) with the default network (C = 64) at
//! the training batch size, 32 clips × 120 frames, on Burn's flex CPU backend, trained as
//! `macs train traj` does by default (x₀ prediction, edge frame padding: the shipped v3).
//! `bench/compare.sh` puts it beside PyTorch's step on the same network.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use burn::optim::AdamConfig;
use burn::tensor::Device;
use criterion::{Criterion, criterion_group, criterion_main};
use macs_core::data::Clip;
use macs_core::diffusion::{NoiseSource, Prediction};
use macs_core::nets::{
    BlockConditioning, FramePadding, TrajDataStats, TrajDiffConfig, TrajLossWeights, train_step,
    trajectory_batch,
};

fn bench_train_step(c: &mut Criterion) {
    let device = Device::flex().autodiff();
    let clips: Vec<Clip> = (0..32).map(|_| Clip::example(120, 16).unwrap()).collect();
    let stats = TrajDataStats::from_clips(&clips).unwrap();
    let config = TrajDiffConfig::new(stats)
        .with_prediction(Prediction::Sample)
        .with_frame_padding(FramePadding::Edge)
        .with_block_conditioning(BlockConditioning::ScaleShift);
    let schedule = config.schedule().unwrap();
    let batch = trajectory_batch(&clips, &stats, &device).unwrap();
    let mut model = Some(config.init(&device));
    let mut optimizer = AdamConfig::new().init();
    let mut noise = NoiseSource::new(0);
    let weights = TrajLossWeights::new();
    let mut group = c.benchmark_group("traj_diff");
    group.sample_size(10);
    group.bench_function("train_step_batch32_120frames", |b| {
        b.iter(|| {
            let (next, losses) = train_step(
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
    group.finish();
}

criterion_group!(benches, bench_train_step);
criterion_main!(benches);
