//! Reading one trained network from the folder `macs train` wrote.

use std::path::Path;

use anyhow::{Context, bail};

/// `dir/<name>/config.json` and `weights.bpk`, or `None` when there is no such network: no
/// folder, or a run that has not finished (a checkpoint, no weights yet; said on stderr).
///
/// # Errors
///
/// A folder that holds one of the two files without the other and no checkpoint to explain
/// it (a copy gone wrong), or a file that cannot be read.
pub fn read_network(dir: &Path, name: &str) -> anyhow::Result<Option<(Vec<u8>, Vec<u8>)>> {
    let folder = dir.join(name);
    if !folder.exists() {
        return Ok(None);
    }
    let (config, weights) = (folder.join("config.json"), folder.join("weights.bpk"));
    match (config.is_file(), weights.is_file()) {
        (true, true) => {}
        (_, false) if folder.join("checkpoint").exists() => {
            eprintln!(
                "note: {} is an unfinished training run (a checkpoint, no weights.bpk yet); \
                 left out",
                folder.display()
            );
            return Ok(None);
        }
        (false, false) => return Ok(None),
        (has_config, _) => {
            let missing = if has_config {
                "weights.bpk"
            } else {
                "config.json"
            };
            bail!(
                "{} has no {missing}: a network needs both config.json and weights.bpk",
                folder.display()
            );
        }
    }
    let read =
        |path: &Path| std::fs::read(path).with_context(|| format!("reading {}", path.display()));
    Ok(Some((read(&config)?, read(&weights)?)))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn a_network_needs_both_files_unless_its_run_is_unfinished() {
        let dir = tempfile::tempdir().unwrap();
        let write = |path: &str| {
            let path = dir.path().join(path);
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(path, b"{}").unwrap();
        };
        assert!(read_network(dir.path(), "absent").unwrap().is_none());

        write("whole/config.json");
        write("whole/weights.bpk");
        assert!(read_network(dir.path(), "whole").unwrap().is_some());

        write("no_config/weights.bpk");
        let error = read_network(dir.path(), "no_config")
            .unwrap_err()
            .to_string();
        assert!(error.contains("no config.json"), "{error}");

        write("no_weights/config.json");
        let error = read_network(dir.path(), "no_weights")
            .unwrap_err()
            .to_string();
        assert!(error.contains("no weights.bpk"), "{error}");

        write("running/config.json");
        write("running/checkpoint/state.json");
        assert!(read_network(dir.path(), "running").unwrap().is_none());

        std::fs::create_dir(dir.path().join("empty")).unwrap();
        assert!(read_network(dir.path(), "empty").unwrap().is_none());
    }
}
