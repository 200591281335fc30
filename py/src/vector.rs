//! `VecNav`: [`ftrnav_world::vector::VectorEnv`] for `ftrnav.gym`'s vector
//! environment — numpy arrays in and out, the GIL released while stepping.

use ftrnav_world::Outcome;
use ftrnav_world::vector::{ActionKind, ObservationKind, RewardWeights, StepOutput, VectorEnv, VectorSettings};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::errors::{bad, to_py};
use crate::map::PyMap;

/// `N` navigation episodes stepped together (see `ftrnav.gym.NavVectorEnv`).
#[pyclass(module = "ftrnav._ftrnav", name = "VecNav")]
pub struct VecNav {
    env: VectorEnv,
    out: StepOutput,
    /// The observation space's bounds, per observation number.
    low: Vec<f32>,
    high: Vec<f32>,
}

impl VecNav {
    /// Clips every row of `obs` to the observation space.
    fn clip(&self, obs: &mut [f32]) {
        for row in obs.chunks_mut(self.low.len()) {
            for ((v, lo), hi) in row.iter_mut().zip(&self.low).zip(&self.high) {
                *v = v.clamp(*lo, *hi);
            }
        }
    }
}

/// Outcome codes of `step`'s last array.
fn code(o: Option<Outcome>) -> u8 {
    match o {
        None => 0,
        Some(Outcome::Reached) => 1,
        Some(Outcome::Collision) => 2,
        Some(Outcome::Timeout) => 3,
    }
}

#[pymethods]
impl VecNav {
    #[new]
    #[pyo3(signature = (maps, num_envs, low, high, observation = "features", action = "omega", progress_weight = 1.0, step_cost = 0.01, success_bonus = 10.0, collision_penalty = -10.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        maps: Vec<PyRef<'_, PyMap>>,
        num_envs: usize,
        low: Vec<f32>,
        high: Vec<f32>,
        observation: &str,
        action: &str,
        progress_weight: f32,
        step_cost: f32,
        success_bonus: f32,
        collision_penalty: f32,
    ) -> PyResult<Self> {
        let observation = match observation {
            "features" => ObservationKind::Features,
            "scan" => ObservationKind::Scan,
            other => return Err(bad(format!("observation must be 'features' or 'scan', got {other:?}"))),
        };
        let action = match action {
            "omega" => ActionKind::Omega,
            "v_omega" => ActionKind::VOmega,
            other => return Err(bad(format!("action must be 'omega' or 'v_omega', got {other:?}"))),
        };
        let reward = RewardWeights {
            progress: progress_weight,
            step_cost,
            success: success_bonus,
            collision: collision_penalty,
        };
        if ![progress_weight, step_cost, success_bonus, collision_penalty].iter().all(|w| w.is_finite()) {
            return Err(bad("reward weights must be finite numbers"));
        }
        let maps = maps.iter().map(|m| (*m.map).clone()).collect();
        let env = VectorEnv::new(maps, num_envs, VectorSettings { observation, action, reward }).map_err(to_py)?;
        let d = env.observation_len();
        if low.len() != d || high.len() != d {
            return Err(bad(format!(
                "low and high must have {d} numbers (the observation's), got {} and {}",
                low.len(),
                high.len()
            )));
        }
        let out = StepOutput::new(num_envs, d);
        Ok(VecNav { env, out, low, high })
    }

    /// Sub-environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.env.len()
    }

    /// Numbers per observation.
    #[getter]
    fn observation_len(&self) -> usize {
        self.env.observation_len()
    }

    /// Starts every sub-environment afresh; returns the observations
    /// (`num_envs × observation_len`, float32).
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let (n, d) = (self.env.len(), self.env.observation_len());
        let mut obs = vec![0.0; n * d];
        let env = &mut self.env;
        py.detach(|| env.reset(seed, &mut obs)).map_err(to_py)?;
        self.clip(&mut obs);
        PyArray1::from_vec(py, obs).reshape([n, d])
    }

    /// One step of every sub-environment (`actions`: `num_envs ×
    /// action_len`, float32). Returns observations (clipped to the space),
    /// rewards (float64), terminated, truncated, which sub-environments
    /// this step reset, the outcome codes (0 running, 1 reached, 2
    /// collision, 3 timeout) and, when some sub-environment was reset,
    /// every task (`num_envs × 5`; else `None`).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Option<Bound<'py, PyArray1<u8>>>,
        Option<Bound<'py, PyArray2<f32>>>,
    )> {
        let (n, d, a) = (self.env.len(), self.env.observation_len(), self.env.action_len());
        let view = actions.as_array();
        if view.shape() != [n, a] {
            return Err(bad(format!("actions must have shape ({n}, {a}), got {:?}", view.shape())));
        }
        let flat: Vec<f32> = match view.as_slice() {
            Some(s) => s.to_vec(),
            None => view.iter().copied().collect(),
        };
        let (env, out) = (&mut self.env, &mut self.out);
        py.detach(|| env.step(&flat, out)).map_err(to_py)?;
        let mut obs = std::mem::take(&mut self.out.observations);
        self.clip(&mut obs);
        let tasks = if self.out.reset.iter().any(|r| *r) { Some(self.tasks(py)?.1) } else { None };
        let observations = PyArray1::from_slice(py, &obs).reshape([n, d])?;
        self.out.observations = obs;
        let out = &self.out;
        Ok((
            observations,
            PyArray1::from_vec(py, out.rewards.iter().map(|r| f64::from(*r)).collect()),
            PyArray1::from_slice(py, &out.terminated),
            PyArray1::from_slice(py, &out.truncated),
            PyArray1::from_slice(py, &out.reset),
            out.outcome
                .iter()
                .any(Option::is_some)
                .then(|| PyArray1::from_vec(py, out.outcome.iter().map(|o| code(*o)).collect())),
            tasks,
        ))
    }

    /// Each sub-environment's map (index into the maps given) and task:
    /// `(maps, tasks)` with `tasks` a `num_envs × 5` float32 array of start
    /// x, y, θ and goal x, y.
    fn tasks<'py>(&self, py: Python<'py>) -> PyResult<(Vec<usize>, Bound<'py, PyArray2<f32>>)> {
        let tasks = self.env.tasks();
        if tasks.iter().any(|(_, t)| t.is_none()) {
            return Err(bad("no episode yet: call reset() first"));
        }
        let maps = tasks.iter().map(|(m, _)| *m).collect();
        let rows: Vec<_> = tasks.into_iter().filter_map(|(_, t)| t).collect();
        Ok((maps, crate::map::tasks_array(py, &rows)?))
    }
}
