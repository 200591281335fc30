//! `NAME+seen` and `NAME+global`: any local controller behind a global
//! planner.
//!
//! [`Carrot`] runs an A* planner ([`CarrotPlanner`] over an
//! [`AStarTeacher`]) and hands the inner controller a **carrot** instead of
//! the goal: the path point [`CarrotPlanner::lookahead`] metres ahead (the goal itself once it is nearer).
//! The inner controller's observation is the real one with the goal
//! replaced and the seven features recomputed toward the carrot
//! (`Angle_θ` to the carrot, `r_GR` the progress toward it since the last
//! pose), so every controller — FL, DWA, the LSTM planners — works
//! unchanged. Two planners:
//!
//! - `+seen` ([`Carrot::seen`], [`Knowledge::Seen`]): A* on the cells the
//!   lidar has hit so far, unknown = free, replanned when a new hit lands
//!   next to the path. The robot still knows nothing of the map beyond
//!   what it has seen; the memory is the planner's, not the controller's.
//! - `+global` ([`Carrot::global`], [`Knowledge::Global`]): A* on the
//!   known static map (a ROS `map_server` map, a building plan) plus what
//!   the lidar hits that the map lacks, replanned when such a hit lands
//!   next to the path or the robot stalls — a navigation stack's global
//!   planner with the controller as its local planner. The episode must
//!   give the known map ([`ftrnav_world::EpisodeSetup::scene`]).

use ftrnav_geom::Vec2;
use ftrnav_map::StartGoal;
use ftrnav_world::{Action, Controller, ControllerError, EpisodeSetup, Features, Observation, Pose, World};

use crate::{AStarTeacher, BaselineError, Knowledge, TeacherParams};

/// The suffix of a controller behind the seen-map planner (`dwa+seen`).
pub const SEEN_SUFFIX: &str = "+seen";

/// The suffix of a controller behind the global planner (`dwa+global`).
pub const GLOBAL_SUFFIX: &str = "+global";

/// How far along the plan [`Carrot`] puts the carrot by default (m).
pub const CARROT_LOOKAHEAD: f32 = 3.0;

/// A global planner that turns observations toward the goal into
/// observations toward a carrot (see the module docs): the half of
/// [`Carrot`] that a hand-driven episode (the Python simulator, the
/// Gymnasium environment) uses without an inner controller.
pub struct CarrotPlanner {
    planner: AStarTeacher,
    /// How far along the planned path the carrot lies (m). Default
    /// [`CARROT_LOOKAHEAD`].
    pub lookahead: f32,
    last_pose: Option<Pose>,
}

impl CarrotPlanner {
    /// The seen-map planner (`+seen`).
    pub fn seen() -> CarrotPlanner {
        CarrotPlanner::new(Knowledge::Seen)
    }

    /// The global planner on the known map (`+global`).
    pub fn global() -> CarrotPlanner {
        CarrotPlanner::new(Knowledge::Global)
    }

    fn new(knowledge: Knowledge) -> CarrotPlanner {
        let params = match knowledge {
            Knowledge::Global => TeacherParams::global(),
            Knowledge::Seen | Knowledge::Map => TeacherParams::seen(),
        };
        CarrotPlanner { planner: AStarTeacher::new(params), lookahead: CARROT_LOOKAHEAD, last_pose: None }
    }

    /// The suffix of a controller behind this planner.
    pub fn suffix(&self) -> &'static str {
        match self.planner.params().knowledge {
            Knowledge::Global => GLOBAL_SUFFIX,
            Knowledge::Seen | Knowledge::Map => SEEN_SUFFIX,
        }
    }

    /// Starts an episode.
    pub fn reset(&mut self, setup: &EpisodeSetup<'_>) {
        self.planner.reset(setup);
        self.last_pose = None;
    }

    /// Plans made in this episode (the first and every replan).
    pub fn replans(&self) -> usize {
        self.planner.replans()
    }

    /// The planner's cost field (`None` before the first plan).
    pub fn field(&self) -> Option<&ftrnav_world::CostField> {
        self.planner.field()
    }

    /// Takes in `obs` (its scan marks the planner's map and may trigger a
    /// replan; call once per step) and returns it pointed at the carrot:
    /// the goal replaced and the seven features recomputed toward it.
    /// The global planner errs when the episode gave no known map.
    pub fn local<'a>(&mut self, obs: &Observation<'a>) -> Result<Observation<'a>, ControllerError> {
        self.planner.observe(obs);
        if self.planner.field().is_none() && self.planner.params().knowledge == Knowledge::Global {
            return Err("the global planner needs the known map (the episode gave no scene)".into());
        }
        let carrot = self.carrot(obs);
        let last = self.last_pose.map(|p| (carrot - p.position()).length());
        self.last_pose = Some(obs.pose);
        let features: Features = Features::compute(obs.lidar.sectors(obs.scan), obs.pose, carrot, last);
        Ok(Observation { goal: carrot, features, ..obs.clone() })
    }

    /// The carrot for an observation: the goal itself within the
    /// look-ahead or where the planner has no path, else the point
    /// [`CarrotPlanner::lookahead`] along the plan.
    fn carrot(&self, obs: &Observation<'_>) -> Vec2 {
        let here = obs.pose.position();
        if (obs.goal - here).length() <= self.lookahead {
            return obs.goal;
        }
        self.planner.field().and_then(|f| f.carrot(here, self.lookahead)).unwrap_or(obs.goal)
    }
}

/// Refuses a task the global planner cannot plan on `map`'s known map
/// (the map without its unmapped obstacles): a map with no room for the
/// robot ([`BaselineError::NoRoom`]) or a goal no path reaches from the
/// start ([`BaselineError::Unreachable`]), by the A* of the SPL.
pub fn check_plannable(map: &ftrnav_map::Map, task: &StartGoal) -> Result<(), BaselineError> {
    use crate::metrics::{DEFAULT_RESOLUTION, InflatedGrid};
    let mut known = map.clone();
    known.unmapped.clear();
    let radius = known.robot_profile().radius;
    let grid = InflatedGrid::new(&known, radius, DEFAULT_RESOLUTION)?;
    if grid.grid().occupied_count() == grid.grid().cells().len() {
        return Err(BaselineError::NoRoom { radius });
    }
    let start = [task.start.x, task.start.y];
    match grid.shortest_path(start, task.goal)? {
        Some(_) => Ok(()),
        None => Err(BaselineError::Unreachable { start, goal: task.goal }),
    }
}

/// What a [`CarrotPlanner`] did over a recorded episode
/// ([`CarrotPlanner::trace`]), for figures.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlanTrace {
    /// The first plan, from the start to the goal (one point per cell).
    pub first_plan: Vec<Vec2>,
    /// The carrot handed out at each step.
    pub carrots: Vec<Vec2>,
    /// Plans made (the first and every replan).
    pub replans: usize,
}

/// The setup of `task` in `world` with the world's known map as the
/// scene (what the planner of an episode there is given).
fn with_known_setup<T>(world: &World, task: &StartGoal, f: impl FnOnce(&EpisodeSetup<'_>) -> T) -> T {
    let (known, movers) = (world.known_scene(), world.mover_defs());
    let setup = EpisodeSetup {
        start: task.start,
        goal: task.goal.into(),
        profile: world.profile(),
        lidar: world.lidar(),
        scene: Some(&known),
        movers: &movers,
    };
    f(&setup)
}

impl CarrotPlanner {
    /// [`CarrotPlanner::known_map_plan`] for `task` in `world`.
    pub fn known_map_plan_in(&mut self, world: &World, task: &StartGoal) -> Result<Vec<Vec2>, ControllerError> {
        with_known_setup(world, task, |setup| self.known_map_plan(setup))
    }

    /// [`CarrotPlanner::trace`] of an episode of `task` in `world`.
    pub fn trace_in(
        &mut self,
        world: &World,
        task: &StartGoal,
        steps: &[ftrnav_world::StepRecord],
    ) -> Result<PlanTrace, ControllerError> {
        with_known_setup(world, task, |setup| self.trace(setup, steps))
    }

    /// The plan made on the known map alone, from the start before any
    /// scan (a scan that sees nothing): what the map says the way is.
    pub fn known_map_plan(&mut self, setup: &EpisodeSetup<'_>) -> Result<Vec<Vec2>, ControllerError> {
        self.reset(setup);
        let scan = vec![setup.lidar.config().range; setup.lidar.beam_count()];
        let obs = Observation {
            step: 0,
            pose: setup.start,
            goal: setup.goal,
            scan: &scan,
            features: Default::default(),
            profile: setup.profile,
            lidar: setup.lidar,
        };
        self.local(&obs)?;
        Ok(self.field().map(|f| f.path(setup.start.position())).unwrap_or_default())
    }

    /// Replays the recorded steps of an episode that started as `setup`
    /// says: the planner sees the same observations, so it makes the same
    /// plans and hands out the same carrots as it did in the episode.
    pub fn trace(
        &mut self,
        setup: &EpisodeSetup<'_>,
        steps: &[ftrnav_world::StepRecord],
    ) -> Result<PlanTrace, ControllerError> {
        self.reset(setup);
        let mut trace = PlanTrace::default();
        for s in steps {
            let obs = Observation {
                step: s.step as usize,
                pose: s.pose,
                goal: setup.goal,
                scan: &s.scan,
                features: s.features,
                profile: setup.profile,
                lidar: setup.lidar,
            };
            let local = self.local(&obs)?;
            if trace.carrots.is_empty() {
                trace.first_plan = self.field().map(|f| f.path(setup.start.position())).unwrap_or_default();
            }
            trace.carrots.push(local.goal);
        }
        trace.replans = self.replans();
        Ok(trace)
    }
}

/// A controller fed carrots by a global planner (see the module docs).
pub struct Carrot {
    inner: Box<dyn Controller>,
    /// The planner; its `lookahead` may be changed.
    pub planner: CarrotPlanner,
    name: String,
}

impl Carrot {
    /// `inner` behind the seen-map planner (`NAME+seen`).
    pub fn seen(inner: Box<dyn Controller>) -> Carrot {
        Carrot::new(inner, CarrotPlanner::seen())
    }

    /// `inner` behind the global planner on the known map (`NAME+global`).
    pub fn global(inner: Box<dyn Controller>) -> Carrot {
        Carrot::new(inner, CarrotPlanner::global())
    }

    fn new(inner: Box<dyn Controller>, planner: CarrotPlanner) -> Carrot {
        let name = format!("{}{}", inner.name(), planner.suffix());
        Carrot { inner, planner, name }
    }

    /// The same under another name (a registry's `NAME+seen#k`).
    pub fn with_name(mut self, name: impl Into<String>) -> Carrot {
        self.name = name.into();
        self
    }
}

impl Controller for Carrot {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self, setup: &EpisodeSetup<'_>) {
        self.planner.reset(setup);
        self.inner.reset(setup);
    }

    fn plans(&self) -> Option<usize> {
        Some(self.planner.replans())
    }

    fn decide(&mut self, obs: &Observation<'_>) -> Result<Action, ControllerError> {
        let local = self.planner.local(obs).map_err(|e| format!("{}: {e}", self.name))?;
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
        let mut stacked = Carrot::seen(crate::by_name("dwa").unwrap());
        assert_eq!(stacked.name(), "dwa+seen");
        let rec = run_episode(&mut world, &task, &mut stacked, 0).unwrap();
        assert_eq!(rec.outcome, Outcome::Reached);
    }

    #[test]
    fn the_global_planner_routes_by_the_map_and_replans_around_what_it_lacks() {
        // A wall with a gap at either end; the top one is the shorter way
        // and the map says it is open, but an unmapped crate fills it.
        let mut map = Map::new("two gaps", [0.0, 0.0], [20.0, 20.0]);
        map.obstacles.push(Shape::Wall { from: [10.0, 3.0], to: [10.0, 17.0], thickness: 0.2 });
        let task = StartGoal::facing_goal([5.0, 14.0], [15.0, 14.0]);
        let mut world = World::new(&map).unwrap();
        let mut global = Carrot::global(crate::by_name("dwa").unwrap());
        assert_eq!(global.name(), "dwa+global");
        let open = run_episode(&mut world, &task, &mut global, 0).unwrap();
        assert_eq!(open.outcome, Outcome::Reached);
        assert_eq!((global.plans(), open.summary.plans), (Some(1), Some(1)), "the map was right: one plan");
        assert!(open.summary.path_length < 16.0, "{}", open.summary.path_length);

        map.unmapped.push(Shape::Box { center: [10.0, 18.5], size: [1.0, 3.0], angle_deg: 0.0 });
        let mut world = World::new(&map).unwrap();
        let blocked = run_episode(&mut world, &task, &mut global, 0).unwrap();
        assert_eq!(blocked.outcome, Outcome::Reached);
        let plans = blocked.summary.plans.unwrap();
        assert!(plans >= 2, "{plans} plans");
        assert!(blocked.summary.path_length > 25.0, "round by the bottom gap: {}", blocked.summary.path_length);
        // Replayed from the record, the planner makes the same plans: the
        // first through the blocked top gap, then the carrots lead below.
        let trace = CarrotPlanner::global().trace_in(&world, &task, &blocked.steps).unwrap();
        let planned = CarrotPlanner::global().known_map_plan_in(&world, &task).unwrap();
        assert!(planned.iter().any(|p| p.y > 17.0) && planned.iter().all(|p| p.y > 10.0), "the map's way: the top gap");
        assert_eq!((trace.replans, trace.carrots.len()), (plans, blocked.steps.len()));
        assert!(trace.first_plan.iter().any(|p| p.y > 17.0), "the first plan takes the top gap");
        assert!(trace.carrots.iter().any(|p| p.y < 3.0), "later carrots lead through the bottom gap");

        // Without the known map it refuses rather than drive blind.
        let profile = ftrnav_map::RobotProfile::default();
        let lidar = ftrnav_geom::Lidar::new(profile.lidar.clone()).unwrap();
        let (start, goal) = (Pose::new(5.0, 14.0, 0.0), Vec2::new(15.0, 14.0));
        global.reset(&EpisodeSetup { start, goal, profile: &profile, lidar: &lidar, scene: None, movers: &[] });
        let scan = vec![5.0; lidar.beam_count()];
        let obs = Observation {
            step: 0,
            pose: start,
            goal,
            scan: &scan,
            features: Default::default(),
            profile: &profile,
            lidar: &lidar,
        };
        let e = global.decide(&obs).unwrap_err();
        assert!(e.to_string().contains("dwa+global: the global planner needs the known map"), "{e}");
    }
}
