//! The error of running an episode.

use thiserror::Error;

use crate::ControllerError;

/// Why an episode could not be run.
#[derive(Debug, Error)]
pub enum EngineError {
    /// The map or its robot profile is unusable.
    #[error(transparent)]
    Map(#[from] ftrnav_map::MapError),
    /// The start or goal of a task is not a free place for the robot.
    #[error("{which} {at:?}: {reason}")]
    BadTask {
        /// "start" or "goal".
        which: &'static str,
        /// The point.
        at: [f32; 2],
        /// Why it is unusable.
        reason: String,
    },
    /// The controller failed (for example a Python callback raised).
    #[error("controller `{name}` failed at step {step}: {source}")]
    Controller {
        /// The controller's name.
        name: String,
        /// The step at which it failed.
        step: usize,
        /// Its error.
        source: ControllerError,
    },
    /// The controller returned a NaN or infinite command.
    #[error("controller `{name}` returned a non-finite action (v = {v}, ω = {omega}) at step {step}")]
    NonFiniteAction {
        /// The controller's name.
        name: String,
        /// The step.
        step: usize,
        /// Linear speed returned.
        v: f32,
        /// Angular speed returned.
        omega: f32,
    },
    /// The vector environment was set up or driven wrongly (no maps, maps
    /// of different lidars, a step before the first reset …).
    #[error("vector env: {0}")]
    Vector(String),
    /// A command was given after the episode had ended.
    #[error("episode of `{name}` is over ({outcome}); start a new one")]
    Finished {
        /// Who drives the episode.
        name: String,
        /// How it ended.
        outcome: &'static str,
    },
}
