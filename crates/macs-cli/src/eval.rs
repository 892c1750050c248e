//! `macs eval`: measure trained networks against the held-out split of a captured dataset,
//! in tables laid out like the paper's (each table's module says what it measures):
//!
//! - `traj` ([`crate::eval_traj`]): TrajDiff per mass, with and without mass (Table 4);
//! - `cascade` ([`crate::eval_cascade`]): the whole pipeline per mass;
//! - `variety` ([`crate::eval_variety`]): Table 1 and the mass probe;
//! - `plausibility` ([`crate::eval_plausibility`]): Table 2 and the fit's ablations;
//! - `hands` ([`crate::eval_hand_terms`]): Table 3, HandDiff without L_vel or L_acc;
//! - `timing` ([`crate::eval_timing`]): Table 5, RatioNet against interpolation.

use anyhow::Context;
use macs::SamplerChoice;
use macs::core::action::Action;
use macs::core::data::{Clip, Split};
use macs::core::diffusion::{DdimOptions, Sampler};
use macs::core::export::write_atomic;
use macs::core::metrics::{DiversityOptions, group_by_mass};
use macs::core::nets::MotionRequest;
use serde::Serialize;

use crate::args::{EvalArgs, SamplerArg, TableArg};
use crate::clips::load_clips;
use crate::eval_cascade::{self, CascadeRow};
use crate::eval_hand_terms::{self, HandTerms};
use crate::eval_plausibility::{self, PlausibilityRow};
use crate::eval_plots;
use crate::eval_timing::{self, TimingRow};
use crate::eval_traj::{self, TrajRow};
use crate::eval_variety::{self, VarietyReport, VarietySettings};

#[derive(Debug, Serialize)]
struct Report {
    data: String,
    weights: String,
    seed: u64,
    sampler: Sampler,
    samples_per_condition: usize,
    quick: bool,
    trajectories: Option<Vec<TrajRow>>,
    cascade: Option<Vec<CascadeRow>>,
    cascade_networks: Vec<String>,
    variety: Option<VarietyReport>,
    plausibility: Option<Vec<PlausibilityRow>>,
    hand_terms: Option<HandTerms>,
    timing: Option<Vec<TimingRow>>,
}

pub fn run(args: &EvalArgs) -> anyhow::Result<()> {
    let truth = load_clips(&args.data, |split| split != Split::Train, "held-out")?;
    let sampler = match args.sampler {
        SamplerArg::Ddpm => Sampler::default(),
        SamplerArg::Fast => Sampler::Ddim(DdimOptions::default()),
    };
    let choice = match args.sampler {
        SamplerArg::Ddpm => SamplerChoice::Ddpm,
        SamplerArg::Fast => SamplerChoice::Fast,
    };
    let samples = if args.quick { 1 } else { args.samples };
    let masses: Vec<f64> = group_by_mass(&truth, Clip::mass_kg)
        .into_iter()
        .map(|(mass, _)| mass)
        .collect();
    let wants = |table: TableArg| args.tables.contains(&table);
    let weights = &args.weights;

    let trajectories = wants(TableArg::Traj)
        .then(|| eval_traj::evaluate(&truth, &masses, weights, (samples, args.seed, sampler)))
        .transpose()?;
    if let Some(dir) = &args.plots {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let plot = |name: &str| args.plots.as_ref().map(|dir| dir.join(name));
    if let (Some((_, pools)), Some(path)) = (&trajectories, plot("accelerations.png")) {
        eval_plots::plot_accelerations(pools, &path)?;
    }
    let cascade = wants(TableArg::Cascade)
        .then(|| eval_cascade::evaluate(&truth, &masses, weights, (samples, args.seed, choice)))
        .transpose()?;
    if let Some(cascade) = &cascade {
        if let Some(path) = plot("contacts.png") {
            eval_plots::plot_contact_maps(&cascade.contact_maps, &cascade.right_hand, &path)?;
        }
        if let Some(path) = plot("frames.png") {
            eval_plots::plot_frames(&cascade.examples, &path)?;
        }
    }
    let variety = wants(TableArg::Variety)
        .then(|| {
            let settings = VarietySettings {
                weights,
                samples,
                seed: args.seed,
                sampler,
                options: diversity_options(args.quick),
            };
            eval_variety::evaluate(&truth, &masses, &settings)
        })
        .transpose()?;
    let plausibility = wants(TableArg::Plausibility)
        .then(|| eval_plausibility::evaluate(&masses, weights, (samples, args.seed, choice)))
        .transpose()?;
    let hand_terms = wants(TableArg::Hands)
        .then(|| eval_hand_terms::evaluate(&truth, &masses, weights, (samples, args.seed, sampler)))
        .transpose()?;
    let timing = wants(TableArg::Timing)
        .then(|| eval_timing::evaluate(&truth, &masses, weights))
        .transpose()?;
    let report = Report {
        data: args.data.display().to_string(),
        weights: weights.display().to_string(),
        seed: args.seed,
        sampler,
        samples_per_condition: samples,
        quick: args.quick,
        trajectories: trajectories.map(|(rows, _)| rows),
        cascade_networks: cascade
            .as_ref()
            .map_or_else(Vec::new, |c| c.sources.clone()),
        cascade: cascade.as_ref().map(|c| c.rows.clone()),
        variety,
        plausibility,
        hand_terms,
        timing,
    };
    let markdown = markdown(&report);
    print!("{markdown}");
    if let Some(path) = &args.out {
        write_atomic(path, markdown.as_bytes(), true)?;
    }
    if let Some(path) = &args.json {
        write_atomic(path, &serde_json::to_vec_pretty(&report)?, true)?;
    }
    Ok(())
}

/// Action2Motion's draw sizes, or small ones for `--quick` (a handful of motions).
fn diversity_options(quick: bool) -> DiversityOptions {
    if quick {
        DiversityOptions {
            diversity_pairs: 20,
            multimodality_pairs: 5,
            repeats: 5,
            ..DiversityOptions::default()
        }
    } else {
        DiversityOptions::default()
    }
}

fn markdown(report: &Report) -> String {
    let mut text = format!(
        "# Evaluation against held-out ground truth\n\nData `{}`, networks `{}` (missing ones are \
         the shipped), {} samples per mass and action, seed {}, sampler {:?}{}.\n",
        report.data,
        report.weights,
        report.samples_per_condition,
        report.seed,
        report.sampler,
        if report.quick { ", quick draws" } else { "" },
    );
    if let Some(rows) = &report.trajectories {
        text.push_str(&eval_traj::markdown(rows));
    }
    if let Some(rows) = &report.cascade {
        text.push_str(&eval_cascade::markdown(rows, &report.cascade_networks));
    }
    if let Some(variety) = &report.variety {
        text.push_str(&eval_variety::markdown(variety));
    }
    if let Some(rows) = &report.plausibility {
        text.push_str(&eval_plausibility::markdown(rows));
    }
    if let Some(table) = &report.hand_terms {
        text.push_str(&eval_hand_terms::markdown(table));
    }
    if let Some(rows) = &report.timing {
        text.push_str(&eval_timing::markdown(rows));
    }
    text
}

/// `samples` requests for every mass of `masses` and every action, mass-major.
pub fn condition_grid(masses: &[f64], samples: usize) -> Vec<MotionRequest> {
    masses
        .iter()
        .flat_map(|&mass_kg| {
            Action::ALL.into_iter().flat_map(move |action| {
                let request = MotionRequest {
                    mass_kg,
                    action: Some(action),
                };
                std::iter::repeat_n(request, samples)
            })
        })
        .collect()
}
