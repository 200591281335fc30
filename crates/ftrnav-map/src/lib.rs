//! Maps for ftrnav: the native file format, its validation, seeded
//! start–goal sampling, and importers for other people's maps.
//!
//! A [`Map`] is plain data: world bounds (always a solid boundary), static
//! obstacles ([`Shape`]s), moving obstacles ([`Mover`]s), fixed start–goal
//! [`Pair`]s and/or a seeded [`Sampler`] of random free pairs, an optional
//! [`RobotProfile`] override and a description. The native format is TOML
//! (see `maps/README.md` for the complete reference and the reasons).
//!
//! [`load`] reads any supported format, picked by the file name:
//!
//! | file                         | format                               |
//! |------------------------------|--------------------------------------|
//! | `*.toml`                     | native ftrnav map                    |
//! | `*.yaml` / `*.yml`           | ROS `map_server` YAML + its PGM      |
//! | `grid_N.txt`                 | BARN grid (+ `../path/path_N.npy`)   |
//! | `*.map`                      | MovingAI map (no pairs)              |
//! | `*.scen`                     | MovingAI scenario: its map + pairs   |
//!
//! [`load_named`] also takes the name of a shipped map (`home` →
//! `maps/home.toml`), found in the current folder or else in the copy of
//! `maps/` embedded in the build ([`shipped`]).
//!
//! ```
//! let text = r#"
//! format = 1
//! name = "corridor"
//! bounds = { min = [0.0, 0.0], max = [20.0, 10.0] }
//! [[obstacle]]
//! type = "box"
//! center = [10.0, 5.0]
//! size = [1.0, 4.0]
//! [[pair]]
//! start = [2.0, 5.0]
//! goal = [18.0, 5.0]
//! "#;
//! let map = ftrnav_map::Map::from_toml_str(text, "corridor.toml").unwrap();
//! let pairs = map.pairs(&map.robot_profile()).unwrap();
//! assert_eq!(pairs.len(), 1);
//! ```

mod atomic;
mod error;
mod generate;
mod map;
mod mover;
mod profile;
mod sampler;
pub mod split;

pub mod import;
pub mod shipped;

pub use atomic::{check_writable, check_writable_dir, write_atomic, write_atomic_set};
pub use error::MapError;
pub use ftrnav_geom::Shape;
pub use generate::{
    BUILDING_SEPARATION, BUILDING_SIZE, MOVER_SIZE, UNMAPPED_GAP, WorldKind, add_movers, add_unmapped, generate,
    world_seed,
};
pub use map::{Bounds, FORMAT_VERSION, Map, Pair, StartGoal, TaskChoice};
pub use mover::{MoveMode, Mover};
pub use profile::RobotProfile;
pub use sampler::{HeadingRule, Sampler, mix_seed};
pub use split::{Split, barn_index, check_learning_use, check_learning_use_by_name, split_of_name};

use std::path::Path;

/// Reads a map of any supported format (see the table above). `scale`
/// sets metres per cell for grid formats and is ignored otherwise
/// (`None` uses each importer's documented default).
pub fn load(path: &Path, scale: Option<f32>) -> Result<Map, MapError> {
    import::load_any(path, scale)
}

/// A map argument as users give it: a path, or the name of a shipped map.
///
/// - `arg` with an extension or a `/` is a path, read by [`load`]
///   (`scale` as there);
/// - else `maps/{arg}.toml` in the current folder, when it is a file (so a
///   checkout's edited maps win);
/// - else the shipped map of that name embedded in the build
///   ([`shipped::load`]);
/// - else [`MapError::UnknownName`], which lists the shipped maps.
///
/// ```
/// let home = ftrnav_map::load_named("home", None)?;
/// assert_eq!(home.name, ftrnav_map::shipped::load("home")?.name);
/// let e = ftrnav_map::load_named("atlantis", None).unwrap_err();
/// assert!(e.to_string().starts_with("unknown map `atlantis`: not a file, and no shipped map of that name (known: "));
/// # Ok::<(), ftrnav_map::MapError>(())
/// ```
pub fn load_named(arg: &str, scale: Option<f32>) -> Result<Map, MapError> {
    let path = Path::new(arg);
    if path.extension().is_some() || arg.contains('/') {
        return load(path, scale);
    }
    let local = Path::new("maps").join(format!("{arg}.toml"));
    if local.is_file() {
        return load(&local, scale);
    }
    match shipped::text(arg) {
        Some(text) => Map::from_toml_str(text, local),
        None => Err(MapError::UnknownName { name: arg.to_string(), not_a_file: true }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn load_named_takes_paths_and_shipped_names() {
        // Unit tests run in the crate's folder, which has no maps/: the
        // embedded copy answers.
        let home = load_named("home", None).unwrap();
        assert_eq!(home.source, Path::new("maps/home.toml"));
        // A path is a path, even when a shipped map has its stem.
        let e = load_named("maps/home.toml", None).unwrap_err();
        assert!(matches!(e, MapError::Io { .. }), "{e}");
        let e = load_named("home.toml", None).unwrap_err();
        assert!(matches!(e, MapError::Io { .. }), "{e}");
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../maps/empty.toml");
        assert_eq!(load_named(file.to_str().unwrap(), None).unwrap().source, file);
        let e = load_named("atlantis", None).unwrap_err().to_string();
        assert!(e.starts_with("unknown map `atlantis`: not a file, and no shipped map of that name (known: "), "{e}");
        assert!(e.contains("fig19a-near-target") && e.ends_with("home)"), "{e}");
    }

    #[test]
    fn a_given_task_is_parsed_or_refused_by_name() {
        let c = TaskChoice::parse(" 1, 2 ,90", "3,4").unwrap();
        let TaskChoice::Given { start, heading, goal } = c else { panic!("{c:?}") };
        assert_eq!((start, goal), ([1.0, 2.0], [3.0, 4.0]));
        assert!((heading.unwrap() - std::f32::consts::FRAC_PI_2).abs() < 1e-6, "degrees become radians");
        assert_eq!(
            TaskChoice::given(&[1.0, 2.0], &[3.0, 4.0]).unwrap(),
            TaskChoice::Given { start, heading: None, goal }
        );
        let refused = |start: &str, goal: &str| TaskChoice::parse(start, goal).unwrap_err().to_string();
        assert_eq!(refused("1,a", "3,4"), "start: `a` is not a number (in `1,a`)");
        assert_eq!(refused("1,2", ""), "goal: `` is not a number (in ``)");
        assert_eq!(refused("1", "3,4"), "start: expected 2 or 3 numbers (x, y[, heading]), got 1");
        assert_eq!(refused("1,2", "3,4,5"), "goal: expected 2 numbers (x, y), got 3");
        assert_eq!(refused("1,2,inf", "3,4"), "start: inf is not a finite number");
        assert_eq!(refused("1,2", "NaN,4"), "goal: NaN is not a finite number");
        // A finite heading in degrees can overflow nothing: 3.4e38° is finite in radians too.
        assert!(TaskChoice::parse("1,2,3e38", "3,4").is_ok());
    }
}
