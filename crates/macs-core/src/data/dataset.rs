//! [`Dataset`]: a directory with a `manifest.json` and the clip files it lists.

use std::fmt;
use std::path::{Path, PathBuf};

use super::clip::{Clip, ClipInfo};
use super::error::DataError;
use super::manifest::{ClipEntry, MANIFEST_FILE, Manifest, Split};
use crate::action::Action;

/// An opened dataset directory: its manifest, and clips loaded on demand.
///
/// # Example
/// ```
/// # fn main() -> Result<(), macs_core::data::DataError> {
/// use macs_core::data::{Clip, ClipEntry, Dataset, Manifest, Split, SubjectEntry};
/// let dir = tempfile::tempdir().expect("a temporary directory");
/// std::fs::create_dir(dir.path().join("clips")).expect("a clips directory");
/// let clip = Clip::example(12, 1336)?;
/// let entry = ClipEntry::of(&clip, ClipEntry::file_name(clip.info()), Split::Train);
/// clip.write_npz(dir.path().join(&entry.file), false)?;
/// let subject = SubjectEntry { id: 0, name: "procedural-0".into(), parameters: Default::default() };
/// let manifest = Manifest { fps: 30.0, frames: 12, vertex_count: 1336, generator: "doc".into(),
///     seed: 7, subjects: vec![subject], clips: vec![entry] };
/// manifest.write(dir.path(), false)?;
///
/// let dataset = Dataset::open(dir.path())?;
/// for entry in dataset.clips(Some(Split::Train)) {
///     let clip = dataset.load(entry)?;
///     assert_eq!(clip.mass_kg(), entry.mass_kg);
/// }
/// # Ok(()) }
/// ```
#[derive(Debug, Clone)]
pub struct Dataset {
    dir: PathBuf,
    manifest: Manifest,
}

impl Dataset {
    /// Reads and validates `dir/manifest.json`. Clip files are not opened until loaded.
    pub fn open(dir: impl AsRef<Path>) -> Result<Dataset, DataError> {
        let dir = dir.as_ref().to_path_buf();
        let manifest = Manifest::read(&dir)?;
        Ok(Dataset { dir, manifest })
    }

    /// The dataset directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The manifest.
    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// The clip entries of one split, or all of them for `None`, in manifest order.
    pub fn clips(&self, split: Option<Split>) -> impl Iterator<Item = &ClipEntry> + '_ {
        self.manifest
            .clips
            .iter()
            .filter(move |entry| split.is_none_or(|s| entry.split == s))
    }

    /// Where the file of `entry` lies on disk.
    pub fn path_of(&self, entry: &ClipEntry) -> PathBuf {
        entry
            .file
            .split('/')
            .fold(self.dir.clone(), |path, name| path.join(name))
    }

    /// Loads the clip of `entry` and checks that it is the clip the manifest describes:
    /// subject, mass, action, take, seed, frame rate, frame count and vertex count.
    pub fn load(&self, entry: &ClipEntry) -> Result<Clip, DataError> {
        if let Err(reason) = super::manifest::check_relative_path(&entry.file) {
            let path = self.dir.join(MANIFEST_FILE);
            return Err(DataError::BadManifest { path, reason });
        }
        let path = self.path_of(entry);
        let clip = Clip::read_npz(&path)?;
        let (manifest, info) = (&self.manifest, clip.info());
        agree(&path, "subject", entry.subject, info.subject)?;
        agree(
            &path,
            "mass_kg",
            Approx(entry.mass_kg),
            Approx(info.mass_kg),
        )?;
        agree(&path, "action", entry.action, info.action)?;
        agree(&path, "take", entry.take, info.take)?;
        agree(&path, "seed", entry.seed, info.seed)?;
        agree(&path, "fps", Approx(manifest.fps), Approx(info.fps))?;
        agree(&path, "frames", manifest.frames, clip.frames())?;
        agree(
            &path,
            "vertex_count",
            manifest.vertex_count,
            clip.vertex_count(),
        )?;
        Ok(clip)
    }
}

/// `Ok` if the manifest's and the clip's value of `field` agree, else the mismatch.
fn agree<T: PartialEq + fmt::Display>(
    file: &Path,
    field: &'static str,
    manifest: T,
    clip: T,
) -> Result<(), DataError> {
    if manifest == clip {
        return Ok(());
    }
    Err(DataError::ManifestMismatch {
        file: file.to_path_buf(),
        field,
        manifest: manifest.to_string(),
        clip: clip.to_string(),
    })
}

/// A float compared to a relative 1e-9: a JSON number may be parsed a last bit off.
#[derive(Debug, Clone, Copy)]
struct Approx(f64);

impl PartialEq for Approx {
    fn eq(&self, other: &Approx) -> bool {
        (self.0 - other.0).abs() <= 1e-9 * self.0.abs().max(other.0.abs())
    }
}

impl fmt::Display for Approx {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl ClipEntry {
    /// The manifest entry that describes `clip`, stored at `file` (relative, `/`-separated).
    pub fn of(clip: &Clip, file: impl Into<String>, split: Split) -> ClipEntry {
        let info = clip.info();
        ClipEntry {
            file: file.into(),
            subject: info.subject,
            mass_kg: info.mass_kg,
            action: info.action,
            take: info.take,
            seed: info.seed,
            split,
        }
    }

    /// The conventional file of a clip: `clips/s{subject}_m{mass_kg}_{action}_t{take:02}.npz`,
    /// e.g. `clips/s0_m0.175_throw_t00.npz`. Unique per (subject, mass, action, take).
    pub fn file_name(info: &ClipInfo) -> String {
        format!(
            "clips/s{}_m{}_{}_t{:02}.npz",
            info.subject, info.mass_kg, info.action, info.take
        )
    }

    /// Whether `name` (a file name, without `clips/`) has the form [`Self::file_name`] gives,
    /// so that a capture can tell its own clips from whatever else a folder holds.
    pub fn is_clip_file_name(name: &str) -> bool {
        let Some(stem) = name.strip_suffix(".npz") else {
            return false;
        };
        let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
        match stem.split('_').collect::<Vec<_>>()[..] {
            [subject, mass, action, take] => {
                subject.strip_prefix('s').is_some_and(digits)
                    && mass
                        .strip_prefix('m')
                        .is_some_and(|m| m.parse::<f64>().is_ok_and(f64::is_finite))
                    && action.parse::<Action>().is_ok()
                    && take.strip_prefix('t').is_some_and(digits)
            }
            _ => false,
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::super::manifest::SubjectEntry;
    use super::*;

    /// A directory with two clips (one train, one test take) and their manifest.
    fn build_dataset(edit: impl FnOnce(&mut Manifest)) -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("clips")).unwrap();
        let mut clips = Vec::new();
        for (take, split) in [(0, Split::Train), (1, Split::TestTake)] {
            let mut parts = Clip::example(6, 21).unwrap().into_parts();
            parts.info.take = take;
            let clip = Clip::new(parts).unwrap();
            let entry = ClipEntry::of(&clip, ClipEntry::file_name(clip.info()), split);
            clip.write_npz(dir.path().join(&entry.file), false).unwrap();
            clips.push(entry);
        }
        let subject = SubjectEntry {
            id: 0,
            name: "s0".into(),
            parameters: Default::default(),
        };
        let mut manifest = Manifest {
            fps: 30.0,
            frames: 6,
            vertex_count: 21,
            generator: "test".into(),
            seed: 7,
            subjects: vec![subject],
            clips,
        };
        edit(&mut manifest);
        let json = serde_json::json!({ "format": "macs-capture", "version": 1 });
        let mut json = json.as_object().unwrap().clone();
        json.extend(
            serde_json::to_value(&manifest)
                .unwrap()
                .as_object()
                .unwrap()
                .clone(),
        );
        std::fs::write(
            dir.path().join(MANIFEST_FILE),
            serde_json::to_vec(&json).unwrap(),
        )
        .unwrap();
        dir
    }

    #[test]
    fn clips_are_listed_by_split_and_load_as_written() {
        let dir = build_dataset(|_| {});
        let dataset = Dataset::open(dir.path()).unwrap();
        assert_eq!(dataset.clips(None).count(), 2);
        let test: Vec<_> = dataset.clips(Some(Split::TestTake)).collect();
        assert_eq!(test.len(), 1);
        assert_eq!(test[0].file, "clips/s0_m0.175_throw_t01.npz");
        assert_eq!(dataset.clips(Some(Split::TestSubject)).count(), 0);
        let clip = dataset.load(test[0]).unwrap();
        assert_eq!((clip.info().take, clip.action()), (1, Action::Throw));
    }

    #[test]
    fn clip_file_names_are_told_from_other_files() {
        let dir = build_dataset(|_| {});
        let manifest = Dataset::open(dir.path()).unwrap().manifest().clone();
        for entry in &manifest.clips {
            let name = entry.file.strip_prefix("clips/").unwrap();
            assert!(ClipEntry::is_clip_file_name(name), "{name}");
        }
        assert!(ClipEntry::is_clip_file_name("s12_m5.5_circle_t19.npz"));
        for other in [
            "s0_m0.175_throw_t01.npz.tmp",
            "s0_m0.175_throw_t01.json",
            "notes.npz",
            "s0_m0.175_juggle_t01.npz",
            "s0_mheavy_throw_t01.npz",
            "s0_minf_throw_t01.npz",
            "sx_m1_throw_t01.npz",
            "s0_m1_throw_t.npz",
            "s0_m1_throw_t01_copy.npz",
            ".s0_m1_throw_t01.npz",
        ] {
            assert!(!ClipEntry::is_clip_file_name(other), "{other}");
        }
    }

    #[test]
    fn a_clip_that_disagrees_with_its_entry_is_an_error_naming_the_file() {
        let dir = build_dataset(|m| m.clips[1].mass_kg = 0.5);
        let dataset = Dataset::open(dir.path()).unwrap();
        assert!(dataset.load(&dataset.manifest().clips[0]).is_ok());
        let error = dataset.load(&dataset.manifest().clips[1]).unwrap_err();
        assert!(matches!(
            error,
            DataError::ManifestMismatch {
                field: "mass_kg",
                ..
            }
        ));
        assert!(
            error.to_string().contains("s0_m0.175_throw_t01.npz"),
            "{error}"
        );

        let dir = build_dataset(|m| m.vertex_count = 22);
        let dataset = Dataset::open(dir.path()).unwrap();
        let error = dataset.load(&dataset.manifest().clips[0]).unwrap_err();
        assert!(matches!(
            error,
            DataError::ManifestMismatch {
                field: "vertex_count",
                ..
            }
        ));
    }

    #[test]
    fn paths_that_escape_the_directory_are_refused() {
        let dir = build_dataset(|m| m.clips[0].file = "../clips/s0_m0.175_throw_t00.npz".into());
        let error = Dataset::open(dir.path()).unwrap_err();
        assert!(matches!(error, DataError::BadManifest { .. }), "{error}");
        assert!(error.to_string().contains(".."), "{error}");
        // An entry made up outside the manifest is checked too.
        let good = build_dataset(|_| {});
        let dataset = Dataset::open(good.path()).unwrap();
        let mut entry = dataset.manifest().clips[0].clone();
        entry.file = "../escape.npz".into();
        assert!(matches!(
            dataset.load(&entry),
            Err(DataError::BadManifest { .. })
        ));
    }
}
