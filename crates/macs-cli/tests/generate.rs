//! `macs generate` end to end: one clip written as JSON and NPZ with the same arrays, a seeded
//! result that repeats, and every bad input refused with a message and no output file.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;

use common::macs;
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
    let inputs = ["one.csv", "same.csv", "nan.csv", "broken.obj"];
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
    ];
    for (extra, message) in cases {
        let mut args = vec!["generate", "--action", "lift", "--out", "clip.json"];
        args.extend(*extra);
        let (ok, _, stderr) = macs(dir.path(), &args);
        assert!(!ok, "{extra:?} succeeded");
        assert!(stderr.contains(message), "{extra:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{extra:?}: {stderr}");
        let mut keep = inputs.to_vec();
        keep.sort_unstable();
        only(dir.path(), &keep);
    }
    let outputs: &[(&str, &str)] = &[
        ("clip.txt", "must end in .glb, .json or .npz"),
        ("no/such/dir/clip.json", "no/such/dir/clip.json"),
    ];
    for (out, message) in outputs {
        let args = ["generate", "--mass", "2", "--action", "hold", "--out", out];
        let (ok, _, stderr) = macs(dir.path(), &args);
        assert!(!ok && stderr.contains(message), "{out}: {stderr}");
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
        stderr.contains("warning") && stderr.contains("extrapolation"),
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
