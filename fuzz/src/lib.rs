//! What each fuzz target does with its input: the loaders of everything a user or a dataset
//! hands the library, followed through the first steps that use what they loaded. A target
//! passes when it returns; an `Err` is a correct answer to bad bytes, a panic, abort, hang or
//! runaway allocation is a bug.
//!
//! The workspace test `tests/fuzz_regressions.rs` includes this file and replays every corpus
//! and crash input through the same functions on stable Rust.

use std::io::Write as _;
use std::path::PathBuf;
use std::sync::Arc;

use macs::core::burn::tensor::Device;
use macs::core::data::{Clip, Manifest};
use macs::core::hand::rig_import::load_rigged_hand_from_slice;
use macs::core::hand::{HandModel, HandParams, HandPose, HandShape, Side};
use macs::core::nets::{
    ContactPredictor, HandGenerator, RatioNet, TrajGenerator, path_length, resample_path,
};
use macs::export::MotionRecord;
use macs::{ObjectShape, PathFormat, Playback, parse_drawn_path};

/// An OBJ mesh as a user's object: loaded, checked closed and hand-sized, built (BVH, mass
/// properties).
pub fn obj(data: &[u8]) {
    mesh_file(data, "obj");
}

/// A binary glTF (`.glb`) as a user's object, as [`obj`].
pub fn gltf(data: &[u8]) {
    mesh_file(data, "glb");
}

fn mesh_file(data: &[u8], extension: &str) {
    let path = scratch_file(extension, data);
    let _ = ObjectShape::Mesh(path).build(1.0);
}

/// A drawn path in both formats: parsed, measured, resampled, and timed by the shipped
/// RatioNet as the pipeline would (when it has two distinct finite points).
pub fn trajectory(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for format in [PathFormat::Csv, PathFormat::Json] {
        let Ok(points) = parse_drawn_path(text, format) else {
            continue;
        };
        let finite = points.iter().all(|p| p.iter().all(|c| c.is_finite()));
        if !finite || points.len() > 100_000 {
            continue;
        }
        let _ = path_length(&points);
        let _ = resample_path(&points, 720);
        if points.windows(2).any(|w| w[0] != w[1]) {
            RATIO.with(|ratio| {
                if let Some(ratio) = ratio {
                    let _ = ratio.ntt(&points, 1.0, &Device::flex());
                }
            });
        }
    }
}

/// A dataset's files: a clip (`.npz`) and a manifest (JSON), each from the same bytes.
pub fn dataset(data: &[u8]) {
    if let Ok(clip) = Clip::from_npz_bytes(data) {
        let _ = clip.to_npz_bytes();
    }
    let _ = Manifest::from_json(data);
}

/// A clip baked by `macs generate`, as a game reads it back: the same bytes as JSON and as NPZ,
/// each played at its ends and middle, then written again.
pub fn record(data: &[u8]) {
    for read in [
        MotionRecord::from_json_bytes(data),
        MotionRecord::from_npz_bytes(data),
    ] {
        let Ok(record) = read else {
            continue;
        };
        if let Ok(playback) = Playback::from_record(&record) {
            for time_s in [0.0, 0.5 * playback.duration_s(), f64::INFINITY] {
                let _ = playback.sample_at(time_s);
            }
        }
        let _ = record.to_json_bytes();
        let _ = record.to_npz_bytes();
    }
}

/// A rigged hand (`.glb`, or `.gltf` with embedded buffers) as a user's hand model, taken as
/// either side: imported, built into a model and posed as a fist.
pub fn rig(data: &[u8]) {
    for side in Side::BOTH {
        let Ok(template) = load_rigged_hand_from_slice(data, side) else {
            continue;
        };
        if let Ok(hand) = HandModel::new(Arc::new(template), side, HandShape::CANONICAL) {
            let fist = HandParams {
                pose: HandPose::fist(),
                ..HandParams::default()
            };
            let _ = hand.pose(&fist).vertices();
        }
    }
}

/// Network files: the first byte picks a network and whether the bytes are its config or its
/// weights; the other half is the shipped file, so each half is fuzzed against a valid partner.
pub fn weights(data: &[u8]) {
    let Some((&selector, bytes)) = data.split_first() else {
        return;
    };
    let device = Device::flex();
    let files = macs::weights::FILES;
    let network = files[usize::from(selector >> 1) % files.len()];
    let (config, weights) = if selector & 1 == 0 {
        (bytes, network.weights)
    } else {
        (network.config_json, bytes)
    };
    let _ = match network.name {
        "traj" | "traj_no_mass" => TrajGenerator::load(config, weights, &device).map(drop),
        "hand" => HandGenerator::load(config, weights, &device).map(drop),
        "contact" => ContactPredictor::load(config, weights, &device).map(drop),
        _ => RatioNet::load(config, weights, &device).map(drop),
    };
}

thread_local! {
    static RATIO: Option<RatioNet> = macs::weights::ratio_net(&Device::flex()).ok();
}

/// `data` in a file of this process's scratch folder, named with `extension` (the loaders pick
/// the format by extension).
fn scratch_file(extension: &str, data: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("macs-fuzz-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join(format!("input.{extension}"));
    if let Ok(mut file) = std::fs::File::create(&path) {
        let _ = file.write_all(data);
    }
    path
}
