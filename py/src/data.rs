//! Files: training datasets (`collect`'s MCAP) and episode logs
//! (`--record`'s MCAP).

use std::path::PathBuf;

use ftrnav_data::{CollectConfig, Dataset, Split, read_log as read_log_file};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors::{bad, must_exist, to_object, to_py};
use crate::record::matrix;

/// One sequence as a dict: its metadata fields, `features` `(T, 7)` and
/// `omega` `(T,)` (the teacher's turn at each step).
fn sequence_dict<'py>(py: Python<'py>, seq: &ftrnav_data::Sequence) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let meta = to_object(py, &seq.meta)?;
    d.update(meta.bind(py).cast::<pyo3::types::PyMapping>()?)?;
    d.set_item("features", matrix(py, seq.inputs.iter().map(|r| r.to_vec()).collect(), 7)?)?;
    d.set_item("omega", PyArray1::from_slice(py, &seq.omega))?;
    Ok(d)
}

/// `{"info": …, "digest": …, "train": [sequence…], "test": [sequence…]}`.
fn dataset_dict<'py>(py: Python<'py>, ds: &Dataset) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("info", to_object(py, &ds.info)?)?;
    d.set_item("digest", ds.digest())?;
    for (key, split) in [("train", Split::Train), ("test", Split::Test)] {
        let list = PyList::empty(py);
        for seq in ds.split(split) {
            list.append(sequence_dict(py, seq)?)?;
        }
        d.set_item(key, list)?;
    }
    Ok(d)
}

/// Reads a training dataset written by `ftrnav collect`.
#[pyfunction]
pub fn read_dataset<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    must_exist(&path)?;
    let ds = py.detach(|| Dataset::read_mcap(&path)).map_err(to_py)?;
    dataset_dict(py, &ds)
}

/// Reads an episode log written with `--record`: file metadata, channel
/// counts, the episodes' metadata, and one column per step field over all
/// episodes (`episode`, `step`, `pose`, `scan`, `features`, `action`,
/// `decision_us`).
#[pyfunction]
pub fn read_log<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    must_exist(&path)?;
    let log = py.detach(|| read_log_file(&path)).map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("meta", log.meta.clone())?;
    d.set_item("channels", log.channels.clone())?;
    d.set_item("schemas", log.schemas.clone())?;
    let episodes = PyList::empty(py);
    let (mut ep, mut step, mut pose, mut scan, mut feat, mut act, mut us) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let beams = log.episodes.iter().flat_map(|e| e.steps.first()).next().map_or(0, |s| s.scan.len());
    for e in &log.episodes {
        let m = PyDict::new(py);
        m.set_item("index", e.index)?;
        m.set_item("steps", e.steps.len())?;
        m.set_item("meta", e.meta.clone())?;
        episodes.append(m)?;
        for s in &e.steps {
            if s.scan.len() != beams {
                return Err(bad(format!(
                    "{}: episode {} has {}-beam scans, an earlier one {beams}; read such logs episode by episode",
                    path.display(),
                    e.index,
                    s.scan.len()
                )));
            }
            ep.push(e.index);
            step.push(s.step);
            pose.push(vec![s.pose.x, s.pose.y, s.pose.theta]);
            scan.push(s.scan.clone());
            feat.push(s.features.to_vec());
            act.push(vec![s.action.0, s.action.1]);
            us.push(s.decision_ns as f64 / 1000.0);
        }
    }
    d.set_item("episodes", episodes)?;
    d.set_item("episode", PyArray1::from_vec(py, ep))?;
    d.set_item("step", PyArray1::from_vec(py, step))?;
    d.set_item("pose", matrix(py, pose, 3)?)?;
    d.set_item("scan", matrix(py, scan, beams)?)?;
    d.set_item("features", matrix(py, feat, 7)?)?;
    d.set_item("action", matrix(py, act, 2)?)?;
    d.set_item("decision_us", PyArray1::from_vec(py, us))?;
    Ok(d)
}

/// Runs the teacher controllers and writes a training dataset (as
/// `ftrnav collect`); returns what it wrote, as `read_dataset` would.
#[pyfunction]
#[pyo3(signature = (out, maps = None, episodes = 150, test_episodes = 30, seed = 0, controllers = None, keep_failures = false, mirror = true, allow_test_maps = false, threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn collect<'py>(
    py: Python<'py>,
    out: PathBuf,
    maps: Option<Vec<String>>,
    episodes: usize,
    test_episodes: usize,
    seed: u64,
    controllers: Option<Vec<String>>,
    keep_failures: bool,
    mirror: bool,
    allow_test_maps: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    if episodes == 0 {
        return Err(bad("episodes must be at least 1"));
    }
    let names = maps.unwrap_or_else(|| ftrnav_data::DEFAULT_COLLECT_MAPS.split(',').map(str::to_string).collect());
    let maps = names.iter().map(|n| crate::map::load_arg(n, None)).collect::<PyResult<Vec<_>>>()?;
    ftrnav_map::check_learning_use(&maps, "collect", allow_test_maps)
        .map_err(|e| bad(e.to_string().replace("`allow_test_maps`", "allow_test_maps=True")))?;
    let defaults = CollectConfig::default();
    let config = CollectConfig {
        episodes,
        test_episodes,
        seed,
        controllers: controllers.unwrap_or(defaults.controllers.clone()),
        keep_failures,
        mirror,
        ..defaults
    };
    let makers = ftrnav_controllers::controllers(&config.controllers).map_err(to_py)?;
    let ds = py.detach(|| {
        crate::on_threads(threads, || {
            let ds = ftrnav_data::collect(&maps, &config, &makers, &mut |_| {}).map_err(|e| bad(e.to_string()))?;
            ds.write_mcap(&out).map_err(|e| bad(e.to_string()))?;
            Ok(ds)
        })
    })?;
    dataset_dict(py, &ds)
}
