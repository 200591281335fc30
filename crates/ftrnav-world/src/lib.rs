//! The simulated world of ftrnav and the episode runner.
//!
//! - [`World`]: a [`Map`] brought to life. Static
//!   obstacles and moving obstacles live in a `rapier2d` collision world
//!   (movers are kinematic bodies moved along their paths every step); the
//!   lidar casts against a `parry2d` BVH of the static obstacles plus the
//!   movers' current placements.
//! - The robot: kinematics eq. (1) with T = 1, a disc body swept over each
//!   whole step against static and moving obstacles, so a thin wall can
//!   never be tunnelled through; the speed law eq. (9) as [`speed_law`].
//! - [`Controller`]: one observation in, `(v, ω)` out, reset at each
//!   episode start. [`Seek`] is the trivial one (turn toward the goal, no
//!   avoidance).
//! - [`Episode`] is one episode driven a step at a time by the caller;
//!   [`run_episode`] drives it with a controller and records every step (pose, scan, the seven features of
//!   §3.2, action, decision time) and returns an [`EpisodeRecord`] with its
//!   [`Outcome`] and [`Summary`]; [`run_batch`] runs many in parallel with
//!   results that do not depend on the thread count.
//!
//! ```
//! use ftrnav_map::{Map, StartGoal};
//! use ftrnav_world::{run_episode, Outcome, Seek, World};
//!
//! let map = Map::new("open", [0.0, 0.0], [20.0, 20.0]);
//! let mut world = World::new(&map).unwrap();
//! let task = StartGoal::facing_goal([2.0, 2.0], [15.0, 15.0]);
//! let rec = run_episode(&mut world, &task, &mut Seek::default(), 0).unwrap();
//! assert_eq!(rec.outcome, Outcome::Reached);
//! ```

mod batch;
mod controller;
mod costfield;
mod episode;
mod error;
mod features;
mod kinematics;
mod shield;
pub mod vector;
mod world;

pub use batch::{Job, LANES, SuccessStats, lockstep_lanes, run_alike, run_batch, run_groups, run_kinds, success_rate};
pub use controller::{Action, Controller, ControllerError, EpisodeSetup, Lockstep, MakeController, Observation, Seek};
pub use costfield::{CostField, FieldConfig, PathMemo, SeenMap};
pub use episode::{Episode, EpisodeRecord, Outcome, StepRecord, Summary, run_episode};
pub use error::EngineError;
pub use features::{FEATURE_NAMES, Features, GOAL_DISTANCE_CLIP, InputKind};
pub use kinematics::{
    CLEARANCE_FLANK_MARGIN, CLEARANCE_MARGIN, SpeedLaw, clearance_speed, free_travel, integrate, speed_law,
};
pub use shield::{ORACLE_SHIELD_SUFFIX, OracleView, SHIELD_SUFFIX, Shield, TrackerAssist};
pub use world::{StepResult, World};

pub use ftrnav_geom::{Lidar, LidarConfig, Pose};
pub use ftrnav_map::{Map, RobotProfile, StartGoal};
