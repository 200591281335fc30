//! Maps by name or path (see [`ftrnav_map::load_named`]).

use anyhow::{Result, bail};

/// Loads a comma-separated list of maps, each a path or the name of a
/// shipped map.
pub fn load_list(list: &str, scale: Option<f32>) -> Result<Vec<ftrnav_map::Map>> {
    let names: Vec<&str> = list.split(',').map(str::trim).filter(|s| !s.is_empty()).collect();
    if names.is_empty() {
        bail!("no maps given");
    }
    names.iter().map(|n| Ok(ftrnav_map::load_named(n, scale)?)).collect()
}
