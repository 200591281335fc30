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

/// Refuses test maps for a learning `command` unless `allow` (the
/// `--allow-test-maps` flag), and says so on stderr when they are allowed.
/// `maps` are loaded maps; `names` are maps known by name only (a
/// dataset's sequences).
pub fn guard_learning(maps: &[ftrnav_map::Map], names: &[String], command: &str, allow: bool) -> Result<()> {
    let mut used = ftrnav_map::check_learning_use(maps, command, allow)?;
    used.extend(ftrnav_map::check_learning_use_by_name(names, command, allow)?);
    used.sort();
    used.dedup();
    if !used.is_empty() {
        #[allow(clippy::print_stderr)]
        {
            eprintln!(
                "warning: --allow-test-maps: `{command}` uses test-split maps ({}); results on them are no longer \
                 held-out test results",
                used.join(", ")
            );
        }
    }
    Ok(())
}
