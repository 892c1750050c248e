//! `macs capture` end to end: a tiny dataset, its statistics and plot, and the refusals.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::macs;

const TINY: [&str; 8] = [
    "--takes",
    "1",
    "--subjects",
    "0",
    "--masses",
    "0.175,4.9",
    "--actions",
    "hold,lift",
];

#[test]
fn captures_a_tiny_dataset_and_reports_its_trends() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["capture", "--out", "data", "--frames", "8", "--json"];
    args.extend(TINY);
    let (ok, stdout, stderr) = macs(dir.path(), &args);
    assert!(ok, "{stderr}");
    let summary: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(summary["clips"], 4);
    assert!(dir.path().join("data/manifest.json").is_file());

    // Again without --force: refused, and the dataset is left alone.
    let (ok, _, stderr) = macs(dir.path(), &args);
    assert!(!ok);
    assert!(stderr.contains("--force"), "{stderr}");
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("data/manifest.json")).unwrap())
            .unwrap();
    // The command as run, not the path the binary was called by.
    let generator = manifest["generator"].as_str().unwrap();
    assert!(
        generator.starts_with("macs capture --out data"),
        "{generator}"
    );

    // --force regenerates a dataset, not a folder that happens to hold a manifest.json.
    let web = dir.path().join("web");
    std::fs::create_dir(&web).unwrap();
    std::fs::write(web.join("manifest.json"), br#"{"name": "my app"}"#).unwrap();
    let mut forced = vec!["capture", "--out", "web", "--frames", "8", "--force"];
    forced.extend(TINY);
    let (ok, _, stderr) = macs(dir.path(), &forced);
    assert!(
        !ok && stderr.contains("not a MACS dataset's manifest"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read(web.join("manifest.json")).unwrap(),
        br#"{"name": "my app"}"#
    );
    assert!(!web.join("clips").exists());

    let (ok, stdout, stderr) = macs(
        dir.path(),
        &["capture", "--stats", "data", "--plot", "trends.png"],
    );
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("peak speed") && stdout.contains("monotone"),
        "{stdout}"
    );
    let png = std::fs::read(dir.path().join("trends.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");

    // The statistics of a selection count exactly the clips it holds.
    let clips_of = |selection: &[&str]| -> u64 {
        let mut args = vec!["capture", "--stats", "data", "--json"];
        args.extend(selection);
        let (ok, stdout, stderr) = macs(dir.path(), &args);
        if !ok {
            assert!(stderr.contains("no clip"), "{selection:?}: {stderr}");
            return 0;
        }
        let masses: Vec<serde_json::Value> = serde_json::from_str(stdout.trim()).unwrap();
        masses.iter().map(|m| m["clips"].as_u64().unwrap()).sum()
    };
    let train = clips_of(&["--split", "train"]);
    let held_out = clips_of(&["--split", "held-out"]);
    assert_eq!(train + held_out, 4);
    assert_eq!(
        clips_of(&["--split", "test-take"]) + clips_of(&["--split", "test-subject"]),
        held_out
    );
    assert_eq!(clips_of(&["--subjects", "0"]), 4);
    assert_eq!(clips_of(&["--subjects", "3"]), 0);
}

#[test]
fn the_last_subject_listed_is_the_unseen_one() {
    let dir = tempfile::tempdir().unwrap();
    let capture =
        "capture --out data --frames 8 --takes 1 --subjects 4,1 --masses 1 --actions hold";
    let (ok, _, stderr) = macs(dir.path(), &capture.split(' ').collect::<Vec<_>>());
    assert!(ok, "{stderr}");
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("data/manifest.json")).unwrap())
            .unwrap();
    let splits: Vec<(u64, &str)> = manifest["clips"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c["subject"].as_u64().unwrap(), c["split"].as_str().unwrap()))
        .collect();
    assert_eq!(splits, [(4, "train"), (1, "test_subject")]);
}

#[test]
fn bad_requests_fail_with_a_message_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    for (args, expected) in [
        (vec!["capture", "--out", "a", "--masses", "-1"], "mass"),
        (vec!["capture", "--out", "b", "--masses", "nan"], "mass"),
        (
            vec!["capture", "--out", "c", "--actions", "juggle"],
            "unknown action",
        ),
        (vec!["capture", "--out", "d", "--takes", "0"], "take"),
        (
            vec!["capture", "--out", "e", "--training-only-masses", "2"],
            "mass 2 kg is listed twice",
        ),
        (vec!["capture", "--stats", "missing"], "missing"),
        (vec!["capture"], "--out"),
        (
            vec!["capture", "--out", "g", "--subjects", "0,1,0"],
            "subject 0 is listed twice",
        ),
        // Beyond subject 0's 92 N two-hand budget: refused before any take, even for holds
        // and for clips too short to reach a stroke, which never meet the take's own check.
        (
            vec![
                "capture",
                "--out",
                "h",
                "--masses",
                "10",
                "--subjects",
                "0",
                "--actions",
                "hold",
                "--frames",
                "8",
            ],
            "weighs more than subject 0 can hold",
        ),
        (
            vec!["capture", "--stats", "missing", "--takes", "3"],
            "cannot be used with",
        ),
    ] {
        let (ok, _, stderr) = macs(dir.path(), &args);
        assert!(!ok, "{args:?} succeeded");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
    for name in ["a", "b", "c", "d", "e", "g", "h"] {
        assert!(!dir.path().join(name).join("manifest.json").exists());
    }
    // A mass the subject can hold but not lift names the take, and says why once.
    let heavy = "capture --out f --masses 9.3 --subjects 0 --takes 1 --actions lift --frames 8";
    let (ok, _, stderr) = macs(dir.path(), &heavy.split(' ').collect::<Vec<_>>());
    assert!(!ok);
    assert!(
        stderr.contains("take 0 of subject 0 (lift, 9.3 kg)"),
        "{stderr}"
    );
    assert_eq!(stderr.matches("force budget").count(), 1, "{stderr}");
    assert!(!dir.path().join("f").join("manifest.json").exists());
}
