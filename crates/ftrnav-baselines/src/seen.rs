//! `NAME+seen`: any local controller behind a map-less global planner.
//!
//! [`SeenCarrot`] runs the `astar-seen` planner (A* on the cells the lidar
//! has hit so far, unknown = free, replanned when a new hit lands next to
//! the path) and hands the inner controller a **carrot** instead of the
//! goal: the path point [`SeenCarrot::lookahead`] metres ahead (the goal
//! itself once it is nearer). The inner controller's observation is the
//! real one with the goal replaced and the seven features recomputed
//! toward the carrot (`Angle_θ` to the carrot, `r_GR` the progress toward
//! it since the last pose), so every controller — FL, DWA, the LSTM
//! planners — works unchanged. The robot still knows nothing of the map
//! beyond what it has seen; the memory is the planner's, not the
//! controller's.

use ftrnav_world::{Action, Controller, ControllerError, EpisodeSetup, Features, Observation, Pose};

use crate::{AStarTeacher, TeacherParams};

/// The suffix of a controller behind the seen-map planner (`dwa+seen`).
pub const SEEN_SUFFIX: &str = "+seen";

/// How far along the plan [`SeenCarrot`] puts the carrot by default (m).
pub const SEEN_LOOKAHEAD: f32 = 3.0;

/// A controller fed carrots by the seen-map planner (see the module docs).
pub struct SeenCarrot {
    inner: Box<dyn Controller>,
    planner: AStarTeacher,
    name: String,
    /// How far along the planned path the carrot lies (m). Default
    /// [`SEEN_LOOKAHEAD`].
    pub lookahead: f32,
    last_pose: Option<Pose>,
}

impl SeenCarrot {
    /// `inner` behind the planner, with the default look-ahead.
    pub fn new(inner: Box<dyn Controller>) -> SeenCarrot {
        let name = format!("{}{SEEN_SUFFIX}", inner.name());
        SeenCarrot {
            inner,
            planner: AStarTeacher::new(TeacherParams::seen()),
            name,
            lookahead: SEEN_LOOKAHEAD,
            last_pose: None,
        }
    }

    /// The same under another name (a registry's `NAME+seen#k`).
    pub fn with_name(mut self, name: impl Into<String>) -> SeenCarrot {
        self.name = name.into();
        self
    }
}

impl Controller for SeenCarrot {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self, setup: &EpisodeSetup<'_>) {
        self.planner.reset(setup);
        self.inner.reset(setup);
        self.last_pose = None;
    }

    fn decide(&mut self, obs: &Observation<'_>) -> Result<Action, ControllerError> {
        self.planner.observe(obs);
        let here = obs.pose.position();
        let carrot = if (obs.goal - here).length() <= self.lookahead {
            obs.goal
        } else {
            self.planner.field().and_then(|f| f.carrot(here, self.lookahead)).unwrap_or(obs.goal)
        };
        let last = self.last_pose.map(|p| (carrot - p.position()).length());
        self.last_pose = Some(obs.pose);
        let features: Features = Features::compute(obs.lidar.sectors(obs.scan), obs.pose, carrot, last);
        let local = Observation { goal: carrot, features, ..obs.clone() };
        self.inner.decide(&local)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ftrnav_map::{Map, Shape, StartGoal};
    use ftrnav_world::{Outcome, World, run_episode};

    #[test]
    fn a_local_planner_behind_the_seen_map_finds_the_door() {
        // The robot starts in a room whose door faces away from the goal:
        // DWA alone presses against the wall toward the goal; behind the
        // planner it learns the wall and leaves by the door.
        let mut map = Map::new("room", [0.0, 0.0], [20.0, 20.0]);
        for (from, to) in [
            ([2.0, 14.0], [10.0, 14.0]),
            ([2.0, 6.0], [10.0, 6.0]),
            ([10.0, 5.9], [10.0, 14.1]),
            ([2.0, 5.9], [2.0, 9.0]),
            ([2.0, 11.0], [2.0, 14.1]),
        ] {
            map.obstacles.push(Shape::Wall { from, to, thickness: 0.2 });
        }
        let task = StartGoal::facing_goal([6.0, 10.0], [16.0, 10.0]);
        let mut world = World::new(&map).unwrap();
        let alone = run_episode(&mut world, &task, crate::by_name("dwa").unwrap().as_mut(), 0).unwrap();
        assert_ne!(alone.outcome, Outcome::Reached);
        let mut stacked = SeenCarrot::new(crate::by_name("dwa").unwrap());
        assert_eq!(stacked.name(), "dwa+seen");
        let rec = run_episode(&mut world, &task, &mut stacked, 0).unwrap();
        assert_eq!(rec.outcome, Outcome::Reached);
    }
}
