//! `macs train`: train one network (or all four) on a captured dataset.

use std::io::IsTerminal;

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};
use macs::core::burn::tensor::Device;
use macs::core::data::Split;
use macs::core::diffusion::{BetaSchedule, Prediction};
use macs::core::nets::{
    BaselineConfig, BaselineKind, BaselineTarget, BaselineTraining, BlockConditioning,
    ConNetConfig, ContactDataStats, ContactTraining, FramePadding, HandArchitecture, HandDataStats,
    HandDiffConfig, HandLossWeights, HandTraining, RatioNetConfig, RatioTraining, RecognizerConfig,
    RecognizerInput, RecognizerTraining, Trainable, TrajDataStats, TrajDiffConfig, TrajLossWeights,
    TrajTraining, baseline_network_name,
};
use macs::core::training::{LossLog, RunSettings, RunSummary, StepReport, train};

use BaselineTarget::{Hands, Trajectory};

use crate::args::{
    ConditioningArg, DeviceArg, HandArchArg, LossTermArg, ModelArg, PaddingArg, PredictArg,
    ScheduleArg, TrainArgs,
};
use crate::clips::load_clips;
use crate::plot::plot_losses;

/// One network `macs train` trains: the cascade's, the recognisers and the baselines.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Network {
    Traj,
    Hand,
    Contact,
    Ratio,
    Recognizer(RecognizerInput),
    Baseline(BaselineKind, BaselineTarget),
}

/// What an ablation appends to its network's folder name, in this order
/// (`hand_no_mass_no_vel`): `--no-mass`, then the loss terms of `--without`.
pub(crate) const NO_MASS_SUFFIX: &str = "_no_mass";
pub(crate) const WITHOUT_SUFFIXES: [(LossTermArg, &str); 2] =
    [(LossTermArg::Vel, "_no_vel"), (LossTermArg::Acc, "_no_acc")];

impl Network {
    /// Every network, one per folder `macs train` writes (before any ablation suffix).
    pub(crate) const ALL: [Network; 11] = [
        Network::Traj,
        Network::Hand,
        Network::Contact,
        Network::Ratio,
        Network::Recognizer(RecognizerInput::Hands),
        Network::Recognizer(RecognizerInput::Trajectory),
        Network::Recognizer(RecognizerInput::Both),
        Network::Baseline(BaselineKind::Vae, Trajectory),
        Network::Baseline(BaselineKind::Vae, Hands),
        Network::Baseline(BaselineKind::VaeGan, Trajectory),
        Network::Baseline(BaselineKind::VaeGan, Hands),
    ];

    /// The folder the network trains into, its training task's name.
    pub(crate) fn folder(self) -> &'static str {
        match self {
            Network::Traj => "traj",
            Network::Hand => "hand",
            Network::Contact => "contact",
            Network::Ratio => "ratio",
            Network::Recognizer(input) => input.network_name(),
            Network::Baseline(kind, target) => baseline_network_name(kind, target),
        }
    }

    fn of(model: ModelArg) -> Vec<Network> {
        match model {
            ModelArg::Traj => vec![Network::Traj],
            ModelArg::Hand => vec![Network::Hand],
            ModelArg::Contact => vec![Network::Contact],
            ModelArg::Ratio => vec![Network::Ratio],
            ModelArg::All => vec![
                Network::Traj,
                Network::Hand,
                Network::Contact,
                Network::Ratio,
            ],
            ModelArg::Recognizers => RecognizerInput::ALL.map(Network::Recognizer).to_vec(),
            ModelArg::Vae => Network::baselines(BaselineKind::Vae),
            ModelArg::Vaegan => Network::baselines(BaselineKind::VaeGan),
            ModelArg::VaeTraj => vec![Network::Baseline(BaselineKind::Vae, Trajectory)],
            ModelArg::VaeHand => vec![Network::Baseline(BaselineKind::Vae, Hands)],
            ModelArg::VaeganTraj => vec![Network::Baseline(BaselineKind::VaeGan, Trajectory)],
            ModelArg::VaeganHand => vec![Network::Baseline(BaselineKind::VaeGan, Hands)],
        }
    }

    fn baselines(kind: BaselineKind) -> Vec<Network> {
        [Trajectory, Hands]
            .map(|target| Network::Baseline(kind, target))
            .to_vec()
    }

    /// Whether the network can be trained without mass conditioning (`--no-mass`).
    fn has_mass_switch(self) -> bool {
        matches!(self, Network::Traj | Network::Hand | Network::Baseline(..))
    }

    /// The defaults of the network's run, sized so that all four train within two hours on
    /// the two cores of the reference machine (46 min measured with 12 000 TrajDiff steps,
    /// and its 24 000 took 64 min alone; BENCHMARKS.md).
    fn defaults(self) -> Defaults {
        match self {
            // A baseline trains as long as the diffusion model it stands in for: one given a
            // sixth of TrajDiff's steps, or half of HandDiff's, says little about either.
            Network::Baseline(_, Trajectory) => Network::Traj.defaults(),
            Network::Baseline(_, Hands) => Network::Hand.defaults(),
            // The shipped TrajDiff's steps: the cosine schedule asks more of the network than
            // the linear one did, and at 12 000 its trajectories still followed the mass less
            // closely than the linear v6's (BENCHMARKS.md).
            Network::Traj => Defaults {
                steps: 24_000,
                batch_size: 32,
                learning_rate: 5e-4,
            },
            // The shipped HandDiff's steps (v6): at v5's 1500 its hands shook almost twice as
            // much (held-out hand acc. dist 0.70 against 0.40 m/s²; BENCHMARKS.md).
            Network::Hand => Defaults {
                steps: 3000,
                batch_size: 32,
                learning_rate: 5e-4,
            },
            Network::Contact => Defaults {
                steps: 1500,
                batch_size: 8,
                learning_rate: 1e-3,
            },
            Network::Ratio => Defaults {
                steps: 3000,
                batch_size: 32,
                learning_rate: 5e-4,
            },
            Network::Recognizer(_) => Defaults {
                steps: 1500,
                batch_size: 32,
                learning_rate: 1e-3,
            },
        }
    }
}

struct Defaults {
    steps: usize,
    batch_size: usize,
    learning_rate: f64,
}

pub fn run(args: &TrainArgs) -> anyhow::Result<()> {
    let networks = Network::of(args.model);
    // A family (recognizers, vae, vaegan) shares one setting; the cascade's four differ too
    // much for one.
    if (args.steps.is_some() || args.batch.is_some() || args.lr.is_some())
        && args.model == ModelArg::All
    {
        bail!(
            "--steps, --batch and --lr do not apply to all; train the networks one at a time to set them"
        );
    }
    if !args.without.is_empty()
        && networks
            .iter()
            .any(|n| !matches!(n, Network::Traj | Network::Hand))
    {
        bail!("--without applies to the diffusion models (traj, hand) only");
    }
    if args.baseline_width.is_some() && networks.iter().any(|n| !matches!(n, Network::Baseline(..)))
    {
        bail!("--baseline-width applies to the baselines (vae, vaegan) only");
    }
    if args.no_mass && networks.iter().any(|n| !n.has_mass_switch()) {
        bail!("--no-mass applies to the generators (traj, hand, vae, vaegan) only");
    }
    let traj_schedule = match (args.traj_schedule, args.traj_beta_end) {
        (ScheduleArg::Linear, Some(beta_end)) => BetaSchedule::linear_to(beta_end),
        (ScheduleArg::Cosine, Some(_)) => {
            bail!("--traj-beta-end applies to the linear schedule only (--traj-schedule linear)")
        }
        (schedule, None) => schedule.into(),
    };
    if args.traj_beta_end.is_some() && !networks.contains(&Network::Traj) {
        bail!("--traj-beta-end applies to traj only");
    }
    // An ε̂ model's x̂₀ = (x_t − √(1 − ᾱ)·ε̂)/√ᾱ divides by √ᾱ_T ≈ 1e-4 at the cosine
    // schedule's last step: the losses on x̂₀ (L_rec, L_vel, L_acc, the geometric terms) would
    // weigh that one step's ε̂ error some 10⁴ times more than the rest and drive the run.
    let cosine_with =
        |network, schedule| networks.contains(&network) && schedule == ScheduleArg::Cosine;
    if args.predict == PredictArg::Noise
        && (cosine_with(Network::Traj, args.traj_schedule)
            || cosine_with(Network::Hand, args.hand_schedule))
    {
        bail!(
            "--predict noise with the cosine schedule: its losses on x̂₀ divide by √ᾱ_T ≈ 1e-4 at \
             the last step and blow up there; predict the sample (the default), or give the \
             paper's linear schedule (--traj-schedule linear, --hand-schedule linear)"
        );
    }
    let device = match args.device {
        DeviceArg::Flex => Device::flex(),
        #[cfg(feature = "ndarray")]
        DeviceArg::Ndarray => burn::tensor::Device::ndarray(),
    }
    .autodiff();
    let clips = load_clips(&args.data, |split| split == Split::Train, "training")?;
    let prediction = match args.predict {
        PredictArg::Noise => Prediction::Noise,
        PredictArg::Sample => Prediction::Sample,
    };
    let frame_padding = match args.frame_padding {
        PaddingArg::Zeros => FramePadding::Zeros,
        PaddingArg::Edge => FramePadding::Edge,
    };
    let traj_conditioning = match args.traj_conditioning {
        ConditioningArg::Shift => BlockConditioning::Shift,
        ConditioningArg::ScaleShift => BlockConditioning::ScaleShift,
    };
    // A term's weight, or 0 when --without names it.
    let kept = |term: LossTermArg, weight: f64| {
        if args.without.contains(&term) {
            0.0
        } else {
            weight
        }
    };
    let mut summaries = Vec::new();
    for network in networks {
        let settings = settings(args, network);
        let summary = match network {
            Network::Traj => {
                let config = TrajDiffConfig::new(Default::default())
                    .with_seed(args.seed)
                    .with_mass_conditioned(!args.no_mass)
                    .with_prediction(prediction)
                    .with_frame_padding(frame_padding)
                    .with_block_conditioning(traj_conditioning)
                    .with_mass_gain(args.traj_mass_gain)
                    .with_beta_schedule(traj_schedule);
                if let Some(beta_end) = args.traj_beta_end {
                    config
                        .schedule()
                        .with_context(|| format!("--traj-beta-end {beta_end}"))?;
                }
                let paper = TrajLossWeights::new();
                let weights = TrajLossWeights {
                    vel: kept(LossTermArg::Vel, paper.vel),
                    acc: kept(LossTermArg::Acc, paper.acc),
                    ..paper
                };
                let task = TrajTraining::new(config, weights, clips.clone())?;
                run_task(&task, &settings, args, &device)?
            }
            Network::Hand => {
                let architecture = match args.hand_arch {
                    HandArchArg::Conv2d => HandArchitecture::CONV2D,
                    HandArchArg::Temporal1d => HandArchitecture::TEMPORAL1D,
                };
                let config = HandDiffConfig::new(HandDataStats::IDENTITY, TrajDataStats::IDENTITY)
                    .with_architecture(architecture)
                    .with_seed(args.seed)
                    .with_mass_conditioned(!args.no_mass)
                    .with_prediction(prediction)
                    .with_frame_padding(frame_padding)
                    .with_beta_schedule(args.hand_schedule.into());
                let paper = HandLossWeights::new();
                let weights = HandLossWeights {
                    vel: kept(LossTermArg::Vel, paper.vel),
                    acc: kept(LossTermArg::Acc, paper.acc),
                    ..paper
                };
                let task = HandTraining::new(config, weights, clips.clone())?;
                run_task(&task, &settings, args, &device)?
            }
            Network::Contact => {
                let config = ConNetConfig::new(0, ContactDataStats::IDENTITY).with_seed(args.seed);
                let task = ContactTraining::new(config, clips.clone())?;
                run_task(&task, &settings, args, &device)?
            }
            Network::Ratio => {
                let config = RatioNetConfig::new().with_seed(args.seed);
                let task = RatioTraining::new(config, &clips)?;
                run_task(&task, &settings, args, &device)?
            }
            Network::Recognizer(input) => {
                let config =
                    RecognizerConfig::new(input, ContactDataStats::IDENTITY).with_seed(args.seed);
                let task = RecognizerTraining::new(config, clips.clone())?;
                run_task(&task, &settings, args, &device)?
            }
            Network::Baseline(kind, target) => {
                // The generator has the width and the λ_geo schedule of the diffusion model
                // it replaces, unless --baseline-width says otherwise.
                let (width, steps) = match target {
                    Trajectory => (64, 300),
                    Hands => (128, 150),
                };
                let width = args.baseline_width.unwrap_or(width);
                let config = BaselineConfig::new(
                    kind,
                    target,
                    TrajDataStats::IDENTITY,
                    HandDataStats::IDENTITY,
                )
                .with_base_channels(width)
                .with_reference_steps(steps)
                .with_mass_conditioned(!args.no_mass)
                .with_frame_padding(frame_padding)
                .with_seed(args.seed);
                let task = BaselineTraining::new(config, clips.clone())?;
                run_task(&task, &settings, args, &device)?
            }
        };
        summaries.push(summary);
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summaries)?);
    } else {
        for summary in &summaries {
            let state = match (summary.finished, args.restart) {
                (true, _) => "finished",
                (false, false) => "stopped (run the same command again to resume)",
                (false, true) => "stopped (run the same command without --restart to resume)",
            };
            let losses: Vec<String> = summary
                .last_losses
                .iter()
                .map(|(name, value)| format!("{name} {value:.4}"))
                .collect();
            println!(
                "{}: {}/{} steps in {:.0} s, {state}; last: {}",
                summary.model,
                summary.steps_done,
                summary.steps,
                summary.seconds,
                losses.join(", ")
            );
        }
    }
    Ok(())
}

fn settings(args: &TrainArgs, network: Network) -> RunSettings {
    let defaults = network.defaults();
    let mut settings = RunSettings::new(
        args.steps.unwrap_or(defaults.steps),
        args.batch.unwrap_or(defaults.batch_size),
        args.seed,
    );
    settings.learning_rate.peak = args.lr.unwrap_or(defaults.learning_rate);
    settings.checkpoint_every_s = args.checkpoint_min * 60.0;
    settings.stop_after_s = args.budget_min.map(|m| m * 60.0);
    settings
}

fn run_task<T: Trainable>(
    task: &T,
    settings: &RunSettings,
    args: &TrainArgs,
    device: &Device,
) -> anyhow::Result<RunSummary> {
    let mut name = task.name().to_owned();
    if args.no_mass {
        name.push_str(NO_MASS_SUFFIX);
    }
    for (term, suffix) in WITHOUT_SUFFIXES {
        if args.without.contains(&term) {
            name.push_str(suffix);
        }
    }
    let out = &args.out.join(name);
    let bar = ProgressBar::new(settings.steps as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} {elapsed_precise} [{bar:30}] {pos}/{len} steps, ETA {eta} {msg}",
        )
        .context("progress bar template")?
        .progress_chars("=> "),
    );
    bar.set_prefix(task.name());
    // Without a terminal (nohup, CI) the bar is hidden; a line per minute goes to the log.
    let plain = !std::io::stderr().is_terminal();
    let mut last_line = f64::NEG_INFINITY;
    let mut smoothed: Option<f64> = None;
    let mut on_step = |report: &StepReport| {
        let loss = report.losses.first().copied().unwrap_or(f64::NAN);
        let mean = smoothed.map_or(loss, |s| 0.98 * s + 0.02 * loss);
        smoothed = Some(mean);
        let message = format!("loss {mean:.4} lr {:.1e}", report.learning_rate);
        if plain && (report.seconds - last_line >= 60.0 || report.done == report.steps) {
            last_line = report.seconds;
            eprintln!(
                "{} step {}/{} {:.0} s {message}",
                task.name(),
                report.done,
                report.steps,
                report.seconds
            );
        }
        bar.set_position(report.done as u64);
        bar.set_message(message);
    };
    let summary = train(task, settings, out, args.restart, device, &mut on_step)
        .with_context(|| format!("training {} into {}", task.name(), out.display()))?;
    bar.finish_and_clear();
    let log = LossLog::read(&out.join("losses.csv"))?;
    plot_losses(&log, task.name(), &out.join("losses.png"))?;
    Ok(summary)
}
