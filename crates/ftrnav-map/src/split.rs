//! The evaluation protocol's data splits: every map is *train*,
//! *validation* or *test*, and tools that learn refuse test maps.
//!
//! | split | maps | used for |
//! |---|---|---|
//! | train | the collection maps, `fig15a`/`fig15b`, user and generated worlds, BARN worlds with index ≡ 1, 2, 3 (mod 6) | data collection, pretraining, refinement rollouts |
//! | validation | `fig10-success-test`, BARN ≡ 4 (mod 6) | model selection, every hyper-parameter and design choice |
//! | test | `home`, the six Fig. 19 maps, `fig22-dynamic`, BARN ≡ 5 and ≡ 0 (mod 6), every ROS and MovingAI map | reported results only |
//!
//! A native map states its split in its `split` field; a map without one
//! is *train* (a user's own world). Importers set it: BARN by the world's
//! index, ROS `map_server` and MovingAI maps always *test* (they stand for
//! worlds the project has never seen). BARN ≡ 0 (mod 6) — the worlds the
//! shared copy leaves out, BARN Challenge's local test set — count as test.
//!
//! ```
//! use ftrnav_map::{Split, split_of_name};
//!
//! assert_eq!(split_of_name("home"), Some(Split::Test));
//! assert_eq!(split_of_name("fig10-success-test"), Some(Split::Validation));
//! assert_eq!(split_of_name("grid_7"), Some(Split::Train)); // 7 ≡ 1 (mod 6)
//! assert_eq!(split_of_name("grid_10"), Some(Split::Validation)); // 10 ≡ 4
//! assert_eq!(split_of_name("grid_11"), Some(Split::Test)); // 11 ≡ 5
//! assert_eq!(split_of_name("my-own-world"), None);
//! let home = ftrnav_map::shipped::load("home")?;
//! assert_eq!(home.split(), Split::Test);
//! assert!(ftrnav_map::check_learning_use(&[home], "collect", false).is_err());
//! # Ok::<(), ftrnav_map::MapError>(())
//! ```

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::{Map, MapError};

/// Which part of the protocol a map belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    /// Data for learning: collection, pretraining, refinement rollouts.
    Train,
    /// Model selection and every design choice.
    Validation,
    /// Reported only: never trained on, never used to choose anything.
    Test,
}

impl Split {
    /// `train`, `validation` or `test`.
    pub fn as_str(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Validation => "validation",
            Split::Test => "test",
        }
    }

    /// The split of BARN world `index` (`grid_N.txt`): ≡ 1, 2, 3 (mod 6)
    /// train, ≡ 4 validation, ≡ 5 and ≡ 0 test.
    pub fn of_barn_index(index: u64) -> Split {
        match index % 6 {
            1..=3 => Split::Train,
            4 => Split::Validation,
            _ => Split::Test,
        }
    }
}

impl fmt::Display for Split {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The BARN world index of a map name `grid_N` (as the BARN importer
/// names its maps), if it is one.
pub fn barn_index(name: &str) -> Option<u64> {
    name.strip_prefix("grid_").and_then(|n| n.parse().ok())
}

/// The split of a map known by name alone (a dataset's sequences record
/// only their map's name): a shipped map's declared split, or a BARN
/// world's by its index. `None` for any other name.
pub fn split_of_name(name: &str) -> Option<Split> {
    if crate::shipped::text(name).is_some() {
        return crate::shipped::load(name).ok().map(|m| m.split());
    }
    barn_index(name).map(Split::of_barn_index)
}

impl Map {
    /// The map's split: its `split` field, else *train* (see the module
    /// docs of [`crate::split`]).
    pub fn split(&self) -> Split {
        self.split.unwrap_or(Split::Train)
    }
}

/// Checks that `maps` may be learned from by `command` (`collect`,
/// `pretrain`, `refine`): a test map is refused with
/// [`MapError::TestMap`] unless `allow_test` is set. Returns the names of
/// the test maps that were allowed, for the caller to say so.
pub fn check_learning_use(maps: &[Map], command: &str, allow_test: bool) -> Result<Vec<String>, MapError> {
    let names: Vec<(String, Option<Split>)> = maps.iter().map(|m| (m.name.clone(), Some(m.split()))).collect();
    check_names(&names, command, allow_test)
}

/// [`check_learning_use`] for maps known by name only (a dataset's
/// sequences; see [`split_of_name`]); unknown names count as train.
pub fn check_learning_use_by_name(names: &[String], command: &str, allow_test: bool) -> Result<Vec<String>, MapError> {
    let named: Vec<(String, Option<Split>)> = names.iter().map(|n| (n.clone(), split_of_name(n))).collect();
    check_names(&named, command, allow_test)
}

fn check_names(names: &[(String, Option<Split>)], command: &str, allow_test: bool) -> Result<Vec<String>, MapError> {
    let mut test: Vec<String> = names.iter().filter(|(_, s)| *s == Some(Split::Test)).map(|(n, _)| n.clone()).collect();
    test.dedup();
    if !test.is_empty() && !allow_test {
        return Err(MapError::TestMap { maps: test, command: command.to_string() });
    }
    Ok(test)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_map_has_the_protocols_split() {
        let want = |name: &str| match name {
            "fig10-success-test" => Split::Validation,
            "home" | "fig22-dynamic" => Split::Test,
            n if n.starts_with("fig19") => Split::Test,
            _ => Split::Train,
        };
        for name in crate::shipped::NAMES {
            let map = crate::shipped::load(name).unwrap();
            assert!(map.split.is_some(), "{name} declares no split");
            assert_eq!(map.split(), want(name), "{name}");
            assert_eq!(split_of_name(name), Some(want(name)), "{name}");
        }
    }

    #[test]
    fn barn_worlds_split_by_index_mod_6() {
        let got: Vec<Split> = (0..12).map(Split::of_barn_index).collect();
        use Split::*;
        assert_eq!(got, [Test, Train, Train, Train, Validation, Test, Test, Train, Train, Train, Validation, Test]);
        assert_eq!(barn_index("grid_299"), Some(299));
        assert_eq!(barn_index("grid_x"), None);
    }

    #[test]
    fn test_maps_are_refused_unless_allowed() {
        let home = crate::shipped::load("home").unwrap();
        let empty = crate::shipped::load("empty").unwrap();
        let e = check_learning_use(&[empty.clone(), home.clone()], "collect", false).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("home") && msg.contains("collect") && msg.contains("allow_test_maps"), "{msg}");
        assert_eq!(check_learning_use(&[empty.clone(), home], "collect", true).unwrap(), ["home"]);
        assert!(check_learning_use(&[empty], "collect", false).unwrap().is_empty());
        let e = check_learning_use_by_name(&["grid_5".into(), "mine".into()], "pretrain", false).unwrap_err();
        assert!(e.to_string().contains("grid_5"), "{e}");
        assert!(check_learning_use_by_name(&["grid_4".into(), "mine".into()], "pretrain", false).is_ok());
    }
}
