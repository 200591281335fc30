//! Writing result files atomically and parsing small values.

use std::path::Path;

use anyhow::{Context, Result, bail};

/// Writes a result file atomically (see [`ftrnav_map::write_atomic`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    ftrnav_map::write_atomic(path, bytes).with_context(|| format!("{}: cannot write", path.display()))
}

/// Parses `a,b` or `a,b,c` numbers; `what` names the flag in errors.
pub fn parse_numbers(text: &str, what: &str, min: usize, max: usize) -> Result<Vec<f32>> {
    let vals: Vec<f32> = text
        .split(',')
        .map(|s| s.trim().parse::<f32>().with_context(|| format!("{what}: `{s}` is not a number")))
        .collect::<Result<_>>()?;
    if vals.len() < min || vals.len() > max {
        bail!(
            "{what}: expected {} comma-separated numbers, got {}",
            if min == max { min.to_string() } else { format!("{min} or {max}") },
            vals.len()
        );
    }
    if let Some(v) = vals.iter().find(|v| !v.is_finite()) {
        bail!("{what}: {v} is not a finite number");
    }
    Ok(vals)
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
