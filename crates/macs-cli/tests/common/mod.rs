//! What the end-to-end tests of the `macs` binary share.

use std::path::Path;
use std::process::Command;

/// Runs `macs` with `args` in `dir`; returns (success, stdout, stderr).
pub fn macs(dir: &Path, args: &[&str]) -> (bool, String, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_macs"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the macs binary runs");
    (
        output.status.success(),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}
