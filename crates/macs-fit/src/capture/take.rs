//! One take end to end: choreograph, plan the grasps, fit both hands to every frame, and
//! measure which vertices touch.

use glam::{DQuat, DVec3};
use macs_core::action::Action;
use macs_core::hand::HandModel;
use macs_core::object::{Object, SurfaceQuery};
use macs_core::rotation::RigidTransform;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::choreography::{Choreography, TakeStyle, choreograph};
use super::grasp::{GraspRequest, HandGrasp, fingertip_capacity_n, plan_grasp, support_from_load};
use super::hands::{blend, free_params, role_params};
use super::subject::Subject;
use super::timing::{TimingError, minimum_jerk};
use super::trajectory::{Support, integrate_rotation};
use crate::{FitConfig, FitError, FittedFrame, SequenceTargets, fit_sequence};
use macs_core::seed::derive_seed;

/// A hand vertex within this distance of the surface (or inside) touches: the paper's 5 mm.
pub const CONTACT_DISTANCE_M: f64 = 0.005;
/// Mass of the two hands that the tremor force also shakes, kg.
const HANDS_MASS_KG: f64 = 0.8;
/// How far the hands dip below the straight carrier path while the object flies, m.
const FLIGHT_DIP_M: f64 = 0.03;

/// How every clip of a capture is recorded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipSettings {
    /// Frames per clip.
    pub frames: usize,
    /// Frames per second.
    pub fps: f64,
    /// Radius of the sphere, m.
    pub radius_m: f64,
    /// How the hands are fitted.
    pub fit: FitConfig,
}

impl Default for ClipSettings {
    /// 120 frames at 30 fps of the 0.1 m sphere, fitted with the paper's weights.
    fn default() -> Self {
        Self {
            frames: 120,
            fps: 30.0,
            radius_m: 0.1,
            fit: FitConfig::default(),
        }
    }
}

/// Which take to capture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TakeSpec {
    /// The action performed.
    pub action: Action,
    /// The object's mass, kg.
    pub mass_kg: f64,
    /// Index of the take among those of the same subject, action and mass.
    pub take: u32,
    /// Seed of everything random in the take. Derive it without the mass (see
    /// [`take_seed`]) so that the masses of one take differ by physics alone.
    pub seed: u64,
}

/// The seed of take `take` of `subject` doing `action`, from the dataset's seed.
pub fn take_seed(dataset_seed: u64, subject: u32, action: Action, take: u32) -> u64 {
    derive_seed(
        dataset_seed,
        &[
            0x7a,
            u64::from(subject),
            action.index() as u64,
            u64::from(take),
        ],
    )
}

/// Why a take could not be captured.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CaptureError {
    /// The subject cannot perform it with this mass.
    #[error("subject {subject} cannot move this object: {source}")]
    Timing {
        /// The subject.
        subject: u32,
        /// Why.
        source: TimingError,
    },
    /// The fit refused its targets (a bug if it happens: the targets come from the model).
    #[error("fitting the hands failed: {0}")]
    Fit(#[from] FitError),
}

/// A captured take: the object's motion, the fitted hands and the measured contacts.
#[derive(Debug, Clone)]
pub struct CapturedTake {
    /// What was captured.
    pub spec: TakeSpec,
    /// Frames per second.
    pub fps: f64,
    /// The object's pose per frame.
    pub object_poses: Vec<RigidTransform>,
    /// Fitted hands per frame.
    pub frames: Vec<FittedFrame>,
    /// Per frame, per hand (left first), per vertex: within [`CONTACT_DISTANCE_M`] of the surface.
    pub contacts: Vec<[Vec<bool>; 2]>,
    /// Per frame: the object is airborne.
    pub in_flight: Vec<bool>,
    /// The grasp support variable `s` of the take.
    pub support: f64,
    /// The plan the take followed.
    pub choreography: Choreography,
    /// The planned grasps, left and right.
    pub grasps: [HandGrasp; 2],
}

/// What a take asks the fitter for, before fitting: the choreographed targets.
#[derive(Debug, Clone)]
pub struct TakePlan {
    /// Keypoint targets, contact requests and object poses of every frame.
    pub targets: SequenceTargets,
    /// Per frame: the object is airborne.
    pub in_flight: Vec<bool>,
    /// The grasp support variable `s` of the take.
    pub support: f64,
    /// The plan the take follows.
    pub choreography: Choreography,
    /// The planned grasps, left and right.
    pub grasps: [HandGrasp; 2],
}

/// Captures one take of `subject`, whose hands are `hands`, with `object` (a sphere of
/// `settings.radius_m`; the grasp plan assumes one): plans it, fits both hands to every frame
/// and measures which vertices touch.
pub fn capture_take(
    subject: &Subject,
    hands: &[HandModel; 2],
    object: &Object,
    spec: &TakeSpec,
    settings: &ClipSettings,
) -> Result<CapturedTake, CaptureError> {
    let plan = plan_take(subject, hands, spec, settings)?;
    let fitted = fit_sequence(hands, Some(object), &plan.targets, &settings.fit)?;
    let contacts = fitted
        .iter()
        .zip(&plan.targets.object_poses)
        .map(|(frame, pose)| [0, 1].map(|h| touching(object, pose, &frame.vertices[h])))
        .collect();
    Ok(CapturedTake {
        spec: *spec,
        fps: settings.fps,
        object_poses: plan.targets.object_poses,
        frames: fitted,
        contacts,
        in_flight: plan.in_flight,
        support: plan.support,
        choreography: plan.choreography,
        grasps: plan.grasps,
    })
}

/// Choreographs one take: the object's motion, the grasps from its load, and per frame the
/// hands' keypoint targets and contact requests.
pub fn plan_take(
    subject: &Subject,
    hands: &[HandModel; 2],
    spec: &TakeSpec,
    settings: &ClipSettings,
) -> Result<TakePlan, CaptureError> {
    let ClipSettings {
        frames,
        fps,
        radius_m,
        ..
    } = *settings;
    let style = TakeStyle::draw(subject, spec.seed);
    let clip_s = frames as f64 / fps;
    let choreography = choreograph(subject, spec.action, spec.mass_kg, &style, clip_s, fps)
        .map_err(|source| CaptureError::Timing {
            subject: subject.id,
            source,
        })?;
    let capacity = fingertip_capacity_n(
        subject.friction,
        subject.fingertip_force_n,
        choreography.grasp_hands,
    );
    let support = support_from_load(choreography.peak_load_n, capacity);
    let request = GraspRequest {
        support,
        light_elevation_rad: choreography.light_elevation_rad,
        yaw_rad: style.grasp_yaw_rad,
    };
    let grasps = [0, 1].map(|h| plan_grasp(&hands[h], radius_m, &request));
    let free = [0, 1].map(|h| free_params(hands[h].side(), choreography.start));

    let times: Vec<f64> = (0..frames).map(|i| i as f64 / fps).collect();
    let tremor = Tremor::draw(subject, spec, derive_seed(spec.seed, &[0x7e]));
    let rotations = integrate_rotation(DQuat::IDENTITY, &times, |t| {
        let state = choreography.trajectory.state(t);
        match choreography.flight_at(t) {
            Some(flight) => flight.spin,
            None => DVec3::Y.cross(state.velocity) * (style.roll_gain / radius_m),
        }
    });
    let mut targets = SequenceTargets::default();
    let mut in_flight = Vec::with_capacity(frames);
    for (&t, rotation) in times.iter().zip(rotations) {
        let state = choreography.trajectory.state(t);
        let flying = state.support == Support::Flight;
        let centre = if flying {
            state.position
        } else {
            state.position + tremor.offset(t)
        };
        let anchor = match choreography.flight_at(t) {
            Some(flight) => {
                let tau = (t - flight.start_s) / (flight.end_s - flight.start_s);
                flight.from.lerp(flight.to, minimum_jerk(tau).0)
                    - DVec3::Y * (FLIGHT_DIP_M * (std::f64::consts::PI * tau).sin())
            }
            None => centre,
        };
        let mut keypoints = [[DVec3::ZERO; macs_core::hand::KEYPOINT_COUNT]; 2];
        let mut probabilities: [Vec<f32>; 2] = Default::default();
        for h in 0..2 {
            let (previous, current, weight) = choreography.schedules[h].at(t);
            let from = role_params(previous, &grasps[h], anchor, &free[h]);
            let to = role_params(current, &grasps[h], anchor, &free[h]);
            let params = blend(&from, &to, weight);
            keypoints[h] = hands[h].pose(&params).skeleton().keypoints();
            let mut p = vec![0.0f32; hands[h].vertex_count()];
            if !flying && choreography.schedules[h].is_grasping(t) {
                for &v in &grasps[h].contacts {
                    p[v as usize] = 0.9;
                }
            }
            probabilities[h] = p;
        }
        targets.keypoints.push(keypoints);
        targets.contact_probabilities.push(probabilities);
        targets.object_poses.push(RigidTransform {
            rotation,
            translation: centre,
        });
        in_flight.push(flying);
    }
    Ok(TakePlan {
        targets,
        in_flight,
        support,
        choreography,
        grasps,
    })
}

/// Which of `vertices` lie within [`CONTACT_DISTANCE_M`] of the object's surface or inside it.
///
/// A bounded query answers most vertices ("a triangle within 5 mm?"); only the rest near the
/// object need the signed distance, to catch those sunk deeper than 5 mm.
pub fn touching(object: &Object, pose: &RigidTransform, vertices: &[DVec3]) -> Vec<bool> {
    let bounds = object.bounds_m();
    let reach = object.size_m() + CONTACT_DISTANCE_M;
    let surface = object.surface();
    vertices
        .iter()
        .map(|&x| {
            let local = pose.inverse_transform_point(x);
            bounds.distance_squared_to(local) <= CONTACT_DISTANCE_M * CONTACT_DISTANCE_M
                && local.distance_squared(object.centroid_m()) <= reach * reach
                && (surface.local_is_within(local, CONTACT_DISTANCE_M)
                    || surface.local_signed_distance(local) <= CONTACT_DISTANCE_M)
        })
        .collect()
}

/// Physiological tremor: a small force at 8–12 Hz shaking the object and hands, so its
/// displacement shrinks with the load it has to move.
struct Tremor {
    amplitude_m: f64,
    omega: f64,
    phases: [f64; 3],
}

impl Tremor {
    fn draw(subject: &Subject, spec: &TakeSpec, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let omega = std::f64::consts::TAU * subject.tremor_hz;
        Tremor {
            amplitude_m: subject.tremor_force_n / ((spec.mass_kg + HANDS_MASS_KG) * omega * omega),
            omega,
            phases: std::array::from_fn(|_| rng.random_range(0.0..std::f64::consts::TAU)),
        }
    }

    fn offset(&self, t: f64) -> DVec3 {
        let [a, b, c] = self.phases;
        DVec3::new(
            (self.omega * t + a).sin(),
            (0.93 * self.omega * t + b).sin(),
            (1.07 * self.omega * t + c).sin(),
        ) * self.amplitude_m
    }
}
