//! Indexed triangle meshes shared by the hand model and the objects.
//!
//! Besides the validated container, this module answers the questions a mesh producer asks
//! before handing a mesh to the queries: is it closed, manifold and consistently wound
//! ([`TriMesh::topology`]), and does it cut through itself ([`TriMesh::self_intersections`])?
//! Signed distances (see [`crate::object`]) are only meaningful on meshes that pass both.

use std::collections::HashMap;

use glam::DVec3;

use crate::bvh::{Aabb, Bvh};

/// Why a triangle mesh was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// The mesh has no triangles (or no vertices).
    #[error("the mesh is empty: {vertices} vertices, {triangles} triangles")]
    Empty {
        /// Number of vertices found.
        vertices: usize,
        /// Number of triangles found.
        triangles: usize,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {index} has a non-finite coordinate {position:?}")]
    NonFiniteVertex {
        /// Index of the offending vertex.
        index: usize,
        /// Its coordinates.
        position: [f64; 3],
    },
    /// A triangle refers to a vertex that does not exist.
    #[error(
        "triangle {triangle} refers to vertex {vertex}, but the mesh has {vertex_count} vertices"
    )]
    IndexOutOfRange {
        /// Index of the offending triangle.
        triangle: usize,
        /// The out-of-range vertex index.
        vertex: u32,
        /// Number of vertices in the mesh.
        vertex_count: usize,
    },
    /// Every triangle has zero area, so there is no surface to query.
    #[error("all {triangles} triangles are degenerate (zero area)")]
    AllDegenerate {
        /// Number of triangles.
        triangles: usize,
    },
}

/// An indexed triangle mesh in metres. Winding is counter-clockwise seen from outside,
/// so face normals `(b - a) × (c - a)` point outwards on a closed mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Builds a mesh after checking that it is non-empty, finite, and that every index is in
    /// range. Degenerate (zero-area) triangles are kept — queries skip them — unless all are.
    pub fn new(positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        if positions.is_empty() || triangles.is_empty() {
            return Err(MeshError::Empty {
                vertices: positions.len(),
                triangles: triangles.len(),
            });
        }
        if let Some((index, p)) = positions.iter().enumerate().find(|(_, p)| !p.is_finite()) {
            return Err(MeshError::NonFiniteVertex {
                index,
                position: p.to_array(),
            });
        }
        let vertex_count = positions.len();
        for (triangle, tri) in triangles.iter().enumerate() {
            if let Some(&vertex) = tri.iter().find(|&&v| v as usize >= vertex_count) {
                return Err(MeshError::IndexOutOfRange {
                    triangle,
                    vertex,
                    vertex_count,
                });
            }
        }
        let mesh = Self {
            positions,
            triangles,
        };
        if (0..mesh.triangles.len()).all(|t| mesh.triangle_area(t) <= 0.0) {
            return Err(MeshError::AllDegenerate {
                triangles: mesh.triangles.len(),
            });
        }
        Ok(mesh)
    }

    /// Vertex positions.
    pub fn positions(&self) -> &[DVec3] {
        &self.positions
    }

    /// Triangles as vertex index triples.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// The three corners of triangle `t`.
    pub fn triangle_corners(&self, t: usize) -> [DVec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Area of triangle `t` in m².
    pub fn triangle_area(&self, t: usize) -> f64 {
        let [a, b, c] = self.triangle_corners(t);
        0.5 * (b - a).cross(c - a).length()
    }

    /// Unit normal of triangle `t`, outward for counter-clockwise winding; zero when the
    /// triangle is degenerate, so callers can skip it instead of propagating NaN.
    pub fn face_normal(&self, t: usize) -> DVec3 {
        let [a, b, c] = self.triangle_corners(t);
        (b - a).cross(c - a).normalize_or_zero()
    }

    /// Area-weighted unit vertex normals, for shading and for displacing a surface along its
    /// normal. Large triangles dominate, which is what rendering wants; the signed-distance
    /// sign uses angle-weighted pseudonormals instead (see [`crate::object::Surface`]).
    /// Vertices used by no (non-degenerate) triangle get a zero normal.
    pub fn vertex_normals(&self) -> Vec<DVec3> {
        let mut sums = vec![DVec3::ZERO; self.positions.len()];
        for (t, tri) in self.triangles.iter().enumerate() {
            let [a, b, c] = self.triangle_corners(t);
            // |(b - a) × (c - a)| is twice the area: the weight comes for free.
            let weighted = (b - a).cross(c - a);
            for &v in tri {
                sums[v as usize] += weighted;
            }
        }
        sums.into_iter().map(DVec3::normalize_or_zero).collect()
    }

    /// Axis-aligned bounds of the vertices.
    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(self.positions.iter().copied())
    }

    /// Total surface area in m².
    pub fn surface_area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| self.triangle_area(t))
            .sum()
    }

    /// Signed enclosed volume in m³ (divergence theorem): positive for a closed mesh wound
    /// outward, negative when it is wound inside out. Meaningless on open meshes.
    pub fn signed_volume(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.triangle_corners(t);
                a.dot(b.cross(c))
            })
            .sum::<f64>()
            / 6.0
    }

    /// The same surface with vertices at bit-identical positions merged.
    ///
    /// Exported meshes (OBJ, glTF) split vertices along UV and normal seams; until they are
    /// merged the seams look like boundary edges to [`TriMesh::topology`] and to the
    /// pseudonormals that give signed distances their sign. Unused vertices are dropped.
    pub fn welded(&self) -> Self {
        let mut first: HashMap<[u64; 3], u32> = HashMap::new();
        let mut positions = Vec::new();
        let mut remap = vec![u32::MAX; self.positions.len()];
        for tri in &self.triangles {
            for &v in tri {
                let p = self.positions[v as usize];
                // `+ 0.0` turns -0.0 into 0.0 so the two zeros weld.
                let key = (p + DVec3::ZERO).to_array().map(f64::to_bits);
                remap[v as usize] = *first.entry(key).or_insert_with(|| {
                    positions.push(p);
                    (positions.len() - 1) as u32
                });
            }
        }
        let triangles = self
            .triangles
            .iter()
            .map(|tri| tri.map(|v| remap[v as usize]))
            .collect();
        Self {
            positions,
            triangles,
        }
    }

    /// Counts the ways the mesh fails to be a closed, consistently wound 2-manifold.
    ///
    /// A [`TriMesh`] may be any triangle soup; this report is how a mesh producer (the
    /// procedural hand, a loader) checks that it made a watertight surface before trusting
    /// inside/outside answers on it.
    pub fn topology(&self) -> Topology {
        topology::report(self)
    }

    /// Pairs `(i, j)`, `i < j`, of triangles that intersect (touching counts) although they
    /// share no vertex index, sorted.
    ///
    /// Triangles that share a vertex always touch there, so they are not reported; this
    /// assumes the mesh is welded ([`TriMesh::welded`]), otherwise seams show up as
    /// intersections. Degenerate triangles are skipped. The test is exact in the sense of
    /// being analytic (orientation predicates on the corners, no sampling), evaluated in
    /// `f64`: only configurations within rounding of touching can be misjudged. Candidate
    /// pairs come from a BVH over the triangle boxes, so the cost is near-linear.
    pub fn self_intersections(&self) -> Vec<(u32, u32)> {
        let boxes: Vec<Aabb> = (0..self.triangles.len())
            .map(|t| {
                if self.is_degenerate(t) {
                    Aabb::EMPTY
                } else {
                    Aabb::from_points(self.triangle_corners(t))
                }
            })
            .collect();
        let bvh = Bvh::build(&boxes);
        let mut pairs = Vec::new();
        for (i, bounds) in boxes.iter().enumerate() {
            if !bounds.is_valid() {
                continue;
            }
            let tri_i = self.triangles[i];
            bvh.for_each_overlapping(bounds, |j| {
                let tri_j = self.triangles[j as usize];
                if (j as usize) > i
                    && !tri_i.iter().any(|v| tri_j.contains(v))
                    && boxes[j as usize].intersects(bounds)
                    && intersect::triangles_intersect(
                        self.triangle_corners(i),
                        self.triangle_corners(j as usize),
                    )
                {
                    pairs.push((i as u32, j));
                }
            });
        }
        pairs.sort_unstable();
        pairs
    }

    /// True when triangle `t` repeats a vertex index or has zero area.
    pub fn is_degenerate(&self, t: usize) -> bool {
        let [a, b, c] = self.triangles[t];
        a == b || b == c || c == a || self.triangle_area(t) <= 0.0
    }
}

/// How far a mesh is from a closed, consistently wound 2-manifold; see [`TriMesh::topology`].
///
/// All counts are zero on a watertight mesh; [`Topology::is_closed_manifold`] checks that.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct Topology {
    /// Edges used by exactly one triangle (holes).
    pub boundary_edges: usize,
    /// Edges used by more than two triangles (fins, duplicated triangles).
    pub non_manifold_edges: usize,
    /// Vertices whose triangles do not form a single fan (e.g. two cones touching at a tip).
    pub non_manifold_vertices: usize,
    /// Two-triangle edges that both triangles traverse in the same direction: one of them is
    /// wound the wrong way.
    pub inconsistent_orientation_edges: usize,
    /// Connected components (triangles linked through shared vertices).
    pub components: usize,
    /// Triangles that repeat a vertex index (they have no proper edges).
    pub degenerate_triangles: usize,
}

impl Topology {
    /// True for a closed, edge- and vertex-manifold, consistently oriented mesh: the surfaces
    /// on which inside and outside are well defined.
    pub fn is_closed_manifold(&self) -> bool {
        self.boundary_edges == 0
            && self.non_manifold_edges == 0
            && self.non_manifold_vertices == 0
            && self.inconsistent_orientation_edges == 0
            && self.degenerate_triangles == 0
    }
}

mod topology {
    //! Edge and vertex-link counting behind [`TriMesh::topology`].

    use super::{HashMap, Topology, TriMesh};

    /// How often an undirected edge is used in each direction (low → high index and back).
    #[derive(Default, Clone, Copy)]
    struct EdgeUse {
        forward: u32,
        backward: u32,
    }

    pub(super) fn report(mesh: &TriMesh) -> Topology {
        let mut report = Topology::default();
        let mut edges: HashMap<(u32, u32), EdgeUse> = HashMap::new();
        // For each vertex, the opposite edge of every triangle around it: the vertex's link.
        let mut links: Vec<Vec<(u32, u32)>> = vec![Vec::new(); mesh.positions().len()];
        for &[a, b, c] in mesh.triangles() {
            if a == b || b == c || c == a {
                report.degenerate_triangles += 1;
                continue;
            }
            for (from, to) in [(a, b), (b, c), (c, a)] {
                let entry = edges.entry((from.min(to), from.max(to))).or_default();
                if from < to {
                    entry.forward += 1;
                } else {
                    entry.backward += 1;
                }
            }
            links[a as usize].push((b, c));
            links[b as usize].push((c, a));
            links[c as usize].push((a, b));
        }
        for e in edges.values() {
            match e.forward + e.backward {
                1 => report.boundary_edges += 1,
                2 if e.forward != 1 => report.inconsistent_orientation_edges += 1,
                2 => {}
                _ => report.non_manifold_edges += 1,
            }
        }
        report.non_manifold_vertices = links.iter().filter(|l| !link_is_connected(l)).count();
        report.components = count_components(mesh);
        report
    }

    /// A vertex is manifold when its link (the opposite edges of its triangles) is one
    /// connected path or cycle; a bow-tie vertex has two or more separate pieces.
    fn link_is_connected(link: &[(u32, u32)]) -> bool {
        if link.len() <= 1 {
            return true;
        }
        let mut ids: Vec<u32> = link.iter().flat_map(|&(u, w)| [u, w]).collect();
        ids.sort_unstable();
        ids.dedup();
        let local = |v: u32| ids.binary_search(&v).unwrap_or(0);
        let mut sets = DisjointSets::new(ids.len());
        for &(u, w) in link {
            sets.union(local(u), local(w));
        }
        sets.count() == 1
    }

    fn count_components(mesh: &TriMesh) -> usize {
        let mut sets = DisjointSets::new(mesh.positions().len());
        let mut used = vec![false; mesh.positions().len()];
        for &[a, b, c] in mesh.triangles() {
            sets.union(a as usize, b as usize);
            sets.union(b as usize, c as usize);
            for v in [a, b, c] {
                used[v as usize] = true;
            }
        }
        (0..used.len())
            .filter(|&v| used[v] && sets.find(v) == v)
            .count()
    }

    /// Union–find with path halving.
    struct DisjointSets {
        parent: Vec<usize>,
    }

    impl DisjointSets {
        fn new(n: usize) -> Self {
            Self {
                parent: (0..n).collect(),
            }
        }

        fn find(&mut self, mut x: usize) -> usize {
            while self.parent[x] != x {
                self.parent[x] = self.parent[self.parent[x]];
                x = self.parent[x];
            }
            x
        }

        fn union(&mut self, a: usize, b: usize) {
            let (ra, rb) = (self.find(a), self.find(b));
            if ra != rb {
                self.parent[ra.max(rb)] = ra.min(rb);
            }
        }

        fn count(&mut self) -> usize {
            (0..self.parent.len())
                .filter(|&x| self.find(x) == x)
                .count()
        }
    }
}

mod intersect {
    //! Triangle–triangle intersection from orientation predicates.
    //!
    //! Two closed triangles in different planes meet exactly when an edge of one crosses the
    //! other: their intersection is a segment on the line where the planes meet, and each end
    //! of it lies on the boundary of one triangle and inside the other. In a shared plane the
    //! same holds in 2D, plus the case of one triangle containing the other.

    use glam::{DVec2, DVec3};

    /// Six times the signed volume of `(a, b, c, d)`: which side of plane `abc` `d` is on.
    fn orient3d(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
        (a - d).dot((b - d).cross(c - d))
    }

    /// Twice the signed area of `(a, b, c)`.
    fn orient2d(a: DVec2, b: DVec2, c: DVec2) -> f64 {
        (b - a).perp_dot(c - a)
    }

    /// True when the closed triangles `t` and `u` share at least one point.
    pub(super) fn triangles_intersect(t: [DVec3; 3], u: [DVec3; 3]) -> bool {
        let t_vs_u = t.map(|p| orient3d(u[0], u[1], u[2], p));
        let u_vs_t = u.map(|p| orient3d(t[0], t[1], t[2], p));
        let one_side = |s: [f64; 3]| s.iter().all(|&x| x > 0.0) || s.iter().all(|&x| x < 0.0);
        if one_side(t_vs_u) || one_side(u_vs_t) {
            return false;
        }
        if t_vs_u.iter().all(|&x| x == 0.0) {
            return coplanar_triangles_intersect(t, u);
        }
        edges(t).any(|(p, q)| segment_hits_triangle(p, q, u))
            || edges(u).any(|(p, q)| segment_hits_triangle(p, q, t))
    }

    fn edges(t: [DVec3; 3]) -> impl Iterator<Item = (DVec3, DVec3)> {
        [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])].into_iter()
    }

    /// Closed segment `pq` against closed triangle `t`.
    fn segment_hits_triangle(p: DVec3, q: DVec3, t: [DVec3; 3]) -> bool {
        let sp = orient3d(t[0], t[1], t[2], p);
        let sq = orient3d(t[0], t[1], t[2], q);
        if (sp > 0.0 && sq > 0.0) || (sp < 0.0 && sq < 0.0) {
            return false;
        }
        if sp == 0.0 && sq == 0.0 {
            let to_2d = projector(t);
            let t2 = t.map(&to_2d);
            let (p2, q2) = (to_2d(p), to_2d(q));
            return point_in_triangle_2d(p2, t2)
                || (0..3).any(|k| segments_intersect_2d(p2, q2, t2[k], t2[(k + 1) % 3]));
        }
        // The line through p and q crosses the plane; it passes through the triangle when
        // it sees all three edges turning the same way.
        let s = [
            orient3d(p, q, t[0], t[1]),
            orient3d(p, q, t[1], t[2]),
            orient3d(p, q, t[2], t[0]),
        ];
        s.iter().all(|&x| x >= 0.0) || s.iter().all(|&x| x <= 0.0)
    }

    fn coplanar_triangles_intersect(t: [DVec3; 3], u: [DVec3; 3]) -> bool {
        let to_2d = projector(u);
        let (t2, u2) = (t.map(&to_2d), u.map(&to_2d));
        (0..3).any(|i| {
            (0..3).any(|j| segments_intersect_2d(t2[i], t2[(i + 1) % 3], u2[j], u2[(j + 1) % 3]))
        }) || point_in_triangle_2d(t2[0], u2)
            || point_in_triangle_2d(u2[0], t2)
    }

    /// Drops the coordinate along which `t`'s normal is largest, the projection that keeps
    /// the triangle least distorted.
    fn projector(t: [DVec3; 3]) -> impl Fn(DVec3) -> DVec2 {
        let n = (t[1] - t[0]).cross(t[2] - t[0]).abs();
        let drop = if n.x >= n.y && n.x >= n.z {
            0
        } else if n.y >= n.z {
            1
        } else {
            2
        };
        move |p: DVec3| match drop {
            0 => DVec2::new(p.y, p.z),
            1 => DVec2::new(p.z, p.x),
            _ => DVec2::new(p.x, p.y),
        }
    }

    fn point_in_triangle_2d(p: DVec2, t: [DVec2; 3]) -> bool {
        let s = [
            orient2d(t[0], t[1], p),
            orient2d(t[1], t[2], p),
            orient2d(t[2], t[0], p),
        ];
        s.iter().all(|&x| x >= 0.0) || s.iter().all(|&x| x <= 0.0)
    }

    fn segments_intersect_2d(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
        let (o1, o2) = (orient2d(a, b, c), orient2d(a, b, d));
        let (o3, o4) = (orient2d(c, d, a), orient2d(c, d, b));
        if o1 == 0.0 && o2 == 0.0 {
            // Collinear: overlap of the projections onto the line.
            let axis = b - a;
            let axis = if axis == DVec2::ZERO { d - c } else { axis };
            let (ta, tb) = (a.dot(axis), b.dot(axis));
            let (tc, td) = (c.dot(axis), d.dot(axis));
            return ta.min(tb) <= tc.max(td) && tc.min(td) <= ta.max(tb);
        }
        straddles(o1, o2) && straddles(o3, o4)
    }

    /// True when the two orientations are not strictly on the same side (zero touches).
    fn straddles(x: f64, y: f64) -> bool {
        !((x > 0.0 && y > 0.0) || (x < 0.0 && y < 0.0))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::object::shapes::{cuboid, sphere};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn with_triangles(mesh: &TriMesh, triangles: Vec<[u32; 3]>) -> TriMesh {
        TriMesh::new(mesh.positions().to_vec(), triangles).unwrap()
    }

    /// Two meshes side by side in one (indices of the second shifted).
    fn concat(a: &TriMesh, b: &TriMesh, offset: DVec3) -> TriMesh {
        let n = a.positions().len() as u32;
        let mut positions = a.positions().to_vec();
        positions.extend(b.positions().iter().map(|&p| p + offset));
        let mut triangles = a.triangles().to_vec();
        triangles.extend(b.triangles().iter().map(|t| t.map(|v| v + n)));
        TriMesh::new(positions, triangles).unwrap()
    }

    #[test]
    fn validation_rejects_bad_meshes() {
        assert!(matches!(
            TriMesh::new(vec![], vec![[0, 1, 2]]),
            Err(MeshError::Empty { .. })
        ));
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y];
        assert!(matches!(
            TriMesh::new(p.clone(), vec![[0, 1, 3]]),
            Err(MeshError::IndexOutOfRange { vertex: 3, .. })
        ));
        let mut nan = p.clone();
        nan[1].y = f64::NAN;
        assert!(matches!(
            TriMesh::new(nan, vec![[0, 1, 2]]),
            Err(MeshError::NonFiniteVertex { index: 1, .. })
        ));
        assert!(matches!(
            TriMesh::new(p, vec![[0, 1, 1]]),
            Err(MeshError::AllDegenerate { .. })
        ));
    }

    #[test]
    fn normals_bounds_and_volume_of_a_cube() {
        let cube = cuboid(DVec3::splat(0.5)).unwrap();
        assert!((cube.signed_volume() - 1.0).abs() < 1e-15);
        assert!((cube.surface_area() - 6.0).abs() < 1e-15);
        assert_eq!(cube.bounds().min, DVec3::splat(-0.5));
        for t in 0..cube.triangles().len() {
            let [a, b, c] = cube.triangle_corners(t);
            let centre = (a + b + c) / 3.0;
            // Outward: the normal is the axis the face centre sticks out along.
            let n = cube.face_normal(t);
            assert!((n.length() - 1.0).abs() < 1e-15);
            assert!(n.dot(centre) > 0.2);
        }
        for (p, n) in cube.positions().iter().zip(cube.vertex_normals()) {
            assert!((n.length() - 1.0).abs() < 1e-12);
            assert!(n.dot(*p) > 0.0);
        }
    }

    #[test]
    fn closed_sphere_is_a_closed_manifold() {
        let ball = sphere(1.0, 2).unwrap();
        let topology = ball.topology();
        assert!(topology.is_closed_manifold(), "{topology:?}");
        assert_eq!(topology.components, 1);
        // Euler characteristic of a sphere.
        let (v, f) = (ball.positions().len(), ball.triangles().len());
        assert_eq!(v + f - 3 * f / 2, 2);
    }

    #[test]
    fn topology_detects_holes_duplicates_and_flips() {
        let ball = sphere(1.0, 1).unwrap();
        let mut deleted = ball.triangles().to_vec();
        deleted.remove(7);
        let t = with_triangles(&ball, deleted).topology();
        assert_eq!(t.boundary_edges, 3);
        assert_eq!(t.non_manifold_edges, 0);
        assert!(!t.is_closed_manifold());

        let mut duplicated = ball.triangles().to_vec();
        duplicated.push(ball.triangles()[3]);
        let t = with_triangles(&ball, duplicated).topology();
        assert_eq!(t.non_manifold_edges, 3);
        assert_eq!(t.boundary_edges, 0);
        assert!(!t.is_closed_manifold());

        let mut flipped = ball.triangles().to_vec();
        let [a, b, c] = flipped[5];
        flipped[5] = [a, c, b];
        let t = with_triangles(&ball, flipped).topology();
        assert_eq!(t.inconsistent_orientation_edges, 3);
        assert_eq!(t.boundary_edges + t.non_manifold_edges, 0);
        assert!(!t.is_closed_manifold());

        let mut degenerate = ball.triangles().to_vec();
        degenerate.push([0, 0, 1]);
        let t = with_triangles(&ball, degenerate).topology();
        assert_eq!(t.degenerate_triangles, 1);
        assert!(!t.is_closed_manifold());
    }

    #[test]
    fn topology_counts_components_and_bow_tie_vertices() {
        let ball = sphere(1.0, 1).unwrap();
        let apart = concat(&ball, &ball, DVec3::new(3.0, 0.0, 0.0));
        let t = apart.topology();
        assert_eq!(t.components, 2);
        assert!(t.is_closed_manifold());

        // Place a second sphere so that its vertex opposite vertex 0 lands on vertex 0 of
        // the first, and glue the two there: a bow tie.
        let n = ball.positions().len() as u32;
        let p0 = ball.positions()[0];
        let opposite = ball
            .positions()
            .iter()
            .position(|p| (*p + p0).length() < 1e-12)
            .unwrap() as u32;
        let joined = concat(&ball, &ball, 2.0 * p0);
        let triangles = joined
            .triangles()
            .iter()
            .map(|t| t.map(|v| if v == n + opposite { 0 } else { v }))
            .collect();
        let t = with_triangles(&joined, triangles).topology();
        assert_eq!(t.components, 1);
        assert_eq!(t.non_manifold_vertices, 1);
        assert_eq!(t.boundary_edges + t.non_manifold_edges, 0);
        assert!(!t.is_closed_manifold());
    }

    #[test]
    fn welding_merges_seams() {
        let cube = cuboid(DVec3::ONE).unwrap();
        // Split every triangle into its own three vertices, as an exporter with flat
        // normals would.
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for t in 0..cube.triangles().len() {
            let base = positions.len() as u32;
            positions.extend(cube.triangle_corners(t));
            triangles.push([base, base + 1, base + 2]);
        }
        let split = TriMesh::new(positions, triangles).unwrap();
        assert_eq!(split.topology().boundary_edges, 36);
        let welded = split.welded();
        assert_eq!(welded.positions().len(), 8);
        assert!(welded.topology().is_closed_manifold());
        assert_eq!(welded.signed_volume(), split.signed_volume());
    }

    #[test]
    fn self_intersections_of_known_pairs() {
        assert!(sphere(1.0, 3).unwrap().self_intersections().is_empty());
        assert!(cuboid(DVec3::ONE).unwrap().self_intersections().is_empty());

        // Triangle 1 pierces triangle 0; triangle 2 is nearby but apart; triangle 3 lies in
        // triangle 0's plane and overlaps it; triangle 4 touches triangle 0 at one point.
        let positions = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
            DVec3::new(0.5, 0.5, -1.0),
            DVec3::new(0.5, 0.5, 1.0),
            DVec3::new(0.7, 0.4, 1.0),
            DVec3::new(3.0, 3.0, -1.0),
            DVec3::new(3.0, 3.0, 1.0),
            DVec3::new(3.2, 3.0, 1.0),
            DVec3::new(0.2, 0.2, 0.0),
            DVec3::new(-1.0, 0.3, 0.0),
            DVec3::new(0.3, -1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(2.0, 2.0, 1.0),
        ];
        let triangles = vec![[0, 1, 2], [3, 4, 5], [6, 7, 8], [9, 10, 11], [12, 13, 14]];
        let mesh = TriMesh::new(positions, triangles).unwrap();
        assert_eq!(mesh.self_intersections(), vec![(0, 1), (0, 3), (0, 4)]);
    }

    #[test]
    fn a_triangle_through_a_sphere_is_found() {
        let ball = sphere(1.0, 2).unwrap();
        let n = ball.positions().len() as u32;
        let mut positions = ball.positions().to_vec();
        positions.extend([
            DVec3::new(-2.0, -0.1, 0.05),
            DVec3::new(2.0, -0.1, 0.05),
            DVec3::new(0.0, 0.3, 0.05),
        ]);
        let mut triangles = ball.triangles().to_vec();
        triangles.push([n, n + 1, n + 2]);
        let mesh = TriMesh::new(positions, triangles).unwrap();
        let pairs = mesh.self_intersections();
        assert!(!pairs.is_empty());
        assert!(
            pairs
                .iter()
                .all(|&(_, j)| j == ball.triangles().len() as u32)
        );
    }

    /// The analytic test agrees with a sampled distance between the triangles: intersecting
    /// pairs come close, separated pairs stay apart, and the answer is symmetric.
    #[test]
    fn triangle_test_agrees_with_sampled_distance() {
        use crate::object::closest_point_on_triangle;
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let random_tri = |rng: &mut ChaCha8Rng| -> [DVec3; 3] {
            std::array::from_fn(|_| {
                DVec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                )
            })
        };
        let sampled_distance = |t: [DVec3; 3], u: [DVec3; 3]| {
            let n = 30;
            let mut best = f64::INFINITY;
            for i in 0..=n {
                for j in 0..=n - i {
                    let (s, r) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
                    for (a, b) in [(t, u), (u, t)] {
                        let p = a[0] + s * (a[1] - a[0]) + r * (a[2] - a[0]);
                        best = best.min(p.distance(closest_point_on_triangle(p, b).point));
                    }
                }
            }
            best
        };
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..400 {
            let (t, u) = (random_tri(&mut rng), random_tri(&mut rng));
            let hit = intersect::triangles_intersect(t, u);
            assert_eq!(hit, intersect::triangles_intersect(u, t));
            let d = sampled_distance(t, u);
            if hit {
                hits += 1;
                assert!(d < 0.15, "intersecting pair sampled {d} apart");
            } else {
                misses += 1;
                assert!(d > 1e-9, "disjoint pair sampled {d} apart");
            }
        }
        assert!(hits > 50 && misses > 50, "{hits} hits, {misses} misses");
    }
}
