//! Wavefront OBJ text for a triangle mesh: the simplest format every 3-D tool opens.

use std::fmt::Write;

use glam::DVec3;

/// OBJ text (`v` lines in metres, then 1-based `f` lines) for vertices and triangles.
pub fn mesh_to_obj(positions: &[DVec3], triangles: &[[u32; 3]]) -> String {
    let mut text = String::with_capacity(40 * (positions.len() + triangles.len()));
    text.push_str("# written by macs (metres, Y up)\n");
    for p in positions {
        // Writing to a String cannot fail.
        let _ = writeln!(text, "v {:.6} {:.6} {:.6}", p.x, p.y, p.z);
    }
    for [a, b, c] in triangles {
        let _ = writeln!(text, "f {} {} {}", a + 1, b + 1, c + 1);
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
    }
}
