//! The LSTM planner as an engine controller, on the fast kernel.

use candle_core::{DType, Tensor};
use ftrnav_world::{Action, Controller, ControllerError, EpisodeSetup, InputKind, Observation, SpeedLaw};

use crate::LstmError;
use crate::kernel::Kernel;
use crate::model::{Model, Normalization, OMEGA_LIMIT};
use crate::net::Net;

/// The LSTM path planner of §3.2 as an engine [`Controller`], on the fast
/// hand-written kernel (see the crate docs for its speed and accuracy).
///
/// Each decision encodes the model's inputs ([`InputKind`]: the seven
/// features, or those plus the scan and goal distance), normalises them,
/// advances the LSTM by one step, runs the FC head, clamps ω to ±π/2 and
/// takes the linear speed from the model's [`SpeedLaw`] (eq. (9) for the
/// paper's models, [`Observation::speed_by`]). The hidden state lives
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
    input: InputKind,
    speed: SpeedLaw,
    unblock: f32,
    /// The encoded input row of the current step.
    row: Vec<f32>,
}

impl FastPlanner {
    /// A planner over `model`'s weights, reported under `name` (e.g.
    /// `lstm`, `lstm-ft`, `lstm-ftr`).
    pub fn new(model: &Model, name: impl Into<String>) -> FastPlanner {
        let input = model.input();
        FastPlanner {
            name: name.into(),
            kernel: Kernel::new(model),
            input,
            speed: model.speed_law(),
            unblock: model.unblock(),
            row: vec![0.0; input.width()],
        }
    }

    /// One step on a raw input row (Table 3 order for a paper model, see
    /// [`InputKind`] otherwise); returns ω clamped to ±π/2. Advances the
    /// hidden state. Panics when the row is not [`FastPlanner::input`]'s
    /// width.
    pub fn predict(&mut self, inputs: &[f32]) -> f32 {
        assert_eq!(inputs.len(), self.kernel.width(), "input row width");
        self.kernel.step(inputs)
    }

    /// Like [`FastPlanner::predict`] but without the clamp (for comparing
    /// with the training target).
    pub fn predict_raw(&mut self, inputs: &[f32]) -> f32 {
        assert_eq!(inputs.len(), self.kernel.width(), "input row width");
        self.kernel.step_raw(inputs)
    }

    /// What the network reads.
    pub fn input(&self) -> InputKind {
        self.input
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
        encode(self.input, obs, &mut self.row).map_err(|e| format!("{}: {e}", self.name))?;
        let omega = self.kernel.step(&self.row);
        if !omega.is_finite() {
            return Err(format!("{}: the network output is not finite (features {:?})", self.name, obs.features).into());
        }
        let omega = unblocked(self.speed, self.unblock, obs, omega);
        Ok(Action { v: obs.speed_by(self.speed, omega), omega })
    }
}

/// The network's turn, or with [`Model::unblock`] under the clearance law
/// the nearest turn that leaves that much free travel.
fn unblocked(speed: SpeedLaw, unblock: f32, obs: &Observation<'_>, omega: f32) -> f32 {
    if speed == SpeedLaw::Clearance && unblock > 0.0 {
        obs.unblocked_turn(omega.clamp(-obs.profile.max_turn, obs.profile.max_turn), unblock)
    } else {
        omega
    }
}

/// The input row of `obs` for a network reading `input`.
pub fn encode(input: InputKind, obs: &Observation<'_>, row: &mut [f32]) -> Result<(), String> {
    let goal_distance = (obs.goal - obs.pose.position()).length();
    input.encode(&obs.features, obs.scan, goal_distance, row)
}

/// The same planner on candle tensors, one op at a time (~4× slower than
/// [`FastPlanner`]): the reference the fast kernel is checked against, and
/// a baseline for decision-time comparisons.
pub struct CandlePlanner {
    name: String,
    input: InputKind,
    speed: SpeedLaw,
    unblock: f32,
    row: Vec<f32>,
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
        let input = model.input();
        Ok(CandlePlanner {
            name: name.into(),
            input,
            speed: model.speed_law(),
            unblock: model.unblock(),
            row: vec![0.0; input.width()],
            net,
            norm: model.norm.clone(),
            state: zero.clone(),
            zero,
        })
    }

    /// One step on a raw feature row; returns ω, not clamped.
    pub fn predict_raw(&mut self, inputs: &[f32]) -> Result<f32, LstmError> {
        if inputs.len() != self.norm.width() {
            return Err(LstmError::BadData(format!(
                "an input row of {} values; the network reads {}",
                inputs.len(),
                self.norm.width()
            )));
        }
        let y = self.net.step(&self.norm.apply(inputs), &mut self.state)?;
        Ok(self.norm.decode(y as f32))
    }

    /// One step; returns ω clamped to ±π/2.
    pub fn predict(&mut self, inputs: &[f32]) -> Result<f32, LstmError> {
        Ok(self.predict_raw(inputs)?.clamp(-OMEGA_LIMIT, OMEGA_LIMIT))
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
        encode(self.input, obs, &mut self.row).map_err(|e| format!("{}: {e}", self.name))?;
        let row = std::mem::take(&mut self.row);
        let omega = self.predict(&row);
        self.row = row;
        let omega = omega?;
        if !omega.is_finite() {
            return Err(format!("{}: the network output is not finite (features {:?})", self.name, obs.features).into());
        }
        let omega = unblocked(self.speed, self.unblock, obs, omega);
        Ok(Action { v: obs.speed_by(self.speed, omega), omega })
    }
}
