//! Reading one trained network from the folder `macs train` wrote.

use std::path::Path;

use anyhow::Context;

/// `dir/<name>/config.json` and `weights.bpk`, or `None` when that folder holds no weights.
pub fn read_network(dir: &Path, name: &str) -> anyhow::Result<Option<(Vec<u8>, Vec<u8>)>> {
    let folder = dir.join(name);
    if !folder.join("weights.bpk").exists() {
        return Ok(None);
    }
    let read = |file: &str| {
        std::fs::read(folder.join(file)).with_context(|| format!("reading {name}/{file}"))
    };
    Ok(Some((read("config.json")?, read("weights.bpk")?)))
}
