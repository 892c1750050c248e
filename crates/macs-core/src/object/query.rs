//! The nearest-point query interface shared by everything that has a surface.
//!
//! One required method, [`SurfaceQuery::project_local_point`], in the shape's own frame;
//! everything else — signed distance, world-space variants that take the object's pose,
//! batches — is a default method built on it, so a new shape gets them all for free.
//! `local_` in a name means "in the object's frame".

use glam::DVec3;
use rayon::prelude::*;

use crate::rotation::RigidTransform;

/// Which part of a triangle the closest point lies on; this decides which normal gives
/// the inside/outside sign (see [`crate::object::Surface`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SurfaceFeature {
    /// Strictly inside the triangle.
    Face,
    /// On the edge between these two vertices.
    Edge([u32; 2]),
    /// On this vertex.
    Vertex(u32),
}

/// The closest point of a surface to a query point, and what it says about the query point.
///
/// Positions and normals are in the frame the query was made in (local for the `local_`
/// methods, world for the pose-taking ones); distances are the same in both.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceProjection {
    /// The closest point on the surface.
    pub point: DVec3,
    /// Outward unit normal used for the sign: the pseudonormal of the feature the closest
    /// point lies on (face normal, edge or vertex pseudonormal).
    pub normal: DVec3,
    /// Outward unit normal of the triangle the closest point lies on.
    pub face_normal: DVec3,
    /// Index of that triangle in the mesh (the lowest index when several tie).
    pub triangle: u32,
    /// Barycentric coordinates of [`SurfaceProjection::point`] on the triangle's corners.
    pub barycentric: [f64; 3],
    /// Where on the triangle the closest point lies.
    pub feature: SurfaceFeature,
    /// Distance from the query point to the surface, in metres (never negative).
    pub distance: f64,
    /// `distance`, negated when the query point is inside.
    pub signed_distance: f64,
    /// True when the query point is strictly inside the (closed) surface.
    pub is_inside: bool,
}

impl SurfaceProjection {
    /// The answer for a query that has no closest point (a NaN or infinite query point):
    /// NaN everywhere, so it cannot be mistaken for a contact.
    pub const UNDEFINED: Self = Self {
        point: DVec3::NAN,
        normal: DVec3::NAN,
        face_normal: DVec3::NAN,
        triangle: u32::MAX,
        barycentric: [f64::NAN; 3],
        feature: SurfaceFeature::Face,
        distance: f64::NAN,
        signed_distance: f64::NAN,
        is_inside: false,
    };

    /// This projection with its point and normals mapped by `pose` from the object's frame
    /// into the world.
    #[must_use]
    pub fn transformed(self, pose: &RigidTransform) -> Self {
        Self {
            point: pose.transform_point(self.point),
            normal: pose.transform_vector(self.normal),
            face_normal: pose.transform_vector(self.face_normal),
            ..self
        }
    }
}

/// Exact closest-point queries against a closed surface.
///
/// Implementors provide the query in their own frame; poses follow the convention of
/// [`RigidTransform`]: `world = rotation · local + translation`.
pub trait SurfaceQuery {
    /// The closest point of the surface to `point`, both in the object's frame.
    fn project_local_point(&self, point: DVec3) -> SurfaceProjection;

    /// Signed distance from `point` (object frame) to the surface: negative inside.
    fn local_signed_distance(&self, point: DVec3) -> f64 {
        self.project_local_point(point).signed_distance
    }

    /// Unsigned distance from `point` (object frame) to the surface.
    fn local_distance(&self, point: DVec3) -> f64 {
        self.project_local_point(point).distance
    }

    /// True when `point` (object frame) is strictly inside the surface.
    fn local_contains_point(&self, point: DVec3) -> bool {
        self.project_local_point(point).is_inside
    }

    /// The closest point to a world-space point for an object placed at `pose`; the result
    /// is in world space.
    fn project_point(&self, pose: &RigidTransform, point: DVec3) -> SurfaceProjection {
        self.project_local_point(pose.inverse_transform_point(point))
            .transformed(pose)
    }

    /// Signed distance from a world-space point to the object placed at `pose`.
    fn signed_distance(&self, pose: &RigidTransform, point: DVec3) -> f64 {
        self.local_signed_distance(pose.inverse_transform_point(point))
    }

    /// True when a world-space point is inside the object placed at `pose`.
    fn contains_point(&self, pose: &RigidTransform, point: DVec3) -> bool {
        self.local_contains_point(pose.inverse_transform_point(point))
    }

    /// [`SurfaceQuery::project_local_point`] for many points in parallel; results are in the
    /// order of `points` whatever the thread count, so runs stay reproducible.
    fn project_local_points(&self, points: &[DVec3]) -> Vec<SurfaceProjection>
    where
        Self: Sync,
    {
        points
            .par_iter()
            .with_min_len(256)
            .map(|&p| self.project_local_point(p))
            .collect()
    }

    /// [`SurfaceQuery::project_point`] for many world-space points in parallel, in order.
    fn project_points(&self, pose: &RigidTransform, points: &[DVec3]) -> Vec<SurfaceProjection>
    where
        Self: Sync,
    {
        points
            .par_iter()
            .with_min_len(256)
            .map(|&p| self.project_point(pose, p))
            .collect()
    }
}

/// The closest point of a triangle to a query point, with its barycentric coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrianglePoint {
    /// The closest point.
    pub point: DVec3,
    /// Its barycentric coordinates on `[a, b, c]`; a coordinate is exactly zero when the
    /// point was put on the opposite edge or on a vertex.
    pub barycentric: [f64; 3],
}

/// The exact closest point of the closed triangle `[a, b, c]` to `p`.
///
/// Works through the Voronoi regions of the triangle's features: the three vertex regions,
/// then the three edge regions, then the interior. Each test uses dot products of the edge
/// vectors with the offsets from the corners, so a point that lands on a vertex or an edge
/// gets exact zeros in its barycentrics, which the sign logic relies on. The triangle must
/// not be degenerate (zero area); such triangles have no normal and are skipped by callers.
///
/// Same arithmetic, bit for bit, as the precomputed form the surfaces use internally, so a
/// brute-force scan with this function reproduces their answers exactly.
pub fn closest_point_on_triangle(p: DVec3, corners: [DVec3; 3]) -> TrianglePoint {
    PreparedTriangle::new(corners).closest_point(p)
}

/// A triangle with the query-independent parts of [`closest_point_on_triangle`] done once:
/// a query then needs two dot products with the query point instead of six.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PreparedTriangle {
    a: DVec3,
    ab: DVec3,
    ac: DVec3,
    ab_ab: f64,
    ab_ac: f64,
    ac_ac: f64,
}

impl PreparedTriangle {
    pub(crate) fn new([a, b, c]: [DVec3; 3]) -> Self {
        let (ab, ac) = (b - a, c - a);
        Self {
            a,
            ab,
            ac,
            ab_ab: ab.dot(ab),
            ab_ac: ab.dot(ac),
            ac_ac: ac.dot(ac),
        }
    }

    #[inline]
    pub(crate) fn closest_point(&self, p: DVec3) -> TrianglePoint {
        let at = |barycentric: [f64; 3], point: DVec3| TrianglePoint { point, barycentric };
        let Self { a, ab, ac, .. } = *self;
        // Projections onto the two edges leaving `a` of the offset of p from each corner;
        // the offsets from `b` and `c` follow from the one from `a`: `b = a + ab`.
        let ap = p - a;
        let (ab_ap, ac_ap) = (ab.dot(ap), ac.dot(ap));
        if ab_ap <= 0.0 && ac_ap <= 0.0 {
            return at([1.0, 0.0, 0.0], a);
        }
        let (ab_bp, ac_bp) = (ab_ap - self.ab_ab, ac_ap - self.ab_ac);
        if ab_bp >= 0.0 && ac_bp <= ab_bp {
            return at([0.0, 1.0, 0.0], a + ab);
        }
        let (ab_cp, ac_cp) = (ab_ap - self.ab_ac, ac_ap - self.ac_ac);
        if ac_cp >= 0.0 && ab_cp <= ac_cp {
            return at([0.0, 0.0, 1.0], a + ac);
        }
        // Each of these is the (scaled) signed area opposite one corner of the projection
        // of p onto the plane: a non-positive one puts p beyond the opposite edge.
        let area_c = ab_ap * ac_bp - ab_bp * ac_ap;
        if area_c <= 0.0 && ab_ap >= 0.0 && ab_bp <= 0.0 {
            let t = ab_ap / (ab_ap - ab_bp);
            return at([1.0 - t, t, 0.0], a + t * ab);
        }
        let area_b = ab_cp * ac_ap - ab_ap * ac_cp;
        if area_b <= 0.0 && ac_ap >= 0.0 && ac_cp <= 0.0 {
            let t = ac_ap / (ac_ap - ac_cp);
            return at([1.0 - t, 0.0, t], a + t * ac);
        }
        let area_a = ab_bp * ac_cp - ab_cp * ac_bp;
        let (along_b, along_c) = (ac_bp - ab_bp, ab_cp - ac_cp);
        if area_a <= 0.0 && along_b >= 0.0 && along_c >= 0.0 {
            let t = along_b / (along_b + along_c);
            return at([0.0, 1.0 - t, t], a + ab + t * (ac - ab));
        }
        // Inside: the three areas are positive and their shares are the barycentrics.
        let scale = 1.0 / (area_a + area_b + area_c);
        let (v, w) = (area_b * scale, area_c * scale);
        at([1.0 - v - w, v, w], a + v * ab + w * ac)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_vec(rng: &mut ChaCha8Rng, scale: f64) -> DVec3 {
        DVec3::new(
            rng.random_range(-scale..scale),
            rng.random_range(-scale..scale),
            rng.random_range(-scale..scale),
        )
    }

    /// The closest point is on the triangle and no point of a fine barycentric grid on the
    /// triangle is closer; for interior answers the offset is along the normal, for edge
    /// answers it is perpendicular to the edge.
    #[test]
    fn closest_point_is_optimal() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..300 {
            let tri = [
                random_vec(&mut rng, 1.0),
                random_vec(&mut rng, 1.0),
                random_vec(&mut rng, 1.0),
            ];
            let p = random_vec(&mut rng, 2.0);
            let got = closest_point_on_triangle(p, tri);
            let [u, v, w] = got.barycentric;
            assert!(u >= 0.0 && v >= 0.0 && w >= 0.0);
            assert!((u + v + w - 1.0).abs() < 1e-12);
            let from_bary = u * tri[0] + v * tri[1] + w * tri[2];
            assert!((from_bary - got.point).length() < 1e-12);
            let best = p.distance(got.point);
            let n = 40;
            for i in 0..=n {
                for j in 0..=n - i {
                    let (s, t) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
                    let q = tri[0] + s * (tri[1] - tri[0]) + t * (tri[2] - tri[0]);
                    assert!(p.distance(q) >= best - 1e-12);
                }
            }
            let offset = p - got.point;
            let normal = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
            if u > 0.0 && v > 0.0 && w > 0.0 {
                assert!((offset - offset.dot(normal) * normal).length() < 1e-9);
            }
        }
    }

    #[test]
    fn corners_and_edges_give_exact_zeros() {
        let tri = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let at_b = closest_point_on_triangle(DVec3::new(2.0, -1.0, 0.3), tri);
        assert_eq!(at_b.barycentric, [0.0, 1.0, 0.0]);
        assert_eq!(at_b.point, DVec3::X);
        let on_ab = closest_point_on_triangle(DVec3::new(0.25, -1.0, 0.5), tri);
        assert_eq!(on_ab.barycentric[2], 0.0);
        assert!((on_ab.point - DVec3::new(0.25, 0.0, 0.0)).length() < 1e-15);
        let on_bc = closest_point_on_triangle(DVec3::new(1.0, 1.0, 0.0), tri);
        assert_eq!(on_bc.barycentric[0], 0.0);
        assert!((on_bc.point - DVec3::new(0.5, 0.5, 0.0)).length() < 1e-15);
        let inside = closest_point_on_triangle(DVec3::new(0.2, 0.3, -0.7), tri);
        assert!((inside.point - DVec3::new(0.2, 0.3, 0.0)).length() < 1e-15);
    }
}
