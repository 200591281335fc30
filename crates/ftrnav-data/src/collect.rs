//! Data collection (§4.3): run the fuzzy controller over the collection
//! maps from seeded random start–goal pairs and keep its episodes as
//! training and test sequences.

use ftrnav_map::{Map, Sampler, StartGoal, mix_seed};
use ftrnav_world::{EngineError, Job, MakeController, Outcome, World, run_kinds};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

use crate::{Dataset, DatasetInfo, Sequence, SequenceMeta, Split};

/// The shipped maps `collect` uses by default, comma-separated (§4.3:
/// obstacle-free, common, complex, U, multi-U).
pub const DEFAULT_COLLECT_MAPS: &str = "empty,collect-common,collect-complex,collect-u,collect-multi-u";

/// What to collect. Defaults follow the paper: 150 successful training
/// episodes (→ 300 sequences with their mirror images) and 30 test
/// episodes, alternating the left-turn and right-turn FL.
#[derive(Debug, Clone)]
pub struct CollectConfig {
    /// Successful training episodes wanted.
    pub episodes: usize,
    /// Successful test episodes wanted.
    pub test_episodes: usize,
    /// Master seed: every pair, noise seed and order flows from it.
    pub seed: u64,
    /// Controller names, used in turn (per map visit).
    pub controllers: Vec<String>,
    /// Keep failed episodes too (default: successful only).
    pub keep_failures: bool,
    /// Add the mirror image of every training sequence (default: yes).
    pub mirror: bool,
    /// Give up after this many attempts per wanted episode.
    pub attempts_per_episode: usize,
}

impl Default for CollectConfig {
    fn default() -> Self {
        Self {
            episodes: 150,
            test_episodes: 30,
            seed: 0,
            controllers: vec!["fl-left".into(), "fl-right".into()],
            keep_failures: false,
            mirror: true,
            attempts_per_episode: 10,
        }
    }
}

/// Why collection failed.
#[derive(Debug, Error)]
pub enum CollectError {
    /// Bad configuration.
    #[error("{0}")]
    Config(String),
    /// A map could not give pairs.
    #[error(transparent)]
    Map(#[from] ftrnav_map::MapError),
    /// An episode could not run.
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// Too many episodes failed.
    #[error(
        "only {kept} of {wanted} {split} episodes succeeded in {attempts} attempts; \
         keep the failures (`keep_failures`), use other maps, or allow more attempts (`attempts_per_episode`)"
    )]
    TooFewSuccesses {
        /// "training" or "test".
        split: &'static str,
        /// Kept so far.
        kept: usize,
        /// Wanted.
        wanted: usize,
        /// Attempts made.
        attempts: usize,
    },
}

/// Progress of a collection: called after every batch of episodes.
#[derive(Debug, Clone, Copy)]
pub struct CollectProgress {
    /// The split being collected.
    pub split: Split,
    /// Episodes kept so far in this split.
    pub kept: usize,
    /// Episodes wanted in this split.
    pub wanted: usize,
    /// Episodes run so far in this split.
    pub attempts: usize,
}

fn split_tag(split: Split) -> u64 {
    match split {
        Split::Train => 1,
        Split::Test => 2,
    }
}

/// Runs the collection. `makers` holds one maker per name of
/// `config.controllers`, in its order, resolved once by the caller (who
/// knows the controllers; this crate does not depend on them): every
/// episode gets a fresh controller from its maker.
/// Episodes run in parallel in batches; each attempt is a pure function of
/// its index, and batches are scanned in order, so the dataset does not
/// depend on the thread count.
pub fn collect<M: MakeController>(
    maps: &[Map],
    config: &CollectConfig,
    makers: &[M],
    progress: &mut dyn FnMut(CollectProgress),
) -> Result<Dataset, CollectError> {
    if maps.is_empty() {
        return Err(CollectError::Config("no maps to collect on".into()));
    }
    if config.episodes == 0 {
        return Err(CollectError::Config("the number of training episodes must be at least 1".into()));
    }
    if config.controllers.is_empty() {
        return Err(CollectError::Config("no controllers given".into()));
    }
    if makers.len() != config.controllers.len() {
        return Err(CollectError::Config(format!(
            "{} controller makers for {} controller names",
            makers.len(),
            config.controllers.len()
        )));
    }
    for (m, name) in makers.iter().zip(&config.controllers) {
        let made = m.make();
        if made.name() != name.as_str() {
            return Err(CollectError::Config(format!("the maker for `{name}` makes `{}`", made.name())));
        }
    }
    let worlds: Vec<World> = maps.iter().map(World::new).collect::<Result<_, _>>()?;
    let mut sequences = Vec::new();
    let mut attempted = [0u32; 2];
    for (split, wanted) in [(Split::Train, config.episodes), (Split::Test, config.test_episodes)] {
        if wanted == 0 {
            continue;
        }
        let max_attempts = wanted * config.attempts_per_episode.max(1);
        let pools = task_pools(maps, split, config.seed, max_attempts.div_ceil(maps.len()))?;
        let mut kept: Vec<Sequence> = Vec::new();
        let mut next = 0usize;
        while kept.len() < wanted {
            if next >= max_attempts {
                return Err(CollectError::TooFewSuccesses {
                    split: if split == Split::Train { "training" } else { "test" },
                    kept: kept.len(),
                    wanted,
                    attempts: next,
                });
            }
            // Overshoot a little: failures are common on trap maps.
            let batch = ((wanted - kept.len()) * 3 / 2).max(4).min(max_attempts - next);
            let jobs: Vec<Job> = (next..next + batch)
                .map(|a| {
                    let m = a % maps.len();
                    let visit = a / maps.len();
                    let pool = &pools[m];
                    Job {
                        world: m,
                        task: pool[visit % pool.len()].clone(),
                        seed: mix_seed(&[config.seed, split_tag(split), a as u64]),
                        tag: visit % config.controllers.len(),
                    }
                })
                .collect();
            let results = run_kinds(&worlds, &jobs, makers.len(), |job| job.tag, |k| makers[k].make());
            for (k, res) in results.into_iter().enumerate() {
                let rec = res?;
                let a = next + k;
                if kept.len() == wanted {
                    break;
                }
                if rec.outcome != Outcome::Reached && !config.keep_failures {
                    continue;
                }
                kept.push(Sequence {
                    meta: SequenceMeta {
                        episode: a as u32,
                        map: rec.map.clone(),
                        controller: rec.controller.clone(),
                        seed: rec.seed,
                        start: rec.task.start,
                        goal: rec.task.goal,
                        mirrored: false,
                        split,
                        outcome: rec.outcome,
                    },
                    inputs: rec.steps.iter().map(|s| s.features.to_array()).collect(),
                    omega: rec.steps.iter().map(|s| s.action.omega).collect(),
                });
            }
            next += batch;
            attempted[split_tag(split) as usize - 1] = next as u32;
            progress(CollectProgress { split, kept: kept.len(), wanted, attempts: next });
        }
        for s in kept {
            let mirror = (config.mirror && split == Split::Train).then(|| s.mirrored());
            sequences.push(s);
            sequences.extend(mirror);
        }
    }
    Ok(Dataset {
        info: DatasetInfo {
            seed: config.seed,
            maps: maps.iter().map(|m| m.name.clone()).collect(),
            controllers: config.controllers.clone(),
            attempted,
            successful_only: !config.keep_failures,
            mirrored: config.mirror,
            program: concat!("ftrnav ", env!("CARGO_PKG_VERSION")).into(),
        },
        sequences,
    })
}

/// Start–goal pairs per map for one split: for training, the map's fixed
/// pairs (the hand-placed trap tasks) then fresh sampled pairs; for test,
/// sampled pairs only, from another seed, so test episodes are unseen.
/// The sampler's separation and clearance come from the map's own
/// `[sampler]` when it has one. Shuffled by the split's seed.
fn task_pools(maps: &[Map], split: Split, seed: u64, per_map: usize) -> Result<Vec<Vec<StartGoal>>, CollectError> {
    maps.iter()
        .enumerate()
        .map(|(m, map)| {
            let profile = map.robot_profile();
            let sub = mix_seed(&[seed, split_tag(split), 1_000_000 + m as u64]);
            let template = map.sampler.clone().unwrap_or_else(|| Sampler::new(0, 0));
            let sampler = Sampler { count: per_map, seed: sub, ..template };
            let mut pool = sampler.sample(map, &profile, sub)?;
            let mut rng = ChaCha8Rng::seed_from_u64(sub);
            pool.shuffle(&mut rng);
            if split == Split::Train {
                let mut fixed: Vec<StartGoal> = map.pairs(&profile)?.into_iter().take(map.pairs.len()).collect();
                fixed.append(&mut pool);
                pool = fixed;
            }
            Ok(pool)
        })
        .collect()
}
