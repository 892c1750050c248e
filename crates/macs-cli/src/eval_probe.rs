//! `macs eval`'s mass probe, the stand-in for the paper's user study (92.8 % of participants
//! chose the heavier object): pairs generated at 1.0 and 5.0 kg with the same seed, judged by
//! the whole-motion recogniser that `macs train recognizers` fits to ground truth.
//!
//! Its own table, apart from Table 1: it needs only TrajDiff and HandDiff (no fit), so it
//! answers in minutes where the tables that share the synthesized cascade take most of an hour,
//! and it is what a change to the mass conditioning is tried against first.

use std::fmt::Write as _;

use macs::Pipeline;
use macs::core::action::Action;
use macs::core::burn::tensor::{Device, Tensor};
use macs::core::data::Clip;
use macs::core::diffusion::Sampler;
use macs::core::metrics::heavier_choice_percent;
use serde::{Deserialize, Serialize};

use crate::eval_motions::conditions_per_action;
use crate::eval_variety::{Generators, Judges, recognise_clips, recognise_generated};

/// The two masses of the user study's pairs.
pub const PROBE_MASSES_KG: [f64; 2] = [1.0, 5.0];

/// The mass probe's result.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MassProbe {
    /// Pairs judged (one per action and seed).
    pub pairs: usize,
    /// The judge picks the motion generated at 5.0 kg over the one at 1.0 kg, %.
    pub ours_percent: f64,
    /// The same per action, in [`Action::ALL`]'s order: where the judge is fooled. Empty in
    /// reports from before it was measured.
    #[serde(default)]
    pub per_action_percent: Vec<(Action, f64)>,
    /// The same judge on held-out ground truth, 2.0 vs 4.9 kg clips of one subject, action
    /// and take: how good the judge itself is. `None` when the held-out clips have no such
    /// pair.
    pub truth_percent: Option<f64>,
    /// Ground-truth pairs judged.
    pub truth_pairs: usize,
}

/// `samples` pairs per action, drawn by `pipeline`'s TrajDiff (with its guidance) and HandDiff
/// from `seed`; clip length and object size from the held-out `truth`.
pub fn evaluate(
    judges: &Judges,
    pipeline: &Pipeline,
    truth: &[Clip],
    (samples, seed, sampler): (usize, u64, Sampler),
) -> anyhow::Result<MassProbe> {
    let device = Device::flex();
    let generators = Generators::Diffusion(
        Box::new(pipeline.trajectory_generator().clone()),
        Box::new(pipeline.hand_generator().clone()),
        sampler,
    );
    let frames = truth.first().map_or(120, Clip::frames);
    let radius_m = truth.first().map_or(0.1, Clip::object_radius_m);
    let mut scores = Vec::new();
    for mass_kg in PROBE_MASSES_KG {
        let requests = conditions_per_action(mass_kg, samples);
        let generated = generators.generate(&requests, frames, seed ^ 0x9b0b, &device)?;
        let seen = recognise_generated(&judges.motion, &generated, radius_m, &device)?;
        scores.push(floats(seen.log10_mass)?);
    }
    let (light, heavy) = (&scores[0], &scores[1]);
    let ours_percent = heavier_choice_percent(light, heavy)?;
    // `samples` pairs per action, in the order of `conditions_per_action`.
    let per_action_percent = Action::ALL
        .into_iter()
        .zip(light.chunks(samples).zip(heavy.chunks(samples)))
        .map(|(action, (light, heavy))| Ok((action, heavier_choice_percent(light, heavy)?)))
        .collect::<anyhow::Result<_>>()?;
    let (truth_percent, truth_pairs) = judge_truth(judges, truth, &device)?;
    Ok(MassProbe {
        pairs: light.len(),
        ours_percent,
        per_action_percent,
        truth_percent,
        truth_pairs,
    })
}

/// The judge on the held-out 2.0 vs 4.9 kg clips of one subject, action and take: its
/// accuracy and the pairs, or `None` without such pairs.
fn judge_truth(
    judges: &Judges,
    truth: &[Clip],
    device: &Device,
) -> anyhow::Result<(Option<f64>, usize)> {
    let find = |clip: &Clip, mass: f64| {
        truth.iter().find(|c| {
            c.mass_kg() == mass
                && c.action() == clip.action()
                && c.info().subject == clip.info().subject
                && c.info().take == clip.info().take
        })
    };
    let pairs: Vec<(&Clip, &Clip)> = truth
        .iter()
        .filter(|c| c.mass_kg() == 2.0)
        .filter_map(|light| find(light, 4.9).map(|heavy| (light, heavy)))
        .collect();
    if pairs.is_empty() {
        return Ok((None, 0));
    }
    let judge = |clips: Vec<&Clip>| -> anyhow::Result<Vec<f64>> {
        let (seen, _) = recognise_clips(&judges.motion, &clips, device)?;
        floats(seen.log10_mass)
    };
    let light = judge(pairs.iter().map(|p| p.0).collect())?;
    let heavy = judge(pairs.iter().map(|p| p.1).collect())?;
    Ok((Some(heavier_choice_percent(&light, &heavy)?), pairs.len()))
}

fn floats(tensor: Tensor<1>) -> anyhow::Result<Vec<f64>> {
    let values = tensor
        .into_data()
        .try_to_vec::<f32>()
        .map_err(|e| anyhow::anyhow!("reading scores: {e:?}"))?;
    Ok(values.into_iter().map(f64::from).collect())
}

/// The probe in Markdown.
pub fn markdown(probe: &MassProbe) -> String {
    let mut text = String::from("\n## Mass probe (stands in for the user study)\n\n");
    let _ = write!(
        text,
        "A whole-motion recogniser trained on ground truth estimates each motion's mass; of {} \
         pairs generated at 1.0 and 5.0 kg with the same seed, it names the 5.0 kg motion \
         heavier in **{:.1} %** (paper's participants: 92.8 %).",
        probe.pairs, probe.ours_percent,
    );
    if !probe.per_action_percent.is_empty() {
        let shares: Vec<String> = probe
            .per_action_percent
            .iter()
            .map(|(action, percent)| format!("{action} {percent:.0} %"))
            .collect();
        let _ = write!(text, " By action: {}.", shares.join(", "));
    }
    if let Some(truth) = probe.truth_percent {
        let _ = write!(
            text,
            " On {} held-out ground-truth pairs (2.0 vs 4.9 kg, same subject, action and take) \
             the same judge is right in {truth:.1} %.",
            probe.truth_pairs
        );
    }
    text.push('\n');
    text
}
