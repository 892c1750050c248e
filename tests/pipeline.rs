//! The whole cascade with the shipped weights: every action at a light and a heavy mass, and a
//! drawn path at both masses.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::ops::ControlFlow;
use std::sync::{Mutex, OnceLock};

use macs::core::action::Action;
use macs::core::glam::DVec3;
use macs::core::metrics::{PlausibilityTally, counts_for_touch};
use macs::core::rotation::RigidTransform;
use macs::fit::FitError;
use macs::{Motion, Pipeline, PipelineError, Request, Stage};

fn pipeline() -> &'static Pipeline {
    static PIPELINE: OnceLock<Pipeline> = OnceLock::new();
    PIPELINE.get_or_init(|| Pipeline::load_default().unwrap())
}

#[test]
fn a_pipeline_is_shared_across_threads() {
    fn shareable<T: Send + Sync>() {}
    shareable::<Pipeline>();
    shareable::<Motion>();
}

#[test]
fn an_observer_sees_every_stage_in_order_and_can_stop_before_any() {
    let request = Request::new(1.0, Action::Lift);
    let seen = Mutex::new(Vec::new());
    let motion = pipeline()
        .synthesize_observed(&request, &|stage| {
            seen.lock().unwrap().push(stage);
            ControlFlow::Continue(())
        })
        .unwrap();
    assert_eq!(*seen.lock().unwrap(), Stage::ALL);
    let plain = pipeline().synthesize(&request).unwrap();
    assert_eq!(
        motion.object_poses, plain.object_poses,
        "observing changes nothing"
    );

    for stop in Stage::ALL {
        let seen = Mutex::new(Vec::new());
        let result = pipeline().synthesize_observed(&request, &|stage| {
            seen.lock().unwrap().push(stage);
            if stage == stop {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        match result {
            Err(PipelineError::Cancelled { stage }) => assert_eq!(stage, stop),
            other => panic!("stopping at {stop} gave {:?}", other.map(|_| ())),
        }
        assert_eq!(*seen.lock().unwrap(), Stage::ALL[..=stop.index()]);
    }
}

#[test]
fn completing_a_synthesis_from_its_own_poses_and_keypoints_gives_the_same_hands() {
    let request = Request::new(3.6, Action::Move);
    let motion = pipeline().synthesize(&request).unwrap();
    let again = pipeline()
        .complete(
            &request,
            motion.object_poses.clone(),
            motion.keypoints.clone(),
        )
        .unwrap();
    assert_eq!(again.contacts, motion.contacts);
    let vertices =
        |m: &Motion| -> Vec<Vec<DVec3>> { m.hands.iter().map(|f| f.vertices[1].clone()).collect() };
    assert_eq!(vertices(&again), vertices(&motion));
    assert_eq!(again.timings.trajectory_s, 0.0);

    let short = motion.keypoints[..10].to_vec();
    let error = pipeline()
        .complete(&request, motion.object_poses.clone(), short)
        .unwrap_err();
    assert!(
        matches!(error, PipelineError::InvalidTrajectory { .. }),
        "{error}"
    );
    let mut stretched = motion.object_poses.clone();
    stretched[3].rotation *= 2.0;
    let error = pipeline()
        .complete(&request, stretched, motion.keypoints.clone())
        .unwrap_err();
    assert!(
        matches!(
            error,
            PipelineError::Fit(FitError::InvalidObjectPose { frame: 3 })
        ),
        "{error}"
    );
    let mut lost = motion.keypoints.clone();
    lost[5][1][8].x = f64::NAN;
    let error = pipeline()
        .complete(&request, motion.object_poses.clone(), lost)
        .unwrap_err();
    assert!(
        matches!(
            error,
            PipelineError::Fit(FitError::NonFiniteKeypoint {
                frame: 5,
                hand: 1,
                keypoint: 8
            })
        ),
        "{error}"
    );
    let heavy = Request::new(1e9, Action::Move);
    let error = pipeline()
        .complete(&heavy, motion.object_poses, motion.keypoints)
        .unwrap_err();
    assert!(
        matches!(error, PipelineError::MassOutOfRange { .. }),
        "{error}"
    );
}

#[test]
fn a_motion_in_a_games_world_coordinates_gets_the_contacts_it_gets_near_the_capture() {
    // A game completes its own physics track where its world has it: 20 m along x, 3 m down.
    let request = Request::new(2.0, Action::Pass);
    let motion = pipeline().synthesize(&request).unwrap();
    let by = DVec3::new(20.0, -3.0, 5.0);
    let poses = motion
        .object_poses
        .iter()
        .map(|p| RigidTransform::new(p.rotation, p.translation + by))
        .collect();
    let keypoints = motion
        .keypoints
        .iter()
        .map(|frame| frame.map(|hand| hand.map(|k| k + by)))
        .collect();
    let far = pipeline().complete(&request, poses, keypoints).unwrap();
    // ConNet sees the far track at the edge of its workspace, not where the near one is, so
    // the contacts differ a little: 90 % of the vertex-frames in contact are shared. Shown the
    // track where it is, the network lost half of them (34 % shared).
    let in_contact = |m: &Motion| -> Vec<bool> {
        m.contacts
            .iter()
            .flatten()
            .flatten()
            .map(|&p| p > 0.5)
            .collect()
    };
    let (near, far_contacts) = (in_contact(&motion), in_contact(&far));
    let pairs = || near.iter().zip(&far_contacts);
    let shared = pairs().filter(|(a, b)| **a && **b).count() as f64
        / pairs().filter(|(a, b)| **a || **b).count() as f64;
    assert!(shared > 0.8, "{shared}");
    for (frame, (a, b)) in far.hands.iter().zip(&motion.hands).enumerate() {
        for side in 0..2 {
            let offset = a.vertices[side][0] - b.vertices[side][0];
            assert!((offset - by).length() < 0.01, "frame {frame}: {offset}");
        }
    }
}

#[test]
fn every_action_at_a_light_and_a_heavy_mass_is_finite_in_contact_and_mass_ordered() {
    let masses = [0.2, 5.0];
    let requests: Vec<Request> = masses
        .iter()
        .flat_map(|&mass| {
            Action::ALL.into_iter().map(move |action| Request {
                seed: 11,
                ..Request::new(mass, action)
            })
        })
        .collect();
    let motions: Vec<Motion> = pipeline()
        .synthesize_all(&requests)
        .into_iter()
        .map(Result::unwrap)
        .collect();
    let mut peak = [0.0; 2];
    let mut plausibility = [PlausibilityTally::new(), PlausibilityTally::new()];
    for (request, motion) in requests.iter().zip(&motions) {
        let label = format!("{} kg {}", request.mass_kg, request.action);
        assert_eq!(motion.frame_count(), 120, "{label}");
        let finite = motion
            .object_poses
            .iter()
            .all(|p| p.translation.is_finite())
            && motion.hands.iter().all(|f| {
                f.vertices.iter().flatten().all(|v| v.is_finite())
                    && f.params.iter().all(|p| p.translation.is_finite())
            });
        assert!(finite, "{label}");
        let contacts = motion.measured_contacts().unwrap();
        let heavy = usize::from(request.mass_kg > 1.0);
        plausibility[heavy].add_clip(&contacts, counts_for_touch(request.action));
        if counts_for_touch(request.action) {
            let touching = contacts.iter().filter(|c| c.touches()).count();
            let share = touching as f64 / contacts.len() as f64;
            assert!(
                share > 0.8,
                "{label}: the hands touch the object in {share:.2} of the frames"
            );
        }
        peak[heavy] += motion.object_motion().unwrap().peak_held_acceleration_m_s2;
    }
    // The evaluation issue's Table 2 targets: no frame deeper than 5 mm in 97.84 % of them
    // (the paper's own row), a mean deepest penetration of at most 0.05 mm (the paper: 0.041),
    // held at each end of the mass range on its own: light objects move fast, and their
    // hands are the ones one solve of the fit left inside (FitConfig::non_penetrating).
    for (tally, mass_kg) in plausibility.iter().zip(masses) {
        let plausibility = tally.report().unwrap();
        eprintln!("{mass_kg} kg: {plausibility:?}");
        assert!(
            plausibility.m_col_percent >= 97.84 && plausibility.m_dist_mm <= 0.05,
            "{plausibility:?}"
        );
    }
    assert!(
        peak[1] < peak[0],
        "mean peak object acceleration: 0.2 kg {:.1}, 5 kg {:.1} m/s² (summed over actions)",
        peak[0],
        peak[1]
    );
}

/// A thrown light ball flies free of both hands, and they stay behind as it leaves, as in the
/// captured throws (the held-out throws' wrists go from 13 to 26 cm off the ball's centre on
/// average). HandDiff v4 kept both wrists within a centimetre of their grip all clip long: its
/// schedule never showed it the pure noise its sampling starts from (`HandDiffConfig`'s
/// `beta_schedule`).
#[test]
fn a_thrown_ball_flies_free_of_both_hands() {
    let motion = pipeline()
        .synthesize(&Request {
            seed: 11,
            ..Request::new(0.2, Action::Throw)
        })
        .unwrap();
    let free = motion
        .measured_contacts()
        .unwrap()
        .iter()
        .filter(|c| !c.touches())
        .count();
    assert!(
        free >= 5,
        "the ball is more than 5 mm from both hands in only {free} frames"
    );
    // The nearer wrist's distance from the ball's centre, per frame, m.
    let nearer: Vec<f64> = motion
        .keypoints
        .iter()
        .zip(&motion.object_poses)
        .map(|(hands, pose)| {
            let [left, right] = hands.map(|hand| hand[0].distance(pose.translation));
            left.min(right)
        })
        .collect();
    let farthest = nearer.iter().copied().fold(0.0, f64::max);
    assert!(
        farthest > nearer[0] + 0.05,
        "the nearer wrist starts {:.3} m off the centre and gets at most {farthest:.3} m off",
        nearer[0]
    );
}

#[test]
fn a_drawn_s_curve_keeps_its_path_and_takes_the_timing_of_its_mass() {
    // An S in the frontal plane, 40 cm wide, in front of the chest.
    let path: Vec<[f64; 3]> = (0..=40)
        .map(|i| {
            let s = f64::from(i) / 40.0;
            [
                0.4 * s - 0.2,
                1.1 + 0.08 * (2.0 * std::f64::consts::PI * s).sin(),
                -0.35,
            ]
        })
        .collect();
    let drawn = |mass_kg: f64| {
        let request = Request {
            trajectory: Some(path.clone()),
            seed: 3,
            ..Request::new(mass_kg, Action::Move)
        };
        pipeline().synthesize(&request).unwrap()
    };
    let (light, heavy) = (drawn(0.2), drawn(5.0));
    let distance_to_path = |p: DVec3| {
        path.windows(2)
            .map(|w| {
                let (a, b) = (DVec3::from(w[0]), DVec3::from(w[1]));
                let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                (a + (b - a) * t).distance(p)
            })
            .fold(f64::INFINITY, f64::min)
    };
    for motion in [&light, &heavy] {
        for pose in &motion.object_poses {
            assert!(
                distance_to_path(pose.translation) < 2e-3,
                "{:?}",
                pose.translation
            );
        }
        let end = motion.object_poses.last().unwrap().translation;
        assert!(
            end.distance(DVec3::from(path[40])) < 0.01,
            "ends at {end:?}"
        );
    }
    // Same path, other timing: the heavy object has covered less of it a third of the way in.
    let covered = |motion: &Motion| {
        motion.object_poses[..40]
            .windows(2)
            .map(|w| w[0].translation.distance(w[1].translation))
            .sum::<f64>()
    };
    assert!(
        covered(&heavy) < covered(&light),
        "after 40 frames: 5 kg {:.3} m, 0.2 kg {:.3} m",
        covered(&heavy),
        covered(&light)
    );
}

#[test]
fn a_drawn_path_moved_elsewhere_takes_its_hands_along() {
    let path = vec![[-0.1, 1.05, -0.35], [0.1, 1.15, -0.3]];
    let offset = DVec3::new(1.5, -0.4, 2.0);
    let moved: Vec<[f64; 3]> = path
        .iter()
        .map(|p| (DVec3::from(*p) + offset).to_array())
        .collect();
    let drawn = |trajectory: Vec<[f64; 3]>| {
        let request = Request {
            trajectory: Some(trajectory),
            seed: 8,
            ..Request::new(1.0, Action::Move)
        };
        pipeline().synthesize(&request).unwrap()
    };
    let (here, there) = (drawn(path), drawn(moved));
    for (a, b) in here.keypoints.iter().zip(&there.keypoints) {
        for (p, q) in a.iter().flatten().zip(b.iter().flatten()) {
            assert!((*q - *p - offset).length() < 1e-4, "{p:?} vs {q:?}");
        }
    }
}

#[test]
fn unseen_objects_from_shapes_and_mesh_files_are_held_and_smoothed() {
    use macs::ObjectShape;
    use macs::core::export::mesh_to_obj;
    use macs::core::object::Object;

    // A cylinder written out as OBJ and read back as a user's mesh.
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("can.obj");
    let can = Object::cylinder(0.07, 0.2, 1.0).unwrap();
    let obj = mesh_to_obj(can.mesh().positions(), can.mesh().triangles());
    std::fs::write(&mesh, obj).unwrap();
    let right = &pipeline().hand_models()[1];
    for object in [ObjectShape::Box, ObjectShape::Mesh(mesh)] {
        let request = Request {
            object: object.clone(),
            seed: 4,
            ..Request::new(1.5, Action::Lift)
        };
        let motion = pipeline().synthesize(&request).unwrap();
        let contacts = motion.measured_contacts().unwrap();
        let touching = contacts.iter().filter(|c| c.touches()).count();
        assert!(
            touching * 2 > contacts.len(),
            "{object:?}: {touching} touching frames"
        );
        // The paper's temporal smoothing for objects it was not trained on smooths the
        // parameters, and the stored meshes are still the model posed by them, so what a game
        // plays from the parameters is what was measured.
        let frame = &motion.hands[60];
        let posed = right.pose(&frame.params[1]);
        assert_eq!(frame.vertices[1], posed.vertices(), "{object:?}");
        // The diagnostics describe those smoothed hands against the smoothed object, not the
        // fit before smoothing: the keypoint error from the stored skeleton, the penetration
        // from the stored meshes and poses.
        let error_mm = 1e3
            * posed
                .skeleton()
                .keypoints()
                .iter()
                .zip(&motion.keypoints[60][1])
                .map(|(k, target)| k.distance(*target))
                .sum::<f64>()
            / macs::core::hand::KEYPOINT_COUNT as f64;
        let diagnostics = &frame.diagnostics;
        assert!(
            (diagnostics[1].keypoint_error_mm - error_mm).abs() < 1e-6,
            "{object:?}: {} against {error_mm} mm",
            diagnostics[1].keypoint_error_mm
        );
        for (frame, contact) in motion.hands.iter().zip(&contacts) {
            let deepest = frame.diagnostics[0]
                .max_penetration_mm
                .max(frame.diagnostics[1].max_penetration_mm);
            assert!(
                (deepest - contact.max_penetration_mm).abs() < 1e-6,
                "{object:?}: {deepest} against {} mm",
                contact.max_penetration_mm
            );
        }
        // And smoothed they are, the object with them: fitted against the smoothed poses
        // without smoothing, the hands come out elsewhere; and the smoothed object keeps the
        // hands on it (the lift is held in most frames, above).
        let targets = macs::fit::SequenceTargets {
            keypoints: motion.keypoints.clone(),
            contact_probabilities: motion.contacts.clone(),
            object_poses: motion.object_poses.clone(),
        };
        let fitted = macs::fit::fit_sequence(
            pipeline().hand_models(),
            Some(&motion.object),
            &targets,
            pipeline().fit_config(),
        )
        .unwrap();
        let moved = fitted[60].params[1]
            .translation
            .distance(frame.params[1].translation);
        assert!(moved > 1e-6, "{object:?}: no smoothing");
        // Poses a caller gives are kept as given: completing this motion again does not smooth
        // its object a second time.
        let again = pipeline()
            .complete(
                &request,
                motion.object_poses.clone(),
                motion.keypoints.clone(),
            )
            .unwrap();
        assert_eq!(again.object_poses, motion.object_poses, "{object:?}");
        assert_eq!(
            motion.object.name(),
            if matches!(object, ObjectShape::Box) {
                "cuboid"
            } else {
                "can"
            }
        );
    }
}

#[test]
fn fit_settings_the_fit_would_refuse_are_refused_when_given() {
    let bad = macs::fit::FitConfig {
        initial_damping: f64::NAN,
        ..macs::fit::FitConfig::default()
    };
    let error = pipeline().clone().with_fit(bad).unwrap_err();
    assert!(
        matches!(error, PipelineError::Fit(FitError::InvalidConfig { .. })),
        "{error}"
    );
    assert!(
        pipeline()
            .clone()
            .with_fit(macs::fit::FitConfig::default())
            .is_ok()
    );
}
