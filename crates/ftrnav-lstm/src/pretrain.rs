//! One pretraining as `ftrnav pretrain`, its L25 study and the Python
//! sweeps run it: fit a dataset's training split, measure the test split
//! and, if asked, the trained planner's success rate on a map's first
//! start–goal pairs (§4.4, Tables 6–7).

use ftrnav_data::{Dataset, Sequence, Split};
use ftrnav_map::Map;
use ftrnav_world::{SuccessStats, World};

use crate::{EpochReport, FastPlanner, LstmError, TrainConfig, TrainOutcome, train};

/// The success test of a pretraining: the first `pairs` tasks of `map`
/// (its fixed pairs, then its seeded ones).
#[derive(Debug, Clone, Copy)]
pub struct SuccessTest<'a> {
    /// The test map.
    pub map: &'a Map,
    /// How many of its pairs.
    pub pairs: usize,
}

/// What [`pretrain`] gives back.
#[derive(Debug)]
pub struct Pretrained {
    /// The trained model with its fits and per-epoch history.
    pub outcome: TrainOutcome,
    /// The success test's result, when one was asked.
    pub success: Option<SuccessStats>,
    /// Training and test sequences of the dataset.
    pub sequences: (usize, usize),
}

/// Trains a fresh network on `ds`'s training split with `config` (its
/// `dataset_digest` is set to `ds`'s), measures the test split, then runs
/// `success` with the trained planner in parallel (rayon; the result does
/// not depend on the thread count).
pub fn pretrain(
    ds: &Dataset,
    config: &TrainConfig,
    success: Option<SuccessTest<'_>>,
    progress: &mut dyn FnMut(EpochReport),
) -> Result<Pretrained, LstmError> {
    let train_set: Vec<Sequence> = ds.split(Split::Train).cloned().collect();
    let test_set: Vec<Sequence> = ds.split(Split::Test).cloned().collect();
    if train_set.is_empty() {
        return Err(LstmError::BadData("the dataset has no training sequences".into()));
    }
    let config = TrainConfig { dataset_digest: ds.digest(), ..config.clone() };
    let outcome = train(&config, &train_set, &test_set, progress)?;
    let success = match success {
        Some(test) => Some(success_rate(&outcome, test)?),
        None => None,
    };
    Ok(Pretrained { outcome, success, sequences: (train_set.len(), test_set.len()) })
}

/// The success test of one trained model.
fn success_rate(outcome: &TrainOutcome, test: SuccessTest<'_>) -> Result<SuccessStats, LstmError> {
    let failed =
        |e: &dyn std::fmt::Display| LstmError::SuccessTest { map: test.map.source.clone(), reason: e.to_string() };
    let tasks = test.map.pairs(&test.map.robot_profile()).map_err(|e| failed(&e))?;
    if tasks.len() < test.pairs {
        return Err(failed(&format!("has {} start–goal pairs, {} asked", tasks.len(), test.pairs)));
    }
    let tasks: Vec<_> = tasks.into_iter().take(test.pairs).map(|t| (0, t)).collect();
    let world = World::new(test.map).map_err(|e| failed(&e))?;
    let model = &outcome.model;
    ftrnav_world::success_rate(&[world], &tasks, || Box::new(FastPlanner::new(model, "lstm-ft")))
        .map_err(|e| failed(&e))
}
