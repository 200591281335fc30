//! The reinforcement refinement of ftrnav (paper §5, Table 8): the
//! pretrained LSTM planner (LSTM_FT) explores the learning maps, the best
//! of its reachable paths become new training data, and the network is
//! fine-tuned on them round after round → LSTM_FTR.
//!
//! - **Actions** (§5.2, eq. 14): the network's ω and `ω ± ε`, chosen by
//!   roulette with probabilities `[e/2, 1 − e, e/2]` ([`roulette`],
//!   [`ExploringPlanner`]; the rollouts run its lockstep form,
//!   [`LockstepExplorer`], with the same bits); ε = 0.05 rad by default
//!   ([`RefineConfig::epsilon`] says why). The executed command (clamped ±π/2, speed
//!   from eq. (9) for the chosen ω) is what is recorded and trained on.
//! - **Reward** (§5.3, eq. 15): for each start–goal pair, rollouts until 20
//!   reachable paths (≤ 150 steps) or an attempt cap; `r = 0.5·r_path +
//!   0.5·r_step` with both terms min-max normalised over the pair's paths;
//!   the minimum-r path is kept ([`rewards`], [`best_path`]).
//! - **Iteration** (§5.4): 20 pairs on the discrete, dense map + 15 on the
//!   mixed map + 15 FL sequences from the obstacle-free and multi-U maps =
//!   50 sequences, mirrored → 100; fine-tuned at LR 0.005 for 20 epochs
//!   (Table 8) ([`Refiner::iteration`]).
//! - **Schedule**: e = 0.5, 0.4, …, 0.1 (one round = 5 iterations), 9
//!   rounds by default; after every iteration the success test on the test
//!   scenario (100 pairs), and the best model is kept (success first, then
//!   mean path length) ([`Refiner::run`]).
//! - **Reproducible and resumable**: every random choice flows from one
//!   seed (the pairs of iteration i from (seed, i); the roulette of attempt
//!   a on pair p from `mix_seed(&[seed, i, p, a])`); rollouts run in
//!   parallel with [`run_batch`](ftrnav_world::run_batch) and do not depend
//!   on the thread count; each iteration is checkpointed so a killed run
//!   resumes to the same result (see [`checkpoint`]).
//!
//! The library never prints: progress goes to an [`Observer`].
//!
//! ```
//! use ftrnav_refine::{best_path, roulette, Choice, RefineConfig};
//!
//! // eq. (14): with e = 0.4, rand_p ≤ 0.2 → ω − ε, ≤ 0.8 → ω, else ω + ε.
//! assert_eq!(roulette(0.4, 0.1), Choice::Minus);
//! assert_eq!(roulette(0.4, 0.5), Choice::Keep);
//! assert_eq!(roulette(0.4, 0.9), Choice::Plus);
//!
//! // eq. (15) over (length m, steps): the balanced path wins.
//! assert_eq!(best_path(&[(40.0, 50), (30.0, 70), (32.0, 56)]), Some(2));
//!
//! // Table 8's schedule: 5 iterations per round, e from 0.5 to 0.1.
//! let c = RefineConfig::default();
//! assert_eq!((c.iterations_per_round(), c.iterations()), (5, 45));
//! assert_eq!(c.schedule(7), (2, 0.4));
//! ```

pub mod checkpoint;
mod config;
mod curve;
mod error;
mod explore;
mod observer;
mod refiner;
mod score;

pub use checkpoint::{RefineState, RefineSummary, RunOptions, iteration_dir};
pub use config::{MapNames, RefineConfig, RefineMaps};
pub use curve::{CSV_HEADER, CurvePoint, to_csv, to_markdown};
pub use error::RefineError;
pub use explore::{Choice, EXPLORER_NAME, ExploringPlanner, LockstepExplorer, perturbed, roulette};
pub use observer::{IterationReport, Observer};
pub use refiner::{
    ChosenPath, IterationOutput, LearningMap, PairSummary, PairTask, Refiner, RolloutProgress, Rollouts, success_rate,
    success_rate_on,
};
pub use score::{best_path, min_max, rewards};
