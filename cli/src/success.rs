//! The success-rate test of §4.4: a trained planner on a fixed seeded set
//! of start–goal pairs (Fig. 10's map by default).

use anyhow::{Result, bail};
use ftrnav_map::Map;
use ftrnav_world::{Controller, Job, Outcome, World, run_batch};

/// Outcome counts on the test pairs.
#[derive(Debug, Clone)]
pub struct SuccessReport {
    /// The map's name.
    pub map: String,
    /// Episodes that reached the goal.
    pub reached: usize,
    /// Episodes run.
    pub total: usize,
    /// Mean path length of the successful episodes (m).
    pub path_length_mean: f64,
}

/// Runs the first `pairs` tasks of `map` (its fixed and seeded pairs) in
/// parallel with controllers from `make`.
pub fn success_rate<F>(map: &Map, pairs: usize, make: F) -> Result<SuccessReport>
where
    F: Fn(&Job) -> Box<dyn Controller> + Sync,
{
    let tasks = map.pairs(&map.robot_profile())?;
    if tasks.len() < pairs {
        bail!("{}: has {} start–goal pairs, {pairs} asked", map.source.display(), tasks.len());
    }
    let worlds = vec![World::new(map)?];
    let jobs: Vec<Job> = tasks
        .into_iter()
        .take(pairs)
        .enumerate()
        .map(|(i, task)| Job { world: 0, task, seed: i as u64, tag: 0 })
        .collect();
    let mut reached = 0;
    let mut length = 0.0;
    for r in run_batch(&worlds, &jobs, make) {
        let r = r?;
        if r.outcome == Outcome::Reached {
            reached += 1;
            length += r.summary.path_length as f64;
        }
    }
    Ok(SuccessReport {
        map: map.name.clone(),
        reached,
        total: jobs.len(),
        path_length_mean: if reached > 0 { length / reached as f64 } else { f64::NAN },
    })
}
