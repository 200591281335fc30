//! `pretrain`, the L25 study's settings and report, and `refine`: the
//! CLI's trainings, one call each, for scripts and sweeps.

use std::path::{Path, PathBuf};

use ftrnav_data::{Dataset, Split};
use ftrnav_lstm::{Arch, Metrics, Model, Pretrained, SuccessTest, TrainConfig};
use ftrnav_oed::{Fit, HIDDEN, RunSettings, StudyRun, StudySetup};
use ftrnav_refine::{RefineConfig, RefineMaps, Refiner, RunOptions};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::Serialize;

use crate::errors::{bad, must_exist, to_object, to_py};
use crate::on_threads;

/// Refuses test-split maps for learning unless allowed, in the Python
/// spelling of the switch.
fn guard(result: Result<Vec<String>, ftrnav_map::MapError>) -> PyResult<()> {
    result.map(drop).map_err(|e| bad(e.to_string().replace("`allow_test_maps`", "allow_test_maps=True")))
}

/// What `pretrain` returns (as a dict).
#[derive(Serialize)]
struct PretrainReport {
    model: PathBuf,
    digest: String,
    parameters: usize,
    hidden: String,
    lr: f64,
    batch: usize,
    epochs: usize,
    seed: u64,
    sequences: (usize, usize),
    train: Metrics,
    test: Metrics,
    success_map: Option<String>,
    success_reached: Option<usize>,
    success_total: Option<usize>,
    success_rate: Option<f64>,
    mean_path_length: Option<f64>,
    elapsed_s: f64,
}

/// Trains a model on a dataset and saves it (as `ftrnav pretrain`; same
/// bytes for the same settings on any thread count).
#[pyfunction]
#[pyo3(signature = (data, out, hidden = "L128F64", lr = 0.005, batch = 150, epochs = 600, seed = 0, success_map = "fig10-success-test", success_pairs = 100, allow_test_maps = false, threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn pretrain(
    py: Python<'_>,
    data: PathBuf,
    out: PathBuf,
    hidden: &str,
    lr: f64,
    batch: usize,
    epochs: usize,
    seed: u64,
    success_map: &str,
    success_pairs: usize,
    allow_test_maps: bool,
    threads: Option<usize>,
) -> PyResult<Py<PyAny>> {
    must_exist(&data)?;
    let arch: Arch = hidden.parse().map_err(|e| bad(format!("hidden={hidden:?}: {e}")))?;
    if epochs == 0 {
        return Err(bad("epochs must be at least 1"));
    }
    let mut config = TrainConfig { learning_rate: lr, batch_size: batch, epochs, seed, ..TrainConfig::default() };
    config.model.arch = arch;
    let map = if success_pairs == 0 { None } else { Some(crate::map::load_arg(success_map, None)?) };
    let report = py.detach(|| {
        on_threads(threads, || {
            let ds = Dataset::read_mcap(&data).map_err(to_py)?;
            let mut names: Vec<String> = ds.split(Split::Train).map(|s| s.meta.map.clone()).collect();
            names.sort();
            names.dedup();
            names.extend(map.as_ref().map(|m| m.name.clone()));
            guard(ftrnav_map::check_learning_use_by_name(&names, "pretrain", allow_test_maps))?;
            let success = map.as_ref().map(|map| SuccessTest { map, pairs: success_pairs });
            let done = ftrnav_lstm::pretrain(&ds, &config, success, &mut |_| {})
                .map_err(|e| bad(format!("{}: {}", data.display(), e)))?;
            done.outcome.model.save(&out).map_err(to_py)?;
            Ok(report_of(&done, &config, hidden, &out, map.as_ref().map(|m| m.name.clone())))
        })
    })?;
    to_object(py, &report)
}

fn report_of(done: &Pretrained, config: &TrainConfig, hidden: &str, out: &Path, map: Option<String>) -> PretrainReport {
    let model = &done.outcome.model;
    let s = done.success;
    PretrainReport {
        model: out.to_path_buf(),
        digest: model.digest(),
        parameters: model.parameter_count(),
        hidden: hidden.to_string(),
        lr: config.learning_rate,
        batch: config.batch_size,
        epochs: config.epochs,
        seed: config.seed,
        sequences: done.sequences,
        train: done.outcome.train,
        test: done.outcome.test,
        success_map: map.filter(|_| s.is_some()),
        success_reached: s.map(|s| s.reached),
        success_total: s.map(|s| s.total),
        success_rate: s.map(|s| s.rate()),
        mean_path_length: s.and_then(|s| s.mean_path_length),
        elapsed_s: done.outcome.history.last().map_or(0.0, |h| h.elapsed_s),
    }
}

/// The training settings of run `k` (0–24) of the paper's L25 study, its
/// epochs scaled by `epoch_scale` (as `ftrnav pretrain --oed`).
#[pyfunction]
#[pyo3(signature = (k, epoch_scale = 1.0))]
pub fn oed_settings(py: Python<'_>, k: usize, epoch_scale: f64) -> PyResult<Py<PyAny>> {
    if !(epoch_scale.is_finite() && epoch_scale > 0.0) {
        return Err(bad("epoch_scale must be a number > 0"));
    }
    let settings = RunSettings::of_run(k, epoch_scale).ok_or_else(|| bad(format!("k={k}: the study has runs 0–24")))?;
    to_object(py, &settings)
}

/// Tables 4 and 5 of the L25 study from its 25 runs (dicts as `pretrain`
/// returns them, in run order): `(csv, markdown)`, exactly the `oed.csv`
/// and `oed.md` that `ftrnav pretrain --oed` writes.
#[pyfunction]
#[pyo3(signature = (runs, data, epoch_scale, seed, success_pairs, success_map))]
pub fn oed_report(
    runs: Vec<Bound<'_, PyDict>>,
    data: String,
    epoch_scale: f64,
    seed: u64,
    success_pairs: usize,
    success_map: String,
) -> PyResult<(String, String)> {
    if runs.len() != 25 {
        return Err(bad(format!("the L25 study has 25 runs, {} given", runs.len())));
    }
    let mut rows = Vec::with_capacity(runs.len());
    let mut sequences = None;
    for (k, run) in runs.iter().enumerate() {
        let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
            run.get_item(key)?.ok_or_else(|| bad(format!("run {k}: no `{key}`")))
        };
        let fit = |key: &str| -> PyResult<Fit> {
            let m = get(key)?;
            let f = |name: &str| -> PyResult<f64> { m.get_item(name)?.extract() };
            Ok(Fit { r2: f("r2")?, rmse: f("rmse")?, loss: f("loss")? })
        };
        let hidden: String = get("hidden")?.extract()?;
        let hidden = HIDDEN
            .iter()
            .find(|h| **h == hidden)
            .ok_or_else(|| bad(format!("run {k}: hidden {hidden:?} is not one of the study's")))?;
        let success: Option<f64> = get("success_rate")?.extract()?;
        let seq: (usize, usize) = get("sequences")?.extract()?;
        if sequences.is_some_and(|s| s != seq) {
            return Err(bad(format!("run {k}: trained on another dataset ({seq:?} sequences)")));
        }
        sequences = Some(seq);
        rows.push(StudyRun {
            lr: get("lr")?.extract()?,
            batch: get("batch")?.extract()?,
            epochs: get("epochs")?.extract()?,
            hidden,
            train: fit("train")?,
            test: fit("test")?,
            success: success.unwrap_or(f64::NAN),
        });
    }
    let setup = StudySetup {
        data,
        sequences: sequences.unwrap_or_default(),
        epoch_scale,
        seed,
        success: (success_pairs, success_map),
    };
    Ok((ftrnav_oed::study_csv(&rows), ftrnav_oed::study_markdown(&setup, &rows)))
}

/// What `refine` returns (as a dict).
#[derive(Serialize)]
struct RefineReport<'a> {
    out: &'a Path,
    complete: bool,
    ran: usize,
    last_iteration: usize,
    current_digest: &'a str,
    best_iteration: Option<usize>,
    best_digest: Option<&'a str>,
    curve: &'a [ftrnav_refine::CurvePoint],
}

/// Refines a pretrained model (as `ftrnav refine`; the same checkpoints,
/// `state.json`, `best/` and `curve.csv` in `out`, no figures). `config`:
/// JSON of the settings that differ from the defaults (field names of
/// `RefineConfig`: `rounds`, `epsilon`, `paths_per_pair` …).
#[pyfunction]
#[pyo3(signature = (model, out, config = None, dense_map = "fig15a-discrete-dense", mixed_map = "fig15b-mixed", fl_maps = None, test_map = "fig10-success-test", validation_suites = None, barn_dir = None, resume = false, stop_after = None, allow_test_maps = false, threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn refine(
    py: Python<'_>,
    model: PathBuf,
    out: PathBuf,
    config: Option<String>,
    dense_map: &str,
    mixed_map: &str,
    fl_maps: Option<Vec<String>>,
    test_map: &str,
    validation_suites: Option<Vec<String>>,
    barn_dir: Option<PathBuf>,
    resume: bool,
    stop_after: Option<usize>,
    allow_test_maps: bool,
    threads: Option<usize>,
) -> PyResult<Py<PyAny>> {
    must_exist(&model)?;
    let config = refine_config(config.as_deref())?;
    config.validate().map_err(to_py)?;
    let fl_maps = fl_maps.unwrap_or_else(|| vec!["empty".into(), "collect-multi-u".into()]);
    let load = |name: &str| crate::map::load_arg(name, None);
    let options = ftrnav_eval::suites::SuiteOptions { barn_dir, ..ftrnav_eval::suites::SuiteOptions::default() };
    let maps = RefineMaps {
        dense: load(dense_map)?,
        mixed: load(mixed_map)?,
        fl: if config.fl_sequences == 0 {
            Vec::new()
        } else {
            fl_maps.iter().map(|n| load(n)).collect::<PyResult<_>>()?
        },
        test: load(test_map)?,
        validation: ftrnav_eval::suites::validation_maps(&validation_suites.unwrap_or_default(), &options)
            .map_err(to_py)?,
    };
    let learned: Vec<_> =
        [&maps.dense, &maps.mixed, &maps.test].into_iter().chain(&maps.fl).chain(&maps.validation).cloned().collect();
    guard(ftrnav_map::check_learning_use(&learned, "refine", allow_test_maps))?;
    let initial = Model::load(&model).map_err(to_py)?;
    if out.join(ftrnav_refine::checkpoint::STATE_FILE).exists() && !resume {
        return Err(bad(format!(
            "{}: already holds a refinement (state.json); pass resume=True to continue it, or choose another out",
            out.display()
        )));
    }
    let summary = py.detach(|| {
        on_threads(threads, || {
            let mut refiner = Refiner::new(config, maps).map_err(to_py)?;
            refiner.run(&initial, &out, RunOptions { resume, stop_after }, &mut ()).map_err(to_py)
        })
    })?;
    let s = &summary.state;
    to_object(
        py,
        &RefineReport {
            out: &out,
            complete: summary.complete,
            ran: summary.ran,
            last_iteration: s.last_iteration,
            current_digest: &s.current_digest,
            best_iteration: s.best_iteration,
            best_digest: s.best_digest.as_deref(),
            curve: &s.curve,
        },
    )
}

/// Tells glibc's allocator to keep freed memory for reuse in this process
/// (`ftrnav_lstm::keep_freed_memory`; nothing elsewhere). Training frees
/// and reallocates megabytes every step; without it glibc unmaps and
/// faults them in again. The module never calls it on its own: it changes
/// the allocator of the whole interpreter. A sweep's Ray workers call it.
#[pyfunction]
pub fn keep_freed_memory() {
    ftrnav_lstm::keep_freed_memory();
}

/// The refinement's default settings, as JSON (the field names `refine`'s
/// `config` takes).
#[pyfunction]
pub fn refine_defaults() -> PyResult<String> {
    serde_json::to_string(&RefineConfig::default()).map_err(to_py)
}

/// The defaults with the fields of `json` over them; an unknown field or a
/// value of the wrong type is refused with its name.
fn refine_config(json: Option<&str>) -> PyResult<RefineConfig> {
    let Some(json) = json else { return Ok(RefineConfig::default()) };
    let given: serde_json::Value = serde_json::from_str(json).map_err(|e| bad(format!("config: {e}")))?;
    let serde_json::Value::Object(given) = given else { return Err(bad("config: expected a dict")) };
    let mut merged = serde_json::to_value(RefineConfig::default()).map_err(to_py)?;
    if let serde_json::Value::Object(m) = &mut merged {
        m.extend(given);
    }
    serde_json::from_value(merged).map_err(|e| bad(format!("config: {e}")))
}
