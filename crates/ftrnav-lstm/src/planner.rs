//! The LSTM planner as an engine controller, on the fast kernel.

use candle_core::{DType, Tensor};
use ftrnav_world::{Action, Controller, ControllerError, EpisodeSetup, InputKind, Lockstep, Observation, SpeedLaw};

use crate::LstmError;
use crate::kernel::{self, Int8, Kernel};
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
    kernel: Engine,
    input: InputKind,
    speed: SpeedLaw,
    unblock: f32,
    /// The encoded input row of the current step.
    row: Vec<f32>,
}

/// Which copy of a model's weights a [`FastPlanner`] decides with
/// (`--weights`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub enum Precision {
    /// The trained f32 weights (the default; bit-identical on every CPU).
    #[default]
    F32,
    /// The LSTM gates' weights on `h` in int8 with a scale per row, `h`
    /// quantised to 7 bits per step; the features' weights and the FC head
    /// stay f32 (38 % of the bytes of f32 per `L128F64` decision). Its
    /// outputs differ from f32's by a small, measured amount (the same
    /// bits on every CPU), alone or in a lockstep batch.
    Int8,
}

impl Precision {
    /// Every choice, in the order help texts list them.
    pub const ALL: [Precision; 2] = [Precision::F32, Precision::Int8];

    /// The name `--weights` takes and reports show.
    pub fn as_str(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::Int8 => "int8",
        }
    }
}

impl std::fmt::Display for Precision {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Precision {
    type Err = String;
    fn from_str(s: &str) -> Result<Precision, String> {
        Precision::ALL.into_iter().find(|w| w.as_str() == s).ok_or_else(|| {
            let known: Vec<&str> = Precision::ALL.iter().map(|p| p.as_str()).collect();
            format!("unknown weights `{s}` (known: {})", known.join(", "))
        })
    }
}

/// A [`FastPlanner`]'s kernel, on f32 or int8 matrices.
#[derive(Debug, Clone)]
enum Engine {
    F32(Kernel),
    Int8(Kernel<Int8>),
}

impl Engine {
    fn width(&self) -> usize {
        match self {
            Engine::F32(k) => k.width(),
            Engine::Int8(k) => k.width(),
        }
    }

    fn step(&mut self, x: &[f32]) -> f32 {
        match self {
            Engine::F32(k) => k.step(x),
            Engine::Int8(k) => k.step(x),
        }
    }

    fn step_raw(&mut self, x: &[f32]) -> f32 {
        match self {
            Engine::F32(k) => k.step_raw(x),
            Engine::Int8(k) => k.step_raw(x),
        }
    }

    fn reset(&mut self) {
        match self {
            Engine::F32(k) => k.reset(),
            Engine::Int8(k) => k.reset(),
        }
    }

    fn weight_bytes(&self) -> usize {
        match self {
            Engine::F32(k) => k.weight_bytes(),
            Engine::Int8(k) => k.weight_bytes(),
        }
    }

    fn stream(&self) -> f32 {
        match self {
            Engine::F32(k) => k.stream(),
            Engine::Int8(k) => k.stream(),
        }
    }
}

impl FastPlanner {
    /// A planner over `model`'s weights, reported under `name` (e.g.
    /// `lstm`, `lstm-ft`, `lstm-ftr`).
    pub fn new(model: &Model, name: impl Into<String>) -> FastPlanner {
        FastPlanner::with_weights(model, name, Precision::F32)
    }

    /// The same on the given copy of the weights.
    pub fn with_weights(model: &Model, name: impl Into<String>, weights: Precision) -> FastPlanner {
        let input = model.input();
        let f32 = Kernel::new(model);
        FastPlanner {
            name: name.into(),
            kernel: match weights {
                Precision::F32 => Engine::F32(f32),
                Precision::Int8 => Engine::Int8(Kernel::int8(&f32)),
            },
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

    /// The copy of the weights it decides with.
    pub fn precision(&self) -> Precision {
        match self.kernel {
            Engine::F32(_) => Precision::F32,
            Engine::Int8(_) => Precision::Int8,
        }
    }

    /// Bytes of packed weights one decision streams (~310 KB for
    /// `L128F64` in f32, ~121 KB in int8).
    pub fn weight_bytes(&self) -> usize {
        self.kernel.weight_bytes()
    }

    /// Reads those weight bytes once, in memory order, and returns their
    /// sum: the memory floor of one decision, which the benchmarks report
    /// each LSTM decision against.
    pub fn stream_weights(&self) -> f32 {
        self.kernel.stream()
    }
}

/// [`FastPlanner`] for many episodes at once, the lanes of a lockstep
/// batch ([`Lockstep`]; made by [`Controller::lockstep`]): one call
/// advances every given lane's LSTM by a step with a matrix–matrix
/// product, so each weight is loaded once per group of lanes, not once per
/// decision (int8 weights: on the AVX-512 VNNI copy; the portable and
/// AVX2 copies sum the int8 part lane after lane). Each lane gives the very
/// bits a [`FastPlanner`] would.
#[derive(Debug, Clone)]
pub struct LockstepPlanner {
    name: String,
    kernel: kernel::Lockstep,
    input: InputKind,
    speed: SpeedLaw,
    unblock: f32,
    /// The encoded input rows of the lanes being stepped.
    rows: Vec<f32>,
    /// The lanes whose rows encoded, and their ω.
    ok: Vec<usize>,
    omega: Vec<f32>,
}

impl LockstepPlanner {
    /// `lanes` episodes of `planner`'s model on its weights (f32 or
    /// int8), all reset.
    pub fn new(planner: &FastPlanner, lanes: usize) -> LockstepPlanner {
        let width = planner.input.width();
        let kernel = match &planner.kernel {
            Engine::F32(k) => kernel::Lockstep::new(k, lanes),
            Engine::Int8(k) => kernel::Lockstep::int8(k, lanes),
        };
        LockstepPlanner {
            name: planner.name.clone(),
            kernel,
            input: planner.input,
            speed: planner.speed,
            unblock: planner.unblock,
            rows: vec![0.0; lanes * width],
            ok: Vec::with_capacity(lanes),
            omega: vec![0.0; lanes],
        }
    }

    /// One step of each lane of `lanes` (distinct, each below
    /// [`Lockstep::lanes`]) on its raw input row, `rows` holding one after
    /// another; writes each ω, clamped to ±π/2, to `out`. Panics on a
    /// lane out of range or rows of the wrong width.
    pub fn predict(&mut self, lanes: &[usize], rows: &[f32], out: &mut [f32]) {
        self.kernel.step(lanes, rows, out);
    }

    /// Zeroes lane `lane`'s hidden state.
    pub fn reset_lane(&mut self, lane: usize) {
        self.kernel.reset(lane);
    }
}

impl Lockstep for LockstepPlanner {
    fn name(&self) -> &str {
        &self.name
    }

    fn lanes(&self) -> usize {
        self.kernel.lanes()
    }

    fn reset(&mut self, lane: usize, _setup: &EpisodeSetup<'_>) {
        self.kernel.reset(lane);
    }

    fn decide(&mut self, lanes: &[usize], obs: &[Observation<'_>], out: &mut Vec<Result<Action, ControllerError>>) {
        let w = self.input.width();
        out.clear();
        self.ok.clear();
        let mut failed = Vec::new();
        for (&lane, o) in lanes.iter().zip(obs) {
            let n = self.ok.len();
            match encode(self.input, o, &mut self.rows[n * w..][..w]) {
                Ok(()) => self.ok.push(lane),
                Err(e) => failed.push((lane, format!("{}: {e}", self.name))),
            }
        }
        let n = self.ok.len();
        self.kernel.step(&self.ok, &self.rows[..n * w], &mut self.omega[..n]);
        let mut stepped = self.ok.iter().zip(&self.omega);
        for (&lane, o) in lanes.iter().zip(obs) {
            if let Some(i) = failed.iter().position(|(l, _)| *l == lane) {
                out.push(Err(failed.swap_remove(i).1.into()));
                continue;
            }
            let (_, &omega) = stepped.next().expect("a step per encoded lane");
            out.push(if omega.is_finite() {
                let omega = unblocked(self.speed, self.unblock, o, omega);
                Ok(Action { v: o.speed_by(self.speed, omega), omega })
            } else {
                Err(format!("{}: the network output is not finite (features {:?})", self.name, o.features).into())
            });
        }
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

    fn lockstep(&self, lanes: usize) -> Option<Box<dyn Lockstep>> {
        Some(Box::new(LockstepPlanner::new(self, lanes)))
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
