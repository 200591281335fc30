//! Maps: loading any supported format, information, and a raster.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use ftrnav_geom::Vec2;
use ftrnav_map::Map;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyFileNotFoundError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{bad, to_object, to_py};

/// A map (static obstacles, moving obstacles, start–goal pairs, robot
/// profile). Immutable; share it between simulators freely.
#[pyclass(module = "ftrnav._ftrnav", name = "Map", frozen)]
pub struct PyMap {
    pub map: Arc<Map>,
}

impl PyMap {
    pub fn new(map: Map) -> PyMap {
        PyMap { map: Arc::new(map) }
    }
}

/// The map's tasks as rows `(x, y, theta, goal_x, goal_y)`.
pub fn tasks_array<'py>(py: Python<'py>, tasks: &[ftrnav_map::StartGoal]) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let rows: Vec<Vec<f32>> =
        tasks.iter().map(|t| vec![t.start.x, t.start.y, t.start.theta, t.goal[0], t.goal[1]]).collect();
    if rows.is_empty() {
        return Ok(PyArray2::zeros(py, [0, 5], false));
    }
    PyArray2::from_vec2(py, &rows).map_err(|e| bad(e.to_string()))
}

#[pymethods]
impl PyMap {
    /// The map's name.
    #[getter]
    fn name(&self) -> &str {
        &self.map.name
    }

    /// Free-text description.
    #[getter]
    fn description(&self) -> &str {
        &self.map.description
    }

    /// `((xmin, ymin), (xmax, ymax))` in metres.
    #[getter]
    fn bounds(&self) -> ((f32, f32), (f32, f32)) {
        let b = &self.map.bounds;
        ((b.min[0], b.min[1]), (b.max[0], b.max[1]))
    }

    /// `(xmin, xmax, ymin, ymax)`: matplotlib's `imshow(extent=…)`.
    #[getter]
    fn extent(&self) -> (f32, f32, f32, f32) {
        let b = &self.map.bounds;
        (b.min[0], b.max[0], b.min[1], b.max[1])
    }

    /// Number of static obstacles.
    #[getter]
    fn obstacle_count(&self) -> usize {
        self.map.obstacles.len()
    }

    /// Number of moving obstacles.
    #[getter]
    fn mover_count(&self) -> usize {
        self.map.movers.len()
    }

    /// The robot profile in force on this map, as a dict.
    #[getter]
    fn profile(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_object(py, &self.map.robot_profile())
    }

    /// The map's start–goal tasks (fixed pairs, then sampled ones) as an
    /// `(N, 5)` float32 array of rows `(x, y, theta, goal_x, goal_y)`.
    fn tasks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let tasks = self.map.pairs(&self.map.robot_profile()).map_err(to_py)?;
        tasks_array(py, &tasks)
    }

    /// `count` free start–goal tasks drawn by the seeded sampler (the
    /// map's own settings when it has a sampler, else the defaults with a
    /// minimum separation of at most 40 % of the map's diagonal).
    #[pyo3(signature = (count, seed = 0))]
    fn sample_tasks<'py>(&self, py: Python<'py>, count: usize, seed: u64) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let sampler = ftrnav_map::Sampler::for_map(&self.map, count, seed);
        let map = self.map.clone();
        let tasks = py.detach(|| sampler.sample(&map, &map.robot_profile(), seed)).map_err(to_py)?;
        tasks_array(py, &tasks)
    }

    /// Occupancy of the static obstacles (bounds included) on a grid of
    /// `resolution` metres: a `(rows, cols)` uint8 array, 1 = occupied,
    /// row 0 at `ymin` (plot with `imshow(origin="lower", extent=map.extent)`).
    #[pyo3(signature = (resolution = 0.05))]
    fn raster<'py>(&self, py: Python<'py>, resolution: f32) -> PyResult<Bound<'py, PyArray2<u8>>> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(bad(format!("resolution must be a positive number of metres, got {resolution}")));
        }
        let b = self.map.bounds;
        let [w, h] = b.size();
        let (cols, rows) = ((w / resolution).ceil() as usize, (h / resolution).ceil() as usize);
        if cols.saturating_mul(rows) > 50_000_000 {
            return Err(bad(format!("resolution {resolution} m gives {cols}×{rows} cells; use a coarser one")));
        }
        let scene = self.map.static_scene().map_err(to_py)?;
        let cells = py.detach(|| {
            let mut cells = vec![0u8; rows * cols];
            for r in 0..rows {
                let y = b.min[1] + (r as f32 + 0.5) * resolution;
                for c in 0..cols {
                    let x = b.min[0] + (c as f32 + 0.5) * resolution;
                    cells[r * cols + c] = u8::from(scene.distance_to_point(Vec2::new(x, y)) <= 0.0);
                }
            }
            cells
        });
        PyArray1::from_vec(py, cells).reshape([rows, cols]).map_err(|e| bad(e.to_string()))
    }

    /// The map as native TOML text.
    fn to_toml(&self) -> String {
        self.map.to_toml_string()
    }

    /// The map mirrored top to bottom (`y → ymin + ymax − y`), as
    /// `collect` mirrors its episodes: left turns become right turns.
    fn mirrored(&self) -> PyMap {
        PyMap::new(self.map.mirrored())
    }

    /// Name, protocol split, description, bounds, counts and robot
    /// profile, as a dict.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("name", &self.map.name)?;
        d.set_item("split", self.map.split().as_str())?;
        d.set_item("description", &self.map.description)?;
        d.set_item("bounds", self.bounds())?;
        d.set_item("obstacles", self.map.obstacles.len())?;
        d.set_item("movers", self.map.movers.len())?;
        d.set_item("fixed_pairs", self.map.pairs.len())?;
        d.set_item("sampled_pairs", self.map.sampler.as_ref().map_or(0, |s| s.count))?;
        d.set_item("profile", self.profile(py)?)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let b = &self.map.bounds;
        format!(
            "Map(name={:?}, bounds=(({}, {}), ({}, {})), obstacles={}, movers={})",
            self.map.name,
            b.min[0],
            b.min[1],
            b.max[0],
            b.max[1],
            self.map.obstacles.len(),
            self.map.movers.len()
        )
    }
}

/// True when `arg` names a file rather than a shipped map.
fn is_path(arg: &str) -> bool {
    Path::new(arg).extension().is_some() || arg.contains('/') || arg.contains(std::path::MAIN_SEPARATOR)
}

/// Loads a map: a file of any supported format (native TOML, ROS YAML,
/// BARN grid, MovingAI map or scenario) or a shipped map's name.
#[pyfunction]
#[pyo3(signature = (path, scale = None))]
pub fn load_map(py: Python<'_>, path: PathBuf, scale: Option<f32>) -> PyResult<PyMap> {
    let arg = path.to_string_lossy().into_owned();
    let map = py.detach(|| load_arg(&arg, scale))?;
    Ok(PyMap::new(map))
}

/// A map by file or shipped name; a missing file or unknown name is
/// `FileNotFoundError`.
pub fn load_arg(arg: &str, scale: Option<f32>) -> PyResult<Map> {
    let path = Path::new(arg);
    if is_path(arg) && !path.exists() {
        return Err(PyFileNotFoundError::new_err(format!("{arg}: no such map file")));
    }
    if !is_path(arg) && !path.exists() && !ftrnav_map::shipped::NAMES.contains(&arg) {
        return Err(PyFileNotFoundError::new_err(format!(
            "{arg}: not a file, and no shipped map of that name (shipped: {})",
            ftrnav_map::shipped::NAMES.join(", ")
        )));
    }
    ftrnav_map::load_named(arg, scale).map_err(to_py)
}

/// A map from native TOML text; `origin` names it in error messages.
#[pyfunction]
#[pyo3(signature = (text, origin = "<string>"))]
pub fn map_from_toml(text: &str, origin: &str) -> PyResult<PyMap> {
    Map::from_toml_str(text, origin).map(PyMap::new).map_err(to_py)
}

/// The names of the maps shipped with ftrnav.
#[pyfunction]
pub fn shipped_maps() -> Vec<&'static str> {
    ftrnav_map::shipped::NAMES.to_vec()
}
