//! The error of naming a controller.

use std::path::PathBuf;

use ftrnav_lstm::LstmError;

/// Why a controller name or list could not be resolved. No variant names a
/// command-line flag; the front ends add their own hints.
#[derive(Debug, thiserror::Error)]
pub enum ControllersError {
    /// A controller name that no controller has; the message lists the
    /// known ones ([`crate::controller_names`]).
    #[error("unknown controller `{name}` (known: {})", crate::controller_names().join(", "))]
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
    #[error("controller `{name}` takes no model folder (only lstm, lstm-ft, lstm-ftr and lstm-nav do)")]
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
    /// A global planner was asked for a controller that already has one.
    #[error("{name} already has a global planner ({layers})")]
    AlreadyGlobal {
        /// The controller's name.
        name: String,
        /// Its layers (`+seen`, `+global+shield` …).
        layers: String,
    },
    /// A precision (`@int8`) given to a controller without weights, or
    /// one that does not exist.
    #[error("controller `{name}`: {message}")]
    Precision {
        /// The name as given.
        name: String,
        /// What is wrong.
        message: String,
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
}
