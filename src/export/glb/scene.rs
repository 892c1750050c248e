//! The scene while it is built: the nodes of both skeletons, the hand and object meshes'
//! nodes, the skins, and the animation tracks that move them.

use macs_core::glam::{DQuat, DVec3};
use macs_core::hand::{DOFS, HandModel, JOINT_COUNT, Joint, PosedSkeleton};
use macs_core::shading::ShadingMesh;
use serde_json::{Value, json};

use super::container::{Binary, Kind};
use super::document::frame_times;
use super::mesh::{hand_mesh, primitive};
use crate::Motion;
use crate::export::rotation_track::sign_continuous;

/// The nodes are the left hand's joints in [`Joint`] order, the right hand's, both skinned
/// mesh nodes and the object, so a joint's node follows from its hand and index.
pub(super) const fn joint_node(hand: usize, joint: Joint) -> usize {
    hand * JOINT_COUNT + joint as usize
}
pub(super) const HAND_MESH_NODE: [usize; 2] = [2 * JOINT_COUNT, 2 * JOINT_COUNT + 1];
pub(super) const OBJECT_NODE: usize = 2 * JOINT_COUNT + 2;

/// The document's arrays while they are filled: nodes sit at fixed indices (see
/// [`joint_node`]), meshes and skins are pushed left hand, right hand, object.
pub(super) struct Scene {
    pub(super) binary: Binary,
    pub(super) nodes: Vec<Value>,
    pub(super) meshes: Vec<Value>,
    pub(super) skins: Vec<Value>,
    pub(super) tracks: Vec<Track>,
}

impl Default for Scene {
    fn default() -> Self {
        Self {
            binary: Binary::default(),
            nodes: vec![Value::Null; OBJECT_NODE + 1],
            meshes: Vec::with_capacity(3),
            skins: Vec::with_capacity(2),
            tracks: Vec::new(),
        }
    }
}

impl Scene {
    /// One hand's joint nodes, skin, skinned mesh and tracks, from forward kinematics of every
    /// frame's fitted parameters on the model's rig.
    pub(super) fn add_hand(&mut self, motion: &Motion, hand: usize, model: &HandModel) {
        let side = model.side().name();
        let skeletons: Vec<PosedSkeleton> = motion
            .hands
            .iter()
            .map(|frame| PosedSkeleton::new(model.rig(), &frame.params[hand]))
            .collect();
        let rest = &model.rig().rest_joints;
        for joint in Joint::ALL {
            let node = joint_node(hand, joint);
            let rotations = sign_continuous(skeletons.iter().map(|s| local_rotation(s, joint)));
            let translation = match joint.parent() {
                None => skeletons[0].joint_positions()[0],
                Some(parent) => rest[joint.index()] - rest[parent.index()],
            };
            let children: Vec<usize> = Joint::ALL
                .iter()
                .filter(|child| child.parent() == Some(joint))
                .map(|&child| joint_node(hand, child))
                .collect();
            self.nodes[node] = json!({
                "name": format!("{side}-{}", joint.name()),
                "translation": vec3(translation),
                "rotation": quat(rotations[0]),
            });
            if !children.is_empty() {
                self.nodes[node]["children"] = json!(children);
            }
            if joint.parent().is_none() {
                let translations = skeletons.iter().map(|s| s.joint_positions()[0]);
                self.tracks.push(Track::translation(node, translations));
            }
            if joint.parent().is_none() || DOFS.iter().any(|dof| dof.joint == joint) {
                self.tracks.push(Track::rotation(node, &rotations));
            }
        }
        let inverse_binds: Vec<f32> = rest
            .iter()
            .flat_map(|p| {
                let mut m = [0.0f32; 16];
                (m[0], m[5], m[10], m[15]) = (1.0, 1.0, 1.0, 1.0);
                (m[12], m[13], m[14]) = (-p.x as f32, -p.y as f32, -p.z as f32);
                m
            })
            .collect();
        let name = format!("{side}-hand");
        self.skins.push(json!({
            "name": name,
            "inverseBindMatrices": self.binary.floats(&inverse_binds, Kind::Mat4, None, false),
            "skeleton": joint_node(hand, Joint::Wrist),
            "joints": Joint::ALL.map(|j| joint_node(hand, j)),
        }));
        self.meshes.push(hand_mesh(&mut self.binary, model, &name));
        self.nodes[HAND_MESH_NODE[hand]] = json!({
            "name": name,
            "mesh": self.meshes.len() - 1,
            "skin": self.skins.len() - 1,
        });
    }

    /// The object's mesh, its node and its tracks.
    pub(super) fn add_object(&mut self, motion: &Motion) {
        let object = &motion.object;
        // Split at creases, so that a box is shaded as a box and not as a blob.
        let mesh = ShadingMesh::of(object.mesh());
        let primitive = primitive(
            &mut self.binary,
            &mesh.positions,
            &mesh.normals,
            &mesh.triangles,
        );
        self.meshes
            .push(json!({ "name": object.name(), "primitives": [primitive] }));
        let rotations = sign_continuous(motion.object_poses.iter().map(|p| p.rotation));
        self.nodes[OBJECT_NODE] = json!({
            "name": "object",
            "mesh": self.meshes.len() - 1,
            "translation": vec3(motion.object_poses[0].translation),
            "rotation": quat(rotations[0]),
            "extras": { "name": object.name(), "mass_kg": object.mass_kg() },
        });
        let translations = motion.object_poses.iter().map(|p| p.translation);
        self.tracks
            .push(Track::translation(OBJECT_NODE, translations));
        self.tracks.push(Track::rotation(OBJECT_NODE, &rotations));
    }
}

/// A joint's rotation relative to its parent joint (for the wrist, relative to the world).
fn local_rotation(skeleton: &PosedSkeleton, joint: Joint) -> DQuat {
    let rotations = skeleton.joint_rotations();
    let own = rotations[joint.index()];
    let local = match joint.parent() {
        None => own,
        Some(parent) => rotations[parent.index()].transpose() * own,
    };
    DQuat::from_mat3(&local).normalize()
}

fn vec3(v: DVec3) -> [f64; 3] {
    v.to_array()
}

fn quat(q: DQuat) -> [f64; 4] {
    q.to_array()
}

/// One animated property of one node, values per frame, flattened.
pub(super) struct Track {
    node: usize,
    path: &'static str,
    kind: Kind,
    values: Vec<f32>,
}

impl Track {
    fn translation(node: usize, translations: impl Iterator<Item = DVec3>) -> Self {
        Self {
            node,
            path: "translation",
            kind: Kind::Vec3,
            values: translations
                .flat_map(|t| t.to_array().map(|c| c as f32))
                .collect(),
        }
    }

    fn rotation(node: usize, rotations: &[DQuat]) -> Self {
        Self {
            node,
            path: "rotation",
            kind: Kind::Vec4,
            values: rotations
                .iter()
                .flat_map(|q| q.to_array().map(|c| c as f32))
                .collect(),
        }
    }
}

/// The clip: one sampler per track, all on one shared accessor of frame times.
pub(super) fn animation(binary: &mut Binary, motion: &Motion, tracks: &[Track]) -> Value {
    let input = binary.floats(&frame_times(motion), Kind::Scalar, None, true);
    let samplers: Vec<Value> = tracks
        .iter()
        .map(|track| {
            let output = binary.floats(&track.values, track.kind, None, false);
            json!({ "input": input, "output": output, "interpolation": "LINEAR" })
        })
        .collect();
    let channels: Vec<Value> = tracks
        .iter()
        .enumerate()
        .map(|(sampler, track)| {
            json!({ "sampler": sampler, "target": { "node": track.node, "path": track.path } })
        })
        .collect();
    json!({
        "name": motion.request.action.name(),
        "samplers": samplers,
        "channels": channels,
    })
}
