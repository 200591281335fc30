use candle_core::{DType, Tensor};
use ftrnav_world::{Action, Controller, ControllerError, EpisodeSetup, Observation};

use crate::LstmError;
use crate::kernel::Kernel;
use crate::model::{INPUTS, Model, Normalization, OMEGA_LIMIT};
use crate::net::Net;

/// The LSTM path planner of §3.2 as an engine [`Controller`], on the fast
/// hand-written kernel (see the crate docs for its speed and accuracy).
///
/// Each decision normalises the seven features, advances the LSTM by one
/// step, runs the FC head, clamps ω to ±π/2 and takes the linear speed
/// from eq. (9) ([`Observation::speed_for`]). The hidden state lives
/// across the steps of an episode and is zeroed by [`Controller::reset`].
/// Nothing is allocated per decision. A non-finite output (NaN features)
/// is returned as an error, which ends the episode.
///
/// An `L128F64` decision takes ~2.6 µs on this project's 2-core Xeon with
/// AVX-512 (~3 µs with AVX, ~5 µs with SSE2 only; release build; the
/// paper's LSTM_FT needed 25.6 ms), a quarter of the time of
/// [`CandlePlanner`]. Every instruction set gives bit-identical outputs.
#[derive(Debug, Clone)]
pub struct FastPlanner {
    name: String,
    kernel: Kernel,
}

impl FastPlanner {
    /// A planner over `model`'s weights, reported under `name` (e.g.
    /// `lstm`, `lstm-ft`, `lstm-ftr`).
    pub fn new(model: &Model, name: impl Into<String>) -> FastPlanner {
        FastPlanner { name: name.into(), kernel: Kernel::new(model) }
    }

    /// One step on a raw feature row (Table 3 order); returns ω clamped to
    /// ±π/2. Advances the hidden state.
    pub fn predict(&mut self, features: &[f32; INPUTS]) -> f32 {
        self.kernel.step(features)
    }

    /// Like [`FastPlanner::predict`] but without the clamp (for comparing
    /// with the training target).
    pub fn predict_raw(&mut self, features: &[f32; INPUTS]) -> f32 {
        self.kernel.step_raw(features)
    }

    /// Zeroes the hidden state.
    pub fn reset_state(&mut self) {
        self.kernel.reset();
    }
}

impl Controller for FastPlanner {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self, _setup: &EpisodeSetup<'_>) {
        self.kernel.reset();
    }

    fn decide(&mut self, obs: &Observation<'_>) -> Result<Action, ControllerError> {
        let omega = self.kernel.step(&obs.features.to_array());
        if !omega.is_finite() {
            return Err(format!("{}: the network output is not finite (features {:?})", self.name, obs.features).into());
        }
        Ok(Action { v: obs.speed_for(omega), omega })
    }
}

/// The same planner on candle tensors, one op at a time (~4× slower than
/// [`FastPlanner`]): the reference the fast kernel is checked against, and
/// a baseline for decision-time comparisons.
pub struct CandlePlanner {
    name: String,
    net: Net,
    norm: Normalization,
    state: Vec<(Tensor, Tensor)>,
    /// The zero state, kept to reset from (tensors are immutable, so a
    /// reset is a cheap, infallible clone).
    zero: Vec<(Tensor, Tensor)>,
}

impl std::fmt::Debug for CandlePlanner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CandlePlanner").field("name", &self.name).finish_non_exhaustive()
    }
}

impl CandlePlanner {
    /// A candle planner over `model` (f32, like training).
    pub fn new(model: &Model, name: impl Into<String>) -> Result<CandlePlanner, LstmError> {
        let net = Net::new(&model.weights, DType::F32, false)?;
        let zero = net.zero_state()?;
        Ok(CandlePlanner { name: name.into(), net, norm: model.norm.clone(), state: zero.clone(), zero })
    }

    /// One step on a raw feature row; returns ω, not clamped.
    pub fn predict_raw(&mut self, features: &[f32; INPUTS]) -> Result<f32, LstmError> {
        let y = self.net.step(&self.norm.apply(features), &mut self.state)?;
        Ok(self.norm.decode(y as f32))
    }

    /// One step; returns ω clamped to ±π/2.
    pub fn predict(&mut self, features: &[f32; INPUTS]) -> Result<f32, LstmError> {
        Ok(self.predict_raw(features)?.clamp(-OMEGA_LIMIT, OMEGA_LIMIT))
    }

    /// Zeroes the hidden state.
    pub fn reset_state(&mut self) {
        self.state = self.zero.clone();
    }
}

impl Controller for CandlePlanner {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self, _setup: &EpisodeSetup<'_>) {
        self.reset_state();
    }

    fn decide(&mut self, obs: &Observation<'_>) -> Result<Action, ControllerError> {
        let omega = self.predict(&obs.features.to_array())?;
        if !omega.is_finite() {
            return Err(format!("{}: the network output is not finite (features {:?})", self.name, obs.features).into());
        }
        Ok(Action { v: obs.speed_for(omega), omega })
    }
}
