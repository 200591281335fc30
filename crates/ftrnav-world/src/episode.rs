use std::time::Instant;

use ftrnav_geom::{Pose, Vec2};
use ftrnav_map::StartGoal;
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::{Action, Controller, EngineError, EpisodeSetup, Features, Observation, World};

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
    if world.scene().distance_to_point(goal) <= 0.0 {
        return Err(EngineError::BadTask { which: "goal", at: task.goal, reason: "inside an obstacle".into() });
    }
    let profile = world.profile().clone();
    let lidar = world.lidar().clone();
    controller.reset(&EpisodeSetup { start: task.start, goal, profile: &profile, lidar: &lidar });

    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noisy = lidar.config().noise_std > 0.0;
    let mut pose = task.start;
    let mut last_distance = None;
    let mut steps = Vec::with_capacity(profile.max_steps);
    let mut scan = vec![0.0; lidar.beam_count()];
    let (mut path_length, mut turn_max, mut turn_sum, mut decision_ns) = (0.0f32, 0.0f32, 0.0f64, 0u64);
    let mut outcome = Outcome::Timeout;
    for k in 0..profile.max_steps {
        world.scan(pose, if noisy { Some(&mut rng as &mut dyn RngCore) } else { None }, &mut scan);
        let features = Features::compute(lidar.sectors(&scan), pose, goal, last_distance);
        let obs = Observation { step: k, pose, goal, scan: &scan, features, profile: &profile, lidar: &lidar };
        let t0 = Instant::now();
        let decided = controller.decide(&obs);
        let ns = t0.elapsed().as_nanos() as u64;
        let raw = decided.map_err(|source| EngineError::Controller {
            name: controller.name().to_string(),
            step: k,
            source,
        })?;
        if !(raw.v.is_finite() && raw.omega.is_finite()) {
            return Err(EngineError::NonFiniteAction {
                name: controller.name().to_string(),
                step: k,
                v: raw.v,
                omega: raw.omega,
            });
        }
        let action = Action {
            v: raw.v.clamp(0.0, profile.max_speed),
            omega: raw.omega.clamp(-profile.max_turn, profile.max_turn),
        };
        last_distance = Some((goal - pose.position()).length());
        steps.push(StepRecord { step: k as u32, pose, scan: scan.clone(), features, action, decision_ns: ns });
        decision_ns += ns;
        let r = world.step(pose, action.v, action.omega, goal);
        path_length += r.travelled;
        turn_max = turn_max.max(action.omega.abs());
        turn_sum += action.omega.abs() as f64;
        pose = r.pose;
        if r.collided {
            outcome = Outcome::Collision;
            break;
        }
        if r.reached {
            outcome = Outcome::Reached;
            break;
        }
    }
    let n = steps.len().max(1);
    let summary = Summary {
        steps: steps.len(),
        path_length,
        turn_max,
        turn_mean: (turn_sum / n as f64) as f32,
        decision_us_mean: decision_ns as f64 / n as f64 / 1000.0,
    };
    Ok(EpisodeRecord {
        map: world.map_name().to_string(),
        controller: controller.name().to_string(),
        task: task.clone(),
        seed,
        steps,
        final_pose: pose,
        outcome,
        summary,
    })
}
