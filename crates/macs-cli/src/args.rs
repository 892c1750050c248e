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
