//! The procedural rest mesh of the right hand: surface nets over the hand's signed distance
//! function, relaxed onto the surface and split into triangles.

use std::collections::{BTreeMap, BTreeSet, HashSet};

use glam::DVec3;

use super::sdf::{HandSdf, hand_length_m};
use super::surface_nets::{Grid, QuadMesh, extract};
use crate::hand::anatomy::Anatomy;
use crate::mesh::{MeshError, TriMesh};

/// Grid spacing along x, y and z as fractions of the hand's length (wrist to middle
/// fingertip): 6.5 mm for the canonical hand, which gets about 1300 vertices, ten or more
/// around each finger, and a sample in each of the 9–10 mm gaps between the fingers at the
/// middle joints. The spacing is per axis so that it can differ, but a coarser spacing along
/// the fingers (y) does not pay: the skinning needs a ring of vertices every few millimetres
/// along a finger to blend across a joint without jumps, and the fingertips' domes need more
/// refinement instead.
const SPACING_PER_LENGTH: DVec3 = DVec3::new(0.036, 0.036, 0.036);
/// Empty samples around the hand's box, in grid spacings, so that the boundary is outside.
const MARGIN_CELLS: f64 = 2.0;
/// The most grid samples a build may take: about 60 times the canonical hand's 16 000. The
/// spacing follows the wrist-to-middle-tip length, so a joint radius or position out of all
/// proportion to it (a 10 m radius, a fingertip on the wrist) would otherwise ask for
/// terabytes and abort on the allocation.
const MAX_GRID_SAMPLES: f64 = 1.0e6;
/// Tangential smoothing passes after the first projection onto the surface.
const RELAX_PASSES: usize = 3;
/// How far each smoothing pass moves a vertex towards its neighbours' centroid.
const RELAX_RATE: f64 = 0.5;
/// Newton steps per projection onto the zero level.
const PROJECTION_STEPS: usize = 6;
/// An edge whose midpoint is further than this (in grid spacings) from the surface is split.
const CHORD_TOLERANCE: f64 = 0.2;
/// The tolerance on a fingertip's dome, where the chords are the lids that surface nets leave.
const TIP_CHORD_TOLERANCE: f64 = 0.12;
/// How far behind a fingertip's dome, in dome radii, the tolerance eases back.
const TIP_REGION: f64 = 0.8;
/// Rounds of edge splitting; each round at most halves the worst chords.
const REFINE_ROUNDS: usize = 6;
/// A triangle whose normal is less aligned than this with the surface's counts as folded
/// when choosing a quad's diagonal.
const FOLD_COSINE: f64 = 0.3;
/// Grid shifts (in spacings) tried in order until the mesh comes out a closed manifold free of
/// self-intersections; the first almost always does, the others make a rare unlucky
/// alignment harmless.
const GRID_SHIFTS: [[f64; 3]; 6] = [
    [0.0, 0.0, 0.0],
    [0.5, 0.5, 0.5],
    [0.25, 0.5, 0.75],
    [0.75, 0.25, 0.5],
    [0.5, 0.0, 0.25],
    [0.0, 0.75, 0.5],
];

/// Why the rest mesh could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RestMeshError {
    /// A joint position, radius or the palm pad is non-finite, or a radius is not positive.
    #[error("the anatomy is invalid: {reason}")]
    InvalidAnatomy {
        /// What is wrong with it.
        reason: String,
    },
    /// No grid alignment gave a closed, manifold, single-piece surface without
    /// self-intersections.
    #[error("no grid alignment out of {attempts} gave a closed manifold hand surface")]
    NotManifold {
        /// Alignments tried.
        attempts: usize,
    },
    /// The triangles were rejected as a mesh.
    #[error(transparent)]
    Mesh(#[from] MeshError),
}

/// The rest mesh of a right hand with the given anatomy, in the hand frame.
///
/// This is [`try_build_rest_mesh`] for the anatomies that cannot fail — the canonical one
/// and anything near it. Should the build fail anyway (an invalid anatomy), it returns the
/// canonical hand's mesh rather than panicking; call [`try_build_rest_mesh`] to see errors.
///
/// # Example
///
/// ```
/// use macs_core::hand::anatomy::Anatomy;
/// use macs_core::hand::mesh_gen::build_rest_mesh;
///
/// let mesh = build_rest_mesh(&Anatomy::canonical());
/// assert!(mesh.topology().is_closed_manifold());
/// assert!(mesh.signed_volume() > 0.0);
/// ```
pub fn build_rest_mesh(anatomy: &Anatomy) -> TriMesh {
    match try_build_rest_mesh(anatomy) {
        Ok(mesh) => mesh,
        Err(_) => canonical_fallback(),
    }
}

#[expect(
    clippy::expect_used,
    reason = "the canonical anatomy's mesh is built and checked by the unit tests"
)]
fn canonical_fallback() -> TriMesh {
    try_build_rest_mesh(&Anatomy::canonical()).expect("the canonical hand meshes")
}

/// Builds the smooth, closed, outward-wound rest mesh of a right hand.
///
/// Surface nets run over the hand's signed distance function (tapered capsules per bone, a
/// palm slab, the thenar and hypothenar) on a grid whose spacing is a fixed fraction of the
/// hand's length, so a uniformly scaled anatomy gives the same mesh, scaled. Each vertex is
/// projected onto the zero level and relaxed tangentially a few times, every quad is split
/// along its shorter diagonal, and the chords that cut through the fingertips' domes (caps
/// narrower than a grid cell) are split until the domes are round. The result is checked —
/// closed, manifold, one piece, wound outward, no self-intersections — and on the rare
/// failure the grid is shifted and the build repeated.
///
/// # Vertex order is an interface
///
/// Per-vertex predictions (the contact probabilities of ConNet) and the skinning weights are
/// indexed by vertex, so the order must not change silently. It is the surface-nets cell
/// order — cells x fastest, then y, then z, in the hand frame; a cell that two sheets of
/// surface cross gives one vertex per sheet, by their lowest-numbered cell edge — followed by
/// the vertices that the dome refinement adds, round by round, each round in the order of
/// the edges it splits. The build is deterministic: the same anatomy gives bit-identical
/// positions and triangles. Changing the grid, the SDF or this order changes the vertex
/// indices and needs retrained contact heads.
pub fn try_build_rest_mesh(anatomy: &Anatomy) -> Result<TriMesh, RestMeshError> {
    validate(anatomy)?;
    let sdf = HandSdf::new(anatomy);
    let spacing_m = SPACING_PER_LENGTH * hand_length_m(anatomy);
    let mut last_error = None;
    for shift in GRID_SHIFTS {
        let grid = grid(&sdf, spacing_m, DVec3::from(shift))?;
        match mesh_on_grid(&sdf, &grid) {
            Ok(mesh) if is_sound(&mesh) => return Ok(mesh),
            Ok(_) => {}
            Err(error) => last_error = Some(error),
        }
    }
    Err(match last_error {
        Some(error) => RestMeshError::Mesh(error),
        None => RestMeshError::NotManifold {
            attempts: GRID_SHIFTS.len(),
        },
    })
}

/// The grid around the hand at `spacing_m`, shifted by `shift` spacings.
fn grid(sdf: &HandSdf, spacing_m: DVec3, shift: DVec3) -> Result<Grid, RestMeshError> {
    let (lo, hi) = sdf.bounds();
    let origin = lo - (MARGIN_CELLS + shift) * spacing_m;
    let extent = ((hi - origin) / spacing_m + MARGIN_CELLS).ceil() + 1.0;
    let samples = extent.element_product();
    if samples.is_nan() || samples > MAX_GRID_SAMPLES {
        return Err(RestMeshError::InvalidAnatomy {
            reason: format!(
                "the hand spans {:.0} × {:.0} × {:.0} grid cells of {:.2} mm, more than \
                 {MAX_GRID_SAMPLES} in all: its joints or radii are out of proportion to its \
                 wrist-to-middle-tip length",
                extent.x,
                extent.y,
                extent.z,
                1e3 * spacing_m.min_element()
            ),
        });
    }
    Ok(Grid {
        origin,
        spacing_m,
        dims: extent.to_array().map(|n| n as usize),
    })
}

/// One attempt: the mesh on `grid`, unchecked.
fn mesh_on_grid(sdf: &HandSdf, grid: &Grid) -> Result<TriMesh, MeshError> {
    // The scale of the surface's details: the finest spacing.
    let cell_m = grid.spacing_m.min_element();
    let values = grid.sample(|p| sdf.distance(p));
    let mut quads = extract(grid, &values);
    relax(sdf, &mut quads, cell_m);
    let mut triangles = triangulate(sdf, &quads, cell_m);
    let mut positions = quads.positions;
    refine_chords(sdf, &mut positions, &mut triangles, cell_m);
    TriMesh::new(positions, triangles)
}

/// Whether a mesh is a surface the queries can trust: one closed, manifold, outward piece
/// that does not cut through itself.
fn is_sound(mesh: &TriMesh) -> bool {
    let topology = mesh.topology();
    topology.is_closed_manifold()
        && topology.components == 1
        && mesh.signed_volume() > 0.0
        && mesh.self_intersections().is_empty()
}

fn validate(anatomy: &Anatomy) -> Result<(), RestMeshError> {
    let invalid = |reason: String| Err(RestMeshError::InvalidAnatomy { reason });
    if let Some(j) = anatomy.joints.iter().position(|p| !p.is_finite()) {
        return invalid(format!("joint {j} is at {:?}", anatomy.joints[j]));
    }
    if let Some(j) = anatomy
        .radii
        .iter()
        .position(|r| !(r.is_finite() && *r > 0.0))
    {
        return invalid(format!("joint {j} has radius {}", anatomy.radii[j]));
    }
    if !(anatomy.palm_pad_m.is_finite() && anatomy.palm_pad_m >= 0.0) {
        return invalid(format!("palm pad {}", anatomy.palm_pad_m));
    }
    if hand_length_m(anatomy) <= 0.0 {
        return invalid("the middle fingertip is at the wrist".into());
    }
    Ok(())
}

/// The mesh graph: each vertex's neighbours along quad sides, sorted for determinism.
fn neighbours(quads: &QuadMesh) -> Vec<Vec<u32>> {
    let mut sets = vec![BTreeSet::new(); quads.positions.len()];
    for q in &quads.quads {
        for n in 0..4 {
            let (a, b) = (q[n], q[(n + 1) % 4]);
            sets[a as usize].insert(b);
            sets[b as usize].insert(a);
        }
    }
    sets.into_iter().map(|s| s.into_iter().collect()).collect()
}

/// Moves `p` onto the zero level along the gradient (Newton on the distance), never by more
/// than half a grid spacing per step, and leaves it where the gradient vanishes.
fn project(sdf: &HandSdf, mut p: DVec3, cell_m: f64) -> DVec3 {
    let step_m = 1e-3 * cell_m;
    for _ in 0..PROJECTION_STEPS {
        let d = sdf.distance(p);
        if d.abs() < 1e-9 {
            break;
        }
        let g = sdf.gradient(p, step_m);
        let g2 = g.length_squared();
        if g2.is_nan() || g2 <= 1e-12 {
            break;
        }
        let move_by = g * (d / g2);
        p -= move_by.clamp_length_max(0.5 * cell_m);
    }
    p
}

/// Projects the vertices onto the surface, then evens them out: each pass moves every
/// vertex part of the way to its neighbours' centroid within the tangent plane and projects
/// it back. Jacobi updates keep the result independent of the visiting order.
fn relax(sdf: &HandSdf, quads: &mut QuadMesh, cell_m: f64) {
    let graph = neighbours(quads);
    let step_m = 1e-3 * cell_m;
    let mut positions: Vec<DVec3> = quads
        .positions
        .iter()
        .map(|&p| project(sdf, p, cell_m))
        .collect();
    for _ in 0..RELAX_PASSES {
        positions = positions
            .iter()
            .zip(&graph)
            .map(|(&p, around)| {
                if around.is_empty() {
                    return p;
                }
                let centroid = around.iter().map(|&v| positions[v as usize]).sum::<DVec3>()
                    / around.len() as f64;
                let normal = sdf.gradient(p, step_m).normalize_or_zero();
                let mut offset = centroid - p;
                offset -= normal * normal.dot(offset);
                project(sdf, p + offset * RELAX_RATE, cell_m)
            })
            .collect();
    }
    quads.positions = positions;
}

/// Splits every quad into two triangles along its shorter diagonal — unless that diagonal
/// already joins the two vertices elsewhere (it would become an edge of four triangles), or
/// unless it folds a triangle against the surface's normal where the other one does not
/// (quads wrapped tightly around a fingertip are far from flat).
fn triangulate(sdf: &HandSdf, quads: &QuadMesh, cell_m: f64) -> Vec<[u32; 3]> {
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    let mut edges: HashSet<(u32, u32)> = HashSet::new();
    for q in &quads.quads {
        for n in 0..4 {
            edges.insert(key(q[n], q[(n + 1) % 4]));
        }
    }
    let p = |v: u32| quads.positions[v as usize];
    // How well a pair of triangles faces outwards: the worst cosine between a triangle's
    // normal and the surface normal at its centre.
    let facing = |pair: [[u32; 3]; 2]| {
        pair.iter()
            .map(|&[a, b, c]| {
                let normal = (p(b) - p(a)).cross(p(c) - p(a)).normalize_or_zero();
                let centre = (p(a) + p(b) + p(c)) / 3.0;
                normal.dot(sdf.gradient(centre, 1e-3 * cell_m).normalize_or_zero())
            })
            .fold(f64::INFINITY, f64::min)
    };
    let mut triangles = Vec::with_capacity(2 * quads.quads.len());
    for &[a, b, c, d] in &quads.quads {
        let split_ac = [[a, b, c], [a, c, d]];
        let split_bd = [[a, b, d], [b, c, d]];
        let ac_free = !edges.contains(&key(a, c));
        let bd_free = !edges.contains(&key(b, d));
        let use_ac = if ac_free != bd_free {
            ac_free
        } else {
            let (ac, bd) = (facing(split_ac), facing(split_bd));
            if ac.min(bd) > FOLD_COSINE {
                p(a).distance_squared(p(c)) <= p(b).distance_squared(p(d))
            } else {
                ac >= bd
            }
        };
        if use_ac {
            edges.insert(key(a, c));
            triangles.extend(split_ac);
        } else {
            edges.insert(key(b, d));
            triangles.extend(split_bd);
        }
    }
    triangles
}

/// Splits the edges whose midpoint lies far inside the surface, putting the new vertex on it.
///
/// Surface nets cut off any cap narrower than a grid cell: the last ring of vertices around
/// a fingertip sits up to a cell below the tip, joined by a flat lid. Splitting the lid's
/// edges and projecting the midpoints restores the dome (and the tip joint on the surface)
/// for a few dozen extra vertices instead of a finer grid everywhere. An edge split keeps a
/// closed manifold closed and manifold. Per round, at most one edge per triangle is split,
/// in edge order, so the result is deterministic; new vertices are appended in that order.
fn refine_chords(
    sdf: &HandSdf,
    positions: &mut Vec<DVec3>,
    triangles: &mut Vec<[u32; 3]>,
    cell_m: f64,
) {
    let tips = sdf.fingertips();
    // On a fingertip's dome far finer, easing back to the coarse tolerance down the finger:
    // the domes are the only caps narrower than a cell.
    let tolerance_m = |p: DVec3| {
        let nearness = tips
            .iter()
            .map(|&(centre, radius, direction)| {
                let offset = p - centre;
                // Distance from the dome in dome radii, counting only the part along the finger
                // that lies behind the dome's centre.
                let behind = (-offset.dot(direction)).max(0.0);
                let aside = (offset.length_squared() - behind * behind).max(0.0).sqrt();
                let from_dome = (aside - radius).max(0.0) + behind;
                1.0 - (from_dome / (TIP_REGION * radius)).clamp(0.0, 1.0)
            })
            .fold(0.0, f64::max);
        let ease = nearness * nearness * (3.0 - 2.0 * nearness);
        cell_m * (CHORD_TOLERANCE + (TIP_CHORD_TOLERANCE - CHORD_TOLERANCE) * ease)
    };
    for _ in 0..REFINE_ROUNDS {
        let mut faces_of: BTreeMap<(u32, u32), Vec<usize>> = BTreeMap::new();
        for (t, tri) in triangles.iter().enumerate() {
            for n in 0..3 {
                let (a, b) = (tri[n], tri[(n + 1) % 3]);
                faces_of.entry((a.min(b), a.max(b))).or_default().push(t);
            }
        }
        // Candidates: chords off the surface, and the longest side of every triangle whose
        // centre is off it (a lid over a cap can have all three sides on the surface).
        // Only chords that cut inside: those are the lids on convex caps. A chord outside
        // spans a concave crease (a web), where a projected midpoint could fold the surface.
        let off = |p: DVec3| -sdf.distance(p) > tolerance_m(p);
        let mut candidates: BTreeSet<(u32, u32)> = faces_of
            .keys()
            .filter(|&&(a, b)| off(0.5 * (positions[a as usize] + positions[b as usize])))
            .copied()
            .collect();
        for tri in triangles.iter() {
            let corners = tri.map(|v| positions[v as usize]);
            if off((corners[0] + corners[1] + corners[2]) / 3.0) {
                let longest = (0..3)
                    .max_by(|&m, &n| {
                        let length = |k: usize| corners[k].distance_squared(corners[(k + 1) % 3]);
                        length(m).total_cmp(&length(n))
                    })
                    .unwrap_or(0);
                let (a, b) = (tri[longest], tri[(longest + 1) % 3]);
                candidates.insert((a.min(b), a.max(b)));
            }
        }
        let mut taken = vec![false; triangles.len()];
        let mut splits = Vec::new();
        for (a, b) in candidates {
            let faces = &faces_of[&(a, b)];
            if faces.len() != 2 || faces.iter().any(|&t| taken[t]) {
                continue;
            }
            faces.iter().for_each(|&t| taken[t] = true);
            splits.push((a, b, 0.5 * (positions[a as usize] + positions[b as usize])));
        }
        if splits.is_empty() {
            break;
        }
        for (a, b, mid) in splits {
            let m = positions.len() as u32;
            positions.push(project(sdf, mid, cell_m));
            for &t in &faces_of[&(a, b)] {
                let tri = triangles[t];
                // Rotate so that the split edge is the triangle's first side.
                let n = (0..3)
                    .find(|&n| {
                        let (p, q) = (tri[n], tri[(n + 1) % 3]);
                        (p == a && q == b) || (p == b && q == a)
                    })
                    .unwrap_or(0);
                let [p, q, r] = [tri[n], tri[(n + 1) % 3], tri[(n + 2) % 3]];
                triangles[t] = [p, m, r];
                triangles.push([m, q, r]);
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::hand::skeleton::{Finger, Joint};
    use std::sync::OnceLock;

    fn canonical() -> &'static (Anatomy, TriMesh) {
        static MESH: OnceLock<(Anatomy, TriMesh)> = OnceLock::new();
        MESH.get_or_init(|| {
            let anatomy = Anatomy::canonical();
            let mesh = try_build_rest_mesh(&anatomy).unwrap();
            (anatomy, mesh)
        })
    }

    #[test]
    fn vertex_count_is_in_the_budget() {
        let (_, mesh) = canonical();
        let n = mesh.positions().len();
        assert!((800..=1500).contains(&n), "{n} vertices");
    }

    #[test]
    fn is_one_closed_manifold_without_self_intersections() {
        let (_, mesh) = canonical();
        let topology = mesh.topology();
        assert!(topology.is_closed_manifold(), "{topology:?}");
        assert_eq!(topology.components, 1);
        assert_eq!(mesh.self_intersections(), vec![]);
        // Closed and manifold of genus 0: V - E + F = 2.
        let v = mesh.positions().len() as i64;
        let f = mesh.triangles().len() as i64;
        assert_eq!(v - 3 * f / 2 + f, 2);
    }

    #[test]
    fn volume_is_that_of_a_hand_and_the_winding_is_outward() {
        let (anatomy, mesh) = canonical();
        let volume_cm3 = mesh.signed_volume() * 1e6;
        assert!((280.0..500.0).contains(&volume_cm3), "{volume_cm3} cm³");
        let sdf = HandSdf::new(anatomy);
        for t in 0..mesh.triangles().len() {
            let [a, b, c] = mesh.triangle_corners(t);
            let gradient = sdf.gradient((a + b + c) / 3.0, 1e-5);
            assert!(
                mesh.face_normal(t).dot(gradient.normalize()) > 0.0,
                "triangle {t}"
            );
        }
    }

    #[test]
    fn vertices_lie_on_the_zero_level() {
        let (anatomy, mesh) = canonical();
        let sdf = HandSdf::new(anatomy);
        for (v, &p) in mesh.positions().iter().enumerate() {
            assert!(p.is_finite());
            let d = sdf.distance(p);
            assert!(d.abs() < 1e-3, "vertex {v} at {d}");
        }
    }

    #[test]
    fn builds_are_identical() {
        let (anatomy, mesh) = canonical();
        let again = build_rest_mesh(anatomy);
        assert_eq!(&again, mesh);
        let bits = |m: &TriMesh| -> Vec<u64> {
            m.positions()
                .iter()
                .flat_map(|p| p.to_array().map(f64::to_bits))
                .collect()
        };
        assert_eq!(bits(&again), bits(mesh));
    }

    #[test]
    fn fingertips_touch_the_mesh() {
        let (anatomy, mesh) = canonical();
        for finger in Finger::ALL {
            let tip = anatomy.joint(finger.tip());
            let nearest = mesh
                .positions()
                .iter()
                .map(|p| p.distance(tip))
                .fold(f64::INFINITY, f64::min);
            assert!(nearest < 0.004, "{finger:?} tip {nearest} m from the mesh");
        }
    }

    /// Whether the segment from `from` to `to` crosses a triangle of the mesh.
    fn segment_hits(mesh: &TriMesh, from: DVec3, to: DVec3) -> bool {
        let direction = to - from;
        (0..mesh.triangles().len()).any(|t| {
            let [a, b, c] = mesh.triangle_corners(t);
            let (e1, e2) = (b - a, c - a);
            let h = direction.cross(e2);
            let det = e1.dot(h);
            if det.abs() < 1e-18 {
                return false;
            }
            let s = from - a;
            let u = s.dot(h) / det;
            let q = s.cross(e1);
            let v = direction.dot(q) / det;
            let t = e2.dot(q) / det;
            u >= 0.0 && v >= 0.0 && u + v <= 1.0 && (0.0..=1.0).contains(&t)
        })
    }

    #[test]
    fn fingers_are_separate_from_the_middle_joints_out() {
        let (anatomy, mesh) = canonical();
        let sdf = HandSdf::new(anatomy);
        let fingers = [Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky];
        for pair in fingers.windows(2) {
            // Probes through the palm plane halfway between the two fingers, at the middle
            // joints and halfway out along the intermediate phalanges.
            for (k, along) in [(2, 0.0), (2, 0.5), (3, 0.0)] {
                let at = |f: Finger| {
                    let joints = f.joints();
                    anatomy
                        .joint(joints[k])
                        .lerp(anatomy.joint(joints[k + 1]), along)
                };
                let mid = 0.5 * (at(pair[0]) + at(pair[1]));
                assert!(sdf.distance(mid) > 0.002, "{pair:?} at {mid}");
                let probe = DVec3::Z * 0.05;
                assert!(
                    !segment_hits(mesh, mid - probe, mid + probe),
                    "{pair:?}: the gap at joint {k} + {along} is closed"
                );
            }
        }
        // No vertex is close to two different fingers at once (beyond the knuckle webbing).
        for &p in mesh.positions() {
            let near: Vec<Finger> = Finger::ALL
                .into_iter()
                .filter(|&f| sdf.digit_distance(f, p) < 0.001)
                .collect();
            let past_knuckles = near.iter().all(|f| {
                let joints = f.joints();
                let knuckle = anatomy.joint(joints[joints.len() - 4]);
                let next = anatomy.joint(joints[joints.len() - 3]);
                (p - knuckle).dot(next - knuckle) > 0.5 * knuckle.distance_squared(next)
            });
            assert!(near.len() < 2 || !past_knuckles, "{p} is near {near:?}");
        }
    }

    #[test]
    fn invalid_anatomies_are_rejected() {
        let mut anatomy = Anatomy::canonical();
        anatomy.radii[Joint::IndexFingerTip.index()] = -0.001;
        assert!(matches!(
            try_build_rest_mesh(&anatomy),
            Err(RestMeshError::InvalidAnatomy { .. })
        ));
        anatomy.radii[Joint::IndexFingerTip.index()] = f64::NAN;
        assert_eq!(&build_rest_mesh(&anatomy), &canonical().1);

        // Finite and positive, but the grid spacing follows the hand's length: a 10 m wrist
        // radius asked for some 3000³ samples, a fingertip a micrometre off the wrist 10¹⁹
        // per axis, and the allocation aborted.
        let mut huge = Anatomy::canonical();
        huge.radii[Joint::Wrist.index()] = 10.0;
        let mut collapsed = Anatomy::canonical();
        collapsed.joints[Joint::MiddleFingerTip.index()] =
            collapsed.joints[Joint::Wrist.index()] + DVec3::new(1e-12, 0.0, 0.0);
        for anatomy in [huge, collapsed] {
            match try_build_rest_mesh(&anatomy) {
                Err(RestMeshError::InvalidAnatomy { reason }) => {
                    assert!(reason.contains("grid cells"), "{reason}");
                }
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn a_bigger_hand_is_the_same_mesh_scaled() {
        let (anatomy, mesh) = canonical();
        let mut big = anatomy.clone();
        big.joints.iter_mut().for_each(|p| *p *= 1.25);
        big.radii.iter_mut().for_each(|r| *r *= 1.25);
        big.palm_pad_m *= 1.25;
        let scaled = try_build_rest_mesh(&big).unwrap();
        assert_eq!(scaled.triangles(), mesh.triangles());
        for (p, q) in scaled.positions().iter().zip(mesh.positions()) {
            assert!(p.distance(*q * 1.25) < 1e-6);
        }
    }

    #[test]
    fn fingers_are_round_and_their_tips_domed() {
        let (anatomy, mesh) = canonical();
        let sdf = HandSdf::new(anatomy);
        for finger in Finger::ALL {
            // The cross-section halfway along the middle phalanx (the thumb's proximal one).
            let joints = finger.joints();
            let (from, to) = (joints[joints.len() - 3], joints[joints.len() - 2]);
            let (a, b) = (anatomy.joint(from), anatomy.joint(to));
            let (centre, axis) = (a.lerp(b, 0.5), (b - a).normalize());
            let reach = 2.0 * anatomy.radii[from.index()];
            let mut edges = BTreeSet::new();
            for tri in mesh.triangles() {
                for n in 0..3 {
                    let (u, v) = (tri[n].min(tri[(n + 1) % 3]), tri[n].max(tri[(n + 1) % 3]));
                    let (p, q) = (mesh.positions()[u as usize], mesh.positions()[v as usize]);
                    let (dp, dq) = ((p - centre).dot(axis), (q - centre).dot(axis));
                    if (dp < 0.0) != (dq < 0.0) {
                        let crossing = p.lerp(q, dp / (dp - dq));
                        if crossing.distance(centre) < reach {
                            edges.insert((u, v));
                        }
                    }
                }
            }
            assert!(
                edges.len() >= 10,
                "{finger:?}: {} vertices around",
                edges.len()
            );

            // Every chord near the fingertip's dome hugs it.
            let index = Finger::ALL.iter().position(|&f| f == finger).unwrap();
            let (dome, radius, pointing) = sdf.fingertips()[index];
            for t in 0..mesh.triangles().len() {
                let [p, q, r] = mesh.triangle_corners(t);
                for probe in [
                    (p + q) / 2.0,
                    (q + r) / 2.0,
                    (r + p) / 2.0,
                    (p + q + r) / 3.0,
                ] {
                    if probe.distance(dome) < radius && (probe - dome).dot(pointing) > 0.0 {
                        let off = sdf.distance(probe).abs();
                        assert!(off < 0.0008, "{finger:?} tip: a chord {off} m off the dome");
                    }
                }
            }
        }
    }

    #[test]
    fn builds_fast() {
        let started = std::time::Instant::now();
        let _ = try_build_rest_mesh(&Anatomy::canonical()).unwrap();
        let seconds = started.elapsed().as_secs_f64();
        // Generous: the budget is 0.5 s in a dev build, this guards against gross regressions.
        assert!(seconds < 2.0, "{seconds} s");
    }

    #[test]
    fn the_surface_is_sound_on_shifted_grids_and_for_other_hands() {
        // Soundness must not hinge on one lucky grid alignment.
        let (anatomy, _) = canonical();
        let sdf = HandSdf::new(anatomy);
        let spacing_m = SPACING_PER_LENGTH * hand_length_m(anatomy);
        let sound = GRID_SHIFTS
            .iter()
            .filter(|&&shift| {
                let grid = grid(&sdf, spacing_m, DVec3::from(shift)).unwrap();
                let samples = grid.dims.iter().product::<usize>() as f64;
                assert!(samples < MAX_GRID_SAMPLES / 50.0, "{:?}", grid.dims);
                is_sound(&mesh_on_grid(&sdf, &grid).unwrap())
            })
            .count();
        assert!(
            sound >= GRID_SHIFTS.len() - 1,
            "{sound} of {} alignments",
            GRID_SHIFTS.len()
        );

        // Thicker and thinner fingers, a wider palm pad, fingers spread less: still a hand.
        for (thickness, pad, spread) in [(1.15, 1.0, 1.0), (0.85, 1.5, 1.0), (1.0, 1.0, 0.8)] {
            let mut other = anatomy.clone();
            for joint in Joint::ALL {
                if joint.finger().is_some() {
                    other.radii[joint.index()] *= thickness;
                }
            }
            other.palm_pad_m *= pad;
            for finger in [Finger::Index, Finger::Ring, Finger::Pinky] {
                let joints = finger.joints();
                let knuckle = anatomy.joint(joints[1]);
                let middle = anatomy.joint(Joint::MiddleFingerPhalanxProximal);
                for &j in &joints[2..] {
                    let p = anatomy.joint(j);
                    // Pull the finger towards the middle finger's direction about its knuckle.
                    let straight = knuckle
                        + (p - knuckle).length()
                            * (anatomy.joint(Joint::MiddleFingerTip) - middle).normalize();
                    other.joints[j.index()] = straight.lerp(p, spread);
                }
            }
            let mesh = try_build_rest_mesh(&other);
            assert!(mesh.is_ok(), "{thickness} {pad} {spread}: {mesh:?}");
        }
    }
}
