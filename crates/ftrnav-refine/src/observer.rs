//! Progress reporting: the library never prints; the caller implements
//! [`Observer`] (the CLI draws progress bars with it).

use ftrnav_lstm::EpochReport;

use crate::{ChosenPath, CurvePoint, RefineState, RolloutProgress};

/// What a finished iteration hands its observer.
#[derive(Debug, Clone, Copy)]
pub struct IterationReport<'a> {
    /// The iteration's curve point.
    pub point: &'a CurvePoint,
    /// The chosen path of each pair that had one (for recording).
    pub chosen: &'a [ChosenPath],
    /// The state as written to `state.json` after the iteration.
    pub state: &'a RefineState,
    /// True when this iteration became the best so far.
    pub new_best: bool,
}

/// Receives the progress of a refinement. Every method has an empty
/// default; `()` observes nothing.
pub trait Observer {
    /// The run is about to start (or continue) at iteration `first`; it
    /// ends after iteration `last`. `state` holds what is done so far.
    fn started(&mut self, _first: usize, _last: usize, _state: &RefineState) {}
    /// After each parallel wave of rollouts.
    fn rollouts(&mut self, _iteration: usize, _progress: RolloutProgress) {}
    /// After each fine-tuning epoch.
    fn epoch(&mut self, _iteration: usize, _report: &EpochReport) {}
    /// The success test of the iteration's model begins.
    fn evaluating(&mut self, _iteration: usize) {}
    /// An iteration is finished and checkpointed.
    fn iteration(&mut self, _report: &IterationReport<'_>) {}
}

impl Observer for () {}
