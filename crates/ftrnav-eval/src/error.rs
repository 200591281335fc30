use std::path::PathBuf;

use ftrnav_baselines::BaselineError;
use ftrnav_lstm::LstmError;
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
    /// A controller name that no controller has; the message lists the
    /// known ones ([`crate::registry::controller_names`]).
    #[error("unknown controller `{name}` (known: {})", crate::registry::controller_names().join(", "))]
    UnknownController {
        /// The name as given.
        name: String,
    },
    /// A controller that runs a model given by its folder (`lstm`) was
    /// named without one.
    #[error("controller `{name}` needs a model folder")]
    NeedsModel {
        /// The controller's name.
        name: String,
    },
    /// A controller that has no model was given a model folder.
    #[error("controller `{name}` takes no model folder (only lstm, lstm-ft and lstm-ftr do)")]
    TakesNoModel {
        /// The controller's name.
        name: String,
    },
    /// An LSTM controller's model folder could not be loaded.
    #[error("controller `{name}`: cannot load the model at {}: {error}", dir.display())]
    Model {
        /// The controller's name.
        name: String,
        /// The model folder.
        dir: PathBuf,
        /// What went wrong; part of the message (naming the file), so it
        /// is not repeated as the error's source.
        error: Box<LstmError>,
    },
    /// A list of controllers names one twice.
    #[error("controller `{name}` is listed twice")]
    DuplicateController {
        /// The name listed twice.
        name: String,
    },
    /// A list of controllers is empty.
    #[error("no controller given")]
    NoController,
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
