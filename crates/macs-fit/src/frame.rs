//! One hand in one frame: the cost of Eq. 15 as normal equations, and its Levenberg–Marquardt
//! minimisation.

use glam::DVec3;
use macs_core::hand::{DOFS, FIRST_ANGLE, HandModel, HandParams, KEYPOINT_COUNT, PARAM_COUNT};
use macs_core::object::{Object, SurfaceQuery};
use macs_core::rotation::RigidTransform;

use crate::config::FitConfig;
use crate::normal_equations::{NormalEquations, ParamVector};

/// Squared millimetres per squared metre: distances enter the cost in mm (see [`crate::FitWeights`]).
const MM2_PER_M2: f64 = 1e6;

/// How one hand's fit of one frame went.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrameDiagnostics {
    /// Mean distance between the model's keypoints and the targets, in mm.
    pub keypoint_error_mm: f64,
    /// Deepest penetration of a hand vertex into the object, in mm (0 when none).
    pub max_penetration_mm: f64,
    /// Mean distance of the requested contact vertices to the surface, in mm (0 when none were
    /// requested).
    pub contact_distance_mm: f64,
    /// Solver iterations spent: cost evaluations of accepted and rejected steps, and damping
    /// raises after a singular system; a restart's and the push-out rounds' included.
    pub iterations: usize,
    /// Whether the solve stopped on its tolerance tests (a step that gained next to nothing,
    /// a model that predicts next to nothing, or nothing left to gain) rather than at its
    /// evaluation budget. The tests also end a solve stuck at a kink of the cost, where steps
    /// are rejected until the damped step predicts nothing: `true` means stopped, not
    /// optimal. The pipeline's warm budget is small (12), so a fast frame can end unconverged;
    /// its keypoint error says how far off it stayed.
    #[serde(default)]
    pub converged: bool,
    /// Final value of the cost of Eq. 15 (distances in mm).
    pub cost: f64,
}

/// The object as one frame sees it.
#[derive(Debug, Clone, Copy)]
pub struct PlacedObject<'a> {
    /// The object.
    pub object: &'a Object,
    /// Its pose in this frame.
    pub pose: RigidTransform,
}

/// Everything that defines one hand's problem in one frame.
#[derive(Debug, Clone, Copy)]
pub struct FrameProblem<'a> {
    /// The hand.
    pub model: &'a HandModel,
    /// Target keypoints (MediaPipe order, metres).
    pub targets: &'a [DVec3; KEYPOINT_COUNT],
    /// Vertices that should touch the object.
    pub contacts: &'a [u32],
    /// The object, if any.
    pub object: Option<PlacedObject<'a>>,
    /// The previous frame's solution, for the optional smoothness term.
    pub previous: Option<&'a HandParams>,
    /// Weights and solver settings.
    pub config: &'a FitConfig,
}

/// The cost at one parameter vector, with its normal equations and what the diagnostics need.
struct Evaluation {
    equations: NormalEquations,
    keypoint_error_mm: f64,
    max_penetration_mm: f64,
    contact_distance_mm: f64,
}

impl FrameProblem<'_> {
    /// Minimises the cost from `start` in at most `max_iterations` cost evaluations; never
    /// returns non-finite parameters.
    pub fn solve(
        &self,
        start: HandParams,
        max_iterations: usize,
    ) -> (HandParams, FrameDiagnostics) {
        let mut params = start;
        let mut current = self.evaluate(&params);
        let mut damping = self.config.initial_damping;
        let mut iterations = 1;
        let mut converged = current.equations.cost <= 0.0;
        while iterations < max_iterations && !converged {
            let Some(step) = bounded_step(&current.equations, &params, damping) else {
                damping *= 10.0;
                iterations += 1;
                continue;
            };
            // Converged when even the model sees nothing left to gain: at a kink of the cost (a
            // vertex changing its nearest triangle, or crossing the surface) every trial step
            // would otherwise be rejected until the damping gives up.
            if current.equations.predicted_decrease(&step)
                < self.config.relative_tolerance * current.equations.cost
            {
                converged = true;
                break;
            }
            if step.iter().any(|s| !s.is_finite()) {
                break;
            }
            let candidate = params.stepped(&step.into());
            let trial = self.evaluate(&candidate);
            iterations += 1;
            if trial.equations.cost < current.equations.cost {
                let decrease =
                    (current.equations.cost - trial.equations.cost) / current.equations.cost;
                params = candidate;
                current = trial;
                damping = (damping / 3.0).max(1e-9);
                if decrease < self.config.relative_tolerance || current.equations.cost <= 0.0 {
                    converged = true;
                    break;
                }
            } else {
                damping *= 4.0;
                if damping > 1e8 {
                    break;
                }
            }
        }
        let diagnostics = FrameDiagnostics {
            keypoint_error_mm: current.keypoint_error_mm,
            max_penetration_mm: current.max_penetration_mm,
            contact_distance_mm: current.contact_distance_mm,
            iterations,
            converged,
            cost: current.equations.cost,
        };
        (params, diagnostics)
    }

    /// The diagnostics of `params` as they are, no step taken (one cost evaluation, so
    /// `iterations` is 1 and `converged` says only whether the cost is 0).
    pub fn measure(&self, params: &HandParams) -> FrameDiagnostics {
        self.solve(*params, 1).1
    }

    fn evaluate(&self, params: &HandParams) -> Evaluation {
        let weights = &self.config.weights;
        let posed = self.model.pose(params);
        let skeleton = posed.skeleton();
        let mut equations = NormalEquations::default();

        // L_data (Eq. 16).
        let keypoints = skeleton.keypoints();
        let jacobians = skeleton.keypoint_jacobians();
        let mut keypoint_error_m = 0.0;
        for ((keypoint, target), jacobian) in keypoints.iter().zip(self.targets).zip(&jacobians) {
            let r = *keypoint - *target;
            keypoint_error_m += r.length();
            equations.add_point(weights.data * MM2_PER_M2, r, jacobian);
        }

        // L_prior (Eq. 19), and the optional smoothness tie to the previous frame.
        for (k, angle) in params.pose.angles().iter().enumerate() {
            equations.add_parameter(weights.prior, *angle, FIRST_ANGLE + k);
        }
        if let (Some(previous), true) = (self.previous, weights.smoothness > 0.0) {
            let moved = params.translation - previous.translation;
            // The relative turn's quaternion taken with w ≥ 0: the warm start never fixes the
            // sign, and glam reads a w < 0 quaternion as the long way round (a 2° turn as
            // 358°, a residual no step can reduce).
            let relative = params.rotation * previous.rotation.inverse();
            let turned = if relative.w < 0.0 {
                -relative
            } else {
                relative
            }
            .to_scaled_axis();
            for axis in 0..3 {
                equations.add_parameter(weights.smoothness * MM2_PER_M2, moved[axis], axis);
                equations.add_parameter(weights.smoothness, turned[axis], 3 + axis);
            }
            for (k, (a, b)) in params
                .pose
                .angles()
                .iter()
                .zip(previous.pose.angles())
                .enumerate()
            {
                equations.add_parameter(weights.smoothness, a - b, FIRST_ANGLE + k);
            }
        }

        let mut max_penetration_m: f64 = 0.0;
        let mut contact_distance_m = 0.0;
        if let Some(placed) = self.object {
            let surface = placed.object.surface();
            // L_touch (Eq. 17): requested contacts onto the surface, normals facing into it.
            for &v in self.contacts {
                let v = v as usize;
                let x = posed.vertex(v);
                let hit = surface.project_point(&placed.pose, x);
                contact_distance_m += hit.distance;
                let jacobian = posed.vertex_jacobian(v);
                equations.add_point(weights.touch * MM2_PER_M2, x - hit.point, &jacobian);
                if weights.touch_normal > 0.0 {
                    // |n + n̂|² = 2(1 + cos): half of it is the cosine term of Eq. 17.
                    let normal = posed.vertex_normal(v);
                    let normal_jacobian = posed.vertex_normal_jacobian(v);
                    equations.add_point(
                        0.5 * weights.touch * weights.touch_normal,
                        normal + hit.normal,
                        &normal_jacobian,
                    );
                }
            }
            // L_col (Eq. 18): every vertex inside the object back to the surface, or with a
            // collision margin to the surface moved that far out ([`FitConfig::
            // collision_margin_mm`]). A vertex farther than the margin outside the object's box
            // or its bounding sphere (in its frame) cannot be affected, which spares most
            // queries, and above all the slow ones far from the surface.
            let margin_m = 1e-3 * self.config.collision_margin_mm;
            let bounds = placed.object.bounds_m();
            let (centre, reach) = (
                placed.object.centroid_m(),
                placed.object.size_m() + margin_m,
            );
            for v in 0..self.model.vertex_count() {
                let x = posed.vertex(v);
                let local = placed.pose.inverse_transform_point(x);
                if bounds.distance_squared_to(local) > margin_m * margin_m
                    || local.distance_squared(centre) > reach * reach
                {
                    continue;
                }
                let hit = surface.project_local_point(local).transformed(&placed.pose);
                if hit.is_inside {
                    max_penetration_m = max_penetration_m.max(hit.distance);
                }
                if (hit.is_inside || hit.distance < margin_m) && weights.collision > 0.0 {
                    let jacobian = posed.vertex_jacobian(v);
                    equations.add_point(
                        weights.collision * MM2_PER_M2,
                        x - (hit.point + margin_m * hit.normal),
                        &jacobian,
                    );
                }
            }
        }
        let contact_count = self.contacts.len().max(1) as f64;
        Evaluation {
            equations,
            keypoint_error_mm: 1e3 * keypoint_error_m / KEYPOINT_COUNT as f64,
            max_penetration_mm: 1e3 * max_penetration_m,
            contact_distance_mm: if self.object.is_some() {
                1e3 * contact_distance_m / contact_count
            } else {
                0.0
            },
        }
    }
}

/// Within this of a limit (radians), an angle counts as sitting on it.
const AT_LIMIT_RAD: f64 = 1e-12;

/// The damped step with every angle held that sits on a limit the step would push it past.
///
/// Solving for all parameters and clamping afterwards stalls there: the other parameters' part
/// of the step assumes the blocked angle moved, the clamped candidate is often worse than where
/// the solver stands, and the damping climbs until the budget is spent. In generated clips
/// (2026-12-22) a hand-frame with an angle on its limit ended at the evaluation budget in 145
/// of 164 solves for a pass and in all 83 for a lift. Holding such angles makes the step the
/// minimiser over the others; it is repeated while the re-solved step pushes a further angle
/// out of its range.
fn bounded_step(
    equations: &NormalEquations,
    params: &HandParams,
    damping: f64,
) -> Option<ParamVector> {
    let mut held = [false; PARAM_COUNT];
    loop {
        let step = equations.damped_step_holding(damping, &held)?;
        let mut holds_more = false;
        for (k, (angle, dof)) in params.pose.angles().iter().zip(&DOFS).enumerate() {
            let i = FIRST_ANGLE + k;
            let pushed_out = (*angle <= dof.min_rad + AT_LIMIT_RAD && step[i] < 0.0)
                || (*angle >= dof.max_rad - AT_LIMIT_RAD && step[i] > 0.0);
            if pushed_out && !held[i] {
                held[i] = true;
                holds_more = true;
            }
        }
        if !holds_more {
            return Some(step);
        }
    }
}

/// Keypoints that move rigidly with the palm whatever the fingers do: the wrist, the thumb's
/// CMC and the four knuckles.
pub(crate) const PALM_KEYPOINTS: [usize; 6] = [0, 1, 5, 9, 13, 17];

/// A first guess for a frame without a previous solution: the rest hand placed by Procrustes on
/// the palm keypoints (wrist, thumb CMC and the four knuckles), which move rigidly with the hand
/// whatever the fingers do.
pub fn initial_params(model: &HandModel, targets: &[DVec3; KEYPOINT_COUNT]) -> HandParams {
    let rest = model.pose(&HandParams::default()).skeleton().keypoints();
    let source: Vec<DVec3> = PALM_KEYPOINTS.iter().map(|&k| rest[k]).collect();
    let target: Vec<DVec3> = PALM_KEYPOINTS.iter().map(|&k| targets[k]).collect();
    match macs_core::rotation::procrustes(&source, &target) {
        Ok(placement) => HandParams {
            translation: placement.translation,
            rotation: placement.rotation,
            ..HandParams::default()
        },
        Err(_) => HandParams {
            translation: targets[0],
            ..HandParams::default()
        },
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use glam::DQuat;

    use super::*;

    #[test]
    fn the_smoothness_term_reads_a_quaternion_and_its_negation_as_one_rotation() {
        let [_, model] = HandModel::procedural_pair().unwrap();
        let previous = HandParams {
            translation: DVec3::new(0.1, 1.1, -0.3),
            rotation: DQuat::from_rotation_x(0.4),
            ..HandParams::default()
        };
        let targets = model.pose(&previous).skeleton().keypoints();
        let mut config = FitConfig::default();
        config.weights.smoothness = 1.0;
        // The same hand turned 2° further, once stored with w > 0 and once with w < 0.
        let turned = HandParams {
            rotation: DQuat::from_rotation_y(2f64.to_radians()) * previous.rotation,
            ..previous
        };
        let negated = HandParams {
            rotation: -turned.rotation,
            ..turned
        };
        let cost = |params: &HandParams| {
            FrameProblem {
                model: &model,
                targets: &targets,
                contacts: &[],
                object: None,
                previous: Some(&previous),
                config: &config,
            }
            .measure(params)
            .cost
        };
        let (a, b) = (cost(&turned), cost(&negated));
        assert!((a - b).abs() <= 1e-9 * a, "{a} against {b}");
    }

    #[test]
    fn a_finger_pulled_past_its_limit_converges_on_the_limit_within_the_warm_budget() {
        let [_, model] = HandModel::procedural_pair().unwrap();
        let k = DOFS
            .iter()
            .position(|d| d.name == "index_pip_flexion")
            .unwrap();
        let with_angle = |angle: f64| {
            let mut angles = [0.3; macs_core::hand::DOF_COUNT];
            angles[k] = angle;
            HandParams {
                translation: DVec3::new(0.1, 1.1, -0.3),
                rotation: DQuat::from_rotation_x(0.4),
                pose: macs_core::hand::HandPose::clamped(angles),
            }
        };
        // Keypoints extrapolated past the limit: the finger's tip and joint where 0.3 rad more
        // flexion than the limit would put them, the rest of the hand where it is.
        let limit = with_angle(DOFS[k].max_rad);
        let short = with_angle(DOFS[k].max_rad - 0.3);
        let (at, below) = (
            model.pose(&limit).skeleton().keypoints(),
            model.pose(&short).skeleton().keypoints(),
        );
        let targets: [DVec3; KEYPOINT_COUNT] = std::array::from_fn(|i| 2.0 * at[i] - below[i]);
        // The warm start of a frame: on the limit, the hand 8 mm off.
        let start = HandParams {
            translation: limit.translation + DVec3::new(0.008, -0.004, 0.003),
            ..limit
        };
        let config = FitConfig::default();
        let problem = FrameProblem {
            model: &model,
            targets: &targets,
            contacts: &[],
            object: None,
            previous: None,
            config: &config,
        };
        let (best, reference) = problem.solve(start, 400);
        let (params, fitted) = problem.solve(start, config.max_iterations);
        assert_eq!(params.pose.angles()[k], DOFS[k].max_rad);
        assert_eq!(best.pose.angles()[k], DOFS[k].max_rad);
        assert!(
            fitted.iterations < config.max_iterations,
            "{} evaluations",
            fitted.iterations
        );
        assert!(fitted.converged && reference.converged);
        // Two evaluations are not enough from 8 mm off: the solve says it stopped short.
        let (_, cut_short) = problem.solve(start, 2);
        assert!(!cut_short.converged && cut_short.iterations == 2);
        assert!(
            fitted.cost <= 1.001 * reference.cost,
            "{} against {}",
            fitted.cost,
            reference.cost
        );
    }
}
