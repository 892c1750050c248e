//! The `macs` command line.

mod args;
mod capture;
mod hand;
mod plot;

use std::process::ExitCode;

use clap::Parser;

use args::{Args, Command};

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        Command::Hand(hand_args) => hand::run(&hand_args),
        Command::Capture(capture_args) => capture::run(&capture_args),
    }
}
