//! Scenario tests of the synthetic capture: physics invariants, measured contacts against brute
//! force, penetration, and the mass trends on a small set of takes.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use macs_core::action::Action;
use macs_core::data::{Dataset, Split};
use macs_core::glam::DVec3;
use macs_core::hand::{HandModel, HandTemplate, Side};
use macs_core::mesh::TriMesh;
use macs_core::object::Object;
use macs_core::object::closest_point_on_triangle;
use macs_fit::capture::stats::{TRENDS, by_mass, clip_stats};
use macs_fit::capture::{
    CONTACT_DISTANCE_M, CaptureConfig, CapturedTake, ClipSettings, GRAVITY_M_S2, Subject, TakeSpec,
    TakeStyle, capture_dataset, capture_take, choreograph, remove_stale_clips, take_seed, to_clip,
};

const MASSES: [f64; 5] = [0.175, 2.0, 3.6, 3.9, 4.9];
const FPS: f64 = 30.0;

fn build_hands(subject: &Subject) -> [HandModel; 2] {
    let template = Arc::new(HandTemplate::procedural());
    Side::BOTH.map(|s| HandModel::new(template.clone(), s, subject.hand_shape).unwrap())
}

fn capture(
    subject: &Subject,
    hands: &[HandModel; 2],
    action: Action,
    mass_kg: f64,
    take: u32,
    frames: usize,
) -> CapturedTake {
    let object = Object::sphere(0.1, mass_kg).unwrap();
    let spec = TakeSpec {
        action,
        mass_kg,
        take,
        seed: take_seed(3, subject.id, action, take),
    };
    let settings = ClipSettings {
        frames,
        ..ClipSettings::default()
    };
    capture_take(subject, hands, &object, &spec, &settings).unwrap()
}

#[test]
fn no_stroke_asks_for_more_force_than_the_subject_has() {
    for subject in Subject::roster(5, 11) {
        for action in Action::ALL {
            for take in 0..3 {
                let style = TakeStyle::draw(&subject, take_seed(11, subject.id, action, take));
                for mass in MASSES {
                    let plan = choreograph(&subject, action, mass, &style, 4.0, FPS).unwrap();
                    for phase in plan.trajectory.phases() {
                        let hands = phase.support.hands();
                        if hands == 0 {
                            continue;
                        }
                        let budget = subject.force_budget_n(hands);
                        for i in 0..=200 {
                            let state = phase.state(phase.duration_s * i as f64 / 200.0);
                            let force = mass * (state.acceleration + DVec3::Y * GRAVITY_M_S2);
                            assert!(
                                force.length() <= budget * (1.0 + 1e-6),
                                "{action} {mass} kg, subject {}: {:.1} N > {budget:.1} N in {phase:?}",
                                subject.id,
                                force.length()
                            );
                        }
                    }
                }
            }
        }
    }
}

/// Second differences of the sampled centre over frames strictly inside flights.
fn flight_accelerations(take: &CapturedTake) -> Vec<DVec3> {
    let p: Vec<DVec3> = take.object_poses.iter().map(|p| p.translation).collect();
    (1..p.len() - 1)
        .filter(|&i| take.in_flight[i - 1] && take.in_flight[i] && take.in_flight[i + 1])
        .map(|i| (p[i + 1] - 2.0 * p[i] + p[i - 1]) * (FPS * FPS))
        .collect()
}

#[test]
fn throws_fly_ballistically_without_touching_the_hands() {
    let subject = Subject::draw(1, 3);
    let hands = build_hands(&subject);
    for mass in [0.175, 4.9] {
        let take = capture(&subject, &hands, Action::Throw, mass, 0, 60);
        let accelerations = flight_accelerations(&take);
        assert!(!accelerations.is_empty(), "{mass} kg: no flight");
        for a in accelerations {
            assert!(
                (a + DVec3::Y * GRAVITY_M_S2).length() < 0.01 * GRAVITY_M_S2,
                "{mass} kg: {a}"
            );
        }
        for (frame, flying) in take.in_flight.iter().enumerate() {
            if *flying {
                let touching = take.contacts[frame]
                    .iter()
                    .flatten()
                    .filter(|c| **c)
                    .count();
                assert_eq!(
                    touching, 0,
                    "{mass} kg frame {frame}: {touching} vertices touch in flight"
                );
            }
        }
    }
}

/// Distance from `x` to the closest triangle of `mesh`, by checking every triangle.
fn brute_force_distance(mesh: &TriMesh, x: DVec3) -> f64 {
    (0..mesh.triangles().len())
        .map(|t| x.distance(closest_point_on_triangle(x, mesh.triangle_corners(t)).point))
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn measured_contacts_agree_with_brute_force_and_penetration_stays_shallow() {
    let subject = Subject::draw(2, 3);
    let hands = build_hands(&subject);
    let mut frames = 0;
    let mut deep = 0;
    for (action, mass) in [
        (Action::Hold, 0.175),
        (Action::Lift, 4.9),
        (Action::Pass, 2.0),
    ] {
        let take = capture(&subject, &hands, action, mass, 1, 24);
        let object = Object::sphere(0.1, mass).unwrap();
        let mesh = object.mesh();
        for (i, frame) in take.frames.iter().enumerate().step_by(6) {
            let pose = take.object_poses[i];
            for h in 0..2 {
                for (v, x) in frame.vertices[h].iter().enumerate() {
                    let local = pose.inverse_transform_point(*x);
                    let distance = brute_force_distance(mesh, local);
                    let inside = local.length() < 0.097;
                    let expected = inside || distance <= CONTACT_DISTANCE_M;
                    // Points within a micrometre of the threshold may fall either way.
                    if (distance - CONTACT_DISTANCE_M).abs() > 1e-6 {
                        assert_eq!(
                            take.contacts[i][h][v], expected,
                            "{action} frame {i} hand {h} vertex {v}: {distance}"
                        );
                    }
                }
            }
        }
        for frame in &take.frames {
            frames += 1;
            if frame.diagnostics.iter().any(|d| d.max_penetration_mm > 5.0) {
                deep += 1;
            }
        }
        let touching: usize = take
            .contacts
            .iter()
            .map(|c| c[0].iter().chain(&c[1]).filter(|b| **b).count())
            .sum();
        assert!(touching > 0, "{action}: the hands never touch the object");
    }
    assert!(
        deep * 100 <= frames,
        "{deep} of {frames} frames penetrate deeper than 5 mm"
    );
}

fn small_config(seed: u64) -> CaptureConfig {
    CaptureConfig {
        seed,
        subjects: vec![0, 1],
        masses_kg: vec![0.175, 4.9],
        training_only_masses_kg: Vec::new(),
        actions: vec![Action::Throw, Action::Pass],
        takes: 2,
        held_out_subject: Some(1),
        held_out_takes: 1,
        clip: ClipSettings {
            frames: 16,
            ..ClipSettings::default()
        },
    }
}

/// Every file under `dir`, relative path → bytes.
fn files_of(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = BTreeMap::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            for (sub, bytes) in files_of(&path) {
                files.insert(Path::new(path.file_name().unwrap()).join(sub), bytes);
            }
        } else {
            files.insert(
                PathBuf::from(path.file_name().unwrap()),
                std::fs::read(&path).unwrap(),
            );
        }
    }
    files
}

#[test]
fn the_same_seed_writes_the_same_bytes_whatever_the_thread_count() {
    let config = small_config(5);
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    capture_dataset(&config, a.path(), "test", &|_, _| {}).unwrap();
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    one_thread
        .install(|| capture_dataset(&config, b.path(), "test", &|_, _| {}))
        .unwrap();
    let (fa, fb) = (files_of(a.path()), files_of(b.path()));
    assert_eq!(
        fa.len(),
        2 * 2 * 2 * 2 + 1,
        "{:?}",
        fa.keys().collect::<Vec<_>>()
    );
    assert_eq!(fa, fb);

    // The split follows the protocol, and the dataset reads back through the loader.
    let dataset = Dataset::open(a.path()).unwrap();
    let count = |split| dataset.clips(Some(split)).count();
    assert_eq!(count(Split::TestSubject), 8);
    assert_eq!(count(Split::TestTake), 4);
    assert_eq!(count(Split::Train), 4);
    for entry in dataset.clips(None) {
        let clip = dataset.load(entry).unwrap();
        assert_eq!(clip.frames(), 16);
    }

    // Another seed, other bytes; a rerun over a finished dataset keeps every clip.
    let c = tempfile::tempdir().unwrap();
    capture_dataset(&small_config(6), c.path(), "test", &|_, _| {}).unwrap();
    assert_ne!(files_of(c.path()), fa);
    capture_dataset(&config, a.path(), "test", &|_, _| {}).unwrap();
    assert_eq!(files_of(a.path()), fb);

    // A training-only mass adds training clips and leaves every other file but the manifest.
    let gaps = CaptureConfig {
        training_only_masses_kg: vec![1.0],
        ..config.clone()
    };
    capture_dataset(&gaps, a.path(), "test", &|_, _| {}).unwrap();
    let with_gap = files_of(a.path());
    let manifest = Path::new("manifest.json");
    let added: Vec<_> = with_gap.keys().filter(|k| !fb.contains_key(*k)).collect();
    assert_eq!(added.len(), 2, "{added:?}"); // one training take of one subject, two actions
    assert!(added.iter().all(|k| k.to_string_lossy().contains("_m1_")));
    assert!(fb.iter().all(|(k, v)| k == manifest || with_gap[k] == *v));
    let dataset = Dataset::open(a.path()).unwrap();
    let count = |split| dataset.clips(Some(split)).count();
    assert_eq!(
        (
            count(Split::Train),
            count(Split::TestTake),
            count(Split::TestSubject)
        ),
        (6, 4, 8)
    );

    // Captured again without the gap mass, the gap clips stay until the dataset is tidied as
    // a replacement: then the folder holds that protocol's files alone. The gap clips and a
    // killed write's temporary file go, a file capture never writes stays.
    let clips = a.path().join("clips");
    std::fs::write(clips.join(".s0_m0.175_throw_t00.npz.77-3.tmp"), b"half").unwrap();
    std::fs::write(clips.join("notes.txt"), b"mine").unwrap();
    let manifest = capture_dataset(&config, a.path(), "test", &|_, _| {}).unwrap();
    assert_eq!(files_of(a.path()).len(), fb.len() + 2 + 2);
    assert_eq!(remove_stale_clips(a.path(), &manifest).unwrap(), 3);
    let mut after = files_of(a.path());
    assert_eq!(
        after.remove(Path::new("clips/notes.txt")),
        Some(b"mine".to_vec())
    );
    assert_eq!(after, fb);
}

#[test]
fn heavier_spheres_move_slower_lower_and_rest_on_the_palms() {
    let template = Arc::new(HandTemplate::procedural());
    let subject = Subject::draw(0, 9);
    let hands = build_hands(&subject);
    let mut per_clip = Vec::new();
    for mass in MASSES {
        for action in [Action::Throw, Action::Lift, Action::Move, Action::Hold] {
            for take in 0..2 {
                let take = capture(&subject, &hands, action, mass, take, 120);
                let clip = to_clip(&take, subject.id, &hands, 0.1).unwrap();
                per_clip.push(clip_stats(&clip, &template));
            }
        }
    }
    let masses = by_mass(&per_clip);
    assert_eq!(masses.len(), 5);
    for trend in TRENDS {
        let values: Vec<f64> = masses.iter().map(trend.value).collect();
        assert!(trend.holds(&masses), "{}: {values:?}", trend.name);
        // Not flat: the lightest and heaviest differ clearly.
        let (first, last) = (values[0], values[4]);
        assert!(
            (first - last).abs() > 0.1 * first.abs().max(last.abs()),
            "{}: {values:?}",
            trend.name
        );
    }
}
