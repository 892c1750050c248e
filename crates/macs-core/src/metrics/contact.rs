//! One frame's hand–object geometry: how deep the hands sink into the object and how close
//! they come to its surface. The physical-plausibility metrics ([`super::PlausibilityTally`])
//! are counts and means of these two numbers.

use glam::DVec3;
use rayon::prelude::*;

use super::error::MetricsError;
use crate::object::{Object, SurfaceQuery};
use crate::rotation::RigidTransform;

/// Millimetres per metre: the metrics report lengths in mm, the geometry works in metres.
pub const MM_PER_M: f64 = 1e3;

/// A frame is a *collision* frame when some hand vertex is deeper than this inside the object,
/// in mm (the paper's 5 mm, Sec. 4.1).
pub const COLLISION_DEPTH_MM: f64 = 5.0;

/// A frame *touches* when some hand vertex is within this distance of the surface, or inside,
/// in mm (the paper's 5 mm; the same threshold as the dataset's contact labels,
/// [`crate::data::CONTACT_THRESHOLD_M`]).
pub const TOUCH_DISTANCE_MM: f64 = 5.0;

/// The contact geometry of one frame: the two numbers every plausibility metric is built from.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrameContact {
    /// Depth of the deepest hand vertex inside the object, mm; 0 when no vertex is inside.
    pub max_penetration_mm: f64,
    /// Distance from the hand vertex closest to the surface, mm; 0 when some vertex is inside
    /// (the hand then crosses the surface, so it comes arbitrarily close to it).
    pub min_distance_mm: f64,
}

impl FrameContact {
    /// Some vertex is more than [`COLLISION_DEPTH_MM`] inside the object.
    pub fn is_collision(&self) -> bool {
        self.max_penetration_mm > COLLISION_DEPTH_MM
    }

    /// Some vertex is within [`TOUCH_DISTANCE_MM`] of the surface, or inside.
    pub fn touches(&self) -> bool {
        self.min_distance_mm <= TOUCH_DISTANCE_MM
    }

    /// The contact of two vertex sets measured apart, as if measured together (deepest
    /// penetration, smallest distance): e.g. the two hands of a frame.
    #[must_use]
    pub fn combined(self, other: Self) -> Self {
        Self {
            max_penetration_mm: self.max_penetration_mm.max(other.max_penetration_mm),
            min_distance_mm: self.min_distance_mm.min(other.min_distance_mm),
        }
    }
}

/// Measures one frame: the deepest penetration and the smallest distance of the vertices of
/// `hands` (world space, any number of vertex sets, usually left and right) to `object`
/// placed at `pose`.
///
/// Exact, through the object's BVH and signed distances, and cheaper than projecting every
/// vertex: a vertex outside the object's bounding box or bounding sphere is outside the object,
/// and its distance to either is a lower bound on its distance to the surface. Such vertices
/// are visited nearest bound first and skipped once the bound exceeds the best distance found;
/// only vertices inside both bounds, which may penetrate, are always projected.
///
/// # Errors
/// [`MetricsError::Empty`] when there are no vertices, [`MetricsError::NonFinite`] when a
/// vertex or the pose is NaN or infinite.
///
/// # Example
/// ```
/// use macs_core::glam::DVec3;
/// use macs_core::metrics::measure_frame;
/// use macs_core::object::Object;
/// use macs_core::rotation::RigidTransform;
///
/// let ball = Object::sphere(0.1, 1.0)?;
/// let pose = RigidTransform::new(Default::default(), DVec3::new(0.0, 1.0, 0.0));
/// let fingertip = [DVec3::new(0.0, 1.12, 0.0)]; // 2 cm above the top of the ball
/// let contact = measure_frame(&ball, &pose, &[&fingertip])?;
/// assert!((contact.min_distance_mm - 20.0).abs() < 0.1);
/// assert!(!contact.touches() && !contact.is_collision());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn measure_frame(
    object: &Object,
    pose: &RigidTransform,
    hands: &[&[DVec3]],
) -> Result<FrameContact, MetricsError> {
    check_pose(pose)?;
    let bounds = object.bounds_m();
    let (centroid, size) = (object.centroid_m(), object.size_m());
    let mut may_be_inside = Vec::new();
    let mut outside = Vec::new();
    let mut index = 0;
    for &hand in hands {
        for &vertex in hand {
            if !vertex.is_finite() {
                return Err(MetricsError::NonFinite {
                    what: "hand vertices",
                    index,
                });
            }
            index += 1;
            let local = pose.inverse_transform_point(vertex);
            let bound_m = bounds
                .distance_squared_to(local)
                .sqrt()
                .max(local.distance(centroid) - size);
            if bound_m > 0.0 {
                outside.push((bound_m, local));
            } else {
                may_be_inside.push(local);
            }
        }
    }
    if index == 0 {
        return Err(MetricsError::Empty {
            what: "hand vertices",
        });
    }
    let surface = object.surface();
    let (mut max_penetration_m, mut min_distance_m) = (0.0_f64, f64::INFINITY);
    for local in may_be_inside {
        let hit = surface.project_local_point(local);
        if hit.is_inside {
            max_penetration_m = max_penetration_m.max(hit.distance);
            min_distance_m = 0.0;
        } else {
            min_distance_m = min_distance_m.min(hit.distance);
        }
    }
    outside.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (bound_m, local) in outside {
        if bound_m >= min_distance_m {
            break;
        }
        min_distance_m = min_distance_m.min(surface.local_distance(local));
    }
    Ok(FrameContact {
        max_penetration_mm: max_penetration_m * MM_PER_M,
        min_distance_mm: min_distance_m * MM_PER_M,
    })
}

/// [`measure_frame`] for every frame of a sequence, in parallel over frames; `poses[i]` places
/// the object in frame `i` and `hands[i]` holds that frame's two vertex sets (world space),
/// e.g. the `vertices` of the fitter's frames. Results are in frame order.
///
/// # Errors
/// [`MetricsError::SizeMismatch`] when the two inputs differ in length,
/// [`MetricsError::Empty`] when there are no frames, and the errors of [`measure_frame`].
pub fn measure_frames<V>(
    object: &Object,
    poses: &[RigidTransform],
    hands: &[[V; 2]],
) -> Result<Vec<FrameContact>, MetricsError>
where
    V: AsRef<[DVec3]> + Sync,
{
    check_frame_counts(poses.len(), hands.len())?;
    poses
        .par_iter()
        .zip(hands)
        .map(|(pose, [left, right])| measure_frame(object, pose, &[left.as_ref(), right.as_ref()]))
        .collect()
}

/// What every per-frame contact measure asks of a clip's lengths: a pair of hands for each of
/// `poses` object poses, and at least one frame. Zipping lengths that differ would measure
/// fewer frames without a word.
///
/// # Errors
/// [`MetricsError::SizeMismatch`] when the counts differ, [`MetricsError::Empty`] for none.
pub fn check_frame_counts(poses: usize, hands: usize) -> Result<(), MetricsError> {
    if poses != hands {
        return Err(MetricsError::SizeMismatch {
            what: "hand vertex frames (one per object pose)",
            expected: poses,
            got: hands,
        });
    }
    if poses == 0 {
        return Err(MetricsError::Empty { what: "frames" });
    }
    Ok(())
}

fn check_pose(pose: &RigidTransform) -> Result<(), MetricsError> {
    if pose.rotation.is_finite() && pose.translation.is_finite() {
        Ok(())
    } else {
        Err(MetricsError::NonFinite {
            what: "object pose",
            index: 0,
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
pub(crate) mod tests {
    use std::sync::Arc;

    use glam::DQuat;

    use super::*;
    use crate::hand::{HandModel, HandParams, HandShape, HandTemplate, Side};

    /// Radius of the test ball, m.
    pub(crate) const RADIUS_M: f64 = 0.1;
    /// How far the facets of the default icosphere lie inside the true sphere, at most, mm
    /// (level 4: about 0.06 mm for a 0.1 m radius), plus rounding.
    pub(crate) const FACET_TOLERANCE_MM: f64 = 0.1;

    /// The right hand in its rest pose, turned and moved somewhere arbitrary (world space).
    pub(crate) fn build_hand() -> Vec<DVec3> {
        let template = Arc::new(HandTemplate::procedural());
        let hand = HandModel::new(template, Side::Right, HandShape::CANONICAL).unwrap();
        let params = HandParams {
            translation: DVec3::new(0.05, 1.1, -0.3),
            rotation: DQuat::from_rotation_x(0.4) * DQuat::from_rotation_z(-0.2),
            ..HandParams::default()
        };
        hand.pose(&params).vertices()
    }

    /// Where to put the centre of a sphere of [`RADIUS_M`] so that the deepest vertex of
    /// `vertices` is exactly `depth_m` inside the true sphere (negative: that far outside):
    /// the centre moves along a fixed direction below the hand, found by bisection.
    pub(crate) fn build_sphere_centre(vertices: &[DVec3], depth_m: f64) -> DVec3 {
        let mean = vertices.iter().sum::<DVec3>() / vertices.len() as f64;
        let direction = DVec3::new(0.2, -1.0, 0.3).normalize();
        let depth_at = |h: f64| {
            let centre = mean + h * direction;
            vertices
                .iter()
                .map(|v| RADIUS_M - v.distance(centre))
                .fold(f64::NEG_INFINITY, f64::max)
        };
        // Depth falls as the centre moves away from the hand; bracket the root first.
        let (mut near, mut far) = (0.0, 1.0);
        assert!(depth_at(near) > depth_m && depth_at(far) < depth_m);
        for _ in 0..100 {
            let mid = 0.5 * (near + far);
            if depth_at(mid) > depth_m {
                near = mid;
            } else {
                far = mid;
            }
        }
        mean + 0.5 * (near + far) * direction
    }

    pub(crate) fn ball() -> Object {
        Object::sphere(RADIUS_M, 1.0).unwrap()
    }

    fn measure_at_depth(depth_m: f64) -> FrameContact {
        let hand = build_hand();
        let pose = RigidTransform::new(
            DQuat::from_rotation_y(0.7),
            build_sphere_centre(&hand, depth_m),
        );
        measure_frame(&ball(), &pose, &[&hand]).unwrap()
    }

    #[test]
    fn a_hand_sunk_8_mm_is_a_collision_8_mm_deep() {
        let contact = measure_at_depth(0.008);
        assert!(
            (contact.max_penetration_mm - 8.0).abs() < FACET_TOLERANCE_MM,
            "{contact:?}"
        );
        assert_eq!(contact.min_distance_mm, 0.0);
        assert!(contact.is_collision() && contact.touches());
    }

    #[test]
    fn a_hand_floating_2_cm_away_does_not_touch() {
        let contact = measure_at_depth(-0.02);
        assert_eq!(contact.max_penetration_mm, 0.0);
        assert!(
            (contact.min_distance_mm - 20.0).abs() < FACET_TOLERANCE_MM,
            "{contact:?}"
        );
        assert!(!contact.touches() && !contact.is_collision());
    }

    #[test]
    fn a_hand_resting_on_the_surface_touches_without_collision() {
        let contact = measure_at_depth(0.0);
        assert!(
            contact.max_penetration_mm < FACET_TOLERANCE_MM,
            "{contact:?}"
        );
        assert!(contact.min_distance_mm < FACET_TOLERANCE_MM, "{contact:?}");
        assert!(contact.touches() && !contact.is_collision());
    }

    /// The pruned search gives exactly what projecting every vertex gives.
    #[test]
    fn pruning_matches_projecting_every_vertex() {
        let hand = build_hand();
        let object = ball();
        for depth_m in [-0.05, -0.004, 0.002, 0.011] {
            let pose = RigidTransform::new(
                DQuat::from_rotation_z(1.1),
                build_sphere_centre(&hand, depth_m),
            );
            let (left, right) = hand.split_at(hand.len() / 3);
            let got = measure_frame(&object, &pose, &[left, right]).unwrap();
            let hits = object.project_points(&pose, &hand);
            let deepest = hits
                .iter()
                .filter(|h| h.is_inside)
                .map(|h| h.distance)
                .fold(0.0, f64::max);
            let any_inside = hits.iter().any(|h| h.is_inside);
            let nearest = hits
                .iter()
                .map(|h| h.distance)
                .fold(f64::INFINITY, f64::min);
            assert_eq!(got.max_penetration_mm, deepest * MM_PER_M);
            let expected = if any_inside { 0.0 } else { nearest * MM_PER_M };
            assert_eq!(got.min_distance_mm, expected);
        }
    }

    #[test]
    fn frames_are_measured_in_order_and_inputs_are_checked() {
        let hand = build_hand();
        let object = ball();
        let poses: Vec<RigidTransform> = [0.008, -0.02]
            .map(|d| RigidTransform::new(DQuat::IDENTITY, build_sphere_centre(&hand, d)))
            .to_vec();
        let (left, right) = hand.split_at(500);
        let frames = vec![[left, right]; 2];
        let got = measure_frames(&object, &poses, &frames).unwrap();
        assert!(got[0].is_collision() && !got[1].touches());
        assert!(matches!(
            measure_frames(&object, &poses[..1], &frames),
            Err(MetricsError::SizeMismatch { .. })
        ));
        let no_frames: [[&[DVec3]; 2]; 0] = [];
        assert!(matches!(
            measure_frames(&object, &[], &no_frames),
            Err(MetricsError::Empty { .. })
        ));
        assert!(matches!(
            measure_frame(&object, &poses[0], &[]),
            Err(MetricsError::Empty { .. })
        ));
        let bad = [DVec3::ZERO, DVec3::new(f64::NAN, 0.0, 0.0)];
        assert_eq!(
            measure_frame(&object, &poses[0], &[&bad]),
            Err(MetricsError::NonFinite {
                what: "hand vertices",
                index: 1
            })
        );
        let bad_pose = RigidTransform::new(DQuat::IDENTITY, DVec3::INFINITY);
        assert!(matches!(
            measure_frame(&object, &bad_pose, &[&hand]),
            Err(MetricsError::NonFinite { .. })
        ));
    }

    #[test]
    fn thresholds_are_the_papers_and_the_datasets() {
        assert_eq!(
            TOUCH_DISTANCE_MM,
            crate::data::CONTACT_THRESHOLD_M * MM_PER_M
        );
        assert_eq!(COLLISION_DEPTH_MM, 5.0);
        let at = |pen, dist| FrameContact {
            max_penetration_mm: pen,
            min_distance_mm: dist,
        };
        assert!(!at(5.0, 0.0).is_collision() && at(5.01, 0.0).is_collision());
        assert!(at(0.0, 5.0).touches() && !at(0.0, 5.01).touches());
        assert_eq!(at(1.0, 3.0).combined(at(2.0, 4.0)), at(2.0, 3.0));
    }
}
