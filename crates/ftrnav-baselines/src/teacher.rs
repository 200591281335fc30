//! The privileged A* teacher (`astar`): it sees the known static map.
//!
//! At the start of an episode it builds a [`CostField`] toward the goal
//! (Dijkstra on the clearance-weighted grid, A* from every cell at once);
//! at each step it walks the field's steepest descent for a look-ahead
//! distance and turns toward the point reached (a pure-pursuit law), at
//! the speed of the clearance law ([`SpeedLaw::Clearance`]: eq. (9) would
//! stall it in passages narrower than ~3 m). Because one field answers
//! any pose, [`AStarTeacher::label`] can label states another controller
//! visits — what DAgger needs.
//!
//! It is an oracle, not a local planner: a robot does not know the map.
//! It serves as an upper bound in tables and taught the previous
//! `lstm-nav`; today's is taught by the map-less variant
//! ([`Knowledge::Seen`], `astar-seen`), whose labels depend only on what
//! its own lidar has seen.

use ftrnav_geom::{Vec2, wrap_angle};
use ftrnav_world::{
    Action, CLEARANCE_MARGIN, Controller, ControllerError, CostField, EpisodeSetup, FieldConfig, Observation, PathMemo,
    Pose, SeenMap, SpeedLaw,
};
use serde::{Deserialize, Serialize};

/// What the A* planner knows of the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Knowledge {
    /// The known static map (`astar`, a privileged oracle).
    #[default]
    Map,
    /// Only the obstacles its own lidar has hit so far, every other cell
    /// assumed free; it replans whenever a new cell is seen (`astar-seen`,
    /// a map-less planner: it needs only the map's outer bounds to size
    /// its grid).
    Seen,
    /// The known static map plus what its lidar hits that the map lacks
    /// (unmapped obstacles, movers), those marks cleared again by later
    /// beams that pass through them; it replans when a new hit lands next
    /// to the path or the robot makes no progress along it for
    /// [`STALL_STEPS`] steps (`astar-global`, the global planner of a
    /// navigation stack).
    Global,
}

/// Steps without progress along the plan after which the `global`
/// planner replans.
pub const STALL_STEPS: usize = 20;

/// The least decrease of the cost to go (weighted m) that counts as
/// progress for [`STALL_STEPS`].
const STALL_PROGRESS: f32 = 0.3;

/// The teacher's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TeacherParams {
    /// How far along the planned path the steering point lies (m).
    pub lookahead: f32,
    /// The cost field's grid and costs (its radius is replaced by the
    /// robot's plus [`CLEARANCE_MARGIN`]).
    pub field: FieldConfig,
    /// What the planner knows.
    #[serde(default)]
    pub knowledge: Knowledge,
    /// Free travel (m) the clearance law must leave in the heading the
    /// teacher turns to; where the pure-pursuit turn leaves less (a wall at
    /// the flank, a corner the path cuts), it takes the nearest turn that
    /// does ([`Observation::unblocked_turn`]). 0 turns this off.
    #[serde(default)]
    pub unblock: f32,
}

/// [`TeacherParams::unblock`]'s default (m).
pub const UNBLOCK_TRAVEL: f32 = 0.15;

impl Default for TeacherParams {
    fn default() -> Self {
        TeacherParams {
            lookahead: 1.0,
            field: FieldConfig::default(),
            knowledge: Knowledge::Map,
            unblock: UNBLOCK_TRAVEL,
        }
    }
}

impl TeacherParams {
    /// The map-less variant (`astar-seen`).
    pub fn seen() -> TeacherParams {
        TeacherParams { knowledge: Knowledge::Seen, ..TeacherParams::default() }
    }

    /// The known map plus the lidar's hits (`astar-global`).
    pub fn global() -> TeacherParams {
        TeacherParams { knowledge: Knowledge::Global, ..TeacherParams::default() }
    }
}

/// The A* teacher; see the module docs.
#[derive(Debug, Clone)]
pub struct AStarTeacher {
    params: TeacherParams,
    field: Option<CostField>,
    /// What the lidar has seen ([`Knowledge::Seen`]).
    seen: Option<SeenMap>,
    goal: Vec2,
    config: FieldConfig,
    max_turn: f32,
    /// The clearance the straight segment to the steering point must keep.
    clearance: f32,
    replans: usize,
    /// The lowest cost to go reached since the last plan, and the steps
    /// since it last fell by [`STALL_PROGRESS`] ([`Knowledge::Global`]).
    best: f32,
    stalled: usize,
    /// The path last tested against new hits ([`CostField::path_passes_near_memo`]).
    memo: PathMemo,
    /// The centres the last scan marked ([`SeenMap::swap_fresh`]).
    fresh: Vec<Vec2>,
}

impl Default for AStarTeacher {
    /// The `astar` oracle with the default settings.
    fn default() -> Self {
        AStarTeacher::new(TeacherParams::default())
    }
}

impl AStarTeacher {
    /// A teacher with `params`.
    pub fn new(params: TeacherParams) -> AStarTeacher {
        AStarTeacher {
            params,
            field: None,
            seen: None,
            goal: Vec2::ZERO,
            config: params.field,
            max_turn: std::f32::consts::FRAC_PI_2,
            clearance: 0.0,
            replans: 0,
            best: f32::INFINITY,
            stalled: 0,
            memo: PathMemo::default(),
            fresh: Vec::new(),
        }
    }

    /// Takes in one observation: in [`Knowledge::Seen`] and
    /// [`Knowledge::Global`] mode marks the scan's hits and replans when a
    /// new cell was seen next to the path (global: also after
    /// [`STALL_STEPS`] steps without progress); nothing in
    /// [`Knowledge::Map`] mode. [`Controller::decide`] calls it; a caller
    /// that only wants [`AStarTeacher::label`]s calls it at every step.
    pub fn observe(&mut self, obs: &Observation<'_>) {
        let Some(seen) = &mut self.seen else { return };
        seen.mark_scan(obs.pose, obs.scan, obs.lidar.beam_dirs(), obs.lidar.config().range);
        seen.swap_fresh(&mut self.fresh);
        let fresh = &self.fresh;
        // Replan only when a new hit lies on (or next to) the current
        // path: most scans re-hit known cells or reveal walls off the path.
        let near = self.clearance + 2.0 * self.config.resolution;
        let here = obs.pose.position();
        let memo = &mut self.memo;
        let mut replan = match &self.field {
            None => true,
            // Drifted out of a partial field's settled cells.
            Some(f) if !f.is_complete() && f.carrot(here, 0.0).is_none() => true,
            Some(f) => {
                !fresh.is_empty() && (f.cost_at(here).is_none() || f.path_passes_near_memo(here, fresh, near, memo))
            }
        };
        if self.params.knowledge == Knowledge::Global
            && let Some(f) = &self.field
        {
            match f.cost_at(here) {
                Some(c) if c < self.best - STALL_PROGRESS => (self.best, self.stalled) = (c, 0),
                _ => self.stalled += 1,
            }
            replan |= self.stalled >= STALL_STEPS;
        }
        if replan {
            // The global planner's floors are large: A* toward the robot
            // settles a fraction of what Dijkstra does, with equal costs.
            // A replan updates the last field's clearances around the new
            // marks (the same field as planning anew).
            let (goal, config) = (self.goal, &self.config);
            self.field = Some(match (self.field.take(), self.params.knowledge == Knowledge::Global) {
                (Some(f), true) => f.replan_focused(seen, goal, here, config),
                (Some(f), false) => f.replan_toward(seen, goal, here, config),
                (None, true) => CostField::from_grid_focused(seen, goal, here, config),
                (None, false) => CostField::from_grid_toward(seen, goal, here, config),
            });
            self.replans += 1;
            // The path walked once here, with the plan, rather than at the
            // next step.
            if let Some(f) = &self.field {
                f.remember_path(here, &mut self.memo);
            }
            self.best = self.field.as_ref().and_then(|f| f.cost_at(here)).unwrap_or(f32::INFINITY);
            self.stalled = 0;
        }
    }

    /// The teacher's settings.
    pub fn params(&self) -> &TeacherParams {
        &self.params
    }

    /// Plans made in this episode ([`Knowledge::Seen`]: the first and
    /// every replan).
    pub fn replans(&self) -> usize {
        self.replans
    }

    /// The field of the current episode (after [`Controller::reset`] with
    /// a scene).
    pub fn field(&self) -> Option<&CostField> {
        self.field.as_ref()
    }

    /// The turn the teacher commands at `pose` (rad/step, clamped to the
    /// robot's maximum turn), or `None` when it has no field or the goal
    /// cannot be reached from near `pose`. The steering point lies
    /// `lookahead` along the path, or closer (0.6, 0.35, 0.2 of it) where
    /// the straight line to it would cut a corner closer than the robot's
    /// disc allows (heading there the clearance law would stop the robot).
    pub fn label(&self, pose: Pose) -> Option<f32> {
        let field = self.field.as_ref()?;
        let here = pose.position();
        let mut carrot = None;
        for f in [1.0, 0.6, 0.35, 0.2] {
            let c = field.carrot(here, f * self.params.lookahead)?;
            carrot = Some(c);
            if field.segment_clear(here, c, self.clearance) {
                break;
            }
        }
        let carrot = carrot?;
        let to = carrot - pose.position();
        if to.length() < 1e-6 {
            return Some(0.0);
        }
        Some(wrap_angle(to.y.atan2(to.x) - pose.theta).clamp(-self.max_turn, self.max_turn))
    }
}

impl AStarTeacher {
    /// [`AStarTeacher::label`] at the observation's pose, turned away from
    /// a freezing heading ([`TeacherParams::unblock`]).
    pub fn label_obs(&self, obs: &Observation<'_>) -> Option<f32> {
        let omega = self.label(obs.pose)?;
        Some(if self.params.unblock > 0.0 { obs.unblocked_turn(omega, self.params.unblock) } else { omega })
    }
}

impl Controller for AStarTeacher {
    fn name(&self) -> &str {
        match self.params.knowledge {
            Knowledge::Map => "astar",
            Knowledge::Seen => "astar-seen",
            Knowledge::Global => "astar-global",
        }
    }

    fn plans(&self) -> Option<usize> {
        // The oracle plans once, at reset; the others count their replans.
        (self.params.knowledge != Knowledge::Map).then_some(self.replans)
    }

    fn reset(&mut self, setup: &EpisodeSetup<'_>) {
        // Lethal where the clearance law's disc (radius + margin) would
        // not pass: a path through a narrower gap would stall the robot.
        let config = FieldConfig { radius: setup.profile.radius + CLEARANCE_MARGIN, ..self.params.field };
        self.config = config;
        self.goal = setup.goal;
        self.clearance = config.radius;
        self.replans = 0;
        (self.best, self.stalled) = (f32::INFINITY, 0);
        self.max_turn = setup.profile.max_turn;
        match self.params.knowledge {
            Knowledge::Map => {
                self.field = setup.scene.map(|scene| CostField::new(scene, setup.goal, &config));
            }
            Knowledge::Seen => {
                // Only the outer bounds: the map's extent, else 20 m
                // around start and goal.
                let (start, goal) = (setup.start.position(), setup.goal);
                let (mut lo, mut hi) = (start.min(goal) - Vec2::splat(20.0), start.max(goal) + Vec2::splat(20.0));
                if let Some(scene) = setup.scene {
                    (lo, hi) = (start.min(goal), start.max(goal));
                    for s in scene.shapes() {
                        let b = s.aabb();
                        (lo, hi) = (lo.min(b.mins), hi.max(b.maxs));
                    }
                }
                self.seen = Some(SeenMap::new(lo, hi, config.resolution));
                self.field = None;
            }
            Knowledge::Global => {
                // A whole cell of tolerance: every hit on a known surface
                // lands on a known cell and never reads as new.
                let res = config.resolution.max(0.01);
                self.seen = setup
                    .scene
                    .map(|scene| SeenMap::of_scene(scene, setup.start.position(), setup.goal, res, res, true));
                self.field = None;
            }
        }
    }

    fn decide(&mut self, obs: &Observation<'_>) -> Result<Action, ControllerError> {
        self.observe(obs);
        if self.field.is_none() {
            return Err(format!("{} needs the known map (the episode gave no scene)", self.name()).into());
        }
        // Unreachable from here: head straight for the goal.
        let omega = self.label_obs(obs).unwrap_or(obs.features.angle.clamp(-self.max_turn, self.max_turn));
        Ok(Action { v: obs.speed_by(SpeedLaw::Clearance, omega), omega })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ftrnav_map::{Map, Shape, StartGoal};
    use ftrnav_world::{Outcome, World, run_episode};

    /// A wall with a door at the far end; the goal lies straight behind
    /// the wall.
    fn door() -> (World, StartGoal) {
        let mut map = Map::new("door", [0.0, 0.0], [20.0, 20.0]);
        map.obstacles.push(Shape::Wall { from: [10.0, 0.0], to: [10.0, 17.0], thickness: 0.2 });
        (World::new(&map).unwrap(), StartGoal::facing_goal([5.0, 5.0], [15.0, 5.0]))
    }

    #[test]
    fn the_teacher_goes_through_the_door_a_local_planner_misses() {
        let (mut world, task) = door();
        let mut teacher = AStarTeacher::default();
        let rec = run_episode(&mut world, &task, &mut teacher, 0).unwrap();
        assert_eq!(rec.outcome, Outcome::Reached);
        assert!(rec.summary.path_length > 2.0 * 12.0, "{}", rec.summary.path_length);
        // Labels anywhere on the map, e.g. facing away from the door.
        assert!(teacher.label(Pose::new(5.0, 5.0, -std::f32::consts::FRAC_PI_2)).unwrap() > 0.5);
    }

    #[test]
    fn the_seen_map_planner_discovers_the_wall_and_replans() {
        let (mut world, task) = door();
        let mut seen = AStarTeacher::new(TeacherParams::seen());
        assert_eq!(seen.name(), "astar-seen");
        let rec = run_episode(&mut world, &task, &mut seen, 0).unwrap();
        assert_eq!(rec.outcome, Outcome::Reached);
        // It heads for the goal first, meets the wall, and replans around it.
        assert!(seen.replans() >= 2, "{} plans", seen.replans());
        let oracle = run_episode(&mut world, &task, &mut AStarTeacher::default(), 0).unwrap();
        assert!(rec.summary.path_length > oracle.summary.path_length, "exploring costs path length");
    }

    #[test]
    fn without_a_scene_it_says_so() {
        let mut t = AStarTeacher::default();
        assert_eq!(t.label(Pose::new(0.0, 0.0, 0.0)), None);
        let profile = ftrnav_map::RobotProfile::default();
        let lidar = ftrnav_geom::Lidar::new(profile.lidar.clone()).unwrap();
        let scan = vec![5.0; lidar.beam_count()];
        let obs = Observation {
            step: 0,
            pose: Pose::new(0.0, 0.0, 0.0),
            goal: ftrnav_geom::Vec2::new(5.0, 0.0),
            scan: &scan,
            features: Default::default(),
            profile: &profile,
            lidar: &lidar,
        };
        assert!(t.decide(&obs).unwrap_err().to_string().contains("known map"));
    }
}
