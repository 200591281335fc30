//! One refinement iteration (§5.4): exploring rollouts on the learning
//! maps, eq. (15) path selection, FL sequences, mirroring, fine-tuning and
//! the success test.

use std::time::Instant;

use ftrnav_data::{CollectConfig, Dataset, DatasetInfo, Sequence, SequenceMeta, Split, collect};
use ftrnav_lstm::{EpochReport, FastPlanner, FineTuneConfig, Model, fine_tune};
use ftrnav_map::mix_seed;
use ftrnav_map::{Map, Sampler, StartGoal};
use ftrnav_world::{EpisodeRecord, Job, Outcome, SuccessStats, World, lockstep_lanes, run_groups};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::explore::{EXPLORER_NAME, LockstepExplorer};
use crate::score::{best_path, rewards};
use crate::{CurvePoint, Observer, RefineConfig, RefineError, RefineMaps};

// Sub-seed tags: every random choice is `mix_seed(&[seed, TAG, …])` (or,
// for the roulette, `mix_seed(&[seed, iteration, pair, attempt])`), so an
// iteration's randomness depends only on (seed, iteration).
const TAG_PAIRS: u64 = 0x5041_4952; // "PAIR"
const TAG_NOISE: u64 = 0x4e4f_4953; // "NOIS"
const TAG_FL_POOL: u64 = 0x464c_504f; // "FLPO"
const TAG_FL_PICK: u64 = 0x464c_504b; // "FLPK"
const TAG_TUNE: u64 = 0x5455_4e45; // "TUNE"

/// Which learning map a pair is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LearningMap {
    /// The discrete, dense map (Fig. 15(a)).
    Dense,
    /// The mixed map (Fig. 15(b)).
    Mixed,
}

/// One start–goal pair of an iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct PairTask {
    /// Index within the iteration: dense pairs first, then mixed.
    pub index: usize,
    /// The map it is on.
    pub map: LearningMap,
    /// Start and goal.
    pub task: StartGoal,
}

/// The path kept for a pair: the minimum-r path of eq. (15).
#[derive(Debug, Clone)]
pub struct ChosenPath {
    /// The pair.
    pub pair: PairTask,
    /// Its attempt index (the roulette seed is
    /// `mix_seed(&[seed, iteration, pair, attempt])`).
    pub attempt: usize,
    /// Its eq. (15) reward among the pair's successful paths.
    pub reward: f64,
    /// The episode, as executed.
    pub record: EpisodeRecord,
}

/// What the rollouts found for one pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairSummary {
    /// Index within the iteration.
    pub pair: usize,
    /// The learning map.
    pub map: LearningMap,
    /// Start `[x, y, θ]` (m, m, rad).
    pub start: [f32; 3],
    /// Goal `[x, y]` (m).
    pub goal: [f32; 2],
    /// Rollouts run for it.
    pub attempts: usize,
    /// Reachable paths found (at most the number wanted).
    pub paths: usize,
    /// Attempt index of the chosen path, if any.
    pub chosen_attempt: Option<usize>,
    /// Its length (m).
    pub chosen_length: Option<f32>,
    /// Its steps.
    pub chosen_steps: Option<usize>,
    /// Shortest reachable path found (m).
    pub shortest: Option<f32>,
    /// Longest reachable path found (m).
    pub longest: Option<f32>,
}

/// The rollouts of one iteration.
#[derive(Debug, Clone)]
pub struct Rollouts {
    /// Episodes run.
    pub episodes: usize,
    /// Per pair, in pair order.
    pub pairs: Vec<PairSummary>,
    /// The chosen paths, in pair order (pairs with no success have none).
    pub chosen: Vec<ChosenPath>,
}

/// Progress of the rollouts, reported after every parallel wave.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RolloutProgress {
    /// Pairs finished (enough paths, or the attempt cap reached).
    pub pairs_done: usize,
    /// Pairs in the iteration.
    pub pairs: usize,
    /// Episodes run so far.
    pub episodes: usize,
    /// The most episodes the iteration may run (pairs × attempt cap).
    pub max_episodes: usize,
}

/// Everything an iteration produced.
#[derive(Debug, Clone)]
pub struct IterationOutput {
    /// The fine-tuned model.
    pub model: Model,
    /// Its curve point.
    pub point: CurvePoint,
    /// The rollouts.
    pub rollouts: Rollouts,
    /// Indices into the FL pool of the FL sequences used.
    pub fl_picked: Vec<usize>,
}

/// The refinement's fixed context: settings, worlds, the FL pool and the
/// test pairs. Building it collects the FL pool once (seeded).
pub struct Refiner {
    config: RefineConfig,
    maps: RefineMaps,
    /// `[dense, mixed]`.
    worlds: Vec<World>,
    /// The test scenario's world, then one per extra validation map.
    test_world: Vec<World>,
    /// `(world, task)`: the test scenario's first `test_pairs`, then every
    /// task of each extra validation map.
    test_tasks: Vec<(usize, StartGoal)>,
    fl_pool: Vec<Sequence>,
}

impl std::fmt::Debug for Refiner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Refiner").field("config", &self.config).finish_non_exhaustive()
    }
}

impl Refiner {
    /// Checks `config`, builds the worlds and collects the FL pool.
    pub fn new(config: RefineConfig, maps: RefineMaps) -> Result<Refiner, RefineError> {
        config.validate()?;
        let worlds = vec![World::new(&maps.dense)?, World::new(&maps.mixed)?];
        let mut test_world = vec![World::new(&maps.test)?];
        let test_tasks = maps.test.pairs(&maps.test.robot_profile())?;
        if test_tasks.len() < config.test_pairs {
            return Err(RefineError::Config(format!(
                "the test map {} has {} start–goal pairs, {} asked",
                maps.test.name,
                test_tasks.len(),
                config.test_pairs
            )));
        }
        let mut test_tasks: Vec<(usize, StartGoal)> =
            test_tasks.into_iter().take(config.test_pairs).map(|t| (0, t)).collect();
        for m in &maps.validation {
            test_world.push(World::new(m)?);
            let w = test_world.len() - 1;
            test_tasks.extend(m.pairs(&m.robot_profile())?.into_iter().map(|t| (w, t)));
        }
        let fl_pool = if config.fl_sequences == 0 {
            Vec::new()
        } else {
            if maps.fl.is_empty() {
                return Err(RefineError::Config("FL sequences asked but no FL maps given".into()));
            }
            let cc = CollectConfig {
                episodes: config.fl_pool,
                test_episodes: 0,
                seed: mix_seed(&[config.seed, TAG_FL_POOL]),
                mirror: false,
                ..CollectConfig::default()
            };
            let makers = cc
                .controllers
                .iter()
                .map(|n| {
                    ftrnav_fuzzy::by_name(n).ok_or_else(|| RefineError::Config(format!("unknown FL variant `{n}`")))
                })
                .collect::<Result<Vec<_>, _>>()?;
            collect(&maps.fl, &cc, &makers, &mut |_| {})?.sequences
        };
        Ok(Refiner { config, maps, worlds, test_world, test_tasks, fl_pool })
    }

    /// The settings.
    pub fn config(&self) -> &RefineConfig {
        &self.config
    }

    /// The maps.
    pub fn maps(&self) -> &RefineMaps {
        &self.maps
    }

    /// The map a pair is on.
    pub fn map(&self, which: LearningMap) -> &Map {
        match which {
            LearningMap::Dense => &self.maps.dense,
            LearningMap::Mixed => &self.maps.mixed,
        }
    }

    /// The FL episodes each iteration draws from.
    pub fn fl_pool(&self) -> &[Sequence] {
        &self.fl_pool
    }

    /// Changes the number of rounds (the only setting a resumed run may
    /// change; see [`RefineConfig::compatible_with`]).
    pub(crate) fn set_rounds(&mut self, rounds: usize) {
        self.config.rounds = rounds;
    }

    /// The start–goal pairs of iteration `i`: `dense_pairs` on the dense
    /// map then `mixed_pairs` on the mixed one, drawn with each map's
    /// `[sampler]` rules (separation, clearance, heading) from a seed of
    /// (seed, iteration, map).
    pub fn pairs(&self, iteration: usize) -> Result<Vec<PairTask>, RefineError> {
        let mut out = Vec::new();
        for (k, (which, count)) in
            [(LearningMap::Dense, self.config.dense_pairs), (LearningMap::Mixed, self.config.mixed_pairs)]
                .into_iter()
                .enumerate()
        {
            if count == 0 {
                continue;
            }
            let map = self.map(which);
            let seed = mix_seed(&[self.config.seed, TAG_PAIRS, iteration as u64, k as u64]);
            let template = map.sampler.clone().unwrap_or_else(|| Sampler::new(0, 0));
            let sampler = Sampler { count, seed, ..template };
            for task in sampler.sample(map, &map.robot_profile(), seed)? {
                out.push(PairTask { index: out.len(), map: which, task });
            }
        }
        Ok(out)
    }

    /// Rolls the exploring planner out on every pair of iteration `i` until
    /// each has `paths_per_pair` reachable paths (≤ `max_steps`, outcome
    /// reached) or `attempts_per_pair` rollouts, and keeps each pair's
    /// minimum-r path (eq. 15; first on ties).
    ///
    /// Attempt `a` of pair `p` explores with the roulette seed
    /// `mix_seed(&[seed, i, p, a])`, and a pair's paths are the first
    /// successes in attempt order, so the result does not depend on how
    /// the attempts are spread over waves or threads. Waves run in parallel
    /// through [`run_batch`](ftrnav_world::run_batch).
    pub fn rollouts(
        &self,
        model: &Model,
        iteration: usize,
        progress: &mut dyn FnMut(RolloutProgress),
    ) -> Result<Rollouts, RefineError> {
        let c = &self.config;
        let (_, e) = c.schedule(iteration);
        let pairs = self.pairs(iteration)?;
        struct Pair {
            tried: usize,
            found: Vec<(usize, EpisodeRecord)>,
        }
        let mut state: Vec<Pair> = pairs.iter().map(|_| Pair { tried: 0, found: Vec::new() }).collect();
        let done = |p: &Pair| p.found.len() >= c.paths_per_pair || p.tried >= c.attempts_per_pair;
        let max_episodes = pairs.len() * c.attempts_per_pair;
        let mut episodes = 0;
        loop {
            let mut jobs = Vec::new();
            let mut keys = Vec::new();
            for (p, s) in state.iter_mut().enumerate() {
                if done(s) {
                    continue;
                }
                // Enough attempts for the missing paths at the success
                // rate seen so far (all of them unless something succeeded).
                let need = c.paths_per_pair - s.found.len();
                let n = if s.found.is_empty() && s.tried > 0 {
                    c.attempts_per_pair
                } else if s.tried == 0 {
                    need
                } else {
                    (need * s.tried).div_ceil(s.found.len())
                };
                let n = n.clamp(1, c.attempts_per_pair - s.tried);
                for a in s.tried..s.tried + n {
                    jobs.push(Job {
                        world: if pairs[p].map == LearningMap::Dense { 0 } else { 1 },
                        task: pairs[p].task.clone(),
                        seed: mix_seed(&[c.seed, TAG_NOISE, iteration as u64, p as u64, a as u64]),
                        tag: keys.len(),
                    });
                    keys.push((p, a));
                }
                s.tried += n;
            }
            if jobs.is_empty() {
                break;
            }
            // In lockstep groups; lane i explores as `ExploringPlanner`
            // with its episode's seed would.
            let results = run_groups(&self.worlds, &jobs, lockstep_lanes(jobs.len()), |group| {
                let seeds: Vec<u64> = group
                    .iter()
                    .map(|job| {
                        let (p, a) = keys[job.tag];
                        mix_seed(&[c.seed, iteration as u64, p as u64, a as u64])
                    })
                    .collect();
                Box::new(LockstepExplorer::new(model, e, c.epsilon, &seeds))
            });
            episodes += jobs.len();
            for (job, res) in jobs.iter().zip(results) {
                let rec = res?;
                let (p, a) = keys[job.tag];
                let s = &mut state[p];
                if rec.outcome == Outcome::Reached && rec.steps.len() <= c.max_steps && s.found.len() < c.paths_per_pair
                {
                    s.found.push((a, rec));
                }
            }
            progress(RolloutProgress {
                pairs_done: state.iter().filter(|s| done(s)).count(),
                pairs: pairs.len(),
                episodes,
                max_episodes,
            });
        }
        let mut summaries = Vec::new();
        let mut chosen = Vec::new();
        for (pair, mut s) in pairs.into_iter().zip(state) {
            let scored: Vec<(f64, usize)> =
                s.found.iter().map(|(_, r)| (f64::from(r.summary.path_length), r.summary.steps)).collect();
            let lengths = s.found.iter().map(|(_, r)| r.summary.path_length);
            let mut summary = PairSummary {
                pair: pair.index,
                map: pair.map,
                start: [pair.task.start.x, pair.task.start.y, pair.task.start.theta],
                goal: pair.task.goal,
                attempts: s.tried,
                paths: s.found.len(),
                chosen_attempt: None,
                chosen_length: None,
                chosen_steps: None,
                shortest: lengths.clone().reduce(f32::min),
                longest: lengths.reduce(f32::max),
            };
            if let Some(b) = best_path(&scored) {
                let reward = rewards(&scored)[b];
                let (attempt, record) = s.found.swap_remove(b);
                summary.chosen_attempt = Some(attempt);
                summary.chosen_length = Some(record.summary.path_length);
                summary.chosen_steps = Some(record.summary.steps);
                chosen.push(ChosenPath { pair, attempt, reward, record });
            }
            summaries.push(summary);
        }
        Ok(Rollouts { episodes, pairs: summaries, chosen })
    }

    /// Indices into the FL pool of iteration `i`'s FL sequences: a seeded
    /// sample without replacement.
    pub fn fl_pick(&self, iteration: usize) -> Vec<usize> {
        if self.config.fl_sequences == 0 || self.fl_pool.is_empty() {
            return Vec::new();
        }
        let mut rng = ChaCha8Rng::seed_from_u64(mix_seed(&[self.config.seed, TAG_FL_PICK, iteration as u64]));
        let n = self.config.fl_sequences.min(self.fl_pool.len());
        rand::seq::index::sample(&mut rng, self.fl_pool.len(), n).into_vec()
    }

    /// The training set of an iteration: every chosen path (inputs = the
    /// seven features, target = the executed ω), then the FL sequences,
    /// each followed by its mirror image when `mirror` is set.
    pub fn training_set(&self, chosen: &[ChosenPath], fl_picked: &[usize]) -> Vec<Sequence> {
        let paths = chosen.iter().map(|c| {
            let r = &c.record;
            Sequence {
                meta: SequenceMeta {
                    episode: c.pair.index as u32,
                    map: r.map.clone(),
                    controller: EXPLORER_NAME.into(),
                    seed: r.seed,
                    start: r.task.start,
                    goal: r.task.goal,
                    mirrored: false,
                    split: Split::Train,
                    outcome: r.outcome,
                },
                inputs: r.steps.iter().map(|s| s.features.to_array()).collect(),
                omega: r.steps.iter().map(|s| s.action.omega).collect(),
            }
        });
        let fl = fl_picked.iter().map(|&k| self.fl_pool[k].clone());
        let mut out = Vec::new();
        for s in paths.chain(fl) {
            let m = self.config.mirror.then(|| s.mirrored());
            out.push(s);
            out.extend(m);
        }
        out
    }

    /// The success test (§4.4) of `model` on the test scenario (and the
    /// extra validation maps, pooled): each task once with the plain
    /// planner (no exploration), sensor-noise seed = the task's index, as
    /// `ftrnav pretrain` measures it.
    pub fn evaluate(&self, model: &Model) -> Result<SuccessStats, RefineError> {
        success_rate_on(&self.test_world, &self.test_tasks, model)
    }

    /// Runs iteration `i` (from 1) on `model`: rollouts, training set,
    /// fine-tuning (seed `mix_seed(&[seed, TUNE, i])`), success test.
    pub fn iteration(
        &self,
        model: &Model,
        iteration: usize,
        observer: &mut dyn Observer,
    ) -> Result<IterationOutput, RefineError> {
        let t0 = Instant::now();
        let c = &self.config;
        let (round, e) = c.schedule(iteration);
        let rollouts = self.rollouts(model, iteration, &mut |p| observer.rollouts(iteration, p))?;
        let fl_picked = self.fl_pick(iteration);
        let set = self.training_set(&rollouts.chosen, &fl_picked);
        let (tuned, loss) = if set.is_empty() || c.epochs == 0 {
            (model.clone(), None)
        } else {
            let digest = Dataset { info: DatasetInfo::default(), sequences: set.clone() }.digest();
            let ft = FineTuneConfig {
                learning_rate: c.learning_rate,
                batch_size: c.batch_size,
                epochs: c.epochs,
                seed: mix_seed(&[c.seed, TAG_TUNE, iteration as u64]),
                grad_clip: c.grad_clip,
                dataset_digest: digest,
            };
            let out = fine_tune(model, &ft, &set, &[], &mut |r: EpochReport| observer.epoch(iteration, &r))?;
            (out.model, Some(out.train.loss))
        };
        observer.evaluating(iteration);
        let success = self.evaluate(&tuned)?;
        let point = CurvePoint {
            iteration,
            round,
            exploration: Some(e),
            success,
            rollouts: rollouts.episodes,
            sequences: set.len(),
            pairs_with_paths: rollouts.chosen.len(),
            train_loss: loss,
            wall_s: t0.elapsed().as_secs_f64(),
            model_digest: tuned.digest(),
        };
        Ok(IterationOutput { model: tuned, point, rollouts, fl_picked })
    }
}

/// The success test of `model` on `tasks` in `world` (in parallel, noise
/// seed = task index).
pub fn success_rate(world: &World, tasks: &[StartGoal], model: &Model) -> Result<SuccessStats, RefineError> {
    let tasks: Vec<(usize, StartGoal)> = tasks.iter().map(|t| (0, t.clone())).collect();
    success_rate_on(std::slice::from_ref(world), &tasks, model)
}

/// The success test of `model` on `(world, task)` pairs over `worlds`
/// (in parallel, noise seed = the task's index in `tasks`;
/// [`ftrnav_world::success_rate`]).
pub fn success_rate_on(
    worlds: &[World],
    tasks: &[(usize, StartGoal)],
    model: &Model,
) -> Result<SuccessStats, RefineError> {
    Ok(ftrnav_world::success_rate(worlds, tasks, || Box::new(FastPlanner::new(model, "lstm-ftr")))?)
}
