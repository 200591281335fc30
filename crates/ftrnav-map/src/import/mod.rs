//! Importers: other people's map formats into [`Map`](crate::Map).
//!
//! Grid formats are turned into few axis-aligned rectangles (see
//! [`grid`]) so ray casts stay fast.

use std::path::Path;

use crate::{Map, MapError};

/// Reads any supported format, chosen by file name (see the crate docs).
pub fn load_any(path: &Path, _scale: Option<f32>) -> Result<Map, MapError> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default().to_ascii_lowercase();
    if name.ends_with(".toml") {
        return Map::from_toml_file(path);
    }
    Err(MapError::UnknownFormat { path: path.to_path_buf() })
}
