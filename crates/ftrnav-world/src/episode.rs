//! The episode runner: outcomes, step records and the loop that drives a
//! controller.

use std::time::Instant;

use ftrnav_geom::{Lidar, StaticScene};
use ftrnav_geom::{Pose, Vec2};
use ftrnav_map::{Mover, RobotProfile, StartGoal};
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::{Action, Controller, EngineError, EpisodeSetup, Features, Observation, StepResult, World};

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The robot's centre came within the goal radius.
    Reached,
    /// The robot's disc touched an obstacle (static, moving, or the bounds).
    Collision,
    /// The step budget ran out.
    Timeout,
}

impl Outcome {
    /// Lower-case name, as in reports.
    pub fn as_str(&self) -> &'static str {
        match self {
            Outcome::Reached => "reached",
            Outcome::Collision => "collision",
            Outcome::Timeout => "timeout",
        }
    }
}

/// One decision step, recorded before the robot moves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Step index, from 0.
    pub step: u32,
    /// Pose when the scan was taken.
    pub pose: Pose,
    /// Raw ranges, rightmost beam first (m).
    pub scan: Vec<f32>,
    /// The seven features.
    pub features: Features,
    /// The command actually executed (after the engine's clamping).
    pub action: Action,
    /// Wall-clock time the controller took to decide (ns). Not part of
    /// [`EpisodeRecord::digest`]: it differs run to run.
    pub decision_ns: u64,
}

/// Episode totals.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Decisions taken.
    pub steps: usize,
    /// Distance travelled (m).
    pub path_length: f32,
    /// Largest |Δθ| in one step (rad).
    pub turn_max: f32,
    /// Mean |Δθ| per step (rad).
    pub turn_mean: f32,
    /// Mean decision time (µs).
    pub decision_us_mean: f64,
    /// Global plans made ([`Controller::plans`]); absent for a local
    /// controller.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plans: Option<usize>,
}

/// Everything that happened in one episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// The map's name.
    pub map: String,
    /// The controller's name.
    pub controller: String,
    /// The task.
    pub task: StartGoal,
    /// Seed of the sensor-noise RNG.
    pub seed: u64,
    /// Every decision step.
    pub steps: Vec<StepRecord>,
    /// Pose after the last step.
    pub final_pose: Pose,
    /// How it ended.
    pub outcome: Outcome,
    /// Totals.
    pub summary: Summary,
}

impl EpisodeRecord {
    /// The robot's positions: start, then after every step.
    pub fn path(&self) -> Vec<[f32; 2]> {
        self.steps
            .iter()
            .map(|s| [s.pose.x, s.pose.y])
            .chain(std::iter::once([self.final_pose.x, self.final_pose.y]))
            .collect()
    }

    /// SHA-256 (hex) of everything deterministic in the record: task, seed,
    /// every step's pose, scan, features and action (bit patterns), the
    /// final pose and the outcome. Decision times are left out.
    pub fn digest(&self) -> String {
        let mut h = Sha256::new();
        let f = |h: &mut Sha256, x: f32| h.update(x.to_bits().to_le_bytes());
        h.update(self.map.as_bytes());
        h.update(self.controller.as_bytes());
        for x in [self.task.start.x, self.task.start.y, self.task.start.theta, self.task.goal[0], self.task.goal[1]] {
            f(&mut h, x);
        }
        h.update(self.seed.to_le_bytes());
        for s in &self.steps {
            h.update(s.step.to_le_bytes());
            for x in [s.pose.x, s.pose.y, s.pose.theta, s.action.v, s.action.omega] {
                f(&mut h, x);
            }
            for &x in s.scan.iter().chain(s.features.to_array().iter()) {
                f(&mut h, x);
            }
        }
        for x in [self.final_pose.x, self.final_pose.y, self.final_pose.theta] {
            f(&mut h, x);
        }
        h.update(self.outcome.as_str().as_bytes());
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// An episode in progress, driven one step at a time by a caller that
/// chooses the commands itself (a Python policy, a Gymnasium environment).
/// [`run_episode`] is exactly this loop with a [`Controller`] deciding.
///
/// The episode borrows nothing: every call that moves time takes the
/// [`World`] it was started on.
///
/// ```
/// use ftrnav_map::{Map, StartGoal};
/// use ftrnav_world::{Action, Episode, World};
///
/// let map = Map::new("open", [0.0, 0.0], [20.0, 20.0]);
/// let mut world = World::new(&map).unwrap();
/// let task = StartGoal::facing_goal([2.0, 2.0], [10.0, 2.0]);
/// let mut ep = Episode::start(&mut world, &task, 0, "straight").unwrap();
/// while ep.outcome().is_none() {
///     assert_eq!(ep.observation().scan.len(), 37);
///     ep.apply(&mut world, Action { v: 0.5, omega: 0.0 }, 0).unwrap();
/// }
/// let rec = ep.finish(&world);
/// assert_eq!(rec.outcome.as_str(), "reached");
/// assert_eq!(rec.summary.steps, 15); // 7.5 m at 0.5 m/step, goal radius 0.5 m
/// ```
#[derive(Debug, Clone)]
pub struct Episode {
    controller: String,
    task: StartGoal,
    goal: Vec2,
    seed: u64,
    profile: RobotProfile,
    lidar: Lidar,
    /// The known map's scene (privileged; for [`EpisodeSetup::scene`]).
    known: std::sync::Arc<StaticScene>,
    /// The movers' shapes and tracks (privileged; for
    /// [`EpisodeSetup::movers`]).
    movers: std::sync::Arc<[Mover]>,
    /// Steps allowed: the task's own budget, else the profile's.
    budget: usize,
    rng: ChaCha8Rng,
    pose: Pose,
    last_distance: Option<f32>,
    scan: Vec<f32>,
    features: Features,
    steps: Vec<StepRecord>,
    path_length: f32,
    turn_max: f32,
    turn_sum: f64,
    decision_ns: u64,
    outcome: Option<Outcome>,
    /// Steps taken (`steps.len()` when recording).
    taken: usize,
    /// Keep a [`StepRecord`] per step (off for the vector environment,
    /// which never asks for them).
    record: bool,
}

impl Episode {
    /// Starts an episode of `task` on `world` (its clock reset to 0) and
    /// takes the first scan. `seed` seeds the sensor-noise RNG (used only
    /// when the lidar has noise); `controller` names whoever drives it in
    /// the record and in errors.
    ///
    /// Errors: a start or goal that is not free, not finite or outside
    /// the map.
    pub fn start(world: &mut World, task: &StartGoal, seed: u64, controller: &str) -> Result<Episode, EngineError> {
        world.set_time(0);
        let goal = Vec2::from(task.goal);
        if !task.start.is_finite() {
            return Err(EngineError::BadTask {
                which: "start",
                at: [task.start.x, task.start.y],
                reason: "not a finite pose".into(),
            });
        }
        if let Some(reason) = world.blocked(task.start.position()) {
            return Err(EngineError::BadTask { which: "start", at: [task.start.x, task.start.y], reason });
        }
        if !(goal.x.is_finite() && goal.y.is_finite()) {
            return Err(EngineError::BadTask { which: "goal", at: task.goal, reason: "not a finite point".into() });
        }
        if let Some(reason) = world.outside(goal) {
            return Err(EngineError::BadTask { which: "goal", at: task.goal, reason });
        }
        if world.scene().distance_to_point(goal) <= 0.0 {
            return Err(EngineError::BadTask { which: "goal", at: task.goal, reason: "inside an obstacle".into() });
        }
        let profile = world.profile().clone();
        let lidar = world.lidar().clone();
        let budget = task.max_steps.unwrap_or(profile.max_steps);
        let mut ep = Episode {
            controller: controller.to_string(),
            task: task.clone(),
            goal,
            seed,
            steps: Vec::with_capacity(budget.min(4096)),
            scan: vec![0.0; lidar.beam_count()],
            profile,
            lidar,
            known: world.known_scene(),
            movers: world.mover_defs(),
            budget,
            rng: ChaCha8Rng::seed_from_u64(seed),
            pose: task.start,
            last_distance: None,
            features: Features::default(),
            path_length: 0.0,
            turn_max: 0.0,
            turn_sum: 0.0,
            decision_ns: 0,
            outcome: None,
            taken: 0,
            record: true,
        };
        if ep.budget == 0 {
            ep.outcome = Some(Outcome::Timeout);
        }
        ep.sense(world);
        Ok(ep)
    }

    /// The same episode keeping no per-step records ([`Episode::steps`]
    /// stays empty and [`Episode::finish`] gives a record without steps);
    /// the pose, outcome and summary are the same. For callers that only
    /// step and observe, such as the vector environment.
    pub fn unrecorded(mut self) -> Episode {
        self.record = false;
        self.steps = Vec::new();
        self
    }

    /// Scans from the current pose and computes the features.
    fn sense(&mut self, world: &World) {
        let noisy = self.lidar.config().noise_std > 0.0;
        world.scan(self.pose, if noisy { Some(&mut self.rng as &mut dyn RngCore) } else { None }, &mut self.scan);
        self.features = Features::compute(self.lidar.sectors(&self.scan), self.pose, self.goal, self.last_distance);
    }

    /// What the robot sees now: the scan and features at the current pose
    /// (after the last step too, for a terminal observation).
    pub fn observation(&self) -> Observation<'_> {
        Observation {
            step: self.taken,
            pose: self.pose,
            goal: self.goal,
            scan: &self.scan,
            features: self.features,
            profile: &self.profile,
            lidar: &self.lidar,
        }
    }

    /// What a controller is told before the first step.
    pub fn setup(&self) -> EpisodeSetup<'_> {
        EpisodeSetup {
            start: self.task.start,
            goal: self.goal,
            profile: &self.profile,
            lidar: &self.lidar,
            scene: Some(&self.known),
            movers: &self.movers,
        }
    }

    /// How the episode ended, or `None` while it runs.
    pub fn outcome(&self) -> Option<Outcome> {
        self.outcome
    }

    /// The robot's current pose.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// The steps taken so far.
    pub fn steps(&self) -> &[StepRecord] {
        &self.steps
    }

    /// The task being run.
    pub fn task(&self) -> &StartGoal {
        &self.task
    }

    /// Executes `command` for one step: clamps it to the robot's limits
    /// (`v` to `[0, max_speed]`, `ω` to `±max_turn`), records the step,
    /// moves the robot and the movers, and scans again. `decision_ns` is
    /// the time the command took to decide, for the record.
    ///
    /// Errors: a non-finite command, or a call after the episode ended.
    pub fn apply(&mut self, world: &mut World, command: Action, decision_ns: u64) -> Result<StepResult, EngineError> {
        let k = self.taken;
        if let Some(outcome) = self.outcome {
            return Err(EngineError::Finished { name: self.controller.clone(), outcome: outcome.as_str() });
        }
        if !(command.v.is_finite() && command.omega.is_finite()) {
            return Err(EngineError::NonFiniteAction {
                name: self.controller.clone(),
                step: k,
                v: command.v,
                omega: command.omega,
            });
        }
        let action = Action {
            v: command.v.clamp(0.0, self.profile.max_speed),
            omega: command.omega.clamp(-self.profile.max_turn, self.profile.max_turn),
        };
        self.last_distance = Some((self.goal - self.pose.position()).length());
        if self.record {
            self.steps.push(StepRecord {
                step: k as u32,
                pose: self.pose,
                scan: self.scan.clone(),
                features: self.features,
                action,
                decision_ns,
            });
        }
        self.taken += 1;
        self.decision_ns += decision_ns;
        let r = world.step(self.pose, action.v, action.omega, self.goal);
        self.path_length += r.travelled;
        self.turn_max = self.turn_max.max(action.omega.abs());
        self.turn_sum += action.omega.abs() as f64;
        self.pose = r.pose;
        self.outcome = if r.collided {
            Some(Outcome::Collision)
        } else if r.reached {
            Some(Outcome::Reached)
        } else if self.taken >= self.budget {
            Some(Outcome::Timeout)
        } else {
            None
        };
        self.sense(world);
        Ok(r)
    }

    /// The record of the episode so far (an unfinished one counts as a
    /// timeout). `world` names the map.
    pub fn finish(self, world: &World) -> EpisodeRecord {
        let n = self.taken.max(1);
        let summary = Summary {
            steps: self.taken,
            path_length: self.path_length,
            turn_max: self.turn_max,
            turn_mean: (self.turn_sum / n as f64) as f32,
            decision_us_mean: self.decision_ns as f64 / n as f64 / 1000.0,
            plans: None,
        };
        EpisodeRecord {
            map: world.map_name().to_string(),
            controller: self.controller,
            task: self.task,
            seed: self.seed,
            steps: self.steps,
            final_pose: self.pose,
            outcome: self.outcome.unwrap_or(Outcome::Timeout),
            summary,
        }
    }
}

/// Runs one episode of `controller` on `world` from `task.start` to
/// `task.goal`. `seed` seeds the sensor-noise RNG (used only when the
/// lidar has noise). The world's clock is reset to 0 first.
///
/// Errors: a start or goal that is not free, a failing controller, or a
/// non-finite command.
pub fn run_episode(
    world: &mut World,
    task: &StartGoal,
    controller: &mut dyn Controller,
    seed: u64,
) -> Result<EpisodeRecord, EngineError> {
    let mut ep = Episode::start(world, task, seed, controller.name())?;
    controller.reset(&ep.setup());
    while ep.outcome().is_none() {
        let t0 = Instant::now();
        let decided = controller.decide(&ep.observation());
        let ns = t0.elapsed().as_nanos() as u64;
        let command = decided.map_err(|source| EngineError::Controller {
            name: controller.name().to_string(),
            step: ep.steps().len(),
            source,
        })?;
        ep.apply(world, command, ns)?;
    }
    let mut rec = ep.finish(world);
    rec.summary.plans = controller.plans();
    Ok(rec)
}
