//! Fixtures shared by ftrnav's criterion benchmarks (`bench_main.rs`).

use std::path::PathBuf;

use ftrnav_map::Map;

/// The repository root.
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Loads a shipped map from `maps/`.
pub fn shipped_map(name: &str) -> Map {
    let path = repo_root().join("maps").join(format!("{name}.toml"));
    match ftrnav_map::load(&path, None) {
        Ok(m) => m,
        Err(e) => panic!("benchmark fixture: {e}"),
    }
}

/// Loads a BARN grid from the shipped `data/barn` at 1 m per cell.
pub fn barn_map(index: u32) -> Map {
    let path = repo_root().join("data/barn/grid").join(format!("grid_{index}.txt"));
    match ftrnav_map::load(&path, Some(1.0)) {
        Ok(m) => m,
        Err(e) => panic!("benchmark fixture: {e}"),
    }
}
