//! `macs generate` end to end: one clip written as JSON and NPZ with the same arrays, a seeded
//! result that repeats at any thread count, every bad input refused with a message and no
//! output file, and a batch killed mid-run that resumes without a truncated file.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;
use std::process::Command;

use common::{kill_when, macs};
use macs::export::MotionRecord;

/// Nothing but `keep` in `dir`: a refused run left no partial or temporary file.
fn only(dir: &Path, keep: &[&str]) {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, keep, "files in {}", dir.display());
}

#[test]
fn bad_inputs_exit_non_zero_with_a_message_and_leave_no_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("one.csv"), "0,1,-0.3\n").unwrap();
    std::fs::write(dir.path().join("same.csv"), "0,1,-0.3\n0,1,-0.3\n").unwrap();
    std::fs::write(dir.path().join("nan.csv"), "0,1,-0.3\nnan,1,-0.3\n").unwrap();
    std::fs::write(dir.path().join("broken.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    std::fs::write(
        dir.path().join("centimetres.csv"),
        "-20,110,-35\n20,110,-35\n",
    )
    .unwrap();
    let inputs = [
        "one.csv",
        "same.csv",
        "nan.csv",
        "broken.obj",
        "centimetres.csv",
    ];
    let cases: &[(&[&str], &str)] = &[
        (&["--mass", "0"], "mass must be finite and positive"),
        (&["--mass=-1"], "mass must be finite and positive"),
        (&["--mass", "NaN"], "mass must be finite and positive"),
        (&["--mass", "inf"], "mass must be finite and positive"),
        (
            &["--mass", "2", "--trajectory", "one.csv"],
            "at least two distinct points",
        ),
        (
            &["--mass", "2", "--trajectory", "same.csv"],
            "at least two distinct points",
        ),
        (&["--mass", "2", "--trajectory", "nan.csv"], "not finite"),
        (
            &["--mass", "2", "--trajectory", "missing.csv"],
            "missing.csv",
        ),
        (&["--mass", "2", "--object", "broken.obj"], "broken.obj"),
        (&["--mass", "2", "--object", "teapot"], "no such mesh file"),
        (
            &["--mass", "2", "--mass-guidance=-1"],
            "guidance weight -1 is invalid",
        ),
        (
            &["--mass", "2", "--mass-guidance", "NaN"],
            "guidance weight NaN is invalid",
        ),
        (
            &["--mass", "2", "--mass-guidance", "1e30"],
            "mass guidance 1e30 is above 10",
        ),
        (
            &["--mass", "2", "--trajectory", "centimetres.csv"],
            "is the unit metres?",
        ),
    ];
    // One clip and a batch alike: a batch must not even create its folder.
    let outs: [&[&str]; 2] = [&["--out", "clip.json"], &["--out", "batch", "--count", "2"]];
    for ((extra, message), out) in cases.iter().flat_map(|case| outs.map(|out| (case, out))) {
        let mut args = vec!["generate", "--action", "lift"];
        args.extend(out);
        args.extend(*extra);
        let (ok, _, stderr) = macs(dir.path(), &args);
        assert!(!ok, "{extra:?} succeeded");
        assert!(stderr.contains(message), "{extra:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{extra:?}: {stderr}");
        let mut keep = inputs.to_vec();
        keep.sort_unstable();
        only(dir.path(), &keep);
    }
    // Outputs that cannot be written, whoever runs the test (root may write anywhere, but not
    // into a file as if it were a directory).
    let outputs: &[(&[&str], &str)] = &[
        (&["--out", "clip.txt"], "must end in .glb, .json or .npz"),
        (&["--out", "no/such/dir/clip.json"], "no/such/dir/clip.json"),
        (&["--out", "one.csv/clip.json"], "one.csv is a file"),
        (
            &["--out", "one.csv", "--count", "2", "--format", "json"],
            "one.csv: it is a file",
        ),
    ];
    for (extra, message) in outputs {
        let mut args = vec!["generate", "--mass", "2", "--action", "hold"];
        args.extend(*extra);
        let (ok, _, stderr) = macs(dir.path(), &args);
        assert!(!ok && stderr.contains(message), "{extra:?}: {stderr}");
        let mut keep = inputs.to_vec();
        keep.sort_unstable();
        only(dir.path(), &keep);
    }
    // A directory the system will not let even root write into (sysfs) is refused before the
    // synthesis, with the system's reason.
    if Path::new("/sys").is_dir() {
        for out in ["/sys/macs-clip.json", "/sys/macs-batch"] {
            let mut args = vec!["generate", "--mass", "2", "--action", "hold", "--out", out];
            if out.ends_with("batch") {
                args.extend(["--count", "2", "--format", "json"]);
            }
            let (ok, _, stderr) = macs(dir.path(), &args);
            // Creating a file there is "permission denied", a directory "not permitted".
            let refused = stderr.contains("ermission denied") || stderr.contains("not permitted");
            assert!(!ok && refused && stderr.contains(out), "{out}: {stderr}");
            assert!(!Path::new(out).exists());
        }
    }
    let (ok, _, stderr) = macs(
        dir.path(),
        &[
            "generate", "--mass", "2", "--action", "juggle", "--out", "a.json",
        ],
    );
    assert!(!ok && stderr.contains("juggle"), "{stderr}");
}

#[test]
fn one_clip_as_json_and_npz_holds_the_same_arrays_and_repeats_for_its_seed() {
    let dir = tempfile::tempdir().unwrap();
    // A short drawn path keeps this fast: no trajectory sampling, one HandDiff and one fit.
    std::fs::write(
        dir.path().join("line.csv"),
        "0,1.05,-0.35\n0.25,1.1,-0.35\n",
    )
    .unwrap();
    let generate = |out: &str, extra: &[&str]| {
        let mut args = vec![
            "generate",
            "--mass",
            "12",
            "--action",
            "move",
            "--seed",
            "5",
            "--trajectory",
            "line.csv",
            "--out",
            out,
        ];
        args.extend(extra);
        macs(dir.path(), &args)
    };
    let (ok, stdout, stderr) = generate("a.json", &[]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("a.json"), "{stdout}");
    assert!(
        stderr.contains("warning: 12 kg is outside 0.05–10 kg")
            && stderr.contains("trained on 0.05–5.5 kg")
            && stderr.contains("extrapolation"),
        "{stderr}"
    );
    let (ok, _, stderr) = generate("a.npz", &["--json"]);
    assert!(ok, "{stderr}");
    let json = MotionRecord::from_json_bytes(&std::fs::read(dir.path().join("a.json")).unwrap());
    let npz = MotionRecord::from_npz_bytes(&std::fs::read(dir.path().join("a.npz")).unwrap());
    let (json, npz) = (json.unwrap(), npz.unwrap());
    assert_eq!(json, npz);
    assert_eq!((json.mass_kg, json.seed, json.frames), (12.0, 5, 120));
    assert_eq!(json.warnings.len(), 1);
    // The object follows the drawn line from its first point to its last.
    let first = json.object_translation_m[0];
    let last = json.object_translation_m[json.frames - 1];
    assert!(
        (first[0] - 0.0).abs() < 1e-4 && (last[0] - 0.25).abs() < 1e-3,
        "{first:?} {last:?}"
    );
    // An existing file is refused, then replaced with --force by the same bytes.
    let (ok, _, stderr) = generate("a.json", &[]);
    assert!(!ok && stderr.contains("--force"), "{stderr}");
    let before = std::fs::read(dir.path().join("a.json")).unwrap();
    let (ok, _, stderr) = generate("a.json", &["--force"]);
    assert!(ok, "{stderr}");
    assert_eq!(
        std::fs::read(dir.path().join("a.json")).unwrap(),
        before,
        "same seed, same bytes"
    );
}

/// `macs generate ARGS` in `dir` with the pipeline's thread pools limited to `threads`.
fn generate_with_threads(dir: &Path, threads: usize, args: &[&str]) {
    let output = Command::new(env!("CARGO_BIN_EXE_macs"))
        .arg("generate")
        .args(args)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

#[test]
fn the_same_request_gives_the_same_bytes_at_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let base = ["--mass", "3", "--action", "lift", "--seed", "7"];
    for threads in [1, 2] {
        for format in ["glb", "npz"] {
            let out = format!("t{threads}.{format}");
            generate_with_threads(dir.path(), threads, &[&base[..], &["--out", &out]].concat());
        }
        // A batch runs its clips in parallel: the files must not depend on that either.
        let out = format!("batch{threads}");
        std::fs::create_dir(dir.path().join(&out)).unwrap();
        let batch = ["--count", "2", "--format", "json", "--out", &out];
        generate_with_threads(dir.path(), threads, &[&base[..], &batch].concat());
    }
    let read = |name: &str| std::fs::read(dir.path().join(name)).unwrap();
    for name in ["glb", "npz"] {
        assert!(
            read(&format!("t1.{name}")) == read(&format!("t2.{name}")),
            "{name} differs"
        );
    }
    for clip in ["clip_000000.json", "clip_000001.json"] {
        assert!(
            read(&format!("batch1/{clip}")) == read(&format!("batch2/{clip}")),
            "{clip} differs"
        );
    }
    // Clip 0 of the batch is the single request with the same seed.
    let single = MotionRecord::from_npz_bytes(&read("t1.npz")).unwrap();
    let first = MotionRecord::from_json_bytes(&read("batch1/clip_000000.json")).unwrap();
    assert_eq!(single, first);
}

#[test]
fn a_batch_killed_mid_run_resumes_with_only_the_missing_clips() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("clips")).unwrap();
    let args = [
        "generate",
        "--mass",
        "2",
        "--action",
        "hold",
        "--count",
        "6",
        "--format",
        "json",
        "--out",
        "clips",
        "--skip-existing",
    ];
    let clips = |dir: &Path| -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir.join("clips"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| !n.starts_with('.'))
            .collect();
        names.sort();
        names
    };
    kill_when(dir.path(), &args, || !clips(dir.path()).is_empty());
    let survivors = clips(dir.path());
    assert!(
        survivors.len() < 6,
        "killed too late to test anything: {survivors:?}"
    );
    let before: Vec<Vec<u8>> = survivors
        .iter()
        .map(|name| std::fs::read(dir.path().join("clips").join(name)).unwrap())
        .collect();
    for (name, bytes) in survivors.iter().zip(&before) {
        MotionRecord::from_json_bytes(bytes).unwrap_or_else(|e| panic!("{name} is broken: {e}"));
    }

    let (ok, stdout, stderr) = macs(dir.path(), &args);
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains(&format!("({} already there)", survivors.len())),
        "{stdout}"
    );
    let all = clips(dir.path());
    assert_eq!(all.len(), 6, "{all:?}");
    for (name, bytes) in survivors.iter().zip(&before) {
        let now = std::fs::read(dir.path().join("clips").join(name)).unwrap();
        assert!(now == *bytes, "{name} was rewritten");
    }
    for name in &all {
        let bytes = std::fs::read(dir.path().join("clips").join(name)).unwrap();
        MotionRecord::from_json_bytes(&bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}
