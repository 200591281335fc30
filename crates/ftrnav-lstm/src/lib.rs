//! The LSTM path planner of ftrnav (paper §3.2–§4.4): the network, its
//! training, its model files and a fast inference kernel that plugs into
//! the engine as a [`Controller`](ftrnav_world::Controller).
//!
//! - **Network** (Fig. 6): sequence input (the seven features of §3.2,
//!   z-scored with a [`Normalization`] fitted on the training split) →
//!   LSTM layer(s) (eqs. 2–7) → fully connected layer(s), each followed by
//!   a **ReLU** → FC(1), a linear regression output for ω. Hidden layers
//!   are given by the paper's strings ([`Arch`]: `L128F64`, the default,
//!   `L128`, `L150`, `L100F50`, `L100L50`, …). ReLU rather than tanh after
//!   the hidden FC layers: the LSTM output is already bounded, ReLU is the
//!   usual choice for a regression head (MATLAB's too) and costs nothing.
//!   At inference ω is clamped to ±π/2.
//! - **Target scaling** is optional ([`ModelConfig::scale_target`], off by
//!   default): ω is z-scored with the training mean/std and decoded after
//!   the output layer. Losses and RMSE are always reported in rad/step.
//! - **Training** ([`train`], [`fine_tune`]): back-propagation through time
//!   over mini-batches of whole sequences, Adam (candle-nn `AdamW`, weight
//!   decay 0), mean squared error; defaults LR 0.005, 150 sequences per
//!   batch, 600 epochs (§4.4). Every random choice (initial weights, the
//!   shuffle before each epoch) comes from the seed. Each epoch is reported
//!   to a callback; at the end R² (eq. 12), RMSE and loss on the training
//!   and test sets ([`evaluate`]).
//! - **Loss, padding and the mask.** A batch is sorted by length and
//!   conceptually padded to its longest sequence; the mask is the number of
//!   real rows at each step, and the padded rows are never stored or
//!   computed. The loss of a batch is `Σ (ŷ − y)² / N` over its `N` real
//!   steps (every step weighs the same, so a longer sequence weighs more),
//!   i.e. exactly the step-weighted mean of its sequences' own losses. The
//!   epoch loss is the step-weighted mean of the batch losses. (The paper's
//!   Tables 4 and 6 report `Loss = RMSE²`, the same quantity.)
//! - **Length bucketing** is not done: since padded rows cost nothing, it
//!   would only shorten a batch's step loop, and it would make the batches
//!   less random.
//! - **One pretraining** ([`pretrain()`]): a dataset's training split fitted,
//!   its test split measured and, if asked, the trained planner's success
//!   test on a map's first pairs — what `ftrnav pretrain`, its L25 study
//!   and the Python module's `pretrain` (and so the sweeps) all run.
//! - **Model files** ([`Model::save`], [`Model::load`]): a directory with
//!   `model.safetensors` and `model.json`, written atomically, loaded back
//!   bit-exactly, with clear errors naming the bad file.
//! - **Inference** ([`FastPlanner`]): a hand-written, allocation-free f32
//!   kernel (packed fused gate matrix, branch-free rational tanh/sigmoid,
//!   see [`fastmath`]); [`CandlePlanner`] runs the same model through
//!   candle for comparison. Both agree with candle's batched forward pass
//!   to < 1e-5. The kernel has a portable (SSE2) copy and AVX and AVX-512F
//!   copies picked at run time; they give bit-identical results (no fused
//!   multiply–add, every output summed in the same order), so a model
//!   behaves the same on every x86-64 machine.
//! - **Lockstep inference** ([`LockstepPlanner`], the [`Lockstep`](ftrnav_world::Lockstep) form
//!   of [`FastPlanner`] that `ftrnav_world::run_alike` runs): many
//!   episodes of one model advanced together by a matrix–matrix product,
//!   each weight line loaded once per group of episodes (two on the
//!   portable copy, four with AVX, eight with AVX-512F) instead of once
//!   per decision. Each lane gives the very bits the one-episode
//!   kernel would, so `evaluate`, `collect`, the success tests and the
//!   refinement's rollouts (`ftrnav_refine::LockstepExplorer`) give the
//!   same results as before, only sooner.
//! - **Compact weights** ([`FastPlanner::with_weights`],
//!   [`Precision::Int8`]; `lstm-ft@int8` or `--weights int8` in the front
//!   ends): the gates' weights on `h` in int8 with a scale per row, `h`
//!   quantised to 7 bits per step, the features' weights and the FC head
//!   kept f32. 38 % of the bytes of an `L128F64` decision and about twice
//!   as fast; ω within ~0.003 rad of f32's on average. Every copy
//!   (portable, AVX2, AVX-512 VNNI) gives the same bits, alone or as a
//!   lane of a lockstep batch.
//!
//! ## How training is made fast
//! Each LSTM layer runs over a whole mini-batch as one candle op with
//! hand-written back-propagation through time: only one product per step
//! (`[x_t, 1, h_{t−1}]·W` forward, `∂G_t·W_hᵀ` backward) and the fused
//! cell stay in the step loop; the weight gradients (and `∂X` for layers
//! above the first) are single large products over all steps. The cell uses the same fast
//! activations as the inference kernel, so a model is deployed with the
//! very function it was trained as. The sequences of a batch are dealt
//! into two fixed shards that run on two threads when candle may use more
//! than one (`RAYON_NUM_THREADS`); because the split is fixed, the trained
//! model is bit-identical whatever the thread count.
//!
//! ## Performance
//! Measured on the project's 2-core Xeon (release build,
//! `RAYON_NUM_THREADS=2`, idle machine), on a synthetic set the size of the
//! paper's (300 sequences of 60–100 steps, 23 852 steps; batch 150,
//! `L128F64`): **0.17–0.18 s per epoch**, so 600 epochs in ~105 s
//! (0.26 s per epoch on one thread). About 80 % of the time is the LSTM
//! layers — mostly the matrix products, which run at ~60 % of the core's
//! AVX2 peak — ~10 % the FC head and the rest candle's graph, Adam and
//! memory management. A process that trains should call
//! [`keep_freed_memory`] first (the `ftrnav` binary does): without it
//! glibc unmaps and faults in again the megabytes each step frees, which
//! cost `pretrain` ~20 % of its time on a 2-core Zen 5. The bench
//! `train/` (`cargo bench -p ftrnav-benches --bench ftrnav -- train/`)
//! times a fine-tuning of LSTM_FT and of lstm-nav. A decision of [`FastPlanner`] (77 k multiply–adds
//! over 310 KB of weights) takes ~2.6 µs with AVX-512, ~3 µs with AVX and
//! ~5 µs with SSE2 only; the wide copies are bound by how fast L2 feeds
//! the weights to the core.
//!
//! ```
//! use ftrnav_data::{Sequence, SequenceMeta};
//! use ftrnav_lstm::{evaluate, train, FastPlanner, TrainConfig};
//!
//! // A toy data set: turn toward the goal (ω = 0.5·Angle_θ).
//! let seqs: Vec<Sequence> = (0..8)
//!     .map(|k| {
//!         let inputs: Vec<[f32; 7]> =
//!             (0..12).map(|t| [5.0, 5.0, 5.0, 5.0, 5.0, ((k * 12 + t) as f32 * 0.37).sin(), 0.3]).collect();
//!         let omega = inputs.iter().map(|x| 0.5 * x[5]).collect();
//!         Sequence { meta: SequenceMeta::example(), inputs, omega }
//!     })
//!     .collect();
//! let mut config = TrainConfig { epochs: 40, batch_size: 4, learning_rate: 0.01, ..TrainConfig::default() };
//! config.model.arch = "L8F4".parse().unwrap();
//! let mut epochs = 0;
//! let out = train(&config, &seqs, &[], &mut |_report| epochs += 1).unwrap();
//! assert_eq!(epochs, 40);
//! assert!(out.history[39].loss < out.history[0].loss);
//! assert_eq!(evaluate(&out.model, &seqs), out.train);
//!
//! let mut planner = FastPlanner::new(&out.model, "lstm-ft");
//! let omega = planner.predict(&seqs[0].inputs[0]);
//! assert!(omega.abs() <= std::f32::consts::FRAC_PI_2);
//! ```

mod arch;
mod cell;
mod dense;
mod error;
pub mod fastmath;
mod io;
mod kernel;
mod layer;
mod model;
mod net;
mod planner;
mod pretrain;
mod track;
mod train;

#[cfg(test)]
mod tests;

pub use arch::{Arch, MAX_LAYER};
pub use error::LstmError;
pub use ftrnav_world::InputKind;
pub use io::{CONFIG_FILE, FORMAT_NAME, FORMAT_VERSION, WEIGHTS_FILE};
pub use kernel::BLOCK;
pub use model::{
    DenseWeights, INPUTS, LstmWeights, Model, Normalization, OMEGA_LIMIT, StageKind, TrainingStage, Weights,
};
pub use planner::{CandlePlanner, FastPlanner, LockstepPlanner, Precision, encode};
pub use pretrain::{Pretrained, SuccessTest, pretrain};
pub use track::Track;
pub use train::{
    EpochReport, FineTuneConfig, Metrics, ModelConfig, TrainConfig, TrainOutcome, evaluate, evaluate_tracks, fine_tune,
    fine_tune_tracks, keep_freed_memory, train, train_tracks,
};
