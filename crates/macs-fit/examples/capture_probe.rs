//! Captures one take per action and mass for one subject and prints what came out: timing,
//! peak speed and acceleration, support, contacts, penetration and fit cost. A quick look at
//! the capture's physics while tuning it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;
use std::time::Instant;

use macs_core::action::Action;
use macs_core::hand::{HandModel, HandTemplate, Side};
use macs_core::object::Object;
use macs_fit::capture::{ClipSettings, Subject, TakeSpec, capture_take, take_seed};
use macs_fit::{FitConfig, FrameDiagnostics};

fn main() {
    let subject = Subject::draw(0, 1);
    let mut config = FitConfig::default();
    if let Some(w) = std::env::var("PROBE_COLLISION")
        .ok()
        .and_then(|w| w.parse().ok())
    {
        config.weights.collision = w;
    }
    let template = Arc::new(HandTemplate::procedural());
    let hands =
        Side::BOTH.map(|s| HandModel::new(template.clone(), s, subject.hand_shape).unwrap());
    // `PROBE_ACTION=lift` limits the run to one action (for profiling).
    let only: Option<Action> = std::env::var("PROBE_ACTION")
        .ok()
        .and_then(|a| a.parse().ok());
    for action in Action::ALL
        .into_iter()
        .filter(|a| only.is_none_or(|o| o == *a))
    {
        for mass in [0.175, 2.0, 3.6, 3.9, 4.9] {
            let object = Object::sphere(0.1, mass).unwrap();
            let spec = TakeSpec {
                action,
                mass_kg: mass,
                take: 0,
                seed: take_seed(1, 0, action, 0),
            };
            let started = Instant::now();
            let take = capture_take(
                &subject,
                &hands,
                &object,
                &spec,
                &ClipSettings {
                    fit: config,
                    ..ClipSettings::default()
                },
            )
            .unwrap();
            let elapsed = started.elapsed();
            let p: Vec<_> = take.object_poses.iter().map(|p| p.translation).collect();
            let mut peak_v: f64 = 0.0;
            let mut peak_a: f64 = 0.0;
            for i in 1..p.len() - 1 {
                peak_v = peak_v.max(((p[i + 1] - p[i - 1]) * 15.0).length());
                if !take.in_flight[i] {
                    peak_a = peak_a.max(((p[i + 1] - 2.0 * p[i] + p[i - 1]) * 900.0).length());
                }
            }
            let range = p.iter().map(|x| x.distance(p[0])).fold(0.0, f64::max);
            let touching: usize = take
                .contacts
                .iter()
                .map(|c| c[0].iter().chain(&c[1]).filter(|b| **b).count())
                .sum();
            // The worst of both hands over `frames`, for one diagnostic.
            let worst = |frames: &[macs_fit::FittedFrame], of: fn(&FrameDiagnostics) -> f64| {
                frames
                    .iter()
                    .flat_map(|f| f.diagnostics.iter().map(of))
                    .fold(0.0, f64::max)
            };
            let pen = worst(&take.frames, |d| d.max_penetration_mm);
            let pen_late = worst(&take.frames[1..], |d| d.max_penetration_mm);
            let kp = worst(&take.frames, |d| d.keypoint_error_mm);
            let deep = take
                .frames
                .iter()
                .filter(|f| f.diagnostics.iter().any(|d| d.max_penetration_mm > 5.0))
                .count();
            let iters: usize = take
                .frames
                .iter()
                .map(|f| f.diagnostics[0].iterations + f.diagnostics[1].iterations)
                .sum();
            println!(
                "{action:>6} {mass:>5} kg: v {peak_v:.2} m/s a {peak_a:5.2} m/s² range {range:.3} m s {:.2} contacts/frame {:6.1} pen {pen:5.2} mm (after frame 0: {pen_late:5.2}, frames > 5 mm: {deep}) kp {kp:5.2} mm it/hand-frame {:.1} flight {} {:?}",
                take.support,
                touching as f64 / 120.0,
                iters as f64 / 240.0,
                take.in_flight.iter().filter(|f| **f).count(),
                elapsed
            );
        }
    }
}
