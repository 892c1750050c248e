//! The `.glb` export read back by the `gltf` crate (what Rust engines load it with), and
//! checked by the Khronos glTF validator.
//!
//! The validator is an npm package, not a Rust crate, so its test runs only where
//! `MACS_GLTF_VALIDATOR` names a folder it is installed in
//! (`npm install --prefix "$DIR" gltf-validator`, as `.ci/run` does); elsewhere it says so and
//! passes.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

use macs::core::action::Action;
use macs::core::glam::{DQuat, DVec3, EulerRot};
use macs::core::hand::{HandModel, HandParams, HandPose};
use macs::core::object::Object;
use macs::core::rotation::RigidTransform;
use macs::export::{motion_to_glb, write_glb};
use macs::fit::{FittedFrame, FrameDiagnostics};
use macs::{Motion, Request};

/// A short clip of both procedural hands opening and closing by a rising, turning sphere.
fn build_motion(hands: &[HandModel; 2], frames: usize) -> Motion {
    let poses = [HandPose::REST, HandPose::pinch(), HandPose::fist()];
    let hands_at = |k: usize| {
        let t = k as f64 / frames as f64;
        let params = [-1.0, 1.0].map(|side: f64| HandParams {
            translation: DVec3::new(0.12 * side, 1.0 + 0.1 * t, -0.3),
            rotation: DQuat::from_euler(EulerRot::YXZ, side * (0.4 + t), -0.3, side * 1.4),
            pose: poses[k % poses.len()],
        });
        FittedFrame {
            params,
            vertices: [0, 1].map(|h| hands[h].pose(&params[h]).vertices()),
            diagnostics: [FrameDiagnostics {
                keypoint_error_mm: 0.0,
                max_penetration_mm: 0.0,
                contact_distance_mm: 0.0,
                iterations: 0,
                converged: true,
                cost: 0.0,
            }; 2],
        }
    };
    let object_at = |k: usize| RigidTransform {
        rotation: DQuat::from_rotation_y(0.3 * k as f64),
        translation: DVec3::new(0.0, 1.0 + 0.01 * k as f64, -0.3),
    };
    Motion {
        request: Request::new(1.0, Action::Lift),
        fps: 30.0,
        object: Object::sphere(0.1, 1.0).unwrap(),
        object_poses: (0..frames).map(object_at).collect(),
        keypoints: Vec::new(),
        contacts: Vec::new(),
        hands: (0..frames).map(hands_at).collect(),
        warnings: Vec::new(),
        timings: Default::default(),
    }
}

fn validate(validator: &Path, file: &Path) {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scripts/validate_gltf.mjs");
    let output = Command::new("node")
        .arg(&script)
        .arg(file)
        .env("MACS_GLTF_VALIDATOR", validator)
        .output()
        .expect("MACS_GLTF_VALIDATOR is set, so `node` must be on the PATH");
    let report = String::from_utf8_lossy(&output.stdout);
    let summary = String::from_utf8_lossy(&output.stderr);
    println!("{report}");
    eprintln!("{summary}");
    assert!(
        output.status.success(),
        "the glTF validator rejected {}: {summary}",
        file.display()
    );
}

#[test]
fn exported_glb_passes_the_khronos_validator() {
    let Some(validator) = std::env::var_os("MACS_GLTF_VALIDATOR") else {
        eprintln!(
            "skipped: set MACS_GLTF_VALIDATOR to a folder with gltf-validator installed \
             (npm install --prefix DIR gltf-validator)"
        );
        return;
    };
    let hands = HandModel::procedural_pair().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let boxed = Object::cuboid(DVec3::splat(0.08), 2.0).unwrap();
    for (name, object) in [("sphere", None), ("box", Some(boxed))] {
        let mut motion = build_motion(&hands, 12);
        if let Some(object) = object {
            motion.object = object;
        }
        let file = dir.path().join(format!("{name}.glb"));
        write_glb(&motion, &hands, &file, false).unwrap();
        validate(Path::new(&validator), &file);
    }
}

#[test]
fn the_gltf_crate_reads_both_skins_every_joint_and_one_animation_channel_per_track() {
    let hands = HandModel::procedural_pair().unwrap();
    let motion = build_motion(&hands, 5);
    let bytes = motion_to_glb(&motion, &hands).unwrap();
    let (document, buffers, _) = gltf::import_slice(&bytes).unwrap();
    let skins: Vec<_> = document.skins().collect();
    assert_eq!(skins.len(), 2);
    for (skin, side) in skins.iter().zip(["left", "right"]) {
        let joints: Vec<String> = skin
            .joints()
            .map(|node| node.name().unwrap().to_owned())
            .collect();
        assert_eq!(joints.len(), 25);
        for joint in macs::core::hand::Joint::ALL {
            let name = format!("{side}-{}", joint.name());
            assert!(joints.contains(&name), "{name} missing from {joints:?}");
        }
    }
    assert_eq!(document.meshes().count(), 3, "two hands and the object");
    let object = document
        .nodes()
        .find(|n| n.name() == Some("object"))
        .unwrap();
    assert!(object.mesh().is_some());
    let animations: Vec<_> = document.animations().collect();
    assert_eq!(animations.len(), 1);
    assert_eq!(animations[0].name(), Some("lift"));
    // Per hand: wrist translation and rotation, and a rotation for each of the 17 joints that
    // bend; then the object's translation and rotation.
    let channels: Vec<_> = animations[0].channels().collect();
    assert_eq!(channels.len(), 2 * (2 + 17) + 2);
    let reader = channels[0].reader(|b| Some(&buffers[b.index()]));
    let times: Vec<f32> = reader.read_inputs().unwrap().collect();
    assert_eq!(times.len(), 5);
    assert!((times[4] - 4.0 / 30.0).abs() < 1e-6, "{times:?}");
    // The object's translation channel plays back the motion's object poses.
    let track = channels
        .iter()
        .find(|c| {
            c.target().node().name() == Some("object")
                && c.target().property() == gltf::animation::Property::Translation
        })
        .unwrap();
    let reader = track.reader(|b| Some(&buffers[b.index()]));
    let Some(gltf::animation::util::ReadOutputs::Translations(values)) = reader.read_outputs()
    else {
        panic!("the object's translation track holds translations");
    };
    for (value, pose) in values.zip(&motion.object_poses) {
        let expected = pose.translation.as_vec3().to_array();
        assert!(
            value
                .iter()
                .zip(expected)
                .all(|(a, b)| (a - b).abs() < 1e-6)
        );
    }
}
