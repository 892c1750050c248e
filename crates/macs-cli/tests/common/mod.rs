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

/// Starts `macs` with `args` in `dir`, waits until `ready()` (polled every few ms, at most five
/// minutes), then SIGKILLs it: no destructor runs, as when a job is preempted.
#[allow(dead_code, reason = "not every test binary interrupts a run")]
pub fn kill_when(dir: &Path, args: &[&str], ready: impl Fn() -> bool) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_macs"))
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("the macs binary starts");
    let start = std::time::Instant::now();
    while !ready() {
        assert!(
            start.elapsed() < std::time::Duration::from_secs(300),
            "macs {args:?} never got ready"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().expect("the child can be killed");
    child.wait().expect("the child is reaped");
}
