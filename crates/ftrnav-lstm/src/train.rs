//! Supervised pretraining with candle: network and training settings, the epoch
//! loop, its history.

use std::time::Instant;

use candle_core::backprop::GradStore;
use candle_core::{DType, Var};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use ftrnav_data::Sequence;
use ftrnav_world::InputKind;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::kernel::Kernel;
use crate::model::{Model, Normalization, StageKind, TrainingStage};
use crate::net::{Batch, Net};
use crate::track::Track;
use crate::{Arch, LstmError};

/// What network to build.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelConfig {
    /// Hidden layers (default `L128F64`, the paper's choice).
    pub arch: Arch,
    /// Also z-score the target ω (fitted on the training split). Off by
    /// default: ω already lies in ±π/2, and the paper trains on raw ω.
    /// Losses and RMSE are always reported in rad/step, whatever this says.
    pub scale_target: bool,
    /// What the network reads (default the paper's seven features).
    #[serde(default)]
    pub input: InputKind,
}

/// Supervised pretraining settings; the defaults are the paper's (§4.4,
/// Table 7): Adam, LR 0.005, 150 sequences per batch, 600 epochs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// The network.
    pub model: ModelConfig,
    /// Adam learning rate (constant).
    pub learning_rate: f64,
    /// Sequences per mini-batch.
    pub batch_size: usize,
    /// Passes over the training set.
    pub epochs: usize,
    /// Seeds the initial weights and the per-epoch shuffles.
    pub seed: u64,
    /// Rescale the gradients when their global L2 norm exceeds this (off
    /// by default, as in the paper).
    pub grad_clip: Option<f64>,
    /// Identifies the training data; recorded in the model file.
    pub dataset_digest: String,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            model: ModelConfig::default(),
            learning_rate: 0.005,
            batch_size: 150,
            epochs: 600,
            seed: 0,
            grad_clip: None,
            dataset_digest: String::new(),
        }
    }
}

/// Settings for continuing to train an existing model (the reinforcement
/// stage, §5.4): the defaults follow Table 8 (LR 0.005, 20 epochs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FineTuneConfig {
    /// Adam learning rate (constant; the optimiser state starts fresh).
    pub learning_rate: f64,
    /// Sequences per mini-batch.
    pub batch_size: usize,
    /// Passes over the new sequences.
    pub epochs: usize,
    /// Seeds the per-epoch shuffles.
    pub seed: u64,
    /// Global gradient-norm clip, if any.
    pub grad_clip: Option<f64>,
    /// Identifies the new data; recorded in the model's history.
    pub dataset_digest: String,
}

impl Default for FineTuneConfig {
    fn default() -> Self {
        FineTuneConfig {
            learning_rate: 0.005,
            batch_size: 150,
            epochs: 20,
            seed: 0,
            grad_clip: None,
            dataset_digest: String::new(),
        }
    }
}

/// Progress after one epoch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpochReport {
    /// This epoch, from 1.
    pub epoch: usize,
    /// Epochs in the run.
    pub epochs: usize,
    /// Mini-batches (optimiser steps) so far.
    pub iteration: usize,
    /// Mean squared error over the epoch's mini-batches, each batch's loss
    /// taken before its update and weighted by its number of steps
    /// (rad²/step², MATLAB's "mini-batch loss").
    pub loss: f64,
    /// `√loss` (rad/step).
    pub rmse: f64,
    /// The learning rate in force.
    pub learning_rate: f64,
    /// Seconds since the run started.
    pub elapsed_s: f64,
}

/// Tells glibc's allocator to keep freed memory for reuse, once per
/// process (later calls do nothing): call it early in a process that
/// trains, best before other threads start (the `ftrnav` binary does so
/// first thing; the benches and a sweep's Ray workers call it too). The
/// Python module exposes it but never calls it by itself, since it
/// changes the allocator of the whole interpreter. On targets other than
/// Linux with glibc it does nothing.
///
/// glibc serves a block above its mmap threshold (128 KiB at first) with
/// its own mapping and unmaps it on free, and trims the heap's free top
/// back to the kernel; a training step frees and reallocates megabytes of
/// tensors, so every step faulted the same pages in again. With this,
/// blocks up to 32 MiB (the largest threshold 64-bit glibc accepts; on
/// 32-bit glibc the call is refused and nothing changes) come from the
/// heap, whose top is never trimmed, so the process keeps about its peak
/// heap until it exits (~75 MB for `ftrnav refine`; a wholly empty
/// secondary arena may still be given back). Measured on the 2-core Zen 5,
/// the same model bits either way: `refine` defaults 0.5–0.9 million
/// minor page faults → 17 000, 2.5–3.8 → 1.1 s of system time, 25.3 →
/// 23.7 s wall (means of three interleaved runs); `pretrain --epochs 150`
/// 13.6 → 10.6 s; a short `imitate` 26.9 → 23.2 s.
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            // SAFETY: `mallopt` sets two of glibc's allocator thresholds and touches no memory of
            // ours. glibc marks it MT-Unsafe ("const:mallopt"): it writes settings that `malloc` on
            // other threads reads without a lock. The fields are word-sized integers, each written
            // once (the `Once`), so such a reader sees the old or the new threshold, both valid;
            // callers are asked to call it before other threads start, where the race cannot arise.
            #[allow(unsafe_code)]
            unsafe {
                libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
                libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX);
            }
        });
    }
}

/// Fit of a model on a set of sequences, pooled over every step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Metrics {
    /// Coefficient of determination, eq. (12): `1 − Σ(y−h)² / Σ(y−ȳ)²`.
    /// When every target is equal it is 1 for a perfect fit, else 0; 0 for
    /// an empty set.
    pub r2: f64,
    /// Root mean squared error (rad/step).
    pub rmse: f64,
    /// Mean squared error, the training loss (rad²/step²). The paper's
    /// Tables 4 and 6 report this (`Loss = RMSE²`).
    pub loss: f64,
    /// Number of steps evaluated.
    pub steps: usize,
}

/// The result of [`train`] or [`fine_tune`].
#[derive(Debug, Clone)]
pub struct TrainOutcome {
    /// The trained model.
    pub model: Model,
    /// Fit on the training sequences at the end.
    pub train: Metrics,
    /// Fit on the test sequences at the end.
    pub test: Metrics,
    /// One report per epoch.
    pub history: Vec<EpochReport>,
}

/// Trains a fresh paper-input network on `train` (§4.4) — BPTT over
/// mini-batches of whole sequences, Adam (candle-nn `AdamW` with weight
/// decay 0), MSE — and measures it on `train` and `test` at the end.
///
/// Normalisation is fitted on `train`. Every random choice (initial
/// weights, the shuffle before each epoch) follows `config.seed`; the same
/// call gives the same model bit for bit. Empty sequences are skipped.
/// `progress` is called after every epoch. `config.model.input` must be
/// [`InputKind::Paper`] (dataset sequences hold the seven features); see
/// [`train_tracks`] for other inputs.
pub fn train(
    config: &TrainConfig,
    train: &[Sequence],
    test: &[Sequence],
    progress: &mut dyn FnMut(EpochReport),
) -> Result<TrainOutcome, LstmError> {
    if config.model.input != InputKind::Paper {
        return Err(LstmError::BadConfig(format!(
            "dataset sequences hold the paper's seven features; a {} input network needs tracks",
            config.model.input.label()
        )));
    }
    let (train, test) = (tracks(train, "training")?, tracks(test, "test")?);
    train_tracks(config, &train, &test, progress)
}

/// [`train`] on tracks of any input width: every track must have
/// `config.model.input.width()` inputs per step.
pub fn train_tracks(
    config: &TrainConfig,
    train: &[Track],
    test: &[Track],
    progress: &mut dyn FnMut(EpochReport),
) -> Result<TrainOutcome, LstmError> {
    check_settings(config.learning_rate, config.batch_size, config.grad_clip)?;
    let input = config.model.input;
    let train_refs = usable(train, input.width(), "training")?;
    usable(test, input.width(), "test")?;
    if train_refs.is_empty() {
        return Err(LstmError::BadData("the training set has no steps".into()));
    }
    let norm = Normalization::fit(input.width(), train, config.model.scale_target);
    let mut model = Model::with_input(input, config.model.arch.clone(), norm, config.seed);
    let settings = Settings {
        learning_rate: config.learning_rate,
        batch_size: config.batch_size,
        epochs: config.epochs,
        seed: config.seed,
        grad_clip: config.grad_clip,
    };
    let (weights, history) = fit(&model, &train_refs, &settings, DType::F32, progress)?;
    model.weights = weights;
    model.stages.push(stage(StageKind::Pretrain, &settings, &config.dataset_digest, &train_refs, &history));
    Ok(TrainOutcome { train: evaluate_tracks(&model, train), test: evaluate_tracks(&model, test), model, history })
}

/// Continues training a paper-input `model` on new sequences (the
/// reinforcement stage, §5.4) and measures it on `train` and `test` at the
/// end. The model's normalisation is kept; the Adam state starts fresh.
/// The returned model records the run in its [`Model::stages`].
pub fn fine_tune(
    model: &Model,
    config: &FineTuneConfig,
    train: &[Sequence],
    test: &[Sequence],
    progress: &mut dyn FnMut(EpochReport),
) -> Result<TrainOutcome, LstmError> {
    if model.input != InputKind::Paper {
        return Err(LstmError::BadConfig(format!(
            "dataset sequences hold the paper's seven features; this model reads the {} input",
            model.input.label()
        )));
    }
    let (train, test) = (tracks(train, "fine-tuning")?, tracks(test, "test")?);
    fine_tune_tracks(model, config, &train, &test, progress)
}

/// [`fine_tune`] on tracks of the model's input width.
pub fn fine_tune_tracks(
    model: &Model,
    config: &FineTuneConfig,
    train: &[Track],
    test: &[Track],
    progress: &mut dyn FnMut(EpochReport),
) -> Result<TrainOutcome, LstmError> {
    check_settings(config.learning_rate, config.batch_size, config.grad_clip)?;
    let width = model.input.width();
    let train_refs = usable(train, width, "fine-tuning")?;
    usable(test, width, "test")?;
    if train_refs.is_empty() && config.epochs > 0 {
        return Err(LstmError::BadData("the fine-tuning set has no steps".into()));
    }
    let settings = Settings {
        learning_rate: config.learning_rate,
        batch_size: config.batch_size,
        epochs: config.epochs,
        seed: config.seed,
        grad_clip: config.grad_clip,
    };
    let (weights, history) = fit(model, &train_refs, &settings, DType::F32, progress)?;
    let mut tuned = model.clone();
    tuned.weights = weights;
    tuned.stages.push(stage(StageKind::FineTune, &settings, &config.dataset_digest, &train_refs, &history));
    Ok(TrainOutcome {
        train: evaluate_tracks(&tuned, train),
        test: evaluate_tracks(&tuned, test),
        model: tuned,
        history,
    })
}

/// R², RMSE and loss of `model` over every step of `seqs` (eq. 12), each
/// sequence run from a zero state. Uses the fast kernel (the network output
/// before the ±π/2 clamp, so it matches the training loss); sums in f64.
/// A model that does not read the paper's seven features gets the
/// default (empty) metrics.
pub fn evaluate(model: &Model, seqs: &[Sequence]) -> Metrics {
    if model.input != InputKind::Paper {
        return Metrics::default();
    }
    let tracks: Vec<Track> = seqs.iter().map(Track::from).collect();
    evaluate_tracks(model, &tracks)
}

/// [`evaluate`] on tracks; tracks of another width than the model's input
/// are skipped.
pub fn evaluate_tracks(model: &Model, seqs: &[Track]) -> Metrics {
    let mut kernel = Kernel::new(model);
    let width = kernel.width();
    let mut pairs = Vec::new();
    for s in seqs.iter().filter(|s| s.width() == width) {
        kernel.reset();
        for t in 0..s.len() {
            pairs.push((f64::from(s.omega[t]), f64::from(kernel.step_raw(s.input(t)))));
        }
    }
    metrics(&pairs)
}

/// Metrics of `(target, prediction)` pairs.
pub(crate) fn metrics(pairs: &[(f64, f64)]) -> Metrics {
    let n = pairs.len();
    if n == 0 {
        return Metrics::default();
    }
    let mean = pairs.iter().map(|p| p.0).sum::<f64>() / n as f64;
    let sse: f64 = pairs.iter().map(|(y, h)| (y - h) * (y - h)).sum();
    let sst: f64 = pairs.iter().map(|(y, _)| (y - mean) * (y - mean)).sum();
    let r2 = if sst > 0.0 {
        1.0 - sse / sst
    } else if sse == 0.0 {
        1.0
    } else {
        0.0
    };
    let loss = sse / n as f64;
    Metrics { r2, rmse: loss.sqrt(), loss, steps: n }
}

/// The knobs [`fit`] needs.
pub(crate) struct Settings {
    pub(crate) learning_rate: f64,
    pub(crate) batch_size: usize,
    pub(crate) epochs: usize,
    pub(crate) seed: u64,
    pub(crate) grad_clip: Option<f64>,
}

fn check_settings(lr: f64, batch: usize, clip: Option<f64>) -> Result<(), LstmError> {
    if !(lr.is_finite() && lr > 0.0) {
        return Err(LstmError::BadConfig(format!("learning rate must be > 0, got {lr}")));
    }
    if batch == 0 {
        return Err(LstmError::BadConfig("batch size must be at least 1".into()));
    }
    if let Some(c) = clip
        && !(c.is_finite() && c > 0.0)
    {
        return Err(LstmError::BadConfig(format!("gradient clip must be > 0, got {c}")));
    }
    Ok(())
}

/// Dataset sequences as tracks, after checking that each has one target
/// per input row.
fn tracks(seqs: &[Sequence], what: &str) -> Result<Vec<Track>, LstmError> {
    for (i, s) in seqs.iter().enumerate() {
        if s.inputs.len() != s.omega.len() {
            return Err(LstmError::BadData(format!(
                "{what} sequence {i} has {} input rows but {} targets",
                s.inputs.len(),
                s.omega.len()
            )));
        }
    }
    Ok(seqs.iter().map(Track::from).collect())
}

/// The non-empty tracks, after checking that each has `width` inputs per
/// step and only finite values.
fn usable<'a>(seqs: &'a [Track], width: usize, what: &str) -> Result<Vec<&'a Track>, LstmError> {
    for (i, s) in seqs.iter().enumerate() {
        if s.width() != width {
            return Err(LstmError::BadData(format!(
                "{what} sequence {i} has {} inputs per step, the network reads {width}",
                s.width()
            )));
        }
        if !s.is_finite() {
            return Err(LstmError::BadData(format!("{what} sequence {i} contains a non-finite value")));
        }
    }
    Ok(seqs.iter().filter(|s| !s.is_empty()).collect())
}

/// The training loop shared by [`train`] and [`fine_tune`]: starts from
/// `model`'s weights, returns the new weights and the epoch reports.
pub(crate) fn fit(
    model: &Model,
    seqs: &[&Track],
    s: &Settings,
    dtype: DType,
    progress: &mut dyn FnMut(EpochReport),
) -> Result<(crate::Weights, Vec<EpochReport>), LstmError> {
    let start = Instant::now();
    let net = Net::new(&model.weights, dtype, true)?;
    let params = ParamsAdamW { lr: s.learning_rate, beta1: 0.9, beta2: 0.999, eps: 1e-8, weight_decay: 0.0 };
    let mut opt = AdamW::new(net.vars().to_vec(), params)?;
    // Stream 0 of this seed drew the initial weights; shuffles use stream 1.
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    rng.set_stream(1);
    let scale = f64::from(model.norm.target_std).powi(2);
    let mut order: Vec<usize> = (0..seqs.len()).collect();
    let mut history = Vec::with_capacity(s.epochs);
    let mut iteration = 0;
    for epoch in 1..=s.epochs {
        order.shuffle(&mut rng);
        let (mut sse, mut steps) = (0.0, 0usize);
        for chunk in order.chunks(s.batch_size) {
            let members: Vec<&Track> = chunk.iter().map(|&i| seqs[i]).collect();
            let batch = Batch::new(&members, &model.norm, dtype, net.device())?;
            let loss = net.loss(&batch)?;
            let value = loss.to_dtype(DType::F64)?.to_scalar::<f64>()?;
            iteration += 1;
            if !value.is_finite() {
                return Err(LstmError::Diverged { epoch, iteration });
            }
            let mut grads = loss.backward()?;
            if let Some(max) = s.grad_clip {
                clip_gradients(&mut grads, net.vars(), max)?;
            }
            opt.step(&grads)?;
            sse += value * batch.steps as f64;
            steps += batch.steps;
        }
        let loss = if steps > 0 { sse / steps as f64 * scale } else { 0.0 };
        let report = EpochReport {
            epoch,
            epochs: s.epochs,
            iteration,
            loss,
            rmse: loss.sqrt(),
            learning_rate: s.learning_rate,
            elapsed_s: start.elapsed().as_secs_f64(),
        };
        history.push(report);
        progress(report);
    }
    let weights = net.weights()?;
    if !weights.is_finite() {
        return Err(LstmError::Diverged { epoch: s.epochs, iteration });
    }
    Ok((weights, history))
}

/// Scales all gradients by `max / ‖g‖₂` when the global norm exceeds `max`.
fn clip_gradients(grads: &mut GradStore, vars: &[Var], max: f64) -> Result<(), LstmError> {
    let mut total = 0.0;
    for v in vars {
        if let Some(g) = grads.get(v.as_tensor()) {
            total += g.sqr()?.sum_all()?.to_dtype(DType::F64)?.to_scalar::<f64>()?;
        }
    }
    let norm = total.sqrt();
    if norm > max {
        for v in vars {
            if let Some(g) = grads.remove(v.as_tensor()) {
                grads.insert(v.as_tensor(), (g * (max / norm))?);
            }
        }
    }
    Ok(())
}

fn stage(kind: StageKind, s: &Settings, digest: &str, seqs: &[&Track], history: &[EpochReport]) -> TrainingStage {
    TrainingStage {
        kind,
        learning_rate: s.learning_rate,
        batch_size: s.batch_size,
        epochs: s.epochs,
        seed: s.seed,
        grad_clip: s.grad_clip,
        dataset_digest: digest.to_string(),
        sequences: seqs.len(),
        steps: seqs.iter().map(|q| q.len()).sum(),
        final_loss: history.last().map(|r| r.loss),
    }
}
