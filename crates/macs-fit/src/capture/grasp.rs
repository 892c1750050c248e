//! Grasps from load: where the hands go on a sphere, how far the fingers wrap, and which
//! vertices are asked to touch, all following from how much force the grasp must carry.
//!
//! Held from the sides, an object is carried by friction: each fingertip pressing with normal
//! force `f` supports at most `μ·f` tangentially. When the load `m·|a + g|` approaches what the
//! fingertips comfortably give, people move their hands under the object so that the palms carry
//! it by normal force. The continuous *support* variable `s ∈ [0, 1]` follows that load ratio:
//! at 0 the palms are on the sides, off the surface, and the thumb, index and middle fingertips
//! hold; at 1 the palms are under the object, on the surface, and all five digits wrap it.
//! Intermediate loads interpolate the placement, the palm gap and the number of digits.

use glam::{DMat3, DQuat, DVec3};
use macs_core::hand::{DOFS, Finger, HandModel, HandParams, HandPose, PosedSkeleton};

/// Support `s` for a load (N) against the friction capacity of the fingertips (N): smooth, 0 up
/// to 40 % of the capacity, 1 from 240 %.
pub fn support_from_load(load_n: f64, capacity_n: f64) -> f64 {
    smoothstep(load_n / capacity_n.max(1e-9), 0.4, 2.4 - 0.4)
}

/// 0 below `from`, 1 above `from + width`, the cubic `3x² − 2x³` in between.
fn smoothstep(value: f64, from: f64, width: f64) -> f64 {
    let x = ((value - from) / width).clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The tangential force the fingertips of `hands` hands comfortably hold by friction: four
/// digit pads per hand pressing with `fingertip_force_n` each.
pub fn fingertip_capacity_n(friction: f64, fingertip_force_n: f64, hands: usize) -> f64 {
    friction * fingertip_force_n * 4.0 * hands as f64
}

/// Where a hand goes relative to a sphere, in the sphere's centre frame (world-aligned).
#[derive(Debug, Clone, PartialEq)]
pub struct HandGrasp {
    /// Hand parameters with the translation relative to the sphere's centre.
    pub relative: HandParams,
    /// The same placement with the fingers open and the hand backed off, for letting go.
    pub open: HandParams,
    /// Vertices asked to touch the surface.
    pub contacts: Vec<u32>,
    /// The support variable it was planned for.
    pub support: f64,
}

/// How a grasp is to be placed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspRequest {
    /// Support variable `s`.
    pub support: f64,
    /// Elevation of the palm's contact direction at `s = 0`, rad (0: the side of the sphere,
    /// negative: below it).
    pub light_elevation_rad: f64,
    /// Extra turn of the placement about the vertical, rad (style variation).
    pub yaw_rad: f64,
}

/// Elevation of the palm direction when the palms carry the load.
const HEAVY_ELEVATION_RAD: f64 = -1.05;
/// Palm-to-surface gap at `s = 0`, m.
const LIGHT_PALM_GAP_M: f64 = 0.028;
/// Curl of a digit that does not hold.
const RELAXED_CURL: f64 = 0.25;
/// How far the pad of a fingertip lies from the fingertip joint's bone, m.
const PAD_DEPTH_M: f64 = 0.007;
/// How deep the planned hand may sink into the object before it is backed off, m.
const ALLOWED_PENETRATION_M: f64 = 0.001;
/// A vertex of the planned hand nearer than this to the surface, and facing it, is asked to touch;
/// loaded grasps ask for a wider patch, [`LOADED_CONTACT_REQUEST_M`] more at `s = 1`, so that the
/// fit presses the palm onto the object rather than leaving it where the thenar bulge stops it.
const CONTACT_REQUEST_M: f64 = 0.006;
const LOADED_CONTACT_REQUEST_M: f64 = 0.002;
/// Least distance between two requested contacts of one hand, m.
const CONTACT_SPACING_M: f64 = 0.007;

/// Plans the grasp of `model` on a sphere of `radius_m` centred at the origin.
pub fn plan_grasp(model: &HandModel, radius_m: f64, request: &GraspRequest) -> HandGrasp {
    let s = request.support.clamp(0.0, 1.0);
    let outward = match model.side() {
        macs_core::hand::Side::Left => -1.0,
        macs_core::hand::Side::Right => 1.0,
    };
    let elevation =
        request.light_elevation_rad + s * (HEAVY_ELEVATION_RAD - request.light_elevation_rad);
    let yaw = DQuat::from_rotation_y(outward * request.yaw_rad);
    // From the centre to the palm; the palm faces back along it.
    let palm_direction = yaw * DVec3::new(outward * elevation.cos(), elevation.sin(), 0.0);
    // Fingers forward (−Z), pitched up a little for side grips, orthogonal to the palm direction.
    let forward = yaw * (DVec3::NEG_Z + DVec3::Y * (0.35 * (1.0 - s)));
    let fingers = (forward - palm_direction * forward.dot(palm_direction)).normalize();
    let rotation = DQuat::from_mat3(&DMat3::from_cols(
        fingers.cross(palm_direction),
        fingers,
        palm_direction,
    ))
    .normalize();
    let palm_gap = (1.0 - s) * LIGHT_PALM_GAP_M;
    let palm_local = palm_point(model);
    let translation = palm_direction * (radius_m + palm_gap) - rotation * palm_local;
    let placed = HandParams {
        translation,
        rotation,
        pose: HandPose::REST,
    };
    // Thumb, index and middle always hold; the ring and then the pinky join as the load grows,
    // curling continuously from relaxed to touching so that contacts grow smoothly with mass.
    let joins = |from: f64| smoothstep(s, from, 0.35);
    let mut curls = Finger::ALL.map(|finger| {
        let weight = match finger {
            Finger::Ring => joins(0.15),
            Finger::Pinky => joins(0.45),
            _ => 1.0,
        };
        if weight > 0.0 {
            RELAXED_CURL + weight * (touching_curl(model, &placed, finger, radius_m) - RELAXED_CURL)
        } else {
            RELAXED_CURL
        }
    });
    let digit_of = vertex_digits(model);
    let mut relative = placed;
    // Flesh the bone check misses (thick proximal phalanges, the thenar bulge) can still sink
    // in: a digit that does uncurls a little, a palm that does backs the hand off.
    for _ in 0..12 {
        let mut pose = HandPose::REST;
        for (finger, curl) in Finger::ALL.into_iter().zip(curls) {
            apply_curl(&mut pose, finger, curl);
        }
        relative = HandParams {
            pose,
            ..placed_at(&relative)
        };
        let depths = penetration_by_digit(model, &relative, radius_m, &digit_of);
        if depths.iter().all(|d| *d <= ALLOWED_PENETRATION_M) {
            break;
        }
        for (curl, depth) in curls.iter_mut().zip(&depths[..5]) {
            if *depth > ALLOWED_PENETRATION_M {
                *curl = (*curl - 0.04).max(0.0);
            }
        }
        if depths[5] > ALLOWED_PENETRATION_M {
            relative.translation += palm_direction * (depths[5] - 0.5 * ALLOWED_PENETRATION_M);
        }
    }
    let contacts = requested_contacts(
        model,
        &relative,
        radius_m,
        CONTACT_REQUEST_M + s * LOADED_CONTACT_REQUEST_M,
    );
    let mut open_pose = HandPose::REST;
    for finger in Finger::ALL {
        apply_curl(&mut open_pose, finger, 0.1);
    }
    let open = HandParams {
        translation: relative.translation + palm_direction * 0.02 + DVec3::NEG_Y * 0.04,
        pose: open_pose,
        ..relative
    };
    HandGrasp {
        relative,
        open,
        contacts,
        support: s,
    }
}

/// The centre of the palm's palmar surface in the hand's rest frame (wrist at the origin).
fn palm_point(model: &HandModel) -> DVec3 {
    let rest = PosedSkeleton::new(model.rig(), &HandParams::default());
    let joints = rest.joint_positions();
    let knuckle = joints[macs_core::hand::Joint::MiddleFingerPhalanxProximal.index()];
    let centre = knuckle * 0.55;
    model
        .rest_vertices()
        .iter()
        .filter(|v| {
            let d = **v - centre;
            d.x * d.x + d.y * d.y < 0.012 * 0.012
        })
        .copied()
        .min_by(|a, b| a.z.total_cmp(&b.z))
        .unwrap_or(centre)
}

/// Sets the flexion of one digit to `curl` (0 straight … 1 fully curled) of its range.
fn apply_curl(pose: &mut HandPose, finger: Finger, curl: f64) {
    let c = curl.clamp(0.0, 1.0);
    let targets: &[(&str, f64)] = match finger {
        Finger::Thumb => &[
            ("thumb_cmc_flexion", 5.0 + 35.0 * c),
            ("thumb_cmc_abduction", 20.0 + 15.0 * c),
            ("thumb_cmc_roll", 10.0 + 25.0 * c),
            ("thumb_mcp_flexion", 40.0 * c),
            ("thumb_ip_flexion", 55.0 * c),
        ],
        Finger::Index => &[
            ("index_mcp_flexion", 75.0 * c),
            ("index_pip_flexion", 90.0 * c),
            ("index_dip_flexion", 55.0 * c),
        ],
        Finger::Middle => &[
            ("middle_mcp_flexion", 75.0 * c),
            ("middle_pip_flexion", 90.0 * c),
            ("middle_dip_flexion", 55.0 * c),
        ],
        Finger::Ring => &[
            ("ring_cmc_cupping", 6.0 * c),
            ("ring_mcp_flexion", 75.0 * c),
            ("ring_pip_flexion", 90.0 * c),
            ("ring_dip_flexion", 55.0 * c),
        ],
        Finger::Pinky => &[
            ("pinky_cmc_cupping", 10.0 * c),
            ("pinky_mcp_flexion", 75.0 * c),
            ("pinky_pip_flexion", 90.0 * c),
            ("pinky_dip_flexion", 55.0 * c),
        ],
    };
    for &(name, degrees) in targets {
        if let Some(k) = HandPose::index_of(name) {
            pose.set_angle_clamped(
                k,
                degrees.to_radians().clamp(DOFS[k].min_rad, DOFS[k].max_rad),
            );
        }
    }
}

/// The smallest curl at which any bone of the digit, with its flesh, reaches the sphere; the
/// closest approach when it never does. Checking every phalanx, not only the tip, keeps a
/// finger whose middle phalanx meets the ball first from curling into it.
fn touching_curl(model: &HandModel, placed: &HandParams, finger: Finger, radius_m: f64) -> f64 {
    const STEPS: usize = 50;
    let joints = finger.joints();
    let flesh = PAD_DEPTH_M * model.shape().size();
    let clearance = |curl: f64| {
        let mut pose = placed.pose;
        apply_curl(&mut pose, finger, curl);
        let skeleton = PosedSkeleton::new(model.rig(), &HandParams { pose, ..*placed });
        let positions = skeleton.joint_positions();
        joints[1..]
            .windows(2)
            .flat_map(|bone| {
                let (a, b) = (positions[bone[0].index()], positions[bone[1].index()]);
                [0.0, 0.25, 0.5, 0.75, 1.0].map(|w| a.lerp(b, w).length() - radius_m - flesh)
            })
            .fold(f64::INFINITY, f64::min)
    };
    let mut best = (f64::INFINITY, 0.0);
    for i in 0..=STEPS {
        let curl = i as f64 / STEPS as f64;
        let gap = clearance(curl);
        if gap <= 0.0 {
            return curl;
        }
        if gap < best.0 {
            best = (gap, curl);
        }
    }
    best.1
}

/// The placement (translation and rotation) of `params` with the rest pose.
fn placed_at(params: &HandParams) -> HandParams {
    HandParams {
        pose: HandPose::REST,
        ..*params
    }
}

/// For every vertex, the digit (index into [`Finger::ALL`]) whose bones carry most of it, or 5
/// for the palm.
fn vertex_digits(model: &HandModel) -> Vec<usize> {
    model
        .template()
        .weights()
        .iter()
        .map(|influences| {
            influences
                .iter()
                .max_by(|a, b| a.weight.total_cmp(&b.weight))
                .and_then(|i| {
                    let finger = i.joint.finger()?;
                    // A metacarpal is palm flesh, except the thumb's, which moves with the thumb.
                    let is_metacarpal = i.joint == finger.joints()[0];
                    (!is_metacarpal || finger == Finger::Thumb)
                        .then(|| Finger::ALL.iter().position(|f| *f == finger))
                        .flatten()
                })
                .unwrap_or(5)
        })
        .collect()
}

/// Deepest penetration into the sphere per digit (and the palm last), m.
fn penetration_by_digit(
    model: &HandModel,
    params: &HandParams,
    radius_m: f64,
    digit_of: &[usize],
) -> [f64; 6] {
    let mut depths = [0.0f64; 6];
    for (x, &digit) in model.pose(params).vertices().iter().zip(digit_of) {
        depths[digit] = depths[digit].max(radius_m - x.length());
    }
    depths
}

/// Vertices of the planned hand near the sphere and facing it, thinned to one per
/// [`CONTACT_SPACING_M`]: the touch term pulls a whole patch onto the surface through a sparse
/// set of its vertices as well as through all of them, at a fraction of the cost, and the
/// labels are measured on every vertex after the fit anyway.
fn requested_contacts(
    model: &HandModel,
    params: &HandParams,
    radius_m: f64,
    within_m: f64,
) -> Vec<u32> {
    let posed = model.pose(params);
    let mut candidates: Vec<(f64, usize, glam::DVec3)> = (0..model.vertex_count())
        .filter_map(|v| {
            let x = posed.vertex(v);
            let gap = x.length() - radius_m;
            (gap < within_m && posed.vertex_normal(v).dot(-x.normalize_or_zero()) > 0.3)
                .then_some((gap, v, x))
        })
        .collect();
    // Nearest first, so that the kept vertices are those that touch soonest.
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut kept: Vec<(usize, glam::DVec3)> = Vec::new();
    for (_, v, x) in candidates {
        if kept
            .iter()
            .all(|(_, k)| k.distance_squared(x) >= CONTACT_SPACING_M * CONTACT_SPACING_M)
        {
            kept.push((v, x));
        }
    }
    let mut contacts: Vec<u32> = kept.into_iter().map(|(v, _)| v as u32).collect();
    contacts.sort_unstable();
    contacts
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn support_grows_with_load() {
        let capacity = fingertip_capacity_n(0.65, 6.0, 2);
        assert_eq!(support_from_load(0.175 * 9.81, capacity), 0.0);
        let mut previous = 0.0;
        for mass in [2.0, 3.6, 3.9, 4.9] {
            let s = support_from_load(mass * 9.81, capacity);
            assert!(s > previous, "{mass} kg");
            previous = s;
        }
        // A static 4.9 kg ball is 1.5 times what the pads hold by friction: well on the way.
        assert!(previous > 0.5, "{previous}");
    }

    #[test]
    fn heavy_grasps_put_more_palm_and_more_digits_on_the_ball() {
        let hands = HandModel::procedural_pair().unwrap();
        for model in &hands {
            let plan = |s: f64| {
                plan_grasp(
                    model,
                    0.1,
                    &GraspRequest {
                        support: s,
                        light_elevation_rad: 0.0,
                        yaw_rad: 0.0,
                    },
                )
            };
            let light = plan(0.0);
            let heavy = plan(1.0);
            assert!(light.contacts.len() > 10, "{}", light.contacts.len());
            assert!(heavy.contacts.len() > 2 * light.contacts.len());
            // The heavy palm is under the ball, the light one beside it.
            let wrist = |g: &HandGrasp| g.relative.translation;
            assert!(wrist(&heavy).y < wrist(&light).y - 0.03);
            // Light: the palm centre stays off the surface; heavy: it is on it.
            let palm =
                |g: &HandGrasp| g.relative.translation + g.relative.rotation * palm_point(model);
            assert!(palm(&light).length() - 0.1 > 0.02);
            // Heavy: on it, up to the back-off that keeps the thenar bulge out (the fit then
            // presses the requested palm patch onto the ball).
            let heavy_gap = palm(&heavy).length() - 0.1;
            assert!((-0.001..0.008).contains(&heavy_gap), "{heavy_gap}");
        }
    }
}
