//! The controllers the command line can name.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use ftrnav_world::{Controller, Seek};

/// `--controller` help text: every name this build knows.
pub const HELP: &str = "Controller: seek (turn toward the goal, no avoidance); fl / fl-left (fuzzy, left-turn \
variant, multi-U escape on), fl-right (right-turn variant), fl-no-trap, fl-left-no-trap, fl-right-no-trap (escape off); dwa (dynamic window approach); apf (artificial potential field); lstm-ft, lstm-ftr (the shipped LSTM planners in models/)";

/// Builds a controller by name.
pub fn make(name: &str) -> Result<Box<dyn Controller>> {
    if name == "seek" {
        return Ok(Box::new(Seek::default()));
    }
    if let Some(fl) = ftrnav_fuzzy::by_name(name) {
        return Ok(Box::new(fl));
    }
    if let Some(b) = ftrnav_baselines::by_name(name) {
        return Ok(b);
    }
    if name == "lstm-ft" || name == "lstm-ftr" {
        let dir = shipped_model_dir(&format!("models/{name}"));
        let model = ftrnav_lstm::Model::load(&dir).with_context(|| format!("controller `{name}`"))?;
        return Ok(Box::new(ftrnav_lstm::FastPlanner::new(&model, name)));
    }
    bail!("unknown controller `{name}` (known: {})", names().join(", "))
}

/// Every name [`make`] accepts.
pub fn names() -> Vec<&'static str> {
    std::iter::once("seek")
        .chain(ftrnav_fuzzy::NAMES.iter().copied())
        .chain(ftrnav_baselines::NAMES.iter().copied())
        .collect()
}

/// A model folder: `default` in the current folder, else in the repository
/// this binary was built from (like shipped maps). When neither exists,
/// the path as the user would create it.
pub fn shipped_model_dir(default: &str) -> PathBuf {
    let local = PathBuf::from(default);
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(default);
    if !local.is_dir() && repo.is_dir() { repo } else { local }
}
