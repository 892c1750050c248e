//! `macs capture`: generate the synthetic dataset, or print and plot its statistics.

use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, bail};
use indicatif::ProgressBar;
use macs::core::data::{Dataset, MANIFEST_FILE, Manifest};
use macs::core::export::check_writable;
use macs::core::hand::HandTemplate;
use macs::fit::capture::stats::{ClipStats, MassStats, TRENDS, by_mass, clip_stats};
use macs::fit::capture::{CaptureConfig, capture_dataset, remove_stale_clips};
use rayon::prelude::*;

use crate::args::CaptureArgs;
use crate::plot::plot_trends;

pub fn run(args: &CaptureArgs) -> anyhow::Result<()> {
    match (&args.out, &args.stats) {
        (Some(out), None) => generate(args, out),
        (None, Some(dir)) => stats(args, dir),
        _ => bail!("give either --out DIR (generate) or --stats DIR (statistics)"),
    }
}

fn config_of(args: &CaptureArgs) -> anyhow::Result<CaptureConfig> {
    let mut config = CaptureConfig {
        seed: args.seed,
        takes: args.takes,
        ..CaptureConfig::default()
    };
    config.clip.frames = args.frames;
    if let Some(subjects) = &args.subjects {
        config.subjects = subjects.clone();
    }
    if let Some(masses) = &args.masses {
        config.masses_kg = masses.clone();
        // The default gap masses belong to the default protocol; another one names its own.
        config.training_only_masses_kg = Vec::new();
    }
    if let Some(masses) = &args.training_only_masses {
        config.training_only_masses_kg = masses.clone();
    }
    if let Some(actions) = &args.actions {
        config.actions = actions.clone();
    }
    // As --help says: the last subject listed is the unseen one (4 in the default 0–4), and
    // a single subject is nobody's test subject, or there would be nothing to train on.
    config.held_out_subject = config
        .subjects
        .last()
        .copied()
        .filter(|_| config.subjects.len() > 1);
    config.held_out_takes = config.held_out_takes.min(config.takes.saturating_sub(1));
    Ok(config)
}

fn generate(args: &CaptureArgs, out: &Path) -> anyhow::Result<()> {
    let config = config_of(args)?;
    config.validate()?;
    let manifest_path = out.join(MANIFEST_FILE);
    let replaces_dataset = manifest_path.exists();
    if replaces_dataset {
        if !args.force {
            bail!(
                "{} already holds a dataset; pass --force to regenerate it (clips that match are kept)",
                out.display()
            );
        }
        // --force regenerates a dataset, not any folder with a manifest.json in it; and the
        // old manifest goes first, so that a run stopped half-way leaves no manifest listing
        // clips that no longer hold what it says.
        Manifest::read(out).with_context(|| {
            format!(
                "{} is not a MACS dataset's manifest; --force will not replace it",
                manifest_path.display()
            )
        })?;
        std::fs::remove_file(&manifest_path)
            .with_context(|| format!("removing {}", manifest_path.display()))?;
    }
    let total = config.jobs().len();
    let bar = crate::progress::bar(total, "clips")?;
    // What was run, without the path the binary happened to be called by: the same command
    // gives the same manifest wherever macs is installed.
    let generator = std::iter::once("macs".to_owned())
        .chain(std::env::args().skip(1))
        .collect::<Vec<_>>()
        .join(" ");
    let started = std::time::Instant::now();
    let manifest = capture_dataset(&config, out, &generator, &|done, _| {
        bar.set_position(done as u64)
    })
    .with_context(|| format!("capturing into {}", out.display()))?;
    bar.finish_and_clear();
    // A dataset replaced whole: the old protocol's clips go (a folder of clips without a
    // manifest is not ours to tidy). The new dataset is complete either way, so a file that
    // cannot be removed is a warning.
    if replaces_dataset {
        match remove_stale_clips(out, &manifest) {
            Ok(0) => {}
            Ok(removed) => eprintln!("removed {removed} clips the new manifest does not list"),
            Err(error) => eprintln!("warning: {error}"),
        }
    }
    let seconds = started.elapsed().as_secs_f64();
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "out": out.display().to_string(),
                "clips": manifest.clips.len(),
                "seconds": seconds,
                "seed": config.seed,
            })
        );
    } else {
        println!(
            "{} clips ({} frames at {} fps) in {:.1} s → {}",
            manifest.clips.len(),
            manifest.frames,
            manifest.fps,
            seconds,
            out.display()
        );
    }
    Ok(())
}

fn stats(args: &CaptureArgs, dir: &Path) -> anyhow::Result<()> {
    // Before minutes of loading, not after the table has been printed.
    if let Some(plot) = &args.plot {
        if plot.exists() && !args.force {
            bail!(
                "{} exists; pass --force to replace the plot",
                plot.display()
            );
        }
        check_writable(plot).with_context(|| format!("plotting to {}", plot.display()))?;
    }
    let dataset = Dataset::open(dir).with_context(|| format!("opening {}", dir.display()))?;
    let template = Arc::new(HandTemplate::procedural());
    let entries: Vec<_> = dataset
        .clips(None)
        .filter(|entry| args.split.is_none_or(|split| split.includes(entry.split)))
        .filter(|entry| {
            args.subjects
                .as_ref()
                .is_none_or(|ids| ids.contains(&entry.subject))
        })
        .collect();
    if entries.is_empty() {
        bail!("no clip of {} matches the selection", dir.display());
    }
    let bar = ProgressBar::new(entries.len() as u64);
    let per_clip: Vec<ClipStats> = entries
        .par_iter()
        .map(|entry| {
            let clip = dataset.load(entry)?;
            bar.inc(1);
            Ok(clip_stats(&clip, &template))
        })
        .collect::<Result<_, macs::core::data::DataError>>()?;
    bar.finish_and_clear();
    let masses = by_mass(&per_clip);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&masses)?);
    } else {
        print!("{}", markdown_table(&masses));
    }
    if let Some(plot) = &args.plot {
        plot_trends(&masses, plot, args.force)
            .with_context(|| format!("plotting to {}", plot.display()))?;
    }
    Ok(())
}

/// The per-mass table in Markdown, with whether each trend is monotone.
fn markdown_table(masses: &[MassStats]) -> String {
    let mut out = String::from("| statistic |");
    for m in masses {
        out += &format!(" {} kg |", m.mass_kg);
    }
    out += " monotone |\n|---|";
    out += &"---:|".repeat(masses.len());
    out += "---|\n";
    out += "| clips |";
    for m in masses {
        out += &format!(" {} |", m.clips);
    }
    out += " |\n";
    for trend in TRENDS {
        let unit = if trend.unit.is_empty() {
            String::new()
        } else {
            format!(" ({})", trend.unit)
        };
        out += &format!("| {}{unit} |", trend.name);
        for m in masses {
            out += &format!(" {:.3} |", (trend.value)(m));
        }
        let direction = if trend.increasing {
            "increasing"
        } else {
            "decreasing"
        };
        out += &format!(
            " {} ({direction}) |\n",
            if trend.holds(masses) { "yes" } else { "**no**" }
        );
    }
    out += "| mean max penetration (mm) |";
    for m in masses {
        out += &format!(" {:.2} |", m.mean_max_penetration_mm);
    }
    out += " |\n| frames deeper than 5 mm (%) |";
    for m in masses {
        out += &format!(" {:.2} |", 100.0 * m.deep_frame_share);
    }
    out += " |\n| touching vertices in flight frames |";
    for m in masses {
        out += &format!(" {} |", m.flight_contacts);
    }
    out += " |\n";
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use clap::Parser;
    use macs::fit::capture::{GAP_MASSES_KG, TRAINING_MASSES_KG};

    use super::*;
    use crate::args::{Args, Command};

    fn config(flags: &str) -> CaptureConfig {
        let line = format!("macs capture --out data {flags}");
        let Command::Capture(args) = Args::try_parse_from(line.split_whitespace())
            .unwrap()
            .command
        else {
            unreachable!("parsed a capture command")
        };
        config_of(&args).unwrap()
    }

    #[test]
    fn the_default_protocol_adds_the_gap_masses_and_a_chosen_one_does_not() {
        let default = config("");
        assert_eq!(default.masses_kg, TRAINING_MASSES_KG);
        assert_eq!(default.training_only_masses_kg, GAP_MASSES_KG);
        // The paper's five and the six gaps: 3000 + 6 × 432 clips.
        assert_eq!(default.jobs().len(), 3000 + 6 * 432);

        let paper = config("--masses 0.175,2,3.6,3.9,4.9");
        assert!(paper.training_only_masses_kg.is_empty());
        assert_eq!(paper.jobs().len(), 3000);

        let chosen = config("--masses 2 --training-only-masses 1");
        assert_eq!(chosen.training_only_masses_kg, [1.0]);
    }
}
