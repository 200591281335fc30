//! `ftrnav`: local path planning for a differential-drive robot with a 180°
//! lidar — simulation, data collection, training and evaluation.
//!
//! The binary is thin: it parses arguments and calls the library crates.
//! Each subcommand lives in `commands/`.

use std::process::ExitCode;

use clap::Parser;

mod args;
mod commands;
mod controllers;
mod maps;
mod output;

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    match commands::run(cli) {
        Ok(code) => code,
        Err(err) => {
            #[allow(clippy::print_stderr)]
            {
                eprintln!("error: {err:#}");
            }
            ExitCode::FAILURE
        }
    }
}
