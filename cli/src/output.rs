//! Writing result files atomically and parsing small values.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, bail};

/// Writes `bytes` to `path` through a temporary file in the same folder and
/// a rename, so a failure never leaves a half-written file behind.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut tmp = tempfile::NamedTempFile::new_in(dir).with_context(|| format!("{}: cannot write here", path.display()))?;
    tmp.write_all(bytes).with_context(|| format!("{}: write failed", path.display()))?;
    tmp.persist(path).with_context(|| format!("{}: cannot create file", path.display()))?;
    Ok(())
}

/// Parses `a,b` or `a,b,c` numbers; `what` names the flag in errors.
pub fn parse_numbers(text: &str, what: &str, min: usize, max: usize) -> Result<Vec<f32>> {
    let vals: Vec<f32> = text
        .split(',')
        .map(|s| s.trim().parse::<f32>().with_context(|| format!("{what}: `{s}` is not a number")))
        .collect::<Result<_>>()?;
    if vals.len() < min || vals.len() > max {
        bail!("{what}: expected {} comma-separated numbers, got {}", if min == max { min.to_string() } else { format!("{min} or {max}") }, vals.len());
    }
    if let Some(v) = vals.iter().find(|v| !v.is_finite()) {
        bail!("{what}: {v} is not a finite number");
    }
    Ok(vals)
}
