//! The binary glTF (`.glb`) form of a [`Motion`]: both hands as skinned meshes on the WebXR
//! skeleton and the object as a rigid mesh, with one animation clip, so that Blender, three.js or
//! a game engine plays a synthesized clip without knowing anything about MACS.
//!
//! The layout is documented on [`motion_to_glb`], where rustdoc shows it.

mod container;
#[cfg(test)]
mod tests;

use std::path::Path;

use macs_core::export::write_atomic;
use macs_core::glam::{DQuat, DVec3};
use macs_core::hand::{DOFS, HandModel, Influence, JOINT_COUNT, Joint, PosedSkeleton, Side};
use serde_json::{Value, json};

use container::{
    ARRAY_BUFFER, Binary, ELEMENT_ARRAY_BUFFER, Kind, UNSIGNED_BYTE, UNSIGNED_INT, UNSIGNED_SHORT,
    pack,
};

use crate::{Motion, PipelineError};

/// The nodes are the left hand's joints in [`Joint`] order, the right hand's, both skinned
/// mesh nodes and the object, so a joint's node follows from its hand and index.
const fn joint_node(hand: usize, joint: Joint) -> usize {
    hand * JOINT_COUNT + joint as usize
}
const HAND_MESH_NODE: [usize; 2] = [2 * JOINT_COUNT, 2 * JOINT_COUNT + 1];
const OBJECT_NODE: usize = 2 * JOINT_COUNT + 2;

/// The motion as the bytes of a `.glb` file (layout below), for sending or embedding without
/// a file.
///
/// `hand_models` must be the `[left, right]` hands the motion was fitted with
/// ([`Pipeline::hand_models`](crate::Pipeline::hand_models)): the file carries their meshes and
/// skinning weights, and the clip drives their skeletons.
///
/// # Errors
///
/// [`PipelineError::Export`] for a motion without frames, with a different number of hand
/// frames and object poses, with a non-finite or non-positive frame rate, or with non-finite
/// poses, and for hand models of the wrong side or vertex count.
///
/// # What the file holds
///
/// - **Skeletons.** Each hand's 25 joints are nodes named `left-<joint>` or `right-<joint>`,
///   the WebXR Hand Input joint name behind the WebXR handedness (`left-wrist`,
///   `right-index-finger-tip`). The side has to be in the name because one file holds both
///   hands and importers rename clashing nodes their own way (three.js appends `_1`, Blender
///   `.001`), which breaks name-based retargeting. The `-` separator survives three.js's
///   node-name sanitising (which drops `/`, `.` and `:`), Blender's left/right name flipping
///   finds `left`/`right` at the start of the name, and
///   [`joint_from_rig_name`](macs_core::hand::joint_from_rig_name) maps the names back, so the
///   file also loads as a rigged hand here. In three.js a WebXR joint is
///   ``scene.getObjectByName(`${hand.handedness}-${jointName}`)``.
/// - **Hand roots.** The `wrist` node is the root of its skeleton and carries the hand's world
///   pose; every other joint sits at its constant rest offset from its parent and only turns.
///   The rest pose of the model is the bind pose: all its bones are aligned with the hand frame,
///   so each inverse bind matrix is a pure translation.
/// - **Meshes.** The skinned meshes hold the rest vertices in the hand frame (glTF ignores a
///   skinned mesh node's own transform), and are root nodes named `left-hand` / `right-hand`.
///   The object mesh is in its own frame under the node `object`, whose `extras` hold the
///   object's name and mass.
/// - **Animation.** One clip named after the action, sampled at the motion's frame times
///   `k / fps` with linear interpolation: the wrists' and the object's translation and rotation,
///   and the local rotation of every joint that has a degree of freedom (the others never turn).
///   Quaternions are unit and sign-continuous, so linear interpolation takes the short way.
///   Every node's static transform is the first frame, for viewers that do not play clips.
///
/// The hands are skinned from the fitted parameters, which is what a game's rig can replay.
/// [`Motion::hand_vertices`] may additionally be smoothed over time (objects other than the
/// training sphere), so those vertices and the file's can differ by that smoothing.
///
/// # Example
///
/// ```no_run
/// use std::path::Path;
///
/// use macs::core::action::Action;
/// use macs::export::{motion_to_glb, write_glb};
/// use macs::{Pipeline, Request};
///
/// let pipeline = Pipeline::load_default()?;
/// let motion = pipeline.synthesize(&Request::new(1.0, Action::Lift))?;
/// let bytes = motion_to_glb(&motion, pipeline.hand_models())?; // to send over the network
/// assert_eq!(&bytes[..4], b"glTF");
/// write_glb(&motion, pipeline.hand_models(), Path::new("lift.glb"), true)?;
/// # Ok::<(), macs::PipelineError>(())
/// ```
pub fn motion_to_glb(
    motion: &Motion,
    hand_models: &[HandModel; 2],
) -> Result<Vec<u8>, PipelineError> {
    check(motion, hand_models)?;
    let mut scene = Scene::default();
    for (hand, model) in hand_models.iter().enumerate() {
        scene.add_hand(motion, hand, model);
    }
    scene.add_object(motion);
    let Scene {
        mut binary,
        nodes,
        meshes,
        skins,
        tracks,
    } = scene;
    let animation = animation(&mut binary, motion, &tracks);
    let request = &motion.request;
    let document = json!({
        "asset": { "version": "2.0", "generator": concat!("macs ", env!("CARGO_PKG_VERSION")) },
        "scene": 0,
        "scenes": [{
            "name": request.action.name(),
            "nodes": [
                joint_node(0, Joint::Wrist),
                joint_node(1, Joint::Wrist),
                HAND_MESH_NODE[0],
                HAND_MESH_NODE[1],
                OBJECT_NODE,
            ],
            "extras": {
                "fps": motion.fps,
                "action": request.action.name(),
                "seed": request.seed,
                "warnings": motion.warnings,
            },
        }],
        "nodes": nodes,
        "meshes": meshes,
        "skins": skins,
        "animations": [animation],
        "accessors": binary.accessors,
        "bufferViews": binary.views,
        "buffers": [{ "byteLength": binary.bytes.len() }],
    });
    pack(&serde_json::to_vec(&document)?, &binary.bytes)
}

/// Writes [`motion_to_glb`]'s bytes to `path` atomically, refusing to replace a file unless
/// `overwrite`.
///
/// # Errors
///
/// As [`motion_to_glb`], and [`PipelineError::Write`].
pub fn write_glb(
    motion: &Motion,
    hand_models: &[HandModel; 2],
    path: &Path,
    overwrite: bool,
) -> Result<(), PipelineError> {
    Ok(write_atomic(
        path,
        &motion_to_glb(motion, hand_models)?,
        overwrite,
    )?)
}

/// Refuses what would make an invalid file (an empty or non-increasing clip, NaN in the JSON)
/// or a wrong one (hands that are not the ones fitted), before anything is encoded.
fn check(motion: &Motion, hand_models: &[HandModel; 2]) -> Result<(), PipelineError> {
    let fail = |reason: String| Err(PipelineError::Export { reason });
    let frames = motion.frame_count();
    if frames == 0 {
        return fail("the motion has no frames".into());
    }
    if motion.hands.len() != frames {
        return fail(format!(
            "{} hand frames for {frames} object poses",
            motion.hands.len()
        ));
    }
    if !(motion.fps.is_finite() && motion.fps > 0.0) {
        return fail(format!("the frame rate is {} fps", motion.fps));
    }
    let times = frame_times(motion);
    if let Some(k) = (1..times.len()).find(|&k| times[k] <= times[k - 1]) {
        return fail(format!(
            "frames {} and {k} fall on the same 32-bit time at {} fps",
            k - 1,
            motion.fps
        ));
    }
    for (hand, (model, side)) in hand_models.iter().zip(Side::BOTH).enumerate() {
        if model.side() != side {
            return fail(format!(
                "hand model {hand} is a {} hand, expected {}",
                model.side().name(),
                side.name()
            ));
        }
        if let Some(vertices) = motion
            .hands
            .iter()
            .map(|f| f.vertices[hand].len())
            .find(|&n| n != 0 && n != model.vertex_count())
        {
            return fail(format!(
                "the {} hand model has {} vertices, the motion's {} hand {vertices}",
                side.name(),
                model.vertex_count(),
                side.name()
            ));
        }
    }
    let rotation_ok = |q: DQuat| q.is_finite() && q.length() > 1e-6;
    for (k, frame) in motion.hands.iter().enumerate() {
        for (params, side) in frame.params.iter().zip(Side::BOTH) {
            let angles_ok = params.pose.angles().iter().all(|a| a.is_finite());
            if !(params.translation.is_finite() && rotation_ok(params.rotation) && angles_ok) {
                return fail(format!(
                    "frame {k}: the {} hand's pose is not finite",
                    side.name()
                ));
            }
        }
        let pose = &motion.object_poses[k];
        if !(pose.translation.is_finite() && rotation_ok(pose.rotation)) {
            return fail(format!("frame {k}: the object pose is not finite"));
        }
    }
    Ok(())
}

fn frame_times(motion: &Motion) -> Vec<f32> {
    (0..motion.frame_count())
        .map(|k| (k as f64 / motion.fps) as f32)
        .collect()
}

/// The document's arrays while they are filled: nodes sit at fixed indices (see
/// [`joint_node`]), meshes and skins are pushed left hand, right hand, object.
struct Scene {
    binary: Binary,
    nodes: Vec<Value>,
    meshes: Vec<Value>,
    skins: Vec<Value>,
    tracks: Vec<Track>,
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
    fn add_hand(&mut self, motion: &Motion, hand: usize, model: &HandModel) {
        let side = model.side().name();
        let skeletons: Vec<PosedSkeleton> = motion
            .hands
            .iter()
            .map(|frame| PosedSkeleton::new(model.rig(), &frame.params[hand]))
            .collect();
        let rest = &model.rig().rest_joints;
        for joint in Joint::ALL {
            let node = joint_node(hand, joint);
            let rotations = continuous(skeletons.iter().map(|s| local_rotation(s, joint)));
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
    fn add_object(&mut self, motion: &Motion) {
        let object = &motion.object;
        let mesh = object.mesh();
        let primitive = primitive(
            &mut self.binary,
            mesh.positions(),
            &mesh.vertex_normals(),
            mesh.triangles(),
        );
        self.meshes
            .push(json!({ "name": object.name(), "primitives": [primitive] }));
        let rotations = continuous(motion.object_poses.iter().map(|p| p.rotation));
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

/// Unit quaternions with each one's sign chosen nearest the previous, since glTF's linear
/// interpolation of rotations does not flip signs itself and would otherwise spin the long way.
fn continuous(rotations: impl Iterator<Item = DQuat>) -> Vec<DQuat> {
    let mut out: Vec<DQuat> = Vec::new();
    for q in rotations {
        let q = q.normalize();
        let q = match out.last() {
            Some(previous) if previous.dot(q) < 0.0 => -q,
            _ => q,
        };
        out.push(q);
    }
    out
}

fn vec3(v: DVec3) -> [f64; 3] {
    v.to_array()
}

fn quat(q: DQuat) -> [f64; 4] {
    q.to_array()
}

/// One animated property of one node, values per frame, flattened.
struct Track {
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
fn animation(binary: &mut Binary, motion: &Motion, tracks: &[Track]) -> Value {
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

fn hand_mesh(binary: &mut Binary, model: &HandModel, name: &str) -> Value {
    let weights = model.template().weights();
    let mut joints = Vec::with_capacity(4 * model.vertex_count());
    let mut shares = Vec::with_capacity(4 * model.vertex_count());
    for influences in weights.iter() {
        let (j, w) = vertex_skin(influences);
        joints.extend(j);
        shares.extend(w);
    }
    let mut primitive = primitive(
        binary,
        model.rest_vertices(),
        model.rest_normals(),
        model.triangles(),
    );
    primitive["attributes"]["JOINTS_0"] =
        json!(binary.raw(&joints, UNSIGNED_BYTE, Kind::Vec4, Some(ARRAY_BUFFER)));
    primitive["attributes"]["WEIGHTS_0"] =
        json!(binary.floats(&shares, Kind::Vec4, Some(ARRAY_BUFFER), false));
    json!({ "name": name, "primitives": [primitive] })
}

fn primitive(
    binary: &mut Binary,
    positions: &[DVec3],
    normals: &[DVec3],
    triangles: &[[u32; 3]],
) -> Value {
    let vertex_count = positions.len();
    let positions: Vec<f32> = positions
        .iter()
        .flat_map(|p| p.to_array().map(|c| c as f32))
        .collect();
    // A vertex no triangle uses has no normal; any unit vector keeps the accessor valid.
    let normals: Vec<f32> = normals
        .iter()
        .flat_map(|n| n.normalize_or(DVec3::Y).to_array().map(|c| c as f32))
        .collect();
    let corners = triangles.iter().flatten().copied();
    // 16-bit indices where they fit; 65535 is the primitive-restart value, never an index.
    let indices = if vertex_count <= usize::from(u16::MAX) {
        let corners: Vec<u8> = corners.flat_map(|i| (i as u16).to_le_bytes()).collect();
        binary.raw(
            &corners,
            UNSIGNED_SHORT,
            Kind::Scalar,
            Some(ELEMENT_ARRAY_BUFFER),
        )
    } else {
        let corners: Vec<u8> = corners.flat_map(u32::to_le_bytes).collect();
        binary.raw(
            &corners,
            UNSIGNED_INT,
            Kind::Scalar,
            Some(ELEMENT_ARRAY_BUFFER),
        )
    };
    json!({
        "attributes": {
            "POSITION": binary.floats(&positions, Kind::Vec3, Some(ARRAY_BUFFER), true),
            "NORMAL": binary.floats(&normals, Kind::Vec3, Some(ARRAY_BUFFER), false),
        },
        "indices": indices,
    })
}

/// A vertex's `JOINTS_0` and `WEIGHTS_0`: repeated bones merged, unused slots on joint 0 with
/// weight 0, and the shares renormalised in `f32`, since validators check the sum of the stored
/// 32-bit weights rather than of the model's 64-bit ones.
fn vertex_skin(influences: &[Influence]) -> ([u8; 4], [f32; 4]) {
    let mut joints = [0u8; 4];
    let mut shares = [0.0f64; 4];
    let mut used = 0;
    for influence in influences.iter().filter(|i| i.weight > 0.0) {
        let joint = influence.joint.index() as u8;
        match joints[..used].iter().position(|&j| j == joint) {
            Some(slot) => shares[slot] += influence.weight,
            None if used < 4 => {
                (joints[used], shares[used]) = (joint, influence.weight);
                used += 1;
            }
            None => {}
        }
    }
    let total: f64 = shares.iter().sum();
    if used == 0 || total <= 0.0 || !total.is_finite() {
        return ([0; 4], [1.0, 0.0, 0.0, 0.0]);
    }
    let mut weights = shares.map(|s| (s / total) as f32);
    // Give the rounding to the largest share, where it matters least.
    let largest = (0..used)
        .max_by(|&a, &b| weights[a].total_cmp(&weights[b]))
        .unwrap_or(0);
    let rest: f32 = (0..used)
        .filter(|&s| s != largest)
        .map(|s| weights[s])
        .sum();
    weights[largest] = 1.0 - rest;
    (joints, weights)
}
