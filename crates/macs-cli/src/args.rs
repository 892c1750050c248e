//! Every flag of the `macs` command, in one place.

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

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
    /// Pose the procedural hand model and write it as a mesh (OBJ), to inspect it in any 3-D tool.
    Hand(HandArgs),
    /// Generate the synthetic, physics-grounded training capture (NPZ clips and a manifest), or
    /// with --stats print and plot the per-mass statistics of a captured dataset.
    Capture(CaptureArgs),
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
    /// Takes per subject, mass and action.
    #[arg(long, default_value_t = 20)]
    pub takes: u32,
    /// Seed of everything random: the same seed gives the same files.
    #[arg(long, default_value_t = 2026)]
    pub seed: u64,
    /// Subject ids, comma-separated (default 0,1,2,3,4; the last is held out for evaluation).
    #[arg(long, value_delimiter = ',')]
    pub subjects: Option<Vec<u32>>,
    /// Sphere masses in kg, comma-separated (default the paper's 0.175,2,3.6,3.9,4.9).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub masses: Option<Vec<f64>>,
    /// Actions, comma-separated (default all six).
    #[arg(long, value_delimiter = ',')]
    pub actions: Option<Vec<macs::core::action::Action>>,
    /// Frames per clip (30 fps).
    #[arg(long, default_value_t = 120)]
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
