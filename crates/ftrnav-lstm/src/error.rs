//! The error of this crate.

use std::path::PathBuf;

/// Everything that can go wrong in this crate.
#[derive(Debug, thiserror::Error)]
pub enum LstmError {
    /// A hidden-layer string such as `L128F64` could not be used.
    #[error("bad hidden-layer string '{spec}': {reason}")]
    BadArch {
        /// The string as given.
        spec: String,
        /// Why it was rejected.
        reason: String,
    },
    /// A training or fine-tuning setting is out of range.
    #[error("invalid training setting: {0}")]
    BadConfig(String),
    /// The sequences given for training or evaluation are unusable.
    #[error("invalid training data: {0}")]
    BadData(String),
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A model file exists but is not what it should be (wrong kind,
    /// wrong version, truncated, missing tensor, shape mismatch…).
    #[error("{}: {reason}", path.display())]
    BadModelFile {
        /// The offending file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// The loss or the weights became NaN or infinite.
    #[error(
        "training diverged at epoch {epoch} (mini-batch {iteration}): the loss is not finite; try a lower learning rate or a gradient clip"
    )]
    Diverged {
        /// Epoch, from 1.
        epoch: usize,
        /// Mini-batch, from 1.
        iteration: usize,
    },
    /// The success test after a pretraining could not be run (too few
    /// pairs on its map, a start inside an obstacle…).
    #[error("success test on {map}: {reason}")]
    SuccessTest {
        /// The test map's file.
        map: PathBuf,
        /// Why.
        reason: String,
    },
    /// A tensor computation failed (candle).
    #[error("tensor computation failed: {0}")]
    Candle(#[from] candle_core::Error),
}
