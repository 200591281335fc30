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
