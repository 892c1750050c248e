//! The fit sweep of docs/fitting.md: the shipped cascade draws 18 clips per seed (0.175, 2 and
//! 4.9 kg, every action, DDPM), and the same keypoints are fitted once per setting of L_col.
//! Each setting prints a Markdown row: m_col, m_dist (pooled and at 0.175 kg), m_touch, the
//! mean keypoint error, the mean distance of the requested contacts to the surface, and the
//! fit's mean wall time per clip (`StageTimings::fit_s`: ConNet, which `Pipeline::complete`
//! runs again for every setting, is left out; the clips are fitted in parallel, one per core).
//!
//! `cargo run --release --example fit_sweep -- SEEDS COLLISION:MARGIN_MM[:TOLERANCE_MM] ...`
//!
//! COLLISION is λ_col, MARGIN_MM the collision margin, and TOLERANCE_MM, where given, the
//! depth past which the push-out's rounds solve a hand again (`FitConfig`); every other
//! setting is `FitConfig::non_penetrating`'s. docs/fitting.md's table is
//! `fit_sweep 3 0.8:0 0.8:0:0.05 16:2 16:2:0.05 16:2.5 16:3`.

use std::time::Instant;

use macs::core::action::Action;
use macs::core::metrics::{PlausibilityTally, counts_for_touch};
use macs::fit::{FitConfig, FitWeights};
use macs::{Motion, Pipeline, Request, SamplerChoice};
use rayon::prelude::*;

type Error = Box<dyn std::error::Error>;

/// The sweep's masses: both ends of the capture's range and one between.
const MASSES_KG: [f64; 3] = [0.175, 2.0, 4.9];

/// Seeds of the drawn clips start here, away from the tests' and the evaluation's.
const FIRST_SEED: u64 = 1000;

fn main() -> Result<(), Error> {
    let mut args = std::env::args().skip(1);
    let usage = "usage: fit_sweep SEEDS COLLISION:MARGIN_MM[:TOLERANCE_MM] ...";
    let seeds: u64 = args.next().ok_or(usage)?.parse()?;
    let settings: Vec<FitConfig> = args.map(|a| setting(&a)).collect::<Result<_, _>>()?;
    if settings.is_empty() {
        return Err(usage.into());
    }
    let pipeline = Pipeline::load_default()?;
    let requests: Vec<Request> = MASSES_KG
        .into_iter()
        .flat_map(|mass_kg| Action::ALL.into_iter().map(move |action| (mass_kg, action)))
        .flat_map(|(mass_kg, action)| {
            (FIRST_SEED..FIRST_SEED + seeds).map(move |seed| Request {
                seed,
                sampler: SamplerChoice::Ddpm,
                ..Request::new(mass_kg, action)
            })
        })
        .collect();
    let started = Instant::now();
    let drawn: Vec<Motion> = pipeline
        .synthesize_all(&requests)
        .into_iter()
        .collect::<Result<_, _>>()?;
    eprintln!(
        "{} clips drawn in {:.0} s",
        drawn.len(),
        started.elapsed().as_secs_f64()
    );
    println!(
        "| λ_col, margin, rounds | m_col % | m_dist mm | m_dist at 0.175 kg | m_touch % | \
         keypoint error mm | requested contacts' distance mm | fit s/clip |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for fit in settings {
        let refit = pipeline.clone().with_fit(fit)?;
        let fitted: Vec<Motion> = drawn
            .par_iter()
            .map(|m| refit.complete(&m.request, m.object_poses.clone(), m.keypoints.clone()))
            .collect::<Result<_, _>>()?;
        println!("{}", row(&fit, &fitted)?);
    }
    Ok(())
}

/// `COLLISION:MARGIN_MM[:TOLERANCE_MM]` as a variant of `FitConfig::non_penetrating`.
fn setting(text: &str) -> Result<FitConfig, Error> {
    let fields: Vec<f64> = text
        .split(':')
        .map(str::parse)
        .collect::<Result<_, _>>()
        .map_err(|e| format!("{text}: {e}"))?;
    let (collision, margin_mm, tolerance_mm) = match fields[..] {
        [c, m] => (c, m, None),
        [c, m, t] => (c, m, Some(t)),
        _ => return Err(format!("{text}: expected COLLISION:MARGIN_MM[:TOLERANCE_MM]").into()),
    };
    let base = FitConfig::non_penetrating();
    Ok(FitConfig {
        weights: FitWeights {
            collision,
            ..base.weights
        },
        collision_margin_mm: margin_mm,
        penetration_tolerance_mm: tolerance_mm,
        ..base
    })
}

/// One Markdown row of the sweep for the clips fitted with `fit`.
fn row(fit: &FitConfig, fitted: &[Motion]) -> Result<String, Error> {
    let mut pooled = PlausibilityTally::new();
    let mut lightest = PlausibilityTally::new();
    let (mut keypoint_mm, mut hands) = (0.0, 0usize);
    let (mut contact_mm, mut touching_hands) = (0.0, 0usize);
    for motion in fitted {
        let frames = motion.measured_contacts()?;
        let counts = counts_for_touch(motion.request.action);
        pooled.add_clip(&frames, counts);
        if motion.request.mass_kg == MASSES_KG[0] {
            lightest.add_clip(&frames, counts);
        }
        for hand in motion.diagnostics().flatten() {
            keypoint_mm += hand.keypoint_error_mm;
            hands += 1;
            // A hand with no requested contacts reports 0; it has no distance to average.
            if hand.contact_distance_mm > 0.0 {
                contact_mm += hand.contact_distance_mm;
                touching_hands += 1;
            }
        }
    }
    let (pooled, lightest) = (pooled.report()?, lightest.report()?);
    let rounds = fit
        .penetration_tolerance_mm
        .map_or_else(|| "none".to_owned(), |t| format!("to {t} mm"));
    Ok(format!(
        "| {}, {} mm, {rounds} | {:.2} | {:.3} | {:.3} | {:.2} | {:.2} | {:.2} | {:.2} |",
        fit.weights.collision,
        fit.collision_margin_mm,
        pooled.m_col_percent,
        pooled.m_dist_mm,
        lightest.m_dist_mm,
        pooled.m_touch_percent.unwrap_or(f64::NAN),
        keypoint_mm / hands.max(1) as f64,
        contact_mm / touching_hands.max(1) as f64,
        fitted.iter().map(|m| m.timings.fit_s).sum::<f64>() / fitted.len() as f64,
    ))
}
