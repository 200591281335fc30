//! Many episodes in parallel on the rayon pool, each from its own seed.

use ftrnav_map::StartGoal;
use rayon::prelude::*;

use crate::{Controller, EngineError, EpisodeRecord, World, run_episode};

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
