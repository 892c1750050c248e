//! `macs eval`'s Table 1 (diversity and multimodality of hand and trajectory synthesis),
//! measured with the recognisers that `macs train recognizers` fits to ground truth (the mass
//! probe, [`crate::eval_probe`], uses them too).
//!
//! Generated motions skip ConNet and the fit: Table 1 is about the generators (TrajDiff and
//! HandDiff, or a baseline pair in their place), and the keypoints HandDiff outputs are what the
//! fit then follows.

use std::borrow::Cow;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, bail};
use macs::core::action::Action;
use macs::core::burn::tensor::{Device, Tensor, TensorData};
use macs::core::data::Clip;
use macs::core::diffusion::Sampler;
use macs::core::metrics::{
    AccelerationPool, BoneLengths, DiversityOptions, KeypointFrame, Spread, Variety, variety,
    wrist_opening_m,
};
use macs::core::nets::{
    BaselineGenerator, BaselineKind, BaselineTarget, FrameKeypoints, HandGenerator,
    KEYPOINT_CHANNELS, MotionRequest, Recognition, Recognizer, RecognizerConfig, RecognizerInput,
    TrajGenerator, action_accuracy, baseline_network_name, load_weights, parse_config,
    recognizer_batch, trajectory_from_poses,
};
use macs::core::rotation::RigidTransform;
use ndarray::ArrayView3;
use serde::{Deserialize, Serialize};

use crate::eval_hand_terms::object_relative;
use crate::eval_motions::OurMotions;
use crate::network_files::read_network;

/// One source of motions in Table 1.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VarietyRow {
    /// "GT", "Ours", "VAE", "VAE-GAN".
    pub source: Cow<'static, str>,
    /// How many motions were measured.
    pub motions: usize,
    /// Hand synthesis: diversity and multimodality of the hand recogniser's features; `None`
    /// for a baseline whose hand half was not trained.
    pub hands: Option<Variety>,
    /// Trajectory synthesis: the same with the trajectory recogniser.
    pub trajectory: Variety,
    /// Share of the motions whose action the hand recogniser names right, %.
    pub hand_action_accuracy_percent: Option<f64>,
    /// The same for the trajectory recogniser, %.
    pub trajectory_action_accuracy_percent: f64,
    /// Largest deviation of a bone's mean length from ground truth's, mm (`None` for GT
    /// itself and for a baseline without its hand half): diversity can also come from
    /// implausible hands, and this shows which.
    pub bone_mean_deviation_mm: Option<f64>,
    /// acc. dist of the object-relative hand keypoints against ground truth's, m/s² (`None`
    /// as for the bones): spread that comes from jitter shows here.
    pub hand_acc_dist_m_s2: Option<f64>,
    /// How much farther the nearer wrist is from the object at the end of a throw than at its
    /// start, cm, the mean over the throws ([`wrist_opening_m`]; `None` without hands or
    /// without throws): hands that keep their grip through a throw keep every other column
    /// of this table in range.
    pub throw_opening_cm: Option<f64>,
}

/// Table 1.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VarietyReport {
    pub rows: Vec<VarietyRow>,
    pub options: DiversityOptions,
}

#[cfg(test)]
impl VarietyRow {
    /// A row of these varieties and nothing else measured, for the tests of what reads them.
    pub(crate) fn of_varieties(
        source: &'static str,
        hands: Option<Variety>,
        trajectory: Variety,
    ) -> Self {
        Self {
            source: source.into(),
            motions: 10,
            hands,
            trajectory,
            hand_action_accuracy_percent: None,
            trajectory_action_accuracy_percent: 50.0,
            bone_mean_deviation_mm: None,
            hand_acc_dist_m_s2: None,
            throw_opening_cm: None,
        }
    }
}

/// A generated set of motions: requests, object tracks and world keypoints (`None` from a
/// baseline without its hand half).
pub struct Generated {
    pub requests: Vec<MotionRequest>,
    pub tracks: Vec<Vec<RigidTransform>>,
    pub keypoints: Option<Vec<Vec<FrameKeypoints>>>,
}

/// The trajectory and hand generators of one row. A baseline may have only its trajectory
/// half: the two train separately and the hand half takes hours on this machine.
pub enum Generators {
    Diffusion(Box<TrajGenerator>, Box<HandGenerator>, Sampler),
    Baseline(Box<BaselineGenerator>, Option<Box<BaselineGenerator>>),
}

impl Generators {
    /// Whether these generators make hands as well as object tracks.
    pub fn has_hands(&self) -> bool {
        !matches!(self, Generators::Baseline(_, None))
    }

    /// Object tracks and both hands' keypoints for `requests`, drawn from `seed`.
    pub fn generate(
        &self,
        requests: &[MotionRequest],
        frames: usize,
        seed: u64,
        device: &Device,
    ) -> anyhow::Result<Generated> {
        let tracks = match self {
            Generators::Diffusion(traj, _, sampler) => {
                traj.poses(traj.sample(requests, frames, seed, sampler, device)?)?
            }
            Generators::Baseline(traj, _) => traj.trajectories(requests, frames, seed, device)?,
        };
        let views: Vec<&[RigidTransform]> = tracks.iter().map(Vec::as_slice).collect();
        let hand_seed = seed ^ 0x4a4d;
        let keypoints = match self {
            Generators::Diffusion(_, hands, sampler) => {
                Some(hands.sample(&views, requests, hand_seed, sampler, device)?)
            }
            Generators::Baseline(_, Some(hands)) => {
                Some(hands.hands(&views, requests, hand_seed, device)?)
            }
            Generators::Baseline(_, None) => None,
        };
        Ok(Generated {
            requests: requests.to_vec(),
            tracks,
            keypoints,
        })
    }
}

/// The three recognisers.
pub struct Judges {
    pub hands: (RecognizerConfig, Recognizer),
    pub trajectory: (RecognizerConfig, Recognizer),
    /// The whole-motion recogniser: the mass probe's judge.
    pub motion: (RecognizerConfig, Recognizer),
}

impl Judges {
    /// The recognisers `macs train recognizers` wrote into `dir`. Loaded before anything is
    /// synthesized, so a missing one is reported at once, not after the motions.
    pub fn load(dir: &Path, device: &Device) -> anyhow::Result<Judges> {
        let load = |input: RecognizerInput| -> anyhow::Result<(RecognizerConfig, Recognizer)> {
            let name = input.network_name();
            let Some((json, weights)) = read_network(dir, name)? else {
                bail!(
                    "{} has no {name}/weights.bpk: train the recognisers first \
                     (`macs train recognizers --data … --out {}`)",
                    dir.display(),
                    dir.display()
                );
            };
            let config: RecognizerConfig = parse_config(&json, "recognizer")?;
            let model = load_weights(config.init(device), &weights, "recognizer")?;
            Ok((config, model))
        };
        Ok(Judges {
            hands: load(RecognizerInput::Hands)?,
            trajectory: load(RecognizerInput::Trajectory)?,
            motion: load(RecognizerInput::Both)?,
        })
    }
}

/// What one recogniser makes of ground-truth clips.
pub fn recognise_clips(
    (config, model): &(RecognizerConfig, Recognizer),
    clips: &[&Clip],
    device: &Device,
) -> anyhow::Result<(Recognition, Tensor<2>)> {
    let batch = recognizer_batch(clips.iter().copied(), &config.stats, device)?;
    Ok((
        model.forward(batch.keypoints, batch.trajectory),
        batch.labels,
    ))
}

/// What one recogniser makes of generated motions.
pub fn recognise_generated(
    (config, model): &(RecognizerConfig, Recognizer),
    generated: &Generated,
    radius_m: f64,
    device: &Device,
) -> anyhow::Result<Recognition> {
    let views: Vec<&[RigidTransform]> = generated.tracks.iter().map(Vec::as_slice).collect();
    let trajectory = trajectory_from_poses(&views, radius_m, &config.stats.trajectory, device)?;
    let frames = trajectory.dims()[2];
    let shape = [views.len(), KEYPOINT_CHANNELS, frames];
    let mut values = Vec::with_capacity(shape.iter().product());
    match &generated.keypoints {
        Some(all) => {
            for (track, keypoints) in generated.tracks.iter().zip(all) {
                let relative = object_relative(track, keypoints); // [frame, 42, xyz]
                for channel in 0..KEYPOINT_CHANNELS {
                    values.extend((0..frames).map(|f| relative[[f, channel / 3, channel % 3]]));
                }
            }
        }
        // The trajectory recogniser does not look at the keypoints it is handed.
        None if config.input == RecognizerInput::Trajectory => {
            values.resize(shape.iter().product(), 0.0);
        }
        None => bail!("the {:?} recogniser needs hands", config.input),
    }
    let metres: Tensor<3> = Tensor::from_data(TensorData::new(values, shape), device);
    let keypoints = config.stats.normalise_keypoints(metres);
    Ok(model.forward(keypoints, trajectory))
}

fn feature_rows(features: Tensor<2>) -> anyhow::Result<Vec<Vec<f32>>> {
    let [_, width] = features.dims();
    let values = features
        .into_data()
        .try_to_vec::<f32>()
        .map_err(|e| anyhow::anyhow!("reading features: {e:?}"))?;
    Ok(values.chunks(width.max(1)).map(<[f32]>::to_vec).collect())
}

fn label_tensor(requests: &[MotionRequest], device: &Device) -> anyhow::Result<Tensor<2>> {
    let rows = requests
        .iter()
        .map(|r| macs::core::diffusion::condition_vector(r.mass_kg, r.action))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(macs::core::diffusion::condition_tensor(&rows, device))
}

/// Settings of the Table 1 run.
pub struct VarietySettings<'a> {
    pub weights: &'a Path,
    pub judges: &'a Judges,
    pub seed: u64,
    pub options: DiversityOptions,
}

/// The row of the clips the networks were trained on, measured like ground truth.
const TRAINING_ROW: &str = "Training clips";

/// Table 1 for `ours` and for the baselines of `settings.weights` (drawn for the same masses
/// and actions), against the held-out `truth`. The `training` clips get a row of their own:
/// they are what a model that reproduced its training data exactly would score, so a gap to
/// ground truth that they share is the data's (a held-out subject unlike the training ones),
/// not the generator's.
pub fn evaluate(
    (truth, training): (&[Clip], &[Clip]),
    ours: &OurMotions,
    settings: &VarietySettings,
) -> anyhow::Result<VarietyReport> {
    let device = Device::flex();
    let judges = settings.judges;
    let frames = truth.first().map_or(120, Clip::frames);
    let radius_m = truth.first().map_or(0.1, Clip::object_radius_m);
    let fps = truth.first().map_or(macs::FPS, Clip::fps);
    let truth_pools = hand_pools(truth)?;
    let mut rows = vec![captured_row("GT", truth, settings, &device)?];
    if !training.is_empty() {
        let mut training_row = captured_row(TRAINING_ROW, training, settings, &device)?;
        compare_hands(&mut training_row, &hand_pools(training)?, &truth_pools)?;
        rows.push(training_row);
    }
    let conditions = ours.conditions();
    let actions: Vec<Action> = conditions.iter().filter_map(|r| r.action).collect();
    let mut sources = vec![("Ours", generated_by(ours, conditions.clone()))];
    for (name, kind) in [
        ("VAE", BaselineKind::Vae),
        ("VAE-GAN", BaselineKind::VaeGan),
    ] {
        if let Some(generators) = baseline_generators(settings.weights, kind, &device)? {
            let generated = generators
                .generate(&conditions, frames, settings.seed, &device)
                .with_context(|| format!("generating the {name} motions"))?;
            sources.push((name, generated));
        }
    }
    for (name, generated) in &sources {
        let hands = generated
            .keypoints
            .is_some()
            .then(|| recognise_generated(&judges.hands, generated, radius_m, &device))
            .transpose()?;
        let trajectory = recognise_generated(&judges.trajectory, generated, radius_m, &device)?;
        let labels = label_tensor(&generated.requests, &device)?;
        let mut generated_row = row(
            name,
            (hands, trajectory),
            &actions,
            labels,
            &settings.options,
        )?;
        if let Some(keypoints) = &generated.keypoints {
            let (mut bones, mut accelerations) = (BoneLengths::new(), AccelerationPool::new());
            let mut openings = Vec::new();
            let motions = generated
                .requests
                .iter()
                .zip(&generated.tracks)
                .zip(keypoints);
            for ((request, track), points) in motions {
                for frame in points {
                    bones.add_frame(frame.as_flattened())?;
                }
                let relative = object_relative(track, points);
                accelerations.add_keypoint_tracks(relative.view(), fps)?;
                if request.action == Some(Action::Throw) {
                    openings.push(throw_opening_m(relative.view())?);
                }
            }
            generated_row.throw_opening_cm = mean_cm(&openings);
            compare_hands(&mut generated_row, &(bones, accelerations), &truth_pools)?;
        }
        rows.push(generated_row);
    }
    Ok(VarietyReport {
        rows,
        options: settings.options,
    })
}

/// The bone lengths and object-relative hand accelerations of captured `clips`.
fn hand_pools(clips: &[Clip]) -> anyhow::Result<(BoneLengths, AccelerationPool)> {
    let (mut bones, mut accelerations) = (BoneLengths::new(), AccelerationPool::new());
    for clip in clips {
        bones.add_sequence(clip.keypoints())?;
        accelerations.add_clip(clip, KeypointFrame::ObjectRelative);
    }
    Ok((bones, accelerations))
}

/// Fills `row`'s bone and acc. dist columns: its hands' `pools` against ground truth's.
fn compare_hands(
    row: &mut VarietyRow,
    (bones, accelerations): &(BoneLengths, AccelerationPool),
    (truth_bones, truth_accelerations): &(BoneLengths, AccelerationPool),
) -> anyhow::Result<()> {
    row.bone_mean_deviation_mm = Some(bones.deviation_from(truth_bones)?.max_mean_mm);
    row.hand_acc_dist_m_s2 = Some(accelerations.hand_distance(truth_accelerations)?);
    Ok(())
}

/// The row of captured `clips`, seen by the recognisers as they are; the bone and acc. dist
/// columns are left to the caller, who knows what to compare them with.
fn captured_row(
    source: &'static str,
    clips: &[Clip],
    settings: &VarietySettings,
    device: &Device,
) -> anyhow::Result<VarietyRow> {
    let refs: Vec<&Clip> = clips.iter().collect();
    let actions: Vec<Action> = clips.iter().map(Clip::action).collect();
    let (hands, labels) = recognise_clips(&settings.judges.hands, &refs, device)?;
    let (trajectory, _) = recognise_clips(&settings.judges.trajectory, &refs, device)?;
    let mut captured = row(
        source,
        (Some(hands), trajectory),
        &actions,
        labels,
        &settings.options,
    )?;
    let openings = clips
        .iter()
        .filter(|clip| clip.action() == Action::Throw)
        .map(|clip| throw_opening_m(clip.keypoints()))
        .collect::<anyhow::Result<Vec<f64>>>()?;
    captured.throw_opening_cm = mean_cm(&openings);
    Ok(captured)
}

fn row(
    source: &'static str,
    (hands, trajectory): (Option<Recognition>, Recognition),
    actions: &[Action],
    labels: Tensor<2>,
    options: &DiversityOptions,
) -> anyhow::Result<VarietyRow> {
    let (hands, hand_accuracy) = match hands {
        Some(hands) => (
            Some(variety(&feature_rows(hands.features)?, actions, options)?),
            Some(100.0 * action_accuracy(hands.action_logits, labels.clone())?),
        ),
        None => (None, None),
    };
    let trajectory_accuracy = action_accuracy(trajectory.action_logits, labels)?;
    Ok(VarietyRow {
        source: source.into(),
        motions: actions.len(),
        hands,
        trajectory: variety(&feature_rows(trajectory.features)?, actions, options)?,
        hand_action_accuracy_percent: hand_accuracy,
        trajectory_action_accuracy_percent: 100.0 * trajectory_accuracy,
        bone_mean_deviation_mm: None,
        hand_acc_dist_m_s2: None,
        throw_opening_cm: None,
    })
}

/// The [`wrist_opening_m`] of one throw's object-relative keypoints, over windows of a tenth
/// of its frames.
fn throw_opening_m(keypoints: ArrayView3<'_, f32>) -> anyhow::Result<f64> {
    let window = (keypoints.dim().0 / 10).max(1);
    Ok(wrist_opening_m(keypoints, window)?)
}

/// The mean of `openings_m` in cm; `None` without a throw.
fn mean_cm(openings_m: &[f64]) -> Option<f64> {
    (!openings_m.is_empty())
        .then(|| 100.0 * openings_m.iter().sum::<f64>() / openings_m.len() as f64)
}

/// What `ours` generated before ConNet and the fit, as Table 1 measures a generator.
fn generated_by(ours: &OurMotions, requests: Vec<MotionRequest>) -> Generated {
    Generated {
        requests,
        tracks: ours
            .motions
            .iter()
            .map(|m| m.object_poses.clone())
            .collect(),
        keypoints: Some(ours.motions.iter().map(|m| m.keypoints.clone()).collect()),
    }
}

/// The baseline pair `<kind>_traj` and `<kind>_hand` from `dir`, if both are there.
pub fn baseline_generators(
    dir: &Path,
    kind: BaselineKind,
    device: &Device,
) -> anyhow::Result<Option<Generators>> {
    let load = |target| -> anyhow::Result<Option<BaselineGenerator>> {
        let name = baseline_network_name(kind, target);
        read_network(dir, name)?
            .map(|(config, weights)| {
                BaselineGenerator::load(&config, &weights, device)
                    .with_context(|| format!("loading {}", dir.join(name).display()))
            })
            .transpose()
    };
    Ok(
        match (
            load(BaselineTarget::Trajectory)?,
            load(BaselineTarget::Hands)?,
        ) {
            (Some(traj), hands) => Some(Generators::Baseline(Box::new(traj), hands.map(Box::new))),
            (None, Some(_)) => bail!(
                "{} has {} but no {}: the hand half needs the trajectories of its own baseline",
                dir.display(),
                baseline_network_name(kind, BaselineTarget::Hands),
                baseline_network_name(kind, BaselineTarget::Trajectory),
            ),
            (None, None) => None,
        },
    )
}

/// The paper's Table 1, for the column beside ours: (diversity, multimodality) of hands, then
/// of trajectories.
const PAPER_TABLE_1: [(&str, [(f64, f64); 2]); 4] = [
    ("GT", [(9.984, 7.255), (10.041, 7.374)]),
    ("Ours", [(9.606, 7.07), (11.01, 8.05)]),
    ("VAE", [(8.350, 6.0465), (9.584, 7.696)]),
    ("VAE-GAN", [(7.821, 5.887), (8.428, 6.285)]),
];

/// Table 1 in Markdown.
pub fn markdown(report: &VarietyReport) -> String {
    let o = &report.options;
    let mut text = String::from("\n## Table 1: diversity and multimodality\n\n");
    let _ = writeln!(
        text,
        "Features of recognisers trained on ground truth only (`macs train recognizers`); S_d = {}, \
         S_l = {}, mean ± 95 % interval over {} draws (drawn with seed {}, the same for every run: \
         `--seed` seeds the motions, not these draws). Values are in the recognisers' feature units, \
         so only the ratios to GT compare with the paper's (its numbers, from its own network, are \
         in brackets). The bone and acc. dist columns are the largest deviation of a bone's mean \
         length from ground truth's and the acc. dist of the object-relative hand keypoints \
         (Table 3's measure): diversity that comes from implausible or jittering hands shows \
         there. The throws' opening is how much farther the nearer wrist is from the object \
         over the last tenth of a throw than over its first (`metrics::release`): about 0 for \
         hands that keep their grip, which every other column lets through. The training clips \
         are measured like ground truth: they are where a model that reproduced its training \
         data exactly would land, so a gap to GT that they share comes from the data.\n",
        o.diversity_pairs, o.multimodality_pairs, o.repeats, o.seed
    );
    text.push_str(
        "| | motions | hand diversity ↑ | hand multimodality ↑ | trajectory diversity ↑ \
         | trajectory multimodality ↑ | action recognised (hands / trajectory) | bone length off (mm) ↓ | hand acc. dist (m/s²) ↓ \
         | throws' opening (cm) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    let gt = report.rows.first();
    for r in &report.rows {
        let paper = PAPER_TABLE_1.iter().find(|(name, _)| *name == r.source);
        let cell = |v: Option<&Spread>, truth: Option<f64>, paper: Option<f64>| {
            let Some(v) = v else {
                return "– (not trained)".to_owned();
            };
            let ratio = truth.map_or(String::new(), |t| {
                format!(" ({:.0} % of GT)", 100.0 * v.mean / t)
            });
            let paper = paper.map_or(String::new(), |p| format!(" [{p}]"));
            format!("{:.3} ± {:.3}{ratio}{paper}", v.mean, v.confidence_95)
        };
        let t = |f: fn(&VarietyRow) -> Option<f64>| gt.filter(|g| g.source != r.source).and_then(f);
        let p = |i: usize, j: usize| paper.map(|(_, v)| if j == 0 { v[i].0 } else { v[i].1 });
        let hand_accuracy = r
            .hand_action_accuracy_percent
            .map_or_else(|| "–".to_owned(), |a| format!("{a:.0} %"));
        let figure = |v: Option<f64>, digits: usize| {
            v.map_or_else(|| "–".to_owned(), |v| format!("{v:.digits$}"))
        };
        let bones = figure(r.bone_mean_deviation_mm, 1);
        let jitter = figure(r.hand_acc_dist_m_s2, 2);
        let opening = figure(r.throw_opening_cm, 1);
        let _ = writeln!(
            text,
            "| {} | {} | {} | {} | {} | {} | {hand_accuracy} / {:.0} % | {bones} | {jitter} | {opening} |",
            r.source,
            r.motions,
            cell(
                r.hands.as_ref().map(|h| &h.diversity),
                t(|g| g.hands.as_ref().map(|h| h.diversity.mean)),
                p(0, 0)
            ),
            cell(
                r.hands.as_ref().map(|h| &h.multimodality),
                t(|g| g.hands.as_ref().map(|h| h.multimodality.mean)),
                p(0, 1)
            ),
            cell(
                Some(&r.trajectory.diversity),
                t(|g| Some(g.trajectory.diversity.mean)),
                p(1, 0)
            ),
            cell(
                Some(&r.trajectory.multimodality),
                t(|g| Some(g.trajectory.multimodality.mean)),
                p(1, 1)
            ),
            r.trajectory_action_accuracy_percent,
        );
    }
    text.push('\n');
    let hands: fn(&VarietyRow) -> Option<&Variety> = |r| r.hands.as_ref();
    let trajectory: fn(&VarietyRow) -> Option<&Variety> = |r| Some(&r.trajectory);
    for (what, measured) in [("Hand", hands), ("Trajectory", trajectory)] {
        text.push_str(&multimodality_by_action(report, what, measured));
    }
    text
}

/// Table 1's multimodality of `what` ("Hand" or "Trajectory") split by action, ground truth's in
/// feature units and every other row's as a share of it; empty for a report from before the
/// split was measured.
fn multimodality_by_action(
    report: &VarietyReport,
    what: &str,
    measured: fn(&VarietyRow) -> Option<&Variety>,
) -> String {
    let Some(truth) = report.rows.first().and_then(measured) else {
        return String::new();
    };
    if truth.multimodality_by_action.is_empty() {
        return String::new();
    }
    let actions: Vec<Action> = truth
        .multimodality_by_action
        .iter()
        .map(|a| a.action)
        .collect();
    let mut text = format!(
        "{what} multimodality by action: ground truth's in feature units, the others' as a share \
         of ground truth's for the same action. The average above can hide an action that has \
         one mode behind another that overshoots.\n\n| |"
    );
    for action in &actions {
        let _ = write!(text, " {action} |");
    }
    text.push_str("\n|---|");
    text.push_str(&"---|".repeat(actions.len()));
    text.push('\n');
    let spread_of = |variety: &Variety, action: Action| {
        variety
            .multimodality_by_action
            .iter()
            .find(|a| a.action == action)
            .map(|a| a.multimodality)
    };
    for (index, row) in report.rows.iter().enumerate() {
        let _ = write!(text, "| {} |", row.source);
        for &action in &actions {
            let own = measured(row).and_then(|variety| spread_of(variety, action));
            let cell = match (own, spread_of(truth, action)) {
                (Some(own), _) if index == 0 => format!("{:.3}", own.mean),
                (Some(own), Some(gt)) => format!("{:.0} %", 100.0 * own.mean / gt.mean),
                _ => "–".to_owned(),
            };
            let _ = write!(text, " {cell} |");
        }
        text.push('\n');
    }
    text.push('\n');
    text
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use macs::core::glam::DVec3;
    use macs::core::hand::KEYPOINT_COUNT;
    use macs::core::nets::{
        BaselineConfig, ContactDataStats, HandDataStats, TrajDataStats, half_precision_weights,
    };
    use macs::core::rotation::Rotation6d;

    use super::*;

    /// Writes an untrained baseline half into `dir/<kind>_<traj|hand>` as `macs train` would.
    fn write_baseline(dir: &Path, kind: BaselineKind, target: BaselineTarget, device: &Device) {
        let config = BaselineConfig::new(
            kind,
            target,
            TrajDataStats::IDENTITY,
            HandDataStats::IDENTITY,
        )
        .with_base_channels(8);
        let half = match target {
            BaselineTarget::Trajectory => "traj",
            BaselineTarget::Hands => "hand",
        };
        let folder = dir.join(format!("{}_{half}", kind.name()));
        std::fs::create_dir(&folder).unwrap();
        let weights = half_precision_weights(config.init(device), "baseline").unwrap();
        std::fs::write(
            folder.join("config.json"),
            serde_json::to_vec(&config).unwrap(),
        )
        .unwrap();
        std::fs::write(folder.join("weights.bpk"), weights).unwrap();
    }

    /// A baseline whose hand half is not trained yet still has trajectories to measure; a
    /// hand half without its trajectories is an error.
    #[test]
    fn a_baseline_without_its_hand_half_still_gives_trajectories() {
        let device = Device::flex();
        let dir = tempfile::tempdir().unwrap();
        write_baseline(
            dir.path(),
            BaselineKind::Vae,
            BaselineTarget::Trajectory,
            &device,
        );
        let generators = baseline_generators(dir.path(), BaselineKind::Vae, &device)
            .unwrap()
            .unwrap();
        assert!(!generators.has_hands());
        let requests = [MotionRequest {
            mass_kg: 1.0,
            action: Some(Action::Lift),
        }];
        let generated = generators.generate(&requests, 16, 3, &device).unwrap();
        assert_eq!(generated.tracks.len(), 1);
        assert_eq!(generated.tracks[0].len(), 16);
        assert!(generated.keypoints.is_none());
        let judge = |input| {
            let config = RecognizerConfig::new(input, ContactDataStats::IDENTITY)
                .with_hidden_channels(8)
                .with_feature_dim(5);
            (config.clone(), config.init(&device))
        };
        let seen = recognise_generated(
            &judge(RecognizerInput::Trajectory),
            &generated,
            0.1,
            &device,
        )
        .unwrap();
        assert_eq!(seen.features.dims(), [1, 5]);
        assert!(
            recognise_generated(&judge(RecognizerInput::Hands), &generated, 0.1, &device).is_err()
        );

        write_baseline(
            dir.path(),
            BaselineKind::VaeGan,
            BaselineTarget::Hands,
            &device,
        );
        let error = baseline_generators(dir.path(), BaselineKind::VaeGan, &device)
            .err()
            .unwrap();
        assert!(format!("{error}").contains("no vaegan_traj"), "{error}");
    }

    /// A clip seen as generated motion (poses and world keypoints) must give the recognisers
    /// the same numbers as the clip itself: the two paths of Table 1 measure one thing.
    #[test]
    fn generated_motion_is_seen_exactly_as_the_clip_it_came_from() {
        let device = Device::flex();
        let clip = Clip::example(12, 4).unwrap();
        let tracks: Vec<Vec<RigidTransform>> = vec![
            (0..clip.frames())
                .map(|f| {
                    let six = clip.object_rotation_6d().row(f).map(|&v| f64::from(v));
                    let six = Rotation6d::from_array(std::array::from_fn(|i| six[i]));
                    let t = clip.object_translation().row(f).map(|&v| f64::from(v));
                    RigidTransform::new(six.to_quat().unwrap(), DVec3::new(t[0], t[1], t[2]))
                })
                .collect(),
        ];
        let keypoints: Vec<Vec<FrameKeypoints>> = vec![
            (0..clip.frames())
                .map(|f| {
                    let points = clip.frame_keypoints(f);
                    std::array::from_fn(|side| {
                        std::array::from_fn(|j| {
                            let p = points[side * KEYPOINT_COUNT + j].map(f64::from);
                            DVec3::from(p) + tracks[0][f].translation
                        })
                    })
                })
                .collect(),
        ];
        let generated = Generated {
            requests: vec![MotionRequest {
                mass_kg: clip.mass_kg(),
                action: Some(clip.action()),
            }],
            tracks,
            keypoints: Some(keypoints),
        };
        let stats = ContactDataStats::from_clips([&clip]).unwrap();
        for input in RecognizerInput::ALL {
            let config = RecognizerConfig::new(input, stats)
                .with_hidden_channels(8)
                .with_feature_dim(5);
            let judge = (config.clone(), config.init(&device));
            let (from_clip, _) = recognise_clips(&judge, &[&clip], &device).unwrap();
            let seen =
                recognise_generated(&judge, &generated, clip.object_radius_m(), &device).unwrap();
            let change = (seen.features - from_clip.features)
                .abs()
                .max()
                .into_scalar::<f32>();
            assert!(change < 1e-4, "{input:?}: features differ by {change}");
        }
    }

    /// Variety whose per-action multimodality is `by_action` (the averages do not matter here).
    fn variety_of(by_action: &[(Action, f64)]) -> Variety {
        let spread = |mean| Spread {
            mean,
            confidence_95: 0.0,
        };
        Variety {
            diversity: spread(1.0),
            multimodality: spread(1.0),
            multimodality_by_action: by_action
                .iter()
                .map(|&(action, mean)| macs::core::metrics::ActionSpread {
                    action,
                    multimodality: spread(mean),
                })
                .collect(),
        }
    }

    #[test]
    fn multimodality_by_action_gives_ground_truth_in_units_and_the_rest_as_its_share() {
        let gt = variety_of(&[(Action::Throw, 4.0), (Action::Hold, 2.0)]);
        let report = VarietyReport {
            rows: vec![
                VarietyRow::of_varieties("GT", Some(gt.clone()), gt),
                VarietyRow::of_varieties(
                    "Ours",
                    Some(variety_of(&[(Action::Throw, 2.0), (Action::Hold, 2.2)])),
                    variety_of(&[(Action::Throw, 3.0)]),
                ),
                VarietyRow::of_varieties(
                    "VAE",
                    None,
                    variety_of(&[(Action::Throw, 1.0), (Action::Hold, 0.5)]),
                ),
            ],
            options: DiversityOptions::default(),
        };
        let text = markdown(&report);
        let hands = text.split("Hand multimodality by action").nth(1).unwrap();
        let (hands, trajectory) = hands
            .split_once("Trajectory multimodality by action")
            .unwrap();
        assert!(hands.contains("| | throw | hold |"), "{hands}");
        assert!(hands.contains("| GT | 4.000 | 2.000 |"), "{hands}");
        assert!(hands.contains("| Ours | 50 % | 110 % |"), "{hands}");
        assert!(hands.contains("| VAE | – | – |"), "{hands}");
        assert!(trajectory.contains("| Ours | 75 % | – |"), "{trajectory}");
        assert!(trajectory.contains("| VAE | 25 % | 25 % |"), "{trajectory}");

        // A report from before the split was measured renders without it.
        let mut old = report;
        for row in &mut old.rows {
            row.trajectory.multimodality_by_action.clear();
            if let Some(hands) = &mut row.hands {
                hands.multimodality_by_action.clear();
            }
        }
        assert!(!markdown(&old).contains("by action"));
    }
}
