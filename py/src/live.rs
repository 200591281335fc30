//! The live view: [`PyLiveView`] (`ftrnav.LiveView`), a Foxglove
//! WebSocket server that `run_episode(live=…)` and `Simulator(live=…)`
//! stream to.

use std::sync::Arc;
use std::time::{Duration, Instant};

use ftrnav_data::LiveView;
use pyo3::prelude::*;

use crate::errors::{bad, to_py};

/// A Foxglove WebSocket server for episodes; see `ftrnav.LiveView`.
#[pyclass(module = "ftrnav._ftrnav", name = "LiveView")]
pub struct PyLiveView {
    pub(crate) view: Option<Arc<LiveView>>,
}

impl PyLiveView {
    /// The running view, or an error once closed.
    pub(crate) fn get(&self) -> PyResult<Arc<LiveView>> {
        self.view.clone().ok_or_else(|| bad("this LiveView is closed"))
    }
}

/// Waits in slices of 0.1 s with the GIL released, so Ctrl-C interrupts.
fn wait(py: Python<'_>, timeout: Option<f64>, mut poll: impl FnMut(Duration) -> bool + Send) -> PyResult<bool> {
    if let Some(t) = timeout
        && !(t.is_finite() && t >= 0.0)
    {
        return Err(bad(format!("timeout must be a number of seconds, 0 or more, got {t}")));
    }
    let deadline = timeout.map(|t| Instant::now() + Duration::from_secs_f64(t));
    loop {
        let slice = match deadline {
            Some(d) => d.saturating_duration_since(Instant::now()).min(Duration::from_millis(100)),
            None => Duration::from_millis(100),
        };
        if py.detach(|| poll(slice)) {
            return Ok(true);
        }
        py.check_signals()?;
        if deadline.is_some_and(|d| Instant::now() >= d) {
            return Ok(false);
        }
    }
}

impl Drop for PyLiveView {
    fn drop(&mut self) {
        if let Some(view) = self.view.take() {
            // Collected with the GIL held: let go of the view without it (a
            // Simulator may still hold it; the last holder stops the server).
            Python::attach(|py| py.detach(move || drop(view)));
        }
    }
}

#[pymethods]
impl PyLiveView {
    /// Starts the server on `address` (`HOST:PORT`; port 0 picks a free
    /// one). `rate`: steps per second at which `run_episode` plays an
    /// episode (0: unpaced).
    #[new]
    #[pyo3(signature = (address = ftrnav_data::live::DEFAULT_ADDR, rate = ftrnav_data::live::DEFAULT_RATE))]
    fn new(py: Python<'_>, address: &str, rate: f32) -> PyResult<Self> {
        let view = py.detach(|| LiveView::start(address, rate)).map_err(to_py)?;
        Ok(PyLiveView { view: Some(Arc::new(view)) })
    }

    /// `ws://HOST:PORT`.
    #[getter]
    fn url(&self) -> PyResult<String> {
        Ok(self.get()?.url())
    }

    /// The port it listens on.
    #[getter]
    fn port(&self) -> PyResult<u16> {
        Ok(self.get()?.port())
    }

    /// Steps per second of `run_episode(live=…)`.
    #[getter]
    fn rate(&self) -> PyResult<f32> {
        Ok(self.get()?.rate())
    }

    /// A link that opens the Foxglove app on this server.
    #[getter]
    fn app_url(&self) -> PyResult<String> {
        Ok(self.get()?.app_url())
    }

    /// Clients connected now.
    #[getter]
    fn clients(&self) -> PyResult<usize> {
        Ok(self.get()?.clients())
    }

    /// Subscriptions now (one per client and topic).
    #[getter]
    fn subscriptions(&self) -> PyResult<usize> {
        Ok(self.get()?.subscriptions())
    }

    /// Waits until a client subscribes to a topic (at most `timeout`
    /// seconds); whether one did.
    #[pyo3(signature = (timeout = None))]
    fn wait_for_client(&self, py: Python<'_>, timeout: Option<f64>) -> PyResult<bool> {
        let view = self.get()?;
        wait(py, timeout, |slice| view.wait_for_subscriber(Some(slice)))
    }

    /// Waits until no client is connected (at most `timeout` seconds);
    /// whether none is.
    #[pyo3(signature = (timeout = None))]
    fn wait_until_no_clients(&self, py: Python<'_>, timeout: Option<f64>) -> PyResult<bool> {
        let view = self.get()?;
        wait(py, timeout, |slice| view.wait_until_no_clients(Some(slice)))
    }

    /// Stops the server, also while a `Simulator` still holds the view
    /// (its later steps then go nowhere); also done when the object is
    /// collected.
    fn close(&mut self, py: Python<'_>) {
        if let Some(view) = self.view.take() {
            py.detach(move || view.close());
        }
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    #[pyo3(signature = (*_args))]
    fn __exit__(&mut self, py: Python<'_>, _args: &Bound<'_, pyo3::types::PyTuple>) {
        self.close(py);
    }

    fn __repr__(&self) -> String {
        match &self.view {
            Some(v) => format!("LiveView({:?}, rate={})", v.url(), v.rate()),
            None => "LiveView(closed)".into(),
        }
    }
}
