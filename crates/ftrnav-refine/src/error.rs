//! The error of a refinement.

use std::path::PathBuf;

use thiserror::Error;

/// Everything that can go wrong in a refinement.
#[derive(Debug, Error)]
pub enum RefineError {
    /// A setting is out of range.
    #[error("invalid refinement setting: {0}")]
    Config(String),
    /// A map could not give its pairs.
    #[error(transparent)]
    Map(#[from] ftrnav_map::MapError),
    /// An episode could not run.
    #[error(transparent)]
    Engine(#[from] ftrnav_world::EngineError),
    /// The FL sequences could not be collected.
    #[error("collecting the FL sequences: {0}")]
    Collect(#[from] ftrnav_data::CollectError),
    /// Fine-tuning, or reading or writing a model, failed.
    #[error(transparent)]
    Lstm(#[from] ftrnav_lstm::LstmError),
    /// A checkpoint file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A checkpoint exists but cannot be used (corrupt, another format, or
    /// written by a run with other settings).
    #[error("{}: {reason}", path.display())]
    Checkpoint {
        /// The offending file or folder.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

impl RefineError {
    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> RefineError {
        let path = path.into();
        move |source| RefineError::Io { path, source }
    }

    pub(crate) fn checkpoint(path: impl Into<PathBuf>, reason: impl Into<String>) -> RefineError {
        RefineError::Checkpoint { path: path.into(), reason: reason.into() }
    }
}
