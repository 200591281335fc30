//! The refinement loop with its on-disk checkpoints, so a killed run can
//! be resumed to the very result of an uninterrupted one.
//!
//! Layout of the output folder:
//!
//! | path | content |
//! |---|---|
//! | `iter-NNN/` | the model after iteration NNN (`model.safetensors`, `model.json`) and `iteration.json` (its curve point, per-pair rollout summary, FL picks); `iter-000/` is the starting model |
//! | `state.json` | the run's settings, map names, the starting model's digest, the last finished iteration, the best so far and the whole curve ([`RefineState`]) |
//! | `best/` | a copy of the best iteration's model plus `best.json` |
//! | `curve.csv` | the learning curve ([`to_csv`](crate::to_csv())) |
//!
//! Each `iter-NNN/` is written into a temporary folder and renamed into
//! place (an older one renamed aside first, never removed in place);
//! `state.json` is written atomically after it and is the commit
//! point: a run killed at any moment resumes from the iteration
//! `state.json` names, and everything derived (`best/`, `curve.csv`) is
//! rewritten on resume. An iteration's randomness depends only on (seed,
//! iteration) and its input model, so the resumed run reproduces the
//! uninterrupted one bit for bit.

use std::path::{Path, PathBuf};
use std::time::Instant;

use ftrnav_lstm::Model;
use serde::{Deserialize, Serialize};

use crate::observer::IterationReport;
use crate::refiner::{PairSummary, Refiner};
use crate::{CurvePoint, MapNames, Observer, RefineConfig, RefineError, to_csv};

/// `format` of `state.json`.
pub const STATE_FORMAT: &str = "ftrnav-refine-state";
/// `version` of `state.json` this build reads and writes.
pub const STATE_VERSION: u32 = 1;
/// The state file inside the output folder.
pub const STATE_FILE: &str = "state.json";
/// The curve file inside the output folder.
pub const CURVE_FILE: &str = "curve.csv";
/// The best model's folder inside the output folder.
pub const BEST_DIR: &str = "best";

/// Everything needed to continue a refinement (`state.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RefineState {
    /// [`STATE_FORMAT`].
    pub format: String,
    /// [`STATE_VERSION`].
    pub version: u32,
    /// The settings.
    pub config: RefineConfig,
    /// The maps by name.
    pub maps: MapNames,
    /// Digest of the starting model (LSTM_FT).
    pub initial_digest: String,
    /// The last finished iteration (0: only the start is measured).
    pub last_iteration: usize,
    /// Digest of the model after `last_iteration`.
    pub current_digest: String,
    /// The best refined iteration so far (≥ 1; none before the first).
    pub best_iteration: Option<usize>,
    /// Its model's digest.
    pub best_digest: Option<String>,
    /// One point per finished iteration, from iteration 0.
    pub curve: Vec<CurvePoint>,
    /// The program that wrote it.
    pub program: String,
}

impl RefineState {
    /// The best iteration's curve point.
    pub fn best_point(&self) -> Option<&CurvePoint> {
        self.best_iteration.and_then(|b| self.curve.get(b))
    }

    /// Reads `state.json` from `path`.
    pub fn read(path: &Path) -> Result<RefineState, RefineError> {
        let bytes = std::fs::read(path).map_err(RefineError::io(path))?;
        let v: serde_json::Value = serde_json::from_slice(&bytes)
            .map_err(|e| RefineError::checkpoint(path, format!("not a JSON state file: {e}")))?;
        if v.get("format").and_then(|f| f.as_str()) != Some(STATE_FORMAT) {
            return Err(RefineError::checkpoint(path, format!("not a {STATE_FORMAT} file")));
        }
        let version = v.get("version").and_then(|f| f.as_u64());
        if version != Some(u64::from(STATE_VERSION)) {
            return Err(RefineError::checkpoint(
                path,
                format!("state version {version:?} is not supported (this build reads {STATE_VERSION})"),
            ));
        }
        serde_json::from_value(v).map_err(|e| RefineError::checkpoint(path, format!("malformed state: {e}")))
    }
}

/// How to run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RunOptions {
    /// Continue from the output folder's `state.json` if there is one
    /// (without it, an existing state is an error).
    pub resume: bool,
    /// Stop once this iteration is finished (to split a run; continue it
    /// with `resume`).
    pub stop_after: Option<usize>,
}

/// The result of [`Refiner::run`].
#[derive(Debug, Clone)]
pub struct RefineSummary {
    /// The state on disk at the end.
    pub state: RefineState,
    /// The model after the last finished iteration.
    pub current: Model,
    /// The best refined model (LSTM_FTR); none when no iteration ran.
    pub best: Option<Model>,
    /// True when every iteration of the schedule is done.
    pub complete: bool,
    /// Iterations run by this call.
    pub ran: usize,
}

/// `iteration.json` inside `iter-NNN/`.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct IterationFile {
    point: CurvePoint,
    pairs: Vec<PairSummary>,
    fl_picked: Vec<usize>,
}

/// `best.json` inside `best/`.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct BestFile {
    iteration: usize,
    point: CurvePoint,
}

/// The folder of iteration `i`'s checkpoint.
pub fn iteration_dir(out: &Path, i: usize) -> PathBuf {
    out.join(format!("iter-{i:03}"))
}

fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), RefineError> {
    let mut bytes =
        serde_json::to_vec_pretty(value).map_err(|e| RefineError::checkpoint(path, format!("cannot encode: {e}")))?;
    bytes.push(b'\n');
    ftrnav_map::write_atomic(path, &bytes).map_err(RefineError::io(path))
}

/// Writes a folder by filling `<parent>/.ftrnav-<name>.partial` and
/// renaming it to `dir`. An older `dir` is first renamed aside to
/// `.ftrnav-<name>.old` and removed after, so `dir` is at every instant
/// either the old or the complete new content (or, between the two
/// renames, absent) — never half removed. Leftovers of a killed run are
/// removed here the next time.
fn write_dir(dir: &Path, fill: impl FnOnce(&Path) -> Result<(), RefineError>) -> Result<(), RefineError> {
    let parent = dir.parent().unwrap_or(Path::new("."));
    let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = parent.join(format!(".ftrnav-{name}.partial"));
    let old = parent.join(format!(".ftrnav-{name}.old"));
    for stale in [&tmp, &old] {
        if stale.exists() {
            std::fs::remove_dir_all(stale).map_err(RefineError::io(stale))?;
        }
    }
    std::fs::create_dir_all(&tmp).map_err(RefineError::io(&tmp))?;
    fill(&tmp)?;
    if dir.exists() {
        std::fs::rename(dir, &old).map_err(RefineError::io(dir))?;
    }
    std::fs::rename(&tmp, dir).map_err(RefineError::io(dir))?;
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(RefineError::io(&old))?;
    }
    Ok(())
}

fn load_checked(dir: &Path, digest: &str) -> Result<Model, RefineError> {
    let m = Model::load(dir)?;
    if m.digest() != digest {
        return Err(RefineError::checkpoint(
            dir,
            format!("model digest {} differs from the {digest} recorded in {STATE_FILE}", m.digest()),
        ));
    }
    Ok(m)
}

fn write_best(out: &Path, model: &Model, state: &RefineState) -> Result<(), RefineError> {
    let (Some(b), Some(point)) = (state.best_iteration, state.best_point()) else {
        return Ok(());
    };
    write_dir(&out.join(BEST_DIR), |tmp| {
        model.save(tmp)?;
        write_json(&tmp.join("best.json"), &BestFile { iteration: b, point: point.clone() })
    })
}

fn write_curve(out: &Path, state: &RefineState) -> Result<(), RefineError> {
    let path = out.join(CURVE_FILE);
    ftrnav_map::write_atomic(&path, to_csv(&state.curve).as_bytes()).map_err(RefineError::io(&path))
}

impl Refiner {
    /// Runs the refinement from `initial` (LSTM_FT) into the folder `out`
    /// (see the module docs for its layout), checkpointing every iteration.
    ///
    /// With `options.resume` and a `state.json` in `out`, it continues
    /// after the last finished iteration; the state must have been written
    /// with the same settings (except the number of rounds, which may grow),
    /// maps and starting model. Without `resume`, an existing state is an
    /// error. The best model is chosen among the refined iterations (≥ 1):
    /// a higher success rate on the test scenario first, then a shorter
    /// mean path.
    pub fn run(
        &mut self,
        initial: &Model,
        out: &Path,
        options: RunOptions,
        observer: &mut dyn Observer,
    ) -> Result<RefineSummary, RefineError> {
        std::fs::create_dir_all(out).map_err(RefineError::io(out))?;
        let state_path = out.join(STATE_FILE);
        let (mut state, mut current, mut best) = if state_path.exists() {
            if !options.resume {
                return Err(RefineError::checkpoint(
                    &state_path,
                    "this folder already holds a refinement: resume it, or choose another output folder",
                ));
            }
            self.resume_state(initial, out, &state_path)?
        } else {
            // A best/ without a state is left from an unrelated run.
            let stale = out.join(BEST_DIR);
            if stale.exists() {
                std::fs::remove_dir_all(&stale).map_err(RefineError::io(&stale))?;
            }
            let t0 = Instant::now();
            let success = self.evaluate(initial)?;
            let point = CurvePoint {
                iteration: 0,
                round: 0,
                exploration: None,
                success,
                rollouts: 0,
                sequences: 0,
                pairs_with_paths: 0,
                train_loss: None,
                wall_s: t0.elapsed().as_secs_f64(),
                model_digest: initial.digest(),
            };
            let file = IterationFile { point: point.clone(), pairs: Vec::new(), fl_picked: Vec::new() };
            write_dir(&iteration_dir(out, 0), |tmp| {
                initial.save(tmp)?;
                write_json(&tmp.join("iteration.json"), &file)
            })?;
            let state = RefineState {
                format: STATE_FORMAT.into(),
                version: STATE_VERSION,
                config: self.config().clone(),
                maps: self.maps().names(),
                initial_digest: initial.digest(),
                last_iteration: 0,
                current_digest: initial.digest(),
                best_iteration: None,
                best_digest: None,
                curve: vec![point],
                program: concat!("ftrnav-refine ", env!("CARGO_PKG_VERSION")).into(),
            };
            write_json(&state_path, &state)?;
            (state, initial.clone(), None)
        };
        if let Some(b) = &best {
            write_best(out, b, &state)?;
        }
        write_curve(out, &state)?;

        let last = self.config().iterations();
        let stop = options.stop_after.unwrap_or(last).min(last);
        observer.started(state.last_iteration + 1, stop, &state);
        let mut ran = 0;
        for i in state.last_iteration + 1..=stop {
            let it = self.iteration(&current, i, observer)?;
            let file =
                IterationFile { point: it.point.clone(), pairs: it.rollouts.pairs.clone(), fl_picked: it.fl_picked };
            write_dir(&iteration_dir(out, i), |tmp| {
                it.model.save(tmp)?;
                write_json(&tmp.join("iteration.json"), &file)
            })?;
            let new_best = state.best_point().is_none_or(|b| it.point.success.better_than(&b.success));
            state.curve.push(it.point.clone());
            state.last_iteration = i;
            state.current_digest = it.model.digest();
            if new_best {
                state.best_iteration = Some(i);
                state.best_digest = Some(it.model.digest());
            }
            write_json(&state_path, &state)?;
            if new_best {
                write_best(out, &it.model, &state)?;
                best = Some(it.model.clone());
            }
            write_curve(out, &state)?;
            current = it.model;
            ran += 1;
            observer.iteration(&IterationReport {
                point: &it.point,
                chosen: &it.rollouts.chosen,
                state: &state,
                new_best,
            });
        }
        let complete = state.last_iteration >= last;
        Ok(RefineSummary { state, current, best, complete, ran })
    }

    /// Reads and checks a state to resume from; loads the current and the
    /// best model it names.
    fn resume_state(
        &mut self,
        initial: &Model,
        out: &Path,
        state_path: &Path,
    ) -> Result<(RefineState, Model, Option<Model>), RefineError> {
        let mut state = RefineState::read(state_path)?;
        if !state.config.compatible_with(self.config()) {
            return Err(RefineError::checkpoint(
                state_path,
                "was written with other settings (only the number of rounds may change on resume)",
            ));
        }
        if state.maps != self.maps().names() {
            return Err(RefineError::checkpoint(state_path, format!("was written for other maps: {:?}", state.maps)));
        }
        if state.initial_digest != initial.digest() {
            return Err(RefineError::checkpoint(
                state_path,
                format!("started from another model (digest {})", state.initial_digest),
            ));
        }
        if state.curve.len() != state.last_iteration + 1 {
            return Err(RefineError::checkpoint(state_path, "the curve does not match the last iteration"));
        }
        if state.last_iteration > self.config().iterations() {
            // Resumed with fewer rounds than already run: keep them.
            self.set_rounds(state.config.rounds);
        }
        state.config = self.config().clone();
        let current = load_checked(&iteration_dir(out, state.last_iteration), &state.current_digest)?;
        let best = match (state.best_iteration, &state.best_digest) {
            (Some(b), Some(d)) => Some(load_checked(&iteration_dir(out, b), d)?),
            _ => None,
        };
        Ok((state, current, best))
    }
}
