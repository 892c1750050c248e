//! The GLB export read back: structure, validator-style rules, and the animation and skin
//! reproducing the hand model.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::OnceLock;

use macs_core::action::Action;
use macs_core::glam::{DMat3, DMat4, DQuat, DVec3};
use macs_core::hand::{
    DOFS, HandModel, HandParams, HandPose, HandTemplate, JOINT_COUNT, Joint, Side,
    load_rigged_hand_from_slice,
};
use macs_core::object::Object;
use macs_core::rotation::RigidTransform;
use macs_fit::{FittedFrame, FrameDiagnostics};
use serde_json::Value;

use super::container::{FLOAT, UNSIGNED_BYTE};
use super::*;
use crate::{Motion, PipelineError, Request};

const FPS: f64 = 30.0;

fn hands() -> &'static [HandModel; 2] {
    static HANDS: OnceLock<[HandModel; 2]> = OnceLock::new();
    HANDS.get_or_init(|| HandModel::procedural_pair().unwrap())
}

/// Three frames: the left hand starts at rest at the origin (so its first frame is the bind
/// pose), then both hands move, turn and close while the sphere rises and spins.
fn build_motion(frames: usize) -> Motion {
    let poses = [HandPose::REST, HandPose::pinch(), HandPose::fist()];
    let hands = hands();
    let fitted = (0..frames)
        .map(|k| {
            let t = k as f64;
            let left = if k == 0 {
                HandParams::default()
            } else {
                HandParams {
                    translation: DVec3::new(-0.12, 1.0 + 0.02 * t, -0.3),
                    rotation: DQuat::from_euler(macs_core::glam::EulerRot::YXZ, 0.3 * t, -0.2, 1.4),
                    pose: poses[k % 3],
                }
            };
            // A quaternion of the other sign is the same rotation; the file must still be
            // continuous.
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            let right = HandParams {
                translation: DVec3::new(0.12, 1.0, -0.3 - 0.01 * t),
                rotation: DQuat::from_axis_angle(DVec3::new(0.2, 1.0, 0.1).normalize(), 0.5 * t)
                    * sign,
                pose: poses[(k + 1) % 3],
            };
            let params = [left, right];
            FittedFrame {
                params,
                vertices: [0, 1].map(|h| hands[h].pose(&params[h]).vertices()),
                diagnostics: [FrameDiagnostics {
                    keypoint_error_mm: 1.0,
                    max_penetration_mm: 0.0,
                    contact_distance_mm: 0.0,
                    iterations: 3,
                    converged: true,
                    cost: 0.5,
                }; 2],
            }
        })
        .collect();
    let object_poses = (0..frames)
        .map(|k| RigidTransform {
            rotation: DQuat::from_axis_angle(DVec3::new(1.0, 0.3, 0.0).normalize(), 0.4 * k as f64),
            translation: DVec3::new(0.0, 1.0 + 0.05 * k as f64, -0.3),
        })
        .collect();
    Motion {
        request: Request::new(1.0, Action::Lift),
        fps: FPS,
        object: Object::sphere(0.1, 1.0).unwrap(),
        object_poses,
        keypoints: Vec::new(),
        contacts: Vec::new(),
        hands: fitted,
        warnings: vec!["a test".into()],
        timings: Default::default(),
    }
}

/// The two chunks of a GLB, split by hand so that the container itself is checked.
struct Glb {
    json: Value,
    bin: Vec<u8>,
}

fn word(bytes: &[u8], at: usize) -> usize {
    u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize
}

fn split(bytes: &[u8]) -> Glb {
    assert_eq!(&bytes[..4], b"glTF");
    assert_eq!(word(bytes, 4), 2);
    assert_eq!(word(bytes, 8), bytes.len());
    let json_len = word(bytes, 12);
    assert_eq!((word(bytes, 16), json_len % 4), (0x4E4F_534A, 0));
    let json = &bytes[20..20 + json_len];
    let bin_at = 20 + json_len;
    let bin_len = word(bytes, bin_at);
    assert_eq!((word(bytes, bin_at + 4), bin_len % 4), (0x004E_4942, 0));
    assert_eq!(bin_at + 8 + bin_len, bytes.len());
    Glb {
        json: serde_json::from_slice(json).unwrap(),
        bin: bytes[bin_at + 8..].to_vec(),
    }
}

impl Glb {
    fn accessor_bytes(&self, accessor: usize, component: u64) -> (&[u8], usize) {
        let a = &self.json["accessors"][accessor];
        assert_eq!(a["componentType"], component, "accessor {accessor}");
        assert!(a.get("byteOffset").is_none());
        let view = &self.json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
        assert!(view.get("byteStride").is_none());
        let offset = view["byteOffset"].as_u64().unwrap() as usize;
        let length = view["byteLength"].as_u64().unwrap() as usize;
        (
            &self.bin[offset..offset + length],
            a["count"].as_u64().unwrap() as usize,
        )
    }

    fn floats(&self, accessor: usize) -> Vec<f32> {
        let (bytes, _) = self.accessor_bytes(accessor, u64::from(FLOAT));
        bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
            .collect()
    }

    fn bytes(&self, accessor: usize) -> Vec<u8> {
        self.accessor_bytes(accessor, u64::from(UNSIGNED_BYTE))
            .0
            .to_vec()
    }

    fn index(&self, value: &Value) -> usize {
        value.as_u64().unwrap() as usize
    }

    fn node_named(&self, name: &str) -> usize {
        let nodes = self.json["nodes"].as_array().unwrap();
        let found: Vec<usize> = (0..nodes.len())
            .filter(|&n| nodes[n]["name"] == name)
            .collect();
        assert_eq!(found.len(), 1, "{name}");
        found[0]
    }

    fn parents(&self) -> Vec<Option<usize>> {
        let nodes = self.json["nodes"].as_array().unwrap();
        let mut parents = vec![None; nodes.len()];
        for (n, node) in nodes.iter().enumerate() {
            for child in node["children"].as_array().into_iter().flatten() {
                assert!(parents[self.index(child)].replace(n).is_none());
            }
        }
        parents
    }

    /// A node's local transform at frame `k`: its animated properties sampled at their
    /// `k`-th key, the others as stored on the node.
    fn local_at(&self, node: usize, k: usize) -> DMat4 {
        let n = &self.json["nodes"][node];
        let read = |key: &str, default: &[f64]| -> Vec<f64> {
            n.get(key).map_or(default.to_vec(), |v| {
                v.as_array()
                    .unwrap()
                    .iter()
                    .map(|c| c.as_f64().unwrap())
                    .collect()
            })
        };
        let mut translation = read("translation", &[0.0; 3]);
        let mut rotation = read("rotation", &[0.0, 0.0, 0.0, 1.0]);
        let animation = &self.json["animations"][0];
        for channel in animation["channels"].as_array().unwrap() {
            if self.index(&channel["target"]["node"]) != node {
                continue;
            }
            let sampler = &animation["samplers"][self.index(&channel["sampler"])];
            let values = self.floats(self.index(&sampler["output"]));
            let width = if channel["target"]["path"] == "rotation" {
                4
            } else {
                3
            };
            let key: Vec<f64> = values[k * width..(k + 1) * width]
                .iter()
                .map(|&v| f64::from(v))
                .collect();
            match width {
                4 => rotation = key,
                _ => translation = key,
            }
        }
        DMat4::from_rotation_translation(
            DQuat::from_slice(&rotation),
            DVec3::from_slice(&translation),
        )
    }

    fn global_at(&self, node: usize, k: usize) -> DMat4 {
        let parents = self.parents();
        let mut global = self.local_at(node, k);
        let mut at = node;
        while let Some(parent) = parents[at] {
            global = self.local_at(parent, k) * global;
            at = parent;
        }
        global
    }
}

fn export(motion: &Motion) -> Glb {
    split(&motion_to_glb(motion, hands()).unwrap())
}

fn articulated_joints() -> usize {
    Joint::ALL
        .iter()
        .filter(|&&j| DOFS.iter().any(|dof| dof.joint == j))
        .count()
}

#[test]
fn the_file_holds_two_named_skins_three_meshes_and_one_clip() {
    let motion = build_motion(3);
    let glb = export(&motion);
    let json = &glb.json;
    assert_eq!(json["asset"]["version"], "2.0");
    let skins = json["skins"].as_array().unwrap();
    assert_eq!(skins.len(), 2);
    for (skin, side) in skins.iter().zip(["left", "right"]) {
        let joints = skin["joints"].as_array().unwrap();
        assert_eq!(joints.len(), 25);
        for (node, joint) in joints.iter().zip(Joint::ALL) {
            let name = json["nodes"][glb.index(node)]["name"].as_str().unwrap();
            assert_eq!(name, format!("{side}-{}", joint.name()));
            assert_eq!(macs_core::hand::joint_from_rig_name(name), Some(joint));
        }
        assert_eq!(skin["skeleton"], joints[0]);
    }
    assert_eq!(json["meshes"].as_array().unwrap().len(), 3);
    let skinned: Vec<&Value> = json["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|n| n.get("skin").is_some())
        .collect();
    assert_eq!(skinned.len(), 2);
    assert_eq!(json["nodes"][glb.node_named("object")]["mesh"], 2);

    let animations = json["animations"].as_array().unwrap();
    assert_eq!(animations.len(), 1);
    let animation = &animations[0];
    assert_eq!(animation["name"], "lift");
    // Per hand: wrist translation and rotation plus one rotation per joint with a degree of
    // freedom (17 of them); then the object's translation and rotation.
    assert_eq!(articulated_joints(), 17);
    assert_eq!(
        animation["channels"].as_array().unwrap().len(),
        2 * (2 + 17) + 2
    );
    let samplers = animation["samplers"].as_array().unwrap();
    let input = glb.index(&samplers[0]["input"]);
    for sampler in samplers {
        assert_eq!(glb.index(&sampler["input"]), input);
        assert_eq!(sampler["interpolation"], "LINEAR");
    }
    let times = glb.floats(input);
    assert_eq!(times.len(), 3);
    for (k, t) in times.iter().enumerate() {
        assert!((f64::from(*t) - k as f64 / FPS).abs() < 1e-7, "{k}: {t}");
    }
    assert_eq!(json["accessors"][input]["min"][0], 0.0);
    assert_eq!(
        json["accessors"][input]["max"][0].as_f64().unwrap() as f32,
        times[2]
    );
}

#[test]
fn the_animated_joints_compose_to_the_posed_skeleton() {
    let motion = build_motion(3);
    let glb = export(&motion);
    for k in 0..3 {
        for (hand, model) in hands().iter().enumerate() {
            let side = model.side().name();
            let posed = model.pose(&motion.hands[k].params[hand]);
            let skeleton = posed.skeleton();
            for joint in Joint::ALL {
                let node = glb.node_named(&format!("{side}-{}", joint.name()));
                let global = glb.global_at(node, k);
                let position = global.w_axis.truncate();
                let expected = skeleton.joint_positions()[joint.index()];
                assert!(
                    position.distance(expected) < 1e-4,
                    "frame {k} {side} {}: {position:?} vs {expected:?}",
                    joint.name()
                );
                let rotation = DMat3::from_mat4(global);
                let gap = (rotation - skeleton.joint_rotations()[joint.index()])
                    .to_cols_array()
                    .iter()
                    .fold(0.0f64, |m, v| m.max(v.abs()));
                assert!(gap < 1e-5, "frame {k} {side} {}: {gap}", joint.name());
            }
        }
        let object = glb.global_at(glb.node_named("object"), k);
        let pose = &motion.object_poses[k];
        let probe = DVec3::new(0.1, -0.05, 0.02);
        assert!(
            object
                .transform_point3(probe)
                .distance(pose.transform_point(probe))
                < 1e-6
        );
    }
}

#[test]
fn skinning_the_file_reproduces_the_rest_and_posed_meshes() {
    let motion = build_motion(3);
    let glb = export(&motion);
    for (hand, model) in hands().iter().enumerate() {
        let side = model.side().name();
        let mesh = &glb.json["meshes"][hand];
        let attributes = &mesh["primitives"][0]["attributes"];
        let positions: Vec<DVec3> = glb
            .floats(glb.index(&attributes["POSITION"]))
            .chunks_exact(3)
            .map(|p| DVec3::new(p[0].into(), p[1].into(), p[2].into()))
            .collect();
        let joints = glb.bytes(glb.index(&attributes["JOINTS_0"]));
        let weights = glb.floats(glb.index(&attributes["WEIGHTS_0"]));
        let skin = &glb.json["skins"][hand];
        let inverse_binds: Vec<DMat4> = glb
            .floats(glb.index(&skin["inverseBindMatrices"]))
            .chunks_exact(16)
            .map(|m| DMat4::from_cols_slice(&m.iter().map(|&v| f64::from(v)).collect::<Vec<_>>()))
            .collect();
        let joint_nodes: Vec<usize> = skin["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| glb.index(n))
            .collect();

        // The bind pose is the model's rest pose, and agrees with the node hierarchy.
        assert_eq!(positions.len(), model.vertex_count());
        for (p, r) in positions.iter().zip(model.rest_vertices()) {
            assert!(p.distance(*r) < 1e-6);
        }
        let binds: Vec<DVec3> = inverse_binds
            .iter()
            .map(|m| m.inverse().w_axis.truncate())
            .collect();
        for joint in Joint::ALL {
            assert!(binds[joint.index()].distance(model.rig().rest_joints[joint.index()]) < 1e-6);
            if let Some(parent) = joint.parent() {
                let node = &glb.json["nodes"][joint_nodes[joint.index()]];
                let offset = DVec3::from_slice(
                    &node["translation"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|c| c.as_f64().unwrap())
                        .collect::<Vec<_>>(),
                );
                let bind_offset = binds[joint.index()] - binds[parent.index()];
                assert!(
                    offset.distance(bind_offset) < 1e-6,
                    "{side} {}",
                    joint.name()
                );
            }
        }

        // glTF skinning: each vertex blends jointGlobal · inverseBind over its joints.
        for k in 0..3 {
            let matrices: Vec<DMat4> = joint_nodes
                .iter()
                .zip(&inverse_binds)
                .map(|(&node, ibm)| glb.global_at(node, k) * *ibm)
                .collect();
            let expected = model.pose(&motion.hands[k].params[hand]).vertices();
            for (v, rest) in positions.iter().enumerate() {
                let skinned: DVec3 = (0..4)
                    .map(|s| {
                        let m = matrices[usize::from(joints[4 * v + s])];
                        f64::from(weights[4 * v + s]) * m.transform_point3(*rest)
                    })
                    .sum();
                assert!(
                    skinned.distance(expected[v]) < 1e-4,
                    "frame {k} {side} vertex {v}: {skinned:?} vs {:?}",
                    expected[v]
                );
                if hand == 0 && k == 0 {
                    // The left hand's first frame is the rest pose at the origin.
                    assert!(skinned.distance(model.rest_vertices()[v]) < 1e-4);
                }
            }
        }
    }
}

#[test]
fn stored_data_keeps_the_rules_validators_check() {
    let glb = export(&build_motion(3));
    let json = &glb.json;
    for view in json["bufferViews"].as_array().unwrap() {
        assert_eq!(view["byteOffset"].as_u64().unwrap() % 4, 0);
    }
    assert_eq!(
        json["buffers"][0]["byteLength"].as_u64().unwrap() as usize,
        glb.bin.len()
    );
    for mesh in json["meshes"].as_array().unwrap() {
        let primitive = &mesh["primitives"][0];
        let position = glb.index(&primitive["attributes"]["POSITION"]);
        let values = glb.floats(position);
        for c in 0..3 {
            let column = values.iter().skip(c).step_by(3).map(|&v| f64::from(v));
            let min = column.clone().fold(f64::INFINITY, f64::min);
            let max = column.fold(f64::NEG_INFINITY, f64::max);
            // serde_json's default float parsing may miss by an ulp; the stored bounds
            // are the exact f32 values, which any parser rounds back to exactly.
            let bound = |key: &str| json["accessors"][position][key][c].as_f64().unwrap();
            assert_eq!(bound("min") as f32, min as f32);
            assert_eq!(bound("max") as f32, max as f32);
        }
        for normal in glb
            .floats(glb.index(&primitive["attributes"]["NORMAL"]))
            .chunks_exact(3)
        {
            let length = normal.iter().map(|c| c * c).sum::<f32>().sqrt();
            assert!((length - 1.0).abs() < 1e-5);
        }
        let Some(weights) = primitive["attributes"].get("WEIGHTS_0") else {
            continue;
        };
        let joints = glb.bytes(glb.index(&primitive["attributes"]["JOINTS_0"]));
        for (v, w) in glb.floats(glb.index(weights)).chunks_exact(4).enumerate() {
            assert!(
                (w.iter().sum::<f32>() - 1.0).abs() <= f32::EPSILON,
                "vertex {v}: {w:?}"
            );
            let used: Vec<u8> = (0..4)
                .filter(|&s| w[s] > 0.0)
                .map(|s| joints[4 * v + s])
                .collect();
            let mut unique = used.clone();
            unique.sort_unstable();
            unique.dedup();
            assert_eq!(used.len(), unique.len());
            for s in (0..4).filter(|&s| w[s] == 0.0) {
                assert_eq!(joints[4 * v + s], 0);
            }
            assert!(used.iter().all(|&j| !Joint::ALL[usize::from(j)].is_tip()));
        }
    }
    // Vertex and index data carry a target; animation data and bind matrices do not.
    let animation = &json["animations"][0];
    for sampler in animation["samplers"].as_array().unwrap() {
        for key in ["input", "output"] {
            let accessor = &json["accessors"][glb.index(&sampler[key])];
            assert!(
                json["bufferViews"][glb.index(&accessor["bufferView"])]
                    .get("target")
                    .is_none()
            );
        }
    }
    for (channel, sampler) in animation["channels"]
        .as_array()
        .unwrap()
        .iter()
        .zip(animation["samplers"].as_array().unwrap())
    {
        if channel["target"]["path"] != "rotation" {
            continue;
        }
        let keys = glb.floats(glb.index(&sampler["output"]));
        let keys: Vec<DQuat> = keys
            .chunks_exact(4)
            .map(|q| DQuat::from_xyzw(q[0].into(), q[1].into(), q[2].into(), q[3].into()))
            .collect();
        for pair in keys.windows(2) {
            assert!(pair[0].dot(pair[1]) >= 0.0, "{channel}");
        }
        assert!(keys.iter().all(|q| (q.length() - 1.0).abs() < 1e-6));
    }
}

#[test]
fn both_hands_load_back_as_rigged_hands() {
    // The gltf crate parses and validates the whole document; the importer then takes the
    // first skin of the side asked for (the left hand is skin 0, the right skin 1) and
    // mirrors a left one into the model's right-hand frame.
    let bytes = motion_to_glb(&build_motion(2), hands()).unwrap();
    let procedural = HandTemplate::procedural();
    for side in Side::BOTH {
        let template = load_rigged_hand_from_slice(&bytes, side).unwrap();
        assert_eq!(
            template.mesh().positions().len(),
            procedural.mesh().positions().len()
        );
        // The importer picks its own hand frame from the joints, so compare what no frame
        // changes: the distances between all joints.
        let (imported, original) = (&template.anatomy().joints, &procedural.anatomy().joints);
        for a in 0..JOINT_COUNT {
            for b in 0..a {
                let gap = imported[a].distance(imported[b]) - original[a].distance(original[b]);
                assert!(gap.abs() < 1e-5, "{side:?} joints {a}, {b}: {gap}");
            }
        }
    }
}

#[test]
fn a_single_frame_makes_a_valid_one_key_clip() {
    let glb = export(&build_motion(1));
    let input = glb.index(&glb.json["animations"][0]["samplers"][0]["input"]);
    assert_eq!(glb.floats(input), vec![0.0]);
}

#[test]
fn motions_that_would_make_an_invalid_file_are_refused() {
    let export_error =
        |motion: &Motion, models: &[HandModel; 2]| match motion_to_glb(motion, models) {
            Err(PipelineError::Export { reason }) => reason,
            other => panic!("expected an export error, got {other:?}"),
        };
    let mut empty = build_motion(2);
    empty.object_poses.clear();
    empty.hands.clear();
    assert!(export_error(&empty, hands()).contains("no frames"));
    let mut short = build_motion(3);
    short.hands.pop();
    assert!(export_error(&short, hands()).contains("2 hand frames for 3"));
    let mut still = build_motion(2);
    still.fps = 0.0;
    assert!(export_error(&still, hands()).contains("frame rate"));
    let mut broken = build_motion(2);
    broken.hands[1].params[1].translation.x = f64::NAN;
    assert!(export_error(&broken, hands()).contains("frame 1: the right hand"));
    let mut lost = build_motion(2);
    lost.object_poses[0].rotation = DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    assert!(export_error(&lost, hands()).contains("object pose"));
    let [left, right] = hands().clone();
    assert!(export_error(&build_motion(2), &[right, left]).contains("is a right hand"));
}

#[test]
fn write_glb_writes_atomically_and_keeps_existing_files() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("clip.glb");
    let motion = build_motion(2);
    write_glb(&motion, hands(), &path, false).unwrap();
    assert_eq!(
        std::fs::read(&path).unwrap(),
        motion_to_glb(&motion, hands()).unwrap()
    );
    assert!(matches!(
        write_glb(&motion, hands(), &path, false),
        Err(PipelineError::Write(_))
    ));
    write_glb(&motion, hands(), &path, true).unwrap();
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}
