//! The controllers the command line can name (see
//! [`ftrnav_eval::registry`]).

use anyhow::Result;
use ftrnav_world::Controller;

/// `--controller` help text: every name this build knows.
pub use ftrnav_eval::registry::CONTROLLER_HELP as HELP;

/// Builds a controller by name (the LSTM planners on their shipped models).
pub fn make(name: &str) -> Result<Box<dyn Controller>> {
    Ok(ftrnav_eval::registry::controller(name, None)?.make())
}

/// Builds a controller by name, on `model` for the LSTM planners when given.
pub fn make_with(name: &str, model: Option<&std::path::Path>) -> Result<Box<dyn Controller>> {
    Ok(ftrnav_eval::registry::controller(name, model)?.make())
}
