//! ftrnav's data files, all in MCAP.
//!
//! - [`Dataset`]: the fuzzy controller's demonstrations (paper §4.3,
//!   Table 3): one [`Sequence`] per episode, each step the seven inputs
//!   `d_L, d_LM, d_M, d_RM, d_R, Angle_θ, r_GR` and the target ω, with the
//!   episode's map, seed, start, goal, split and whether it is a mirror
//!   image in its [`SequenceMeta`]. `ftrnav collect` writes it
//!   ([`collect()`]), `ftrnav pretrain` reads exactly it. The file layout is
//!   documented in [`dataset_file`].
//! - [`LogWriter`] / [`read_log`]: episode logs (`--record`), written
//!   through the Foxglove SDK with its typed messages (`/scan` LaserScan,
//!   `/tf`, `/path`, `/scene`, `/goal`) and our own `/features`; see
//!   [`log`] and [`topics`].
//! - [`live`]: the same topics streamed to the Foxglove app while
//!   episodes run (`--live`), through the SDK's WebSocket server.
//! - [`mcap_io`]: the dataset writer and the MCAP reader of every ftrnav
//!   file.
//!
//! ```
//! use ftrnav_data::{Sequence, SequenceMeta, Split};
//!
//! let meta = SequenceMeta::example();
//! let seq = Sequence { meta, inputs: vec![[5.0, 4.0, 3.0, 2.0, 1.0, 0.5, 0.0]], omega: vec![0.2] };
//! let m = seq.mirrored();
//! assert_eq!(m.inputs[0], [1.0, 2.0, 3.0, 4.0, 5.0, -0.5, 0.0]);
//! assert_eq!(m.omega[0], -0.2);
//! assert_eq!(m.mirrored(), seq);
//! assert_eq!(seq.meta.split, Split::Train);
//! ```

pub mod collect;
mod dataset;
pub mod dataset_file;
mod error;
pub mod live;
pub mod log;
pub mod mcap_io;
pub mod topics;

pub use collect::{CollectConfig, CollectError, CollectProgress, DEFAULT_COLLECT_MAPS, collect};
pub use dataset::{Dataset, DatasetInfo, FEATURES, Sequence, SequenceMeta, Split, SplitStats};
pub use dataset_file::DATASET_FORMAT_VERSION;
pub use error::DataError;
pub use live::{LiveError, LivePlayer, LiveView, RefineCurve, RefineProgress};
pub use log::{
    ChannelSummary, EpisodeSummary, LOG_FORMAT_VERSION, Log, LogSummary, LogWriter, LoggedEpisode, LoggedStep,
    log_summary, read_log,
};
