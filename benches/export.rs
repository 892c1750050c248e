//! Writing one synthesized 120-frame clip (shipped weights, fast sampler, default sphere) in
//! each export format, to bytes: skinned `.glb`, `.json` and `.npz`.
//!
//! `cargo bench --workspace --bench export`; results in BENCHMARKS.md.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use macs::core::action::Action;
use macs::export::{MotionRecord, motion_to_glb};
use macs::{Pipeline, Request};

fn bench_export(c: &mut Criterion) {
    let pipeline = Pipeline::load_default().unwrap();
    let motion = pipeline
        .synthesize(&Request::new(2.0, Action::Lift))
        .unwrap();
    let mut group = c.benchmark_group("export");
    group.sample_size(20);
    group.bench_function("glb_120_frames", |b| {
        b.iter(|| motion_to_glb(&motion, pipeline.hand_models()).unwrap())
    });
    group.bench_function("json_120_frames", |b| {
        b.iter(|| MotionRecord::of(&motion).to_json_bytes().unwrap())
    });
    group.bench_function("npz_120_frames", |b| {
        b.iter(|| MotionRecord::of(&motion).to_npz_bytes().unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench_export);
criterion_main!(benches);
