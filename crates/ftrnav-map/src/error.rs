//! The error of reading or using a map; every variant names the file.

use std::path::PathBuf;

use thiserror::Error;

/// Why a map could not be read or used. Every variant names the file.
#[derive(Debug, Error)]
pub enum MapError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file is not valid syntax for its format; `message` carries the
    /// line and column where the parser has them.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// What is wrong, and where.
        message: String,
    },
    /// The file parses, but a field has an unusable value.
    #[error("{path}: {field}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The field, e.g. `obstacle[3].radius` or `pair[0].start`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A native map written for another format version.
    #[error("{path}: map format version {found} is not supported (this build reads version {supported})")]
    Version {
        /// The file.
        path: PathBuf,
        /// The version in the file.
        found: u32,
        /// The version this build reads.
        supported: u32,
    },
    /// A map asked for by name that is no shipped map ([`crate::shipped`])
    /// and, through [`crate::load_named`], no file either. The message
    /// lists the shipped maps' names.
    #[error(
        "unknown map `{name}`: {}no shipped map of that name (known: {})",
        if *.not_a_file { "not a file, and " } else { "" },
        crate::shipped::NAMES.join(", ")
    )]
    UnknownName {
        /// The name as given.
        name: String,
        /// Whether a file of that name was looked for, too (and not found).
        not_a_file: bool,
    },
    /// A test map given to a command that learns from its maps (see
    /// [`crate::split`]).
    #[error(
        "{} {} the test split: `{command}` does not learn from test maps (they are for reported results only); \
         allow test maps (`allow_test_maps`) to use them anyway",
        .maps.join(", "),
        if .maps.len() == 1 { "is in" } else { "are in" }
    )]
    TestMap {
        /// The test maps' names.
        maps: Vec<String>,
        /// The command that refused them.
        command: String,
    },
    /// Numbers given for a start or a goal that cannot be one
    /// ([`crate::TaskChoice::given`]).
    #[error("{what}: {message}")]
    Value {
        /// What the numbers were for: `start` or `goal`.
        what: String,
        /// What is wrong.
        message: String,
    },
    /// The file name does not say which format it is.
    #[error("{path}: unknown map format (expected .toml, .yaml/.yml, BARN grid_N.txt, MovingAI .map or .scen)")]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
}

impl MapError {
    pub(crate) fn invalid(path: impl Into<PathBuf>, field: impl Into<String>, message: impl Into<String>) -> Self {
        MapError::Invalid { path: path.into(), field: field.into(), message: message.into() }
    }
}
