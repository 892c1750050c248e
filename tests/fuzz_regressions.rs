//! Replays the fuzz corpora and every crashing input the fuzzers found (`fuzz/corpus/<target>/`,
//! `fuzz/regressions/<target>/`) through the fuzz targets' own code, on stable Rust: an input
//! that once panicked must now return. The seed inputs are also checked to be valid, so the
//! corpora keep reaching past the first parse.

#[allow(dead_code, unreachable_pub)]
#[path = "../fuzz/src/lib.rs"]
mod targets;

use std::path::{Path, PathBuf};

use macs::core::burn::tensor::Device;
use macs::core::data::{Clip, Manifest};
use macs::core::hand::Side;
use macs::core::hand::rig_import::load_rigged_hand_from_slice;
use macs::core::nets::TrajGenerator;
use macs::export::MotionRecord;
use macs::{ObjectShape, PathFormat, Playback, parse_drawn_path};

/// What a fuzz target does with one input.
type Target = fn(&[u8]);

const TARGETS: [(&str, Target); 7] = [
    ("obj", targets::obj),
    ("gltf", targets::gltf),
    ("trajectory", targets::trajectory),
    ("dataset", targets::dataset),
    ("weights", targets::weights),
    ("record", targets::record),
    ("rig", targets::rig),
];

fn inputs(folder: &str, target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz")
        .join(folder)
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|entries| entries.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    files.retain(|p| p.is_file() && p.file_name().is_some_and(|n| n != ".gitkeep"));
    files.sort();
    files
}

fn seed(target: &str, name: &str) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target)
        .join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn every_corpus_and_crash_input_returns() {
    for (target, run) in TARGETS {
        let corpus = inputs("corpus", target);
        assert!(!corpus.is_empty(), "{target} has no seed corpus");
        for path in corpus.iter().chain(&inputs("regressions", target)) {
            let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            run(&bytes);
        }
    }
}

#[test]
fn the_seed_inputs_are_valid_so_fuzzing_starts_past_the_parsers() {
    let dir = tempfile::tempdir().unwrap();
    for (name, target) in [
        ("tetrahedron.obj", "obj"),
        ("cube.obj", "obj"),
        ("tetrahedron.glb", "gltf"),
    ] {
        let path = dir.path().join(name);
        std::fs::write(&path, seed(target, name)).unwrap();
        let object = ObjectShape::Mesh(path).build(1.0);
        assert!(object.is_ok(), "{name}: {object:?}");
    }
    let csv = String::from_utf8(seed("trajectory", "arc.csv")).unwrap();
    assert_eq!(parse_drawn_path(&csv, PathFormat::Csv).unwrap().len(), 12);
    let json = String::from_utf8(seed("trajectory", "line.json")).unwrap();
    assert_eq!(parse_drawn_path(&json, PathFormat::Json).unwrap().len(), 3);
    assert_eq!(
        Clip::from_npz_bytes(&seed("dataset", "clip_4_frames.npz"))
            .unwrap()
            .frames(),
        4
    );
    Manifest::from_json(&seed("dataset", "manifest.json")).unwrap();
    let traj = seed("weights", "traj_config.bin");
    let device = Device::flex();
    TrajGenerator::load(&traj[1..], macs::weights::FILES[0].weights, &device).unwrap();
    // The two record seeds hold the same clip, so each reaches as deep as the other.
    let json = MotionRecord::from_json_bytes(&seed("record", "lift_3_frames.json")).unwrap();
    let npz = MotionRecord::from_npz_bytes(&seed("record", "lift_3_frames.npz")).unwrap();
    assert_eq!(json, npz);
    assert_eq!(Playback::from_record(&json).unwrap().frame_count(), 3);
    let rig = seed("rig", "hands.glb");
    for side in Side::BOTH {
        let template = load_rigged_hand_from_slice(&rig, side);
        assert!(template.is_ok(), "{side:?}: {template:?}");
    }
}
