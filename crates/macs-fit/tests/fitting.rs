//! Scenario tests of the fitter: known poses recovered, contacts pulled onto a sphere, the
//! paper's ablations (Table 2) pointing the right way, and bad inputs refused.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use macs_core::glam::{DQuat, DVec3};
use macs_core::hand::{
    DOFS, Finger, HandModel, HandParams, HandPose, HandRegion, HandShape, HandTemplate,
    KEYPOINT_COUNT, Side,
};
use macs_core::mesh::TriMesh;
use macs_core::object::{Object, SurfaceQuery};
use macs_core::rotation::RigidTransform;
use macs_fit::capture::CONTACT_DISTANCE_M;
use macs_fit::{FitConfig, FitError, FittedFrame, SequenceTargets, fit_sequence, smooth_fitted};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn build_hands() -> [HandModel; 2] {
    let template = Arc::new(HandTemplate::procedural());
    Side::BOTH.map(|side| HandModel::new(template.clone(), side, HandShape::CANONICAL).unwrap())
}

fn random_pose(rng: &mut ChaCha8Rng) -> HandPose {
    // Anywhere in the central 80 % of every range: a valid pose, not only comfortable ones.
    HandPose::clamped(std::array::from_fn(|k| {
        let (lo, hi) = (DOFS[k].min_rad, DOFS[k].max_rad);
        let margin = 0.1 * (hi - lo);
        rng.random_range(lo + margin..hi - margin)
    }))
}

fn keypoints_of(model: &HandModel, params: &HandParams) -> [DVec3; KEYPOINT_COUNT] {
    model.pose(params).skeleton().keypoints()
}

#[test]
fn recovers_random_poses_from_their_keypoints() {
    let hands = build_hands();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let config = FitConfig {
        max_fresh_iterations: 60,
        ..FitConfig::default()
    };
    for trial in 0..6 {
        let truth: [HandParams; 2] = std::array::from_fn(|h| HandParams {
            translation: DVec3::new(if h == 0 { -0.2 } else { 0.2 }, 1.2, -0.3),
            rotation: DQuat::from_euler(
                macs_core::glam::EulerRot::XYZ,
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.5..1.5),
            ),
            pose: random_pose(&mut rng),
        });
        let targets = SequenceTargets {
            keypoints: vec![[0, 1].map(|h| keypoints_of(&hands[h], &truth[h]))],
            ..SequenceTargets::default()
        };
        let fitted = fit_sequence(&hands, None, &targets, &config).unwrap();
        for (h, truth) in truth.iter().enumerate() {
            let diagnostics = fitted[0].diagnostics[h];
            assert!(
                diagnostics.keypoint_error_mm < 2.0,
                "trial {trial} hand {h}: {diagnostics:?}"
            );
            for (k, dof) in DOFS.iter().enumerate() {
                let error_deg =
                    (fitted[0].params[h].pose.angle(k) - truth.pose.angle(k)).to_degrees();
                assert!(
                    error_deg.abs() < 5.0,
                    "trial {trial} hand {h} {}: off by {error_deg:.1}°",
                    dof.name
                );
            }
        }
    }
}

/// A right hand lying on the default 0.1 m sphere, its fingers curled to follow the ball, with
/// its palm and finger pads `gap_m` off the surface (negative: sunk in). Returns the hands, the
/// sphere, the targets (the hand's own keypoints) and the requested contact vertices.
struct PalmOnSphere {
    hands: [HandModel; 2],
    ball: Object,
    targets: SequenceTargets,
    contacts: Vec<u32>,
}

fn build_palm_on_sphere(gap_m: f64) -> PalmOnSphere {
    let hands = build_hands();
    let right = &hands[1];
    let ball = Object::sphere(0.1, 2.0).unwrap();
    let radius = 0.1;
    // Each of the four fingers flexes by its own fraction of a grip.
    const CURLED: [(Finger, &str); 4] = [
        (Finger::Index, "index_"),
        (Finger::Middle, "middle_"),
        (Finger::Ring, "ring_"),
        (Finger::Pinky, "pinky_"),
    ];
    let curl = |fractions: [f64; 4]| {
        let mut pose = HandPose::REST;
        for (k, dof) in DOFS.iter().enumerate() {
            let Some(finger) = CURLED.iter().position(|(_, p)| dof.name.starts_with(p)) else {
                continue;
            };
            let degrees = match dof.name {
                n if n.ends_with("mcp_flexion") => 35.0,
                n if n.ends_with("pip_flexion") => 35.0,
                n if n.ends_with("dip_flexion") => 15.0,
                _ => 0.0,
            };
            pose.set_angle_clamped(k, (fractions[finger] * degrees).to_radians());
        }
        HandParams {
            pose,
            ..HandParams::default()
        }
    };
    // The palm's centre on its palmar side, and the sphere below it; the curls leave the palm
    // where it is.
    let palm_centre = |vertices: &[DVec3]| {
        vertices
            .iter()
            .filter(|v| v.x.abs() < 0.02 && (0.04..0.06).contains(&v.y))
            .copied()
            .min_by(|a, b| a.z.total_cmp(&b.z))
            .unwrap()
    };
    let flat = right.pose(&curl([0.0; 4])).vertices();
    let mut centre = palm_centre(&flat) - DVec3::Z * (radius + gap_m);
    // Every vertex of the hand posed by `params`, with the finger (index into CURLED) it
    // belongs to: the one with the nearest joint past the knuckle, if any.
    let with_fingers = |params: &HandParams| -> Vec<(DVec3, Option<usize>)> {
        let posed = right.pose(params);
        let joints = posed.skeleton().joint_positions();
        posed
            .vertices()
            .into_iter()
            .map(|v| {
                let nearest = (0..joints.len())
                    .min_by(|a, b| joints[*a].distance(v).total_cmp(&joints[*b].distance(v)))
                    .unwrap();
                let finger = CURLED.iter().position(|(finger, _)| {
                    finger.joints()[2..].iter().any(|j| *j as usize == nearest)
                });
                (v, finger)
            })
            .collect()
    };
    // Lower the ball until no vertex of the flat hand's palm and thumb comes closer than the gap
    // (the palm is not flat; its heel reaches below the centre).
    let palm: Vec<DVec3> = with_fingers(&curl([0.0; 4]))
        .into_iter()
        .filter_map(|(v, finger)| finger.is_none().then_some(v))
        .collect();
    for _ in 0..3 {
        let pose = RigidTransform {
            translation: centre,
            ..RigidTransform::IDENTITY
        };
        let closest = palm
            .iter()
            .map(|v| ball.surface().signed_distance(&pose, *v))
            .fold(f64::INFINITY, f64::min);
        centre -= DVec3::Z * (gap_m - closest);
    }
    let object_pose = RigidTransform {
        translation: centre,
        ..RigidTransform::IDENTITY
    };
    let gap_of = |v: DVec3| ball.surface().signed_distance(&object_pose, v);
    // Curl each finger until its closest vertex is as far off the ball as the palm: the fingers
    // follow the ball, and nothing sinks in deeper than the palm.
    let mut fractions = [0.0; 4];
    for f in 0..CURLED.len() {
        let closest = |c: f64| {
            let mut trial = fractions;
            trial[f] = c;
            with_fingers(&curl(trial))
                .into_iter()
                .filter(|(_, finger)| *finger == Some(f))
                .map(|(v, _)| gap_of(v))
                .fold(f64::INFINITY, f64::min)
        };
        fractions[f] = (0..=40)
            .map(|i| {
                let c = i as f64 / 40.0;
                (c, (closest(c) - gap_m).abs())
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap()
            .0;
    }
    let params = curl(fractions);
    let posed = right.pose(&params);
    let vertices = posed.vertices();
    let closest = vertices
        .iter()
        .map(|v| gap_of(*v))
        .fold(f64::INFINITY, f64::min);
    // Contacts: what faces the ball and would lie within 1.5 mm of it were the hand moved in
    // until it touches. The set must be one the hand can put on the ball all at once: a flat
    // palm patch 3 cm wide already bulges 4.5 mm away from a 0.1 m sphere, so a looser band
    // would ask for the impossible.
    let contacts: Vec<u32> = (0..vertices.len())
        .filter(|&v| {
            let facing = posed
                .vertex_normal(v)
                .dot((centre - vertices[v]).normalize())
                > 0.8;
            facing && gap_of(vertices[v]) - closest < 0.0015
        })
        .map(|v| v as u32)
        .collect();
    let mut probabilities = vec![0.0f32; right.vertex_count()];
    for &v in &contacts {
        probabilities[v as usize] = 0.9;
    }
    // The left hand floats far away, with no contacts.
    let left_params = HandParams {
        translation: DVec3::new(-0.5, 0.0, 0.0),
        ..HandParams::default()
    };
    let targets = SequenceTargets {
        keypoints: vec![[
            keypoints_of(&hands[0], &left_params),
            keypoints_of(right, &params),
        ]],
        contact_probabilities: vec![[vec![0.0; hands[0].vertex_count()], probabilities]],
        object_poses: vec![object_pose],
    };
    PalmOnSphere {
        hands,
        ball,
        targets,
        contacts,
    }
}

impl PalmOnSphere {
    /// Fits the scene's clip with `config`.
    fn fit(&self, config: &FitConfig) -> Vec<FittedFrame> {
        fit_sequence(&self.hands, Some(&self.ball), &self.targets, config).unwrap()
    }
}

/// Distance of each requested contact to the surface, and the deepest penetration (m).
fn contact_and_penetration(scene: &PalmOnSphere, fitted: &FittedFrame) -> (Vec<f64>, f64) {
    let pose = scene.targets.object_poses[0];
    let vertices = &fitted.vertices[1];
    let distances = scene
        .contacts
        .iter()
        .map(|&v| {
            scene
                .ball
                .surface()
                .project_point(&pose, vertices[v as usize])
                .distance
        })
        .collect();
    let deepest = vertices
        .iter()
        .map(|v| -scene.ball.surface().signed_distance(&pose, *v))
        .fold(0.0, f64::max);
    (distances, deepest)
}

#[test]
fn requested_contacts_end_on_the_sphere_without_penetration() {
    // L_data and L_touch pull against each other: with the paper's weights (1 : 0.7) a contact
    // patch whose keypoints hold it g mm off ends about g·n_k/(n_k + 0.7·n_c) off (n_k keypoints,
    // n_c contacts of the same bone chain). Keypoints 2.5 mm off (or 3 mm sunk in) are what the
    // 2 mm target is met from; docs/fitting.md has the arithmetic. An earlier fixture curled
    // the pinky into the ball 5.7 mm deep and asked for contacts up to 4 mm off at once; no
    // weighting can satisfy both, so it now curls each finger to the palm's gap.
    for gap_m in [0.0025, -0.003] {
        let scene = build_palm_on_sphere(gap_m);
        let regions = HandRegion::of_vertices(scene.hands[1].template().weights());
        let count = |region| {
            scene
                .contacts
                .iter()
                .filter(|v| regions[**v as usize] == region)
                .count()
        };
        let (palm, pads) = (count(HandRegion::Palm), count(HandRegion::Fingertip));
        assert!(
            palm >= 5 && pads >= 4,
            "the fixture should request contacts on the palm and the finger pads, got {palm} and {pads}"
        );
        // The paper's fit may leave a little of the sunk hand inside; pushed out, none.
        for (name, config, depth_limit_m) in [
            ("paper", FitConfig::default(), 0.002),
            ("pushed out", FitConfig::pushed_out(), 0.00005),
        ] {
            let fitted = scene.fit(&config);
            let (distances, deepest) = contact_and_penetration(&scene, &fitted[0]);
            let worst = distances.iter().fold(0.0f64, |a, b| a.max(*b));
            let mean = distances.iter().sum::<f64>() / distances.len() as f64;
            eprintln!(
                "{name}, gap {gap_m}: {} contacts ({palm} palm, {pads} pads), mean {:.2} mm, worst {:.2} mm, {:?}",
                distances.len(),
                mean * 1e3,
                worst * 1e3,
                fitted[0].diagnostics[1]
            );
            assert!(
                worst < 0.002,
                "{name}, gap {gap_m}: a contact ends {:.2} mm off",
                worst * 1e3
            );
            assert!(
                deepest < depth_limit_m,
                "{name}, gap {gap_m}: penetration {:.3} mm",
                deepest * 1e3
            );
            assert!(fitted[0].diagnostics[1].keypoint_error_mm < 10.0);
        }
    }
}

#[test]
fn ablations_move_the_metrics_the_way_the_paper_reports() {
    let without = |touch: f64, collision: f64| {
        let mut config = FitConfig::default();
        config.weights.touch = touch;
        config.weights.collision = collision;
        config
    };
    // Without L_touch the hand stays where the keypoints put it: contacts stay off the surface.
    let scene = build_palm_on_sphere(0.004);
    let full = scene.fit(&FitConfig::default());
    let no_touch = scene.fit(&without(0.0, 0.8));
    let mean = |d: Vec<f64>| d.iter().sum::<f64>() / d.len() as f64;
    let (full_contact, _) = contact_and_penetration(&scene, &full[0]);
    let (ablated_contact, _) = contact_and_penetration(&scene, &no_touch[0]);
    assert!(
        mean(ablated_contact.clone()) > 2.0 * mean(full_contact.clone()),
        "contact distance {:.2} mm without L_touch vs {:.2} mm with",
        mean(ablated_contact) * 1e3,
        mean(full_contact) * 1e3
    );

    // The push-out moves some contacts off again, but L_touch still brings them closer.
    let pushed = scene.fit(&FitConfig::pushed_out());
    let pushed_no_touch = scene.fit(&FitConfig {
        weights: without(0.0, 0.8).weights,
        ..FitConfig::pushed_out()
    });
    let (pushed_contact, _) = contact_and_penetration(&scene, &pushed[0]);
    let (pushed_ablated, _) = contact_and_penetration(&scene, &pushed_no_touch[0]);
    assert!(mean(pushed_ablated) > 1.3 * mean(pushed_contact));

    // Without L_col a hand whose keypoints sink into the ball stays sunk in.
    let scene = build_palm_on_sphere(-0.004);
    let full = scene.fit(&FitConfig::default());
    let no_col = scene.fit(&without(0.0, 0.0));
    let with_col = scene.fit(&without(0.0, 0.8));
    let (_, full_depth) = contact_and_penetration(&scene, &full[0]);
    let (_, col_depth) = contact_and_penetration(&scene, &with_col[0]);
    let (_, ablated_depth) = contact_and_penetration(&scene, &no_col[0]);
    assert!(
        ablated_depth > 0.003,
        "without L_col the hand should stay sunk in: {ablated_depth}"
    );
    assert!(col_depth < 0.5 * ablated_depth && full_depth < 0.5 * ablated_depth);
}

#[test]
fn pushing_out_leaves_a_sunk_hand_within_its_tolerance() {
    let scene = build_palm_on_sphere(-0.006);
    let paper = scene.fit(&FitConfig::default());
    let pushed = scene.fit(&FitConfig::pushed_out());
    let (_, paper_depth) = contact_and_penetration(&scene, &paper[0]);
    let (_, depth) = contact_and_penetration(&scene, &pushed[0]);
    let diagnostics = pushed[0].diagnostics[1];
    eprintln!(
        "paper fit {:.3} mm deep, pushed out {:.3} mm; {diagnostics:?}",
        paper_depth * 1e3,
        depth * 1e3
    );
    // The premise: the squared penalty alone leaves this hand sunk in.
    assert!(paper_depth > 0.001, "paper fit {paper_depth} m deep");
    let tolerance_mm = FitConfig::pushed_out().penetration_tolerance_mm.unwrap();
    assert!(depth * 1e3 <= tolerance_mm + 1e-6, "{depth} m deep");
    // Aiming the rounds at a surface moved out by the collision margin puts the penalty's
    // balance outside the ball, not just shallower inside it (0.084 mm deep without the margin).
    assert!(depth * 1e3 < 0.01, "{depth} m deep despite the margin");
    assert!((diagnostics.max_penetration_mm - depth * 1e3).abs() < 1e-6);
    // Still the hand the keypoints asked for, a few millimetres away.
    assert!(diagnostics.keypoint_error_mm < 10.0, "{diagnostics:?}");
    assert!(diagnostics.iterations > paper[0].diagnostics[1].iterations);
}

#[test]
fn the_non_penetrating_fit_rests_a_sunk_hand_on_the_ball_in_one_solve() {
    let scene = build_palm_on_sphere(-0.006);
    let paper = scene.fit(&FitConfig::default());
    let resting = scene.fit(&FitConfig::non_penetrating());
    let pushed = scene.fit(&FitConfig::pushed_out());
    let (_, paper_depth) = contact_and_penetration(&scene, &paper[0]);
    let (contacts, depth) = contact_and_penetration(&scene, &resting[0]);
    let diagnostics = resting[0].diagnostics[1];
    let worst = contacts.iter().fold(0.0f64, |a, b| a.max(*b));
    eprintln!(
        "paper {:.3} mm deep, non-penetrating {:.3} mm, contacts worst {:.2} mm; {diagnostics:?}; pushed out {:?}",
        paper_depth * 1e3,
        depth * 1e3,
        worst * 1e3,
        pushed[0].diagnostics[1]
    );
    assert!(paper_depth > 0.001, "paper fit {paper_depth} m deep");
    // The paper's m_dist, 0.041 mm, is what a generated hand should stay within.
    assert!(depth < 0.041e-3, "{:.3} mm deep", depth * 1e3);
    // Resting on the ball, not hovering: every requested contact still counts as touching.
    assert!(
        worst < CONTACT_DISTANCE_M,
        "a contact ends {:.2} mm off",
        worst * 1e3
    );
    assert!(diagnostics.keypoint_error_mm < 10.0, "{diagnostics:?}");
    // One solve leaves this hand out already, so none of the push-out's extra rounds run.
    assert!(
        diagnostics.iterations < pushed[0].diagnostics[1].iterations,
        "{diagnostics:?}"
    );
}

/// A warm-started frame whose budget of cost evaluations runs out with the hand still inside
/// the object, as happens in fast, light generated clips: the pipeline's fit solves it again
/// with a fresh budget until it is out. Here the ball rises 8 mm into a hand that rested
/// 2.5 mm above it, while the keypoints stay put, and the warm budget is cut to two
/// evaluations so that one solve cannot get out.
#[test]
fn the_non_penetrating_fit_pushes_out_a_hand_that_one_solve_leaves_inside() {
    let scene = build_palm_on_sphere(0.0025);
    let mut targets = scene.targets.clone();
    let rested = targets.object_poses[0];
    targets.keypoints.push(targets.keypoints[0]);
    targets
        .contact_probabilities
        .push(targets.contact_probabilities[0].clone());
    targets.object_poses.push(RigidTransform {
        translation: rested.translation + DVec3::Z * 0.008,
        ..rested
    });
    let tight = FitConfig {
        max_iterations: 2,
        ..FitConfig::non_penetrating()
    };
    let fit = |config: FitConfig| {
        fit_sequence(&scene.hands, Some(&scene.ball), &targets, &config).unwrap()[1].diagnostics[1]
    };
    let one_solve = fit(FitConfig {
        penetration_tolerance_mm: None,
        ..tight
    });
    let pushed = fit(tight);
    eprintln!("one solve {one_solve:?}; pushed out {pushed:?}");
    let tolerance_mm = FitConfig::non_penetrating()
        .penetration_tolerance_mm
        .unwrap();
    assert!(
        one_solve.max_penetration_mm > 1.0,
        "the premise: one solve of two evaluations leaves the hand {:.3} mm deep",
        one_solve.max_penetration_mm
    );
    assert!(pushed.max_penetration_mm <= tolerance_mm, "{pushed:?}");
    // Out, yet still resting on the ball where the keypoints put it.
    assert!(
        pushed.contact_distance_mm < 1e3 * CONTACT_DISTANCE_M,
        "{pushed:?}"
    );
    assert!(pushed.keypoint_error_mm < 10.0, "{pushed:?}");
}

#[test]
fn bad_inputs_are_errors_and_the_solver_never_emits_nan() {
    let hands = build_hands();
    let config = FitConfig::default();
    let good = [0, 1].map(|h| keypoints_of(&hands[h], &HandParams::default()));

    assert!(matches!(
        fit_sequence(&hands, None, &SequenceTargets::default(), &config),
        Err(FitError::EmptySequence)
    ));
    let mut nan = good;
    nan[1][7].y = f64::NAN;
    let targets = SequenceTargets {
        keypoints: vec![good, nan],
        ..SequenceTargets::default()
    };
    assert!(matches!(
        fit_sequence(&hands, None, &targets, &config),
        Err(FitError::NonFiniteKeypoint {
            frame: 1,
            hand: 1,
            keypoint: 7
        })
    ));
    let ball = Object::sphere(0.1, 1.0).unwrap();
    let targets = SequenceTargets {
        keypoints: vec![good; 3],
        object_poses: vec![RigidTransform::IDENTITY; 2],
        ..SequenceTargets::default()
    };
    assert!(matches!(
        fit_sequence(&hands, Some(&ball), &targets, &config),
        Err(FitError::FrameCountMismatch {
            expected: 3,
            got: 2,
            ..
        })
    ));
    let targets = SequenceTargets {
        keypoints: vec![good],
        contact_probabilities: vec![[vec![0.0; 10], vec![0.0; 10]]],
        object_poses: vec![RigidTransform::IDENTITY],
    };
    assert!(matches!(
        fit_sequence(&hands, Some(&ball), &targets, &config),
        Err(FitError::VertexCountMismatch { .. })
    ));
    // Contacts with nothing to touch: L_touch used to be dropped without a word.
    let vertices = hands[0].vertex_count();
    let targets = SequenceTargets {
        keypoints: vec![good],
        contact_probabilities: vec![[vec![0.9; vertices], vec![0.0; vertices]]],
        object_poses: Vec::new(),
    };
    assert!(matches!(
        fit_sequence(&hands, None, &targets, &config),
        Err(FitError::ContactsWithoutObject)
    ));
    // Smoothing a fit needs the fit of these targets, frame for frame, and a width.
    let targets = SequenceTargets {
        keypoints: vec![good; 4],
        object_poses: vec![RigidTransform::IDENTITY; 4],
        ..SequenceTargets::default()
    };
    let mut fitted = fit_sequence(&hands, Some(&ball), &targets, &config).unwrap();
    for sigma in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            smooth_fitted(&hands, Some(&ball), &targets, &mut fitted, sigma, &config),
            Err(FitError::InvalidConfig { .. })
        ));
    }
    assert!(matches!(
        smooth_fitted(
            &hands,
            Some(&ball),
            &targets,
            &mut fitted[..3],
            3.0,
            &config
        ),
        Err(FitError::FrameCountMismatch {
            expected: 4,
            got: 3,
            ..
        })
    ));
    // A still clip stays still, and so does its object.
    let poses = smooth_fitted(&hands, Some(&ball), &targets, &mut fitted, 3.0, &config).unwrap();
    assert_eq!(poses, targets.object_poses);
    // A NaN weight made the cost NaN and returned the hands unfitted, without an error.
    let mut nan_weight = config;
    nan_weight.weights.touch = f64::NAN;
    let targets = SequenceTargets {
        keypoints: vec![good],
        ..SequenceTargets::default()
    };
    assert!(matches!(
        fit_sequence(&hands, None, &targets, &nan_weight),
        Err(FitError::InvalidConfig {
            setting: "weights.touch",
            ..
        })
    ));
    // A quaternion scaled by 2 (an engine's unnormalised data) would scale the ball by 4.
    let scaled = RigidTransform::new(DQuat::from_xyzw(0.0, 0.0, 0.0, 2.0), DVec3::ZERO);
    for pose in [
        scaled,
        RigidTransform::new(DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0), DVec3::ZERO),
    ] {
        let targets = SequenceTargets {
            keypoints: vec![good; 2],
            object_poses: vec![RigidTransform::IDENTITY, pose],
            ..SequenceTargets::default()
        };
        assert!(matches!(
            fit_sequence(&hands, Some(&ball), &targets, &config),
            Err(FitError::InvalidObjectPose { frame: 1 })
        ));
    }
    // A degenerate mesh never becomes an object to fit against.
    let flat = TriMesh::new(vec![DVec3::ZERO, DVec3::X, DVec3::X * 2.0], vec![[0, 1, 2]]);
    assert!(flat.is_err());

    // Absurd but finite targets: the solver stays finite.
    let far = [0, 1].map(|h| {
        let mut k = good[h];
        for (i, p) in k.iter_mut().enumerate() {
            *p += DVec3::new(1e3 * i as f64, -5e2, 1e4);
        }
        k
    });
    let targets = SequenceTargets {
        keypoints: vec![far; 2],
        ..SequenceTargets::default()
    };
    let fitted = fit_sequence(&hands, None, &targets, &config).unwrap();
    for frame in &fitted {
        for h in 0..2 {
            assert!(
                frame.params[h].translation.is_finite() && frame.params[h].rotation.is_finite()
            );
            assert!(frame.params[h].pose.angles().iter().all(|a| a.is_finite()));
            assert!(frame.vertices[h].iter().all(|v| v.is_finite()));
        }
    }
}
