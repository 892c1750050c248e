//! The report's verdict: the evaluation's targets for the shipped model, checked against
//! the tables just measured, so that a report says by itself which targets it meets and which
//! it misses (`## Targets`, first in the report).
//!
//! A table that was not asked for (`--tables`) contributes no targets. A table that was
//! measured decides all of its targets: one whose value is missing (a baseline that was not
//! trained, a row a JSON from elsewhere lacks) is missed, "not measured", rather than dropped,
//! so a report can never count fewer targets and call them all met. "Above both baselines" is
//! read literally: a larger value than each baseline's, even where a baseline overshoots
//! ground truth.

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::eval_hand_terms::{HandTerms, PAPER_TABLE_3};
use crate::eval_plausibility::{PAPER_TABLE_2, PlausibilityRow};
use crate::eval_probe::MassProbe;
use crate::eval_sweep::{self, SweepRow};
use crate::eval_timing::TimingRow;
use crate::eval_traj::TrajRow;
use crate::eval_variety::{VarietyReport, VarietyRow};

/// One target and what the tables gave.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Target {
    /// What is asked, in words.
    pub target: String,
    /// What was measured.
    pub measured: String,
    pub met: bool,
}

/// The tables the targets are checked on; `None` for one that was not measured.
#[derive(Clone, Copy, Default)]
pub struct Tables<'a> {
    pub trajectories: Option<&'a [TrajRow]>,
    pub sweep: Option<&'a [SweepRow]>,
    pub variety: Option<&'a VarietyReport>,
    pub probe: Option<&'a MassProbe>,
    pub plausibility: Option<&'a [PlausibilityRow]>,
    pub hand_terms: Option<&'a HandTerms>,
    pub timing: Option<&'a [TimingRow]>,
}

/// Every target the measured tables can decide, in the order of the issue.
pub fn check(tables: Tables) -> Vec<Target> {
    let mut targets = Vec::new();
    if let Some(rows) = tables.plausibility {
        plausibility(rows, &mut targets);
    }
    if let Some(report) = tables.variety {
        variety(report, &mut targets);
    }
    if let Some(probe) = tables.probe {
        push(
            &mut targets,
            "mass probe ≥ 92.8 % (the user study)",
            format!("{:.1} % of {} pairs", probe.ours_percent, probe.pairs),
            probe.ours_percent >= 92.8,
        );
    }
    if let Some(terms) = tables.hand_terms {
        hand_terms(terms, &mut targets);
    }
    if let Some(rows) = tables.trajectories {
        mass_conditioning(rows, &mut targets);
    }
    if let Some(rows) = tables.sweep {
        mass_response(rows, &mut targets);
    }
    if let Some(rows) = tables.timing {
        timing(rows, &mut targets);
    }
    targets
}

fn push(targets: &mut Vec<Target>, target: &str, measured: String, met: bool) {
    targets.push(Target {
        target: target.to_owned(),
        measured,
        met,
    });
}

/// A target of a measured table that its values cannot decide: missed.
fn unmeasured(targets: &mut Vec<Target>, target: &str, what: &str) {
    push(targets, target, format!("{what} not measured"), false);
}

/// The m_dist target: the paper's 0.041 mm, rounded up.
const M_DIST_TARGET_MM: f64 = 0.05;

/// Table 2: the paper's Ours row or better, and the fit's ablations in its direction.
fn plausibility(rows: &[PlausibilityRow], targets: &mut Vec<Target>) {
    let [
        (_, paper_col, paper_dist, paper_touch),
        (_, _, _, paper_touch_without),
        (_, paper_col_without, paper_dist_without, _),
        ..,
    ] = PAPER_TABLE_2;
    let row = |method: &str| {
        rows.iter()
            .find(|r| r.method == method)
            .map(|r| r.plausibility)
    };
    let Some(ours) = row("Ours") else {
        return unmeasured(targets, "Table 2's targets", "the Ours row");
    };
    push(
        targets,
        &format!("m_col ≥ {paper_col} % (Table 2)"),
        format!("{:.2} %", ours.m_col_percent),
        ours.m_col_percent >= paper_col,
    );
    let touch_target = format!("m_touch ≤ {paper_touch} % (Table 2)");
    match ours.m_touch_percent {
        Some(touch) => push(
            targets,
            &touch_target,
            format!("{touch:.2} %"),
            touch <= paper_touch,
        ),
        None => unmeasured(targets, &touch_target, "m_touch"),
    }
    push(
        targets,
        &format!("m_dist ≤ {M_DIST_TARGET_MM} mm (Table 2)"),
        format!("{:.3} mm", ours.m_dist_mm),
        ours.m_dist_mm <= M_DIST_TARGET_MM,
    );
    let touch_target =
        format!("without L_touch, m_touch rises (paper: {paper_touch} → {paper_touch_without} %)");
    match row("Ours w/o L_touch").map(|a| (ours.m_touch_percent, a.m_touch_percent)) {
        Some((Some(with), Some(without))) => push(
            targets,
            &touch_target,
            format!("{with:.2} → {without:.2} %"),
            without > with,
        ),
        _ => unmeasured(targets, &touch_target, "the w/o L_touch row's m_touch"),
    }
    let col_target =
        format!("without L_col, m_col falls (paper: {paper_col} → {paper_col_without} %)");
    let dist_target =
        format!("without L_col, m_dist rises (paper: {paper_dist} → {paper_dist_without} mm)");
    let Some(ablation) = row("Ours w/o L_col") else {
        unmeasured(targets, &col_target, "the w/o L_col row");
        return unmeasured(targets, &dist_target, "the w/o L_col row");
    };
    push(
        targets,
        &col_target,
        format!(
            "{:.2} → {:.2} %",
            ours.m_col_percent, ablation.m_col_percent
        ),
        ablation.m_col_percent < ours.m_col_percent,
    );
    push(
        targets,
        &dist_target,
        format!("{:.3} → {:.3} mm", ours.m_dist_mm, ablation.m_dist_mm),
        ablation.m_dist_mm > ours.m_dist_mm,
    );
}

/// Table 1: within 10 % of ground truth, above both baselines.
fn variety(report: &VarietyReport, targets: &mut Vec<Target>) {
    let row = |source: &str| report.rows.iter().find(|r| r.source == source);
    let (Some(truth), Some(ours)) = (row("GT"), row("Ours")) else {
        return unmeasured(targets, "Table 1's targets", "the GT or the Ours row");
    };
    {
        type Measure = fn(&VarietyRow) -> Option<f64>;
        let measures: [(&str, Measure); 4] = [
            ("hand diversity", |r| {
                r.hands.as_ref().map(|v| v.diversity.mean)
            }),
            ("hand multimodality", |r| {
                r.hands.as_ref().map(|v| v.multimodality.mean)
            }),
            ("trajectory diversity", |r| {
                Some(r.trajectory.diversity.mean)
            }),
            ("trajectory multimodality", |r| {
                Some(r.trajectory.multimodality.mean)
            }),
        ];
        for (name, measure) in measures {
            let within = format!("{name} within 10 % of GT (Table 1)");
            let above = format!("{name} above both baselines (Table 1)");
            let (Some(gt), Some(value)) = (measure(truth), measure(ours)) else {
                unmeasured(targets, &within, "GT's or ours");
                unmeasured(targets, &above, "GT's or ours");
                continue;
            };
            let share = 100.0 * value / gt;
            push(
                targets,
                &within,
                format!("{share:.0} % of GT"),
                (share - 100.0).abs() <= 10.0,
            );
            // Both, always: a baseline left untrained must not let the target pass on one.
            let others = ["VAE", "VAE-GAN"].map(|source| {
                let share = row(source).and_then(measure).map(|v| 100.0 * v / gt);
                (source, share)
            });
            let listed: Vec<String> = others
                .iter()
                .map(|(source, other)| match other {
                    Some(other) => format!("{source} {other:.0} %"),
                    None => format!("{source} not measured"),
                })
                .collect();
            push(
                targets,
                &above,
                format!("ours {share:.0} %, {}", listed.join(", ")),
                others
                    .iter()
                    .all(|(_, other)| other.is_some_and(|o| share > o)),
            );
        }
    }
}

/// Table 3: HandDiff's acceleration error rises without either temporal term.
fn hand_terms(terms: &HandTerms, targets: &mut Vec<Target>) {
    let pooled = |variant: &str| {
        terms
            .rows
            .iter()
            .find(|r| r.variant == variant)
            .map(|r| r.pooled_m_s2)
    };
    let Some(ours) = pooled("Ours") else {
        return unmeasured(targets, "Table 3's targets", "the Ours row");
    };
    let [(_, paper_ours), ablations @ ..] = PAPER_TABLE_3;
    for (variant, paper) in ablations {
        let term = variant.trim_start_matches("Ours w/o ");
        let target =
            format!("without {term}, acc. dist rises (Table 3, paper: {paper_ours} → {paper})");
        match pooled(variant) {
            Some(ablation) => push(
                targets,
                &target,
                format!("{ours:.3} → {ablation:.3} m/s²"),
                ablation > ours,
            ),
            None => unmeasured(targets, &target, &format!("the {variant} row")),
        }
    }
}

/// Table 4: mass conditioning brings the accelerations closer at every training mass.
fn mass_conditioning(rows: &[TrajRow], targets: &mut Vec<Target>) {
    let target = "acc. dist smaller with mass conditioning than without, at every mass (Table 4, \
                  paper: 5.5–15× smaller)";
    if rows.is_empty() {
        return unmeasured(targets, target, "any mass");
    }
    let ratios: Vec<(f64, Option<f64>)> = rows
        .iter()
        .map(|r| {
            let ratio = r
                .acc_dist_no_mass_m_s2
                .map(|without| without / r.acc_dist_m_s2);
            (r.mass_kg, ratio)
        })
        .collect();
    let listed: Vec<String> = ratios
        .iter()
        .map(|(mass, ratio)| match ratio {
            Some(ratio) => format!("{mass} kg {ratio:.2}×"),
            None => format!("{mass} kg not measured"),
        })
        .collect();
    push(
        targets,
        target,
        format!("without / with: {}", listed.join(", ")),
        ratios
            .iter()
            .all(|(_, ratio)| ratio.is_some_and(|r| r > 1.0)),
    );
}

/// The sweep: a heavier object never moves faster or accelerates harder, anywhere in the
/// trusted range. Not a target of the issue's list, but what its "heavier → lower peak
/// speed and acceleration" asks of a mass slider.
fn mass_response(rows: &[SweepRow], targets: &mut Vec<Target>) {
    let (Some(lightest), Some(heaviest)) = (rows.first(), rows.last()) else {
        return;
    };
    type Peak = fn(&SweepRow) -> f64;
    let peaks: [(&str, &str, Peak); 2] = [
        ("speed", "m/s", |r| r.peak_speed_m_s),
        ("acceleration", "m/s²", |r| r.peak_acceleration_m_s2),
    ];
    for (name, unit, peak) in peaks {
        let rises = eval_sweep::rises(rows, peak);
        let listed: Vec<String> = rises
            .iter()
            .map(|(lighter, heavier)| format!("{lighter} → {heavier} kg"))
            .collect();
        let measured = format!(
            "{:.2} → {:.2} {unit}; {}",
            peak(lightest),
            peak(heaviest),
            if listed.is_empty() {
                format!("no rise above {:.0} %", 100.0 * eval_sweep::RISE_TOLERANCE)
            } else {
                format!(
                    "rises above {:.0} % at {}",
                    100.0 * eval_sweep::RISE_TOLERANCE,
                    listed.join(", ")
                )
            }
        );
        push(
            targets,
            &format!(
                "peak {name} falls with mass over {}–{} kg, within {:.0} % (mass sweep)",
                lightest.mass_kg,
                heaviest.mass_kg,
                100.0 * eval_sweep::RISE_TOLERANCE
            ),
            measured,
            // A NaN peak compares false both ways and would read as "no rise".
            rises.is_empty()
                && rows.iter().all(|r| peak(r).is_finite())
                && peak(heaviest) < peak(lightest),
        );
    }
}

/// Table 5: RatioNet's timing beats uniform timing at every mass.
fn timing(rows: &[TimingRow], targets: &mut Vec<Target>) {
    if rows.is_empty() {
        return unmeasured(
            targets,
            "RatioNet below uniform timing at every mass (Table 5)",
            "any held-out path long enough to time",
        );
    }
    let beaten = rows
        .iter()
        .filter(|r| r.ratio_net_m_s2 < r.interpolation_m_s2)
        .count();
    push(
        targets,
        "RatioNet below uniform timing at every mass (Table 5)",
        format!("below in {beaten} of {} rows", rows.len()),
        beaten == rows.len(),
    );
}

/// The targets as a Markdown section.
pub fn markdown(targets: &[Target]) -> String {
    if targets.is_empty() {
        return String::new();
    }
    let met = targets.iter().filter(|t| t.met).count();
    let mut text = format!(
        "\n## Targets\n\nWhat the shipped model should reach on held-out data, checked against \
         the tables below: {met} of {} met.\n\n| target | measured | |\n|---|---|---|\n",
        targets.len()
    );
    for target in targets {
        let mark = if target.met { "✓" } else { "✗ missed" };
        let _ = writeln!(text, "| {} | {} | {mark} |", target.target, target.measured);
    }
    text
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use macs::core::metrics::{Plausibility, Spread, Variety};

    use crate::eval_hand_terms::HandTermsRow;

    use super::*;

    fn plausibility_row(
        method: &'static str,
        m_col: f64,
        m_dist: f64,
        m_touch: f64,
    ) -> PlausibilityRow {
        PlausibilityRow {
            method: method.into(),
            clips: 10,
            plausibility: Plausibility {
                m_col_percent: m_col,
                m_dist_mm: m_dist,
                m_touch_percent: Some(m_touch),
                frames: 1200,
                touch_frames: 1000,
            },
        }
    }

    fn verdicts(targets: &[Target]) -> Vec<(&str, bool)> {
        targets.iter().map(|t| (t.target.as_str(), t.met)).collect()
    }

    #[test]
    fn table_2_targets_and_ablation_directions() {
        let rows = [
            plausibility_row("Ours", 99.0, 0.02, 3.0),
            plausibility_row("Ours w/o L_touch", 100.0, 0.0, 40.0),
            plausibility_row("Ours w/o L_col", 99.5, 0.5, 2.0),
        ];
        let targets = check(Tables {
            plausibility: Some(&rows),
            ..Tables::default()
        });
        assert_eq!(
            verdicts(&targets),
            [
                ("m_col ≥ 97.84 % (Table 2)", true),
                ("m_touch ≤ 1.97 % (Table 2)", false),
                ("m_dist ≤ 0.05 mm (Table 2)", true),
                (
                    "without L_touch, m_touch rises (paper: 1.97 → 63.3 %)",
                    true
                ),
                ("without L_col, m_col falls (paper: 97.84 → 38.41 %)", false),
                (
                    "without L_col, m_dist rises (paper: 0.041 → 0.296 mm)",
                    true
                ),
            ]
        );
        assert_eq!(targets[4].measured, "99.00 → 99.50 %");
        let text = markdown(&targets);
        assert!(text.contains("4 of 6 met"), "{text}");
        assert_eq!(text.matches("✗ missed").count(), 2);
    }

    #[test]
    fn mass_conditioning_must_win_at_every_mass() {
        let row = |mass_kg, with, without| TrajRow {
            mass_kg,
            samples: 6,
            truth_clips: 6,
            truth_peak_speed_m_s: 1.0,
            generated_peak_speed_m_s: 1.0,
            truth_peak_acceleration_m_s2: 5.0,
            generated_peak_acceleration_m_s2: 5.0,
            acc_dist_m_s2: with,
            acc_dist_no_mass_m_s2: without,
            acc_dist_training_m_s2: None,
            acc_dist_training_any_mass_m_s2: None,
        };
        let check_rows = |rows: &[TrajRow]| {
            check(Tables {
                trajectories: Some(rows),
                ..Tables::default()
            })
        };
        let won = check_rows(&[row(0.175, 1.0, Some(3.0)), row(2.0, 0.5, Some(0.6))]);
        assert!(won[0].met);
        assert_eq!(
            won[0].measured,
            "without / with: 0.175 kg 3.00×, 2 kg 1.20×"
        );
        let lost = check_rows(&[row(0.175, 1.0, Some(3.0)), row(2.0, 0.6, Some(0.5))]);
        assert!(!lost[0].met);
        // A mass without the no-mass value cannot count as won.
        let unmeasured = check_rows(&[row(0.175, 1.0, Some(3.0)), row(2.0, 0.6, None)]);
        assert!(!unmeasured[0].met);
        assert_eq!(
            unmeasured[0].measured,
            "without / with: 0.175 kg 3.00×, 2 kg not measured"
        );
    }

    #[test]
    fn the_sweep_must_fall_with_mass() {
        let row = |mass_kg, peak_speed_m_s, peak_acceleration_m_s2| SweepRow {
            mass_kg,
            draws: 6,
            peak_speed_m_s,
            peak_acceleration_m_s2,
        };
        let sweep = [
            row(0.05, 1.4, 14.0),
            row(1.0, 1.1, 15.0),
            row(10.0, 0.3, 2.0),
        ];
        let targets = check(Tables {
            sweep: Some(&sweep),
            ..Tables::default()
        });
        assert_eq!(
            verdicts(&targets),
            [
                (
                    "peak speed falls with mass over 0.05–10 kg, within 3 % (mass sweep)",
                    true
                ),
                (
                    "peak acceleration falls with mass over 0.05–10 kg, within 3 % (mass sweep)",
                    false
                ),
            ]
        );
        assert_eq!(targets[0].measured, "1.40 → 0.30 m/s; no rise above 3 %");
        assert_eq!(
            targets[1].measured,
            "14.00 → 2.00 m/s²; rises above 3 % at 0.05 → 1 kg"
        );
    }

    /// A Table 1 row whose hand and trajectory (diversity, multimodality) are as given.
    fn variety_row(
        source: &'static str,
        hands: Option<(f64, f64)>,
        trajectory: (f64, f64),
    ) -> VarietyRow {
        let variety = |(diversity, multimodality): (f64, f64)| {
            let spread = |mean| Spread {
                mean,
                confidence_95: 0.1,
            };
            Variety {
                diversity: spread(diversity),
                multimodality: spread(multimodality),
                multimodality_by_action: Vec::new(),
            }
        };
        VarietyRow::of_varieties(source, hands.map(variety), variety(trajectory))
    }

    #[test]
    fn table_1_asks_within_ten_percent_of_gt_and_above_each_baseline() {
        let report = |baselines: Vec<VarietyRow>| VarietyReport {
            rows: [
                vec![
                    variety_row("GT", Some((10.0, 8.0)), (10.0, 8.0)),
                    // Hands: 95 % and 112 % of GT; trajectories 105 % and 90 %.
                    variety_row("Ours", Some((9.5, 8.96)), (10.5, 7.2)),
                ],
                baselines,
            ]
            .concat(),
            options: Default::default(),
        };
        let both = report(vec![
            variety_row("VAE", Some((9.0, 7.0)), (9.0, 7.5)),
            variety_row("VAE-GAN", Some((9.6, 7.0)), (11.0, 6.0)),
        ]);
        let targets = check(Tables {
            variety: Some(&both),
            ..Tables::default()
        });
        assert_eq!(
            verdicts(&targets),
            [
                ("hand diversity within 10 % of GT (Table 1)", true),
                // 95 % is below the VAE-GAN's 96 %.
                ("hand diversity above both baselines (Table 1)", false),
                // 112 % is more than 10 % away.
                ("hand multimodality within 10 % of GT (Table 1)", false),
                ("hand multimodality above both baselines (Table 1)", true),
                ("trajectory diversity within 10 % of GT (Table 1)", true),
                ("trajectory diversity above both baselines (Table 1)", false),
                // Exactly 10 % away is within.
                ("trajectory multimodality within 10 % of GT (Table 1)", true),
                // 90 % is below the VAE's 94 %.
                (
                    "trajectory multimodality above both baselines (Table 1)",
                    false
                ),
            ]
        );
        assert_eq!(targets[1].measured, "ours 95 %, VAE 90 %, VAE-GAN 96 %");
        // A baseline whose hand half is missing cannot let "above both" pass on the other.
        let one = report(vec![
            variety_row("VAE", Some((1.0, 1.0)), (1.0, 1.0)),
            variety_row("VAE-GAN", None, (1.0, 1.0)),
        ]);
        let targets = check(Tables {
            variety: Some(&one),
            ..Tables::default()
        });
        assert!(!targets[1].met);
        assert_eq!(
            targets[1].measured,
            "ours 95 %, VAE 10 %, VAE-GAN not measured"
        );
        assert!(targets[5].met, "the trajectories are measured for both");
        // Without an Ours row every target of the table is missed.
        let alone = VarietyReport {
            rows: vec![variety_row("GT", Some((10.0, 8.0)), (10.0, 8.0))],
            options: Default::default(),
        };
        let targets = check(Tables {
            variety: Some(&alone),
            ..Tables::default()
        });
        assert_eq!(verdicts(&targets), [("Table 1's targets", false)]);
    }

    #[test]
    fn table_3_table_5_and_the_probe_go_the_papers_way_or_are_missed() {
        let row = |variant: &'static str, pooled_m_s2| HandTermsRow {
            variant: variant.into(),
            per_mass_m_s2: vec![pooled_m_s2],
            pooled_m_s2,
        };
        let terms = HandTerms {
            masses: vec![2.0],
            rows: vec![
                row("Ours", 0.4),
                row("Ours w/o L_vel", 0.5),
                row("Ours w/o L_acc", 0.3),
            ],
        };
        let timing = [
            TimingRow {
                mass_kg: Some(0.175),
                clips: 10,
                ratio_net_m_s2: 0.3,
                interpolation_m_s2: 0.5,
            },
            TimingRow {
                mass_kg: Some(4.9),
                clips: 10,
                ratio_net_m_s2: 0.6,
                interpolation_m_s2: 0.5,
            },
        ];
        let probe = |ours_percent| MassProbe {
            pairs: 102,
            ours_percent,
            per_action_percent: Vec::new(),
            truth_percent: None,
            truth_pairs: 0,
        };
        let (passed, failed) = (probe(92.8), probe(92.7));
        let targets = check(Tables {
            hand_terms: Some(&terms),
            timing: Some(&timing),
            probe: Some(&passed),
            ..Tables::default()
        });
        assert_eq!(
            verdicts(&targets),
            [
                ("mass probe ≥ 92.8 % (the user study)", true),
                (
                    "without L_vel, acc. dist rises (Table 3, paper: 7.35 → 26.4)",
                    true
                ),
                (
                    "without L_acc, acc. dist rises (Table 3, paper: 7.35 → 11.2)",
                    false
                ),
                (
                    "RatioNet below uniform timing at every mass (Table 5)",
                    false
                ),
            ]
        );
        assert_eq!(targets[3].measured, "below in 1 of 2 rows");
        let targets = check(Tables {
            probe: Some(&failed),
            hand_terms: Some(&HandTerms {
                masses: vec![2.0],
                rows: vec![row("Ours", 0.4)],
            }),
            ..Tables::default()
        });
        assert!(!targets[0].met);
        // Ablations that were not trained are listed, missed.
        assert_eq!(targets[1].measured, "the Ours w/o L_vel row not measured");
        assert!(!targets[1].met && !targets[2].met);
    }

    #[test]
    fn nothing_measured_means_no_section() {
        assert!(check(Tables::default()).is_empty());
        assert_eq!(markdown(&[]), "");
    }
}
