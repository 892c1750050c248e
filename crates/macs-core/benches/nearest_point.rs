//! Nearest-point throughput on a 5120-triangle bumpy sphere (0.1 m), the size of the default
//! object: query points in a ±5 mm shell around the surface (the fitter's and the metrics'
//! case) in random and in spatially coherent order, far away (0.3–1 m), and an 80/20 mix;
//! plus the parallel batch and the surface build (BVH and pseudonormals).
//!
//! `cargo bench -p macs-core --bench nearest_point`; add `-- --quick` for a short run.
#![allow(missing_docs)]
#![allow(clippy::expect_used, reason = "a benchmark with fixed, valid inputs")]

use std::hint::black_box;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use macs_core::mesh::TriMesh;
use macs_core::object::shapes::sphere;
use macs_core::object::{Surface, SurfaceQuery};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const QUERIES: usize = 10_000;

fn random_unit(rng: &mut ChaCha8Rng) -> DVec3 {
    loop {
        let v = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if v.length_squared() > 1e-3 && v.length_squared() <= 1.0 {
            return v.normalize();
        }
    }
}

/// An icosphere (level 4) with smooth radial bumps of up to about ±20 %.
fn bumpy_sphere(rng: &mut ChaCha8Rng) -> TriMesh {
    let waves: Vec<(DVec3, f64)> = (0..6)
        .map(|_| {
            (
                random_unit(rng) * rng.random_range(2.0..6.0),
                rng.random_range(0.0..6.3),
            )
        })
        .collect();
    let ball = sphere(1.0, 4).expect("valid sphere");
    let positions = ball
        .positions()
        .iter()
        .map(|&d| {
            let bump: f64 = waves
                .iter()
                .map(|(k, phase)| 0.035 * (k.dot(d) + phase).sin())
                .sum();
            d * 0.1 * (1.0 + bump)
        })
        .collect();
    TriMesh::new(positions, ball.triangles().to_vec()).expect("valid mesh")
}

/// Points within 5 mm of the surface: random surface points, jittered in random directions.
fn shell_points(mesh: &TriMesh, rng: &mut ChaCha8Rng) -> Vec<DVec3> {
    (0..QUERIES)
        .map(|_| {
            let t = rng.random_range(0..mesh.triangles().len());
            let [a, b, c] = mesh.triangle_corners(t);
            let (s, r) = (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
            let (s, r) = if s + r > 1.0 {
                (1.0 - s, 1.0 - r)
            } else {
                (s, r)
            };
            let on = a + s * (b - a) + r * (c - a);
            on + random_unit(rng) * rng.random_range(0.0..0.005)
        })
        .collect()
}

/// Points 0.3 to 1 m from the centre.
fn far_points(rng: &mut ChaCha8Rng) -> Vec<DVec3> {
    (0..QUERIES)
        .map(|_| random_unit(rng) * rng.random_range(0.3..1.0))
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mesh = bumpy_sphere(&mut rng);
    let surface = Surface::new(mesh.clone());
    let shell = shell_points(&mesh, &mut rng);
    let far = far_points(&mut rng);
    let mixed: Vec<DVec3> = shell
        .iter()
        .zip(&far)
        .enumerate()
        .map(|(i, (&s, &f))| if i % 5 == 4 { f } else { s })
        .collect();
    eprintln!(
        "mesh: {} triangles, {} BVH nodes",
        mesh.triangles().len(),
        surface.bvh().node_count()
    );

    // The same shell points in an order that walks around the object, as a fitter's
    // consecutive hand vertices do: caches stay warm between queries.
    let mut coherent = shell.clone();
    coherent.sort_by(|a, b| {
        let key = |p: &DVec3| ((p.y.atan2(p.x) * 20.0).floor(), p.z);
        key(a)
            .partial_cmp(&key(b))
            .unwrap_or(std::cmp::Ordering::Equal)
    });

    let mut group = c.benchmark_group("nearest_point");
    group.throughput(Throughput::Elements(QUERIES as u64));
    for (name, points) in [
        ("shell_5mm", &shell),
        ("shell_5mm_coherent", &coherent),
        ("far", &far),
        ("mixed_80_20", &mixed),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut sum = 0.0;
                for &p in points {
                    sum += surface.project_local_point(black_box(p)).signed_distance;
                }
                sum
            })
        });
    }
    group.bench_function("shell_5mm_parallel_batch", |b| {
        b.iter(|| surface.project_local_points(black_box(&shell)))
    });
    group.finish();

    let mut build = c.benchmark_group("surface_build");
    build.throughput(Throughput::Elements(mesh.triangles().len() as u64));
    build.bench_function("bvh_and_pseudonormals", |b| {
        b.iter_batched(|| mesh.clone(), Surface::new, BatchSize::SmallInput)
    });
    build.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
