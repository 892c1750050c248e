//! `macs generate`: synthesize clips with the shipped weights and write them as JSON or NPZ,
//! one file or a deterministic, shardable batch.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use indicatif::ProgressBar;
use macs::core::diffusion::GuidanceScale;
use macs::core::export::check_writable;
use macs::export::{MotionRecord, write_glb};
use macs::{Motion, ObjectShape, Pipeline, Request, SamplerChoice, StageTimings, read_drawn_path};
use rayon::prelude::*;
use serde::Serialize;

use crate::args::{FormatArg, GenerateArgs, SamplerArg};

/// What one written clip looked like, for the summary.
#[derive(Debug, Serialize)]
struct ClipSummary {
    path: PathBuf,
    seed: u64,
    frames: usize,
    mean_keypoint_error_mm: f64,
    max_penetration_mm: f64,
    /// Hand-frames whose fit stopped at its evaluation budget rather than converged.
    unconverged_hand_frames: usize,
    warnings: Vec<String>,
    seconds: StageTimings,
}

pub fn run(args: &GenerateArgs) -> anyhow::Result<()> {
    let template = request(args)?;
    // The checks every synthesis makes, once before any folder or file is made.
    template.check()?;
    let guidance = args
        .mass_guidance
        .map(GuidanceScale::new)
        .transpose()
        .context("--mass-guidance")?;
    // Loaded before any folder is made: a guidance weight it refuses is bad input too.
    let mut pipeline = Pipeline::load_default().context("loading the shipped networks")?;
    if let Some(scale) = guidance {
        pipeline = pipeline
            .with_mass_guidance(scale)
            .context("--mass-guidance")?;
    }
    let shard = Shard::parse(args.shard.as_deref())?;
    let batch = args.count > 1 || args.shard.is_some();
    let format = match (batch, args.format) {
        (true, format) => format.unwrap_or(FormatArg::Npz),
        (false, Some(_)) => {
            bail!("--format applies to --count batches; a single file takes its --out extension")
        }
        (false, None) => format_of(&args.out)?,
    };
    if args.count == 0 {
        bail!("--count must be at least 1");
    }
    let jobs: Vec<(usize, PathBuf)> = (0..args.count)
        .filter(|i| shard.contains(*i))
        .map(|i| {
            let path = if batch {
                args.out.join(format!("clip_{i:06}.{}", extension(format)))
            } else {
                args.out.clone()
            };
            (i, path)
        })
        .collect();
    // Fail before minutes of synthesis, not after.
    if batch {
        if args.out.exists() && !args.out.is_dir() {
            bail!(
                "cannot write the batch into {}: it is a file, not a directory",
                args.out.display()
            );
        }
        std::fs::create_dir_all(&args.out)
            .with_context(|| format!("creating {}", args.out.display()))?;
    } else if let Some(parent) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        if parent.is_file() {
            bail!(
                "cannot write {}: {} is a file, not a directory",
                args.out.display(),
                parent.display()
            );
        }
        if !parent.is_dir() {
            bail!(
                "cannot write {}: its directory does not exist",
                args.out.display()
            );
        }
    }
    if let Some((_, first)) = jobs.first() {
        check_writable(first)?;
    }
    let existing = jobs.iter().filter(|(_, p)| p.exists()).count();
    let jobs: Vec<(usize, PathBuf)> = if args.skip_existing {
        jobs.into_iter().filter(|(_, p)| !p.exists()).collect()
    } else {
        if let Some((_, path)) = jobs.iter().find(|(_, p)| p.exists() && !args.force) {
            bail!(
                "{} exists; pass --force to replace it (or --skip-existing to keep it)",
                path.display()
            );
        }
        jobs
    };
    let bar = progress(jobs.len(), batch)?;
    let summaries = jobs
        .par_iter()
        .map(|(i, path)| {
            let request = Request {
                seed: template.seed.wrapping_add(*i as u64),
                ..template.clone()
            };
            let motion = pipeline
                .synthesize(&request)
                .with_context(|| format!("synthesizing clip {i} (seed {})", request.seed))?;
            write(&pipeline, &motion, path, format, args.force)?;
            bar.inc(1);
            Ok(summary(&motion, path))
        })
        .collect::<anyhow::Result<Vec<ClipSummary>>>()?;
    bar.finish_and_clear();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summaries)?);
        return Ok(());
    }
    for summary in &summaries {
        for warning in &summary.warnings {
            eprintln!("warning: {warning}");
        }
    }
    match summaries.as_slice() {
        [one] => println!(
            "wrote {} ({} frames at {} fps, mean keypoint fit error {:.1} mm, deepest penetration {:.1} mm)",
            one.path.display(),
            one.frames,
            macs::FPS,
            one.mean_keypoint_error_mm,
            one.max_penetration_mm
        ),
        all if args.skip_existing => println!(
            "wrote {} clips into {} ({existing} already there)",
            all.len(),
            args.out.display()
        ),
        all => println!("wrote {} clips into {}", all.len(), args.out.display()),
    }
    Ok(())
}

/// The request every clip of the run shares (its seed is offset per clip).
fn request(args: &GenerateArgs) -> anyhow::Result<Request> {
    let object = ObjectShape::named(&args.object).context("--object")?;
    let trajectory = args
        .trajectory
        .as_deref()
        .map(read_drawn_path)
        .transpose()?;
    Ok(Request {
        mass_kg: args.mass,
        action: args.action,
        seed: args.seed,
        object,
        trajectory,
        sampler: match args.sampler {
            SamplerArg::Ddpm => SamplerChoice::Ddpm,
            SamplerArg::Fast => SamplerChoice::Fast,
        },
    })
}

fn format_of(path: &Path) -> anyhow::Result<FormatArg> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
    {
        Some(e) if e == "json" => Ok(FormatArg::Json),
        Some(e) if e == "npz" => Ok(FormatArg::Npz),
        Some(e) if e == "glb" => Ok(FormatArg::Glb),
        _ => bail!(
            "{}: the output must end in .glb, .json or .npz",
            path.display()
        ),
    }
}

fn extension(format: FormatArg) -> &'static str {
    match format {
        FormatArg::Json => "json",
        FormatArg::Npz => "npz",
        FormatArg::Glb => "glb",
    }
}

fn write(
    pipeline: &Pipeline,
    motion: &Motion,
    path: &Path,
    format: FormatArg,
    force: bool,
) -> anyhow::Result<()> {
    match format {
        FormatArg::Json => MotionRecord::of(motion).write_json(path, force),
        FormatArg::Npz => MotionRecord::of(motion).write_npz(path, force),
        FormatArg::Glb => write_glb(motion, pipeline.hand_models(), path, force),
    }
    .with_context(|| format!("writing {}", path.display()))
}

fn summary(motion: &Motion, path: &Path) -> ClipSummary {
    let diagnostics: Vec<_> = motion.diagnostics().flatten().collect();
    let n = diagnostics.len().max(1) as f64;
    ClipSummary {
        path: path.to_owned(),
        seed: motion.request.seed,
        frames: motion.frame_count(),
        mean_keypoint_error_mm: diagnostics.iter().map(|d| d.keypoint_error_mm).sum::<f64>() / n,
        max_penetration_mm: diagnostics
            .iter()
            .map(|d| d.max_penetration_mm)
            .fold(0.0, f64::max),
        unconverged_hand_frames: diagnostics.iter().filter(|d| !d.converged).count(),
        warnings: motion.warnings.clone(),
        seconds: motion.timings,
    }
}

fn progress(clips: usize, batch: bool) -> anyhow::Result<ProgressBar> {
    if !batch {
        return Ok(ProgressBar::hidden());
    }
    crate::progress::bar(clips, "clips")
}

/// One shard `index/count` of a batch: the clips i with i mod count = index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    fn parse(text: Option<&str>) -> anyhow::Result<Shard> {
        let Some(text) = text else {
            return Ok(Shard { index: 0, count: 1 });
        };
        let parsed = text
            .split_once('/')
            .and_then(|(i, n)| Some((i.trim().parse().ok()?, n.trim().parse().ok()?)));
        match parsed {
            Some((index, count)) if count > 0 && index < count => Ok(Shard { index, count }),
            _ => bail!("--shard {text}: expected I/N with 0 ≤ I < N, e.g. 3/8"),
        }
    }

    fn contains(self, clip: usize) -> bool {
        clip % self.count == self.index
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_clips() {
        let shards: Vec<Shard> = (0..3)
            .map(|i| Shard::parse(Some(&format!("{i}/3"))).unwrap())
            .collect();
        for clip in 0..20 {
            assert_eq!(shards.iter().filter(|s| s.contains(clip)).count(), 1);
        }
        for bad in ["3/3", "1", "a/b", "0/0", "-1/2"] {
            assert!(Shard::parse(Some(bad)).is_err(), "{bad}");
        }
        assert_eq!(Shard::parse(None).unwrap(), Shard { index: 0, count: 1 });
    }
}
