//! Mesh primitives: a hand's skinned mesh (joints and weights per vertex) and the object's.

use macs_core::glam::DVec3;
use macs_core::hand::{HandModel, Influence};
use serde_json::{Value, json};

use super::container::{
    ARRAY_BUFFER, Binary, ELEMENT_ARRAY_BUFFER, Kind, UNSIGNED_BYTE, UNSIGNED_INT, UNSIGNED_SHORT,
};

pub(super) fn hand_mesh(binary: &mut Binary, model: &HandModel, name: &str) -> Value {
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

pub(super) fn primitive(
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
