//! Classic local planners as ftrnav controllers, and the shortest-path
//! metric they are all measured with.
//!
//! What a user of local planners would pick instead of the paper's
//! LSTM_FTR, on the same robot (eq. (1) kinematics, T = 1), the same
//! 180° lidar and the same maps:
//!
//! - [`Dwa`] (`dwa`): the Dynamic Window Approach (Fox, Burgard & Thrun
//!   1997), the planner behind ROS/Nav2's DWB: sample `(v, ω)` in a
//!   window around the last command, simulate each a few steps ahead,
//!   reject those that come too close to a lidar hit point, and take the
//!   best by heading, clearance and speed ([`DwaParams`]).
//! - [`Apf`] (`apf`): the Artificial Potential Field (Khatib 1986): a
//!   pull to the goal, pushes from the hit points within an influence
//!   distance; the robot turns toward the total force ([`ApfParams`]).
//!
//! Both see only the current scan, the pose and the goal (never the map),
//! decide in microseconds and allocate nothing per decision.
//!
//! - [`AStarTeacher`] (`astar`): a privileged oracle that does see the
//!   known static map: it follows a clearance-weighted A*/Dijkstra cost
//!   field ([`ftrnav_world::CostField`]) to the goal. It teaches `lstm-nav`
//!   and bounds what a planner could do; it is not a local planner.
//!   `astar-seen` is the same planner on only what its lidar has hit so
//!   far (unknown = free, replanned when a new cell is seen): a map-less
//!   planner with memory.
//!
//! [`by_name`] builds them all from their [`NAMES`].
//!
//! [`metrics`] holds SPL (Anderson et al. 2018) and the A* shortest path
//! on the known map it needs.
//!
//! ```
//! use ftrnav_baselines::{by_name, metrics};
//! use ftrnav_map::{Map, Shape, StartGoal};
//! use ftrnav_world::{Outcome, World, run_episode};
//!
//! // A 6 m wall across the straight line in a 30 m × 30 m room.
//! let mut map = Map::new("wall", [0.0, 0.0], [30.0, 30.0]);
//! map.obstacles.push(Shape::Wall { from: [15.0, 11.0], to: [15.0, 17.0], thickness: 0.3 });
//! let task = StartGoal::facing_goal([5.0, 15.0], [25.0, 15.0]);
//! let mut world = World::new(&map)?;
//! let mut dwa = by_name("dwa").expect("a known name");
//! let rec = run_episode(&mut world, &task, dwa.as_mut(), 0)?;
//! assert_eq!(rec.outcome, Outcome::Reached);
//!
//! // SPL against the A* shortest path around the wall.
//! let radius = map.robot_profile().radius;
//! let shortest = metrics::astar(&map, radius, [5.0, 15.0], [25.0, 15.0], metrics::DEFAULT_RESOLUTION)?
//!     .expect("reachable");
//! let spl = metrics::spl(rec.outcome == Outcome::Reached, shortest.length, rec.summary.path_length);
//! assert!(spl > 0.5 && spl <= 1.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![cfg_attr(test, allow(clippy::unwrap_used))]

mod apf;
mod carrot;
mod dwa;
mod error;
pub mod metrics;
mod scan;
mod teacher;

pub use apf::{Apf, ApfParams};
pub use carrot::{CARROT_LOOKAHEAD, Carrot, CarrotPlanner, GLOBAL_SUFFIX, PlanTrace, SEEN_SUFFIX, check_plannable};
pub use dwa::{Dwa, DwaParams};
pub use error::BaselineError;
pub use teacher::{AStarTeacher, Knowledge, STALL_STEPS, TeacherParams, UNBLOCK_TRAVEL};

use std::sync::Arc;

use ftrnav_world::{Controller, MakeController};

/// The names [`by_name`] knows.
pub const NAMES: [&str; 5] = ["dwa", "apf", "astar", "astar-seen", "astar-global"];

/// The baseline called `name` (one of [`NAMES`]) with default parameters.
pub fn by_name(name: &str) -> Option<Box<dyn Controller>> {
    maker(name).map(|m| m.make())
}

/// The maker of the baseline called `name` (one of [`NAMES`]): each
/// [`MakeController::make`] gives a fresh one with default parameters.
pub fn maker(name: &str) -> Option<Arc<dyn MakeController>> {
    Some(match name {
        "dwa" => Arc::new(Dwa::default()),
        "apf" => Arc::new(Apf::default()),
        "astar" => Arc::new(AStarTeacher::default()),
        "astar-seen" => Arc::new(AStarTeacher::new(TeacherParams::seen())),
        "astar-global" => Arc::new(AStarTeacher::new(TeacherParams::global())),
        _ => return None,
    })
}
