//! Every flag of the `macs` command, in one place.

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};
use macs::core::data::Split;
use macs::core::diffusion::BetaSchedule;

/// MACS: mass-conditioned 3D hand and object motion synthesis.
#[derive(Debug, Parser)]
#[command(name = "macs", version, about, long_about = None)]
pub struct Args {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Synthesize two hands manipulating an object of a given mass (the shipped weights; no
    /// files needed), or time a drawn path for that mass, and write glTF, JSON or NPZ.
    Generate(GenerateArgs),
    /// Pose the procedural hand model and write it as a mesh (OBJ), to inspect it in any 3-D tool.
    Hand(HandArgs),
    /// Generate the synthetic, physics-grounded training capture (NPZ clips and a manifest), or
    /// with --stats print and plot the per-mass statistics of a captured dataset.
    Capture(CaptureArgs),
    /// Train the networks on a captured dataset: checkpoints, resume, loss curves (CSV, PNG).
    Train(TrainArgs),
    /// Measure trained networks on the held-out split of a captured dataset.
    Eval(EvalArgs),
    /// Re-encode trained weights at half precision for shipping (checked against their configs).
    Pack(PackArgs),
}

/// Flags of `macs generate`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    macs generate --mass 2 --action lift --out lift.glb\n  \
    macs generate --mass 0.2 --action move --trajectory path.csv --out move.npz\n  \
    macs generate --mass 5 --action pass --count 1000 --shard 3/8 --out data/ --format npz")]
pub struct GenerateArgs {
    /// Object mass in kilograms (trained on 0.05–5.5; outside 0.05–10 a warning).
    #[arg(long)]
    pub mass: f64,
    /// throw, pass, lift, move, circle or hold.
    #[arg(long)]
    pub action: macs::core::action::Action,
    /// Seed of every random draw; clip i of a --count batch uses SEED + i.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// sphere (the default, 0.1 m), box, cone, cylinder, or the path of an OBJ/glTF mesh in
    /// metres.
    #[arg(long, default_value = "sphere")]
    pub object: String,
    /// A drawn path for the object: CSV with one `x,y,z` per line (metres; `#` comments), or
    /// a JSON array of [x, y, z]. RatioNet gives it the timing of the mass.
    #[arg(long)]
    pub trajectory: Option<PathBuf>,
    /// fast (strided DDIM, interactive) or ddpm (all steps, the paper's).
    #[arg(long, value_enum, default_value_t = SamplerArg::Fast)]
    pub sampler: SamplerArg,
    /// How far the object's trajectory follows the mass (classifier-free guidance by the
    /// shipped mass-free TrajDiff): 1 is the mass-conditioned model alone, larger values
    /// exaggerate the mass's effect (up to 10), 0 ignores the mass; twice TrajDiff's time, and
    /// nothing to guide with --trajectory. Default: the shipped setting (1,
    /// `macs::weights::DEFAULT_MASS_GUIDANCE`).
    #[arg(long)]
    pub mass_guidance: Option<f32>,
    /// Output file (.glb, .json or .npz); with --count, a directory for clip_NNNNNN files.
    #[arg(long)]
    pub out: PathBuf,
    /// How many clips (seeds SEED … SEED + COUNT − 1), for bulk data.
    #[arg(long, default_value_t = 1)]
    pub count: usize,
    /// Only the clips i with i mod N = I, as `I/N`: one shard of a --count batch, for a
    /// Slurm array or a Kubernetes indexed Job (docs/bulk.md).
    #[arg(long)]
    pub shard: Option<String>,
    /// File format of a --count batch (a single --out file takes its extension's).
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// Replace existing output files.
    #[arg(long)]
    pub force: bool,
    /// Leave clips whose file already exists alone (a restarted batch job resumes).
    #[arg(long, conflicts_with = "force")]
    pub skip_existing: bool,
    /// Print a JSON summary instead of text.
    #[arg(long)]
    pub json: bool,
}

/// An export format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// `docs/formats.md`'s JSON.
    Json,
    /// The same arrays as NPZ, for numpy.
    Npz,
    /// Binary glTF: both skinned hands on the WebXR skeleton, the object, one animation.
    Glb,
}

/// Flags of `macs pack`.
#[derive(Debug, clap::Args)]
pub struct PackArgs {
    /// The directory `macs train` wrote.
    #[arg(long)]
    pub from: PathBuf,
    /// Where the packed networks go (one folder per network, as in --from).
    #[arg(long)]
    pub out: PathBuf,
}

/// Flags of `macs eval`.
#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// The dataset directory; its held-out clips are the ground truth.
    #[arg(long, required_unless_present = "from_json")]
    pub data: Option<PathBuf>,
    /// The directory `macs train` wrote (traj/, and traj_no_mass/ for the ablation).
    #[arg(long, required_unless_present = "from_json")]
    pub weights: Option<PathBuf>,
    /// Render the report from the JSON an earlier run wrote instead of measuring: this
    /// version's layout and target checks on that run's numbers, in a second instead of an
    /// hour. --out and --json as usual; the measuring options do not apply.
    #[arg(long, conflicts_with_all = [
        "data", "weights", "plots", "quick", "tables", "samples", "seed", "sampler",
        "mass_guidance",
    ])]
    pub from_json: Option<PathBuf>,
    /// Samples per mass and action.
    #[arg(long, default_value_t = 8)]
    pub samples: usize,
    /// Seed of the sampling noise.
    #[arg(long, default_value_t = 2026)]
    pub seed: u64,
    /// The reverse process.
    #[arg(long, value_enum, default_value_t = SamplerArg::Ddpm)]
    pub sampler: SamplerArg,
    /// TrajDiff's mass guidance by traj_no_mass/ (from --weights, else the shipped one), as
    /// `macs generate --mass-guidance`; default: the shipped setting.
    #[arg(long)]
    pub mass_guidance: Option<f32>,
    /// Which tables to compute (comma-separated); all by default. Networks missing from
    /// --weights are the shipped ones.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = TableArg::ALL)]
    pub tables: Vec<TableArg>,
    /// Small sample counts and draws, for a smoke run (CI): 1 sample per mass and action,
    /// diversity draws of 20 pairs and 5 per action, 5 repeats. Overrides --samples.
    #[arg(long)]
    pub quick: bool,
    /// Also write the Markdown report here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the numbers as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Also draw the figures into this folder: acceleration histograms per mass (with the
    /// traj table), contact maps light vs heavy and one frame per action (with the cascade).
    #[arg(long)]
    pub plots: Option<PathBuf>,
}

/// A table of `macs eval`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TableArg {
    /// TrajDiff per training mass: peak speed and acceleration, acc. dist with and without mass
    /// conditioning (Table 4; the second column needs traj_no_mass/ in --weights).
    Traj,
    /// TrajDiff's peak speed and acceleration at twelve masses over the whole trusted range
    /// (0.05–10 kg), drawn with common noise: does a heavier object always move slower?
    Sweep,
    /// The whole pipeline per training mass: bone lengths, hand accelerations, palm share,
    /// m_col / m_dist / m_touch.
    Cascade,
    /// Table 1, diversity and multimodality (GT, ours, and the VAE / VAE-GAN baselines where
    /// --weights has them); needs the recognisers (`macs train recognizers`) in --weights.
    Variety,
    /// The mass probe, the user study's stand-in: does a recogniser trained on ground truth
    /// judge the 5 kg motion of a pair heavier than the 1 kg one? TrajDiff and HandDiff only,
    /// so minutes; needs the recognisers in --weights.
    Probe,
    /// Table 2, physical plausibility pooled over masses, with the fit without L_touch and
    /// without L_col.
    Plausibility,
    /// Table 3, HandDiff's keypoint acc. dist, and that of hand_no_vel/ and hand_no_acc/
    /// (`macs train hand --without vel|acc`) where --weights has them.
    Hands,
    /// Table 5, RatioNet against uniform timing on the held-out clips' paths.
    Timing,
}

impl TableArg {
    /// Every table.
    pub const ALL: [TableArg; 8] = [
        TableArg::Traj,
        TableArg::Sweep,
        TableArg::Cascade,
        TableArg::Variety,
        TableArg::Probe,
        TableArg::Plausibility,
        TableArg::Hands,
        TableArg::Timing,
    ];
}

/// A diffusion sampler on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum SamplerArg {
    /// Ancestral sampling over every step (the paper's).
    Ddpm,
    /// Strided DDIM with 30 steps (also accepted as `ddim`).
    #[value(alias = "ddim")]
    Fast,
}

/// Flags of `macs train`.
#[derive(Debug, clap::Args)]
pub struct TrainArgs {
    /// Which network, or `all` (one after another, each into its own folder under --out).
    #[arg(value_enum)]
    pub model: ModelArg,
    /// The dataset directory (as written by `macs capture`); its training split is used.
    #[arg(long)]
    pub data: PathBuf,
    /// Output directory; each network writes into OUT/<name>/.
    #[arg(long)]
    pub out: PathBuf,
    /// The Burn backend to train on.
    #[arg(long, value_enum, default_value_t = DeviceArg::Flex)]
    pub device: DeviceArg,
    /// Optimiser steps (default: the network's tuned default).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Clips per step (default: the network's tuned default).
    #[arg(long)]
    pub batch: Option<usize>,
    /// Peak learning rate (default: the network's tuned default).
    #[arg(long)]
    pub lr: Option<f64>,
    /// Seed of the initial weights, the data order and every step's noise.
    #[arg(long, default_value_t = 2026)]
    pub seed: u64,
    /// Minutes between checkpoints.
    #[arg(long, default_value_t = 2.0)]
    pub checkpoint_min: f64,
    /// Stop after this many minutes with a checkpoint; the same command resumes.
    #[arg(long)]
    pub budget_min: Option<f64>,
    /// Discard an existing checkpoint (and weights) and start over.
    #[arg(long)]
    pub restart: bool,
    /// Train without mass conditioning (the ablation of the paper's Table 4), into
    /// OUT/<name>_no_mass/.
    #[arg(long)]
    pub no_mass: bool,
    /// Train the diffusion models (traj, hand) without these temporal loss terms (the ablation
    /// of the paper's Table 3), into OUT/<name>_no_<term>/.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub without: Vec<LossTermArg>,
    /// The base channel width of the baselines' generators (vae, vaegan), both halves.
    /// Default: the width of the diffusion model each half replaces (64 for trajectories, 128
    /// for hands).
    #[arg(long)]
    pub baseline_width: Option<usize>,
    /// HandDiff's network: the temporal 1D UNet with the keypoints as channels (the default:
    /// 2.3× faster per step here), or the paper's 2D UNet over frames × keypoints.
    #[arg(long, value_enum, default_value_t = HandArchArg::Temporal1d)]
    pub hand_arch: HandArchArg,
    /// What the diffusion models (traj, hand) output: the clean sample (the default: 3–8×
    /// less acceleration error for the same training, BENCHMARKS.md) or the noise (the
    /// paper's Eq. 6; with the linear schedule only, since the cosine one's last step makes
    /// the losses on x̂₀ blow up).
    #[arg(long, value_enum, default_value_t = PredictArg::Sample)]
    pub predict: PredictArg,
    /// What the temporal convolutions of traj and hand see beyond a clip's ends: the edge
    /// frame repeated (the default, and the shipped networks': zeros cause spurious object
    /// accelerations and bone-length excursions at the first and last frames, BENCHMARKS.md)
    /// or zeros.
    #[arg(long, value_enum, default_value_t = PaddingArg::Edge)]
    pub frame_padding: PaddingArg,
    /// HandDiff's variances β_t over its 150 steps: the cosine schedule (the default since the
    /// v5 weights), whose last step is pure noise as sampling's first is, or the linear
    /// 1e-4 … 0.02 of v4 and before, which keeps 47 % of the keypoints in x_T and gave hands
    /// that never let go of a thrown object (BENCHMARKS.md).
    #[arg(long, value_enum, default_value_t = ScheduleArg::Cosine)]
    pub hand_schedule: ScheduleArg,
    /// TrajDiff's variances β_t over its 300 steps: the cosine schedule (the default since the
    /// v9 weights), whose last step is pure noise as sampling's first is, or the linear
    /// 1e-4 … 0.02 of v6 and before, which keeps 22 % of the trajectory in x_T and varied
    /// the trajectories less than ground truth. At 12 000 steps cosine followed the mass less
    /// closely than linear; at 24 000 (v9) it matches it over the five training masses
    /// (BENCHMARKS.md).
    #[arg(long, value_enum, default_value_t = ScheduleArg::Cosine)]
    pub traj_schedule: ScheduleArg,
    /// The last β of TrajDiff's linear schedule (default 0.02, Ho et al.'s). A larger one
    /// leaves less of the trajectory in x_T (0.04: √ᾱ_T = 0.047 at 300 steps) without the
    /// cosine schedule's shape; trained with 0.04 for 12 000 steps, TrajDiff varied more and
    /// followed the mass less closely, as cosine did at that length (BENCHMARKS.md). Only
    /// with `--traj-schedule linear`.
    #[arg(long)]
    pub traj_beta_end: Option<f64>,
    /// How TrajDiff's residual blocks take the step, mass and action: a gain and an offset
    /// on the normalised features (the default since the v4 weights: closer to the data at
    /// the light end, BENCHMARKS.md), or an offset alone (v3 and before).
    #[arg(long, value_enum, default_value_t = ConditioningArg::ScaleShift)]
    pub traj_conditioning: ConditioningArg,
    /// The factor on TrajDiff's log₁₀-mass feature before its condition layer. 4 (the
    /// default, the shipped TrajDiff's) lets a run of this length tell the heavy training
    /// masses apart (they lie within 0.39 of each other in log mass). It needs the default
    /// capture's gap masses (`macs capture --training-only-masses`): on the five paper masses
    /// alone it bends the response between and beyond them (BENCHMARKS.md), so train on such
    /// a capture with 1, the plain feature. It does nothing with --no-mass.
    #[arg(long, default_value_t = 4.0)]
    pub traj_mass_gain: f32,
    /// Print a JSON summary instead of text.
    #[arg(long)]
    pub json: bool,
}

/// A temporal loss term of the diffusion models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LossTermArg {
    /// L_vel, on first frame differences.
    Vel,
    /// L_acc, on second frame differences.
    Acc,
}

/// What a diffusion network is trained to output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PredictArg {
    /// The noise ε (paper Eq. 6).
    Noise,
    /// The clean sample x₀.
    Sample,
}

/// The padding of the temporal convolutions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PaddingArg {
    /// One zero frame each side.
    Zeros,
    /// The first and last frame repeated.
    Edge,
}

/// A diffusion model's β schedule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ScheduleArg {
    /// Nichol & Dhariwal's cosine.
    Cosine,
    /// Ho et al.'s linear 1e-4 … 0.02.
    Linear,
}

impl From<ScheduleArg> for BetaSchedule {
    fn from(arg: ScheduleArg) -> Self {
        match arg {
            ScheduleArg::Cosine => BetaSchedule::COSINE,
            ScheduleArg::Linear => BetaSchedule::LINEAR,
        }
    }
}

/// How a residual block takes its embedding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ConditioningArg {
    /// Added to the features.
    Shift,
    /// Scales and shifts the normalised features.
    ScaleShift,
}

/// A network on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelArg {
    /// TrajDiff: object trajectories from mass and action.
    Traj,
    /// HandDiff: both hands' keypoints from the trajectory, mass and action.
    Hand,
    /// ConNet: per-vertex hand contacts from keypoints, trajectory, mass and action.
    Contact,
    /// RatioNet: the mass-dependent timing along a drawn path.
    Ratio,
    /// All four networks of the cascade, one after another.
    All,
    /// The evaluation's three recognisers (hands, trajectory, whole motion: action and mass of
    /// a motion, trained on ground truth only), which `macs eval` measures diversity and the
    /// mass probe with. Not part of `all`.
    Recognizers,
    /// The VAE baseline of the paper, for trajectories and for hands (two networks, into
    /// OUT/vae_traj and OUT/vae_hand). Not part of `all`.
    Vae,
    /// The VAE-GAN baseline, likewise (OUT/vaegan_traj, OUT/vaegan_hand). Not part of `all`.
    Vaegan,
    /// The VAE baseline's trajectory half alone.
    VaeTraj,
    /// The VAE baseline's hand half alone.
    VaeHand,
    /// The VAE-GAN baseline's trajectory half alone.
    VaeganTraj,
    /// The VAE-GAN baseline's hand half alone.
    VaeganHand,
}

/// HandDiff's architecture on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum HandArchArg {
    /// The paper's 2D UNet (four levels, C = 16).
    Conv2d,
    /// The temporal 1D UNet (two levels, C = 128).
    Temporal1d,
}

/// A Burn backend on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum DeviceArg {
    /// Burn's pure-Rust CPU backend (rayon, SIMD): the fast one here.
    Flex,
    /// Burn's ndarray CPU backend (build with `--features ndarray`).
    #[cfg(feature = "ndarray")]
    Ndarray,
}

/// Flags of `macs capture`.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("mode").required(true).args(["out", "stats"])))]
pub struct CaptureArgs {
    /// Write the dataset into this directory (clips/ and manifest.json).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Instead of generating, read the dataset in this directory and print its statistics.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// With --stats: also plot the per-mass trends into this PNG.
    #[arg(long, requires = "stats")]
    pub plot: Option<PathBuf>,
    /// With --stats: only the clips of this part of the evaluation protocol.
    #[arg(long, value_enum, requires = "stats")]
    pub split: Option<SplitArg>,
    /// Takes per subject, mass and action.
    #[arg(long, default_value_t = 20, conflicts_with = "stats")]
    pub takes: u32,
    /// Seed of everything random: the same seed gives the same files.
    #[arg(long, default_value_t = 2026, conflicts_with = "stats")]
    pub seed: u64,
    /// Subject ids, comma-separated (default 0,1,2,3,4; the last is held out for evaluation).
    /// With --stats: only these subjects' clips.
    #[arg(long, value_delimiter = ',')]
    pub subjects: Option<Vec<u32>>,
    /// Sphere masses in kg, comma-separated (default the paper's 0.175,2,3.6,3.9,4.9). Giving
    /// them also drops the default training-only masses: `--masses 0.175,2,3.6,3.9,4.9` is
    /// the paper's protocol alone (3000 clips).
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        conflicts_with = "stats"
    )]
    pub masses: Option<Vec<f64>>,
    /// Further masses in kg, comma-separated, captured for training alone (the training takes
    /// of the training subjects), so that the held-out split stays that of --masses. Default
    /// with the default --masses: 0.05,0.5,1,1.4,2.8,5.5, the gaps in log mass between and
    /// beyond the paper's five, which the shipped networks were trained with (5592 clips).
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        conflicts_with = "stats"
    )]
    pub training_only_masses: Option<Vec<f64>>,
    /// Actions, comma-separated (default all six).
    #[arg(long, value_delimiter = ',', conflicts_with = "stats")]
    pub actions: Option<Vec<macs::core::action::Action>>,
    /// Frames per clip (30 fps).
    #[arg(long, default_value_t = 120, conflicts_with = "stats")]
    pub frames: usize,
    /// Regenerate over an existing dataset (matching clips are kept), or replace the plot.
    #[arg(long)]
    pub force: bool,
    /// Print a JSON summary instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Flags of `macs hand`.
#[derive(Debug, clap::Args)]
pub struct HandArgs {
    /// Which hand.
    #[arg(long, value_enum, default_value_t = SideArg::Right)]
    pub side: SideArg,
    /// A named pose.
    #[arg(long, value_enum, default_value_t = PoseArg::Rest)]
    pub pose: PoseArg,
    /// Output file (.obj).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace the output file if it exists.
    #[arg(long)]
    pub force: bool,
    /// Print a JSON summary on standard output.
    #[arg(long)]
    pub json: bool,
}

/// A part of the dataset's evaluation protocol on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SplitArg {
    /// The training clips.
    Train,
    /// Held-out takes of the training subjects.
    TestTake,
    /// Every take of the held-out subjects.
    TestSubject,
    /// Both held-out parts: what `macs eval` compares against.
    HeldOut,
}

impl SplitArg {
    /// Whether a clip of `split` belongs to this selection.
    pub fn includes(self, split: Split) -> bool {
        match self {
            SplitArg::Train => split == Split::Train,
            SplitArg::TestTake => split == Split::TestTake,
            SplitArg::TestSubject => split == Split::TestSubject,
            SplitArg::HeldOut => split != Split::Train,
        }
    }
}

/// A hand side on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum SideArg {
    /// The left hand.
    Left,
    /// The right hand.
    Right,
}

/// A named pose on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum PoseArg {
    /// Flat hand, fingers slightly spread (all angles zero).
    Rest,
    /// Closed fist.
    Fist,
    /// Thumb–index pinch.
    Pinch,
}
