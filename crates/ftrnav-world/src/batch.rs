//! Many episodes in parallel on the rayon pool, each from its own seed.

use std::time::Instant;

use ftrnav_map::StartGoal;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{Controller, EngineError, Episode, EpisodeRecord, Lockstep, Outcome, World, run_episode};

/// The most episodes [`run_alike`] puts in one lockstep group: enough
/// that each weight is loaded once per many decisions (the gain levels
/// off past ~16), few enough that every thread gets groups.
pub const LANES: usize = 32;

/// One episode to run in a batch.
#[derive(Debug, Clone)]
pub struct Job {
    /// Index of the world template in the `worlds` slice.
    pub world: usize,
    /// The task.
    pub task: StartGoal,
    /// Seed of the episode's sensor-noise RNG (and, through the factory,
    /// of the controller's own randomness).
    pub seed: u64,
    /// The caller's label for the factory, e.g. which controller to build.
    pub tag: usize,
}

/// Runs every job in parallel on the current rayon pool. Each episode gets
/// a fresh clone of its world and a fresh controller from `make` (given
/// the job), so results are identical whatever the number of threads and
/// come back in job order.
pub fn run_batch<F>(worlds: &[World], jobs: &[Job], make: F) -> Vec<Result<EpisodeRecord, EngineError>>
where
    F: Fn(&Job) -> Box<dyn Controller> + Sync,
{
    jobs.par_iter()
        .map(|job| {
            let mut world = worlds[job.world].clone();
            let mut ctl = make(job);
            run_episode(&mut world, &job.task, ctl.as_mut(), job.seed)
        })
        .collect()
}

/// Success test result (§4.4): outcome counts over the test pairs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SuccessStats {
    /// Episodes that reached the goal.
    pub reached: usize,
    /// Episodes run.
    pub total: usize,
    /// Mean path length of the successful ones (m); none when none succeeded.
    pub mean_path_length: Option<f64>,
}

impl SuccessStats {
    /// `reached / total`.
    pub fn rate(&self) -> f64 {
        self.reached as f64 / self.total.max(1) as f64
    }

    /// The selection order of §5.4: a higher success rate first, then a
    /// shorter mean path.
    pub fn better_than(&self, other: &SuccessStats) -> bool {
        let len = |s: &SuccessStats| s.mean_path_length.unwrap_or(f64::INFINITY);
        let (a, b) = (self.rate(), other.rate());
        a > b || (a == b && len(self) < len(other))
    }
}

/// The success test (§4.4): every `(world, task)` of `tasks` once, in
/// parallel, with a fresh controller from `make` and noise seed = the
/// task's index in `tasks`. The one success-rate loop of ftrnav: `pretrain`
/// and `oed` run it on the first pairs of a map, `refine` on its test tasks.
pub fn success_rate<F>(worlds: &[World], tasks: &[(usize, StartGoal)], make: F) -> Result<SuccessStats, EngineError>
where
    F: Fn() -> Box<dyn Controller> + Sync,
{
    let jobs: Vec<Job> = tasks
        .iter()
        .enumerate()
        .map(|(i, (w, t))| Job { world: *w, task: t.clone(), seed: i as u64, tag: 0 })
        .collect();
    let (mut reached, mut length) = (0, 0.0);
    for r in run_alike(worlds, &jobs, &make) {
        let r = r?;
        if r.outcome == Outcome::Reached {
            reached += 1;
            length += f64::from(r.summary.path_length);
        }
    }
    Ok(SuccessStats { reached, total: jobs.len(), mean_path_length: (reached > 0).then(|| length / reached as f64) })
}

/// Runs every job, like [`run_batch`], with fresh copies of one controller
/// from `make`: where it has a lockstep form ([`Controller::lockstep`]),
/// the jobs run in lockstep groups of up to [`LANES`] episodes, a group per
/// rayon task, each step deciding for all of a group's running episodes
/// at once (an episode that ends leaves its group); otherwise one episode
/// per task. Results are the same either way, bit for bit, and come back
/// in job order; only the decision times differ (in a group, each
/// episode is charged its share of the group's decision).
pub fn run_alike<F>(worlds: &[World], jobs: &[Job], make: &F) -> Vec<Result<EpisodeRecord, EngineError>>
where
    F: Fn() -> Box<dyn Controller> + Sync,
{
    let lanes = lockstep_lanes(jobs.len());
    if jobs.len() < 2 || make().lockstep(lanes).is_none() {
        return run_batch(worlds, jobs, |_| make());
    }
    run_groups(worlds, jobs, lanes, |group| {
        make().lockstep(group.len()).expect("the controller had a lockstep form for the first group")
    })
}

/// The lockstep group size for `jobs` episodes on the current rayon pool:
/// up to [`LANES`], small enough that every thread gets a group.
pub fn lockstep_lanes(jobs: usize) -> usize {
    LANES.min(jobs.div_ceil(rayon::current_num_threads().max(1))).max(1)
}

/// Runs `jobs` in lockstep groups of up to `lanes` consecutive jobs, a
/// group per rayon task: `make(group)` makes the group's controller, whose
/// lane `i` runs `group[i]`. Results come back in job order. For callers
/// whose lanes differ in more than their episode (the refinement's
/// explorers each draw from their own stream); others use [`run_alike`].
pub fn run_groups<F>(worlds: &[World], jobs: &[Job], lanes: usize, make: F) -> Vec<Result<EpisodeRecord, EngineError>>
where
    F: Fn(&[Job]) -> Box<dyn Lockstep> + Sync,
{
    jobs.par_chunks(lanes.max(1)).flat_map_iter(|group| run_lockstep(worlds, group, make(group).as_mut())).collect()
}

/// Runs `jobs` (at most `ctl.lanes()`) in lockstep, job `i` in lane `i`.
fn run_lockstep(worlds: &[World], jobs: &[Job], ctl: &mut dyn Lockstep) -> Vec<Result<EpisodeRecord, EngineError>> {
    assert!(jobs.len() <= ctl.lanes(), "{} jobs for {} lanes", jobs.len(), ctl.lanes());
    let mut world: Vec<World> = jobs.iter().map(|job| worlds[job.world].clone()).collect();
    let mut running: Vec<Option<Episode>> = Vec::with_capacity(jobs.len());
    let mut results: Vec<Option<Result<EpisodeRecord, EngineError>>> = Vec::with_capacity(jobs.len());
    for (lane, (job, w)) in jobs.iter().zip(&mut world).enumerate() {
        match Episode::start(w, &job.task, job.seed, ctl.name()) {
            Ok(ep) if ep.outcome().is_some() => {
                running.push(None);
                results.push(Some(Ok(ep.finish(w))));
            }
            Ok(ep) => {
                ctl.reset(lane, &ep.setup());
                running.push(Some(ep));
                results.push(None);
            }
            Err(e) => {
                running.push(None);
                results.push(Some(Err(e)));
            }
        }
    }
    let mut lanes = Vec::with_capacity(jobs.len());
    let mut decided = Vec::with_capacity(jobs.len());
    loop {
        lanes.clear();
        lanes.extend((0..jobs.len()).filter(|&i| running[i].is_some()));
        if lanes.is_empty() {
            break;
        }
        let t0 = Instant::now();
        {
            let obs: Vec<_> = lanes.iter().filter_map(|&i| running[i].as_ref().map(Episode::observation)).collect();
            ctl.decide(&lanes, &obs, &mut decided);
        }
        let ns = t0.elapsed().as_nanos() as u64 / lanes.len() as u64;
        assert_eq!(decided.len(), lanes.len(), "{}: one decision per lane", ctl.name());
        for (&i, command) in lanes.iter().zip(decided.drain(..)) {
            let ep = running[i].as_mut().expect("only running lanes decide");
            let step = ep.steps().len();
            let applied = command
                .map_err(|source| EngineError::Controller { name: ctl.name().to_string(), step, source })
                .and_then(|command| ep.apply(&mut world[i], command, ns));
            match applied {
                Err(e) => {
                    running[i] = None;
                    results[i] = Some(Err(e));
                }
                Ok(_) if ep.outcome().is_some() => {
                    let ep = running[i].take().expect("running");
                    results[i] = Some(Ok(ep.finish(&world[i])));
                }
                Ok(_) => {}
            }
        }
    }
    results.into_iter().map(|r| r.expect("every episode ends")).collect()
}

/// [`run_alike`] for jobs of several controllers: `kind(job)` says which
/// one runs a job (`0..kinds`) and `make(k)` makes a fresh one of kind
/// `k`; each kind's jobs run as one [`run_alike`]. Results come back in
/// job order.
pub fn run_kinds<K, F>(
    worlds: &[World],
    jobs: &[Job],
    kinds: usize,
    kind: K,
    make: F,
) -> Vec<Result<EpisodeRecord, EngineError>>
where
    K: Fn(&Job) -> usize,
    F: Fn(usize) -> Box<dyn Controller> + Sync,
{
    let mut results: Vec<Option<Result<EpisodeRecord, EngineError>>> = jobs.iter().map(|_| None).collect();
    for k in 0..kinds {
        let (index, own): (Vec<usize>, Vec<Job>) =
            jobs.iter().enumerate().filter(|(_, job)| kind(job) == k).map(|(i, job)| (i, job.clone())).unzip();
        for (i, r) in index.into_iter().zip(run_alike(worlds, &own, &|| make(k))) {
            results[i] = Some(r);
        }
    }
    results.into_iter().map(|r| r.expect("every job's kind is below `kinds`")).collect()
}
