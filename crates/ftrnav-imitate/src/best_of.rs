//! Best-of-N rounds: the paper's refinement idea (§5: explore, keep the
//! best reachable path of each pair, fine-tune on it) at ftrnav's budget,
//! for a student that imitation alone leaves short of its goals.
//!
//! - **Exploration.** The student drives every training task
//!   [`BestOf::attempts`] times with an Ornstein–Uhlenbeck disturbance on
//!   its turn (`d ← ρ·d + σ·√(1 − ρ²)·ξ`, stationary deviation σ,
//!   correlation ρ per step). Correlated noise makes the swerves that
//!   change a route (follow this wall instead of that one); independent
//!   noise of the same size mostly averages out within a few steps.
//! - **What is kept.** Of each task's attempts that reach the goal, the
//!   one with the lowest score: eq. (15) over those attempts
//!   (`0.5·r_path + 0.5·r_step`, [`ftrnav_refine::rewards`]) plus
//!   [`BestOf::near_weight`] × the share of steps with a lidar hit within
//!   [`BestOf::near_margin`] of the robot's disc plus
//!   [`BestOf::loop_weight`] × the share of steps on ground the robot
//!   already crossed [`LOOP_GAP`] or more steps before. Its labels are the
//!   turns it executed (self-imitation): where the student found a way
//!   the privileged teacher could not show it (a route that needs no map),
//!   this is the only label that carries it.
//! - The kept tracks join the aggregate, the student is fine-tuned on all
//!   of it, and validation scores the round like any other
//!   ([`crate::run`]).

use ftrnav_lstm::{FastPlanner, InputKind, Model, Track, encode};
use ftrnav_map::mix_seed;
use ftrnav_world::{Action, Controller, ControllerError, EpisodeSetup, Observation, Outcome, SpeedLaw, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{ImitateError, Task};

/// A step counts toward the loop share when its 0.5 m cell was first
/// entered at least this many steps before (up to 12 m of travel at the
/// top speed of 0.6 m/step; a robot that stalls in one cell for as long
/// counts too).
pub const LOOP_GAP: usize = 20;

/// Side of the cells the loop share is counted on (m).
const LOOP_CELL: f32 = 0.5;

/// Settings of the best-of-N rounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BestOf {
    /// Best-of-N rounds after the imitation rounds (0: none).
    pub rounds: usize,
    /// Attempts per training task and round (N).
    pub attempts: usize,
    /// Stationary deviation σ of the turn disturbance (rad/step).
    pub noise: f32,
    /// Step-to-step correlation ρ of the disturbance, in [0, 1).
    pub correlation: f32,
    /// Distance beyond the robot's radius within which a lidar hit makes a
    /// step a near collision (m).
    pub near_margin: f32,
    /// Weight of the near-collision share in the score.
    pub near_weight: f64,
    /// Weight of the loop share in the score.
    pub loop_weight: f64,
    /// Epochs of each round's fine-tuning on the aggregate.
    pub epochs: usize,
}

impl Default for BestOf {
    fn default() -> Self {
        BestOf {
            rounds: 0,
            attempts: 8,
            noise: 0.3,
            correlation: 0.9,
            near_margin: 0.1,
            near_weight: 1.0,
            loop_weight: 1.0,
            epochs: 8,
        }
    }
}

impl BestOf {
    pub(crate) fn validate(&self) -> Result<(), ImitateError> {
        let bad = |m: &str| Err(ImitateError::Config(m.to_string()));
        if self.rounds > 0 && self.attempts == 0 {
            return bad("best-of rounds need at least one attempt per task");
        }
        if !(self.noise.is_finite() && self.noise >= 0.0) {
            return bad("the best-of noise must be ≥ 0");
        }
        if !(self.correlation.is_finite() && (0.0..1.0).contains(&self.correlation)) {
            return bad("the best-of noise correlation must lie in [0, 1)");
        }
        if !(self.near_margin.is_finite() && self.near_margin >= 0.0) {
            return bad("the near-collision margin must be ≥ 0");
        }
        if !(self.near_weight.is_finite()
            && self.near_weight >= 0.0
            && self.loop_weight.is_finite()
            && self.loop_weight >= 0.0)
        {
            return bad("the score weights must be ≥ 0");
        }
        if self.rounds > 0 && self.epochs == 0 {
            return bad("best-of rounds need at least one fine-tuning epoch");
        }
        Ok(())
    }
}

/// One attempt's track and what the score reads.
#[derive(Debug, Clone)]
pub struct Attempt {
    /// The goal-view inputs and the executed turns.
    pub track: Track,
    /// How it ended.
    pub outcome: Outcome,
    /// Distance travelled (m).
    pub length: f64,
    /// Steps taken.
    pub steps: usize,
    /// Steps with a lidar hit within the near margin of the robot's disc.
    pub near: usize,
    /// Steps on a cell first entered [`LOOP_GAP`] or more steps before.
    pub loops: usize,
}

/// Index of the attempt to keep: among those that reached the goal, the
/// lowest eq. (15) reward plus the weighted near-collision and loop
/// shares (the first on a tie); `None` when none reached it.
pub fn best_attempt(attempts: &[Attempt], config: &BestOf) -> Option<usize> {
    let reached: Vec<usize> = (0..attempts.len()).filter(|&i| attempts[i].outcome == Outcome::Reached).collect();
    let paths: Vec<(f64, usize)> = reached.iter().map(|&i| (attempts[i].length, attempts[i].steps)).collect();
    let mut best: Option<(usize, f64)> = None;
    for (&i, r) in reached.iter().zip(ftrnav_refine::rewards(&paths)) {
        let a = &attempts[i];
        let n = a.steps.max(1) as f64;
        let score = r + config.near_weight * a.near as f64 / n + config.loop_weight * a.loops as f64 / n;
        if best.is_none_or(|(_, s)| score < s) {
            best = Some((i, score));
        }
    }
    best.map(|(i, _)| i)
}

/// The student with a correlated turn disturbance, recording what it does.
struct Explorer {
    planner: FastPlanner,
    input: InputKind,
    rng: ChaCha8Rng,
    kick: Option<Normal<f32>>,
    correlation: f32,
    drift: f32,
    unblock: f32,
    near_margin: f32,
    row: Vec<f32>,
    track: Track,
    near: usize,
    loops: usize,
    first_visit: std::collections::HashMap<(i32, i32), usize>,
}

impl Controller for Explorer {
    fn name(&self) -> &str {
        "best-of-explorer"
    }

    fn reset(&mut self, setup: &EpisodeSetup<'_>) {
        self.planner.reset(setup);
    }

    fn decide(&mut self, obs: &Observation<'_>) -> Result<Action, ControllerError> {
        encode(self.input, obs, &mut self.row)?;
        let omega = self.planner.predict(&self.row);
        if let Some(k) = &self.kick {
            self.drift = self.correlation * self.drift + k.sample(&mut self.rng);
        }
        let max = obs.profile.max_turn;
        let mut omega = (omega + self.drift).clamp(-max, max);
        if self.unblock > 0.0 && omega.is_finite() {
            omega = obs.unblocked_turn(omega, self.unblock);
        }
        if !omega.is_finite() {
            return Err("the student's output is not finite".into());
        }
        self.track.push(&self.row, omega);
        let here = obs.pose.position();
        let closest = obs.scan.iter().copied().fold(f32::INFINITY, f32::min);
        if closest < obs.profile.radius + self.near_margin {
            self.near += 1;
        }
        let cell = ((here.x / LOOP_CELL).floor() as i32, (here.y / LOOP_CELL).floor() as i32);
        let first = *self.first_visit.entry(cell).or_insert(obs.step);
        if obs.step >= first + LOOP_GAP {
            self.loops += 1;
        }
        Ok(Action { v: obs.speed_by(SpeedLaw::Clearance, omega), omega })
    }
}

/// Every attempt on every task (`tasks.len() × attempts`, task by task),
/// seeded by (`seed`, `round`, task, attempt); the thread count does not
/// change them.
pub fn explore(
    student: &Model,
    config: &BestOf,
    worlds: &[World],
    tasks: &[Task],
    seed: u64,
    round: usize,
) -> Result<Vec<Attempt>, ImitateError> {
    let sigma = config.noise * (1.0 - config.correlation * config.correlation).sqrt();
    let input = student.input();
    let jobs: Vec<(usize, usize)> = (0..tasks.len()).flat_map(|t| (0..config.attempts).map(move |a| (t, a))).collect();
    jobs.par_iter()
        .map(|&(i, a)| {
            let t = &tasks[i];
            let mut explorer = Explorer {
                planner: FastPlanner::new(student, "student"),
                input,
                rng: ChaCha8Rng::seed_from_u64(mix_seed(&[seed, 0xB0F, round as u64, i as u64, a as u64])),
                kick: (sigma > 0.0).then(|| Normal::new(0.0, sigma)).and_then(Result::ok),
                correlation: config.correlation,
                drift: 0.0,
                unblock: student.unblock(),
                near_margin: config.near_margin,
                row: vec![0.0; input.width()],
                track: Track::new(input.width()),
                near: 0,
                loops: 0,
                first_visit: std::collections::HashMap::new(),
            };
            let mut world = worlds[t.world].clone();
            let record = ftrnav_world::run_episode(&mut world, &t.task, &mut explorer, t.seed)
                .map_err(|source| ImitateError::Rollout { task: i, source })?;
            Ok(Attempt {
                track: explorer.track,
                outcome: record.outcome,
                length: f64::from(record.summary.path_length),
                steps: record.summary.steps,
                near: explorer.near,
                loops: explorer.loops,
            })
        })
        .collect()
}

/// The kept track of each task (see [`best_attempt`]) from [`explore`]'s
/// attempts, and the share of all attempts that reached the goal.
pub fn keep_best(attempts: Vec<Attempt>, config: &BestOf) -> (Vec<Track>, f64) {
    let reached = attempts.iter().filter(|a| a.outcome == Outcome::Reached).count();
    let share = reached as f64 / attempts.len().max(1) as f64;
    let mut attempts = attempts;
    let kept = attempts
        .chunks_mut(config.attempts.max(1))
        .filter_map(|task| best_attempt(task, config).map(|i| std::mem::replace(&mut task[i].track, Track::new(0))))
        .collect();
    (kept, share)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn attempt(outcome: Outcome, length: f64, steps: usize, near: usize, loops: usize) -> Attempt {
        Attempt { track: Track::new(1), outcome, length, steps, near, loops }
    }

    #[test]
    fn the_kept_attempt_reached_and_scores_lowest() {
        let c = BestOf::default();
        // Only reaching attempts count; eq. (15) alone prefers 1 (shortest
        // and fewest steps; 2 is a close second) …
        let a = [
            attempt(Outcome::Collision, 1.0, 5, 0, 0),
            attempt(Outcome::Reached, 10.0, 50, 0, 0),
            attempt(Outcome::Reached, 10.5, 52, 0, 0),
            attempt(Outcome::Timeout, 2.0, 150, 0, 0),
            attempt(Outcome::Reached, 20.0, 100, 0, 0),
        ];
        assert_eq!(best_attempt(&a, &c), Some(1));
        // … until it grazes walls on most of its steps or loops.
        let mut grazing = a.clone();
        grazing[1].near = 40;
        assert_eq!(best_attempt(&grazing, &c), Some(2));
        let mut looping = a.clone();
        looping[1].loops = 45;
        assert_eq!(best_attempt(&looping, &c), Some(2));
        // Without the weights, eq. (15) alone again.
        let plain = BestOf { near_weight: 0.0, loop_weight: 0.0, ..c.clone() };
        assert_eq!(best_attempt(&grazing, &plain), Some(1));
        assert_eq!(best_attempt(&a[..1], &c), None);
        assert_eq!(best_attempt(&[], &c), None);
    }

    #[test]
    fn keep_best_takes_one_per_task_of_those_reached() {
        let c = BestOf { attempts: 2, ..BestOf::default() };
        let mut a = vec![
            attempt(Outcome::Reached, 10.0, 50, 0, 0),
            attempt(Outcome::Reached, 9.0, 45, 0, 0),
            attempt(Outcome::Collision, 3.0, 9, 0, 0),
            attempt(Outcome::Timeout, 3.0, 150, 0, 0),
            attempt(Outcome::Collision, 3.0, 9, 0, 0),
            attempt(Outcome::Reached, 20.0, 90, 0, 0),
        ];
        a[1].track = Track::from_rows(1, vec![0.5], vec![0.25]).unwrap();
        let (kept, share) = keep_best(a, &c);
        assert_eq!(kept.len(), 2);
        assert_eq!(kept[0].omega, vec![0.25]);
        assert_eq!(share, 0.5);
    }

    #[test]
    fn bad_settings_are_refused() {
        let ok = BestOf { rounds: 1, ..BestOf::default() };
        ok.validate().unwrap();
        for bad in [
            BestOf { attempts: 0, ..ok.clone() },
            BestOf { correlation: 1.0, ..ok.clone() },
            BestOf { noise: f32::NAN, ..ok.clone() },
            BestOf { near_weight: -1.0, ..ok.clone() },
            BestOf { epochs: 0, ..ok.clone() },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }
}
