//! A bounding volume hierarchy over boxes, with exact nearest-primitive and radius queries.
//!
//! The tree knows nothing about meshes, hands or objects: it is built from one `f64` box per
//! primitive and answers with primitive ids, asking the caller for the exact (squared)
//! distance to a primitive whenever it needs one. The tree is built by obvhs
//! ([`Bvh2`](obvhs::bvh2::Bvh2): PLOC with reinsertion and leaf collapsing) and copied into
//! a compact layout of `f32` boxes; the traversals are our own, because obvhs has ray, box
//! and point traversals but no nearest-point search.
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

/// Maximum primitives per leaf. Small leaves keep the boxes tight, so fewer exact distances
/// are computed; the benchmark (5k-triangle sphere) is fastest at about this size.
const MAX_LEAF_SIZE: u32 = 4;

/// A tree node, 32 bytes so that two siblings share one cache line.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C)]
struct Node {
    min: [f32; 3],
    /// Inner node: index of the left child (the right one follows it). Leaf: first slot.
    first: u32,
    max: [f32; 3],
    /// Zero for inner nodes, else the number of primitives in the leaf.
    count: u32,
}

impl Node {
    /// Squared distance from `point` to the box, computed in `f64` on the exact widened
    /// corners (see the module docs for why this never prunes the true answer).
    fn distance_squared_to(&self, point: DVec3) -> f64 {
        let min = DVec3::from_array(self.min.map(f64::from));
        let max = DVec3::from_array(self.max.map(f64::from));
        (min - point)
            .max(point - max)
            .max(DVec3::ZERO)
            .length_squared()
    }

    fn center_distance_squared(&self, point: DVec3) -> f64 {
        self.aabb().center().distance_squared(point)
    }

    fn aabb(&self) -> Aabb {
        Aabb {
            min: DVec3::from_array(self.min.map(f64::from)),
            max: DVec3::from_array(self.max.map(f64::from)),
        }
    }
}

/// Two nodes on one 64-byte line: the tree stores siblings side by side.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
struct NodePair([Node; 2]);

/// A bounding volume hierarchy over primitive boxes.
///
/// Built by obvhs (PLOC with reinsertion and leaf collapsing), then copied into a compact
/// layout for the traversals: 32-byte nodes, siblings on one cache line. Queries are
/// read-only, so one tree serves any number of threads.
#[derive(Clone)]
pub struct Bvh {
    /// Node `i` lives at position `i + 1` of the flattened pairs: obvhs numbers the root 0
    /// and sibling pairs `(2k + 1, 2k + 2)`, so the shift puts every pair on one line.
    pairs: Vec<NodePair>,
    /// Caller's primitive id for each leaf slot.
    slot_ids: Vec<u32>,
    primitive_count: usize,
    node_count: usize,
}

impl std::fmt::Debug for Bvh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bvh")
            .field("primitives", &self.primitive_count)
            .field("indexed", &self.slot_ids.len())
            .field("nodes", &self.node_count)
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
        let params = BvhBuildParams {
            max_prims_per_leaf: MAX_LEAF_SIZE,
            ..BvhBuildParams::medium_build()
        };
        let mut build_time = Duration::ZERO;
        let tree = build_bvh2(&narrow, params, &mut build_time);
        let slot_ids = tree
            .primitive_indices
            .iter()
            .map(|&k| ids[k as usize])
            .collect();
        let mut pairs = vec![NodePair::default(); tree.nodes.len().div_ceil(2) + 1];
        for (i, n) in tree.nodes.iter().enumerate() {
            let b = n.aabb();
            let node = Node {
                min: b.min.to_array(),
                first: n.first_index,
                max: b.max.to_array(),
                count: n.prim_count,
            };
            let at = i + 1;
            pairs[at / 2].0[at % 2] = node;
        }
        Self {
            pairs,
            slot_ids,
            primitive_count: boxes.len(),
            node_count: tree.nodes.len(),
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
        self.node_count
    }

    /// The ids of the indexed primitives in the order the leaves hold them.
    ///
    /// Queries read primitives leaf by leaf, so a caller that stores its primitive data in
    /// this order (and maps ids to positions in it) reads memory sequentially instead of
    /// jumping around: on a 5k-triangle mesh that is the larger part of the query time.
    pub fn leaf_order(&self) -> &[u32] {
        &self.slot_ids
    }

    fn node(&self, index: u32) -> &Node {
        let at = index as usize + 1;
        &self.pairs[at / 2].0[at % 2]
    }

    /// Caller's ids of the primitives in leaf `node`.
    fn leaf_ids(&self, node: &Node) -> &[u32] {
        let start = node.first as usize;
        &self.slot_ids[start..start + node.count as usize]
    }

    /// The primitive nearest to `point`, by a best-first traversal.
    ///
    /// `distance_squared(id)` must return the exact squared distance from `point` to
    /// primitive `id`, which must lie inside its box; return `f64::INFINITY` (or NaN) to skip
    /// a primitive. Nodes are visited in order of their box distance and pruned as soon as
    /// they cannot beat the best so far, so a query near a surface evaluates about ten
    /// primitives. Ties go to the smaller id. `None` when every primitive was skipped.
    pub fn nearest(
        &self,
        point: DVec3,
        distance_squared: impl FnMut(u32) -> f64,
    ) -> Option<Nearest> {
        self.nearest_within(point, f64::INFINITY, distance_squared)
    }

    /// [`Bvh::nearest`] among the primitives within `radius` of `point` only: everything
    /// farther is pruned from the start, so asking "is anything within 5 mm?" costs a fraction
    /// of a full query when the answer is no. `None` when nothing is that near.
    pub fn nearest_within(
        &self,
        point: DVec3,
        radius: f64,
        mut distance_squared: impl FnMut(u32) -> f64,
    ) -> Option<Nearest> {
        if self.is_empty() || radius.is_nan() {
            return None;
        }
        let mut best = Nearest {
            primitive: u32::MAX,
            distance_squared: radius * radius,
        };
        // Best-first with greedy descent: from the node in hand, step straight into the
        // nearer child and queue the farther one; at a leaf (or a pruned child), take the
        // nearest queued node next. Half the queue traffic of pushing both children, and the
        // first leaf reached gives a tight bound early.
        let mut queue = PendingQueue::default();
        let mut node = 0u32;
        loop {
            let n = self.node(node);
            let mut next = None;
            if n.count != 0 {
                for &id in self.leaf_ids(n) {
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
                let (left, right) = (n.first, n.first + 1);
                let d_left = self.node(left).distance_squared_to(point);
                let d_right = self.node(right).distance_squared_to(point);
                // Inside both boxes (common near the root), the one whose centre is nearer
                // is the better guess for where the nearest primitive is.
                let left_first = if d_left == d_right {
                    self.node(left).center_distance_squared(point)
                        <= self.node(right).center_distance_squared(point)
                } else {
                    d_left < d_right
                };
                let ((near, d_near), (far, d_far)) = if left_first {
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
                None => match queue.pop_nearest() {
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
            let n = self.node(node);
            if n.distance_squared_to(point) > limit {
                continue;
            }
            if n.count != 0 {
                for &id in self.leaf_ids(n) {
                    let d = distance_squared(id);
                    if d <= limit {
                        found.push((id, d));
                    }
                }
            } else {
                stack.extend([n.first, n.first + 1]);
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
            let n = self.node(node);
            if !n.aabb().intersects(query) {
                continue;
            }
            if n.count != 0 {
                self.leaf_ids(n).iter().for_each(|&id| visit(id));
            } else {
                stack.extend([n.first, n.first + 1]);
            }
        }
    }
}

/// A node waiting in the best-first queue, with the lower bound it was queued with.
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
        // Reversed: `BinaryHeap` is a max-heap and the nearest entry should be on top.
        other
            .distance_squared
            .total_cmp(&self.distance_squared)
            .then_with(|| other.node.cmp(&self.node))
    }
}

/// Inline capacity of [`PendingQueue`]: pruning keeps the queue of a query near a surface
/// to about a dozen nodes, so only far queries spill.
const INLINE_PENDING: usize = 32;

/// The best-first priority queue. A small unsorted array popped by a linear scan holds the
/// first entries: at the dozen entries a query near the surface queues, scanning one array
/// of bounds is faster than a binary heap's sifting (measured: 20 % of the query time), and
/// nothing is allocated. Entries beyond it go to a binary heap, which wins for the long
/// queues of far queries.
struct PendingQueue {
    bounds: [f64; INLINE_PENDING],
    nodes: [u32; INLINE_PENDING],
    len: usize,
    spill: BinaryHeap<Pending>,
}

impl Default for PendingQueue {
    fn default() -> Self {
        Self {
            bounds: [0.0; INLINE_PENDING],
            nodes: [0; INLINE_PENDING],
            len: 0,
            spill: BinaryHeap::new(),
        }
    }
}

impl PendingQueue {
    fn push(&mut self, pending: Pending) {
        if self.len < INLINE_PENDING {
            self.bounds[self.len] = pending.distance_squared;
            self.nodes[self.len] = pending.node;
            self.len += 1;
        } else {
            self.spill.push(pending);
        }
    }

    /// Removes and returns an entry with the smallest bound.
    fn pop_nearest(&mut self) -> Option<Pending> {
        let mut nearest: Option<(usize, f64)> = None;
        for (i, &d) in self.bounds[..self.len].iter().enumerate() {
            if nearest.is_none_or(|(_, b)| d < b) {
                nearest = Some((i, d));
            }
        }
        match (nearest, self.spill.peek()) {
            (Some((_, d)), Some(top)) if top.distance_squared < d => self.spill.pop(),
            (Some((i, d)), _) => {
                let found = Pending {
                    distance_squared: d,
                    node: self.nodes[i],
                };
                self.len -= 1;
                self.bounds[i] = self.bounds[self.len];
                self.nodes[i] = self.nodes[self.len];
                Some(found)
            }
            (None, _) => self.spill.pop(),
        }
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
