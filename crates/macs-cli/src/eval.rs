//! `macs eval`: measure trained networks against the held-out split of a captured dataset,
//! in tables laid out like the paper's (each table's module says what it measures):
//!
//! - `traj` ([`crate::eval_traj`]): TrajDiff per mass, with and without mass (Table 4);
//! - `sweep` ([`crate::eval_sweep`]): TrajDiff's response over the whole trusted mass range;
//! - `cascade` ([`crate::eval_cascade`]): the whole pipeline per mass;
//! - `variety` ([`crate::eval_variety`]): Table 1;
//! - `probe` ([`crate::eval_probe`]): the mass probe, the user study's stand-in;
//! - `plausibility` ([`crate::eval_plausibility`]): Table 2 and the fit's ablations;
//! - `hands` ([`crate::eval_hand_terms`]): Table 3, HandDiff without L_vel or L_acc;
//! - `timing` ([`crate::eval_timing`]): Table 5, RatioNet against interpolation.

use std::path::Path;

use anyhow::Context;
use macs::SamplerChoice;
use macs::core::burn::tensor::Device;
use macs::core::data::{Clip, Split};
use macs::core::diffusion::{DdimOptions, GuidanceScale, Sampler};
use macs::core::export::{check_writable, write_atomic};
use macs::core::metrics::{DiversityOptions, group_by_mass};
use macs::core::nets::BaselineTarget::{Hands, Trajectory};
use macs::core::nets::{BaselineKind, baseline_network_name};
use serde::{Deserialize, Serialize};

use crate::args::{EvalArgs, SamplerArg, TableArg};
use crate::clips::{load_clips, load_clips_as};
use crate::eval_cascade::{self, CascadeRow};
use crate::eval_hand_terms::{self, HandTerms};
use crate::eval_motions::{OurMotions, load_pipeline};
use crate::eval_plausibility::{self, PlausibilityRow};
use crate::eval_plots;
use crate::eval_probe::{self, MassProbe};
use crate::eval_sweep::{self, SweepRow};
use crate::eval_targets::{self, Target};
use crate::eval_timing::{self, TimingRow};
use crate::eval_traj::{self, TrainingTrack, TrajRow};
use crate::eval_variety::{self, Judges, VarietyReport, VarietySettings};
use crate::network_files::read_network;

#[derive(Debug, Serialize, Deserialize)]
struct Report {
    data: String,
    weights: String,
    seed: u64,
    sampler: Sampler,
    samples_per_condition: usize,
    quick: bool,
    trajectories: Option<Vec<TrajRow>>,
    /// `None` in reports from before the sweep existed, as for a table not asked for.
    #[serde(default)]
    sweep: Option<Vec<SweepRow>>,
    cascade: Option<Vec<CascadeRow>>,
    cascade_networks: Vec<String>,
    variety: Option<VarietyReport>,
    /// Read from `variety.probe` in reports from before the probe was its own table.
    #[serde(default)]
    probe: Option<MassProbe>,
    plausibility: Option<Vec<PlausibilityRow>>,
    hand_terms: Option<HandTerms>,
    timing: Option<Vec<TimingRow>>,
    /// What the tables say against the targets; checked again, not read, when a
    /// report is rendered from its JSON (so reports from before the checks render too).
    #[serde(default, skip_deserializing)]
    targets: Vec<Target>,
}

pub fn run(args: &EvalArgs) -> anyhow::Result<()> {
    check_outputs(args)?;
    if let Some(path) = &args.from_json {
        let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        let not_a_report = || format!("{} is not a `macs eval --json` report", path.display());
        let mut json: serde_json::Value =
            serde_json::from_slice(&bytes).with_context(not_a_report)?;
        if json["probe"].is_null()
            && let Some(probe) = json["variety"].get("probe").cloned()
        {
            json["probe"] = probe;
        }
        let mut report: Report = serde_json::from_value(json).with_context(not_a_report)?;
        report.targets = targets_of(&report);
        return publish(&report, args);
    }
    let (Some(data), Some(weights)) = (&args.data, &args.weights) else {
        anyhow::bail!("--data and --weights are needed unless --from-json is given");
    };
    if args.samples == 0 && !args.quick {
        anyhow::bail!("--samples must be at least 1");
    }
    // A mistyped folder would otherwise evaluate the shipped networks under its name.
    if !weights.is_dir() {
        anyhow::bail!("--weights {}: no such directory", weights.display());
    }
    let wants = |table: TableArg| args.tables.contains(&table);
    check_networks(weights, &wants)?;
    let truth = load_clips(data, |split| split != Split::Train, "held-out")?;
    let sampler = match args.sampler {
        SamplerArg::Ddpm => Sampler::default(),
        SamplerArg::Fast => Sampler::Ddim(DdimOptions::default()),
    };
    let choice = match args.sampler {
        SamplerArg::Ddpm => SamplerChoice::Ddpm,
        SamplerArg::Fast => SamplerChoice::Fast,
    };
    let samples = if args.quick { 1 } else { args.samples };
    let guidance = args
        .mass_guidance
        .map(GuidanceScale::new)
        .transpose()
        .context("--mass-guidance")?;
    let masses: Vec<f64> = group_by_mass(&truth, Clip::mass_kg)
        .into_iter()
        .map(|(mass, _)| mass)
        .collect();
    let judges = (wants(TableArg::Variety) || wants(TableArg::Probe))
        .then(|| Judges::load(weights, &Device::flex()))
        .transpose()?;

    let ours = timed(
        "synthesizing our motions",
        [
            TableArg::Traj,
            TableArg::Cascade,
            TableArg::Variety,
            TableArg::Plausibility,
            TableArg::Hands,
        ]
        .into_iter()
        .any(wants)
        .then_some(()),
        |()| {
            let networks = (weights.as_path(), guidance);
            OurMotions::synthesize(networks, &masses, (samples, args.seed, choice))
        },
    )?;
    let ours = ours.as_ref();
    let ours_for = |table: TableArg| ours.filter(|_| wants(table));
    let trajectories = timed("Table 4", ours_for(TableArg::Traj), |ours| {
        let training = load_clips_as(
            data,
            |split| split == Split::Train,
            "training",
            TrainingTrack::of,
        )?
        .into_iter()
        .collect::<anyhow::Result<Vec<_>>>()?;
        eval_traj::evaluate((&truth, &training), &masses, ours, (args.seed, sampler))
    })?;
    // The sweep and the probe need only the networks: loaded once, unless the synthesis has them.
    let loaded = (ours.is_none() && (wants(TableArg::Sweep) || wants(TableArg::Probe)))
        .then(|| load_pipeline(weights, guidance).map(|(pipeline, _)| pipeline))
        .transpose()?;
    let pipeline = ours.map(|ours| &ours.pipeline).or(loaded.as_ref());
    let sweep_pipeline = pipeline.filter(|_| wants(TableArg::Sweep));
    let sweep = timed("mass sweep", sweep_pipeline, |pipeline| {
        let clip_shape = (
            truth.first().map_or(120, Clip::frames),
            truth.first().map_or(30.0, Clip::fps),
        );
        eval_sweep::evaluate(
            pipeline.trajectory_generator(),
            samples,
            clip_shape,
            (args.seed, sampler),
        )
    })?;
    if let Some(dir) = &args.plots {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        // A run that draws fewer figures must not leave an earlier run's beside its own.
        for name in PLOTS {
            let path = dir.join(name);
            if path.exists() {
                std::fs::remove_file(&path)
                    .with_context(|| format!("removing {}", path.display()))?;
            }
        }
    }
    let plot = |name: &str| args.plots.as_ref().map(|dir| dir.join(name));
    if let (Some((_, pools)), Some(path)) = (&trajectories, plot("accelerations.png")) {
        eval_plots::plot_accelerations(pools, &path)?;
    }
    let cascade = ours_for(TableArg::Cascade)
        .map(|ours| eval_cascade::evaluate(&truth, &masses, ours))
        .transpose()?;
    if let Some(cascade) = &cascade {
        if let Some(path) = plot("contacts.png") {
            eval_plots::plot_contact_maps(&cascade.contact_maps, &cascade.right_hand, &path)?;
        }
        if let Some(path) = plot("frames.png") {
            eval_plots::plot_frames(&cascade.examples, &path)?;
        }
    }
    let variety = timed(
        "Table 1",
        ours_for(TableArg::Variety).zip(judges.as_ref()),
        |(ours, judges)| {
            let settings = VarietySettings {
                weights,
                judges,
                seed: args.seed,
                options: diversity_options(args.quick),
            };
            // The training clips at the held-out masses only, so that both see the same masses.
            let at_held_out_mass = |clip: Clip| masses.contains(&clip.mass_kg()).then_some(clip);
            let training: Vec<Clip> = load_clips_as(
                data,
                |split| split == Split::Train,
                "training",
                at_held_out_mass,
            )?
            .into_iter()
            .flatten()
            .collect();
            eval_variety::evaluate((&truth, &training), ours, &settings)
        },
    )?;
    let probe = timed(
        "the mass probe",
        pipeline
            .filter(|_| wants(TableArg::Probe))
            .zip(judges.as_ref()),
        |(pipeline, judges)| {
            eval_probe::evaluate(judges, pipeline, &truth, (samples, args.seed, sampler))
        },
    )?;
    let plausibility = timed("Table 2", ours_for(TableArg::Plausibility), |ours| {
        eval_plausibility::evaluate(ours, weights, args.seed)
    })?;
    let hand_terms = timed("Table 3", ours_for(TableArg::Hands), |ours| {
        eval_hand_terms::evaluate(&truth, &masses, ours, weights, (args.seed, sampler))
    })?;
    let timing = timed("Table 5", wants(TableArg::Timing).then_some(()), |()| {
        eval_timing::evaluate(&truth, &masses, weights)
    })?;
    let mut report = Report {
        data: data.display().to_string(),
        weights: weights.display().to_string(),
        seed: args.seed,
        sampler,
        samples_per_condition: samples,
        quick: args.quick,
        trajectories: trajectories.map(|(rows, _)| rows),
        sweep,
        cascade_networks: ours.map_or_else(Vec::new, |o| o.sources.clone()),
        cascade: cascade.as_ref().map(|c| c.rows.clone()),
        variety,
        probe,
        plausibility,
        hand_terms,
        timing,
        targets: Vec::new(),
    };
    report.targets = targets_of(&report);
    publish(&report, args)
}

/// The targets the report's tables decide.
fn targets_of(report: &Report) -> Vec<Target> {
    eval_targets::check(eval_targets::Tables {
        trajectories: report.trajectories.as_deref(),
        sweep: report.sweep.as_deref(),
        variety: report.variety.as_ref(),
        probe: report.probe.as_ref(),
        plausibility: report.plausibility.as_deref(),
        hand_terms: report.hand_terms.as_ref(),
        timing: report.timing.as_deref(),
    })
}

/// Prints the report's Markdown, and writes the JSON and it where asked: the JSON first, the
/// measurement itself, from which `--from-json` makes the Markdown again.
fn publish(report: &Report, args: &EvalArgs) -> anyhow::Result<()> {
    let markdown = markdown(report);
    print!("{markdown}");
    if let Some(path) = &args.json {
        write_atomic(path, &serde_json::to_vec_pretty(report)?, true)?;
    }
    if let Some(path) = &args.out {
        write_atomic(path, markdown.as_bytes(), true)?;
    }
    Ok(())
}

/// The figures `--plots` draws.
const PLOTS: [&str; 3] = ["accelerations.png", "contacts.png", "frames.png"];

/// Refuses, before an hour of measuring, outputs that could not be written: one path for both
/// reports, or a path the system will not let us create.
fn check_outputs(args: &EvalArgs) -> anyhow::Result<()> {
    if let (Some(out), Some(json)) = (&args.out, &args.json)
        && out == json
    {
        anyhow::bail!("--out and --json are both {}", out.display());
    }
    for (flag, path) in [("--out", &args.out), ("--json", &args.json)] {
        if let Some(path) = path {
            check_writable(path).with_context(|| flag.to_owned())?;
        }
    }
    Ok(())
}

/// Reads, before the synthesis, every network folder in `weights` that a wanted table reads
/// only after it, so that a half-copied folder fails in a second and not after an hour's
/// tables (a folder that is absent is fine: the table leaves it out, or uses the shipped one).
fn check_networks(weights: &Path, wants: &dyn Fn(TableArg) -> bool) -> anyhow::Result<()> {
    let baselines = [BaselineKind::Vae, BaselineKind::VaeGan]
        .map(|kind| [Trajectory, Hands].map(|target| baseline_network_name(kind, target)));
    let baselines = baselines.as_flattened();
    let needed = [
        (TableArg::Hands, &["hand_no_vel", "hand_no_acc"][..]),
        (TableArg::Variety, baselines),
        (TableArg::Plausibility, baselines),
        (TableArg::Timing, &["ratio"][..]),
    ];
    for (table, folders) in needed {
        if wants(table) {
            for folder in folders {
                read_network(weights, folder)?;
            }
        }
    }
    Ok(())
}

/// Runs `table` on `input` when there is one (the table was asked for), saying on stderr how
/// long it took: a full evaluation runs for most of an hour, and whoever waits wants to know
/// where it goes.
fn timed<I, T>(
    name: &str,
    input: Option<I>,
    table: impl FnOnce(I) -> anyhow::Result<T>,
) -> anyhow::Result<Option<T>> {
    let Some(input) = input else {
        return Ok(None);
    };
    let start = std::time::Instant::now();
    let value = table(input)?;
    eprintln!("{name}: {:.0} s", start.elapsed().as_secs_f64());
    Ok(Some(value))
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
         the shipped), {} samples per mass and action, seed {}, sampler: {}{}.\n",
        report.data,
        report.weights,
        report.samples_per_condition,
        report.seed,
        report.sampler,
        if report.quick { ", quick draws" } else { "" },
    );
    text.push_str(&eval_targets::markdown(&report.targets));
    if let Some(rows) = &report.trajectories {
        text.push_str(&eval_traj::markdown(rows));
    }
    if let Some(rows) = &report.sweep {
        text.push_str(&eval_sweep::markdown(rows));
    }
    if let Some(rows) = &report.cascade {
        text.push_str(&eval_cascade::markdown(rows, &report.cascade_networks));
    }
    if let Some(variety) = &report.variety {
        text.push_str(&eval_variety::markdown(variety));
    }
    if let Some(probe) = &report.probe {
        text.push_str(&eval_probe::markdown(probe));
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
