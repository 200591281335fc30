//! One module per subcommand.

use std::process::ExitCode;

use anyhow::{Context, Result};

use crate::args::{Cli, Command};

mod collect;
mod dataset;
mod map;
mod run;

/// Dispatches a parsed command line.
pub fn run(cli: Cli) -> Result<ExitCode> {
    if let Some(n) = cli.threads {
        if n == 0 {
            anyhow::bail!("--threads must be at least 1");
        }
        rayon::ThreadPoolBuilder::new().num_threads(n).build_global().context("setting up the thread pool")?;
    }
    match cli.command {
        Command::Run(args) => run::run(args),
        Command::Map(cmd) => map::run(cmd),
        Command::Collect(args) => collect::run(args),
        Command::Dataset(cmd) => dataset::run(cmd),
    }
}
