//! The error of this crate: a rejected shape or sensor configuration.

use thiserror::Error;

/// Why a shape or a sensor configuration was rejected.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GeomError {
    /// A coordinate, size or angle is NaN or infinite.
    #[error("{what} is not a finite number")]
    NotFinite {
        /// The offending quantity, e.g. "box size".
        what: &'static str,
    },
    /// A size that must be strictly positive is zero or negative.
    #[error("{what} must be > 0 (got {value})")]
    NotPositive {
        /// The offending quantity.
        what: &'static str,
        /// The value given.
        value: f32,
    },
    /// A polygon with fewer than three points, or whose points are not
    /// the corners of a convex polygon.
    #[error("polygon: {0}")]
    BadPolygon(String),
    /// A wall whose two end points coincide.
    #[error("wall: its two end points coincide")]
    DegenerateWall,
    /// A lidar configuration that cannot work.
    #[error("lidar: {0}")]
    BadLidar(String),
}
