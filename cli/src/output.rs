//! Writing result files atomically.

use std::path::Path;

use anyhow::{Context, Result};

/// Writes a result file atomically (see [`ftrnav_map::write_atomic`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    ftrnav_map::write_atomic(path, bytes).with_context(|| format!("{}: cannot write", path.display()))
}

/// Creates `dir` if needed and checks a file can be written in it, before
/// minutes of work are spent ([`ftrnav_map::check_writable_dir`]).
pub fn check_writable_dir(dir: &Path) -> Result<()> {
    ftrnav_map::check_writable_dir(dir).context("cannot write here")
}

/// Checks a file can be written at `out` ([`ftrnav_map::check_writable`]).
pub fn check_writable(out: &Path) -> Result<()> {
    ftrnav_map::check_writable(out).context("cannot write here")
}
