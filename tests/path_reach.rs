//! The drawn-path reach that warns, against the capture it was measured on: if the capture's
//! choreography changes, this says whether `TRUSTED_PATH_REACH_M` still means "further than
//! any training clip".
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use macs::core::hand::{HandModel, HandTemplate, Side};
use macs::fit::capture::{CaptureConfig, Subject, plan_take};
use macs::{TRUSTED_PATH_REACH_M, drawn_path_reach_m};
use rayon::prelude::*;

/// Every take of the default capture, planned (the object's motion is the plan's; only the
/// hands are fitted afterwards), held-out takes included.
#[test]
fn the_trusted_reach_is_the_widest_clip_of_the_default_capture() {
    let config = CaptureConfig::default();
    let template = Arc::new(HandTemplate::procedural());
    let subjects: Vec<(Subject, [HandModel; 2])> = config
        .subjects
        .iter()
        .map(|&id| {
            let subject = Subject::draw(id, config.seed);
            let hands = Side::BOTH
                .map(|side| HandModel::new(template.clone(), side, subject.hand_shape).unwrap());
            (subject, hands)
        })
        .collect();
    let jobs = config.jobs();
    let widest = jobs
        .par_iter()
        .map(|(id, spec)| {
            let (subject, hands) = &subjects[config.subjects.iter().position(|s| s == id).unwrap()];
            let plan = plan_take(subject, hands, spec, &config.clip).unwrap();
            let path: Vec<[f64; 3]> = (plan.targets.object_poses.iter())
                .map(|pose| pose.translation.to_array())
                .collect();
            drawn_path_reach_m(&path)
        })
        .reduce(|| 0.0, f64::max);
    assert_eq!(jobs.len(), 5592);
    // Beyond every clip, and by less than a centimetre, so that it warns where the data ends.
    assert!(
        widest <= TRUSTED_PATH_REACH_M && widest > TRUSTED_PATH_REACH_M - 0.01,
        "widest clip reaches {widest} m"
    );
}
