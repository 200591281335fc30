//! `evaluate`: the CLI's benchmark suites, same report.

use std::path::PathBuf;

use ftrnav_controllers::ModelDirs;
use ftrnav_eval::NamedEvaluation;
use ftrnav_eval::suites::SuiteOptions;
use pyo3::prelude::*;

use crate::errors::{bad, must_exist, to_py};

/// Runs `suites` for `controllers` and returns the report as JSON text
/// (exactly `ftrnav evaluate --json`) and as markdown tables.
#[pyfunction]
#[pyo3(signature = (suites, controllers, pairs = None, seed = 0, model_ft = None, model_ftr = None, maps = None, scale = None, barn_dir = None, barn_scale = None, barn_k = None, model_nav = None, global_planner = None, unmapped = None, threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn evaluate(
    py: Python<'_>,
    suites: Vec<String>,
    controllers: Vec<String>,
    pairs: Option<usize>,
    seed: u64,
    model_ft: Option<PathBuf>,
    model_ftr: Option<PathBuf>,
    maps: Option<Vec<PathBuf>>,
    scale: Option<f32>,
    barn_dir: Option<PathBuf>,
    barn_scale: Option<f32>,
    barn_k: Option<f32>,
    model_nav: Option<PathBuf>,
    global_planner: Option<String>,
    unmapped: Option<f32>,
    threads: Option<usize>,
) -> PyResult<(String, String)> {
    let global = match global_planner.as_deref() {
        None => false,
        Some("astar") => true,
        Some(other) => return Err(bad(format!("global_planner={other:?}: the only planner is \"astar\""))),
    };
    for p in [&model_ft, &model_ftr, &model_nav, &barn_dir].into_iter().flatten().chain(maps.iter().flatten()) {
        must_exist(p)?;
    }
    let defaults = SuiteOptions::default();
    let request = NamedEvaluation {
        suites,
        controllers,
        models: ModelDirs { ft: model_ft, ftr: model_ftr, nav: model_nav, ..ModelDirs::default() },
        global,
        options: SuiteOptions {
            pairs,
            seed,
            maps: maps.unwrap_or_default(),
            scale,
            barn_dir,
            barn_scale: barn_scale.unwrap_or(defaults.barn_scale),
            barn_k: barn_k.unwrap_or(defaults.barn_k),
            unmapped,
        },
    };
    py.detach(|| {
        crate::on_threads(threads, || {
            let report = request.prepare().and_then(|p| p.run(&mut |_| {})).map_err(to_py)?;
            Ok((report.to_json().map_err(to_py)?, report.markdown()))
        })
    })
}
