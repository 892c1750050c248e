//! Fitting a 120-frame two-hand clip. Two captured takes (consistent targets: the workload the
//! capture and the pipeline give the fitter), against the default sphere and against the same
//! sphere at 10k triangles, and a harder fixture: both hands hold an object
//! from its sides while it is lifted and turned, with contacts requested 2 cm from where the
//! keypoints hold them and millimetre noise on every keypoint, so every frame has work to do.
//! Against the default sphere (target ≤ 100 ms) and a 10k-triangle ellipsoid (≤ 250 ms).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use macs_core::action::Action;
use macs_core::glam::{DQuat, DVec3};
use macs_core::hand::{HandModel, HandParams, HandPose, HandShape, HandTemplate, Side};
use macs_core::mesh::TriMesh;
use macs_core::object::{Object, SurfaceQuery};
use macs_core::rotation::RigidTransform;
use macs_fit::capture::{ClipSettings, Subject, TakeSpec, plan_take, take_seed};
use macs_fit::{FitConfig, FittedFrame, FrameDiagnostics, SequenceTargets, fit_sequence};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const FRAMES: usize = 120;

fn holding_pose() -> HandPose {
    let mut pose = HandPose::REST;
    for (name, degrees) in [
        ("index_mcp_flexion", 30.0),
        ("middle_mcp_flexion", 30.0),
        ("ring_mcp_flexion", 30.0),
        ("pinky_mcp_flexion", 30.0),
        ("index_pip_flexion", 30.0),
        ("middle_pip_flexion", 30.0),
        ("ring_pip_flexion", 30.0),
        ("pinky_pip_flexion", 30.0),
        ("thumb_cmc_abduction", 30.0),
    ] {
        if let Some(k) = HandPose::index_of(name) {
            pose.set_angle_clamped(k, f64::to_radians(degrees));
        }
    }
    pose
}

/// Hands on either side of an object of half-width `reach_m`, palms facing it, in the object's
/// frame; the object then follows a lift with a quarter turn.
fn build_clip(hands: &[HandModel; 2], object: &Object, reach_m: f64) -> SequenceTargets {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let pose = holding_pose();
    // Hand frame: palm faces −Z, so a quarter turn about Y points the right palm at −X.
    let grips: [HandParams; 2] = [
        HandParams {
            translation: DVec3::new(-(reach_m + 0.022), -0.05, 0.0),
            rotation: DQuat::from_rotation_y(-std::f64::consts::FRAC_PI_2),
            pose,
        },
        HandParams {
            translation: DVec3::new(reach_m + 0.022, -0.05, 0.0),
            rotation: DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2),
            pose,
        },
    ];
    let contacts: [Vec<f32>; 2] = [0, 1].map(|h| {
        hands[h]
            .pose(&grips[h])
            .vertices()
            .iter()
            .map(|v| {
                if object.surface().local_distance(*v) < 0.004 {
                    0.9
                } else {
                    0.0
                }
            })
            .collect()
    });
    let mut targets = SequenceTargets::default();
    for frame in 0..FRAMES {
        let phase = frame as f64 / (FRAMES - 1) as f64;
        let object_pose = RigidTransform {
            translation: DVec3::new(0.0, 1.0 + 0.3 * (std::f64::consts::PI * phase).sin(), -0.35),
            rotation: DQuat::from_rotation_z(0.5 * std::f64::consts::PI * phase),
        };
        let keypoints = [0, 1].map(|h| {
            let mut k = hands[h].pose(&grips[h]).skeleton().keypoints();
            for p in &mut k {
                let noise = DVec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                *p = object_pose.transform_point(*p) + noise * 1e-3;
            }
            k
        });
        targets.keypoints.push(keypoints);
        targets.contact_probabilities.push(contacts.clone());
        targets.object_poses.push(object_pose);
    }
    targets
}

/// A closed ellipsoid of 10 000 well-shaped triangles (100 longitudes × 51 latitude rings). A
/// 10k-triangle cylinder made of 0.2 m slivers would measure the BVH's worst case, not fitting.
fn ellipsoid_mesh(radii: DVec3) -> TriMesh {
    const SEGMENTS: u32 = 100;
    const RINGS: u32 = 51;
    let mut positions = vec![DVec3::new(0.0, radii.y, 0.0)];
    for ring in 1..RINGS {
        let polar = std::f64::consts::PI * f64::from(ring) / f64::from(RINGS);
        for segment in 0..SEGMENTS {
            let azimuth = std::f64::consts::TAU * f64::from(segment) / f64::from(SEGMENTS);
            positions.push(DVec3::new(
                radii.x * polar.sin() * azimuth.cos(),
                radii.y * polar.cos(),
                -radii.z * polar.sin() * azimuth.sin(),
            ));
        }
    }
    positions.push(DVec3::new(0.0, -radii.y, 0.0));
    let bottom = positions.len() as u32 - 1;
    let at = |ring: u32, segment: u32| 1 + (ring - 1) * SEGMENTS + segment % SEGMENTS;
    let mut triangles = Vec::new();
    for s in 0..SEGMENTS {
        triangles.push([0, at(1, s), at(1, s + 1)]);
        triangles.push([bottom, at(RINGS - 1, s + 1), at(RINGS - 1, s)]);
        for ring in 1..RINGS - 1 {
            let (a, b, c, d) = (
                at(ring, s),
                at(ring, s + 1),
                at(ring + 1, s),
                at(ring + 1, s + 1),
            );
            triangles.push([a, c, d]);
            triangles.push([a, d, b]);
        }
    }
    let mesh = TriMesh::new(positions.clone(), triangles.clone()).unwrap();
    if mesh.signed_volume() > 0.0 {
        mesh
    } else {
        let flipped = triangles.into_iter().map(|[a, b, c]| [a, c, b]).collect();
        TriMesh::new(positions, flipped).unwrap()
    }
}

/// Prints what the fit did on a clip: evaluations per hand-frame and its quality.
fn report(name: &str, fitted: &[FittedFrame]) {
    let diagnostics: Vec<_> = fitted.iter().flat_map(|f| f.diagnostics.iter()).collect();
    let n = diagnostics.len() as f64;
    let mean =
        |of: fn(&FrameDiagnostics) -> f64| diagnostics.iter().map(|d| of(d)).sum::<f64>() / n;
    let penetration = diagnostics
        .iter()
        .map(|d| d.max_penetration_mm)
        .fold(0.0, f64::max);
    eprintln!(
        "{name}: {:.1} cost evaluations per hand-frame, keypoint error {:.2} mm, contact distance {:.2} mm, max penetration {penetration:.2} mm",
        mean(|d| d.iterations as f64),
        mean(|d| d.keypoint_error_mm),
        mean(|d| d.contact_distance_mm),
    );
}

fn bench_fit(c: &mut Criterion) {
    let template = Arc::new(HandTemplate::procedural());
    let hands = Side::BOTH
        .map(|side| HandModel::new(template.clone(), side, HandShape::CANONICAL).unwrap());
    let sphere = Object::sphere(0.1, 2.0).unwrap();
    let ellipsoid = Object::from_mesh(
        "ellipsoid",
        ellipsoid_mesh(DVec3::new(0.08, 0.12, 0.08)),
        2.0,
    )
    .unwrap();
    // The default sphere's shape at 10k triangles, for the captured takes: the same clip
    // against an eight times finer mesh measures what mesh size costs on a realistic workload.
    let fine_sphere =
        Object::from_mesh("sphere_10k", ellipsoid_mesh(DVec3::splat(0.1)), 2.0).unwrap();
    let config = FitConfig::default();
    let mut group = c.benchmark_group("fit_sequence_120_frames");
    group.sample_size(10);
    // The workload the capture and the pipeline give the fitter: consistent targets, hands that
    // hold the ball and move with it (a choreographed 4.9 kg lift and a 0.175 kg throw).
    let subject = Subject::draw(0, 2026);
    let shaped =
        Side::BOTH.map(|side| HandModel::new(template.clone(), side, subject.hand_shape).unwrap());
    for (name, object, action, mass_kg) in [
        ("sphere_captured_lift_4.9kg", &sphere, Action::Lift, 4.9),
        (
            "sphere_captured_throw_0.175kg",
            &sphere,
            Action::Throw,
            0.175,
        ),
        (
            "sphere_10k_tris_captured_lift_4.9kg",
            &fine_sphere,
            Action::Lift,
            4.9,
        ),
        (
            "sphere_10k_tris_captured_throw_0.175kg",
            &fine_sphere,
            Action::Throw,
            0.175,
        ),
    ] {
        let spec = TakeSpec {
            action,
            mass_kg,
            take: 0,
            seed: take_seed(2026, 0, action, 0),
        };
        let plan = plan_take(&subject, &shaped, &spec, &ClipSettings::default()).unwrap();
        report(
            name,
            &fit_sequence(&shaped, Some(object), &plan.targets, &config).unwrap(),
        );
        group.bench_function(name, |b| {
            b.iter(|| fit_sequence(&shaped, Some(object), &plan.targets, &config).unwrap())
        });
    }
    for (name, object, reach) in [
        ("sphere_1280_tris", &sphere, 0.1),
        ("ellipsoid_10k_tris", &ellipsoid, 0.08),
    ] {
        let targets = build_clip(&hands, object, reach);
        report(
            name,
            &fit_sequence(&hands, Some(object), &targets, &config).unwrap(),
        );
        group.bench_function(name, |b| {
            b.iter(|| fit_sequence(&hands, Some(object), &targets, &config).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench_fit);
criterion_main!(benches);
