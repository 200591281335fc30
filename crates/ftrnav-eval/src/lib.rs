//! Evaluation of ftrnav's planners: the benchmark suites, the metrics and
//! the reports behind `ftrnav evaluate` (paper §6, Tables 9–10, Fig. 22,
//! plus what users of local planners expect: SPL, BARN, public maps).
//!
//! - **Suites** ([`Suite`], [`SuiteKind`]): `paper-static` (the six
//!   Fig. 19 maps, one episode each → Table 9), `home` (the home floor
//!   plan's 100 seeded pairs → Table 10), `dynamic` (Fig. 22's movers at
//!   0.5×, 1× and 1.5× the robot's mean speed, [`ROBOT_MEAN_SPEED`]),
//!   `barn` (BARN grids at a stated scale with the BARN score), `movingai`
//!   and `rosmap` (a scenario's pairs or seeded samples on any imported
//!   map). Each task carries its episode seed and the length of the A*
//!   shortest path on the known map inflated by the robot radius, computed
//!   once and shared by every controller.
//! - **Running** ([`evaluate`]): every controller on every task, episodes
//!   in parallel through [`ftrnav_world::run_kinds`] (LSTM episodes in lockstep groups); the results do not
//!   depend on the thread count. Progress (and every full episode record,
//!   for logging or plotting) is handed to a callback; the library never
//!   prints.
//! - **Metrics** ([`ControllerMetrics`], one per suite and controller):
//!   success, collision and timeout rates; mean path length of the
//!   successes; SPL (Anderson et al. 2018); mean steps; decision time mean,
//!   p50 and p99 over every step (µs, nearest rank, [`percentile`]); the
//!   decision time saved against FL; the largest and mean |ω| per step
//!   over every step of every episode; the BARN score ([`barn_score`]);
//!   and every episode's own row ([`EpisodeRow`]).
//! - **Reports** ([`Report`]): JSON with stable field names
//!   ([`Report::to_json`], format [`REPORT_FORMAT`] version
//!   [`REPORT_VERSION`]) and markdown tables laid out like the paper's
//!   ([`Report::markdown`]).
//! - **By name** ([`suites`]): suites as the command line and the Python
//!   module name them (controllers by name: `ftrnav_controllers`).
//!
//! ```
//! use ftrnav_eval::{ControllerSpec, Suite, evaluate};
//! use ftrnav_map::{Map, Sampler};
//! use ftrnav_world::Seek;
//!
//! // An empty 20 m room with 4 seeded start–goal pairs.
//! let mut map = Map::new("room", [0.0, 0.0], [20.0, 20.0]);
//! map.sampler = Some(Sampler::new(4, 7));
//! let suite = Suite::home(map, None, 0)?;
//! let controllers = [ControllerSpec::new("seek")];
//! let mut seen = 0;
//! let report = evaluate(&[suite], &controllers, |_| Box::new(Seek::default()), &mut |_| seen += 1)?;
//! assert_eq!(seen, 4);
//! let seek = &report.results[0];
//! assert_eq!((seek.episodes, seek.success_rate), (4, 1.0));
//! assert!(seek.spl.unwrap() > 0.95); // straight lines in an empty room
//! assert!(report.markdown().contains("| Success rate [95 % CI] |"));
//! # Ok::<(), ftrnav_eval::EvalError>(())
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used))]

mod error;
pub mod failure;
mod metrics;
mod report;
mod run;
mod suite;

mod named;
pub mod stats;
pub mod suites;

pub use error::EvalError;
pub use ftrnav_controllers::{ControllerSpec, Missing};
pub use metrics::{Aggregator, ControllerMetrics, EpisodeRow, FactorRates, Rates, barn_score, percentile};
pub use named::{NamedEvaluation, Prepared};
pub use report::{REPORT_FORMAT, REPORT_VERSION, Report, SeedGroup, SuiteInfo, display_name, seed_group};
pub use run::{EpisodeDone, evaluate};
pub use suite::{
    BUDGET_FACTOR, BUILDING_PAIRS, BUILDING_WORLDS, BarnSettings, DEFAULT_BARN_SCALE, DEFAULT_SAMPLED_PAIRS,
    DYNAMIC_FACTORS, DYNAMIC_MOVERS, DYNAMIC_TEST_WORLDS, DYNAMIC_VAL_WORLDS, DYNAMIC_VAL2_WORLDS, ROBOT_MEAN_SPEED,
    Suite, SuiteKind, SuiteMap, SuiteTask, barn_files, episode_seed, task_budget,
};
