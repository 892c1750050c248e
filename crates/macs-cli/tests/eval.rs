//! `macs eval --quick` end to end on a tiny captured dataset: recognisers trained on it, every
//! table written (Markdown and JSON) with numbers inside their ranges, and the refusals.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::macs;

#[test]
fn a_quick_evaluation_writes_every_table() {
    let dir = tempfile::tempdir().unwrap();
    let run = |line: &str| {
        let args: Vec<&str> = line.split(' ').collect();
        let (ok, stdout, stderr) = macs(dir.path(), &args);
        assert!(ok, "macs {line}: {stderr}");
        stdout
    };
    run("capture --out data --takes 2 --subjects 0,4 --masses 4.9");
    run("train recognizers --data data --out weights --steps 20");
    // Barely trained baselines: enough to check that they take the diffusion models' place.
    run("train vae --data data --out weights --steps 2 --batch 4");
    run("train vaegan --data data --out weights --steps 2 --batch 4");
    let stdout = run(
        "eval --data data --weights weights --quick --sampler fast --out results.md --json results.json --plots plots",
    );
    let markdown = std::fs::read_to_string(dir.path().join("results.md")).unwrap();
    assert_eq!(markdown, stdout);
    for heading in [
        "Targets",
        "Table 4",
        "Mass sweep",
        "whole cascade",
        "Table 1",
        "Mass probe",
        "Table 2",
        "Table 3",
        "Table 5",
    ] {
        assert!(markdown.contains(heading), "no “{heading}” in:\n{markdown}");
    }
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("results.json")).unwrap()).unwrap();
    // The verdict comes first and covers every target of the measured tables: Table 2's
    // three and its ablations' three, Table 1's eight and the probe, Table 3's two, Table 4's
    // (traj_no_mass ships), the mass sweep's two and Table 5's. Table 3's ablations
    // (hand_no_vel, hand_no_acc) are not shipped, so its two are missed, not measured.
    assert!(markdown.find("## Targets").unwrap() < markdown.find("## Table 4").unwrap());
    let targets = report["targets"].as_array().unwrap();
    assert_eq!(targets.len(), 6 + 9 + 2 + 1 + 2 + 1, "{targets:#?}");
    for target in targets {
        assert!(target["met"].is_boolean(), "{target}");
    }
    let unmeasured: Vec<&serde_json::Value> = targets
        .iter()
        .filter(|t| t["measured"].as_str().unwrap().contains("not measured"))
        .collect();
    assert_eq!(unmeasured.len(), 2, "{unmeasured:#?}");
    assert!(
        unmeasured
            .iter()
            .all(|t| t["met"] == false && t["target"].as_str().unwrap().contains("Table 3"))
    );
    // Rendered again from its own JSON, the report comes out the same byte for byte, numbers
    // included (serde_json parses floats correctly rounded: its `float_roundtrip` feature).
    let again = run("eval --from-json results.json --out again.md --json again.json");
    assert_eq!(again, markdown);
    let read = |name: &str| std::fs::read_to_string(dir.path().join(name)).unwrap();
    assert_eq!(read("again.md"), markdown);
    assert_eq!(read("again.json"), read("results.json"));
    // The floor of Table 4: the training clips measured like a model. With one mass in the
    // data, its own training clips and all of them are the same pool.
    for row in report["trajectories"].as_array().unwrap() {
        let floor = row["acc_dist_training_m_s2"].as_f64().unwrap();
        assert!(floor.is_finite() && floor >= 0.0, "{row}");
        assert_eq!(row["acc_dist_training_any_mass_m_s2"].as_f64(), Some(floor));
    }
    // The sweep covers the trusted range with one draw per action (--quick) at every mass.
    let sweep = report["sweep"].as_array().unwrap();
    assert_eq!(sweep.len(), 12);
    assert_eq!(sweep[0]["mass_kg"].as_f64(), Some(0.05));
    assert_eq!(sweep[11]["mass_kg"].as_f64(), Some(10.0));
    for row in sweep {
        assert_eq!(row["draws"].as_u64(), Some(6), "{row}");
        assert!(row["peak_speed_m_s"].as_f64().unwrap() > 0.0, "{row}");
    }
    let rows = report["plausibility"].as_array().unwrap();
    let methods: Vec<&str> = rows.iter().map(|r| r["method"].as_str().unwrap()).collect();
    assert_eq!(
        methods,
        [
            "Ours",
            "Ours, the paper's fit weights",
            "Ours w/o L_touch",
            "Ours w/o L_col",
            "VAE",
            "VAE-GAN"
        ]
    );
    for row in rows {
        let m_col = row["plausibility"]["m_col_percent"].as_f64().unwrap();
        assert!((0.0..=100.0).contains(&m_col), "{row}");
        assert!(row["plausibility"]["m_dist_mm"].as_f64().unwrap() >= 0.0);
    }
    // The pipeline's stiffer L_col, aimed past the surface, leaves the hands shallower than
    // the paper's weights do on the same keypoints.
    let m_dist = |row: usize| rows[row]["plausibility"]["m_dist_mm"].as_f64().unwrap();
    assert!(m_dist(0) < m_dist(1), "{} vs {}", m_dist(0), m_dist(1));
    let variety = report["variety"]["rows"].as_array().unwrap();
    let sources: Vec<&str> = variety
        .iter()
        .map(|r| r["source"].as_str().unwrap())
        .collect();
    assert_eq!(sources, ["GT", "Training clips", "Ours", "VAE", "VAE-GAN"]);
    // Ground truth is the reference of the bone and jitter columns; the training clips, like
    // every generator, are measured against it.
    for column in ["bone_mean_deviation_mm", "hand_acc_dist_m_s2"] {
        assert!(variety[0][column].is_null(), "{}", variety[0]);
        for row in &variety[1..] {
            let value = row[column].as_f64().unwrap();
            assert!(value.is_finite() && value >= 0.0, "{column}: {row}");
        }
    }
    for row in variety {
        assert!(row["trajectory"]["diversity"]["mean"].as_f64().unwrap() > 0.0);
        // Every source here has hands, so each says how far they fall behind its throws.
        assert!(
            row["throw_opening_cm"].as_f64().unwrap().is_finite(),
            "{row}"
        );
    }
    // The captured throws let go: the object leaves both wrists behind.
    assert!(variety[0]["throw_opening_cm"].as_f64().unwrap() > 0.0);
    let probe = &report["probe"];
    let overall = probe["ours_percent"].as_f64().unwrap();
    assert!((0.0..=100.0).contains(&overall));
    // The per-action shares are of equal-sized groups, so they average to the whole.
    let per_action = probe["per_action_percent"].as_array().unwrap();
    let actions: Vec<&str> = per_action.iter().map(|a| a[0].as_str().unwrap()).collect();
    assert_eq!(actions, ["throw", "pass", "lift", "move", "circle", "hold"]);
    let mean = per_action
        .iter()
        .map(|a| a[1].as_f64().unwrap())
        .sum::<f64>()
        / 6.0;
    assert!((mean - overall).abs() < 1e-9, "{mean} vs {overall}");
    // The probe alone needs neither the cascade nor the other tables, and draws the same pairs.
    let alone = run(
        "eval --data data --weights weights --quick --sampler fast --tables probe --json probe.json",
    );
    assert!(
        alone.contains("Mass probe") && !alone.contains("Table 1"),
        "{alone}"
    );
    let alone: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("probe.json")).unwrap()).unwrap();
    assert_eq!(alone["probe"], *probe);
    // A report from before the probe was its own table kept it under Table 1's key.
    let mut old = report.clone();
    old["variety"]["probe"] = old["probe"].take();
    std::fs::write(dir.path().join("old.json"), old.to_string()).unwrap();
    assert_eq!(run("eval --from-json old.json"), markdown);
    for plot in ["accelerations", "contacts", "frames"] {
        let png = std::fs::read(dir.path().join(format!("plots/{plot}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{plot}");
    }
    let hands = report["hand_terms"]["rows"].as_array().unwrap();
    assert_eq!(
        hands[0]["variant"], "Ours",
        "the shipped HandDiff stands in"
    );
    let timing = report["timing"].as_array().unwrap();
    assert!(timing.last().unwrap()["mass_kg"].is_null(), "a pooled row");
}

#[test]
fn an_evaluation_without_recognisers_says_how_to_get_them() {
    let dir = tempfile::tempdir().unwrap();
    let args = |line: &'static str| line.split(' ').collect::<Vec<_>>();
    let capture =
        args("capture --out data --takes 1 --subjects 0,4 --masses 2 --actions lift --frames 8");
    let (ok, _, stderr) = macs(dir.path(), &capture);
    assert!(ok, "{stderr}");
    std::fs::create_dir(dir.path().join("empty")).unwrap();
    let eval = args("eval --data data --weights empty --tables variety --quick --out results.md");
    let (ok, _, stderr) = macs(dir.path(), &eval);
    assert!(!ok);
    assert!(stderr.contains("macs train recognizers"), "{stderr}");
    // Said before the motions are synthesized, not after (minutes, in a full run).
    assert!(!stderr.contains("synthesizing"), "{stderr}");
    assert!(!dir.path().join("results.md").exists(), "no partial report");
    let none =
        args("eval --data data --weights empty --tables variety --samples 0 --out results.md");
    let (ok, _, stderr) = macs(dir.path(), &none);
    assert!(
        !ok && stderr.contains("--samples must be at least 1"),
        "{stderr}"
    );
    assert!(!stderr.contains("synthesizing"), "{stderr}");
    // Refused before any synthesis: a mistyped --weights, a half-copied network folder that
    // a late table would read, one path for both reports, measuring flags with --from-json.
    std::fs::create_dir_all(dir.path().join("half/hand_no_acc")).unwrap();
    std::fs::write(dir.path().join("half/hand_no_acc/config.json"), "{}").unwrap();
    for (line, expected) in [
        (
            "eval --data data --weights typo --tables timing --out results.md",
            "--weights typo: no such directory",
        ),
        (
            "eval --data data --weights half --tables hands --quick --out results.md",
            "has no weights.bpk",
        ),
        (
            "eval --data data --weights empty --tables timing --out r.md --json r.md",
            "--out and --json are both r.md",
        ),
        (
            "eval --from-json r.json --tables traj",
            "cannot be used with",
        ),
    ] {
        let (ok, _, stderr) = macs(dir.path(), &args(line));
        assert!(!ok && stderr.contains(expected), "{line}: {stderr}");
        assert!(!stderr.contains("synthesizing"), "{line}: {stderr}");
    }
    assert!(!dir.path().join("results.md").exists(), "no partial report");
    std::fs::write(dir.path().join("broken.json"), "{\"data\": 3}").unwrap();
    let render = args("eval --from-json broken.json --out results.md");
    let (ok, _, stderr) = macs(dir.path(), &render);
    assert!(!ok);
    assert!(
        stderr.contains("is not a `macs eval --json` report"),
        "{stderr}"
    );
    assert!(!dir.path().join("results.md").exists(), "no partial report");
}

/// The committed report with a baseline's hands and Ours' m_touch taken out, as an untrained
/// baseline or a JSON from elsewhere would leave them: those targets must read as missed, not
/// vanish or pass on what is left.
#[test]
fn a_target_whose_value_is_missing_is_missed_not_dropped() {
    let dir = tempfile::tempdir().unwrap();
    let committed = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/results.json");
    let mut report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(committed).unwrap()).unwrap();
    let render = |report: &serde_json::Value| {
        std::fs::write(dir.path().join("edited.json"), report.to_string()).unwrap();
        let (ok, stdout, stderr) = macs(dir.path(), &["eval", "--from-json", "edited.json"]);
        assert!(ok, "{stderr}");
        stdout
    };
    // "N of M met." in the Targets section.
    let met_of = |markdown: &str| -> (u32, u32) {
        let line = markdown.lines().find(|l| l.ends_with(" met.")).unwrap();
        let words: Vec<&str> = line.rsplit(": ").next().unwrap().split(' ').collect();
        (words[0].parse().unwrap(), words[2].parse().unwrap())
    };
    let (met_before, total_before) = met_of(&render(&report));
    for row in report["variety"]["rows"].as_array_mut().unwrap() {
        if row["source"] == "VAE-GAN" {
            row["hands"] = serde_json::Value::Null;
        }
    }
    for row in report["plausibility"].as_array_mut().unwrap() {
        if row["method"] == "Ours" {
            row["plausibility"]["m_touch_percent"] = serde_json::Value::Null;
        }
    }
    let markdown = render(&report);
    // As many targets as before: the VAE-GAN's two (missed before, on its numbers) are missed
    // for want of it, and the two that read Ours' m_touch (met before) are missed.
    assert_eq!(
        met_of(&markdown),
        (met_before - 2, total_before),
        "{markdown}"
    );
    assert!(
        markdown.contains("VAE 17 %, VAE-GAN not measured | ✗ missed"),
        "{markdown}"
    );
    assert!(
        markdown.contains("m_touch not measured | ✗ missed"),
        "{markdown}"
    );
}
