//! The `macs` command line.

mod args;
mod capture;
mod clips;
mod eval;
mod eval_cascade;
mod eval_hand_terms;
mod eval_motions;
mod eval_plausibility;
mod eval_plots;
mod eval_probe;
mod eval_sweep;
mod eval_targets;
mod eval_timing;
mod eval_traj;
mod eval_variety;
mod generate;
mod hand;
mod network_files;
mod pack;
mod plot;
mod progress;
mod train;

use std::process::ExitCode;

use clap::Parser;

use args::{Args, Command};

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {}", macs::describe(error.as_ref()));
            ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        Command::Generate(generate_args) => generate::run(&generate_args),
        Command::Hand(hand_args) => hand::run(&hand_args),
        Command::Capture(capture_args) => capture::run(&capture_args),
        Command::Train(train_args) => train::run(&train_args),
        Command::Eval(eval_args) => eval::run(&eval_args),
        Command::Pack(pack_args) => pack::run(&pack_args),
    }
}
