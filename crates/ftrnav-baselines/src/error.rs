//! The error of this crate.

use ftrnav_map::MapError;

/// What can go wrong in this crate.
#[derive(Debug, thiserror::Error)]
pub enum BaselineError {
    /// The map could not be turned into shapes.
    #[error(transparent)]
    Map(#[from] MapError),
    /// A grid resolution that is not a finite number > 0.
    #[error("grid resolution must be a finite number > 0 (m), got {0}")]
    BadResolution(f32),
    /// The map at this resolution would need more cells than allowed.
    #[error("a {width} × {height} grid is larger than the {max} cells allowed; use a coarser resolution")]
    GridTooLarge {
        /// Columns needed.
        width: usize,
        /// Rows needed.
        height: usize,
        /// The limit ([`MAX_GRID_CELLS`](crate::metrics::MAX_GRID_CELLS)).
        max: usize,
    },
    /// A robot radius that is not a finite number ≥ 0.
    #[error("robot radius must be a finite number >= 0 (m), got {0}")]
    BadRadius(f32),
    /// A start or goal point that is not finite.
    #[error("{which} point {at:?} is not finite")]
    NonFinitePoint {
        /// `start` or `goal`.
        which: &'static str,
        /// The point.
        at: [f32; 2],
    },
    /// A map with no cell where the robot's centre may stand.
    #[error("the map has no room for the robot (radius {radius} m): every cell is within it of an obstacle")]
    NoRoom {
        /// The robot radius (m).
        radius: f32,
    },
    /// A goal no path reaches from the start on the known map.
    #[error(
        "the goal ({}, {}) cannot be reached from the start ({}, {}) on the known map",
        goal[0],
        goal[1],
        start[0],
        start[1]
    )]
    Unreachable {
        /// The start (m).
        start: [f32; 2],
        /// The goal (m).
        goal: [f32; 2],
    },
    /// A controller input (pose, goal or a range) that is NaN or infinite.
    #[error("{controller}: input {name} is not finite ({value})")]
    NonFiniteInput {
        /// The controller's name.
        controller: &'static str,
        /// Which input.
        name: &'static str,
        /// Its value.
        value: f32,
    },
}
