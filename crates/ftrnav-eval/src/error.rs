//! The error of building or running an evaluation.

use std::path::PathBuf;

use ftrnav_baselines::BaselineError;
use ftrnav_map::MapError;
use ftrnav_world::EngineError;

/// What can go wrong while building or running an evaluation.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// A map could not be read, validated or sampled.
    #[error(transparent)]
    Map(#[from] MapError),
    /// The A* reference path could not be computed.
    #[error("{map}: shortest path: {source}")]
    ShortestPath {
        /// The map's name.
        map: String,
        /// The underlying error.
        source: BaselineError,
    },
    /// A map could not be brought to life as a world.
    #[error("{map}: {source}")]
    World {
        /// The map's name.
        map: String,
        /// The engine's error.
        source: Box<EngineError>,
    },
    /// An episode could not be run (a task that is not free, a failing
    /// controller …).
    #[error("suite {suite}, map {map}, task {task}, controller {controller}: {source}")]
    Episode {
        /// The suite's name.
        suite: String,
        /// The map's name.
        map: String,
        /// Index of the task in its map.
        task: usize,
        /// The controller's name.
        controller: String,
        /// The engine's error.
        source: Box<EngineError>,
    },
    /// A folder could not be listed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The folder or file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A suite would have no episode to run.
    #[error("suite {suite}: {reason}")]
    Empty {
        /// The suite's name.
        suite: String,
        /// Why it is empty.
        reason: String,
    },
    /// Every controller asked for is missing its model.
    #[error("no controller can run: {}", missing.iter().map(|m| m.reason.as_str()).collect::<Vec<_>>().join("; "))]
    NothingToRun {
        /// Each controller and why it cannot run.
        missing: Vec<ftrnav_controllers::Missing>,
    },
    /// A suite's data folder is not there and no setting named another.
    #[error("suite {suite}: no data at {looked_for}; name it with `{setting}`")]
    NoData {
        /// The suite's name.
        suite: String,
        /// Where the default data should be.
        looked_for: String,
        /// The setting that names the data (a field of
        /// [`crate::suites::SuiteOptions`]).
        setting: &'static str,
    },
    /// A setting is out of range.
    #[error("{name}: {reason}")]
    BadSetting {
        /// The setting, by its field name in [`crate::suites::SuiteOptions`]
        /// or [`crate::BarnSettings`] (`barn_k`, `pairs` …); the command line
        /// shows it as its flag (`--barn-k`).
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A controller name or list could not be resolved.
    #[error(transparent)]
    Controllers(#[from] ftrnav_controllers::ControllersError),
    /// A suite name that no suite has; the message lists the known ones.
    #[error(
        "unknown suite `{name}` (known: {})",
        crate::SuiteKind::ALL.map(crate::SuiteKind::name).join(", ")
    )]
    UnknownSuite {
        /// The name as given.
        name: String,
    },
    /// The report could not be serialised.
    #[error("report serialisation: {0}")]
    Json(#[from] serde_json::Error),
}
