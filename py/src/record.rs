//! Episode records as dicts of numpy arrays.

use ftrnav_world::{EpisodeRecord, Observation};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::bad;

/// Rows of equal length as an `(len(rows), width)` array (also when empty).
pub fn matrix<'py, T: numpy::Element + Clone>(
    py: Python<'py>,
    rows: Vec<Vec<T>>,
    width: usize,
) -> PyResult<Bound<'py, PyArray2<T>>> {
    if rows.is_empty() {
        return Ok(PyArray2::zeros(py, [0, width], false));
    }
    PyArray2::from_vec2(py, &rows).map_err(|e| bad(format!("ragged rows: {e}")))
}

/// The dict behind `ftrnav.EpisodeRecord`: scalars, then per-step arrays.
/// `poses` has one more row than the steps: the final pose.
pub fn record_dict<'py>(py: Python<'py>, rec: &EpisodeRecord) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let s = &rec.summary;
    d.set_item("map", &rec.map)?;
    d.set_item("controller", &rec.controller)?;
    d.set_item("seed", rec.seed)?;
    d.set_item("outcome", rec.outcome.as_str())?;
    d.set_item("steps", s.steps)?;
    d.set_item("path_length", s.path_length)?;
    d.set_item("turn_max", s.turn_max)?;
    d.set_item("turn_mean", s.turn_mean)?;
    d.set_item("decision_us_mean", s.decision_us_mean)?;
    d.set_item("digest", rec.digest())?;
    let t = &rec.task;
    d.set_item("start", PyArray1::from_vec(py, vec![t.start.x, t.start.y, t.start.theta]))?;
    d.set_item("goal", PyArray1::from_vec(py, t.goal.to_vec()))?;
    let f = rec.final_pose;
    let poses = rec.steps.iter().map(|s| vec![s.pose.x, s.pose.y, s.pose.theta]).chain([vec![f.x, f.y, f.theta]]);
    d.set_item("poses", matrix(py, poses.collect(), 3)?)?;
    let beams = rec.steps.first().map_or(0, |s| s.scan.len());
    d.set_item("scans", matrix(py, rec.steps.iter().map(|s| s.scan.clone()).collect(), beams)?)?;
    d.set_item("features", matrix(py, rec.steps.iter().map(|s| s.features.to_array().to_vec()).collect(), 7)?)?;
    d.set_item("actions", matrix(py, rec.steps.iter().map(|s| vec![s.action.v, s.action.omega]).collect(), 2)?)?;
    let us: Vec<f64> = rec.steps.iter().map(|s| s.decision_ns as f64 / 1000.0).collect();
    d.set_item("decision_us", PyArray1::from_vec(py, us))?;
    Ok(d)
}

/// One observation as a dict: step, pose, goal, scan, features.
pub fn observation_dict<'py>(py: Python<'py>, obs: &Observation<'_>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("step", obs.step)?;
    d.set_item("pose", PyArray1::from_vec(py, vec![obs.pose.x, obs.pose.y, obs.pose.theta]))?;
    d.set_item("goal", PyArray1::from_vec(py, vec![obs.goal.x, obs.goal.y]))?;
    d.set_item("scan", PyArray1::from_slice(py, obs.scan))?;
    d.set_item("features", PyArray1::from_vec(py, obs.features.to_array().to_vec()))?;
    Ok(d)
}
