//! One 120-frame clip end to end (TrajDiff → HandDiff → ConNet → fit) with the shipped weights,
//! with each sampler, and a drawn path (RatioNet instead of TrajDiff); and the start-up cost of
//! loading the shipped pipeline, with the mass-free TrajDiff it carries for guidance apart.
//!
//! `cargo bench --workspace --bench pipeline`; results in BENCHMARKS.md.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use macs::core::action::Action;
use macs::core::burn::tensor::Device;
use macs::{Pipeline, Request, SamplerChoice};

fn bench_pipeline(c: &mut Criterion) {
    let pipeline = Pipeline::load_default().unwrap();
    let mut group = c.benchmark_group("pipeline");
    group.sample_size(10);
    let lift = |sampler| Request {
        sampler,
        seed: 1,
        ..Request::new(2.0, Action::Lift)
    };
    group.bench_function("clip_120_frames_fast", |b| {
        let request = lift(SamplerChoice::Fast);
        b.iter(|| pipeline.synthesize(&request).unwrap())
    });
    group.bench_function("clip_120_frames_drawn_path_fast", |b| {
        let request = Request {
            trajectory: Some(vec![[-0.15, 1.05, -0.35], [0.15, 1.15, -0.35]]),
            ..lift(SamplerChoice::Fast)
        };
        b.iter(|| pipeline.synthesize(&request).unwrap())
    });
    group.bench_function("clip_120_frames_ddpm", |b| {
        let request = lift(SamplerChoice::Ddpm);
        b.iter(|| pipeline.synthesize(&request).unwrap())
    });
    group.finish();
}

fn bench_startup(c: &mut Criterion) {
    let mut group = c.benchmark_group("startup");
    group.sample_size(10);
    group.bench_function("load_default", |b| {
        b.iter(|| Pipeline::load_default().unwrap())
    });
    group.bench_function("mass_free_trajectory_generator", |b| {
        let device = Device::flex();
        b.iter(|| macs::weights::mass_free_trajectory_generator(&device).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench_pipeline, bench_startup);
criterion_main!(benches);
