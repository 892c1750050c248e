//! Atomic file output: write beside the target, flush to disk, then rename over it.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Why an output file could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WriteError {
    /// The file exists and overwriting was not asked for.
    #[error("{path} already exists (pass --force / overwrite to replace it)")]
    AlreadyExists {
        /// The target path.
        path: PathBuf,
    },
    /// The path is empty or names a directory: nothing a file could be written to.
    #[error("cannot write to \"{}\": it names a directory, or no file at all", path.display())]
    NotAFile {
        /// The target path.
        path: PathBuf,
    },
    /// The directory the file should go in does not exist.
    #[error("the directory of {path} does not exist")]
    MissingDirectory {
        /// The target path.
        path: PathBuf,
    },
    /// The operating system refused (permissions, disk full, ...).
    #[error("could not write {path}: {source}")]
    Io {
        /// The path being written.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
}

/// Distinguishes temporary files of concurrent writers within one process.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` so that readers see either the old file or the complete new one.
///
/// The data goes to a hidden temporary file in the same directory (so the final rename stays on
/// one file system and is atomic), is synced, and is renamed over `path`. On any error the
/// temporary file is removed. With `overwrite == false` an existing `path` is an error, and
/// the file is put in place by a hard link, which the system refuses when `path` exists: a
/// file that appears between the check and the write (another shard of a batch writing the
/// same name) is not replaced either.
pub fn write_atomic(path: &Path, bytes: &[u8], overwrite: bool) -> Result<(), WriteError> {
    check_names_a_file(path)?;
    if !overwrite && path.exists() {
        return Err(WriteError::AlreadyExists {
            path: path.to_path_buf(),
        });
    }
    let temp = temporary_beside(path)?;
    let result = (|| {
        let mut file = fs::File::create(&temp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        if overwrite {
            fs::rename(&temp, path)
        } else {
            put_in_place_unless_taken(&temp, path)
        }
    })();
    match result {
        Ok(()) => Ok(()),
        Err(source) => {
            // Best effort: the temporary file may not even exist.
            let _ = fs::remove_file(&temp);
            Err(match source.kind() {
                std::io::ErrorKind::AlreadyExists => WriteError::AlreadyExists {
                    path: path.to_path_buf(),
                },
                _ => WriteError::Io {
                    path: path.to_path_buf(),
                    source,
                },
            })
        }
    }
}

/// Moves `temp` to `path` unless `path` exists, atomically where the file system has hard
/// links; elsewhere (FAT, some network shares) a rename after the caller's check.
fn put_in_place_unless_taken(temp: &Path, path: &Path) -> std::io::Result<()> {
    match fs::hard_link(temp, path) {
        Ok(()) => {
            // The file is in place: a temporary name left behind is a leftover, not a failure.
            let _ = fs::remove_file(temp);
            Ok(())
        }
        Err(error) if error.kind() == std::io::ErrorKind::AlreadyExists => Err(error),
        Err(_) => fs::rename(temp, path),
    }
}

/// Checks that [`write_atomic`] could create `path`, by creating and removing the temporary
/// file it would use.
///
/// Batch jobs call this before minutes of work, so a directory the operating system will not
/// let us write into (permissions, a read-only file system) fails at once and not after the
/// synthesis. Nothing is left behind.
pub fn check_writable(path: &Path) -> Result<(), WriteError> {
    check_names_a_file(path)?;
    let temp = temporary_beside(path)?;
    fs::File::create(&temp)
        .and_then(|_| fs::remove_file(&temp))
        .map_err(|source| WriteError::Io {
            path: path.to_path_buf(),
            source,
        })
}

/// The file name a temporary file of [`write_atomic`] was writing (`.NAME.PID-N.tmp` →
/// `NAME`), or `None` for any other name: what a folder's cleanup may remove after a kill.
pub fn temporary_target(file_name: &str) -> Option<&str> {
    let (target, writer) = file_name
        .strip_prefix('.')?
        .strip_suffix(".tmp")?
        .rsplit_once('.')?;
    let (pid, counter) = writer.split_once('-')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    (digits(pid) && digits(counter) && !target.is_empty()).then_some(target)
}

/// An empty path, or one naming a directory, would otherwise get "already exists" or the
/// operating system's "No such file or directory" for a file it never named.
fn check_names_a_file(path: &Path) -> Result<(), WriteError> {
    if path.file_name().is_none() || path.is_dir() {
        return Err(WriteError::NotAFile {
            path: path.to_path_buf(),
        });
    }
    Ok(())
}

/// A hidden, unique file name in `path`'s directory, which must exist.
///
/// Beside the target, so that the final rename stays on one file system and is atomic.
fn temporary_beside(path: &Path) -> Result<PathBuf, WriteError> {
    let directory = match path.parent() {
        Some(d) if d.as_os_str().is_empty() => Path::new("."),
        Some(d) => d,
        None => Path::new("."),
    };
    if !directory.is_dir() {
        return Err(WriteError::MissingDirectory {
            path: path.to_path_buf(),
        });
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    Ok(directory.join(format!(
        ".{name}.{}-{}.tmp",
        std::process::id(),
        TEMP_COUNTER.fetch_add(1, Ordering::Relaxed)
    )))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn writes_replaces_and_refuses_as_asked() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        write_atomic(&path, b"one", false).unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"one");
        assert!(matches!(
            write_atomic(&path, b"two", false),
            Err(WriteError::AlreadyExists { .. })
        ));
        write_atomic(&path, b"two", true).unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"two");
        // No temporary file is left behind.
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn temporary_names_lead_back_to_their_target() {
        let dir = tempfile::tempdir().unwrap();
        let temp = temporary_beside(&dir.path().join("clip.npz")).unwrap();
        let name = temp.file_name().unwrap().to_str().unwrap();
        assert_eq!(temporary_target(name), Some("clip.npz"));
        for other in [
            "clip.npz",
            ".clip.npz",
            ".clip.npz.tmp",
            ".clip.npz.x-1.tmp",
            "..1-2.tmp",
        ] {
            assert_eq!(temporary_target(other), None, "{other}");
        }
    }

    #[test]
    fn a_file_that_appears_after_the_check_is_not_replaced() {
        // What happens when another writer creates the target between write_atomic's check
        // and its final step: the link is refused and the other writer's file stays.
        let dir = tempfile::tempdir().unwrap();
        let (temp, path) = (dir.path().join(".out.tmp"), dir.path().join("out.txt"));
        fs::write(&temp, b"mine").unwrap();
        fs::write(&path, b"theirs").unwrap();
        let error = put_in_place_unless_taken(&temp, &path).unwrap_err();
        assert_eq!(error.kind(), std::io::ErrorKind::AlreadyExists);
        assert_eq!(fs::read(&path).unwrap(), b"theirs");
        fs::remove_file(&path).unwrap();
        put_in_place_unless_taken(&temp, &path).unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"mine");
        assert!(!temp.exists());
    }

    #[test]
    fn a_missing_directory_is_an_error_and_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("nope").join("out.txt");
        assert!(matches!(
            write_atomic(&path, b"x", false),
            Err(WriteError::MissingDirectory { .. })
        ));
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
        assert!(matches!(
            check_writable(&path),
            Err(WriteError::MissingDirectory { .. })
        ));
    }

    #[test]
    fn a_directory_or_an_empty_path_is_not_a_file_to_write() {
        let dir = tempfile::tempdir().unwrap();
        for path in [dir.path(), Path::new(""), Path::new("..")] {
            for result in [write_atomic(path, b"x", true), check_writable(path)] {
                let error = result.unwrap_err();
                assert!(matches!(error, WriteError::NotAFile { .. }), "{error}");
            }
        }
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn the_writability_check_leaves_nothing_and_fails_where_the_system_refuses() {
        let dir = tempfile::tempdir().unwrap();
        check_writable(&dir.path().join("out.txt")).unwrap();
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
        // sysfs refuses new files even to root, so this holds in CI, which runs as root.
        let sys = Path::new("/sys/macs-out.txt");
        if Path::new("/sys").is_dir() {
            assert!(matches!(check_writable(sys), Err(WriteError::Io { .. })));
            assert!(matches!(
                write_atomic(sys, b"x", false),
                Err(WriteError::Io { .. })
            ));
        }
    }
}
