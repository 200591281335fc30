//! The controllers the command line can name.

use anyhow::{Result, bail};
use ftrnav_world::{Controller, Seek};

/// `--controller` help text: every name this build knows.
pub const HELP: &str = "Controller: seek (turn toward the goal, no avoidance); fl / fl-left (fuzzy, left-turn \
variant, multi-U escape on), fl-right (right-turn variant), fl-no-trap, fl-left-no-trap, fl-right-no-trap (escape off); dwa (dynamic window approach); apf (artificial potential field)";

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
    bail!("unknown controller `{name}` (known: {})", names().join(", "))
}

/// Every name [`make`] accepts.
pub fn names() -> Vec<&'static str> {
    std::iter::once("seek")
        .chain(ftrnav_fuzzy::NAMES.iter().copied())
        .chain(ftrnav_baselines::NAMES.iter().copied())
        .collect()
}
