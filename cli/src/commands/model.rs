//! `ftrnav model jitter`.

use std::process::ExitCode;

use anyhow::{Context, Result};
use ftrnav_lstm::Model;

use crate::args::ModelCommand;

/// Runs a model subcommand.
pub fn run(cmd: ModelCommand) -> Result<ExitCode> {
    let ModelCommand::Jitter { model, out, relative, seed } = cmd;
    let m = Model::load(&model)?;
    if out.join(ftrnav_lstm::CONFIG_FILE).exists() {
        anyhow::bail!(
            "{}: already holds a model; give another --out (a jittered copy never replaces a model)",
            out.display()
        );
    }
    let jittered = m.jittered(relative, seed).context("--relative")?;
    crate::output::check_writable_dir(&out)?;
    jittered.save(&out).with_context(|| format!("{}: cannot write the model", out.display()))?;
    #[allow(clippy::print_stdout)]
    {
        println!("wrote {} (weights × (1 ± {relative}), seed {seed}; digest {})", out.display(), jittered.digest());
    }
    Ok(ExitCode::SUCCESS)
}
