//! The error of reading or writing a data file; every variant but
//! [`DataError::Write`] (raised before there is a file) names the file.

use std::path::PathBuf;

use thiserror::Error;

/// Why a data file could not be read or written. Every variant but
/// [`DataError::Write`] names the file.
#[derive(Debug, Error)]
pub enum DataError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file is not a valid file of this kind (truncated, corrupt, or
    /// of another kind); the message says what was found.
    #[error("{path}: {message}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A file being built refused an entry before it was written
    /// anywhere: a message that could not be encoded, an episode index
    /// used twice. The caller names the file it was for.
    #[error("{0}")]
    Write(String),
    /// The file was written by an incompatible format version.
    #[error("{path}: {kind} format version {found} is not supported (this build reads {})", versions(*.oldest, *.supported))]
    Version {
        /// The file.
        path: PathBuf,
        /// "dataset" or "log".
        kind: &'static str,
        /// Version in the file.
        found: u32,
        /// Newest version this build reads.
        supported: u32,
        /// Oldest version this build reads.
        oldest: u32,
    },
}

/// "version 2", or "versions 1 to 2".
fn versions(oldest: u32, newest: u32) -> String {
    if oldest == newest { format!("version {newest}") } else { format!("versions {oldest} to {newest}") }
}
