//! Linear blend skinning weights for the procedural rest mesh, from the anatomy alone.
//!
//! The weights follow the kinematic tree instead of raw distances to bones. Distances make a
//! poor crease: at a joint a vertex is equally far from both bones' axes over a long stretch,
//! so the blend is flat near the joint and then snaps. Here each vertex first decides which
//! digit it belongs to (a soft partition, smoothed over the mesh so the palm and the webs
//! blend), then, along that digit, how far past each joint it lies (a ramp across a plane
//! through the joint). Multiplying down the chain gives weights that are exactly rigid in the
//! middle of each phalanx, blend linearly over a few millimetres either side of each joint
//! like a skin crease, and sum to one by construction.

use std::collections::BTreeSet;

use glam::DVec3;

use super::anatomy::Anatomy;
use super::skeleton::{Finger, JOINT_COUNT, Joint};
use super::skin::{Influence, MAX_INFLUENCES, SkinWeights};
use crate::mesh::TriMesh;

/// How quickly a vertex's share in a digit falls off with its distance from the digit's
/// flesh, as a fraction of the hand's length (2 mm for the canonical hand): a vertex in the
/// web between two fingers shares them, one on a finger's side is its own.
const PARTITION_SOFTNESS: f64 = 0.014;
/// Smoothing passes of the digit partition over the palm's part of the mesh graph. Each pass
/// spreads it by about one edge, so the palm blends between neighbouring metacarpals over a
/// couple of centimetres. Past the knuckles no smoothing happens: it would leak one finger's
/// motion into its neighbour through the web.
const PARTITION_PASSES: usize = 3;
/// How much of its neighbours' mean a palm vertex takes in each smoothing pass.
const PARTITION_RATE: f64 = 0.5;
/// Half-width of a finger crease as a fraction of the shorter of the two bones it joins:
/// the middle 20 % of every phalanx stays rigid, and the blend spans a little more than one
/// ring of the mesh's vertices on either side of the joint, so that no edge sees the weight
/// jump by much more than half.
const CREASE_SPAN: f64 = 0.37;
/// Upper bound on a finger crease's half-width, as a fraction of the hand's length, so the
/// long metacarpal does not widen the knuckle's crease beyond a real one.
const CREASE_MAX: f64 = 0.05;
/// Half-width of the crease between the wrist and a metacarpal, as a fraction of the
/// distance from the wrist to the metacarpal's base: the heel of the palm follows the wrist
/// and blends into the metacarpals over most of that distance.
const WRIST_CREASE_SPAN: f64 = 0.6;
/// Fraction of each end of a crease's ramp that is rounded, so the weights have no kink.
const RAMP_ROUNDING: f64 = 0.1;
/// Influences below this share are dropped before renormalising.
const NEGLIGIBLE: f64 = 1e-4;
const FINAL_PASSES: usize = 1;
const FINAL_RATE: f64 = 0.3;

/// A plane across a digit at a joint: the weight passes from the bone before it to the bone
/// after it as a vertex crosses the plane.
#[derive(Debug, Clone, Copy)]
struct Crease {
    at: DVec3,
    normal: DVec3,
    half_width_m: f64,
}

impl Crease {
    /// How far past the crease `p` lies: 0 well before it, 1 well after, a rounded linear
    /// ramp in between.
    fn past(&self, p: DVec3) -> f64 {
        let x = 0.5 + 0.5 * (p - self.at).dot(self.normal) / self.half_width_m;
        smooth_ramp(x.clamp(0.0, 1.0))
    }
}

/// A C¹ ramp from 0 at `x = 0` to 1 at `x = 1`: linear in the middle, with parabolic ends.
/// It keeps the slope lower than a smoothstep's for the same support.
fn smooth_ramp(x: f64) -> f64 {
    let a = RAMP_ROUNDING;
    let slope = 1.0 / (1.0 - a);
    if x < a {
        slope * x * x / (2.0 * a)
    } else if x > 1.0 - a {
        1.0 - slope * (1.0 - x) * (1.0 - x) / (2.0 * a)
    } else {
        slope * (x - 0.5 * a)
    }
}

/// Distance from `p` to the flesh of the bone from `a` to `b` (radii `ra`, `rb`): distance to
/// the segment minus the radius interpolated at the nearest point.
fn capsule_distance(p: DVec3, a: DVec3, b: DVec3, ra: f64, rb: f64) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t) - (ra + (rb - ra) * t)
}

/// Smooth linear blend skinning weights over the hand's 20 bones for the vertices of `mesh`,
/// a rest mesh of the hand described by `anatomy` (in its frame).
///
/// At most [`MAX_INFLUENCES`] bones per vertex, weights summing to one. A vertex halfway
/// along a phalanx moves rigidly with it; around each joint the weight passes linearly to the
/// next bone over about a third of the shorter bone's length either side; the palm blends
/// between the wrist (its heel) and the metacarpals, and the thenar between the wrist and the
/// thumb's metacarpal. Deterministic: the same mesh gives the same weights.
///
/// # Example
///
/// ```
/// use macs_core::hand::anatomy::Anatomy;
/// use macs_core::hand::mesh_gen::build_rest_mesh;
/// use macs_core::hand::skin_weights::compute_skin_weights;
///
/// let anatomy = Anatomy::canonical();
/// let mesh = build_rest_mesh(&anatomy);
/// let weights = compute_skin_weights(&anatomy, &mesh);
/// assert_eq!(weights.len(), mesh.positions().len());
/// ```
pub fn compute_skin_weights(anatomy: &Anatomy, mesh: &TriMesh) -> SkinWeights {
    let positions = mesh.positions();
    let hand_length_m = anatomy
        .joint(Joint::MiddleFingerTip)
        .distance(anatomy.joint(Joint::Wrist));
    let creases = Finger::ALL.map(|finger| digit_creases(anatomy, finger, hand_length_m));
    let partition = digit_partition(anatomy, mesh, &creases, hand_length_m);

    let influences = positions
        .iter()
        .zip(&partition)
        .map(|(&p, shares)| {
            let mut weights = [0.0; JOINT_COUNT];
            for (f, finger) in Finger::ALL.iter().enumerate() {
                let chain = finger.joints();
                let bones = chain.len() - 1;
                // The share of the vertex that moves with the digit below each crease.
                let past_base = creases[f][0].past(p);
                weights[Joint::Wrist.index()] += shares[f] * (1.0 - past_base);
                let mut below = shares[f] * past_base;
                for bone in 0..bones {
                    let beyond = if bone + 1 < bones {
                        below * creases[f][bone + 1].past(p)
                    } else {
                        0.0
                    };
                    weights[chain[bone].index()] += below - beyond;
                    below = beyond;
                }
            }
            weights
        })
        .collect::<Vec<[f64; JOINT_COUNT]>>();
    let around = neighbours(mesh);
    let mut dense = influences;
    for _ in 0..FINAL_PASSES {
        dense = dense
            .iter()
            .zip(&around)
            .map(|(own, nbrs)| {
                if nbrs.is_empty() {
                    return *own;
                }
                let mut mean = [0.0; JOINT_COUNT];
                for &u in nbrs {
                    for (m, w) in mean.iter_mut().zip(&dense[u]) {
                        *m += w / nbrs.len() as f64;
                    }
                }
                std::array::from_fn(|j| (1.0 - FINAL_RATE) * own[j] + FINAL_RATE * mean[j])
            })
            .collect();
    }
    let influences = dense.iter().map(strongest).collect();
    rigid_fallback(SkinWeights::new(influences))
}

#[expect(
    clippy::expect_used,
    reason = "`strongest` returns at most four finite, non-negative bone weights summing to one"
)]
fn rigid_fallback(weights: Result<SkinWeights, super::skin::SkinError>) -> SkinWeights {
    weights.expect("skinning weights are valid by construction")
}

/// The [`MAX_INFLUENCES`] largest weights (ties to the lower joint), renormalised. A vertex
/// with no weight at all (impossible for a mesh around the hand) goes to the wrist.
fn strongest(weights: &[f64; JOINT_COUNT]) -> Vec<Influence> {
    let mut order: Vec<usize> = (0..JOINT_COUNT)
        .filter(|&j| weights[j].is_finite() && weights[j] > NEGLIGIBLE)
        .collect();
    order.sort_by(|&a, &b| weights[b].total_cmp(&weights[a]).then(a.cmp(&b)));
    order.truncate(MAX_INFLUENCES);
    let total: f64 = order.iter().map(|&j| weights[j]).sum();
    if order.is_empty() || total.is_nan() || total <= 0.0 {
        return vec![Influence {
            joint: Joint::Wrist,
            weight: 1.0,
        }];
    }
    let mut influences: Vec<Influence> = order
        .iter()
        .map(|&j| Influence {
            joint: Joint::ALL[j],
            weight: weights[j] / total,
        })
        .collect();
    // Put the rounding error on the largest share so the sum is 1 to the last bit or two.
    let rest: f64 = influences[1..].iter().map(|i| i.weight).sum();
    influences[0].weight = 1.0 - rest;
    influences
}

/// The digit with the largest share (the first of equals).
fn main_digit(shares: &[f64; 5]) -> usize {
    (0..5).fold(0, |best, f| if shares[f] > shares[best] { f } else { best })
}

/// Each vertex's neighbours in the mesh, sorted.
fn neighbours(mesh: &TriMesh) -> Vec<BTreeSet<usize>> {
    let mut around = vec![BTreeSet::new(); mesh.positions().len()];
    for tri in mesh.triangles() {
        for n in 0..3 {
            let (a, b) = (tri[n] as usize, tri[(n + 1) % 3] as usize);
            around[a].insert(b);
            around[b].insert(a);
        }
    }
    around
}

/// The creases of one digit, proximal first: wrist to metacarpal at the digit's first joint,
/// then one at every joint between two of its bones.
fn digit_creases(anatomy: &Anatomy, finger: Finger, hand_length_m: f64) -> Vec<Crease> {
    let chain = finger.joints();
    let wrist = anatomy.joint(Joint::Wrist);
    let first = anatomy.joint(chain[0]);
    let direction =
        |k: usize| (anatomy.joint(chain[k + 1]) - anatomy.joint(chain[k])).normalize_or_zero();
    let length = |k: usize| {
        anatomy
            .joint(chain[k + 1])
            .distance(anatomy.joint(chain[k]))
    };
    let mut creases = vec![Crease {
        at: first,
        normal: direction(0),
        half_width_m: (WRIST_CREASE_SPAN * first.distance(wrist)).max(1e-6),
    }];
    for (k, &joint) in chain.iter().enumerate().take(chain.len() - 1).skip(1) {
        let span = CREASE_SPAN * length(k - 1).min(length(k));
        creases.push(Crease {
            at: anatomy.joint(joint),
            normal: (direction(k - 1) + direction(k)).normalize_or_zero(),
            half_width_m: span.min(CREASE_MAX * hand_length_m).max(1e-6),
        });
    }
    creases
}

/// Which digit each vertex belongs to, as shares over [`Finger::ALL`] summing to one.
///
/// A soft nearest-digit choice by the distance to each digit's flesh, then smoothed over the
/// mesh graph in the palm (before each vertex's digit's knuckle crease) and along the seams
/// where vertices of different digits meet. The grid of the mesh cannot open the narrow gap
/// between two fingers near their knuckles, so there an edge bridges from one finger's
/// flesh to the next: blending its two ends keeps the web from tearing between two rigid
/// fingers, and confining the smoothing to the seam keeps the fingers themselves rigid.
fn digit_partition(
    anatomy: &Anatomy,
    mesh: &TriMesh,
    creases: &[Vec<Crease>; 5],
    hand_length_m: f64,
) -> Vec<[f64; 5]> {
    let softness_m = PARTITION_SOFTNESS * hand_length_m;
    let distances = |p: DVec3| -> [f64; 5] {
        Finger::ALL.map(|finger| {
            finger
                .joints()
                .windows(2)
                .map(|pair| {
                    capsule_distance(
                        p,
                        anatomy.joint(pair[0]),
                        anatomy.joint(pair[1]),
                        anatomy.radii[pair[0].index()],
                        anatomy.radii[pair[1].index()],
                    )
                })
                .fold(f64::INFINITY, f64::min)
        })
    };
    let mut shares: Vec<[f64; 5]> = mesh
        .positions()
        .iter()
        .map(|&p| {
            let d = distances(p);
            let nearest = d.iter().copied().fold(f64::INFINITY, f64::min);
            let raw = d.map(|d| (-(d - nearest) / softness_m).exp());
            let total: f64 = raw.iter().sum();
            raw.map(|r| r / total)
        })
        .collect();
    let around = neighbours(mesh);
    let main: Vec<usize> = shares.iter().map(main_digit).collect();
    // How much each vertex takes from its neighbours: fully in the palm and on the seams
    // between digits (the webs, where an edge joins two fingers), not at all elsewhere past
    // the knuckle crease of the digit it mostly belongs to.
    let rates: Vec<f64> = mesh
        .positions()
        .iter()
        .enumerate()
        .map(|(v, &p)| {
            let on_seam = around[v].iter().any(|&u| main[u] != main[v]);
            let in_palm = 1.0 - creases[main[v]][1].past(p);
            PARTITION_RATE * if on_seam { 1.0 } else { in_palm }
        })
        .collect();
    for _ in 0..PARTITION_PASSES {
        shares = shares
            .iter()
            .zip(&around)
            .zip(&rates)
            .map(|((own, neighbours), &rate)| {
                if neighbours.is_empty() || rate <= 0.0 {
                    return *own;
                }
                let mut mean = [0.0; 5];
                for &v in neighbours {
                    for (m, s) in mean.iter_mut().zip(&shares[v]) {
                        *m += s;
                    }
                }
                let count = neighbours.len() as f64;
                std::array::from_fn(|f| (1.0 - rate) * own[f] + rate * mean[f] / count)
            })
            .collect();
    }
    shares
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::hand::mesh_gen::build_rest_mesh;
    use std::sync::OnceLock;

    fn fixture() -> &'static (Anatomy, TriMesh, SkinWeights) {
        static FIXTURE: OnceLock<(Anatomy, TriMesh, SkinWeights)> = OnceLock::new();
        FIXTURE.get_or_init(|| {
            let anatomy = Anatomy::canonical();
            let mesh = build_rest_mesh(&anatomy);
            let weights = compute_skin_weights(&anatomy, &mesh);
            (anatomy, mesh, weights)
        })
    }

    fn weight_of(weights: &SkinWeights, v: usize, joint: Joint) -> f64 {
        weights
            .of(v)
            .iter()
            .filter(|i| i.joint == joint)
            .map(|i| i.weight)
            .sum()
    }

    fn dense(weights: &SkinWeights, v: usize) -> [f64; JOINT_COUNT] {
        let mut out = [0.0; JOINT_COUNT];
        for i in weights.of(v) {
            out[i.joint.index()] += i.weight;
        }
        out
    }

    #[test]
    fn weights_are_valid_and_cover_the_mesh() {
        let (_, mesh, weights) = fixture();
        assert_eq!(weights.len(), mesh.positions().len());
        // Re-validating the stored lists checks count, bones, signs and sums.
        let again = SkinWeights::new(weights.iter().map(<[Influence]>::to_vec).collect());
        assert_eq!(again.as_ref(), Ok(weights));
        for v in 0..weights.len() {
            assert!(weights.of(v).len() <= MAX_INFLUENCES);
        }
    }

    #[test]
    fn the_middle_of_each_phalanx_is_rigid() {
        let (anatomy, mesh, weights) = fixture();
        // The webs blend two digits by design: the vertices on an edge that bridges two
        // digits, and (through the final smoothing pass) their neighbours. The webs reach
        // about halfway along the proximal phalanges.
        let creases = Finger::ALL.map(|f| digit_creases(anatomy, f, 0.18));
        let partition = digit_partition(anatomy, mesh, &creases, 0.18);
        let main: Vec<usize> = partition.iter().map(main_digit).collect();
        let around = neighbours(mesh);
        let on_seam = |v: usize| around[v].iter().any(|&u| main[u] != main[v]);
        let on_web = |v: usize| on_seam(v) || around[v].iter().any(|&u| on_seam(u));
        for finger in Finger::ALL {
            let chain = finger.joints();
            for bone in 1..chain.len() - 1 {
                let (a, b) = (anatomy.joint(chain[bone]), anatomy.joint(chain[bone + 1]));
                let mut checked = 0;
                for (v, &p) in mesh.positions().iter().enumerate() {
                    let t = (p - a).dot(b - a) / (b - a).length_squared();
                    let off_axis = (p - a.lerp(b, t)).length();
                    let radius = anatomy.radii[chain[bone].index()];
                    if (0.4..0.6).contains(&t) && off_axis < 1.5 * radius && !on_web(v) {
                        let w = weight_of(weights, v, chain[bone]);
                        assert!(w > 0.95, "{:?} vertex {v}: {w}", chain[bone]);
                        checked += 1;
                    }
                }
                assert!(checked >= 4, "{:?}: only {checked} vertices", chain[bone]);
            }
        }
    }

    /// The largest change of one bone's weight along one edge. A finger's rings of vertices
    /// are a grid cell (6.5 mm) apart and the shortest phalanx is 20 mm long with its middle
    /// fifth rigid, so a joint's blend spans about 16 mm, while a cell's diagonal on the
    /// slanted little finger covers up to 8 mm along it: a little over half is the floor.
    const MAX_EDGE_CHANGE: f64 = 0.6;

    #[test]
    fn weights_blend_across_joints_and_vary_smoothly() {
        let (anatomy, mesh, weights) = fixture();
        let mut worst: f64 = 0.0;
        for tri in mesh.triangles() {
            for n in 0..3 {
                let (u, v) = (tri[n] as usize, tri[(n + 1) % 3] as usize);
                let (wu, wv) = (dense(weights, u), dense(weights, v));
                let change = (0..JOINT_COUNT)
                    .map(|j| (wu[j] - wv[j]).abs())
                    .fold(0.0, f64::max);
                worst = worst.max(change);
            }
        }
        assert!(
            worst <= MAX_EDGE_CHANGE,
            "a weight changes by {worst} across one edge"
        );

        // At a finger joint, on the surface, the two bones share the vertex about equally.
        let pip = anatomy.joint(Joint::MiddleFingerPhalanxIntermediate);
        let axis = anatomy
            .bone_direction(Joint::MiddleFingerPhalanxIntermediate)
            .unwrap();
        let reach = 2.0 * anatomy.radii[Joint::MiddleFingerPhalanxIntermediate.index()];
        let (v, _) = mesh
            .positions()
            .iter()
            .enumerate()
            .filter(|(_, p)| p.distance(pip) < reach)
            .map(|(v, p)| (v, (*p - pip).dot(axis).abs()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        let before = weight_of(weights, v, Joint::MiddleFingerPhalanxProximal);
        let after = weight_of(weights, v, Joint::MiddleFingerPhalanxIntermediate);
        assert!(before > 0.2 && after > 0.2, "{before} / {after}");
    }

    #[test]
    fn palm_and_thumb_base_blend_with_the_wrist() {
        let (anatomy, mesh, weights) = fixture();
        let mut palm_blends = 0;
        let mut thenar_blends = 0;
        for v in 0..mesh.positions().len() {
            let wrist = weight_of(weights, v, Joint::Wrist);
            if !(0.1..0.9).contains(&wrist) {
                continue;
            }
            let metacarpals = [
                Joint::IndexFingerMetacarpal,
                Joint::MiddleFingerMetacarpal,
                Joint::RingFingerMetacarpal,
                Joint::PinkyFingerMetacarpal,
            ]
            .iter()
            .map(|&j| weight_of(weights, v, j))
            .sum::<f64>();
            if metacarpals > 0.1 {
                palm_blends += 1;
            }
            if weight_of(weights, v, Joint::ThumbMetacarpal) > 0.1 {
                thenar_blends += 1;
            }
        }
        assert!(
            palm_blends > 20 && thenar_blends > 5,
            "{palm_blends} / {thenar_blends}"
        );
        // Behind the wrist joint the mesh is all wrist.
        let wrist = anatomy.joint(Joint::Wrist);
        for (v, p) in mesh.positions().iter().enumerate() {
            if p.y < wrist.y - 0.005 {
                assert!(weight_of(weights, v, Joint::Wrist) > 0.99, "vertex {v}");
            }
        }
    }

    #[test]
    fn every_bone_leads_somewhere() {
        let (_, mesh, weights) = fixture();
        for joint in Joint::ALL.into_iter().filter(|j| !j.is_tip()) {
            let led = (0..mesh.positions().len())
                .filter(|&v| weight_of(weights, v, joint) > 0.5)
                .count();
            assert!(led >= 5, "{joint:?} leads {led} vertices");
        }
    }

    #[test]
    fn weights_are_deterministic() {
        let (anatomy, mesh, weights) = fixture();
        assert_eq!(&compute_skin_weights(anatomy, mesh), weights);
    }

    #[test]
    fn the_ramp_is_continuous_and_monotone() {
        let mut last = 0.0;
        for n in 0..=1000 {
            let x = n as f64 / 1000.0;
            let y = smooth_ramp(x);
            assert!(y >= last - 1e-12 && y - last < 0.002, "at {x}");
            last = y;
        }
        assert_eq!(smooth_ramp(0.0), 0.0);
        assert!((smooth_ramp(1.0) - 1.0).abs() < 1e-12);
        assert!((smooth_ramp(0.5) - 0.5).abs() < 1e-12);
    }
}
