//! The maps of the repository's `maps/` folder, embedded in the build, so
//! that a shipped map is found by name (`home`, `fig19d-u-shape` …) from
//! any folder, by the command line and by the Python module alike.
//!
//! ```
//! let home = ftrnav_map::shipped::load("home")?;
//! assert_eq!(home.source, std::path::Path::new("maps/home.toml"));
//! assert!(ftrnav_map::shipped::NAMES.contains(&"fig19d-u-shape"));
//! assert!(ftrnav_map::shipped::load("atlantis").is_err());
//! # Ok::<(), ftrnav_map::MapError>(())
//! ```

use crate::{Map, MapError};

/// Every shipped map: its name (the file's stem) and its text. Sorted by
/// name; a test checks this table against the files in `maps/`.
const MAPS: [(&str, &str); 16] = [
    ("collect-common", include_str!("../../../maps/collect-common.toml")),
    ("collect-complex", include_str!("../../../maps/collect-complex.toml")),
    ("collect-multi-u", include_str!("../../../maps/collect-multi-u.toml")),
    ("collect-u", include_str!("../../../maps/collect-u.toml")),
    ("empty", include_str!("../../../maps/empty.toml")),
    ("fig10-success-test", include_str!("../../../maps/fig10-success-test.toml")),
    ("fig15a-discrete-dense", include_str!("../../../maps/fig15a-discrete-dense.toml")),
    ("fig15b-mixed", include_str!("../../../maps/fig15b-mixed.toml")),
    ("fig19a-near-target", include_str!("../../../maps/fig19a-near-target.toml")),
    ("fig19b-discrete", include_str!("../../../maps/fig19b-discrete.toml")),
    ("fig19c-l-shape", include_str!("../../../maps/fig19c-l-shape.toml")),
    ("fig19d-u-shape", include_str!("../../../maps/fig19d-u-shape.toml")),
    ("fig19e-multi-u", include_str!("../../../maps/fig19e-multi-u.toml")),
    ("fig19f-complex", include_str!("../../../maps/fig19f-complex.toml")),
    ("fig22-dynamic", include_str!("../../../maps/fig22-dynamic.toml")),
    ("home", include_str!("../../../maps/home.toml")),
];

/// The names of [`MAPS`], in the same (sorted) order.
const NAME_TABLE: [&str; MAPS.len()] = {
    let mut names = [""; MAPS.len()];
    let mut i = 0;
    while i < MAPS.len() {
        names[i] = MAPS[i].0;
        i += 1;
    }
    names
};

/// The names of the shipped maps (`maps/NAME.toml`), sorted.
pub const NAMES: &[&str] = &NAME_TABLE;

/// The TOML text of the shipped map `name`, or `None` when there is none
/// of that name.
pub fn text(name: &str) -> Option<&'static str> {
    MAPS.iter().find(|(n, _)| *n == name).map(|(_, text)| *text)
}

/// Parses and validates the shipped map `name`; its
/// [`source`](Map::source), and every error, names `maps/NAME.toml`.
/// Fails with [`MapError::UnknownName`], which lists [`NAMES`], when there
/// is no shipped map of that name.
pub fn load(name: &str) -> Result<Map, MapError> {
    let text = text(name).ok_or_else(|| MapError::UnknownName { name: name.to_string(), not_a_file: false })?;
    Map::from_toml_str(text, format!("maps/{name}.toml"))
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    #[test]
    fn every_shipped_map_parses_and_validates() {
        for name in NAMES {
            let map = load(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            map.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(map.source, Path::new("maps").join(format!("{name}.toml")));
            map.pairs(&map.robot_profile()).unwrap_or_else(|e| panic!("{name}: pairs: {e}"));
        }
    }

    #[test]
    fn the_table_matches_the_maps_folder() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../maps");
        let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .map(|p| p.file_stem().unwrap().to_str().unwrap().to_string())
            .collect();
        on_disk.sort();
        assert_eq!(NAMES, on_disk, "maps/ and shipped::MAPS disagree: update the table in src/shipped.rs");
        assert!(NAMES.windows(2).all(|w| w[0] < w[1]), "NAMES is sorted and has no duplicate");
        for name in NAMES {
            let file = std::fs::read_to_string(dir.join(format!("{name}.toml"))).unwrap();
            assert_eq!(text(name), Some(file.as_str()), "{name}: the embedded text is the file's");
        }
    }

    #[test]
    fn an_unknown_name_lists_the_known_ones() {
        assert_eq!(text("atlantis"), None);
        let e = load("atlantis").unwrap_err().to_string();
        assert!(e.starts_with("unknown map `atlantis`: no shipped map of that name (known: "), "{e}");
        assert!(e.contains("collect-common, collect-complex") && e.contains("home)"), "{e}");
    }
}
