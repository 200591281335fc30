//! `ftrnav._ftrnav`: the native part of the `ftrnav` Python package.
//!
//! Only conversions and error mapping live here; every behaviour is the
//! Rust crates' own. The pure-Python package (`py/python/ftrnav`) wraps
//! these functions into its documented API and `.pyi` stubs.
//!
//! - Maps: [`map::PyMap`] (`load_map`, `map_from_toml`, `shipped_maps`).
//! - Episodes: [`sim::Simulator`] (one step at a time) and `run_episode`
//!   (a built-in controller, or a Python callable); [`vector::VecNav`], many
//!   episodes stepped together (the Gymnasium vector environment).
//! - Files: `read_dataset`, `read_log`, `collect`.
//! - The live view: [`live::PyLiveView`] (`LiveView`), which
//!   `run_episode(live=…)` and `Simulator(live=…)` stream to.
//! - `evaluate`: the CLI's suites; returns the report's JSON text.
//! - Training: `pretrain`, `refine`, and the L25 study's `oed_settings`
//!   and `oed_report` (the sweeps of `ftrnav.sweep` call these);
//!   `keep_freed_memory` for a process that trains.
//!
//! Errors: a missing file raises `FileNotFoundError`; everything else the
//! crates reject raises [`errors::FtrnavError`] (a `ValueError`) with the
//! crate's message, file name included. Long runs release the GIL.

mod data;
mod errors;
mod eval;
mod live;
mod map;
mod record;
mod sim;
mod train;
mod vector;

use pyo3::prelude::*;

/// Runs `work` on a pool of `threads` worker threads (default: rayon's
/// global pool). Results never depend on the count.
pub(crate) fn on_threads<T: Send>(threads: Option<usize>, work: impl FnOnce() -> PyResult<T> + Send) -> PyResult<T> {
    match threads {
        None => work(),
        Some(0) => Err(errors::bad("threads must be at least 1")),
        Some(n) => rayon::ThreadPoolBuilder::new().num_threads(n).build().map_err(errors::to_py)?.install(work),
    }
}

/// The native module.
#[pymodule]
fn _ftrnav(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("FEATURE_NAMES", ftrnav_world::FEATURE_NAMES.to_vec())?;
    m.add("FtrnavError", m.py().get_type::<errors::FtrnavError>())?;
    m.add_class::<map::PyMap>()?;
    m.add_class::<sim::Simulator>()?;
    m.add_class::<vector::VecNav>()?;
    m.add_class::<live::PyLiveView>()?;
    m.add_function(wrap_pyfunction!(map::load_map, m)?)?;
    m.add_function(wrap_pyfunction!(map::map_from_toml, m)?)?;
    m.add_function(wrap_pyfunction!(map::shipped_maps, m)?)?;
    m.add_function(wrap_pyfunction!(sim::run_episode, m)?)?;
    m.add_function(wrap_pyfunction!(sim::controller_names, m)?)?;
    m.add_function(wrap_pyfunction!(data::read_dataset, m)?)?;
    m.add_function(wrap_pyfunction!(data::read_log, m)?)?;
    m.add_function(wrap_pyfunction!(data::collect, m)?)?;
    m.add_function(wrap_pyfunction!(eval::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(train::pretrain, m)?)?;
    m.add_function(wrap_pyfunction!(train::oed_settings, m)?)?;
    m.add_function(wrap_pyfunction!(train::oed_report, m)?)?;
    m.add_function(wrap_pyfunction!(train::refine, m)?)?;
    m.add_function(wrap_pyfunction!(train::refine_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(train::keep_freed_memory, m)?)?;
    Ok(())
}
