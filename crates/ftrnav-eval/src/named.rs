//! Evaluations by name: the one entry point `ftrnav evaluate` and Python's
//! `evaluate` both call. Names become controllers (`ftrnav_controllers`)
//! and suites ([`crate::suites::build_suites`]); the front ends only map
//! their arguments and present the report.

use ftrnav_controllers::{self as controllers, ControllerFactory, ControllerSpec, Missing, ModelDirs};

use crate::suites::{SuiteOptions, build_suites};
use crate::{EpisodeDone, EvalError, Report, Suite};

/// What an evaluation by names asks for.
#[derive(Clone, Debug, Default)]
pub struct NamedEvaluation {
    /// Suite names ([`crate::SuiteKind::name`]); none: the default suites.
    pub suites: Vec<String>,
    /// Controller names, in report order.
    pub controllers: Vec<String>,
    /// Model folders of the shipped LSTM planners.
    pub models: ModelDirs,
    /// Whether each controller also runs behind the global planner on the
    /// known map (`NAME+global` beside `NAME`,
    /// [`ftrnav_controllers::with_global_twins`]).
    pub global: bool,
    /// How the suites are built.
    pub options: SuiteOptions,
}

/// An evaluation with its controllers resolved and its suites built,
/// ready to [`run`](Prepared::run).
pub struct Prepared {
    /// The suites, maps loaded and tasks drawn.
    pub suites: Vec<Suite>,
    /// One factory per controller that can run.
    pub factories: Vec<ControllerFactory>,
    /// The same controllers as the report names them.
    pub specs: Vec<ControllerSpec>,
    /// The controllers asked for that cannot run, and why.
    pub missing: Vec<Missing>,
}

impl NamedEvaluation {
    /// Resolves the controllers and builds the suites. A missing LSTM model
    /// is not an error (it is listed in [`Prepared::missing`]) unless no
    /// controller at all can run ([`EvalError::NothingToRun`]).
    pub fn prepare(&self) -> Result<Prepared, EvalError> {
        let names =
            if self.global { controllers::with_global_twins(&self.controllers) } else { self.controllers.clone() };
        let (factories, missing) = controllers::resolve_controllers(&names, &self.models)?;
        if factories.is_empty() {
            return Err(EvalError::NothingToRun { missing });
        }
        let suites = build_suites(&self.suites, &self.options)?;
        let specs = factories.iter().map(ControllerFactory::spec).collect();
        Ok(Prepared { suites, factories, specs, missing })
    }
}

impl Prepared {
    /// Episodes the evaluation will run.
    pub fn episodes(&self) -> usize {
        self.suites.iter().map(Suite::episodes).sum::<usize>() * self.factories.len()
    }

    /// Runs every controller on every task ([`crate::evaluate`]) and
    /// returns the report, with the controllers that could not run listed
    /// in it.
    pub fn run(&self, progress: &mut dyn FnMut(&EpisodeDone<'_>)) -> Result<Report, EvalError> {
        let mut report = crate::evaluate(&self.suites, &self.specs, |i| self.factories[i].make(), progress)?;
        report.missing = self.missing.clone();
        Ok(report)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, reason = "a failing unwrap is a failing test, with its line")]
mod tests {
    use std::path::PathBuf;

    use super::*;

    fn strings(names: &[&str]) -> Vec<String> {
        names.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn a_named_evaluation_runs_and_lists_what_cannot() {
        let request = NamedEvaluation {
            suites: strings(&["home"]),
            controllers: strings(&["fl", "lstm-ft"]),
            models: ModelDirs { ft: Some(PathBuf::from("/no/such/model")), ..ModelDirs::default() },
            global: true,
            options: SuiteOptions { pairs: Some(2), ..SuiteOptions::default() },
        };
        let prepared = request.prepare().unwrap();
        let names: Vec<&str> = prepared.specs.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["fl", "fl+global"]);
        assert_eq!(prepared.missing.len(), 2, "{:?}", prepared.missing);
        assert_eq!(prepared.episodes(), 2 * 2);
        let report = prepared.run(&mut |_| {}).unwrap();
        assert_eq!(report.missing, prepared.missing);
        assert_eq!((report.controllers.len(), report.results.len()), (2, 2));
    }

    #[test]
    fn nothing_to_run_is_an_error_naming_why() {
        let request = NamedEvaluation {
            controllers: strings(&["lstm-ft"]),
            models: ModelDirs { ft: Some(PathBuf::from("/no/such/model")), ..ModelDirs::default() },
            ..NamedEvaluation::default()
        };
        let Err(e) = request.prepare() else { panic!("ran without a controller") };
        assert!(matches!(&e, EvalError::NothingToRun { missing } if missing.len() == 1), "{e}");
        assert!(e.to_string().contains("/no/such/model"), "{e}");
    }
}
