//! Wavefront OBJ text for a triangle mesh: the simplest format every 3-D tool opens.

use std::fmt::Write;

use glam::DVec3;

/// OBJ text (`v` lines in metres, then 1-based `f` lines) for vertices and triangles, as
/// given: the caller's mesh (a [`TriMesh`](crate::mesh::TriMesh), a skinned hand) is already
/// checked.
pub fn mesh_to_obj(positions: &[DVec3], triangles: &[[u32; 3]]) -> String {
    let mut text = String::with_capacity(40 * (positions.len() + triangles.len()));
    text.push_str("# written by macs (metres, Y up)\n");
    for p in positions {
        // Writing to a String cannot fail.
        let _ = writeln!(text, "v {:.6} {:.6} {:.6}", p.x, p.y, p.z);
    }
    for [a, b, c] in triangles {
        let one_based = |i: &u32| u64::from(*i) + 1; // u32::MAX + 1 overflows u32
        let _ = writeln!(text, "f {} {} {}", one_based(a), one_based(b), one_based(c));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_one_based_faces() {
        let text = mesh_to_obj(&[DVec3::ZERO, DVec3::X, DVec3::Y], &[[0, 1, 2]]);
        assert!(text.contains("v 1.000000 0.000000 0.000000\n"));
        assert!(text.ends_with("f 1 2 3\n"));
        let last = mesh_to_obj(&[], &[[u32::MAX, 0, 1]]);
        assert!(last.ends_with("f 4294967296 1 2\n"), "{last}");
    }
}
