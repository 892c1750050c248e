//! Procedural object meshes: sphere, cuboid, cylinder and cone.
//!
//! Every shape is closed, welded, wound counter-clockwise seen from outside (so signed volume
//! is positive), Y up, and has its uniform-density centre of mass at the origin — the object
//! frame is the frame the physics of the synthetic capture rotates about. For the cone that
//! means the origin is a quarter of the height above the base, not at the base centre.
//!
//! Curved shapes are polyhedra inscribed in the true shape: all vertices lie on it, faces
//! dip inside by the sagitta, which [`sphere`] documents for the default object.

use std::collections::HashMap;
use std::f64::consts::TAU;

use glam::DVec3;

use crate::mesh::{MeshError, TriMesh};

/// Most subdivision levels [`sphere`] accepts: level 8 is already 1.3 M triangles.
pub const MAX_SPHERE_SUBDIVISIONS: u32 = 8;

/// Most segments [`cylinder`] and [`cone`] accept: about 4 M triangles, and far below where
/// their vertex indices would overflow `u32`.
pub const MAX_ROUND_SEGMENTS: u32 = 1 << 20;

/// Subdivision level of the default object sphere: 5120 triangles, and the faces of a
/// 0.1 m sphere dip at most 0.114 mm inside the true sphere (1.14e-3 of the radius, measured
/// in the tests; level 3 would be 0.45 mm), far below the 5 mm contact threshold.
pub const DEFAULT_SPHERE_SUBDIVISIONS: u32 = 4;

/// Why a procedural shape could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ShapeError {
    /// A length was zero, negative, NaN or infinite.
    #[error("{name} must be finite and positive, got {value} m")]
    InvalidDimension {
        /// Which parameter (`"radius_m"`, `"height_m"`, `"half_extents_m.x"`, …).
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// Too few segments around a round shape to enclose a volume, or more than
    /// [`MAX_ROUND_SEGMENTS`].
    #[error("{segments} segments is outside {min}–{max}")]
    SegmentsOutOfRange {
        /// Segments asked for.
        segments: u32,
        /// The minimum.
        min: u32,
        /// The maximum.
        max: u32,
    },
    /// More sphere subdivisions than [`MAX_SPHERE_SUBDIVISIONS`].
    #[error("{subdivisions} sphere subdivisions exceeds the maximum of {max}")]
    TooManySubdivisions {
        /// Levels asked for.
        subdivisions: u32,
        /// The maximum.
        max: u32,
    },
    /// The generated mesh failed validation (only possible for extreme dimensions, where
    /// the coordinates overflow).
    #[error(transparent)]
    Mesh(#[from] MeshError),
}

fn check_length(name: &'static str, value: f64) -> Result<(), ShapeError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ShapeError::InvalidDimension { name, value })
    }
}

fn check_segments(segments: u32) -> Result<(), ShapeError> {
    let (min, max) = (3, MAX_ROUND_SEGMENTS);
    if (min..=max).contains(&segments) {
        Ok(())
    } else {
        Err(ShapeError::SegmentsOutOfRange { segments, min, max })
    }
}

/// A geodesic sphere: an icosahedron whose faces are split in four `subdivisions` times, with
/// every vertex pushed out onto the sphere. It has `20 · 4^subdivisions` triangles.
///
/// Its triangles are far more uniform than a latitude–longitude sphere's, with no slivers at
/// the poles, which keeps nearest-point queries and contact maps even over the surface. See
/// [`DEFAULT_SPHERE_SUBDIVISIONS`] for the level used by the default object.
///
/// # Example
/// ```
/// use macs_core::object::shapes::sphere;
/// let ball = sphere(0.1, 3)?;
/// assert_eq!(ball.triangles().len(), 1280);
/// # Ok::<(), macs_core::object::shapes::ShapeError>(())
/// ```
pub fn sphere(radius_m: f64, subdivisions: u32) -> Result<TriMesh, ShapeError> {
    check_length("radius_m", radius_m)?;
    if subdivisions > MAX_SPHERE_SUBDIVISIONS {
        return Err(ShapeError::TooManySubdivisions {
            subdivisions,
            max: MAX_SPHERE_SUBDIVISIONS,
        });
    }
    let (mut directions, mut triangles) = icosahedron();
    for _ in 0..subdivisions {
        triangles = split_in_four(&mut directions, &triangles);
    }
    let positions = directions.into_iter().map(|d| d * radius_m).collect();
    Ok(TriMesh::new(positions, triangles)?)
}

/// The 12 unit vertices and 20 outward faces of a regular icosahedron.
fn icosahedron() -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let phi = 0.5 * (1.0 + 5f64.sqrt());
    let mut vertices = Vec::with_capacity(12);
    for a in [-1.0, 1.0] {
        for b in [-phi, phi] {
            // Three golden rectangles in the three coordinate planes.
            vertices.push(DVec3::new(a, b, 0.0));
            vertices.push(DVec3::new(0.0, a, b));
            vertices.push(DVec3::new(b, 0.0, a));
        }
    }
    // With these coordinates every edge has length 2: the faces are exactly the vertex
    // triples that are pairwise at that distance.
    let is_edge = |i: usize, j: usize| (vertices[i].distance(vertices[j]) - 2.0).abs() < 1e-9;
    let mut faces = Vec::with_capacity(20);
    for i in 0..12 {
        for j in i + 1..12 {
            for k in j + 1..12 {
                if is_edge(i, j) && is_edge(j, k) && is_edge(i, k) {
                    let (a, b, c) = (vertices[i], vertices[j], vertices[k]);
                    // The solid is convex around the origin: outward means the normal
                    // points away from it.
                    let outward = (b - a).cross(c - a).dot(a + b + c) > 0.0;
                    let (i, j, k) = (i as u32, j as u32, k as u32);
                    faces.push(if outward { [i, j, k] } else { [i, k, j] });
                }
            }
        }
    }
    let unit = vertices.into_iter().map(DVec3::normalize).collect();
    (unit, faces)
}

/// Splits every triangle into four at its edge midpoints (shared between neighbours, so the
/// mesh stays welded), pushing the new vertices onto the unit sphere.
fn split_in_four(vertices: &mut Vec<DVec3>, triangles: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
    let mut midpoint = |a: u32, b: u32, vertices: &mut Vec<DVec3>| -> u32 {
        *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
            let m = (vertices[a as usize] + vertices[b as usize]).normalize();
            vertices.push(m);
            (vertices.len() - 1) as u32
        })
    };
    let mut out = Vec::with_capacity(triangles.len() * 4);
    for &[a, b, c] in triangles {
        let ab = midpoint(a, b, vertices);
        let bc = midpoint(b, c, vertices);
        let ca = midpoint(c, a, vertices);
        out.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    out
}

/// A box with the given half extents along X, Y and Z (12 triangles).
pub fn cuboid(half_extents_m: DVec3) -> Result<TriMesh, ShapeError> {
    check_length("half_extents_m.x", half_extents_m.x)?;
    check_length("half_extents_m.y", half_extents_m.y)?;
    check_length("half_extents_m.z", half_extents_m.z)?;
    // Corner i has coordinate +h on axis k when bit k of i is set.
    let positions = (0..8u32)
        .map(|i| {
            let sign = |bit: u32| if i & (1 << bit) != 0 { 1.0 } else { -1.0 };
            half_extents_m * DVec3::new(sign(0), sign(1), sign(2))
        })
        .collect();
    // Each face as a quad, counter-clockwise seen from outside.
    let quads = [
        [0, 4, 6, 2], // -X
        [1, 3, 7, 5], // +X
        [0, 1, 5, 4], // -Y
        [2, 6, 7, 3], // +Y
        [0, 2, 3, 1], // -Z
        [4, 5, 7, 6], // +Z
    ];
    let triangles = quads
        .iter()
        .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
        .collect();
    Ok(TriMesh::new(positions, triangles)?)
}

/// A prism with a regular `segments`-gon cross-section inscribed in a circle of `radius_m`,
/// axis along Y, spanning `-height_m / 2 ..= height_m / 2`.
pub fn cylinder(radius_m: f64, height_m: f64, segments: u32) -> Result<TriMesh, ShapeError> {
    check_length("radius_m", radius_m)?;
    check_length("height_m", height_m)?;
    check_segments(segments)?;
    let half = 0.5 * height_m;
    let n = segments;
    // Vertices: bottom ring 0..n, top ring n..2n, bottom centre 2n, top centre 2n + 1.
    let mut positions: Vec<DVec3> = ring(radius_m, -half, n);
    positions.extend(ring(radius_m, half, n));
    positions.push(DVec3::new(0.0, -half, 0.0));
    positions.push(DVec3::new(0.0, half, 0.0));
    let (bottom, top) = (2 * n, 2 * n + 1);
    let mut triangles = Vec::with_capacity(4 * n as usize);
    for i in 0..n {
        let j = (i + 1) % n;
        triangles.push([i, j + n, j]);
        triangles.push([i, i + n, j + n]);
        triangles.push([bottom, i, j]);
        triangles.push([top, j + n, i + n]);
    }
    Ok(TriMesh::new(positions, triangles)?)
}

/// A pyramid over a regular `segments`-gon inscribed in a circle of `radius_m`, apex up.
///
/// Centred at its centroid: the base is at `y = -height_m / 4` and the apex at
/// `y = 3 · height_m / 4`, so the origin is the centre of mass as for the other shapes.
pub fn cone(radius_m: f64, height_m: f64, segments: u32) -> Result<TriMesh, ShapeError> {
    check_length("radius_m", radius_m)?;
    check_length("height_m", height_m)?;
    check_segments(segments)?;
    let n = segments;
    // Vertices: base ring 0..n, base centre n, apex n + 1.
    let mut positions = ring(radius_m, -0.25 * height_m, n);
    positions.push(DVec3::new(0.0, -0.25 * height_m, 0.0));
    positions.push(DVec3::new(0.0, 0.75 * height_m, 0.0));
    let (base, apex) = (n, n + 1);
    let mut triangles = Vec::with_capacity(2 * n as usize);
    for i in 0..n {
        let j = (i + 1) % n;
        triangles.push([i, apex, j]);
        triangles.push([base, i, j]);
    }
    Ok(TriMesh::new(positions, triangles)?)
}

/// `n` points on a horizontal circle at height `y`, going from +X towards +Z (clockwise seen
/// from above; the windings above are chosen for that order).
fn ring(radius_m: f64, y: f64, n: u32) -> Vec<DVec3> {
    (0..n)
        .map(|i| {
            let angle = TAU * f64::from(i) / f64::from(n);
            DVec3::new(radius_m * angle.cos(), y, radius_m * angle.sin())
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn assert_closed_outward(mesh: &TriMesh) {
        let topology = mesh.topology();
        assert!(topology.is_closed_manifold(), "{topology:?}");
        assert_eq!(topology.components, 1);
        assert!(mesh.signed_volume() > 0.0);
        assert!(mesh.self_intersections().is_empty());
    }

    #[test]
    fn sphere_is_closed_and_outward_with_expected_counts() {
        for level in 0..=4 {
            let mesh = sphere(0.1, level).unwrap();
            assert_eq!(mesh.triangles().len(), 20 * 4usize.pow(level));
            assert_eq!(mesh.positions().len(), 10 * 4usize.pow(level) + 2);
            assert_closed_outward(&mesh);
        }
    }

    #[test]
    fn default_sphere_deviation_is_sub_millimetre() {
        let r = 0.1;
        let mesh = sphere(r, DEFAULT_SPHERE_SUBDIVISIONS).unwrap();
        for p in mesh.positions() {
            assert!((p.length() - r).abs() < 1e-15);
        }
        // The deepest point of a face below the sphere is where the face plane is closest
        // to the centre: the foot of the perpendicular lies inside these near-equilateral
        // triangles, so it is the plane distance.
        let deepest = (0..mesh.triangles().len())
            .map(|t| {
                let [a, ..] = mesh.triangle_corners(t);
                r - mesh.face_normal(t).dot(a)
            })
            .fold(0.0, f64::max);
        assert!(deepest < 1.15e-4, "max deviation {deepest} m");
        assert!(deepest > 1.1e-4, "max deviation {deepest} m");
        let volume = 4.0 / 3.0 * PI * r.powi(3);
        assert!((mesh.signed_volume() - volume).abs() / volume < 3e-3);
    }

    #[test]
    fn cuboid_volume_and_bounds() {
        let h = DVec3::new(0.05, 0.1, 0.02);
        let mesh = cuboid(h).unwrap();
        assert_closed_outward(&mesh);
        assert!((mesh.signed_volume() - 8.0 * h.x * h.y * h.z).abs() < 1e-15);
        assert_eq!(mesh.bounds().min, -h);
        assert_eq!(mesh.bounds().max, h);
    }

    #[test]
    fn cylinder_and_cone_volumes_and_centroids() {
        let (r, h, n) = (0.04, 0.2, 24);
        let base_area = 0.5 * f64::from(n) * r * r * (TAU / f64::from(n)).sin();
        let cyl = cylinder(r, h, n).unwrap();
        assert_closed_outward(&cyl);
        assert!((cyl.signed_volume() - base_area * h).abs() < 1e-15);
        let cone_mesh = cone(r, h, n).unwrap();
        assert_closed_outward(&cone_mesh);
        assert!((cone_mesh.signed_volume() - base_area * h / 3.0).abs() < 1e-15);
        assert!((cone_mesh.bounds().min.y + h / 4.0).abs() < 1e-15);
        assert!((cone_mesh.bounds().max.y - 0.75 * h).abs() < 1e-15);
        for mesh in [cyl, cone_mesh] {
            assert!(volume_centroid(&mesh).length() < 1e-12);
        }
    }

    /// Centre of mass of the enclosed solid, from a tetrahedron fan about the origin.
    fn volume_centroid(mesh: &TriMesh) -> DVec3 {
        let mut moment = DVec3::ZERO;
        for t in 0..mesh.triangles().len() {
            let [a, b, c] = mesh.triangle_corners(t);
            moment += a.dot(b.cross(c)) / 6.0 * (a + b + c) / 4.0;
        }
        moment / mesh.signed_volume()
    }

    #[test]
    fn invalid_parameters_are_typed_errors() {
        assert!(matches!(
            sphere(-1.0, 2),
            Err(ShapeError::InvalidDimension {
                name: "radius_m",
                ..
            })
        ));
        assert!(matches!(
            sphere(1.0, 9),
            Err(ShapeError::TooManySubdivisions { .. })
        ));
        assert!(matches!(
            cuboid(DVec3::new(1.0, f64::NAN, 1.0)),
            Err(ShapeError::InvalidDimension { .. })
        ));
        assert!(matches!(
            cylinder(1.0, 1.0, 2),
            Err(ShapeError::SegmentsOutOfRange { .. })
        ));
        // u32::MAX would have allocated its ring before 2n overflowed.
        assert!(matches!(
            cone(1.0, 1.0, u32::MAX),
            Err(ShapeError::SegmentsOutOfRange { .. })
        ));
        assert!(matches!(
            cone(1.0, 0.0, 8),
            Err(ShapeError::InvalidDimension { .. })
        ));
        assert!(matches!(sphere(1e300, 0), Ok(_) | Err(ShapeError::Mesh(_))));
    }
}
