//! [`ShadingMesh`]: a triangle mesh with the normals a renderer should shade it with.
//!
//! Area-weighted vertex normals average across a box's edges: shaded with them, a box looks
//! like a blob, and the caps of a cylinder fade into its side. A corner whose smooth normal
//! is far from its face's takes the face normal instead, and a vertex whose corners disagree
//! is split, so hard edges stay hard and round surfaces stay smooth. The viewer draws objects
//! this way and the glTF export writes them so.

use std::collections::HashMap;

use glam::DVec3;

use crate::mesh::TriMesh;

/// Corners whose smooth normal has a cosine below this with their face's normal take the face
/// normal (a crease): about 26°, which splits a box's or a cylinder's edges and none of the
/// default sphere's (its neighbouring faces are under 15° apart).
pub const CREASE_COS: f64 = 0.9;

/// Positions, per-vertex normals and triangles of a mesh, split at creases.
#[derive(Debug, Clone, PartialEq)]
pub struct ShadingMesh {
    /// Vertex positions (the source mesh's, repeated where a vertex was split).
    pub positions: Vec<DVec3>,
    /// One unit normal per vertex.
    pub normals: Vec<DVec3>,
    /// Triangles over `positions`, in the source mesh's order and winding.
    pub triangles: Vec<[u32; 3]>,
}

impl ShadingMesh {
    /// `mesh` split at its creases ([`CREASE_COS`]).
    pub fn of(mesh: &TriMesh) -> Self {
        let smooth = mesh.vertex_normals();
        let mut out = Self {
            positions: Vec::with_capacity(mesh.positions().len()),
            normals: Vec::with_capacity(mesh.positions().len()),
            triangles: Vec::with_capacity(mesh.triangles().len()),
        };
        // (source vertex, the face normal it takes, if any) → its index in `out`. Corners of
        // coplanar faces share a face normal to rounding; the key rounds to 1e-6 to join them.
        let mut index: HashMap<(u32, Option<[i64; 3]>), u32> = HashMap::new();
        for (t, triangle) in mesh.triangles().iter().enumerate() {
            let face = mesh.face_normal(t);
            let corners = triangle.map(|v| {
                let vertex = smooth[v as usize];
                let (normal, key) = if vertex.dot(face) >= CREASE_COS {
                    (vertex, None)
                } else {
                    (face, Some((face * 1e6).round().as_i64vec3().to_array()))
                };
                *index.entry((v, key)).or_insert_with(|| {
                    out.positions.push(mesh.positions()[v as usize]);
                    out.normals.push(normal);
                    (out.positions.len() - 1) as u32
                })
            });
            out.triangles.push(corners);
        }
        out
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::object::Object;

    #[test]
    fn a_box_keeps_hard_edges_and_a_sphere_stays_smooth_and_whole() {
        let cube = Object::cuboid(DVec3::splat(0.1), 1.0).unwrap();
        let shading = ShadingMesh::of(cube.mesh());
        assert_eq!(shading.triangles.len(), cube.mesh().triangles().len());
        // Every corner of a box is split three ways, one per face it borders, with that
        // face's axis-aligned normal; the triangles keep their place and winding.
        assert_eq!(shading.positions.len(), 24);
        for (t, triangle) in shading.triangles.iter().enumerate() {
            let face = cube.mesh().face_normal(t);
            for &v in triangle {
                assert!((shading.normals[v as usize] - face).length() < 1e-12);
            }
            let source = cube.mesh().triangles()[t].map(|v| cube.mesh().positions()[v as usize]);
            assert_eq!(triangle.map(|v| shading.positions[v as usize]), source);
        }
        let sphere = Object::sphere(0.1, 1.0).unwrap();
        let shading = ShadingMesh::of(sphere.mesh());
        assert_eq!(
            shading.positions.len(),
            sphere.mesh().positions().len(),
            "no split"
        );
        for (p, n) in shading.positions.iter().zip(&shading.normals) {
            assert!(n.dot(p.normalize()) > 0.99, "radial: {n} at {p}");
        }
    }
}
