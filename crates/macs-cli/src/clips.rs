//! Loading the clips of a captured dataset that a command works on.

use std::path::Path;

use anyhow::{Context, bail};
use macs::core::data::{Clip, Dataset, Split};
use rayon::prelude::*;

/// The clips of the dataset in `dir` whose split `wanted` accepts, loaded in parallel;
/// `what` names them in the error for an empty selection ("training", "held-out").
pub fn load_clips(
    dir: &Path,
    wanted: impl Fn(Split) -> bool,
    what: &str,
) -> anyhow::Result<Vec<Clip>> {
    load_clips_as(dir, wanted, what, |clip| clip)
}

/// [`load_clips`], each clip turned into what the caller keeps of it as soon as it is read,
/// so that thousands of clips never sit in memory at once.
pub fn load_clips_as<T: Send>(
    dir: &Path,
    wanted: impl Fn(Split) -> bool,
    what: &str,
    keep: impl Fn(Clip) -> T + Sync,
) -> anyhow::Result<Vec<T>> {
    let dataset =
        Dataset::open(dir).with_context(|| format!("opening the dataset in {}", dir.display()))?;
    let entries: Vec<_> = dataset
        .clips(None)
        .filter(|entry| wanted(entry.split))
        .collect();
    if entries.is_empty() {
        bail!("{} has no {what} clips", dir.display());
    }
    entries
        .par_iter()
        .map(|entry| {
            dataset
                .load(entry)
                .map(&keep)
                .with_context(|| format!("loading {}", entry.file))
        })
        .collect()
}
