//! Episodes: the step-by-step [`Simulator`] and `run_episode` with a
//! built-in controller or a Python callable.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use std::sync::atomic::{AtomicBool, Ordering};

use ftrnav_data::live::{LiveEpisode, LiveView};
use ftrnav_data::topics::Stage;
use ftrnav_map::{Map, RobotProfile, StartGoal, TaskChoice};
use ftrnav_world::{Action, Controller, ControllerError, Episode, EpisodeRecord, EpisodeSetup, Observation, World};
use numpy::PyArray1;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{bad, must_exist, to_object, to_py};
use crate::live::PyLiveView;
use crate::map::PyMap;
use crate::record::{observation_dict, record_dict};

/// The task of an episode: an explicit start (x, y[, theta in radians;
/// default facing the goal]) and goal (x, y), or else the map's task
/// number `pair`.
fn task_for(map: &Map, start: Option<Vec<f32>>, goal: Option<Vec<f32>>, pair: usize) -> PyResult<StartGoal> {
    // Python takes the heading in radians, as `choose` does.
    let choice = match (start, goal) {
        (Some(s), Some(g)) => TaskChoice::given(&s, &g).map_err(to_py)?,
        (None, None) => TaskChoice::Pair(pair),
        _ => return Err(bad("give both start and goal, or neither (to use the map's task `pair`)")),
    };
    StartGoal::choose(map, &choice).map_err(to_py)
}

/// A gym-style simulator: `reset` starts an episode, `step(v, omega)`
/// executes one command, `record()` gives everything so far.
#[pyclass(module = "ftrnav._ftrnav", name = "Simulator")]
pub struct Simulator {
    map: Arc<Map>,
    world: World,
    episode: Option<Episode>,
    name: String,
    /// The global planner of `global_planner="astar"`, and the carrot and
    /// features of the current observation it gave.
    planner: Option<ftrnav_baselines::CarrotPlanner>,
    local: Option<(ftrnav_geom::Vec2, ftrnav_world::Features)>,
    /// `live=`: the view, and the episode streamed on it.
    live: Option<(Arc<LiveView>, Option<LiveEpisode>)>,
    /// Episodes started (the `episode` of the live view's messages).
    episodes: u32,
}

/// Whether `global_planner` asks for the global planner (`"astar"`).
fn wants_global(global_planner: Option<&str>) -> PyResult<bool> {
    match global_planner {
        None => Ok(false),
        Some("astar") => Ok(true),
        Some(other) => Err(bad(format!("global_planner={other:?}: the only planner is \"astar\""))),
    }
}

impl Simulator {
    fn episode(&self) -> PyResult<&Episode> {
        self.episode.as_ref().ok_or_else(|| bad("no episode yet: call reset() first"))
    }

    /// Hands the current observation to the global planner, if any.
    fn plan(&mut self) -> PyResult<()> {
        if let (Some(planner), Some(ep)) = (self.planner.as_mut(), self.episode.as_ref()) {
            let local = planner.local(&ep.observation()).map_err(|e| bad(e.to_string()))?;
            self.local = Some((local.goal, local.features));
        }
        Ok(())
    }

    /// `live=`: the start of the episode just reset.
    fn stream_start(&mut self) {
        let (Some((view, live_ep)), Some(ep)) = (self.live.as_mut(), self.episode.as_ref()) else { return };
        let stage = Stage { map: &self.map, profile: self.world.profile(), episode: self.episodes.saturating_sub(1) };
        let g = ep.setup().goal;
        *live_ep = Some(view.begin(stage, [g.x, g.y]));
    }

    /// `live=`: the step just taken, and the end once the episode is over.
    fn stream_step(&mut self) -> PyResult<()> {
        let (Some((view, live_ep)), Some(ep)) = (self.live.as_mut(), self.episode.as_ref()) else { return Ok(()) };
        let stage = Stage { map: &self.map, profile: self.world.profile(), episode: self.episodes.saturating_sub(1) };
        if let (Some(le), Some(s)) = (live_ep.as_mut(), ep.steps().last()) {
            view.step(le, stage, s).map_err(to_py)?;
        }
        if ep.outcome().is_some()
            && let Some(le) = live_ep.take()
        {
            view.end(le, stage, ep.pose());
        }
        Ok(())
    }

    /// The observation dict; with a global planner, `features` point at
    /// the carrot, given as `carrot`, and `replans` counts the plans.
    fn observed<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = observation_dict(py, &self.episode()?.observation())?;
        if let (Some(planner), Some((carrot, features))) = (&self.planner, &self.local) {
            d.set_item("carrot", PyArray1::from_vec(py, vec![carrot.x, carrot.y]))?;
            d.set_item("features", PyArray1::from_vec(py, features.to_array().to_vec()))?;
            d.set_item("replans", planner.replans())?;
        }
        Ok(d)
    }
}

#[pymethods]
impl Simulator {
    /// A simulator on `map`; `name` is the controller name its records
    /// carry. `global_planner="astar"` runs the global planner on the
    /// known map (unmapped obstacles left out): each observation's
    /// `features` then point at the carrot (also given as `carrot`), as
    /// the local controller of `NAME+global` sees them. `live`: a
    /// `LiveView` that every step is streamed to as it is taken.
    #[new]
    #[pyo3(signature = (map, name = "python", global_planner = None, live = None))]
    fn new(
        map: &PyMap,
        name: &str,
        global_planner: Option<&str>,
        live: Option<PyRef<'_, PyLiveView>>,
    ) -> PyResult<Self> {
        let planner = wants_global(global_planner)?.then(ftrnav_baselines::CarrotPlanner::global);
        let world = World::new(&map.map).map_err(to_py)?;
        let live = live.map(|l| l.get()).transpose()?.map(|v| (v, None));
        Ok(Simulator {
            map: map.map.clone(),
            world,
            episode: None,
            name: name.to_string(),
            planner,
            local: None,
            live,
            episodes: 0,
        })
    }

    /// Starts an episode and returns its first observation. `seed` seeds
    /// the sensor noise (when the map's lidar has any).
    #[pyo3(signature = (start = None, goal = None, pair = 0, seed = 0))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        start: Option<Vec<f32>>,
        goal: Option<Vec<f32>>,
        pair: usize,
        seed: u64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let task = task_for(&self.map, start, goal, pair)?;
        let ep = Episode::start(&mut self.world, &task, seed, &self.name).map_err(to_py)?;
        if let Some(planner) = self.planner.as_mut() {
            planner.reset(&ep.setup());
        }
        self.episode = Some(ep);
        self.episodes += 1;
        self.stream_start();
        self.plan()?;
        self.observed(py)
    }

    /// The current observation (the terminal one once the episode ended).
    fn observation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.observed(py)
    }

    /// Executes `(v, omega)` for one step (clamped to the robot's limits).
    /// Returns the executed action, the distance travelled, whether it
    /// collided or reached the goal, the outcome (`None` while running)
    /// and the next observation.
    fn step<'py>(&mut self, py: Python<'py>, v: f32, omega: f32) -> PyResult<Bound<'py, PyDict>> {
        let ep = self.episode.as_mut().ok_or_else(|| bad("no episode yet: call reset() first"))?;
        let r = ep.apply(&mut self.world, Action { v, omega }, 0).map_err(to_py)?;
        let done = ep.steps().last().map(|s| s.action).unwrap_or_default();
        let outcome = ep.outcome().map(|o| o.as_str());
        self.stream_step()?;
        self.plan()?;
        let d = PyDict::new(py);
        d.set_item("action", (done.v, done.omega))?;
        d.set_item("travelled", r.travelled)?;
        d.set_item("collided", r.collided)?;
        d.set_item("reached", r.reached)?;
        d.set_item("outcome", outcome)?;
        d.set_item("observation", self.observed(py)?)?;
        Ok(d)
    }

    /// The speed the paper's speed law eq. (9) gives for turning by
    /// `omega` now (from the lidar reading in the new heading).
    fn speed_for(&self, omega: f32) -> PyResult<f32> {
        if !omega.is_finite() {
            return Err(bad(format!("omega must be finite, got {omega}")));
        }
        Ok(self.episode()?.observation().speed_for(omega))
    }

    /// The record of the episode so far (see `ftrnav.EpisodeRecord`).
    fn record<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        record_dict(py, &self.episode()?.clone().finish(&self.world))
    }

    /// How the episode ended (`"reached"`, `"collision"`, `"timeout"`), or
    /// `None` while it runs or before the first `reset`.
    #[getter]
    fn outcome(&self) -> Option<&'static str> {
        self.episode.as_ref().and_then(Episode::outcome).map(|o| o.as_str())
    }

    /// Steps taken in this episode.
    #[getter]
    fn steps(&self) -> usize {
        self.episode.as_ref().map_or(0, |e| e.steps().len())
    }

    /// The map.
    #[getter]
    fn map(&self) -> PyMap {
        PyMap { map: self.map.clone() }
    }

    /// The robot profile in force, as a dict.
    #[getter]
    fn profile(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_object(py, self.world.profile())
    }

    /// The lidar's beam angles (rad, rightmost first), float32.
    #[getter]
    fn beam_angles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, self.world.lidar().beam_angles())
    }
}

/// A Python callable `f(features, scan) -> (v, omega)` as a controller.
/// An optional `reset(start, goal)` method is called at each episode
/// start. The first exception it raises is kept and re-raised.
struct PyController {
    f: Py<PyAny>,
    name: String,
    error: Arc<Mutex<Option<PyErr>>>,
}

impl PyController {
    fn keep(&self, e: PyErr) -> ControllerError {
        let text = e.to_string();
        if let Ok(mut slot) = self.error.lock()
            && slot.is_none()
        {
            *slot = Some(e);
        }
        format!("the Python controller raised {text}").into()
    }
}

impl Controller for PyController {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self, setup: &EpisodeSetup<'_>) {
        Python::attach(|py| {
            let f = self.f.bind(py);
            match f.hasattr("reset") {
                Ok(true) => {
                    let start = (setup.start.x, setup.start.y, setup.start.theta);
                    if let Err(e) = f.call_method1("reset", (start, (setup.goal.x, setup.goal.y))) {
                        self.keep(e);
                    }
                }
                Ok(false) => {}
                Err(e) => {
                    self.keep(e);
                }
            }
        });
    }

    fn decide(&mut self, obs: &Observation<'_>) -> Result<Action, ControllerError> {
        Python::attach(|py| {
            if let Some(e) = self.error.lock().ok().and_then(|s| s.as_ref().map(|e| e.clone_ref(py))) {
                return Err(format!("the Python controller raised {e}").into());
            }
            let features = PyArray1::from_vec(py, obs.features.to_array().to_vec());
            let scan = PyArray1::from_slice(py, obs.scan);
            let out = self.f.bind(py).call1((features, scan)).map_err(|e| self.keep(e))?;
            // A tuple, list or array of two numbers.
            let pair = out.extract::<(f32, f32)>().ok().or_else(|| match out.extract::<Vec<f32>>() {
                Ok(v) if v.len() == 2 => Some((v[0], v[1])),
                _ => None,
            });
            let (v, omega) = pair.ok_or_else(|| {
                let got = out.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
                self.keep(PyTypeError::new_err(format!(
                    "controller `{}` must return (v, omega) as two numbers, got {got} at step {}",
                    self.name, obs.step
                )))
            })?;
            Ok(Action { v, omega })
        })
    }
}

/// The name a Python callable goes by in records.
fn callable_name(f: &Bound<'_, PyAny>) -> String {
    f.getattr("__name__")
        .and_then(|n| n.extract::<String>())
        .or_else(|_| f.get_type().name().map(|n| n.to_string()))
        .unwrap_or_else(|_| "python".into())
}

/// Plays `rec` on `view` at its pace with the GIL released; Ctrl-C stops
/// it (and raises `KeyboardInterrupt`).
fn play(py: Python<'_>, view: &LiveView, map: &Map, profile: &RobotProfile, rec: &EpisodeRecord) -> PyResult<()> {
    let stop = AtomicBool::new(false);
    let done = AtomicBool::new(false);
    std::thread::scope(|scope| -> PyResult<()> {
        let worker = scope.spawn(|| {
            let r = view.play(Stage { map, profile, episode: 0 }, rec, &stop);
            done.store(true, Ordering::Release);
            r
        });
        let mut interrupted = Ok(());
        while !done.load(Ordering::Acquire) {
            py.detach(|| std::thread::sleep(std::time::Duration::from_millis(50)));
            if let Err(e) = py.check_signals() {
                stop.store(true, Ordering::Relaxed);
                interrupted = Err(e);
                break;
            }
        }
        let played = py.detach(|| worker.join()).map_err(|_| bad("the live view panicked"))?;
        interrupted?;
        played.map(|_| ()).map_err(to_py)
    })
}

/// Runs one episode of `controller` (a built-in name or a callable) on
/// `map`. Optionally records it to an MCAP file, and plays it on a live
/// view.
#[pyfunction]
#[pyo3(signature = (map, controller, seed = 0, start = None, goal = None, pair = 0, model = None, record = None, global_planner = None, live = None))]
#[allow(clippy::too_many_arguments)]
pub fn run_episode<'py>(
    py: Python<'py>,
    map: &PyMap,
    controller: &Bound<'py, PyAny>,
    seed: u64,
    start: Option<Vec<f32>>,
    goal: Option<Vec<f32>>,
    pair: usize,
    model: Option<PathBuf>,
    record: Option<PathBuf>,
    global_planner: Option<String>,
    live: Option<PyRef<'py, PyLiveView>>,
) -> PyResult<Bound<'py, PyDict>> {
    let live = live.map(|l| l.get()).transpose()?;
    let global = wants_global(global_planner.as_deref())?;
    let task = task_for(&map.map, start, goal, pair)?;
    if global {
        ftrnav_baselines::check_plannable(&map.map, &task).map_err(|e| bad(format!("map `{}`: {e}", map.map.name)))?;
    }
    let mut world = World::new(&map.map).map_err(to_py)?;
    let rec = if let Ok(name) = controller.extract::<String>() {
        if let Some(m) = &model {
            must_exist(m)?;
        }
        let name = if global { ftrnav_controllers::with_global(&name).map_err(to_py)? } else { name };
        let factory = ftrnav_controllers::controller(&name, model.as_deref()).map_err(to_py)?;
        let mut ctl = factory.make();
        py.detach(|| ftrnav_world::run_episode(&mut world, &task, ctl.as_mut(), seed)).map_err(to_py)?
    } else if controller.is_callable() {
        let error = Arc::new(Mutex::new(None));
        let ctl =
            PyController { f: controller.clone().unbind(), name: callable_name(controller), error: error.clone() };
        let mut ctl: Box<dyn ftrnav_world::Controller> =
            if global { Box::new(ftrnav_baselines::Carrot::global(Box::new(ctl))) } else { Box::new(ctl) };
        let out = ftrnav_world::run_episode(&mut world, &task, ctl.as_mut(), seed);
        if let Some(e) = error.lock().ok().and_then(|mut s| s.take()) {
            return Err(e);
        }
        out.map_err(to_py)?
    } else {
        return Err(PyTypeError::new_err(format!(
            "controller must be a name ({}) or a callable f(features, scan) -> (v, omega)",
            ftrnav_controllers::controller_names().join(", ")
        )));
    };
    if let Some(path) = &record {
        let write = || -> Result<(), ftrnav_data::DataError> {
            let mut log = ftrnav_data::LogWriter::new(true)?;
            let extra = std::collections::BTreeMap::from([
                ("program_version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
                ("command".to_string(), "python run_episode".to_string()),
            ]);
            log.add_episode(0, &map.map, &rec, &extra)?;
            log.finish_to(path)
        };
        write().map_err(to_py)?;
    }
    if let Some(view) = live {
        play(py, &view, &map.map, world.profile(), &rec)?;
    }
    record_dict(py, &rec)
}

/// Every built-in controller name `run_episode` and `evaluate` accept.
#[pyfunction]
pub fn controller_names() -> Vec<&'static str> {
    ftrnav_controllers::controller_names()
}
