//! The capture protocol: subjects × masses × actions × takes, the held-out split, and the run
//! that writes a whole dataset, in parallel, resumable, the same bytes for the same seed.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use macs_core::action::Action;
use macs_core::data::{ClipEntry, DataError, Manifest, Split, SubjectEntry};
use macs_core::hand::{HandModel, HandTemplate, Side};
use macs_core::object::Object;
use rayon::prelude::*;

use super::record::to_clip;
use super::subject::Subject;
use super::take::{CaptureError, ClipSettings, TakeSpec, capture_take, take_seed};
use super::timing::GRAVITY_M_S2;

/// The paper's five sphere masses, kg.
pub const TRAINING_MASSES_KG: [f64; 5] = [0.175, 2.0, 3.6, 3.9, 4.9];

/// The default capture's masses for training alone, kg: below, between and just above the
/// paper's five, about evenly in log mass up to what the subjects can lift. Without them, a
/// TrajDiff that reads mass sharply enough to tell 2 kg from the heavy three bends its
/// response between and beyond the five, and HandDiff's heavy passes fool the mass probe
/// (BENCHMARKS.md).
pub const GAP_MASSES_KG: [f64; 6] = [0.05, 0.5, 1.0, 1.4, 2.8, 5.5];

/// The most takes per subject, mass and action, and the most frames per clip, a capture
/// accepts: a hundred times and fifty times the defaults, where a typo would otherwise ask
/// for more memory than the machine has before anything is checked.
pub const MAX_TAKES: u32 = 2000;
/// See [`MAX_TAKES`].
pub const MAX_FRAMES: usize = 6000;

/// The lightest sphere a capture accepts, kg: its weight (0.05 N) is that of the subjects'
/// physiological tremor force, and lighter masses only make longer file names.
pub const LIGHTEST_MASS_KG: f64 = 0.005;

/// What to capture.
#[derive(Debug, Clone, PartialEq)]
pub struct CaptureConfig {
    /// Seed of the whole run.
    pub seed: u64,
    /// Subject ids (each drawn from the seed).
    pub subjects: Vec<u32>,
    /// Sphere masses, kg.
    pub masses_kg: Vec<f64>,
    /// Further sphere masses captured for training alone: only the training takes of the
    /// training subjects, so that the held-out split, and every number measured on it, stays
    /// the protocol of `masses_kg`. They fill the gaps in log mass between and beyond the
    /// paper's five masses, where a network conditioned on mass otherwise has to guess.
    pub training_only_masses_kg: Vec<f64>,
    /// Actions.
    pub actions: Vec<Action>,
    /// Takes per subject, mass and action.
    pub takes: u32,
    /// How each clip is recorded.
    pub clip: ClipSettings,
    /// The subject whose takes are all held out for evaluation.
    pub held_out_subject: Option<u32>,
    /// The last this many takes of every other subject are held out.
    pub held_out_takes: u32,
}

impl Default for CaptureConfig {
    fn default() -> Self {
        Self {
            seed: 2026,
            subjects: (0..5).collect(),
            masses_kg: TRAINING_MASSES_KG.to_vec(),
            training_only_masses_kg: GAP_MASSES_KG.to_vec(),
            actions: Action::ALL.to_vec(),
            takes: 20,
            clip: ClipSettings::default(),
            held_out_subject: Some(4),
            held_out_takes: 2,
        }
    }
}

impl CaptureConfig {
    /// Which split take `take` of `subject` belongs to.
    pub fn split_of(&self, subject: u32, take: u32) -> Split {
        if self.held_out_subject == Some(subject) {
            Split::TestSubject
        } else if take + self.held_out_takes >= self.takes {
            Split::TestTake
        } else {
            Split::Train
        }
    }

    /// Every mass captured, the protocol's first, then the training-only ones.
    pub fn all_masses_kg(&self) -> impl Iterator<Item = f64> + '_ {
        self.masses_kg
            .iter()
            .chain(&self.training_only_masses_kg)
            .copied()
    }

    /// Every take of the protocol in a fixed order. A take's seed does not depend on its mass,
    /// so adding masses leaves the clips of the others as they were.
    pub fn jobs(&self) -> Vec<(u32, TakeSpec)> {
        let mut jobs = Vec::new();
        for &subject in &self.subjects {
            for (m, mass_kg) in self.all_masses_kg().enumerate() {
                let training_only = m >= self.masses_kg.len();
                for &action in &self.actions {
                    for take in 0..self.takes {
                        if training_only && self.split_of(subject, take) != Split::Train {
                            continue;
                        }
                        jobs.push((
                            subject,
                            TakeSpec {
                                action,
                                mass_kg,
                                take,
                                seed: take_seed(self.seed, subject, action, take),
                            },
                        ));
                    }
                }
            }
        }
        jobs
    }

    /// Refuses a configuration that describes no dataset, or one no subject could perform,
    /// before any work: [`capture_dataset`] calls it first, and a front end can call it before
    /// it sizes its progress bar from [`CaptureConfig::jobs`].
    ///
    /// # Errors
    ///
    /// [`DatasetError::Config`] with the reason.
    pub fn validate(&self) -> Result<(), DatasetError> {
        let bad = |reason: String| Err(DatasetError::Config(reason));
        if self.subjects.is_empty()
            || self.masses_kg.is_empty()
            || self.actions.is_empty()
            || self.takes == 0
        {
            return bad("at least one subject, mass, action and take are needed".into());
        }
        let mut subjects = self.subjects.clone();
        subjects.sort_unstable();
        if let Some(pair) = subjects.windows(2).find(|pair| pair[0] == pair[1]) {
            return bad(format!("subject {} is listed twice", pair[0]));
        }
        if self.takes > MAX_TAKES || self.clip.frames > MAX_FRAMES {
            return bad(format!(
                "{} takes of {} frames: at most {MAX_TAKES} takes of {MAX_FRAMES} frames",
                self.takes, self.clip.frames
            ));
        }
        if let Some(m) = self.all_masses_kg().find(|m| !(m.is_finite() && *m > 0.0)) {
            return bad(format!("mass {m} kg is not a positive number"));
        }
        if let Some(m) = self.all_masses_kg().find(|&m| m < LIGHTEST_MASS_KG) {
            return bad(format!(
                "mass {m} kg is lighter than {LIGHTEST_MASS_KG} kg, where its weight is lost in \
                 the subjects' tremor"
            ));
        }
        // A hold never checks the force budget (it has no stroke to limit), and a clip too
        // short to reach a stroke skips the check too: refuse what no subject could hold.
        let heaviest = self.all_masses_kg().fold(0.0, f64::max);
        for &id in &self.subjects {
            let budget_n = Subject::draw(id, self.seed).force_budget_n(2);
            if heaviest * GRAVITY_M_S2 > budget_n {
                return bad(format!(
                    "mass {heaviest} kg weighs more than subject {id} can hold with both hands \
                     ({budget_n:.0} N)"
                ));
            }
        }
        let mut masses: Vec<f64> = self.all_masses_kg().collect();
        masses.sort_by(f64::total_cmp);
        if let Some(pair) = masses.windows(2).find(|pair| pair[0] == pair[1]) {
            return bad(format!("mass {} kg is listed twice", pair[0]));
        }
        let ClipSettings {
            frames,
            fps,
            radius_m,
            ..
        } = self.clip;
        if frames < 4 || !(fps.is_finite() && fps > 0.0) {
            return bad(format!("{frames} frames at {fps} fps is not a clip"));
        }
        if !(radius_m.is_finite() && radius_m > 0.0) {
            return bad(format!("radius {radius_m} m is not a positive number"));
        }
        Ok(())
    }
}

/// Why a capture run failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DatasetError {
    /// The configuration makes no sense.
    #[error("invalid capture configuration: {0}")]
    Config(String),
    /// A take failed.
    #[error("take {take} of subject {subject} ({action}, {mass_kg} kg): {source}")]
    Take {
        /// Subject.
        subject: u32,
        /// Action.
        action: Action,
        /// Mass.
        mass_kg: f64,
        /// Take.
        take: u32,
        /// Why.
        source: CaptureError,
    },
    /// Reading or writing the dataset failed.
    #[error(transparent)]
    Data(#[from] DataError),
    /// The output directory could not be made.
    #[error("cannot create {path}: {source}")]
    CreateDir {
        /// The directory.
        path: std::path::PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A clip that no longer belongs to the dataset could not be removed.
    #[error("cannot remove the stale clip {path}: {source}")]
    RemoveStale {
        /// The file, or the folder that could not be listed.
        path: std::path::PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// Captures the whole protocol of `config` into `dir` (clips under `dir/clips/`, then
/// `dir/manifest.json`). Takes run in parallel; each clip is written atomically as soon as it
/// is done, and a clip already on disk that agrees with its take is kept, so an interrupted
/// run picks up where it stopped. Clips of another protocol already there stay (see
/// [`remove_stale_clips`] to replace a dataset). `progress(done, total)` is called after every
/// take.
pub fn capture_dataset(
    config: &CaptureConfig,
    dir: &Path,
    generator: &str,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Manifest, DatasetError> {
    config.validate()?;
    let clips_dir = dir.join("clips");
    std::fs::create_dir_all(&clips_dir).map_err(|source| DatasetError::CreateDir {
        path: clips_dir.clone(),
        source,
    })?;
    let subjects: Vec<Subject> = config
        .subjects
        .iter()
        .map(|&id| Subject::draw(id, config.seed))
        .collect();
    let template = Arc::new(HandTemplate::procedural());
    let hands: Vec<[HandModel; 2]> = subjects
        .iter()
        .map(|s| {
            let [left, right] =
                Side::BOTH.map(|side| HandModel::new(template.clone(), side, s.hand_shape));
            Ok::<_, DatasetError>([
                left.map_err(|e| DatasetError::Config(e.to_string()))?,
                right.map_err(|e| DatasetError::Config(e.to_string()))?,
            ])
        })
        .collect::<Result<_, _>>()?;
    let objects: Vec<Object> = config
        .all_masses_kg()
        .map(|m| {
            Object::sphere(config.clip.radius_m, m).map_err(|e| DatasetError::Config(e.to_string()))
        })
        .collect::<Result<_, _>>()?;
    let jobs = config.jobs();
    let done = AtomicUsize::new(0);
    let entries: Vec<ClipEntry> = jobs
        .par_iter()
        .map(|(subject_id, spec)| {
            let s = config
                .subjects
                .iter()
                .position(|id| id == subject_id)
                .unwrap_or(0);
            let m = config
                .all_masses_kg()
                .position(|m| m == spec.mass_kg)
                .unwrap_or(0);
            let entry = capture_one(config, dir, &subjects[s], &hands[s], &objects[m], spec);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, jobs.len());
            entry
        })
        .collect::<Result<_, _>>()?;
    let manifest = Manifest {
        fps: config.clip.fps,
        frames: config.clip.frames,
        vertex_count: hands[0][0].vertex_count(),
        generator: generator.to_owned(),
        seed: config.seed,
        subjects: subjects.iter().map(subject_entry).collect(),
        clips: entries,
    };
    manifest.write(dir, true)?;
    Ok(manifest)
}

/// Removes from `dir/clips/` the clips `manifest` does not list, and the temporary files of
/// clip writes that a killed run left; returns how many files went.
///
/// For a capture that replaces a dataset (`macs capture --force`): the clips of the earlier
/// protocol (more masses, or a copy of a bigger dataset) are read by no loader, but make the
/// folder look like more data than it is. Only names a capture writes are touched: anything
/// else in the folder stays. Not part of [`capture_dataset`], which may add to a folder of
/// clips assembled otherwise.
///
/// # Errors
///
/// [`DatasetError::RemoveStale`] when the folder cannot be listed or a file removed.
pub fn remove_stale_clips(dir: &Path, manifest: &Manifest) -> Result<usize, DatasetError> {
    let clips_dir = dir.join("clips");
    let listed: std::collections::HashSet<&str> = manifest
        .clips
        .iter()
        .filter_map(|entry| entry.file.strip_prefix("clips/"))
        .collect();
    let io_error = |path: &Path, source| DatasetError::RemoveStale {
        path: path.to_path_buf(),
        source,
    };
    let entries = std::fs::read_dir(&clips_dir).map_err(|e| io_error(&clips_dir, e))?;
    let mut removed = 0;
    for entry in entries {
        let entry = entry.map_err(|e| io_error(&clips_dir, e))?;
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        if is_stale(name, &listed) && entry.file_type().is_ok_and(|t| t.is_file()) {
            std::fs::remove_file(entry.path()).map_err(|e| io_error(&entry.path(), e))?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// Whether the file `name` in `clips/` is a clip outside `listed`, or a clip's temporary file.
fn is_stale(name: &str, listed: &std::collections::HashSet<&str>) -> bool {
    match macs_core::export::temporary_target(name) {
        Some(clip) => ClipEntry::is_clip_file_name(clip),
        None => ClipEntry::is_clip_file_name(name) && !listed.contains(name),
    }
}

fn capture_one(
    config: &CaptureConfig,
    dir: &Path,
    subject: &Subject,
    hands: &[HandModel; 2],
    object: &Object,
    spec: &TakeSpec,
) -> Result<ClipEntry, DatasetError> {
    let split = config.split_of(subject.id, spec.take);
    let info = macs_core::data::ClipInfo {
        fps: config.clip.fps,
        mass_kg: spec.mass_kg,
        action: spec.action,
        subject: subject.id,
        take: spec.take,
        seed: spec.seed,
        object_radius_m: config.clip.radius_m,
    };
    let file = ClipEntry::file_name(&info);
    let path = dir.join(&file);
    if let Ok(existing) = macs_core::data::Clip::read_npz(&path)
        && *existing.info() == info
        && existing.frames() == config.clip.frames
    {
        return Ok(ClipEntry::of(&existing, file, split));
    }
    let failed = |source: CaptureError| DatasetError::Take {
        subject: subject.id,
        action: spec.action,
        mass_kg: spec.mass_kg,
        take: spec.take,
        source,
    };
    let take = capture_take(subject, hands, object, spec, &config.clip).map_err(failed)?;
    let clip = to_clip(&take, subject.id, hands, config.clip.radius_m)?;
    clip.write_npz(&path, true)?;
    Ok(ClipEntry::of(&clip, file, split))
}

fn subject_entry(subject: &Subject) -> SubjectEntry {
    let parameters = match serde_json::to_value(subject) {
        Ok(serde_json::Value::Object(mut map)) => {
            map.remove("id");
            map.remove("name");
            map
        }
        _ => serde_json::Map::new(),
    };
    SubjectEntry {
        id: subject.id,
        name: subject.name.clone(),
        parameters,
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn training_only_masses_add_training_takes_and_change_no_other() {
        let paper = CaptureConfig {
            takes: 4,
            training_only_masses_kg: Vec::new(),
            ..CaptureConfig::default()
        };
        let gaps = CaptureConfig {
            training_only_masses_kg: vec![0.5, 1.0],
            ..paper.clone()
        };
        let (before, after) = (paper.jobs(), gaps.jobs());
        let is_paper_mass = |(_, spec): &&(u32, TakeSpec)| paper.masses_kg.contains(&spec.mass_kg);
        assert_eq!(
            after.iter().filter(is_paper_mass).collect::<Vec<_>>(),
            before.iter().collect::<Vec<_>>()
        );
        let added: Vec<_> = after.iter().filter(|job| !is_paper_mass(job)).collect();
        // Four training subjects, two training takes each, six actions, two masses.
        assert_eq!(added.len(), 4 * 2 * 6 * 2);
        assert!(
            added
                .iter()
                .all(|(subject, spec)| gaps.split_of(*subject, spec.take) == Split::Train)
        );
    }

    #[test]
    fn a_mass_listed_twice_is_refused() {
        let config = CaptureConfig {
            training_only_masses_kg: vec![1.0, 2.0],
            ..CaptureConfig::default()
        };
        let error = config.validate().unwrap_err().to_string();
        assert!(error.contains("mass 2 kg is listed twice"), "{error}");
    }

    #[test]
    fn what_no_subject_could_perform_or_no_machine_could_hold_is_refused() {
        let refusal = |config: CaptureConfig| config.validate().unwrap_err().to_string();
        let base = CaptureConfig::default();
        assert!(base.validate().is_ok());
        let twice = refusal(CaptureConfig {
            subjects: vec![0, 1, 0],
            ..base.clone()
        });
        assert!(twice.contains("subject 0 is listed twice"), "{twice}");
        // The subjects' two-hand budgets are 85–115 N: 20 kg (196 N) is beyond all of them,
        // whatever the action (a hold never meets a stroke's check).
        let heavy = refusal(CaptureConfig {
            masses_kg: vec![1.0, 20.0],
            actions: vec![Action::Hold],
            ..base.clone()
        });
        assert!(
            heavy.contains("mass 20 kg weighs more than subject"),
            "{heavy}"
        );
        let light = refusal(CaptureConfig {
            training_only_masses_kg: vec![1e-300],
            ..base.clone()
        });
        assert!(light.contains("lighter than 0.005 kg"), "{light}");
        let many = refusal(CaptureConfig {
            takes: 4_000_000_000,
            ..base.clone()
        });
        assert!(many.contains("at most 2000 takes"), "{many}");
        let mut long = base;
        long.clip.frames = 100_000_000;
        assert!(refusal(long).contains("6000 frames"));
    }
}
