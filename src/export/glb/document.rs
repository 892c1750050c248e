//! The file as a whole: the entry points, what is refused before anything is encoded, and the
//! top-level glTF document around the scene.

use std::path::Path;

use macs_core::export::write_atomic;
use macs_core::glam::DQuat;
use macs_core::hand::{HandModel, Joint, Side};
use serde_json::json;

use super::container::pack;
use super::scene::{HAND_MESH_NODE, OBJECT_NODE, Scene, animation, joint_node};
use crate::{Motion, PipelineError};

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
/// The hands are skinned from the fitted parameters, which is what a game's rig can replay;
/// [`Motion::hand_vertices`] are skinned from the same parameters (smoothed, with the object's
/// poses, for objects other than the training sphere), so the file's hands are those vertices
/// to f32 rounding.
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
    motion.check_playable()?;
    let fail = |reason: String| Err(PipelineError::Export { reason });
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

pub(super) fn frame_times(motion: &Motion) -> Vec<f32> {
    (0..motion.frame_count())
        .map(|k| (k as f64 / motion.fps) as f32)
        .collect()
}
