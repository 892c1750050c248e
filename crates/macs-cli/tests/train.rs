//! `macs train` end to end on a tiny dataset: outputs, resume (also after SIGKILL), refusals.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{kill_when, macs};

const CAPTURE: [&str; 13] = [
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

#[test]
fn trains_resumes_and_refuses_what_it_cannot_continue() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, _, stderr) = macs(dir.path(), &CAPTURE);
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

    // An ablation trains into its own folder, and `macs pack` halves it like the others.
    let (ok, _, stderr) = train(&["--steps", "1", "--without", "vel"]);
    assert!(ok, "{stderr}");
    let (ok, stdout, stderr) = macs(dir.path(), &["pack", "--from", "runs", "--out", "packed"]);
    assert!(ok, "{stderr}");
    for folder in ["traj", "traj_no_vel"] {
        assert!(stdout.contains(&format!("{folder}: ")), "{stdout}");
        let size = |root: &str| {
            let path = dir.path().join(root).join(folder).join("weights.bpk");
            std::fs::metadata(path).unwrap().len() as f64
        };
        let ratio = size("packed") / size("runs");
        assert!((0.45..0.55).contains(&ratio), "{folder}: {ratio}");
    }
    // Packing in place, even spelled differently, is refused and leaves the f32 weights.
    let before = std::fs::read(dir.path().join("runs/traj/weights.bpk")).unwrap();
    let (ok, _, stderr) = macs(dir.path(), &["pack", "--from", "runs", "--out", "./runs/"]);
    assert!(!ok && stderr.contains("keep the f32 weights"), "{stderr}");
    let after = std::fs::read(dir.path().join("runs/traj/weights.bpk")).unwrap();
    assert_eq!(before, after);

    // A folder that fails to pack (a HandDiff folder holding TrajDiff's files) leaves --out
    // unwritten, though other folders packed fine before it was reached.
    let runs = dir.path().join("runs");
    std::fs::create_dir_all(runs.join("hand")).unwrap();
    for file in ["config.json", "weights.bpk"] {
        std::fs::copy(runs.join("traj").join(file), runs.join("hand").join(file)).unwrap();
    }
    let (ok, _, stderr) = macs(dir.path(), &["pack", "--from", "runs", "--out", "packed2"]);
    assert!(!ok && stderr.contains("packing hand"), "{stderr}");
    assert!(!dir.path().join("packed2").exists());
    // An unfinished run and a folder train never writes are left out, with a note; packing
    // again replaces each network folder whole and leaves nothing hidden behind.
    std::fs::remove_dir_all(runs.join("hand")).unwrap();
    std::fs::create_dir_all(runs.join("ratio/checkpoint")).unwrap();
    std::fs::create_dir_all(runs.join("traj_copy")).unwrap();
    std::fs::copy(
        runs.join("traj/weights.bpk"),
        runs.join("traj_copy/weights.bpk"),
    )
    .unwrap();
    let packed = dir.path().join("packed");
    let first = std::fs::read(packed.join("traj/weights.bpk")).unwrap();
    std::fs::write(packed.join("traj/stale.txt"), b"from before").unwrap();
    let (ok, _, stderr) = macs(dir.path(), &["pack", "--from", "runs", "--out", "packed"]);
    assert!(ok, "{stderr}");
    assert!(
        stderr.contains("ratio is an unfinished training run"),
        "{stderr}"
    );
    assert!(stderr.contains("traj_copy is not a folder"), "{stderr}");
    assert_eq!(
        std::fs::read(packed.join("traj/weights.bpk")).unwrap(),
        first
    );
    assert!(!packed.join("traj/stale.txt").exists());
    let mut names: Vec<String> = std::fs::read_dir(&packed)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["traj", "traj_no_vel"]);
    std::fs::remove_dir_all(runs.join("ratio")).unwrap();
    std::fs::remove_dir_all(runs.join("traj_copy")).unwrap();

    // One half of a baseline trains alone, at the width asked for; the width is refused
    // for a network that is not a baseline.
    let (ok, _, stderr) = macs(
        dir.path(),
        &[
            "train",
            "vae-hand",
            "--data",
            "data",
            "--out",
            "runs",
            "--batch",
            "2",
            "--steps",
            "1",
            "--baseline-width",
            "16",
        ],
    );
    assert!(ok, "{stderr}");
    let config = std::fs::read_to_string(dir.path().join("runs/vae_hand/config.json")).unwrap();
    assert!(config.contains("\"base_channels\": 16"), "{config}");
    assert!(!dir.path().join("runs/vae_traj").exists());
    let (ok, _, stderr) = train(&["--steps", "4", "--baseline-width", "16"]);
    assert!(
        !ok && stderr.contains("--baseline-width applies to"),
        "{stderr}"
    );
    // A width no network can be built with is an error naming the reason, not a panic, and
    // leaves no files.
    let odd_width = "train vaegan-traj --data data --out runs_odd --steps 1 --baseline-width 30";
    let (ok, _, stderr) = macs(dir.path(), &odd_width.split(' ').collect::<Vec<_>>());
    assert!(
        !ok && stderr.starts_with("error: ") && stderr.contains("do not divide 30 channels"),
        "{stderr}"
    );
    assert!(!dir.path().join("runs_odd").exists());

    // TrajDiff's linear schedule can end at another β; the config records it, and the knob
    // is refused where it means nothing (the default cosine schedule, HandDiff) or gives a β
    // of 1 or more.
    let beta_end = |extra: &[&str]| {
        let mut args: Vec<&str> = "train traj --data data --out runs_beta --batch 2 --steps 1"
            .split(' ')
            .collect();
        args.extend(extra);
        macs(dir.path(), &args)
    };
    let (ok, _, stderr) = beta_end(&["--traj-schedule", "linear", "--traj-beta-end", "0.04"]);
    assert!(ok, "{stderr}");
    let config = std::fs::read_to_string(dir.path().join("runs_beta/traj/config.json")).unwrap();
    assert!(config.contains("\"beta_end\": 0.04"), "{config}");
    let (ok, _, stderr) = beta_end(&["--traj-beta-end", "0.04", "--restart"]);
    assert!(!ok && stderr.contains("linear schedule only"), "{stderr}");
    let linear_to = [
        "--traj-schedule",
        "linear",
        "--traj-beta-end",
        "1.5",
        "--restart",
    ];
    let (ok, _, stderr) = beta_end(&linear_to);
    assert!(
        !ok && stderr.starts_with("error: --traj-beta-end 1.5: beta at step")
            && stderr.contains("must lie strictly between 0 and 1"),
        "{stderr}"
    );
    let (ok, _, stderr) = macs(
        dir.path(),
        &[
            "train",
            "hand",
            "--data",
            "data",
            "--out",
            "runs_beta",
            "--traj-schedule",
            "linear",
            "--traj-beta-end",
            "0.04",
        ],
    );
    assert!(!ok && stderr.contains("applies to traj only"), "{stderr}");
    // The paper's ε objective with the cosine schedule (the default) is refused before any
    // work; with the paper's linear schedule it trains.
    let noise = |network: &str, extra: &[&str]| {
        let mut args = vec![
            "train",
            network,
            "--data",
            "data",
            "--out",
            "runs_eps",
            "--predict",
            "noise",
        ];
        args.extend(extra);
        macs(dir.path(), &args)
    };
    for network in ["traj", "hand"] {
        let (ok, _, stderr) = noise(network, &[]);
        assert!(
            !ok && stderr.contains("--predict noise with the cosine schedule"),
            "{stderr}"
        );
    }
    assert!(!dir.path().join("runs_eps").exists());
    let linear = ["--traj-schedule", "linear", "--steps", "1", "--batch", "2"];
    let (ok, _, stderr) = noise("traj", &linear);
    assert!(ok, "{stderr}");
    assert!(dir.path().join("runs_eps/traj/weights.bpk").exists());

    let (ok, _, stderr) = macs(
        dir.path(),
        &["train", "traj", "--data", "missing", "--out", "runs2"],
    );
    assert!(!ok && stderr.starts_with("error:"), "{stderr}");
    assert!(!dir.path().join("runs2/traj/weights.bpk").exists());
}

#[test]
fn a_run_killed_mid_training_resumes_to_the_same_weights() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, _, stderr) = macs(dir.path(), &CAPTURE);
    assert!(ok, "{stderr}");
    // Checkpoints every ~50 ms, so that the kill lands between (or inside) checkpoint writes.
    let args = |out: &'static str| {
        let mut args = vec!["train", "traj", "--data", "data", "--out", out];
        args.extend([
            "--steps",
            "120",
            "--batch",
            "2",
            "--checkpoint-min",
            "0.0008",
        ]);
        args
    };
    let (ok, _, stderr) = macs(dir.path(), &args("reference"));
    assert!(ok, "{stderr}");

    let state = dir.path().join("killed/traj/checkpoint/state.json");
    // Killed 150 ms after the first checkpoint: mid-run, among checkpoints ~50 ms apart.
    let first_checkpoint = std::cell::OnceCell::new();
    kill_when(dir.path(), &args("killed"), || {
        state.exists()
            && first_checkpoint
                .get_or_init(std::time::Instant::now)
                .elapsed()
                > std::time::Duration::from_millis(150)
    });
    assert!(
        !dir.path().join("killed/traj/weights.bpk").exists(),
        "killed before the end: nothing to test otherwise"
    );

    let (ok, stdout, stderr) = macs(dir.path(), &args("killed"));
    assert!(ok, "{stderr}");
    assert!(stdout.contains("120/120 steps"), "{stdout}");
    let read = |run: &str, file: &str| {
        std::fs::read(dir.path().join(run).join("traj").join(file)).unwrap()
    };
    assert!(
        read("killed", "weights.bpk") == read("reference", "weights.bpk"),
        "resumed weights differ from an uninterrupted run"
    );
    let losses = String::from_utf8(read("killed", "losses.csv")).unwrap();
    let steps: Vec<usize> = losses
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(
        steps,
        (0..120).collect::<Vec<_>>(),
        "one row per step, none repeated"
    );
}

#[test]
fn broken_datasets_are_refused_with_the_file_named() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, _, stderr) = macs(dir.path(), &CAPTURE);
    assert!(ok, "{stderr}");
    // A second capture with longer clips, to borrow a clip of another shape from.
    let mut longer = CAPTURE;
    longer[2] = "longer";
    longer[4] = "10";
    let (ok, _, stderr) = macs(dir.path(), &longer);
    assert!(ok, "{stderr}");

    let clips = |data: &str| -> Vec<std::path::PathBuf> {
        let mut clips: Vec<_> = std::fs::read_dir(dir.path().join(data).join("clips"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        clips.sort();
        clips
    };
    let train = || {
        macs(
            dir.path(),
            &[
                "train", "traj", "--data", "data", "--out", "runs", "--steps", "1",
            ],
        )
    };
    let victim = clips("data")[0].clone();
    let name = victim.file_name().unwrap().to_string_lossy().into_owned();
    let original = std::fs::read(&victim).unwrap();

    std::fs::write(&victim, &original[..original.len() / 2]).unwrap();
    let (ok, _, stderr) = train();
    assert!(!ok && stderr.contains(&name), "truncated clip: {stderr}");

    std::fs::copy(&clips("longer")[0], &victim).unwrap();
    let (ok, _, stderr) = train();
    assert!(
        !ok && stderr.contains(&name),
        "a clip of another length: {stderr}"
    );

    std::fs::write(&victim, &original).unwrap();
    let manifest = dir.path().join("data/manifest.json");
    let text = std::fs::read(&manifest).unwrap();
    std::fs::write(&manifest, &text[..text.len() / 3]).unwrap();
    let (ok, _, stderr) = train();
    assert!(
        !ok && stderr.contains("manifest.json"),
        "truncated manifest: {stderr}"
    );
    assert!(!dir.path().join("runs/traj/weights.bpk").exists());
    assert!(!stderr.contains("panicked"), "{stderr}");
}
