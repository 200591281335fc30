//! Importers: other people's map formats into [`Map`].
//!
//! | file name              | importer                 | default scale            |
//! |------------------------|--------------------------|--------------------------|
//! | `*.toml`               | native ([`Map::from_toml_file`]) | —                |
//! | `*.yaml` / `*.yml`     | [`ros`] `map_server` YAML + PGM | the YAML's `resolution` |
//! | `grid_*.txt`           | [`barn`] grid + `../path/path_N.npy` | 1 m per cell |
//! | `*.map`                | [`movingai`] map         | 1 m per cell             |
//! | `*.scen`               | [`movingai`] scenario (its map + every pair) | 1 m per cell |
//!
//! Grid formats go through an [`OccupancyGrid`], whose occupied cells are
//! merged into few axis-aligned rectangles (see [`grid`]) so ray casts stay
//! fast. Every imported map has `format = FORMAT_VERSION`, `name` = the file
//! stem, `source` = the path, and a `description` naming the source format,
//! the scale, what unknown cells became and how many pairs were dropped.
//!
//! **Dropped pairs.** A start or goal that sits at a cell centre next to an
//! obstacle may be closer than the robot's radius (0.25 m by default) once
//! the grid is scaled down. Such a pair is dropped rather than failing the
//! whole import; the description says `K of N pairs kept, D dropped`.
//! Everything else is validated as for a native map, and any other problem
//! is an error.

pub mod barn;
pub mod grid;
pub mod movingai;
pub mod ros;

use std::path::Path;

pub use grid::OccupancyGrid;

use crate::{Map, MapError, Pair};

/// What to do with cells whose state the source does not know (ROS
/// `map_server` pixels between `free_thresh` and `occupied_thresh`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UnknownCells {
    /// Treat them as obstacles: a planner never drives into unexplored
    /// space, and the unknown band around a scanned building becomes a
    /// solid wall instead of an open void.
    #[default]
    Occupied,
    /// Treat them as free space.
    Free,
}

impl UnknownCells {
    /// The word used in map descriptions.
    pub fn describe(self) -> &'static str {
        match self {
            UnknownCells::Occupied => "occupied",
            UnknownCells::Free => "free",
        }
    }
}

/// Knobs of the importers; [`Default`] is what [`load_any`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImportOptions {
    /// Metres per cell for grid formats (`None`: each importer's default,
    /// see the module table). For ROS maps it overrides `resolution`.
    pub scale: Option<f32>,
    /// What unknown cells become.
    pub unknown: UnknownCells,
}

/// Reads any supported format, chosen by file name (see the module docs),
/// with default options except `scale`. Ignores `scale` for native maps.
pub fn load_any(path: &Path, scale: Option<f32>) -> Result<Map, MapError> {
    load_with(path, &ImportOptions { scale, ..ImportOptions::default() })
}

/// Reads any supported format, chosen by file name, with explicit options.
pub fn load_with(path: &Path, options: &ImportOptions) -> Result<Map, MapError> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default().to_ascii_lowercase();
    if name.ends_with(".toml") {
        return Map::from_toml_file(path);
    }
    // Outside maps stand for worlds the project has never seen: test
    // (crate::split), except BARN's, which its importer splits by index.
    let importer: fn(&Path, &ImportOptions) -> Result<Map, MapError> =
        if name.ends_with(".yaml") || name.ends_with(".yml") {
            ros::load
        } else if name.starts_with("grid_") && name.ends_with(".txt") {
            barn::load
        } else if name.ends_with(".map") {
            movingai::load_map
        } else if name.ends_with(".scen") {
            movingai::load_scen
        } else {
            return Err(MapError::UnknownFormat { path: path.to_path_buf() });
        };
    if let Some(s) = options.scale
        && !(s.is_finite() && s > 0.0)
    {
        return Err(MapError::invalid(path, "scale", format!("must be a finite number > 0 (m per cell), got {s}")));
    }
    let mut map = importer(path, options)?;
    map.split.get_or_insert(crate::Split::Test);
    Ok(map)
}

/// The file stem as a map name.
pub(crate) fn stem(path: &Path) -> String {
    path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "imported".into())
}

/// The file name for messages and descriptions.
pub(crate) fn file_name(path: &Path) -> String {
    path.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| path.display().to_string())
}

/// Adds the `candidates` that the robot fits at, notes in the description
/// how many were dropped, and validates the result. `map.source` must
/// already be set so errors name the file.
pub(crate) fn finish(mut map: Map, candidates: Vec<Pair>) -> Result<Map, MapError> {
    if !candidates.is_empty() {
        let profile = map.robot_profile();
        // Fails only on an invalid obstacle, which is an error of the
        // whole import, not of one pair.
        let scene = map.static_scene()?;
        let n = candidates.len();
        let fits = |p: &Pair| {
            p.heading_deg.is_none_or(f32::is_finite)
                && map.check_point(&scene, &profile, p.start, 0.0).is_ok()
                && map.check_point(&scene, &profile, p.goal, 0.0).is_ok()
        };
        let kept: Vec<Pair> = candidates.into_iter().filter(fits).collect();
        let dropped = n - kept.len();
        map.description.push_str(&format!(
            "; {} of {n} pairs kept, {dropped} dropped (start or goal closer than the robot's {} m radius to an \
             obstacle or the bounds at this scale)",
            kept.len(),
            profile.radius
        ));
        map.pairs = kept;
    }
    map.validate()?;
    Ok(map)
}

/// Reads a whole file, naming it in the error.
pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>, MapError> {
    std::fs::read(path).map_err(|source| MapError::Io { path: path.to_path_buf(), source })
}

/// Reads a whole UTF-8 text file, naming it in the error.
pub(crate) fn read_text(path: &Path) -> Result<String, MapError> {
    std::fs::read_to_string(path).map_err(|source| MapError::Io { path: path.to_path_buf(), source })
}

/// Shared by the importers' tests: the data folder and a parser for the
/// dropped-pair count in descriptions.
#[cfg(test)]
pub(crate) mod testutil {
    use std::path::PathBuf;

    /// The repository's `data/` folder (the shipped benchmark maps).
    pub fn data(rel: &str) -> PathBuf {
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data")).join(rel)
    }

    /// The `D` of "`K of N pairs kept, D dropped`".
    pub fn dropped(description: &str) -> Option<usize> {
        let i = description.find(" dropped (")?;
        description[..i].rsplit(' ').next()?.parse().ok()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, reason = "a failing unwrap is a failing test, with its line")]
mod tests {
    use super::*;

    #[test]
    fn unknown_extension_names_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("world.png");
        std::fs::write(&path, b"x").unwrap();
        let err = load_any(&path, None).unwrap_err();
        assert!(matches!(err, MapError::UnknownFormat { .. }), "{err}");
        assert!(err.to_string().contains("world.png"), "{err}");
        // A `.txt` that is not `grid_*.txt` is not BARN.
        let err = load_any(&dir.path().join("notes.txt"), None).unwrap_err();
        assert!(matches!(err, MapError::UnknownFormat { .. }), "{err}");
    }

    #[test]
    fn bad_scale_is_rejected() {
        let err = load_any(&testutil::data("movingai/maps/empty-32-32.map"), Some(0.0)).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("empty-32-32.map") && msg.contains("scale"), "{msg}");
    }

    #[test]
    fn dispatch_reaches_every_importer() {
        for (rel, pairs) in
            [("rosmaps/turtlebot3_map.yaml", 0), ("barn/grid/grid_1.txt", 1), ("movingai/maps/random-32-32-10.map", 0)]
        {
            let path = testutil::data(rel);
            let map = load_any(&path, None).unwrap();
            assert_eq!(map.format, crate::FORMAT_VERSION);
            assert_eq!(map.source, path);
            assert_eq!(map.pairs.len(), pairs, "{rel}");
            assert!(!map.obstacles.is_empty(), "{rel}");
        }
        let scen = load_any(&testutil::data("movingai/scen/random-32-32-10-random-1.scen"), None).unwrap();
        assert!(!scen.pairs.is_empty());
    }

    #[test]
    fn dropped_parser_reads_descriptions() {
        assert_eq!(testutil::dropped("x; 3 of 5 pairs kept, 2 dropped (start ...)"), Some(2));
        assert_eq!(testutil::dropped("no pairs"), None);
    }
}
