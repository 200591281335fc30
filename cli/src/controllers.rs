//! The controllers the command line can name (see
//! [`ftrnav_eval::registry`]).

use anyhow::Result;
use ftrnav_world::Controller;

/// `--controller` help text: every name this build knows.
pub use ftrnav_controllers::CONTROLLER_HELP as HELP;

/// Builds a controller by name, on `model` for the LSTM planners when given.
pub fn make_with(name: &str, model: Option<&std::path::Path>) -> Result<Box<dyn Controller>> {
    Ok(ftrnav_controllers::controller(name, model)?.make())
}
