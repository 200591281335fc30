//! Many episodes stepped together, for reinforcement learning: the engine
//! of the Python module's vector environment (`gym.make_vec("ftrnav/Nav-v0",
//! num_envs=N)`).
//!
//! [`VectorEnv`] holds `N` sub-environments over a pool of maps. One
//! [`VectorEnv::step`] takes one action per sub-environment and advances
//! all of them in parallel (the calling thread and a pool of helper threads
//! each step a fixed block of groups of four, and take what is left of
//! the others' blocks, see `share`), writing observations, rewards and the
//! episode ends into flat arrays. A sub-environment whose episode ended
//! is reset on the *next* step (Gymnasium's `NEXT_STEP` autoreset): that
//! step ignores its action and returns the new episode's first
//! observation with reward 0, neither terminated nor truncated.
//!
//! Every random choice of sub-environment `i` (its map, its task, the
//! lidar noise) comes from its own generator, seeded by `(seed, i)` at
//! [`VectorEnv::reset`], so results depend on neither the thread count
//! nor the order in which sub-environments are stepped.
//!
//! ```
//! use ftrnav_world::vector::{ActionKind, ObservationKind, RewardWeights, StepOutput, VectorEnv, VectorSettings};
//!
//! let map = ftrnav_map::load_named("empty", None).unwrap();
//! let settings = VectorSettings { observation: ObservationKind::Features, action: ActionKind::Omega, reward: RewardWeights::default() };
//! let mut env = VectorEnv::new(vec![map], 4, settings).unwrap();
//! let mut obs = vec![0.0; 4 * env.observation_len()];
//! env.reset(7, &mut obs).unwrap();
//! let mut out = StepOutput::new(4, env.observation_len());
//! env.step(&[0.0; 4], &mut out).unwrap();
//! assert!(out.rewards.iter().all(|r| r.is_finite()));
//! ```

use ftrnav_geom::wrap_angle;
use ftrnav_map::{Map, Sampler, StartGoal, mix_seed};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Mutex;

use crate::{Action, EngineError, Episode, Outcome, World};

/// What a sub-environment observes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObservationKind {
    /// The paper's seven features `[d_L, d_LM, d_M, d_RM, d_R, angle, r_GR]`.
    Features,
    /// The whole scan (rightmost beam first), then the goal's distance and
    /// its bearing in the robot frame.
    Scan,
}

/// What a sub-environment's action is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActionKind {
    /// The turn ω (rad/step); the speed follows eq. (9) from the reading in
    /// the new heading, as for the LSTM planner.
    Omega,
    /// `(v, ω)`.
    VOmega,
}

impl ActionKind {
    /// Numbers per action.
    pub fn numbers(self) -> usize {
        match self {
            ActionKind::Omega => 1,
            ActionKind::VOmega => 2,
        }
    }
}

/// The reward of one step: `progress · (d_before − d_after) − step_cost`,
/// plus `success` on reaching the goal and `collision` (a negative number)
/// on a collision; `d` is the distance to the goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardWeights {
    /// Per metre gained toward the goal.
    pub progress: f32,
    /// Subtracted every step.
    pub step_cost: f32,
    /// Added when the goal is reached.
    pub success: f32,
    /// Added on a collision.
    pub collision: f32,
}

impl Default for RewardWeights {
    /// The single Gymnasium environment's defaults: 1, 0.01, 10, −10.
    fn default() -> Self {
        RewardWeights { progress: 1.0, step_cost: 0.01, success: 10.0, collision: -10.0 }
    }
}

/// How the sub-environments observe, act and are rewarded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VectorSettings {
    /// The observation.
    pub observation: ObservationKind,
    /// The action.
    pub action: ActionKind,
    /// The reward.
    pub reward: RewardWeights,
}

/// What one [`VectorEnv::step`] gives, one entry (or one row of
/// `observations`) per sub-environment.
#[derive(Debug, Clone, PartialEq)]
pub struct StepOutput {
    /// `N × observation_len`, row-major.
    pub observations: Vec<f32>,
    /// Rewards.
    pub rewards: Vec<f32>,
    /// The episode ended by reaching the goal or colliding.
    pub terminated: Vec<bool>,
    /// The episode ran out of steps.
    pub truncated: Vec<bool>,
    /// This step reset the sub-environment (its action was ignored).
    pub reset: Vec<bool>,
    /// How the episode ended this step, if it did.
    pub outcome: Vec<Option<Outcome>>,
}

impl StepOutput {
    /// Buffers for `envs` sub-environments of `observation_len` numbers each.
    pub fn new(envs: usize, observation_len: usize) -> StepOutput {
        StepOutput {
            observations: vec![0.0; envs * observation_len],
            rewards: vec![0.0; envs],
            terminated: vec![false; envs],
            truncated: vec![false; envs],
            reset: vec![false; envs],
            outcome: vec![None; envs],
        }
    }
}

/// One map of the pool and its built world (whose scene the task sampler
/// also uses).
struct PoolMap {
    map: Map,
    world: World,
}

/// One sub-environment.
struct Slot {
    /// The pool index of the map `world` is a copy of.
    map: usize,
    world: World,
    episode: Option<Episode>,
    rng: ChaCha8Rng,
}

/// What one sub-environment's step gives besides its observation row.
#[derive(Debug, Clone, Copy)]
struct SlotStep {
    reward: f32,
    outcome: Option<Outcome>,
    reset: bool,
}

/// `N` sub-environments over a pool of maps (see the module docs).
pub struct VectorEnv {
    pool: Vec<PoolMap>,
    settings: VectorSettings,
    slots: Vec<Slot>,
    beams: usize,
    /// The threads that step sub-environments beside the caller's: one
    /// fewer than the rayon pool's at construction (none on one thread).
    helpers: Option<rayon::ThreadPool>,
}

impl VectorEnv {
    /// `envs` sub-environments whose episodes run on `maps` (each reset
    /// picks one uniformly). Every map must have the same lidar beam count.
    ///
    /// Errors: no maps, no sub-environments, a map that cannot be built, or
    /// maps with different beam counts.
    pub fn new(maps: Vec<Map>, envs: usize, settings: VectorSettings) -> Result<VectorEnv, EngineError> {
        let bad = EngineError::Vector;
        if maps.is_empty() {
            return Err(bad("give at least one map".into()));
        }
        if envs == 0 {
            return Err(bad("num_envs must be at least 1".into()));
        }
        let mut pool = Vec::with_capacity(maps.len());
        for map in maps {
            let world = World::new(&map)?;
            pool.push(PoolMap { map, world });
        }
        let beams = pool[0].world.lidar().beam_count();
        if let Some(p) = pool.iter().find(|p| p.world.lidar().beam_count() != beams) {
            return Err(bad(format!(
                "map {}: its lidar has {} beams, the first map's {beams}",
                p.map.name,
                p.world.lidar().beam_count()
            )));
        }
        let slots = (0..envs)
            .map(|_| Slot { map: 0, world: pool[0].world.clone(), episode: None, rng: ChaCha8Rng::seed_from_u64(0) })
            .collect();
        let helpers = match rayon::current_num_threads() {
            1 => None,
            n => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n - 1)
                    .thread_name(|i| format!("ftrnav-vector-{i}"))
                    .build()
                    .map_err(|e| bad(format!("cannot start the stepping threads: {e}")))?,
            ),
        };
        Ok(VectorEnv { pool, settings, slots, beams, helpers })
    }

    /// Sub-environments.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Always false: there is at least one sub-environment.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Numbers per observation: 7, or beams + 2.
    pub fn observation_len(&self) -> usize {
        match self.settings.observation {
            ObservationKind::Features => 7,
            ObservationKind::Scan => self.beams + 2,
        }
    }

    /// Numbers per action: 1 (ω) or 2 (v, ω).
    pub fn action_len(&self) -> usize {
        self.settings.action.numbers()
    }

    /// The settings.
    pub fn settings(&self) -> VectorSettings {
        self.settings
    }

    /// Starts a new episode in every sub-environment, each from its own
    /// generator seeded by `(seed, i)`, and writes the first observations
    /// into `observations` (`N × observation_len`).
    pub fn reset(&mut self, seed: u64, observations: &mut [f32]) -> Result<(), EngineError> {
        let d = self.observation_len();
        assert_eq!(observations.len(), self.len() * d, "observations buffer");
        let (pool, settings) = (&self.pool, self.settings);
        let items: Vec<_> = self.slots.chunks_mut(SHARE).zip(observations.chunks_mut(SHARE * d)).enumerate().collect();
        share(self.helpers.as_ref(), items, |(c, (slots, rows))| {
            for (j, (slot, row)) in slots.iter_mut().zip(rows.chunks_mut(d)).enumerate() {
                let i = c * SHARE + j;
                slot.rng = ChaCha8Rng::seed_from_u64(mix_seed(&[seed, i as u64]));
                slot.restart(pool)?;
                slot.observe(settings.observation, row);
            }
            Ok(())
        })
        .into_iter()
        .collect()
    }

    /// One step of every sub-environment: `actions` holds `N ×
    /// action_len` numbers (ω, or v and ω). A sub-environment whose episode
    /// ended on the last step is reset instead (see the module docs).
    ///
    /// Errors: a step before [`VectorEnv::reset`], a non-finite action, or a
    /// map on which no task can be drawn.
    pub fn step(&mut self, actions: &[f32], out: &mut StepOutput) -> Result<(), EngineError> {
        let (d, a) = (self.observation_len(), self.action_len());
        assert_eq!(actions.len(), self.len() * a, "actions buffer");
        assert_eq!(out.observations.len(), self.len() * d, "observations buffer");
        // Checked before anything moves, so a bad action leaves every
        // sub-environment where it was.
        if let Some(k) = actions.iter().position(|v| !v.is_finite()) {
            return Err(EngineError::Vector(format!(
                "sub-environment {}: action {} is not a finite number",
                k / a,
                actions[k]
            )));
        }
        let (pool, settings) = (&self.pool, self.settings);
        let items: Vec<_> = self
            .slots
            .chunks_mut(SHARE)
            .zip(out.observations.chunks_mut(SHARE * d))
            .zip(actions.chunks(SHARE * a))
            .collect();
        let chunks = share(self.helpers.as_ref(), items, |((slots, rows), actions)| {
            slots
                .iter_mut()
                .zip(rows.chunks_mut(d))
                .zip(actions.chunks(a))
                .map(|((slot, row), action)| slot.step(pool, settings, action, row))
                .collect::<Result<Vec<SlotStep>, _>>()
        });
        let mut steps = Vec::with_capacity(self.slots.len());
        for chunk in chunks {
            steps.extend(chunk?);
        }
        for (i, s) in steps.into_iter().enumerate() {
            out.rewards[i] = s.reward;
            out.reset[i] = s.reset;
            out.outcome[i] = s.outcome;
            out.terminated[i] = matches!(s.outcome, Some(Outcome::Reached | Outcome::Collision));
            out.truncated[i] = s.outcome == Some(Outcome::Timeout);
        }
        Ok(())
    }

    /// Each sub-environment's current map (pool index) and task (none
    /// before the first reset).
    pub fn tasks(&self) -> Vec<(usize, Option<StartGoal>)> {
        self.slots.iter().map(|s| (s.map, s.episode.as_ref().map(|e| e.task().clone()))).collect()
    }
}

/// Sub-environments per item of [`share`].
const SHARE: usize = 4;

/// Up to this many sub-environments (counted as items × [`SHARE`]) the
/// caller steps alone: all of them take less time than waking a helper
/// thread.
const ALONE: usize = 8;

/// `f` of every item, in order, the items shared between the calling
/// thread and the `helpers`. A rayon call from a thread outside the pool
/// (Python's, in the vector environment) would hand all the work to the
/// pool and sleep until it is done, and a pool thread asleep since the
/// last step takes microseconds to wake; here the caller works from the
/// first instant, and the helpers are one thread fewer than the pool's,
/// so that no thread waits for a core.
///
/// Each of the `w` workers (the caller first) owns a contiguous block of
/// the items, the same on every call: it runs its own block from the
/// front, then takes what is left of the others' blocks from their backs.
/// So a sub-environment is stepped by the same thread from one step to
/// the next, and its world stays in that core's caches (taking the next
/// free item instead made each item slower when both threads ran, the
/// worlds moving between the cores). A helper that wakes late takes
/// fewer items. Which thread runs an item does not change its result.
fn share<T: Send, R: Send>(helpers: Option<&rayon::ThreadPool>, items: Vec<T>, f: impl Fn(T) -> R + Sync) -> Vec<R> {
    let cells: Vec<Mutex<Option<T>>> = items.into_iter().map(|t| Mutex::new(Some(t))).collect();
    let results: Vec<Mutex<Option<R>>> = cells.iter().map(|_| Mutex::new(None)).collect();
    let n = cells.len();
    // Runs item `k` unless another worker took it first.
    let run = |k: usize| -> bool {
        let Some(item) = cells[k].lock().expect("an item's cell").take() else { return false };
        let r = f(item);
        *results[k].lock().expect("a result is written once") = Some(r);
        true
    };
    // Owners go forward and thieves backward, each stopping at the first
    // item already taken: the owner's items are a prefix of its block, the
    // thieves' a suffix, so between them every item runs once.
    let work = |w: usize, workers: usize| {
        let block = |b: usize| (b * n / workers)..((b + 1) * n / workers);
        for k in block(w) {
            if !run(k) {
                break;
            }
        }
        for b in (1..workers).map(|d| (w + d) % workers) {
            for k in block(b).rev() {
                if !run(k) {
                    break;
                }
            }
        }
    };
    match helpers {
        Some(pool) if n * SHARE > ALONE => pool.in_place_scope(|s| {
            let workers = 1 + pool.current_num_threads().min(n - 1);
            for w in 1..workers {
                let work = &work;
                s.spawn(move |_| work(w, workers));
            }
            work(0, workers);
        }),
        _ => work(0, 1),
    }
    results.into_iter().map(|r| r.into_inner().expect("a result is written once").expect("every item ran")).collect()
}

impl Slot {
    /// A new episode: a map from the pool and a free task on it.
    fn restart(&mut self, pool: &[PoolMap]) -> Result<(), EngineError> {
        let k = self.rng.random_range(0..pool.len());
        let p = &pool[k];
        if k != self.map {
            self.world = p.world.clone();
            self.map = k;
        }
        let sampler = Sampler::for_map(&p.map, 1, 0);
        let task_seed: u64 = self.rng.random();
        let task = sampler.sample_in(&p.map, p.world.scene(), self.world.profile(), task_seed)?.remove(0);
        self.episode = Some(Episode::start(&mut self.world, &task, self.rng.random(), "vector")?.unrecorded());
        Ok(())
    }

    fn step(
        &mut self,
        pool: &[PoolMap],
        settings: VectorSettings,
        action: &[f32],
        row: &mut [f32],
    ) -> Result<SlotStep, EngineError> {
        let Some(episode) = &self.episode else {
            return Err(EngineError::Vector("call reset() before step()".into()));
        };
        // The episode ended on the last step: this step starts the next.
        if episode.outcome().is_some() {
            self.restart(pool)?;
            self.observe(settings.observation, row);
            return Ok(SlotStep { reward: 0.0, outcome: None, reset: true });
        }
        let episode = self.episode.as_mut().expect("checked above");
        let obs = episode.observation();
        let command = match settings.action {
            ActionKind::Omega => Action { v: obs.speed_for(action[0]), omega: action[0] },
            ActionKind::VOmega => Action { v: action[0], omega: action[1] },
        };
        let goal = obs.goal;
        let before = (goal - obs.pose.position()).length();
        episode.apply(&mut self.world, command, 0)?;
        let after = (goal - episode.pose().position()).length();
        let w = settings.reward;
        let outcome = episode.outcome();
        let reward = w.progress * (before - after) - w.step_cost
            + match outcome {
                Some(Outcome::Reached) => w.success,
                Some(Outcome::Collision) => w.collision,
                _ => 0.0,
            };
        self.observe(settings.observation, row);
        Ok(SlotStep { reward, outcome, reset: false })
    }

    /// Writes the current observation into `row`.
    fn observe(&self, kind: ObservationKind, row: &mut [f32]) {
        let obs = self.episode.as_ref().expect("an episode has started").observation();
        match kind {
            ObservationKind::Features => row.copy_from_slice(&obs.features.to_array()),
            ObservationKind::Scan => {
                let n = obs.scan.len();
                row[..n].copy_from_slice(obs.scan);
                let to_goal = obs.goal - obs.pose.position();
                row[n] = to_goal.length();
                row[n + 1] = wrap_angle(to_goal.y.atan2(to_goal.x) - obs.pose.theta);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every item runs exactly once and the results come back in order,
    /// for any number of items and helpers, also when one worker's block
    /// is slow and the others take most of it from its back (or when the
    /// caller's own items are slow and the helpers take them).
    #[test]
    fn share_runs_every_item_once_in_order() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        for threads in [1, 2, 3, 5] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            for n in [1, 2, 3, 4, 7, 16, 33] {
                for slow in [None, Some(0), Some(n - 1)] {
                    let runs: Vec<AtomicUsize> = (0..n).map(|_| AtomicUsize::new(0)).collect();
                    let out = share(Some(&pool), (0..n).collect(), |i: usize| {
                        runs[i].fetch_add(1, Ordering::Relaxed);
                        // The slow item's block: a worker stuck there leaves
                        // the rest of its block to the others.
                        if slow.is_some_and(|s| i.abs_diff(s) <= n / 4) {
                            std::thread::sleep(std::time::Duration::from_micros(200));
                        }
                        3 * i + 1
                    });
                    assert_eq!(out, (0..n).map(|i| 3 * i + 1).collect::<Vec<_>>(), "{threads} threads, {n} items");
                    assert!(runs.iter().all(|r| r.load(Ordering::Relaxed) == 1), "{threads} threads, {n} items");
                }
            }
        }
    }

    fn env(n: usize) -> VectorEnv {
        let maps = ["home", "empty"].map(|m| ftrnav_map::load_named(m, None).unwrap()).to_vec();
        let settings = VectorSettings {
            observation: ObservationKind::Scan,
            action: ActionKind::Omega,
            reward: RewardWeights::default(),
        };
        VectorEnv::new(maps, n, settings).unwrap()
    }

    /// Observations and rewards of 300 steps, on a pool of `threads`.
    fn run(threads: usize) -> (Vec<f32>, Vec<f32>, usize) {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut e = env(24);
            let mut obs = vec![0.0; 24 * e.observation_len()];
            e.reset(9, &mut obs).unwrap();
            let mut out = StepOutput::new(24, e.observation_len());
            let (mut rewards, mut resets) = (Vec::new(), 0);
            for t in 0..300 {
                let actions: Vec<f32> = (0..24).map(|i| ((t * 7 + i * 13) % 11) as f32 * 0.2 - 1.0).collect();
                e.step(&actions, &mut out).unwrap();
                rewards.extend(&out.rewards);
                obs.extend(&out.observations);
                resets += out.reset.iter().filter(|r| **r).count();
                for i in 0..24 {
                    // NEXT_STEP: a reset step has reward 0 and no end.
                    if out.reset[i] {
                        assert_eq!((out.rewards[i], out.terminated[i], out.truncated[i]), (0.0, false, false));
                    }
                    assert_eq!(out.terminated[i] || out.truncated[i], out.outcome[i].is_some());
                }
            }
            (obs, rewards, resets)
        })
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count_and_episodes_restart() {
        // One thread steps alone; two and three share the steps between
        // the caller and one or two helpers.
        let (one, two, three) = (run(1), run(2), run(3));
        assert_eq!(one, two);
        assert_eq!(one, three);
        assert!(one.2 > 20, "300 steps of 24 envs should restart many episodes, got {}", one.2);
    }

    #[test]
    fn a_non_finite_action_is_refused_before_anything_moves() {
        let mut e = env(3);
        let mut obs = vec![0.0; 3 * e.observation_len()];
        e.reset(1, &mut obs).unwrap();
        let before: Vec<_> = e.slots.iter().map(|s| s.episode.as_ref().unwrap().pose()).collect();
        let mut out = StepOutput::new(3, e.observation_len());
        let err = e.step(&[0.1, f32::NAN, 0.0], &mut out).unwrap_err().to_string();
        assert!(err.contains("sub-environment 1") && err.contains("NaN"), "{err}");
        let after: Vec<_> = e.slots.iter().map(|s| s.episode.as_ref().unwrap().pose()).collect();
        assert_eq!(before, after);
        let mut fresh = env(3);
        assert!(fresh.step(&[0.0; 3], &mut out).unwrap_err().to_string().contains("reset"));
        assert!(VectorEnv::new(Vec::new(), 3, fresh.settings()).is_err());
    }
}
