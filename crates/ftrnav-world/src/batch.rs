//! Many episodes in parallel on the rayon pool, each from its own seed.

use ftrnav_map::StartGoal;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{Controller, EngineError, EpisodeRecord, Outcome, World, run_episode};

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
    for r in run_batch(worlds, &jobs, |_| make()) {
        let r = r?;
        if r.outcome == Outcome::Reached {
            reached += 1;
            length += f64::from(r.summary.path_length);
        }
    }
    Ok(SuccessStats { reached, total: jobs.len(), mean_path_length: (reached > 0).then(|| length / reached as f64) })
}
