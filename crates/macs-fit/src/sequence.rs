//! Fitting a whole clip: both hands, every frame, warm-started from the frame before.

use glam::DVec3;
use macs_core::hand::{HandModel, HandParams, KEYPOINT_COUNT};
use macs_core::object::Object;
use macs_core::rotation::RigidTransform;

use crate::config::{FitConfig, PUSH_OUT_MARGIN_MM};
use crate::error::FitError;
use crate::frame::{FrameDiagnostics, FrameProblem, PALM_KEYPOINTS, PlacedObject, initial_params};
use crate::smoothing::{smooth_params, smooth_poses};

/// What a clip should look like: per-frame keypoint targets of both hands (left first), per-vertex
/// contact probabilities, and where the object is.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SequenceTargets {
    /// Keypoints per frame: `[left, right]`, MediaPipe order, metres.
    pub keypoints: Vec<[[DVec3; KEYPOINT_COUNT]; 2]>,
    /// Contact probability of every vertex per frame, `[left, right]`; empty for no contacts.
    pub contact_probabilities: Vec<[Vec<f32>; 2]>,
    /// The object's pose per frame; may be empty when no object is given.
    pub object_poses: Vec<RigidTransform>,
}

/// One frame of a fitted clip.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedFrame {
    /// Hand parameters, `[left, right]`.
    pub params: [HandParams; 2],
    /// Hand vertices in the world, `[left, right]`: the hand models posed by `params`.
    pub vertices: [Vec<DVec3>; 2],
    /// How each hand's fit went.
    pub diagnostics: [FrameDiagnostics; 2],
}

/// Fits both hands to every frame of a clip.
///
/// Each hand runs on its own thread (the two are independent); within a hand, frames run in
/// order so that every frame starts from the previous frame's solution — a hand moves little in
/// 1/30 s, so a warm start needs only a few iterations. A frame whose warm start ends far from
/// its keypoints (a fast throw, say) is refitted from a fresh palm alignment and the better
/// result kept. The result does not depend on the thread count. No global state: it can run on
/// a game's thread.
///
/// # Errors
///
/// [`FitError`] for a `config` that [`FitConfig::check`] refuses, targets that are empty,
/// not finite or of other lengths than the keypoints, or contacts without an object.
pub fn fit_sequence(
    hands: &[HandModel; 2],
    object: Option<&Object>,
    targets: &SequenceTargets,
    config: &FitConfig,
) -> Result<Vec<FittedFrame>, FitError> {
    config.check()?;
    validate(hands, object, targets)?;
    let (left, right) = rayon::join(
        || fit_hand(&hands[0], 0, object, targets, config),
        || fit_hand(&hands[1], 1, object, targets, config),
    );
    let frames = left
        .into_iter()
        .zip(right)
        .map(|((pl, dl), (pr, dr))| FittedFrame {
            vertices: [hands[0].pose(&pl).vertices(), hands[1].pose(&pr).vertices()],
            params: [pl, pr],
            diagnostics: [dl, dr],
        })
        .collect();
    Ok(frames)
}

/// The paper's temporal smoothing of a clip [`fit_sequence`] fitted to `targets`, for objects
/// other than the training spheres: the hands' parameters and the object's poses go through
/// one Gaussian of `sigma_frames` ([`smooth_params`], [`smooth_poses`]), the vertices are
/// skinned again, and every frame's diagnostics are measured again, on the smoothed hands
/// against the smoothed object. So a record's keypoint error and penetration describe the
/// hands it holds; `iterations` stays what the fit spent. Returns the smoothed object poses
/// (none when `targets` has none).
///
/// # Errors
///
/// [`FitError`] for what [`fit_sequence`] refuses, `frames` of another length than the
/// targets, or a `sigma_frames` that is not a positive number.
pub fn smooth_fitted(
    hands: &[HandModel; 2],
    object: Option<&Object>,
    targets: &SequenceTargets,
    frames: &mut [FittedFrame],
    sigma_frames: f64,
    config: &FitConfig,
) -> Result<Vec<RigidTransform>, FitError> {
    config.check()?;
    validate(hands, object, targets)?;
    if frames.len() != targets.keypoints.len() {
        return Err(FitError::FrameCountMismatch {
            what: "fitted frames",
            expected: targets.keypoints.len(),
            got: frames.len(),
        });
    }
    if !(sigma_frames.is_finite() && sigma_frames > 0.0) {
        return Err(FitError::InvalidConfig {
            setting: "smoothing sigma (frames)",
            value: sigma_frames,
            needs: "a positive number",
        });
    }
    let mut object_poses = targets.object_poses.clone();
    smooth_poses(&mut object_poses, sigma_frames);
    for (hand, model) in hands.iter().enumerate() {
        let mut smoothed: Vec<HandParams> = frames.iter().map(|f| f.params[hand]).collect();
        smooth_params(&mut smoothed, sigma_frames);
        for (index, frame) in frames.iter_mut().enumerate() {
            let params = &smoothed[index];
            let contacts = contacts_of(targets, index, hand, config);
            let problem = FrameProblem {
                model,
                targets: &targets.keypoints[index][hand],
                contacts: &contacts,
                object: object.map(|object| PlacedObject {
                    object,
                    pose: object_poses[index],
                }),
                previous: index.checked_sub(1).map(|i| &smoothed[i]),
                config,
            };
            let fitted = frame.diagnostics[hand];
            frame.diagnostics[hand] = FrameDiagnostics {
                iterations: fitted.iterations,
                converged: fitted.converged,
                ..problem.measure(params)
            };
            frame.params[hand] = *params;
            frame.vertices[hand] = model.pose(params).vertices();
        }
    }
    Ok(object_poses)
}

/// Past this mean keypoint error (mm) a warm-started frame is retried from a fresh alignment.
const RESTART_ERROR_MM: f64 = 15.0;

fn fit_hand(
    model: &HandModel,
    hand: usize,
    object: Option<&Object>,
    targets: &SequenceTargets,
    config: &FitConfig,
) -> Vec<(HandParams, FrameDiagnostics)> {
    let mut results: Vec<(HandParams, FrameDiagnostics)> =
        Vec::with_capacity(targets.keypoints.len());
    for (frame, keypoints) in targets.keypoints.iter().enumerate() {
        let frame_targets = &keypoints[hand];
        let contacts = contacts_of(targets, frame, hand, config);
        let previous = results.last().map(|(p, _)| *p);
        // Carry the previous solution along with the targets' palm: a hand that moves with a
        // carried object then starts where it will end, and needs only a confirming step.
        let start =
            previous.map(|p| follow_palm(&p, &targets.keypoints[frame - 1][hand], frame_targets));
        let problem = FrameProblem {
            model,
            targets: frame_targets,
            contacts: &contacts,
            object: object.map(|object| PlacedObject {
                object,
                pose: targets.object_poses[frame],
            }),
            previous: previous.as_ref(),
            config,
        };
        let fresh = || {
            problem.solve(
                initial_params(model, frame_targets),
                config.max_fresh_iterations,
            )
        };
        let result = match start {
            None => fresh(),
            Some(start) => {
                let warm = problem.solve(start, config.max_iterations);
                if warm.1.keypoint_error_mm > RESTART_ERROR_MM {
                    let retry = fresh();
                    // Both solves were paid for, whichever is kept.
                    let spent = warm.1.iterations + retry.1.iterations;
                    let (params, diagnostics) = if retry.1.cost < warm.1.cost {
                        retry
                    } else {
                        warm
                    };
                    (
                        params,
                        FrameDiagnostics {
                            iterations: spent,
                            ..diagnostics
                        },
                    )
                } else {
                    warm
                }
            }
        };
        results.push(push_out(&problem, result));
    }
    results
}

/// The vertices of `hand` that `targets` asks to touch the object in `frame`: those with a
/// contact probability above the threshold (none without probabilities).
fn contacts_of(
    targets: &SequenceTargets,
    frame: usize,
    hand: usize,
    config: &FitConfig,
) -> Vec<u32> {
    targets
        .contact_probabilities
        .get(frame)
        .map(|p| {
            p[hand]
                .iter()
                .enumerate()
                .filter(|(_, b)| **b > config.contact_threshold)
                .map(|(v, _)| v as u32)
                .collect()
        })
        .unwrap_or_default()
}

/// Re-solves the frame with ever stiffer collision while it stays deeper in the object than
/// [`FitConfig::penetration_tolerance_mm`]; each round starts from the best solution so far and
/// is kept only when it is shallower. A round gets a fresh frame's budget of cost evaluations:
/// with the stiff term the frame's budget ran out before the hand was out (on a generated
/// 0.175 kg pass, 184 of 240 hands stayed deeper than 0.05 mm, none with the fresh budget).
/// The diagnostics' cost is then that of the stiffer problem.
fn push_out(
    problem: &FrameProblem,
    fitted: (HandParams, FrameDiagnostics),
) -> (HandParams, FrameDiagnostics) {
    let config = problem.config;
    let Some(tolerance_mm) = config.penetration_tolerance_mm else {
        return fitted;
    };
    if problem.object.is_none() || config.weights.collision <= 0.0 {
        return fitted;
    }
    let mut best = fitted;
    let mut stiffer = FitConfig {
        collision_margin_mm: config.collision_margin_mm.max(PUSH_OUT_MARGIN_MM),
        ..*config
    };
    for _ in 0..3 {
        if best.1.max_penetration_mm <= tolerance_mm {
            break;
        }
        stiffer.weights.collision *= 10.0;
        let round = FrameProblem {
            config: &stiffer,
            ..*problem
        };
        let (params, diagnostics) = round.solve(best.0, config.max_fresh_iterations);
        if diagnostics.max_penetration_mm >= best.1.max_penetration_mm {
            // Not kept, but spent.
            best.1.iterations += diagnostics.iterations;
            break;
        }
        best = (
            params,
            FrameDiagnostics {
                iterations: best.1.iterations + diagnostics.iterations,
                ..diagnostics
            },
        );
    }
    best
}

/// `params` moved by the rigid motion that takes the palm keypoints of `from` onto those of `to`.
fn follow_palm(
    params: &HandParams,
    from: &[DVec3; KEYPOINT_COUNT],
    to: &[DVec3; KEYPOINT_COUNT],
) -> HandParams {
    let source: Vec<DVec3> = PALM_KEYPOINTS.iter().map(|&k| from[k]).collect();
    let target: Vec<DVec3> = PALM_KEYPOINTS.iter().map(|&k| to[k]).collect();
    match macs_core::rotation::procrustes(&source, &target) {
        Ok(motion) => HandParams {
            translation: motion.transform_point(params.translation),
            rotation: (motion.rotation * params.rotation).normalize(),
            pose: params.pose,
        },
        Err(_) => *params,
    }
}

/// What [`fit_sequence`] requires of the keypoints: at least one frame, every keypoint
/// finite. Public so that a caller with a costly stage before the fit (the pipeline's ConNet)
/// can refuse bad targets first.
///
/// # Errors
///
/// [`FitError::EmptySequence`] or [`FitError::NonFiniteKeypoint`].
pub fn check_keypoints(keypoints: &[[[DVec3; KEYPOINT_COUNT]; 2]]) -> Result<(), FitError> {
    if keypoints.is_empty() {
        return Err(FitError::EmptySequence);
    }
    for (frame, pair) in keypoints.iter().enumerate() {
        for (hand, keypoints) in pair.iter().enumerate() {
            if let Some(keypoint) = keypoints.iter().position(|k| !k.is_finite()) {
                return Err(FitError::NonFiniteKeypoint {
                    frame,
                    hand,
                    keypoint,
                });
            }
        }
    }
    Ok(())
}

/// What [`fit_sequence`] requires of each object pose: a finite translation and a unit
/// quaternion (to 1e-3, room for quaternions stored as f32 and renormalised, or not, by
/// callers). A quaternion of length 2 would scale the object fourfold under the hands.
///
/// # Errors
///
/// [`FitError::InvalidObjectPose`] naming the first frame that fails.
pub fn check_object_poses(object_poses: &[RigidTransform]) -> Result<(), FitError> {
    let rigid =
        |p: &RigidTransform| p.translation.is_finite() && (p.rotation.length() - 1.0).abs() <= 1e-3;
    match object_poses.iter().position(|p| !rigid(p)) {
        Some(frame) => Err(FitError::InvalidObjectPose { frame }),
        None => Ok(()),
    }
}

fn validate(
    hands: &[HandModel; 2],
    object: Option<&Object>,
    targets: &SequenceTargets,
) -> Result<(), FitError> {
    check_keypoints(&targets.keypoints)?;
    let frames = targets.keypoints.len();
    if !targets.contact_probabilities.is_empty() {
        if object.is_none() {
            return Err(FitError::ContactsWithoutObject);
        }
        if targets.contact_probabilities.len() != frames {
            return Err(FitError::FrameCountMismatch {
                what: "contact probabilities",
                expected: frames,
                got: targets.contact_probabilities.len(),
            });
        }
        for (frame, pair) in targets.contact_probabilities.iter().enumerate() {
            for (hand, probabilities) in pair.iter().enumerate() {
                let expected = hands[hand].vertex_count();
                if probabilities.len() != expected {
                    return Err(FitError::VertexCountMismatch {
                        frame,
                        hand,
                        expected,
                        got: probabilities.len(),
                    });
                }
                if probabilities.iter().any(|p| !p.is_finite()) {
                    return Err(FitError::NonFiniteProbability { frame, hand });
                }
            }
        }
    }
    if object.is_some() {
        if targets.object_poses.len() != frames {
            return Err(FitError::FrameCountMismatch {
                what: "object poses",
                expected: frames,
                got: targets.object_poses.len(),
            });
        }
        check_object_poses(&targets.object_poses)?;
    }
    Ok(())
}
