//! One module per subcommand.

use std::process::ExitCode;

use anyhow::Result;

use crate::args::{Cli, Command};

mod collect;
mod dataset;
mod evaluate;
mod imitate;
mod log;
mod map;
mod model;
mod oed;
mod pretrain;
mod refine;
mod run;

/// Dispatches a parsed command line.
pub fn run(cli: Cli) -> Result<ExitCode> {
    if cli.threads == Some(0) {
        anyhow::bail!("--threads must be at least 1");
    }
    match cli.command {
        Command::Run(args) => run::run(args),
        Command::Map(cmd) => map::run(cmd),
        Command::Collect(args) => collect::run(args),
        Command::Dataset(cmd) => dataset::run(cmd),
        Command::Pretrain(args) => pretrain::run(args),
        Command::Imitate(args) => imitate::run(args),
        Command::Log(cmd) => log::run(cmd),
        Command::Model(cmd) => model::run(cmd),
        Command::Evaluate(args) => evaluate::run(args),
        Command::Refine(args) => refine::run(args),
    }
}
