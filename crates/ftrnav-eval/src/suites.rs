//! Benchmark suites by name, as `ftrnav evaluate` and the Python module
//! take them: [`build_suites`] loads the maps and draws the tasks of the
//! named suites ([`SuiteKind`]) from [`SuiteOptions`].

use std::path::{Path, PathBuf};

use ftrnav_map::Map;

use crate::{BarnSettings, DEFAULT_BARN_SCALE, EvalError, Suite, SuiteKind};

/// The Fig. 19 maps of `paper-static`, in the figure's order (a–f).
const PAPER_STATIC_MAPS: [&str; 6] =
    ["fig19a-near-target", "fig19b-discrete", "fig19c-l-shape", "fig19d-u-shape", "fig19e-multi-u", "fig19f-complex"];

/// What [`build_suites`] builds the suites from; the defaults are those of
/// `ftrnav evaluate`.
#[derive(Clone, Debug)]
pub struct SuiteOptions {
    /// At most this many tasks per map (home, dynamic, movingai, rosmap)
    /// and at most this many BARN worlds; `None`: all of them.
    pub pairs: Option<usize>,
    /// The evaluation seed (see [`crate::episode_seed`]).
    pub seed: u64,
    /// Map files for the movingai (`.map`, `.scen`) and rosmap (`.yaml`,
    /// `.yml`) suites. Empty: the files shipped in `data/`.
    pub maps: Vec<PathBuf>,
    /// Metres per cell for the grid files of `maps` (`None`: each
    /// importer's default).
    pub scale: Option<f32>,
    /// The folder of BARN grids; `None`: the shipped `data/barn/grid`.
    pub barn_dir: Option<PathBuf>,
    /// Metres per BARN cell.
    pub barn_scale: f32,
    /// The `k` of the BARN score.
    pub barn_k: f32,
    /// Unmapped obstacles per 100 m² added to every map of every suite
    /// ([`Suite::add_unmapped`]); `None`: none.
    pub unmapped: Option<f32>,
}

impl Default for SuiteOptions {
    fn default() -> Self {
        SuiteOptions {
            pairs: None,
            seed: 0,
            maps: Vec::new(),
            scale: None,
            barn_dir: None,
            barn_scale: DEFAULT_BARN_SCALE,
            barn_k: BarnSettings::new().k,
            unmapped: None,
        }
    }
}

/// `relative` from the current folder, else from the repository this crate
/// was built from, whichever is a folder (as [`shipped_model_dir`] does): the
/// benchmark data shipped in `data/` (origins in `data/SOURCES.md`).
fn data_dir(relative: &str) -> Option<PathBuf> {
    let local = PathBuf::from(relative);
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(relative);
    [local, repo].into_iter().find(|p| p.is_dir())
}

/// Files in `dir` whose extension is one of `exts`, sorted.
fn files_with(dir: &Path, exts: &[&str]) -> Result<Vec<PathBuf>, EvalError> {
    let entries = std::fs::read_dir(dir).map_err(|source| EvalError::Io { path: dir.to_path_buf(), source })?;
    let mut out: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().and_then(|e| e.to_str()).is_some_and(|e| exts.contains(&e)))
        .collect();
    out.sort();
    Ok(out)
}

/// The suite a map file belongs to, by its extension.
fn kind_of_file(path: &Path) -> Option<SuiteKind> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("map" | "scen") => Some(SuiteKind::Movingai),
        Some("yaml" | "yml") => Some(SuiteKind::Rosmap),
        _ => None,
    }
}

/// The maps of validation suites (`barn-val`, `gen-val`, `grid-val`…),
/// whose tasks join a refinement's success test. A suite of another split
/// is refused: choosing a model on it would leak test data.
pub fn validation_maps(suites: &[String], options: &SuiteOptions) -> Result<Vec<ftrnav_map::Map>, EvalError> {
    let mut out = Vec::new();
    if suites.is_empty() {
        return Ok(out);
    }
    for s in build_suites(suites, options)? {
        if s.kind.split() != Some(ftrnav_map::Split::Validation) {
            return Err(EvalError::BadSetting {
                name: "validation_suite".into(),
                reason: format!("{} is not a validation suite (use barn-val, gen-val or grid-val)", s.name()),
            });
        }
        out.extend(s.maps.into_iter().map(|m| m.map));
    }
    Ok(out)
}

/// The suites named (see [`SuiteKind::name`]), each once, in the order
/// first named, with their maps loaded and their tasks drawn.
///
/// With no name, the suites of `options.maps`' files (movingai, rosmap),
/// or `paper-static` and `home` when there are none either. The shipped
/// maps come through [`ftrnav_map::load_named`]. The BARN, MovingAI and ROS
/// suites read `options.barn_dir` and `options.maps`, else the data shipped
/// with the repository: `data/barn/grid`, `data/movingai/scen` (`.scen`) and
/// `data/rosmaps` (`.yaml`, `.yml`), from the current folder, else from the
/// repository this crate was built from.
///
/// Fails on an unknown suite name, a map file of neither movingai's nor
/// rosmap's kind, a missing data folder and whatever the suite
/// constructors refuse ([`Suite::paper_static`] …).
pub fn build_suites(suites: &[String], options: &SuiteOptions) -> Result<Vec<Suite>, EvalError> {
    let mut kinds: Vec<SuiteKind> = Vec::new();
    let mut add = |k: SuiteKind| {
        if !kinds.contains(&k) {
            kinds.push(k);
        }
    };
    for s in suites {
        add(SuiteKind::from_name(s).ok_or_else(|| EvalError::UnknownSuite { name: s.clone() })?);
    }
    for m in &options.maps {
        let Some(k) = kind_of_file(m) else {
            return Err(EvalError::BadSetting {
                name: format!("maps: {}", m.display()),
                reason: "the movingai suite takes .map/.scen files, rosmap .yaml files".into(),
            });
        };
        if suites.is_empty() {
            add(k);
        }
    }
    if kinds.is_empty() {
        kinds = vec![SuiteKind::PaperStatic, SuiteKind::Home];
    }
    let load = |name: &str| -> Result<Map, EvalError> { Ok(ftrnav_map::load_named(name, None)?) };
    let (pairs, seed) = (options.pairs, options.seed);
    let mut out = Vec::new();
    for kind in kinds {
        let suite = match kind {
            SuiteKind::PaperStatic => {
                let maps = PAPER_STATIC_MAPS.iter().map(|n| load(n)).collect::<Result<Vec<_>, _>>()?;
                Suite::paper_static(maps, seed)?
            }
            SuiteKind::Home => Suite::home(load("home")?, pairs, seed)?,
            SuiteKind::Dynamic => {
                Suite::dynamic(load("fig22-dynamic")?, &crate::DYNAMIC_FACTORS, crate::ROBOT_MEAN_SPEED, pairs, seed)?
            }
            SuiteKind::Fig10 => Suite::fig10(load("fig10-success-test")?, pairs, seed)?,
            SuiteKind::GenVal
            | SuiteKind::GenTest
            | SuiteKind::GridVal
            | SuiteKind::GridTest
            | SuiteKind::DynVal
            | SuiteKind::DynVal2
            | SuiteKind::DynTest
            | SuiteKind::BuildingVal
            | SuiteKind::BuildingTest => Suite::generated(kind, pairs, seed)?,
            SuiteKind::Barn | SuiteKind::BarnTrain | SuiteKind::BarnVal | SuiteKind::BarnTest => {
                let dir = match &options.barn_dir {
                    Some(d) => d.clone(),
                    None => data_dir("data/barn/grid").ok_or_else(|| EvalError::NoData {
                        suite: kind.name().into(),
                        looked_for: "data/barn/grid (grid_N.txt files)".into(),
                        setting: "barn_dir",
                    })?,
                };
                let settings = BarnSettings { scale: options.barn_scale, k: options.barn_k, ..BarnSettings::new() };
                Suite::barn(kind, &dir, settings, pairs, seed)?
            }
            SuiteKind::Movingai | SuiteKind::Rosmap => {
                let mut files: Vec<PathBuf> =
                    options.maps.iter().filter(|m| kind_of_file(m) == Some(kind)).cloned().collect();
                if files.is_empty() {
                    let (rel, exts): (&str, &[&str]) = if kind == SuiteKind::Movingai {
                        ("data/movingai/scen", &["scen"])
                    } else {
                        ("data/rosmaps", &["yaml", "yml"])
                    };
                    let dir = data_dir(rel).ok_or_else(|| EvalError::NoData {
                        suite: kind.name().into(),
                        looked_for: format!("{rel} (no map files given)"),
                        setting: "maps",
                    })?;
                    files = files_with(&dir, exts)?;
                }
                let maps = files.iter().map(|f| ftrnav_map::load(f, options.scale)).collect::<Result<Vec<Map>, _>>()?;
                Suite::sampled(kind, maps, pairs, seed)?
            }
        };
        let mut suite = suite;
        if let Some(density) = options.unmapped {
            suite.add_unmapped(density, seed)?;
        }
        out.push(suite);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use ftrnav_map::Split;

    use super::*;
    use crate::SuiteMap;

    fn strings(names: &[&str]) -> Vec<String> {
        names.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn no_suite_named_means_paper_static_and_home() {
        let options = SuiteOptions { pairs: Some(2), ..SuiteOptions::default() };
        let suites = build_suites(&[], &options).unwrap();
        assert_eq!(suites.iter().map(Suite::name).collect::<Vec<_>>(), ["paper-static", "home"]);
        let names: Vec<&str> = suites[0].maps.iter().map(|m| m.map.name.as_str()).collect();
        assert_eq!(names.len(), PAPER_STATIC_MAPS.len());
        assert_eq!(suites[1].episodes(), 2);
        // Each named once, in the order first named.
        let suites = build_suites(&strings(&["home", "home"]), &options).unwrap();
        assert_eq!(suites.iter().map(Suite::name).collect::<Vec<_>>(), ["home"]);
    }

    #[test]
    fn bad_suite_names_and_map_files_are_refused() {
        let e = build_suites(&strings(&["home", "nope"]), &SuiteOptions::default()).unwrap_err();
        assert!(matches!(&e, EvalError::UnknownSuite { name } if name == "nope"), "{e}");
        assert_eq!(
            e.to_string(),
            "unknown suite `nope` (known: paper-static, home, dynamic, barn, movingai, rosmap, barn-train, barn-val, barn-test, fig10, gen-val, gen-test, grid-val, grid-test, dyn-val, dyn-val2, dyn-test, building-val, building-test)"
        );
        let options = SuiteOptions { maps: vec![PathBuf::from("maps/home.toml")], ..SuiteOptions::default() };
        let e = build_suites(&[], &options).unwrap_err().to_string();
        assert!(e.contains("maps/home.toml") && e.contains("movingai suite takes"), "{e}");
        let options = SuiteOptions { barn_dir: Some(PathBuf::from("/no/such/dir")), ..SuiteOptions::default() };
        let e = build_suites(&strings(&["barn"]), &options).unwrap_err().to_string();
        assert!(e.contains("/no/such/dir"), "{e}");
    }

    #[test]
    fn barn_suites_take_the_worlds_of_their_split() {
        let dir = data_dir("data/barn/grid").expect("data/barn/grid ships with the repository");
        let options = SuiteOptions { barn_dir: Some(dir), ..SuiteOptions::default() };
        let names = strings(&["barn-train", "barn-val", "barn-test", "fig10"]);
        let suites = build_suites(&names, &options).unwrap();
        let index = |m: &SuiteMap| ftrnav_map::barn_index(&m.map.name).unwrap() % 6;
        assert!(suites[0].maps.iter().all(|m| (1..=3).contains(&index(m))));
        assert!(suites[1].maps.iter().all(|m| index(m) == 4) && !suites[1].maps.is_empty());
        assert!(suites[2].maps.iter().all(|m| index(m) == 5 || index(m) == 0) && !suites[2].maps.is_empty());
        for (s, split) in suites.iter().zip([Split::Train, Split::Validation, Split::Test, Split::Validation]) {
            assert_eq!(s.kind.split(), Some(split));
            assert!(s.maps.iter().all(|m| m.map.split() == split), "{}", s.name());
        }
        assert_eq!(suites[3].episodes(), 100);
    }

    #[test]
    fn the_defaults_are_the_command_lines() {
        let o = SuiteOptions::default();
        assert_eq!((o.pairs, o.seed, o.scale, o.barn_dir), (None, 0, None, None));
        assert!(o.maps.is_empty());
        assert_eq!((o.barn_scale, o.barn_k), (DEFAULT_BARN_SCALE, 4.0));
    }
}
