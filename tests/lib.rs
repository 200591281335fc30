//! Shared helpers for ftrnav's integration tests (`tests/it`), and the
//! bodies of the fuzz targets ([`fuzz`]).

pub mod fuzz;

use std::path::PathBuf;

/// The repository root.
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The shipped maps folder, `maps/`.
pub fn maps_dir() -> PathBuf {
    repo_root().join("maps")
}

/// The external data folder `../shared/data` beside the repository.
pub fn shared_data() -> PathBuf {
    repo_root().join("..").join("shared").join("data")
}
