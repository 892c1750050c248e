//! Posing one hand: forward kinematics, skinning every vertex, and the Jacobians the fitter needs.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use macs_core::hand::{HandModel, HandParams, HandPose, HandShape, HandTemplate, Side};

fn bench_hand(c: &mut Criterion) {
    let template = Arc::new(HandTemplate::procedural());
    let model = HandModel::new(template, Side::Right, HandShape::CANONICAL).unwrap();
    let params = HandParams {
        pose: HandPose::pinch(),
        ..HandParams::default()
    };
    let vertices = model.vertex_count() as u64;
    let mut group = c.benchmark_group("hand");
    group.bench_function("forward_kinematics_and_keypoint_jacobians", |b| {
        b.iter(|| {
            let posed = model.pose(black_box(&params));
            black_box(posed.skeleton().keypoint_jacobians())
        })
    });
    group.throughput(Throughput::Elements(vertices));
    group.bench_function("skin_all_vertices", |b| {
        b.iter(|| black_box(model.pose(black_box(&params)).vertices()))
    });
    group.bench_function("skin_all_vertices_with_jacobians", |b| {
        b.iter(|| {
            let posed = model.pose(black_box(&params));
            let jacobians: Vec<_> = (0..model.vertex_count())
                .map(|v| posed.vertex_jacobian(v))
                .collect();
            black_box(jacobians)
        })
    });
    group.finish();
}

criterion_group!(benches, bench_hand);
criterion_main!(benches);
