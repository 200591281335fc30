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
mod map;
mod mover;
mod profile;
mod sampler;

pub mod import;

pub use atomic::write_atomic;
pub use error::MapError;
pub use ftrnav_geom::Shape;
pub use map::{Bounds, FORMAT_VERSION, Map, Pair, StartGoal};
pub use mover::{MoveMode, Mover};
pub use profile::RobotProfile;
pub use sampler::{HeadingRule, Sampler};

use std::path::Path;

/// Reads a map of any supported format (see the table above). `scale`
/// sets metres per cell for grid formats and is ignored otherwise
/// (`None` uses each importer's documented default).
pub fn load(path: &Path, scale: Option<f32>) -> Result<Map, MapError> {
    import::load_any(path, scale)
}
