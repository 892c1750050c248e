//! `macs train` end to end on a tiny dataset: outputs, resume, refusals.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::macs;

#[test]
fn trains_resumes_and_refuses_what_it_cannot_continue() {
    let dir = tempfile::tempdir().unwrap();
    let capture = [
        "capture",
        "--out",
        "data",
        "--frames",
        "8",
        "--takes",
        "2",
        "--subjects",
        "0,1",
        "--masses",
        "0.175,4.9",
        "--actions",
        "lift",
    ];
    let (ok, _, stderr) = macs(dir.path(), &capture);
    assert!(ok, "{stderr}");

    let train = |extra: &[&str]| {
        let mut args = vec![
            "train", "traj", "--data", "data", "--out", "runs", "--batch", "2",
        ];
        args.extend(extra);
        macs(dir.path(), &args)
    };
    let (ok, _, stderr) = train(&["--steps", "3", "--json"]);
    assert!(ok, "{stderr}");
    for file in [
        "config.json",
        "weights.bpk",
        "losses.csv",
        "losses.png",
        "run.json",
    ] {
        assert!(dir.path().join("runs/traj").join(file).exists(), "{file}");
    }
    let losses = std::fs::read_to_string(dir.path().join("runs/traj/losses.csv")).unwrap();
    assert_eq!(losses.lines().count(), 4, "header and three steps");

    // The same command again finds the finished run; other settings are refused, not mixed.
    let (ok, stdout, stderr) = train(&["--steps", "3"]);
    assert!(ok && stdout.contains("3/3 steps"), "{stdout}{stderr}");
    let (ok, _, stderr) = train(&["--steps", "4"]);
    assert!(!ok && stderr.contains("different run settings"), "{stderr}");
    let (ok, _, stderr) = train(&["--steps", "4", "--restart"]);
    assert!(ok, "{stderr}");

    let (ok, _, stderr) = macs(
        dir.path(),
        &["train", "traj", "--data", "missing", "--out", "runs2"],
    );
    assert!(!ok && stderr.starts_with("error:"), "{stderr}");
    assert!(!dir.path().join("runs2/traj/weights.bpk").exists());
}
