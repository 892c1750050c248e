//! A triangle mesh prepared for exact nearest-point and signed-distance queries.

use std::collections::HashMap;

use glam::DVec3;

use super::query::{PreparedTriangle, SurfaceFeature, SurfaceProjection, SurfaceQuery};
use crate::bvh::{Aabb, Bvh};
use crate::mesh::TriMesh;

/// A closed triangle mesh with everything needed to answer [`SurfaceQuery`] exactly: a BVH
/// over its triangles, and angle-weighted pseudonormals for the inside/outside sign.
///
/// # Why pseudonormals
///
/// The sign of the distance comes from the side of the surface the query point is on,
/// `(p − closest) · n`. When the closest point is inside a face, the face normal is the right
/// `n`. When it lies on an edge or a vertex, the offset `p − closest` points into a wedge
/// or cone between several faces, and the normal of whichever face happened to win can point
/// the wrong way (a point just outside a convex edge can be "behind" one of its two faces).
/// Bærentzen and Aanæs (2005) showed that using, for an edge, the sum of its two face
/// normals, and for a vertex, the normals of its faces weighted by their angles at the
/// vertex, gives the correct sign for every query point, wherever its closest point lies,
/// provided the mesh is closed and consistently wound.
///
/// So the mesh should be closed and welded (see [`TriMesh::topology`] and
/// [`TriMesh::welded`]): on an open mesh distances are still exact, but the sign is only
/// meaningful where the closest point is inside a face. Degenerate (zero-area) triangles are
/// skipped; a sliver in a closed mesh leaves its neighbours' shared edges with one-sided
/// pseudonormals, so signs right at that edge may be wrong.
///
/// # Example
/// ```
/// use glam::DVec3;
/// use macs_core::object::{Surface, SurfaceQuery, shapes};
///
/// let ball = Surface::new(shapes::sphere(0.1, 4)?);
/// let hit = ball.project_local_point(DVec3::new(0.0, 0.2, 0.0));
/// assert!((hit.distance - 0.1).abs() < 1e-12);
/// assert!(ball.local_signed_distance(DVec3::ZERO) < -0.099);
/// # Ok::<(), macs_core::object::shapes::ShapeError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Surface {
    mesh: TriMesh,
    bvh: Bvh,
    /// The indexed triangles, prepared for closest-point queries, in the BVH's leaf order
    /// so that a query reads them sequentially (see [`Bvh::leaf_order`]).
    leaf_triangles: Vec<PreparedTriangle>,
    /// Position of each triangle in `leaf_triangles`; `u32::MAX` for skipped triangles.
    leaf_slot: Vec<u32>,
    /// Unit face normals; zero for degenerate triangles, which the queries skip.
    face_normals: Vec<DVec3>,
    /// Per triangle, unit pseudonormals of its edges `(a, b)`, `(b, c)`, `(c, a)`.
    edge_normals: Vec<[DVec3; 3]>,
    /// Angle-weighted unit pseudonormal of each vertex.
    vertex_normals: Vec<DVec3>,
}

impl Surface {
    /// Prepares `mesh` for queries: builds the BVH over its non-degenerate triangles and the
    /// pseudonormals. Linear in the mesh size apart from the BVH build.
    pub fn new(mesh: TriMesh) -> Self {
        let count = mesh.triangles().len();
        let corners: Vec<[DVec3; 3]> = (0..count).map(|t| mesh.triangle_corners(t)).collect();
        let face_normals: Vec<DVec3> = (0..count)
            .map(|t| {
                if mesh.is_degenerate(t) {
                    DVec3::ZERO
                } else {
                    mesh.face_normal(t)
                }
            })
            .collect();
        let boxes: Vec<Aabb> = corners
            .iter()
            .zip(&face_normals)
            .map(|(c, n)| {
                if *n == DVec3::ZERO {
                    Aabb::EMPTY
                } else {
                    Aabb::from_points(*c)
                }
            })
            .collect();
        let bvh = Bvh::build(&boxes);
        let mut leaf_slot = vec![u32::MAX; count];
        for (slot, &t) in bvh.leaf_order().iter().enumerate() {
            leaf_slot[t as usize] = slot as u32;
        }
        let leaf_triangles = bvh
            .leaf_order()
            .iter()
            .map(|&t| PreparedTriangle::new(corners[t as usize]))
            .collect();
        let edge_normals = edge_pseudonormals(&mesh, &face_normals);
        let vertex_normals = vertex_pseudonormals(&mesh, &corners, &face_normals);
        Self {
            mesh,
            bvh,
            leaf_triangles,
            leaf_slot,
            face_normals,
            edge_normals,
            vertex_normals,
        }
    }

    /// The mesh the queries answer for.
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }

    /// The BVH over the mesh's triangles (primitive id = triangle index), read-only.
    pub fn bvh(&self) -> &Bvh {
        &self.bvh
    }

    /// Angle-weighted vertex pseudonormals (unit; zero for vertices on no proper triangle).
    pub fn vertex_pseudonormals(&self) -> &[DVec3] {
        &self.vertex_normals
    }

    /// Every triangle within `radius_m` of `point` (object frame), as `(triangle, distance
    /// in metres)` sorted by triangle: the candidate contacts of a hand vertex.
    pub fn local_triangles_within(&self, point: DVec3, radius_m: f64) -> Vec<(u32, f64)> {
        self.bvh
            .within_radius(point, radius_m, |t| {
                self.triangle_distance_squared(point, t)
            })
            .into_iter()
            .map(|(t, d2)| (t, d2.sqrt()))
            .collect()
    }

    /// Whether some triangle lies within `radius_m` of `point` (object frame). Much cheaper
    /// than a full projection when the answer is no, which is the common case when labelling
    /// contacts.
    pub fn local_is_within(&self, point: DVec3, radius_m: f64) -> bool {
        self.bvh
            .nearest_within(point, radius_m, |t| {
                self.triangle_distance_squared(point, t)
            })
            .is_some()
    }

    /// Exact squared distance from `point` to triangle `t` (infinite for skipped triangles).
    fn triangle_distance_squared(&self, point: DVec3, t: u32) -> f64 {
        match self.leaf_triangles.get(self.leaf_slot[t as usize] as usize) {
            Some(triangle) => triangle.closest_point(point).point.distance_squared(point),
            None => f64::INFINITY,
        }
    }

    /// The feature a barycentric triple lies on, and its pseudonormal.
    ///
    /// Only exact zeros count. The closest-point routine writes exact zeros whenever it puts
    /// the point on an edge or a vertex; when rounding makes it answer "interior" for a point
    /// that is really on an edge, the offset `p − closest` is parallel to the face normal up
    /// to that rounding, so the face normal still gives the right sign. A tolerance would
    /// only add risk: calling a near-vertex interior point a vertex swaps in a pseudonormal
    /// that need not agree with the face's.
    fn feature_normal(&self, t: usize, barycentric: [f64; 3]) -> (SurfaceFeature, DVec3) {
        let tri = self.mesh.triangles()[t];
        let zero = barycentric.map(|x| x == 0.0);
        match zero {
            [false, false, false] => (SurfaceFeature::Face, self.face_normals[t]),
            [true, true, _] => self.vertex_feature(t, tri[2]),
            [true, _, true] => self.vertex_feature(t, tri[1]),
            [_, true, true] => self.vertex_feature(t, tri[0]),
            // The zero coordinate belongs to the corner opposite the edge.
            [false, false, true] => (
                SurfaceFeature::Edge([tri[0], tri[1]]),
                self.edge_normals[t][0],
            ),
            [true, false, false] => (
                SurfaceFeature::Edge([tri[1], tri[2]]),
                self.edge_normals[t][1],
            ),
            [false, true, false] => (
                SurfaceFeature::Edge([tri[2], tri[0]]),
                self.edge_normals[t][2],
            ),
        }
    }

    fn vertex_feature(&self, t: usize, v: u32) -> (SurfaceFeature, DVec3) {
        let n = self.vertex_normals[v as usize];
        let n = if n == DVec3::ZERO {
            self.face_normals[t]
        } else {
            n
        };
        (SurfaceFeature::Vertex(v), n)
    }
}

impl SurfaceQuery for Surface {
    fn project_local_point(&self, point: DVec3) -> SurfaceProjection {
        let Some(nearest) = self
            .bvh
            .nearest(point, |t| self.triangle_distance_squared(point, t))
        else {
            return SurfaceProjection::UNDEFINED;
        };
        let t = nearest.primitive as usize;
        let closest = self.leaf_triangles[self.leaf_slot[t] as usize].closest_point(point);
        let (feature, normal) = self.feature_normal(t, closest.barycentric);
        let distance = nearest.distance_squared.sqrt();
        let is_inside = (point - closest.point).dot(normal) < 0.0;
        SurfaceProjection {
            point: closest.point,
            normal,
            face_normal: self.face_normals[t],
            triangle: nearest.primitive,
            barycentric: closest.barycentric,
            feature,
            distance,
            signed_distance: if is_inside { -distance } else { distance },
            is_inside,
        }
    }
}

/// Unit pseudonormal of every triangle edge: the normalised sum of the unit normals of the
/// faces sharing it. A boundary edge keeps its one face normal; a knife edge whose normals
/// cancel falls back to the face's own normal.
fn edge_pseudonormals(mesh: &TriMesh, face_normals: &[DVec3]) -> Vec<[DVec3; 3]> {
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    let mut sums: HashMap<(u32, u32), DVec3> = HashMap::new();
    for (tri, n) in mesh.triangles().iter().zip(face_normals) {
        for k in 0..3 {
            *sums.entry(key(tri[k], tri[(k + 1) % 3])).or_default() += *n;
        }
    }
    mesh.triangles()
        .iter()
        .zip(face_normals)
        .map(|(tri, &n)| {
            std::array::from_fn(|k| {
                let sum = sums
                    .get(&key(tri[k], tri[(k + 1) % 3]))
                    .copied()
                    .unwrap_or_default();
                sum.try_normalize().unwrap_or(n)
            })
        })
        .collect()
}

/// Angle-weighted vertex pseudonormals: each face contributes its unit normal times its
/// interior angle at the vertex, which (unlike area weights) makes the result independent of
/// how the faces around the vertex happen to be triangulated.
fn vertex_pseudonormals(
    mesh: &TriMesh,
    corners: &[[DVec3; 3]],
    face_normals: &[DVec3],
) -> Vec<DVec3> {
    let mut sums = vec![DVec3::ZERO; mesh.positions().len()];
    for ((tri, c), &n) in mesh.triangles().iter().zip(corners).zip(face_normals) {
        if n == DVec3::ZERO {
            continue;
        }
        for k in 0..3 {
            let (e1, e2) = (c[(k + 1) % 3] - c[k], c[(k + 2) % 3] - c[k]);
            // atan2 of |cross| and dot stays accurate for angles near 0 and π.
            let angle = e1.cross(e2).length().atan2(e1.dot(e2));
            sums[tri[k] as usize] += angle * n;
        }
    }
    sums.into_iter().map(DVec3::normalize_or_zero).collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::object::closest_point_on_triangle;
    use crate::object::shapes::{cone, cuboid, cylinder, sphere};
    use crate::rotation::RigidTransform;
    use glam::DQuat;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_unit(rng: &mut ChaCha8Rng) -> DVec3 {
        loop {
            let v = DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            if v.length_squared() > 1e-3 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }

    /// An icosphere with random smooth radial bumps of up to ±30 %: star-shaped (so still
    /// closed and embedded) but with concave valleys and ridges.
    pub(crate) fn bumpy_sphere(rng: &mut ChaCha8Rng, radius_m: f64, level: u32) -> TriMesh {
        let waves: Vec<(DVec3, f64, f64)> = (0..6)
            .map(|_| {
                let dir = random_unit(rng) * rng.random_range(2.0..6.0);
                (
                    dir,
                    rng.random_range(0.0..6.3),
                    rng.random_range(0.02..0.05),
                )
            })
            .collect();
        let ball = sphere(1.0, level).unwrap();
        let positions = ball
            .positions()
            .iter()
            .map(|&d| {
                let bump: f64 = waves
                    .iter()
                    .map(|(k, phase, a)| a * (k.dot(d) + phase).sin())
                    .sum();
                d * radius_m * (1.0 + bump)
            })
            .collect();
        TriMesh::new(positions, ball.triangles().to_vec()).unwrap()
    }

    /// Brute force over every triangle: `(squared distance, triangle)`, lowest index on ties.
    fn brute_force(mesh: &TriMesh, p: DVec3) -> (f64, u32) {
        let mut best = (f64::INFINITY, u32::MAX);
        for t in 0..mesh.triangles().len() {
            if mesh.is_degenerate(t) {
                continue;
            }
            let d = closest_point_on_triangle(p, mesh.triangle_corners(t))
                .point
                .distance_squared(p);
            if d < best.0 {
                best = (d, t as u32);
            }
        }
        best
    }

    /// Ray-parity inside test, decided independently of the pseudonormals: the majority of
    /// three random rays crossing the surface an odd number of times.
    fn inside_by_parity(mesh: &TriMesh, p: DVec3, rng: &mut ChaCha8Rng) -> bool {
        let votes = (0..3)
            .filter(|_| {
                let dir = random_unit(rng);
                let crossings = (0..mesh.triangles().len())
                    .filter(|&t| ray_hits(p, dir, mesh.triangle_corners(t)))
                    .count();
                crossings % 2 == 1
            })
            .count();
        votes >= 2
    }

    /// Möller–Trumbore ray–triangle test (ray from `origin` along `dir`, t > 0).
    fn ray_hits(origin: DVec3, dir: DVec3, [a, b, c]: [DVec3; 3]) -> bool {
        let (e1, e2) = (b - a, c - a);
        let h = dir.cross(e2);
        let det = e1.dot(h);
        if det.abs() < 1e-300 {
            return false;
        }
        let s = origin - a;
        let u = s.dot(h) / det;
        let q = s.cross(e1);
        let v = dir.dot(q) / det;
        let t = e2.dot(q) / det;
        (0.0..=1.0).contains(&u) && v >= 0.0 && u + v <= 1.0 && t > 0.0
    }

    /// Query points of every kind: on vertices, on edges, on faces, just off the surface on
    /// both sides, anywhere inside the bounds, and far away.
    fn query_points(mesh: &TriMesh, rng: &mut ChaCha8Rng) -> Vec<(DVec3, bool)> {
        let mut points = Vec::new();
        let bounds = mesh.bounds();
        let size = bounds.size().max_element();
        let tri_count = mesh.triangles().len();
        for _ in 0..60 {
            let t = rng.random_range(0..tri_count);
            let [a, b, c] = mesh.triangle_corners(t);
            let (s, r) = (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
            let (s, r) = if s + r > 1.0 {
                (1.0 - s, 1.0 - r)
            } else {
                (s, r)
            };
            let on_face = a + s * (b - a) + r * (c - a);
            let on_edge = a + s * (b - a);
            points.push((a, true));
            points.push((on_edge, true));
            points.push((on_face, true));
            let offset = mesh.face_normal(t) * size * 10f64.powf(rng.random_range(-6.0..-1.5));
            points.push((on_face + offset, false));
            points.push((on_face - offset, false));
            points.push((a + random_unit(rng) * size * 1e-3, false));
            points.push((on_edge + random_unit(rng) * size * 1e-4, false));
            let inside_box = bounds.min
                + bounds.size()
                    * DVec3::new(
                        rng.random_range(0.0..1.0),
                        rng.random_range(0.0..1.0),
                        rng.random_range(0.0..1.0),
                    );
            points.push((inside_box, false));
            points.push((
                bounds.center() + random_unit(rng) * size * rng.random_range(2.0..20.0),
                false,
            ));
        }
        points
    }

    /// Nearest point and distance equal brute force, the reported fields are consistent,
    /// and the sign agrees with ray parity wherever the point is not on the surface.
    fn check_against_brute_force(mesh: TriMesh, seed: u64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let surface = Surface::new(mesh.clone());
        let size = mesh.bounds().size().max_element();
        for (p, on_surface) in query_points(&mesh, &mut rng) {
            let hit = surface.project_local_point(p);
            let (d2, t) = brute_force(&mesh, p);
            assert!((hit.distance - d2.sqrt()).abs() <= 1e-12, "distance at {p}");
            assert_eq!(hit.triangle, t, "triangle at {p}");
            assert!((hit.point.distance(p) - hit.distance).abs() <= 1e-12);
            let [u, v, w] = hit.barycentric;
            let [a, b, c] = mesh.triangle_corners(t as usize);
            assert!((u * a + v * b + w * c - hit.point).length() <= 1e-12);
            assert!((hit.normal.length() - 1.0).abs() < 1e-12);
            assert_eq!(hit.signed_distance.abs(), hit.distance);
            assert_eq!(hit.is_inside, hit.signed_distance < 0.0);
            if on_surface {
                assert!(
                    hit.distance <= 1e-12 * size.max(1.0),
                    "on-surface point {p}"
                );
            } else if hit.distance > 1e-9 * size {
                let inside = inside_by_parity(&mesh, p, &mut rng);
                assert_eq!(
                    hit.is_inside, inside,
                    "sign at {p}, distance {}",
                    hit.distance
                );
            }
        }
    }

    #[test]
    fn bumpy_spheres_match_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        for (seed, level) in [(1, 2), (2, 3), (3, 3)] {
            let mesh = bumpy_sphere(&mut rng, 0.1, level);
            assert!(mesh.topology().is_closed_manifold());
            check_against_brute_force(mesh, seed);
        }
    }

    #[test]
    fn procedural_shapes_match_brute_force() {
        check_against_brute_force(cuboid(DVec3::new(0.05, 0.02, 0.1)).unwrap(), 4);
        check_against_brute_force(cone(0.04, 0.12, 16).unwrap(), 5);
        check_against_brute_force(cylinder(0.03, 0.2, 12).unwrap(), 6);
    }

    #[test]
    fn loaded_obj_matches_brute_force() {
        use crate::object::load::{LoadOptions, load_obj};
        use std::fmt::Write as _;
        let mut rng = ChaCha8Rng::seed_from_u64(31);
        let mesh = bumpy_sphere(&mut rng, 0.1, 2);
        let mut text = String::from("# bumpy sphere\no bumpy\n");
        for p in mesh.positions() {
            writeln!(text, "v {} {} {}", p.x, p.y, p.z).unwrap();
        }
        for t in mesh.triangles() {
            writeln!(text, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1).unwrap();
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bumpy.obj");
        std::fs::write(&path, text).unwrap();
        let loaded = load_obj(&path, &LoadOptions::default()).unwrap();
        assert_eq!(loaded.triangles().len(), mesh.triangles().len());
        assert!(loaded.topology().is_closed_manifold());
        check_against_brute_force(loaded, 7);
    }

    #[test]
    fn exact_vertex_and_edge_queries_use_pseudonormals() {
        let cube = Surface::new(cuboid(DVec3::splat(1.0)).unwrap());
        // Outside a corner: the corner is the closest point and the normal is the diagonal.
        let corner = cube.project_local_point(DVec3::splat(2.0));
        assert!(matches!(corner.feature, SurfaceFeature::Vertex(_)));
        assert!((corner.normal - DVec3::splat(1.0).normalize()).length() < 1e-12);
        assert!((corner.signed_distance - 3f64.sqrt()).abs() < 1e-12);
        // Outside an edge: the edge normal bisects the two faces.
        let edge = cube.project_local_point(DVec3::new(1.5, 1.5, 0.25));
        assert!(matches!(edge.feature, SurfaceFeature::Edge(_)));
        assert!((edge.normal - DVec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-12);
        assert!(!edge.is_inside);
        // Inside, nearest to a face.
        let inner = cube.project_local_point(DVec3::new(0.9, 0.0, 0.1));
        assert!(inner.is_inside);
        assert!((inner.signed_distance + 0.1).abs() < 1e-12);
    }

    #[test]
    fn radius_query_matches_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(41);
        let mesh = bumpy_sphere(&mut rng, 0.1, 3);
        let surface = Surface::new(mesh.clone());
        for _ in 0..100 {
            let p = random_unit(&mut rng) * rng.random_range(0.05..0.14);
            let r = 0.005;
            let got = surface.local_triangles_within(p, r);
            let want: Vec<u32> = (0..mesh.triangles().len())
                .filter(|&t| {
                    closest_point_on_triangle(p, mesh.triangle_corners(t))
                        .point
                        .distance_squared(p)
                        <= r * r
                })
                .map(|t| t as u32)
                .collect();
            assert_eq!(got.iter().map(|&(t, _)| t).collect::<Vec<_>>(), want);
            assert!(got.iter().all(|&(_, d)| d <= r));
        }
    }

    #[test]
    fn world_queries_follow_the_pose_and_batches_keep_order() {
        let mut rng = ChaCha8Rng::seed_from_u64(51);
        let surface = Surface::new(bumpy_sphere(&mut rng, 0.1, 3));
        let pose = RigidTransform::new(
            DQuat::from_axis_angle(random_unit(&mut rng), 1.1),
            DVec3::new(0.3, 1.2, -0.4),
        );
        let local: Vec<DVec3> = (0..1000)
            .map(|_| random_unit(&mut rng) * rng.random_range(0.0..0.3))
            .collect();
        let world: Vec<DVec3> = local.iter().map(|&p| pose.transform_point(p)).collect();
        let batch_local = surface.project_local_points(&local);
        let batch_world = surface.project_points(&pose, &world);
        for ((p, l), w) in local.iter().zip(&batch_local).zip(&batch_world) {
            assert_eq!(*l, surface.project_local_point(*p));
            assert!((w.distance - l.distance).abs() < 1e-12);
            if l.distance > 1e-9 {
                assert_eq!(w.is_inside, l.is_inside);
            }
            assert!((w.point - pose.transform_point(l.point)).length() < 1e-12);
            assert!((w.normal - pose.transform_vector(l.normal)).length() < 1e-12);
        }
        let p = world[3];
        assert_eq!(
            surface.signed_distance(&pose, p),
            surface.local_signed_distance(pose.inverse_transform_point(p))
        );
    }

    #[test]
    fn non_finite_queries_are_undefined_not_panics() {
        let surface = Surface::new(sphere(0.1, 2).unwrap());
        for p in [
            DVec3::NAN,
            DVec3::INFINITY,
            DVec3::new(0.0, f64::NEG_INFINITY, 0.0),
        ] {
            let hit = surface.project_local_point(p);
            assert!(hit.distance.is_nan());
            assert!(!hit.is_inside);
        }
    }

    #[test]
    fn degenerate_triangles_are_skipped() {
        let cube = cuboid(DVec3::ONE).unwrap();
        let mut positions = cube.positions().to_vec();
        positions.push(DVec3::new(5.0, 0.0, 0.0));
        let far = positions.len() as u32 - 1;
        let mut triangles = cube.triangles().to_vec();
        // A zero-area sliver sticking out towards the query point.
        triangles.push([far, far, 0]);
        let surface = Surface::new(TriMesh::new(positions, triangles).unwrap());
        let hit = surface.project_local_point(DVec3::new(5.0, 0.0, 0.0));
        assert!((hit.distance - 4.0).abs() < 1e-12);
        assert!(hit.triangle < 12);
    }
}
