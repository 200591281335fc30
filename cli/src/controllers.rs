//! The controllers the command line can name.

use anyhow::{Result, bail};
use ftrnav_world::{Controller, Seek};

/// `--controller` help text: every name this build knows.
pub const HELP: &str = "Controller: seek (turn toward the goal, no avoidance)";

/// Names accepted by [`make`].
pub const NAMES: &[&str] = &["seek"];

/// Builds a controller by name.
pub fn make(name: &str) -> Result<Box<dyn Controller>> {
    match name {
        "seek" => Ok(Box::new(Seek::default())),
        other => bail!("unknown controller `{other}` (known: {})", NAMES.join(", ")),
    }
}
