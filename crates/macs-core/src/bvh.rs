//! A bounding volume hierarchy over boxes, with exact nearest-primitive and radius queries.
//!
//! The tree knows nothing about meshes, hands or objects: it is built from one `f64` box per
//! primitive and answers with primitive ids, asking the caller for the exact (squared)
//! distance to a primitive whenever it needs one. The tree itself is an obvhs [`Bvh2`]
//! (PLOC build with reinsertion), which stores `f32` boxes; the traversals here are our own
//! because obvhs has ray, box and point traversals but no nearest-point search.
//!
//! # Exactness
//!
//! Every box is padded by a small relative margin (`1e-7` of its largest coordinate) and
//! rounded outward when it is narrowed to `f32`. The margin is far larger than the rounding
//! error of any `f64` closest-point computation on a primitive inside it, so a node is only
//! ever pruned when every primitive in it is *strictly* farther than the best found so far.
//! The answer is therefore the same as a brute-force scan with the same distance function
//! (ties broken towards the smaller primitive id), not just close to it.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::time::Duration;

use glam::{DVec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb as Aabb32;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::builder::build_bvh2;

/// Relative padding applied to every primitive box; see the module docs for why.
const RELATIVE_PAD: f64 = 1e-7;

/// An axis-aligned box in `f64`, used for primitive bounds and mesh bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: DVec3,
    /// Largest corner.
    pub max: DVec3,
}

impl Aabb {
    /// The empty box: the identity of [`Aabb::union`] and [`Aabb::including`].
    pub const EMPTY: Self = Self {
        min: DVec3::splat(f64::INFINITY),
        max: DVec3::splat(f64::NEG_INFINITY),
    };

    /// The smallest box containing all `points` ([`Aabb::EMPTY`] when there are none).
    pub fn from_points(points: impl IntoIterator<Item = DVec3>) -> Self {
        points.into_iter().fold(Self::EMPTY, Self::including)
    }

    /// This box grown to contain `point`.
    #[must_use]
    pub fn including(self, point: DVec3) -> Self {
        Self {
            min: self.min.min(point),
            max: self.max.max(point),
        }
    }

    /// The smallest box containing both boxes.
    #[must_use]
    pub fn union(self, other: Self) -> Self {
        Self {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// True when the box has finite corners with `min <= max` on every axis.
    pub fn is_valid(&self) -> bool {
        self.min.is_finite() && self.max.is_finite() && self.min.cmple(self.max).all()
    }

    /// Centre of the box.
    pub fn center(&self) -> DVec3 {
        0.5 * (self.min + self.max)
    }

    /// Edge lengths of the box.
    pub fn size(&self) -> DVec3 {
        self.max - self.min
    }

    /// Squared distance from `point` to the box (zero inside it).
    pub fn distance_squared_to(&self, point: DVec3) -> f64 {
        let outside = (self.min - point).max(point - self.max).max(DVec3::ZERO);
        outside.length_squared()
    }

    /// True when the two boxes overlap or touch.
    pub fn intersects(&self, other: &Self) -> bool {
        self.min.cmple(other.max).all() && other.min.cmple(self.max).all()
    }

    /// This box narrowed to `f32`, padded and rounded outward so it still contains the
    /// original box with a margin (see the module docs).
    fn to_padded_f32(self) -> Aabb32 {
        let magnitude = self.min.abs().max(self.max.abs()).max_element();
        let pad = RELATIVE_PAD * magnitude.max(f64::MIN_POSITIVE);
        let lo = (self.min - pad).to_array().map(round_down);
        let hi = (self.max + pad).to_array().map(round_up);
        Aabb32::new(Vec3A::from_array(lo), Vec3A::from_array(hi))
    }
}

/// The largest `f32` that is not above `x`.
fn round_down(x: f64) -> f32 {
    let y = x as f32;
    if f64::from(y) > x { y.next_down() } else { y }
}

/// The smallest `f32` that is not below `x`.
fn round_up(x: f64) -> f32 {
    let y = x as f32;
    if f64::from(y) < x { y.next_up() } else { y }
}

/// The primitive closest to a query point, as found by [`Bvh::nearest`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    /// Id of the primitive (its index in the boxes the tree was built from).
    pub primitive: u32,
    /// The squared distance the caller's function returned for it.
    pub distance_squared: f64,
}

/// A bounding volume hierarchy over primitive boxes.
#[derive(Clone)]
pub struct Bvh {
    tree: Bvh2,
    /// Caller's primitive id for each leaf slot of the tree.
    slot_ids: Vec<u32>,
    primitive_count: usize,
}

impl std::fmt::Debug for Bvh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bvh")
            .field("primitives", &self.primitive_count)
            .field("indexed", &self.slot_ids.len())
            .field("nodes", &self.tree.nodes.len())
            .finish()
    }
}

impl Bvh {
    /// Builds the tree over `boxes`; primitive `i` is `boxes[i]`.
    ///
    /// Boxes that are not [valid](Aabb::is_valid) (NaN, infinite or inverted) are left out of
    /// the tree, so queries never report them, rather than poisoning the build.
    pub fn build(boxes: &[Aabb]) -> Self {
        let mut ids = Vec::with_capacity(boxes.len());
        let mut narrow = Vec::with_capacity(boxes.len());
        for (i, b) in boxes.iter().enumerate() {
            if b.is_valid() {
                ids.push(i as u32);
                narrow.push(b.to_padded_f32());
            }
        }
        // Leaves of up to 8 primitives: closest-point tests are cheap next to the memory
        // traffic of a deeper tree, and the benchmark is fastest around this size.
        let params = BvhBuildParams::medium_build();
        let mut build_time = Duration::ZERO;
        let tree = build_bvh2(&narrow, params, &mut build_time);
        let slot_ids = tree
            .primitive_indices
            .iter()
            .map(|&k| ids[k as usize])
            .collect();
        Self {
            tree,
            slot_ids,
            primitive_count: boxes.len(),
        }
    }

    /// Number of boxes the tree was built from (including any that were left out).
    pub fn len(&self) -> usize {
        self.primitive_count
    }

    /// True when the tree holds no primitive.
    pub fn is_empty(&self) -> bool {
        self.slot_ids.is_empty()
    }

    /// Number of tree nodes (for diagnostics and benchmarks).
    pub fn node_count(&self) -> usize {
        self.tree.nodes.len()
    }

    /// The box of node `node`, widened back to `f64` exactly.
    fn node_box(&self, node: usize) -> Aabb {
        let b = self.tree.nodes[node].aabb();
        Aabb {
            min: b.min.as_dvec3(),
            max: b.max.as_dvec3(),
        }
    }

    /// Caller's ids of the primitives in leaf `node`.
    fn leaf_ids(&self, node: usize) -> &[u32] {
        let n = &self.tree.nodes[node];
        let start = n.first_index as usize;
        &self.slot_ids[start..start + n.prim_count as usize]
    }

    /// The primitive nearest to `point`, by a best-first traversal.
    ///
    /// `distance_squared(id)` must return the exact squared distance from `point` to
    /// primitive `id`, which must lie inside its box; return `f64::INFINITY` (or NaN) to skip
    /// a primitive. Nodes are visited in order of their box distance and pruned as soon as
    /// they cannot beat the best so far, so typically only a few dozen primitives are
    /// evaluated. Ties go to the smaller id. `None` when every primitive was skipped.
    pub fn nearest(
        &self,
        point: DVec3,
        mut distance_squared: impl FnMut(u32) -> f64,
    ) -> Option<Nearest> {
        if self.is_empty() {
            return None;
        }
        let mut best = Nearest {
            primitive: u32::MAX,
            distance_squared: f64::INFINITY,
        };
        // Best-first with greedy descent: from the node in hand, step straight into the
        // nearer child and queue the farther one; at a leaf (or a pruned child), take the
        // nearest queued node next. Half the queue traffic of pushing both children, and the
        // first leaf reached gives a tight bound early.
        let mut queue: BinaryHeap<Pending> = BinaryHeap::new();
        let mut node = 0u32;
        loop {
            let n = &self.tree.nodes[node as usize];
            let mut next = None;
            if n.is_leaf() {
                for &id in self.leaf_ids(node as usize) {
                    let d = distance_squared(id);
                    // Infinite or NaN: the caller asked to skip this primitive.
                    if !d.is_finite() {
                        continue;
                    }
                    if d < best.distance_squared
                        || (d == best.distance_squared && id < best.primitive)
                    {
                        best = Nearest {
                            primitive: id,
                            distance_squared: d,
                        };
                    }
                }
            } else {
                let (left, right) = (n.first_index, n.first_index + 1);
                let d_left = self.node_box(left as usize).distance_squared_to(point);
                let d_right = self.node_box(right as usize).distance_squared_to(point);
                let ((near, d_near), (far, d_far)) = if d_left <= d_right {
                    ((left, d_left), (right, d_right))
                } else {
                    ((right, d_right), (left, d_left))
                };
                if d_far <= best.distance_squared {
                    queue.push(Pending {
                        distance_squared: d_far,
                        node: far,
                    });
                }
                if d_near <= best.distance_squared {
                    next = Some(near);
                }
            }
            node = match next {
                Some(near) => near,
                // The queue pops in increasing bound order: once the nearest queued node
                // cannot win, nothing left can.
                None => match queue.pop() {
                    Some(p) if p.distance_squared <= best.distance_squared => p.node,
                    _ => break,
                },
            };
        }
        (best.primitive != u32::MAX).then_some(best)
    }

    /// All primitives within `radius` of `point`, as `(id, squared distance)` sorted by id.
    ///
    /// `distance_squared` is as for [`Bvh::nearest`]; a primitive is reported when its
    /// squared distance is at most `radius²`.
    pub fn within_radius(
        &self,
        point: DVec3,
        radius: f64,
        mut distance_squared: impl FnMut(u32) -> f64,
    ) -> Vec<(u32, f64)> {
        let limit = radius * radius;
        let mut found = Vec::new();
        if self.is_empty() || limit.is_nan() {
            return found;
        }
        let mut stack = vec![0u32];
        while let Some(node) = stack.pop() {
            if self.node_box(node as usize).distance_squared_to(point) > limit {
                continue;
            }
            let n = &self.tree.nodes[node as usize];
            if n.is_leaf() {
                for &id in self.leaf_ids(node as usize) {
                    let d = distance_squared(id);
                    if d <= limit {
                        found.push((id, d));
                    }
                }
            } else {
                stack.extend([n.first_index, n.first_index + 1]);
            }
        }
        found.sort_unstable_by_key(|&(id, _)| id);
        found
    }

    /// Calls `visit(id)` for every primitive whose (padded) box overlaps `query`.
    ///
    /// Conservative: it may report primitives whose exact boxes only come within the padding
    /// margin of `query`, never misses one that overlaps. Order is unspecified.
    pub fn for_each_overlapping(&self, query: &Aabb, mut visit: impl FnMut(u32)) {
        if self.is_empty() || !query.is_valid() {
            return;
        }
        let mut stack = vec![0u32];
        while let Some(node) = stack.pop() {
            if !self.node_box(node as usize).intersects(query) {
                continue;
            }
            let n = &self.tree.nodes[node as usize];
            if n.is_leaf() {
                self.leaf_ids(node as usize)
                    .iter()
                    .for_each(|&id| visit(id));
            } else {
                stack.extend([n.first_index, n.first_index + 1]);
            }
        }
    }
}

/// A node waiting in the best-first queue, ordered so the heap pops the nearest first.
#[derive(Debug, Clone, Copy)]
struct Pending {
    distance_squared: f64,
    node: u32,
}

impl PartialEq for Pending {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Pending {}

impl PartialOrd for Pending {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Pending {
    fn cmp(&self, other: &Self) -> Ordering {
        // Reversed: `BinaryHeap` is a max-heap and we want the smallest distance on top.
        other
            .distance_squared
            .total_cmp(&self.distance_squared)
            .then_with(|| other.node.cmp(&self.node))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Random small boxes standing in for primitives; the "primitive" is the box's centre
    /// point, so distances are easy to brute-force.
    fn random_points(rng: &mut ChaCha8Rng, n: usize) -> Vec<DVec3> {
        (0..n)
            .map(|_| {
                DVec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                )
            })
            .collect()
    }

    fn point_boxes(points: &[DVec3]) -> Vec<Aabb> {
        points.iter().map(|&p| Aabb::from_points([p])).collect()
    }

    fn brute_nearest(points: &[DVec3], q: DVec3) -> (u32, f64) {
        let mut best = (u32::MAX, f64::INFINITY);
        for (i, p) in points.iter().enumerate() {
            let d = p.distance_squared(q);
            if d < best.1 {
                best = (i as u32, d);
            }
        }
        best
    }

    #[test]
    fn nearest_matches_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for n in [1, 2, 3, 17, 500] {
            let points = random_points(&mut rng, n);
            let bvh = Bvh::build(&point_boxes(&points));
            for q in random_points(&mut rng, 200) {
                let q = q * 2.0;
                let got = bvh
                    .nearest(q, |i| points[i as usize].distance_squared(q))
                    .unwrap();
                let (id, d) = brute_nearest(&points, q);
                assert_eq!(got.distance_squared, d);
                assert_eq!(got.primitive, id);
            }
        }
    }

    #[test]
    fn ties_go_to_the_smallest_id() {
        let points = vec![DVec3::X, DVec3::NEG_X, DVec3::Y, DVec3::NEG_Y, DVec3::Z];
        let bvh = Bvh::build(&point_boxes(&points));
        let got = bvh
            .nearest(DVec3::ZERO, |i| points[i as usize].length_squared())
            .unwrap();
        assert_eq!(got.primitive, 0);
    }

    #[test]
    fn radius_query_matches_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let points = random_points(&mut rng, 800);
        let bvh = Bvh::build(&point_boxes(&points));
        for q in random_points(&mut rng, 50) {
            let r = 0.3;
            let got = bvh.within_radius(q, r, |i| points[i as usize].distance_squared(q));
            let want: Vec<(u32, f64)> = points
                .iter()
                .enumerate()
                .map(|(i, p)| (i as u32, p.distance_squared(q)))
                .filter(|&(_, d)| d <= r * r)
                .collect();
            assert_eq!(got, want);
        }
    }

    #[test]
    fn invalid_and_skipped_primitives_are_never_reported() {
        let points = [DVec3::ZERO, DVec3::ONE, DVec3::splat(2.0)];
        let mut boxes = point_boxes(&points);
        boxes[1] = Aabb {
            min: DVec3::splat(f64::NAN),
            max: DVec3::ONE,
        };
        let bvh = Bvh::build(&boxes);
        assert_eq!(bvh.len(), 3);
        let q = DVec3::ONE;
        let got = bvh
            .nearest(q, |i| {
                if i == 0 {
                    f64::INFINITY
                } else {
                    points[i as usize].distance_squared(q)
                }
            })
            .unwrap();
        assert_eq!(got.primitive, 2);
        assert!(bvh.nearest(q, |_| f64::NAN).is_none());
        assert!(Bvh::build(&[]).nearest(q, |_| 0.0).is_none());
    }

    #[test]
    fn flat_and_coincident_boxes_build() {
        let points = vec![DVec3::ZERO; 10];
        let bvh = Bvh::build(&point_boxes(&points));
        let got = bvh.nearest(DVec3::X, |_| 1.0).unwrap();
        assert_eq!(got.primitive, 0);
        let flat: Vec<DVec3> = (0..20)
            .map(|i| DVec3::new(f64::from(i), 0.0, 0.0))
            .collect();
        let bvh = Bvh::build(&point_boxes(&flat));
        let q = DVec3::new(7.2, 1.0, 0.0);
        let got = bvh
            .nearest(q, |i| flat[i as usize].distance_squared(q))
            .unwrap();
        assert_eq!(got.primitive, 7);
    }

    #[test]
    fn overlap_query_finds_every_overlapping_box() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let boxes: Vec<Aabb> = random_points(&mut rng, 300)
            .into_iter()
            .map(|p| Aabb::from_points([p, p + DVec3::splat(0.05)]))
            .collect();
        let bvh = Bvh::build(&boxes);
        let query = Aabb::from_points([DVec3::splat(-0.2), DVec3::splat(0.3)]);
        let mut got = Vec::new();
        bvh.for_each_overlapping(&query, |i| got.push(i));
        got.sort_unstable();
        for (i, b) in boxes.iter().enumerate() {
            if b.intersects(&query) {
                assert!(got.binary_search(&(i as u32)).is_ok(), "missed box {i}");
            }
        }
    }

    #[test]
    fn narrowed_boxes_contain_the_original() {
        let b = Aabb::from_points([DVec3::new(0.1, -0.3, 1e-9), DVec3::new(0.7, 0.2, 3.0)]);
        let n = b.to_padded_f32();
        assert!(n.min.as_dvec3().cmplt(b.min).all());
        assert!(n.max.as_dvec3().cmpgt(b.max).all());
    }
}
