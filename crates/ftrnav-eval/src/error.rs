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
    /// A setting is out of range.
    #[error("{name}: {reason}")]
    BadSetting {
        /// The setting (as the user knows it, e.g. `--barn-k`).
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The report could not be serialised.
    #[error("report serialisation: {0}")]
    Json(#[from] serde_json::Error),
}
