//! [`Manifest`]: `manifest.json`, the table of contents of a dataset directory.
//!
//! It lists every clip with the facts a training run filters on (subject, mass, action, take,
//! split), so a loader can pick clips without opening them; [`Dataset::load`] then checks each
//! clip against its entry.
//!
//! [`Dataset::load`]: super::Dataset::load

use std::collections::BTreeSet;
use std::path::{Component, Path};

use serde::{Deserialize, Serialize};

use super::error::DataError;
use crate::action::Action;
use crate::export::write_atomic;

/// The file name of the manifest inside a dataset directory.
pub const MANIFEST_FILE: &str = "manifest.json";
/// The value of the manifest's `"format"` field.
pub const MANIFEST_FORMAT: &str = "macs-capture";
/// The manifest version this code reads and writes.
pub const MANIFEST_VERSION: u32 = 1;

/// Which part of the evaluation protocol a clip belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    /// Training data.
    Train,
    /// Held-out takes of subjects that are also in training.
    TestTake,
    /// Every take of subjects never seen in training.
    TestSubject,
}

/// One performer. Free-form parameters (hand size, style) sit beside `id` and `name`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SubjectEntry {
    /// The id clips refer to.
    pub id: u32,
    /// A human-readable name.
    pub name: String,
    /// Any other fields of the subject's JSON object, kept as they are.
    #[serde(flatten)]
    pub parameters: serde_json::Map<String, serde_json::Value>,
}

/// What the manifest says about one clip file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClipEntry {
    /// Path of the NPZ file relative to the dataset directory, `/`-separated, e.g.
    /// `clips/s0_m0.175_throw_t00.npz`.
    pub file: String,
    /// Subject id, one of [`Manifest::subjects`].
    pub subject: u32,
    /// Object mass in kilograms.
    pub mass_kg: f64,
    /// What the hands do.
    pub action: Action,
    /// Take number.
    pub take: u32,
    /// Generator seed of the take.
    pub seed: u64,
    /// Which split the clip is in.
    pub split: Split,
}

/// The contents of `manifest.json`, less `"format"` and `"version"`, which are implied.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Frames per second of every clip.
    pub fps: f64,
    /// Frames per clip.
    pub frames: usize,
    /// Vertices per hand mesh (the V of `contacts.npy`).
    pub vertex_count: usize,
    /// How the dataset was made: a command line, or a description of the capture.
    pub generator: String,
    /// Seed of the whole generator run (0 for a real capture).
    pub seed: u64,
    /// Every subject.
    pub subjects: Vec<SubjectEntry>,
    /// Every clip.
    pub clips: Vec<ClipEntry>,
}

/// The fields every version of the manifest has, read first.
#[derive(Deserialize)]
struct Header {
    format: String,
    version: u64,
}

/// The JSON object on disk: the format name and version first, then the manifest's fields.
#[derive(Serialize, Deserialize)]
struct OnDisk<M> {
    format: String,
    version: u64,
    #[serde(flatten)]
    manifest: M,
}

impl Manifest {
    /// Validates the manifest and writes it to `dir/manifest.json` atomically, refusing to
    /// replace an existing one unless `overwrite`.
    pub fn write(&self, dir: impl AsRef<Path>, overwrite: bool) -> Result<(), DataError> {
        let path = dir.as_ref().join(MANIFEST_FILE);
        self.validate().map_err(|reason| DataError::BadManifest {
            path: path.clone(),
            reason,
        })?;
        let on_disk = OnDisk {
            format: MANIFEST_FORMAT.to_owned(),
            version: MANIFEST_VERSION.into(),
            manifest: self,
        };
        let mut json = serde_json::to_vec_pretty(&on_disk).map_err(|source| DataError::Json {
            path: path.clone(),
            source,
        })?;
        json.push(b'\n');
        write_atomic(&path, &json, overwrite)?;
        Ok(())
    }

    /// Reads and validates `dir/manifest.json`.
    pub fn read(dir: impl AsRef<Path>) -> Result<Manifest, DataError> {
        let path = dir.as_ref().join(MANIFEST_FILE);
        let text = std::fs::read(&path).map_err(|source| DataError::Io {
            path: path.clone(),
            source,
        })?;
        Manifest::from_json(&text).map_err(|error| match error {
            // Name the file rather than "manifest.json".
            DataError::Json { source, .. } => DataError::Json { path, source },
            DataError::BadManifest { reason, .. } => DataError::BadManifest { path, reason },
            other => other.in_file(path),
        })
    }

    /// Parses and validates manifest JSON. The format and version are checked before the
    /// rest, so a newer manifest says so instead of failing on a field it does not have.
    pub fn from_json(json: &[u8]) -> Result<Manifest, DataError> {
        let path = || MANIFEST_FILE.into();
        let json_error = |source| DataError::Json {
            path: path(),
            source,
        };
        let value: serde_json::Value = serde_json::from_slice(json).map_err(json_error)?;
        let header: Header = serde_json::from_value(value.clone()).map_err(json_error)?;
        if header.format != MANIFEST_FORMAT {
            let reason = format!("format is {:?}, not {MANIFEST_FORMAT:?}", header.format);
            return Err(DataError::BadManifest {
                path: path(),
                reason,
            });
        }
        if header.version != u64::from(MANIFEST_VERSION) {
            return Err(DataError::UnsupportedVersion {
                found: header.version,
                supported: MANIFEST_VERSION,
            });
        }
        let on_disk: OnDisk<Manifest> = serde_json::from_value(value).map_err(json_error)?;
        let manifest = on_disk.manifest;
        manifest
            .validate()
            .map_err(|reason| DataError::BadManifest {
                path: path(),
                reason,
            })?;
        Ok(manifest)
    }

    /// The first broken rule, if any: positive sizes, unique subject ids and clip files,
    /// clip files that stay inside the directory, known subjects, positive masses.
    fn validate(&self) -> Result<(), String> {
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(format!("fps {} must be finite and positive", self.fps));
        }
        if self.frames == 0 || self.vertex_count == 0 {
            return Err("frames and vertex_count must be at least 1".into());
        }
        let mut subjects = BTreeSet::new();
        for subject in &self.subjects {
            if !subjects.insert(subject.id) {
                return Err(format!("subject id {} is listed twice", subject.id));
            }
        }
        let mut files = BTreeSet::new();
        for clip in &self.clips {
            check_relative_path(&clip.file)?;
            if !files.insert(clip.file.as_str()) {
                return Err(format!("clip file {:?} is listed twice", clip.file));
            }
            if !subjects.contains(&clip.subject) {
                return Err(format!(
                    "{}: subject {} is not in subjects",
                    clip.file, clip.subject
                ));
            }
            if !(clip.mass_kg.is_finite() && clip.mass_kg > 0.0) {
                return Err(format!(
                    "{}: mass_kg {} must be positive",
                    clip.file, clip.mass_kg
                ));
            }
        }
        // The unseen-subject test means nothing if training saw the subject.
        let unseen: BTreeSet<u32> = self
            .clips
            .iter()
            .filter(|c| c.split == Split::TestSubject)
            .map(|c| c.subject)
            .collect();
        if let Some(clip) = self
            .clips
            .iter()
            .find(|c| c.split != Split::TestSubject && unseen.contains(&c.subject))
        {
            return Err(format!(
                "{}: subject {} has test_subject clips, so it must have no clips in another split",
                clip.file, clip.subject
            ));
        }
        Ok(())
    }
}

/// A clip path must name a `.npz` file below the dataset directory: relative, `/`-separated,
/// made of plain names only (no `..`, `.`, root, drive or backslash), so that it cannot
/// escape the directory and one file has one spelling.
pub(super) fn check_relative_path(file: &str) -> Result<(), String> {
    // Each part by itself as well: `components()` drops an inner `.`, which would give
    // `clips/./a.npz` a second spelling of `clips/a.npz` past the duplicate check.
    let plain = !file.contains('\\')
        && !file
            .split('/')
            .any(|part| part.is_empty() || part == "." || part == "..")
        && Path::new(file)
            .components()
            .all(|c| matches!(c, Component::Normal(_)));
    if !plain {
        return Err(format!(
            "clip file {file:?} must be a relative path of plain names below the dataset \
             directory (no '..', '.', leading '/' or '\\')"
        ));
    }
    if !file.ends_with(".npz") {
        return Err(format!("clip file {file:?} is not a .npz file"));
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn build_manifest() -> Manifest {
        let entry = |file: &str, take, split| ClipEntry {
            file: file.into(),
            subject: 0,
            mass_kg: 0.175,
            action: Action::Throw,
            take,
            seed: 7,
            split,
        };
        let mut parameters = serde_json::Map::new();
        parameters.insert("hand_scale".into(), serde_json::json!(1.05));
        Manifest {
            fps: 30.0,
            frames: 12,
            vertex_count: 1339,
            generator: "macs generate --seed 7".into(),
            seed: 7,
            subjects: vec![SubjectEntry {
                id: 0,
                name: "procedural-0".into(),
                parameters,
            }],
            clips: vec![
                entry("clips/s0_m0.175_throw_t00.npz", 0, Split::Train),
                entry("clips/s0_m0.175_throw_t01.npz", 1, Split::TestTake),
            ],
        }
    }

    #[test]
    fn a_manifest_round_trips_through_its_file() {
        let dir = tempfile::tempdir().unwrap();
        let manifest = build_manifest();
        manifest.write(dir.path(), false).unwrap();
        assert_eq!(Manifest::read(dir.path()).unwrap(), manifest);
        let text = std::fs::read_to_string(dir.path().join(MANIFEST_FILE)).unwrap();
        assert!(text.starts_with("{\n  \"format\": \"macs-capture\",\n  \"version\": 1,"));
        assert!(text.contains("\"split\": \"test_take\"") && text.contains("\"hand_scale\""));
        assert!(matches!(
            manifest.write(dir.path(), false),
            Err(DataError::Write(_))
        ));
    }

    #[test]
    fn broken_rules_are_refused() {
        let bad_file = |file: &str| {
            let mut m = build_manifest();
            m.clips[0].file = file.into();
            m
        };
        let refused = [
            bad_file("../outside.npz"),
            bad_file("clips/../../outside.npz"),
            bad_file("/etc/clip.npz"),
            bad_file("./clips/a.npz"),
            // A second spelling of a listed clip, which `components()` alone let through.
            bad_file("clips/./s0_m0.175_throw_t01.npz"),
            bad_file("clips//a.npz"),
            bad_file("clips\\a.npz"),
            bad_file("clips/a.json"),
            bad_file("clips/s0_m0.175_throw_t01.npz"), // now listed twice
            // Subject 0 trains, so it cannot also be the unseen subject.
            Manifest {
                clips: build_manifest()
                    .clips
                    .into_iter()
                    .map(|c| ClipEntry {
                        split: if c.take == 1 {
                            Split::TestSubject
                        } else {
                            c.split
                        },
                        ..c
                    })
                    .collect(),
                ..build_manifest()
            },
            Manifest {
                frames: 0,
                ..build_manifest()
            },
        ];
        for manifest in refused {
            let json = serde_json::to_vec(&OnDisk {
                format: MANIFEST_FORMAT.into(),
                version: 1,
                manifest: &manifest,
            })
            .unwrap();
            let error = Manifest::from_json(&json).unwrap_err();
            assert!(matches!(error, DataError::BadManifest { .. }), "{error}");
            let dir = tempfile::tempdir().unwrap();
            assert!(manifest.write(dir.path(), false).is_err());
        }
        let other = br#"{"format": "something-else", "version": 1}"#;
        assert!(matches!(
            Manifest::from_json(other),
            Err(DataError::BadManifest { .. })
        ));
        let newer = br#"{"format": "macs-capture", "version": 2, "layout": "new"}"#;
        assert!(matches!(
            Manifest::from_json(newer),
            Err(DataError::UnsupportedVersion { found: 2, .. })
        ));
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(MANIFEST_FILE), b"{\"format\": ").unwrap();
        let error = Manifest::read(dir.path()).unwrap_err();
        assert!(
            error.to_string().contains(&*dir.path().to_string_lossy()),
            "{error}"
        );
    }
}
