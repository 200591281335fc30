//! Finding map files by name.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

/// Where the shipped maps live: `maps/` in the current folder, else the
/// repository this binary was built from.
fn shipped_dirs() -> Vec<PathBuf> {
    vec![PathBuf::from("maps"), Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("maps")]
}

/// A map argument: a path to a file, or the name of a shipped map
/// (`home` → `maps/home.toml`).
pub fn resolve(arg: &str) -> Result<PathBuf> {
    let p = PathBuf::from(arg);
    if p.extension().is_some() || arg.contains('/') {
        return Ok(p);
    }
    for dir in shipped_dirs() {
        let cand = dir.join(format!("{arg}.toml"));
        if cand.is_file() {
            return Ok(cand);
        }
    }
    bail!("unknown map `{arg}`: not a file, and no maps/{arg}.toml")
}

/// Loads a comma-separated list of maps.
pub fn load_list(list: &str, scale: Option<f32>) -> Result<Vec<ftrnav_map::Map>> {
    let names: Vec<&str> = list.split(',').map(str::trim).filter(|s| !s.is_empty()).collect();
    if names.is_empty() {
        bail!("no maps given");
    }
    names.iter().map(|n| Ok(ftrnav_map::load(&resolve(n)?, scale)?)).collect()
}
