//! A bounding volume hierarchy over boxes, with exact nearest-primitive and radius queries.
//!
//! The tree knows nothing about meshes, hands or objects: it is built from one `f64` box per
//! primitive and answers with primitive ids, asking the caller for the exact (squared)
//! distance to a primitive whenever it needs one. The tree is built by obvhs
//! ([`Bvh2`](obvhs::bvh2::Bvh2): PLOC with reinsertion and leaf collapsing) and collapsed
//! into a 4-wide tree of `f32` boxes; the traversals are our own, because obvhs has ray, box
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

use std::time::Duration;

use glam::{DVec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb as Aabb32;
use obvhs::bvh2::builder::build_bvh2;
use obvhs::bvh2::node::Bvh2Node;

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
/// are computed; on the benchmark's 5k-triangle sphere (4-wide tree), leaves of 2, 4 and 8
/// measured within the machine's noise of each other.
const MAX_LEAF_SIZE: u32 = 4;

/// Children per node of the traversed tree.
const WIDTH: usize = 4;

/// Flag on [`WideNode::child`] marking a leaf; the remaining bits are its first slot.
const LEAF: u32 = 1 << 31;

/// A node of the 4-wide tree: the boxes of up to four children side by side, one array per
/// coordinate, so that one visit computes all four box distances in straight-line code the
/// compiler vectorises, instead of one binary step per level; the tree is half as deep.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct WideNode {
    /// Smallest corners, `[axis][lane]`; unused lanes hold the empty box.
    min: [[f32; WIDTH]; 3],
    /// Largest corners, `[axis][lane]`.
    max: [[f32; WIDTH]; 3],
    /// Per lane: an inner child's node index, or [`LEAF`] plus a leaf's first slot.
    child: [u32; WIDTH],
    /// Per lane: the number of primitives of a leaf (zero for inner and unused lanes).
    count: [u32; WIDTH],
}

impl WideNode {
    const UNUSED: Self = Self {
        min: [[f32::INFINITY; WIDTH]; 3],
        max: [[f32::NEG_INFINITY; WIDTH]; 3],
        child: [LEAF; WIDTH],
        count: [0; WIDTH],
    };

    /// Per lane, the squared distance from `point` to the box, computed in `f64` on the exact
    /// widened corners (see the module docs for why this never prunes the true answer);
    /// infinite for unused lanes.
    #[inline]
    fn bounds_squared(&self, point: DVec3) -> [f64; WIDTH] {
        let mut bound = [0.0f64; WIDTH];
        for ((min, max), p) in self.min.iter().zip(&self.max).zip(point.to_array()) {
            for lane in 0..WIDTH {
                let (lo, hi) = (f64::from(min[lane]), f64::from(max[lane]));
                let d = (lo - p).max(p - hi).max(0.0);
                bound[lane] += d * d;
            }
        }
        bound
    }

    /// Per lane, the squared distance from `point` to the box's centre: the tie-break of
    /// [`visiting_order`].
    #[inline]
    fn centres_squared(&self, point: DVec3) -> [f64; WIDTH] {
        let mut centre = [0.0f64; WIDTH];
        for ((min, max), p) in self.min.iter().zip(&self.max).zip(point.to_array()) {
            for lane in 0..WIDTH {
                let c = 0.5 * (f64::from(min[lane]) + f64::from(max[lane])) - p;
                centre[lane] += c * c;
            }
        }
        centre
    }

    fn lane_box(&self, lane: usize) -> Aabb {
        Aabb {
            min: DVec3::from_array(std::array::from_fn(|a| f64::from(self.min[a][lane]))),
            max: DVec3::from_array(std::array::from_fn(|a| f64::from(self.max[a][lane]))),
        }
    }

    /// False for the lanes a node with fewer than four children leaves empty.
    fn is_used(&self, lane: usize) -> bool {
        self.child[lane] & LEAF == 0 || self.count[lane] > 0
    }

    fn lane(&self, lane: usize) -> Child {
        let child = self.child[lane];
        if child & LEAF != 0 {
            Child::Leaf {
                first: child & !LEAF,
                count: self.count[lane],
            }
        } else {
            Child::Inner(child)
        }
    }
}

/// What a lane of a [`WideNode`] points at.
#[derive(Debug, Clone, Copy)]
enum Child {
    Inner(u32),
    Leaf { first: u32, count: u32 },
}

/// A bounding volume hierarchy over primitive boxes.
///
/// Built by obvhs (PLOC with reinsertion and leaf collapsing), then collapsed into a 4-wide
/// tree for the traversals: each node holds its children's boxes side by side, so a visit
/// tests four boxes at once. Queries are read-only, so one tree serves any number of
/// threads.
#[derive(Clone)]
pub struct Bvh {
    /// The wide nodes, root first.
    nodes: Vec<WideNode>,
    /// Caller's primitive id for each leaf slot.
    slot_ids: Vec<u32>,
    primitive_count: usize,
}

impl std::fmt::Debug for Bvh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bvh")
            .field("primitives", &self.primitive_count)
            .field("indexed", &self.slot_ids.len())
            .field("nodes", &self.nodes.len())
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
        let nodes = if narrow.is_empty() {
            Vec::new()
        } else {
            collapse(&tree.nodes)
        };
        Self {
            nodes,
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

    /// Number of (4-wide) tree nodes, for diagnostics and benchmarks.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The ids of the indexed primitives in the order the leaves hold them.
    ///
    /// Queries read primitives leaf by leaf, so a caller that stores its primitive data in
    /// this order (and maps ids to positions in it) reads memory sequentially instead of
    /// jumping around: on a 5k-triangle mesh that is the larger part of the query time.
    pub fn leaf_order(&self) -> &[u32] {
        &self.slot_ids
    }

    /// Caller's ids of the primitives of a leaf.
    fn leaf_ids(&self, first: u32, count: u32) -> &[u32] {
        let start = first as usize;
        &self.slot_ids[start..start + count as usize]
    }

    /// The primitive nearest to `point`, by a depth-first traversal nearest child first.
    ///
    /// `distance_squared(id)` must return the exact squared distance from `point` to
    /// primitive `id`, which must lie inside its box; return `f64::INFINITY` (or NaN) to skip
    /// a primitive. Children are visited nearest box first and pruned as soon as they cannot
    /// beat the best so far, so a query near a surface evaluates about ten primitives. Ties
    /// go to the smaller id. `None` when every primitive was skipped.
    pub fn nearest(
        &self,
        point: DVec3,
        distance_squared: impl FnMut(u32) -> f64,
    ) -> Option<Nearest> {
        self.nearest_within(point, f64::INFINITY, distance_squared)
    }

    /// [`Bvh::nearest`] among the primitives within `radius` of `point` only: everything
    /// farther is pruned from the start, so asking "is anything within 5 mm?" costs a fraction
    /// of a full query when the answer is no. `None` when nothing is that near, and for a
    /// negative or NaN radius (whose square would otherwise read as a positive one).
    pub fn nearest_within(
        &self,
        point: DVec3,
        radius: f64,
        mut distance_squared: impl FnMut(u32) -> f64,
    ) -> Option<Nearest> {
        if self.is_empty() || radius.is_nan() || radius < 0.0 {
            return None;
        }
        let mut best = Nearest {
            primitive: u32::MAX,
            distance_squared: radius * radius,
        };
        // Depth-first in order of distance: at an inner node, the children that can still
        // win go on the stack farthest first, so the nearest is taken next; an entry popped
        // after a closer primitive was found is pruned by the bound it was pushed with. The
        // first leaf reached gives a tight bound early, and near a surface this visits about
        // as few nodes as a best-first search, without its priority queue.
        let mut stack = PendingStack::default();
        stack.push(Pending {
            distance_squared: 0.0,
            child: Child::Inner(0),
        });
        while let Some(pending) = stack.pop() {
            if pending.distance_squared > best.distance_squared {
                continue;
            }
            match pending.child {
                Child::Leaf { first, count } => {
                    for &id in self.leaf_ids(first, count) {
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
                }
                Child::Inner(index) => {
                    let node = &self.nodes[index as usize];
                    let bounds = node.bounds_squared(point);
                    // The centres only order boxes of equal bound, which are rare away from
                    // the root (where the point is inside several); elsewhere they are not
                    // needed, and not computed.
                    let centres = if has_finite_tie(&bounds) {
                        node.centres_squared(point)
                    } else {
                        [0.0; WIDTH]
                    };
                    for lane in visiting_order(&bounds, &centres).into_iter().rev() {
                        if bounds[lane] <= best.distance_squared && node.is_used(lane) {
                            stack.push(Pending {
                                distance_squared: bounds[lane],
                                child: node.lane(lane),
                            });
                        }
                    }
                }
            }
        }
        (best.primitive != u32::MAX).then_some(best)
    }

    /// All primitives within `radius` of `point`, as `(id, squared distance)` sorted by id.
    ///
    /// `distance_squared` is as for [`Bvh::nearest`]; a primitive is reported when its
    /// squared distance is at most `radius²`; none for a negative or NaN radius.
    pub fn within_radius(
        &self,
        point: DVec3,
        radius: f64,
        mut distance_squared: impl FnMut(u32) -> f64,
    ) -> Vec<(u32, f64)> {
        let limit = radius * radius;
        let mut found = Vec::new();
        if self.is_empty() || radius.is_nan() || radius < 0.0 {
            return found;
        }
        self.visit(
            |node| node.bounds_squared(point).map(|d| d <= limit),
            |id| {
                let d = distance_squared(id);
                if d <= limit {
                    found.push((id, d));
                }
            },
        );
        found.sort_unstable_by_key(|&(id, _)| id);
        found
    }

    /// Calls `visit(id)` for every primitive whose (padded) box overlaps `query`.
    ///
    /// Conservative: it may report primitives whose exact boxes only come within the padding
    /// margin of `query`, never misses one that overlaps. Order is unspecified.
    pub fn for_each_overlapping(&self, query: &Aabb, visit: impl FnMut(u32)) {
        if self.is_empty() || !query.is_valid() {
            return;
        }
        self.visit(
            |node| std::array::from_fn(|lane| node.lane_box(lane).intersects(query)),
            visit,
        );
    }

    /// Depth-first walk of every child `enter` accepts, calling `primitive(id)` for each
    /// primitive of the accepted leaves.
    fn visit(
        &self,
        mut enter: impl FnMut(&WideNode) -> [bool; WIDTH],
        mut primitive: impl FnMut(u32),
    ) {
        let mut stack = vec![0u32];
        while let Some(index) = stack.pop() {
            let node = &self.nodes[index as usize];
            for (lane, accepted) in enter(node).into_iter().enumerate() {
                if !accepted {
                    continue;
                }
                match node.lane(lane) {
                    Child::Inner(child) => stack.push(child),
                    Child::Leaf { first, count } => {
                        self.leaf_ids(first, count)
                            .iter()
                            .for_each(|&id| primitive(id));
                    }
                }
            }
        }
    }
}

/// The lanes of a node from the nearest box to the farthest. Boxes the point is inside of
/// (common near the root, where they all give zero) are ordered by their centres' distance,
/// the better guess for where the nearest primitive is. A sorting network on the keys.
#[inline]
fn visiting_order(bounds: &[f64; WIDTH], centres: &[f64; WIDTH]) -> [usize; WIDTH] {
    let key = |lane: usize| (bounds[lane], centres[lane]);
    let mut order = [0, 1, 2, 3];
    for (a, b) in [(0, 1), (2, 3), (0, 2), (1, 3), (1, 2)] {
        if key(order[b]) < key(order[a]) {
            order.swap(a, b);
        }
    }
    order
}

/// Whether two lanes have the same finite bound (unused lanes, all infinite, never count).
#[inline]
fn has_finite_tie(bounds: &[f64; WIDTH]) -> bool {
    (0..WIDTH).any(|a| bounds[a].is_finite() && (a + 1..WIDTH).any(|b| bounds[a] == bounds[b]))
}

/// Collapses obvhs's binary tree (root 0, the children of an inner node at `first_index`
/// and `first_index + 1`) into 4-wide nodes: each wide node takes a binary node's children
/// and keeps opening its largest inner child (by surface area) until it has four lanes or
/// only leaves. Wide nodes are numbered depth-first, so a descent reads nearby memory.
fn collapse(binary: &[Bvh2Node]) -> Vec<WideNode> {
    let mut nodes = vec![WideNode::UNUSED];
    let mut pending = vec![(0usize, 0usize)];
    while let Some((source, target)) = pending.pop() {
        let root = &binary[source];
        let mut lanes: Vec<usize> = if root.is_leaf() {
            vec![source]
        } else {
            let first = root.first_index as usize;
            vec![first, first + 1]
        };
        while lanes.len() < WIDTH {
            let widest = (0..lanes.len())
                .filter(|&lane| !binary[lanes[lane]].is_leaf())
                .max_by(|&a, &b| {
                    let area = |lane: usize| binary[lanes[lane]].aabb().half_area();
                    area(a).total_cmp(&area(b))
                });
            let Some(lane) = widest else { break };
            let first = binary[lanes[lane]].first_index as usize;
            lanes[lane] = first;
            lanes.push(first + 1);
        }
        let mut node = WideNode::UNUSED;
        for (lane, &n) in lanes.iter().enumerate() {
            let b = binary[n].aabb();
            for axis in 0..3 {
                node.min[axis][lane] = b.min[axis];
                node.max[axis][lane] = b.max[axis];
            }
            if binary[n].is_leaf() {
                node.child[lane] = LEAF | binary[n].first_index;
                node.count[lane] = binary[n].prim_count;
            } else {
                node.child[lane] = nodes.len() as u32;
                pending.push((n, nodes.len()));
                nodes.push(WideNode::UNUSED);
            }
        }
        nodes[target] = node;
    }
    nodes
}

/// A child waiting on the traversal stack, with the lower bound it was pushed with.
#[derive(Debug, Clone, Copy)]
struct Pending {
    distance_squared: f64,
    child: Child,
}

/// Inline capacity of [`PendingStack`]: a depth-first walk keeps at most three siblings per
/// level, so only trees deeper than about twenty levels spill.
const INLINE_PENDING: usize = 64;

/// The traversal stack: an inline array (no allocation per query), spilling to a vector
/// for very deep trees.
struct PendingStack {
    inline: [Pending; INLINE_PENDING],
    len: usize,
    spill: Vec<Pending>,
}

impl Default for PendingStack {
    fn default() -> Self {
        Self {
            inline: [Pending {
                distance_squared: 0.0,
                child: Child::Inner(0),
            }; INLINE_PENDING],
            len: 0,
            spill: Vec::new(),
        }
    }
}

impl PendingStack {
    #[inline]
    fn push(&mut self, pending: Pending) {
        if self.len < INLINE_PENDING {
            self.inline[self.len] = pending;
            self.len += 1;
        } else {
            self.spill.push(pending);
        }
    }

    #[inline]
    fn pop(&mut self) -> Option<Pending> {
        if let Some(pending) = self.spill.pop() {
            return Some(pending);
        }
        self.len = self.len.checked_sub(1)?;
        Some(self.inline[self.len])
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
                // Around the points, and far away and tiny: 1e6 to 1e30 times their spread.
                for q in [q * 2.0, q * 1e6, q * 1e30, q * 1e-12] {
                    let got = bvh
                        .nearest(q, |i| points[i as usize].distance_squared(q))
                        .unwrap();
                    let (id, d) = brute_nearest(&points, q);
                    assert_eq!(got.distance_squared, d);
                    assert_eq!(got.primitive, id);
                }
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
            // A negative radius holds nothing; its square would have found the same points.
            let distance = |i: u32| points[i as usize].distance_squared(q);
            assert!(bvh.within_radius(q, -r, distance).is_empty());
            assert!(bvh.nearest_within(q, -r, distance).is_none());
            assert_eq!(
                bvh.nearest_within(q, r, distance).is_some(),
                !want.is_empty()
            );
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
    fn the_traversal_stack_spills_and_stays_last_in_first_out() {
        let mut stack = PendingStack::default();
        let count = 3 * INLINE_PENDING as u32;
        for i in 0..count {
            stack.push(Pending {
                distance_squared: f64::from(i),
                child: Child::Inner(i),
            });
        }
        for i in (0..count).rev() {
            let popped = stack.pop().unwrap();
            assert!(matches!(popped.child, Child::Inner(n) if n == i));
            assert_eq!(popped.distance_squared, f64::from(i));
        }
        assert!(stack.pop().is_none());
    }

    #[test]
    fn narrowed_boxes_contain_the_original() {
        let b = Aabb::from_points([DVec3::new(0.1, -0.3, 1e-9), DVec3::new(0.7, 0.2, 3.0)]);
        let n = b.to_padded_f32();
        assert!(n.min.as_dvec3().cmplt(b.min).all());
        assert!(n.max.as_dvec3().cmpgt(b.max).all());
    }
}
