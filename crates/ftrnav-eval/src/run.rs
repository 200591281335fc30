//! Running every controller on every task of every suite.

use ftrnav_controllers::ControllerSpec;
use ftrnav_world::{Controller, EpisodeRecord, Job, World, run_kinds};

use crate::EvalError;
use crate::metrics::{Aggregator, EpisodeRow};
use crate::report::Report;
use crate::suite::{Suite, SuiteMap, SuiteTask};

/// One finished episode, as the progress callback of [`evaluate`] sees it.
/// Episodes arrive in job order (suite, map, task, controller), whatever
/// the thread count.
#[derive(Debug)]
pub struct EpisodeDone<'a> {
    /// Episodes finished so far, this one included.
    pub done: usize,
    /// Episodes in the whole evaluation.
    pub total: usize,
    /// The suite.
    pub suite: &'a Suite,
    /// Index of the map in the suite.
    pub map_index: usize,
    /// The map.
    pub map: &'a SuiteMap,
    /// Index of the task in the map.
    pub task_index: usize,
    /// The task.
    pub task: &'a SuiteTask,
    /// Index of the controller in the list given to [`evaluate`].
    pub controller_index: usize,
    /// The controller.
    pub controller: &'a ControllerSpec,
    /// The full record (every step).
    pub record: &'a EpisodeRecord,
}

#[derive(Debug, Clone, Copy)]
struct Slot {
    suite: usize,
    map: usize,
    task: usize,
    controller: usize,
}

/// Runs every controller on every task of every suite and aggregates the
/// results.
///
/// `make(i)` builds a fresh controller `controllers[i]` (one per episode).
/// Episodes run in parallel on the current rayon pool through
/// [`ftrnav_world::run_kinds`] (so an LSTM's episodes run in lockstep groups), in chunks
/// of up to 64 tasks per controller so that `on_episode` can report progress;
/// each episode is a pure function of its task, seed and controller, so
/// the report (decision times aside, which are wall-clock) is identical
/// on any number of threads.
pub fn evaluate<F>(
    suites: &[Suite],
    controllers: &[ControllerSpec],
    make: F,
    on_episode: &mut dyn FnMut(&EpisodeDone<'_>),
) -> Result<Report, EvalError>
where
    F: Fn(usize) -> Box<dyn Controller> + Sync,
{
    if controllers.is_empty() {
        return Err(EvalError::BadSetting { name: "controllers".into(), reason: "no controller to run".into() });
    }
    let mut worlds = Vec::new();
    let mut jobs = Vec::new();
    let mut slots = Vec::new();
    for (s, suite) in suites.iter().enumerate() {
        for (m, sm) in suite.maps.iter().enumerate() {
            let world = worlds.len();
            worlds.push(
                World::new(&sm.map)
                    .map_err(|source| EvalError::World { map: sm.map.name.clone(), source: Box::new(source) })?,
            );
            for (t, task) in sm.tasks.iter().enumerate() {
                for c in 0..controllers.len() {
                    jobs.push(Job { world, task: task.task.clone(), seed: task.seed, tag: slots.len() });
                    slots.push(Slot { suite: s, map: m, task: t, controller: c });
                }
            }
        }
    }
    let mut aggs: Vec<Vec<Aggregator>> = suites.iter().map(|_| vec![Aggregator::new(); controllers.len()]).collect();
    let total = jobs.len();
    // Big enough to keep every thread busy (episodes differ in length) and
    // to fill lockstep groups, small enough for a live progress bar.
    let chunk = 64.max(8 * rayon::current_num_threads()) * controllers.len();
    let mut done = 0;
    for batch in jobs.chunks(chunk) {
        let results = run_kinds(&worlds, batch, controllers.len(), |job| slots[job.tag].controller, &make);
        for (job, result) in batch.iter().zip(results) {
            let slot = slots[job.tag];
            let suite = &suites[slot.suite];
            let sm = &suite.maps[slot.map];
            let task = &sm.tasks[slot.task];
            let controller = &controllers[slot.controller];
            let record = result.map_err(|source| EvalError::Episode {
                suite: suite.name().into(),
                map: sm.map.name.clone(),
                task: slot.task,
                controller: controller.name.clone(),
                source: Box::new(source),
            })?;
            let row = EpisodeRow::new(&record, &sm.map, slot.task, task, sm.speed_factor, suite.barn.as_ref());
            aggs[slot.suite][slot.controller].add(row, &record);
            done += 1;
            on_episode(&EpisodeDone {
                done,
                total,
                suite,
                map_index: slot.map,
                map: sm,
                task_index: slot.task,
                task,
                controller_index: slot.controller,
                controller,
                record: &record,
            });
        }
    }
    let results = suites
        .iter()
        .zip(aggs)
        .flat_map(|(suite, per)| {
            per.into_iter()
                .zip(controllers)
                .map(|(agg, c)| agg.finish(suite.name(), &c.name, c.model_digest.clone()))
                .collect::<Vec<_>>()
        })
        .collect();
    Ok(Report::new(suites, controllers, results))
}
