//! The error of writing a figure; every variant names the output file.

use std::path::PathBuf;

/// Why a figure could not be written. Every variant names the output file.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The file name does not end in `.svg` or `.png`.
    #[error("{}: unsupported figure format (the file name must end in .svg or .png)", path.display())]
    UnsupportedFormat {
        /// The requested output file.
        path: PathBuf,
    },
    /// The output folder is missing or unwritable, or the final rename failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The requested output file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The figure's data cannot be drawn (non-finite coordinates, empty
    /// bounds, …).
    #[error("{}: {message}", path.display())]
    InvalidData {
        /// The requested output file.
        path: PathBuf,
        /// What is wrong with the data.
        message: String,
    },
    /// The drawing backend failed (e.g. the PNG encoder).
    #[error("{}: drawing failed: {message}", path.display())]
    Draw {
        /// The requested output file.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
}

impl PlotError {
    pub(crate) fn invalid(path: &std::path::Path, message: impl Into<String>) -> Self {
        PlotError::InvalidData { path: path.to_path_buf(), message: message.into() }
    }
}
