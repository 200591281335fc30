//! A trained network with its settings: the model folder (config JSON +
//! safetensors), loading and saving.

use ftrnav_world::{InputKind, SpeedLaw};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::track::Track;
use crate::{Arch, LstmError};

/// Number of inputs of a paper network: `d_L, d_LM, d_M, d_RM, d_R,
/// Angle_θ, r_GR` ([`InputKind::Paper`]).
pub const INPUTS: usize = 7;

/// The output clamp of §3.2: ω ∈ [−π/2, π/2].
pub const OMEGA_LIMIT: f32 = std::f32::consts::FRAC_PI_2;

/// Standard deviations below this are treated as 0 (a constant feature)
/// and replaced by 1 so normalisation never divides by ~0.
const MIN_STD: f64 = 1e-6;

/// Per-input z-score normalisation (one entry per input of the model's
/// [`InputKind`]), fitted on the
/// training split and stored with the model, plus an optional affine
/// scaling of the target.
///
/// The network sees `(x − mean) / std`; it predicts `(ω − target_mean) /
/// target_std`, and [`Normalization::decode`] maps its output back to ω.
/// With target scaling off (the default) `target_mean = 0`,
/// `target_std = 1`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalization {
    /// Per-input mean.
    pub mean: Vec<f32>,
    /// Per-input standard deviation (population), never 0.
    pub std: Vec<f32>,
    /// Mean subtracted from the target.
    pub target_mean: f32,
    /// Divisor of the target, never 0.
    pub target_std: f32,
}

impl Default for Normalization {
    /// The identity on the paper's seven inputs.
    fn default() -> Self {
        Normalization::identity(INPUTS)
    }
}

impl Normalization {
    /// The identity on `width` inputs.
    pub fn identity(width: usize) -> Normalization {
        Normalization { mean: vec![0.0; width], std: vec![1.0; width], target_mean: 0.0, target_std: 1.0 }
    }

    /// Number of inputs.
    pub fn width(&self) -> usize {
        self.mean.len()
    }

    /// Fits mean and standard deviation of every input over all steps of
    /// `seqs` (in f64), and of the target when `scale_target` is set.
    /// A constant input (std < 1e-6) gets std 1. Every track must have
    /// `width` inputs per step.
    pub fn fit(width: usize, seqs: &[Track], scale_target: bool) -> Normalization {
        let mut n = 0.0f64;
        let mut sum = vec![0.0f64; width + 1];
        let mut sq = vec![0.0f64; width + 1];
        for s in seqs {
            for t in 0..s.len() {
                n += 1.0;
                for (k, v) in s.input(t).iter().copied().chain([s.omega[t]]).enumerate() {
                    sum[k] += f64::from(v);
                    sq[k] += f64::from(v) * f64::from(v);
                }
            }
        }
        if n == 0.0 {
            return Normalization::identity(width);
        }
        let stats = |k: usize| {
            let mean = sum[k] / n;
            let var = (sq[k] / n - mean * mean).max(0.0);
            let std = var.sqrt();
            (mean as f32, if std < MIN_STD { 1.0 } else { std as f32 })
        };
        let mut norm = Normalization::identity(width);
        for k in 0..width {
            (norm.mean[k], norm.std[k]) = stats(k);
        }
        if scale_target {
            (norm.target_mean, norm.target_std) = stats(width);
        }
        norm
    }

    /// Writes the normalised row `(x − mean) / std` into `out` (both of
    /// [`Normalization::width`] values).
    #[inline]
    pub fn apply_into(&self, x: &[f32], out: &mut [f32]) {
        for (((o, &x), &m), &s) in out.iter_mut().zip(x).zip(&self.mean).zip(&self.std) {
            *o = (x - m) / s;
        }
    }

    /// The normalised row `(x − mean) / std`.
    pub fn apply(&self, x: &[f32]) -> Vec<f32> {
        let mut out = vec![0.0; self.width()];
        self.apply_into(x, &mut out);
        out
    }

    /// The scaled target `(ω − target_mean) / target_std`.
    #[inline]
    pub fn encode(&self, omega: f32) -> f32 {
        (omega - self.target_mean) / self.target_std
    }

    /// ω from the network output (not clamped).
    #[inline]
    pub fn decode(&self, y: f32) -> f32 {
        y * self.target_std + self.target_mean
    }

    pub(crate) fn check(&self) -> Result<(), String> {
        let all = self.mean.iter().chain(&self.std).chain([&self.target_mean, &self.target_std]);
        if all.clone().any(|v| !v.is_finite()) {
            return Err("normalisation contains a non-finite value".into());
        }
        if self.std.len() != self.mean.len() {
            return Err(format!("normalisation has {} means but {} deviations", self.mean.len(), self.std.len()));
        }
        if self.std.iter().chain([&self.target_std]).any(|&s| s <= 0.0) {
            return Err("normalisation has a standard deviation ≤ 0".into());
        }
        Ok(())
    }
}

/// Weights of one LSTM layer, in PyTorch's layout: the four gates stacked
/// in the order input `i`, forget `f`, candidate `g` (C̃ of eq. 4), output
/// `o`, each block `hidden` rows. Row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct LstmWeights {
    /// Input width.
    pub input: usize,
    /// Number of units H.
    pub hidden: usize,
    /// `[4H × input]`: `W_ix, W_fx, W_cx, W_ox` of eqs. (2)–(6).
    pub w_ih: Vec<f32>,
    /// `[4H × H]`: `W_ih, W_fh, W_ch, W_oh`.
    pub w_hh: Vec<f32>,
    /// `[4H]`: `b_i, b_f, b_c, b_o`.
    pub bias: Vec<f32>,
}

/// Weights of one fully connected layer `y = W·x + b`, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseWeights {
    /// Input width.
    pub input: usize,
    /// Output width.
    pub output: usize,
    /// `[output × input]`.
    pub w: Vec<f32>,
    /// `[output]`.
    pub bias: Vec<f32>,
}

/// All weights of a network: the LSTM layers, then the hidden FC layers
/// (ReLU) and last the single-output regression layer.
#[derive(Debug, Clone, PartialEq)]
pub struct Weights {
    /// LSTM layers, input side first.
    pub lstm: Vec<LstmWeights>,
    /// Hidden FC layers followed by the output layer (`output == 1`).
    pub dense: Vec<DenseWeights>,
}

/// One named tensor of the model file: name, shape, data.
pub(crate) type NamedTensor<'a> = (String, Vec<usize>, &'a [f32]);

impl Weights {
    /// Fresh weights for `arch`, every value drawn from a ChaCha8 RNG
    /// seeded with `seed`:
    /// - LSTM input weights: Glorot uniform over the `[4H × in]` matrix;
    ///   recurrent weights: uniform ±1/√H; biases 0 except the forget gate
    ///   at 1 ("unit forget gate", MATLAB's default, keeps early gradients
    ///   flowing through time);
    /// - hidden FC layers (ReLU): He uniform ±√(6/in), bias 0;
    /// - output layer: Glorot uniform, bias 0.
    pub fn init(arch: &Arch, inputs: usize, seed: u64) -> Weights {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut uniform =
            |n: usize, limit: f64| -> Vec<f32> { (0..n).map(|_| rng.random_range(-limit..limit) as f32).collect() };
        let mut lstm = Vec::new();
        let mut input = inputs;
        for &h in arch.lstm() {
            let w_ih = uniform(4 * h * input, (6.0 / (input + 4 * h) as f64).sqrt());
            let w_hh = uniform(4 * h * h, 1.0 / (h as f64).sqrt());
            let mut bias = vec![0.0; 4 * h];
            bias[h..2 * h].fill(1.0);
            lstm.push(LstmWeights { input, hidden: h, w_ih, w_hh, bias });
            input = h;
        }
        let mut dense = Vec::new();
        for &n in arch.fc() {
            dense.push(DenseWeights {
                input,
                output: n,
                w: uniform(n * input, (6.0 / input as f64).sqrt()),
                bias: vec![0.0; n],
            });
            input = n;
        }
        dense.push(DenseWeights {
            input,
            output: 1,
            w: uniform(input, (6.0 / (input + 1) as f64).sqrt()),
            bias: vec![0.0],
        });
        Weights { lstm, dense }
    }

    /// Every tensor with its file name and shape, in a fixed order:
    /// `lstm.{k}.weight_ih`, `lstm.{k}.weight_hh`, `lstm.{k}.bias` for each
    /// LSTM layer, then `fc.{k}.weight`, `fc.{k}.bias` for each hidden FC
    /// layer, then `out.weight`, `out.bias`.
    pub(crate) fn named(&self) -> Vec<NamedTensor<'_>> {
        let mut v = Vec::new();
        for (k, l) in self.lstm.iter().enumerate() {
            let g = 4 * l.hidden;
            v.push((format!("lstm.{k}.weight_ih"), vec![g, l.input], l.w_ih.as_slice()));
            v.push((format!("lstm.{k}.weight_hh"), vec![g, l.hidden], l.w_hh.as_slice()));
            v.push((format!("lstm.{k}.bias"), vec![g], l.bias.as_slice()));
        }
        let last = self.dense.len().saturating_sub(1);
        for (k, d) in self.dense.iter().enumerate() {
            let stem = if k == last { "out".to_string() } else { format!("fc.{k}") };
            v.push((format!("{stem}.weight"), vec![d.output, d.input], d.w.as_slice()));
            v.push((format!("{stem}.bias"), vec![d.output], d.bias.as_slice()));
        }
        v
    }

    /// Mutable access to every tensor in [`Weights::named`] order.
    pub(crate) fn buffers_mut(&mut self) -> Vec<&mut Vec<f32>> {
        let mut v = Vec::new();
        for l in &mut self.lstm {
            v.push(&mut l.w_ih);
            v.push(&mut l.w_hh);
            v.push(&mut l.bias);
        }
        for d in &mut self.dense {
            v.push(&mut d.w);
            v.push(&mut d.bias);
        }
        v
    }

    /// Zero-filled weights with the shapes of `arch`.
    pub(crate) fn zeros(arch: &Arch, inputs: usize) -> Weights {
        let mut w = Weights::init(arch, inputs, 0);
        for b in w.buffers_mut() {
            b.fill(0.0);
        }
        w
    }

    /// SHA-256 over the tensors in `Weights::named` order: for each, the
    /// name's UTF-8 bytes, a 0 byte, each dimension as a little-endian
    /// u64, then the values as little-endian f32. Lowercase hex.
    pub fn digest(&self) -> String {
        let mut h = Sha256::new();
        for (name, shape, data) in self.named() {
            h.update(name.as_bytes());
            h.update([0u8]);
            for d in shape {
                h.update((d as u64).to_le_bytes());
            }
            for x in data {
                h.update(x.to_le_bytes());
            }
        }
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }

    /// True when every value is finite.
    pub fn is_finite(&self) -> bool {
        self.named().iter().all(|(_, _, d)| d.iter().all(|x| x.is_finite()))
    }
}

/// What produced a model: one entry per training run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingStage {
    /// `pretrain` (from fresh weights) or `fine-tune`.
    pub kind: StageKind,
    /// Adam learning rate.
    pub learning_rate: f64,
    /// Sequences per mini-batch.
    pub batch_size: usize,
    /// Epochs run.
    pub epochs: usize,
    /// Seed of the run (initial weights for pretraining, shuffling).
    pub seed: u64,
    /// Global gradient-norm clip, if any.
    pub grad_clip: Option<f64>,
    /// Identifies the data trained on (given by the caller).
    pub dataset_digest: String,
    /// Number of training sequences.
    pub sequences: usize,
    /// Total number of training steps (rows).
    pub steps: usize,
    /// Mean mini-batch loss of the last epoch (MSE, rad²); none when no
    /// epoch ran.
    pub final_loss: Option<f64>,
}

/// The kind of a [`TrainingStage`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StageKind {
    /// Supervised pretraining from fresh weights (§4.4, LSTM_FT).
    Pretrain,
    /// Continued training of an existing model (§5, LSTM_FTR).
    FineTune,
}

/// A trained (or freshly initialised) LSTM planner network: architecture,
/// normalisation, weights and provenance. Cheap to clone relative to
/// training; immutable once built (fine-tuning returns a new model).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub(crate) input: InputKind,
    pub(crate) speed: SpeedLaw,
    pub(crate) unblock: f32,
    pub(crate) arch: Arch,
    pub(crate) norm: Normalization,
    pub(crate) weights: Weights,
    pub(crate) seed: u64,
    pub(crate) stages: Vec<TrainingStage>,
}

impl Model {
    /// A paper-input model ([`InputKind::Paper`]) with fresh weights
    /// ([`Weights::init`]) and the given normalisation; `seed` is recorded
    /// as the model's seed.
    pub fn new(arch: Arch, norm: Normalization, seed: u64) -> Model {
        Model::with_input(InputKind::Paper, arch, norm, seed)
    }

    /// A model reading `input` with fresh weights; `norm` must have
    /// `input.width()` entries (else the identity is used).
    pub fn with_input(input: InputKind, arch: Arch, norm: Normalization, seed: u64) -> Model {
        let norm = if norm.width() == input.width() { norm } else { Normalization::identity(input.width()) };
        let weights = Weights::init(&arch, input.width(), seed);
        Model { input, speed: SpeedLaw::Paper, unblock: 0.0, arch, norm, weights, seed, stages: Vec::new() }
    }

    /// A paper-input model from explicit weights (checked against `arch`).
    pub fn from_weights(arch: Arch, norm: Normalization, weights: Weights) -> Result<Model, LstmError> {
        let input = InputKind::Paper;
        check_shapes(&arch, input.width(), &weights)
            .map_err(|r| LstmError::BadConfig(format!("weights do not fit {arch}: {r}")))?;
        check_norm(&norm, input).map_err(LstmError::BadConfig)?;
        Ok(Model { input, speed: SpeedLaw::Paper, unblock: 0.0, arch, norm, weights, seed: 0, stages: Vec::new() })
    }

    /// What the network reads at each step.
    pub fn input(&self) -> InputKind {
        self.input
    }

    /// How a planner on this model picks its linear speed (eq. (9) for the
    /// paper's models).
    pub fn speed_law(&self) -> SpeedLaw {
        self.speed
    }

    /// The same model with another speed law (recorded in the file).
    pub fn with_speed_law(mut self, speed: SpeedLaw) -> Model {
        self.speed = speed;
        self
    }

    /// The free travel (m) a planner on this model makes its turn leave the
    /// clearance law: where the network's turn would head the robot where
    /// the law leaves less, the planner takes the nearest turn that leaves
    /// that much ([`ftrnav_world::Observation::unblocked_turn`], the rule
    /// the A* teacher labels with). 0 (the paper's models): the network's
    /// turn as it is.
    pub fn unblock(&self) -> f32 {
        self.unblock
    }

    /// The same model with another [`Model::unblock`] (recorded in the
    /// file; used only with [`SpeedLaw::Clearance`]).
    pub fn with_unblock(mut self, travel: f32) -> Model {
        self.unblock = travel;
        self
    }

    /// The hidden layers.
    pub fn arch(&self) -> &Arch {
        &self.arch
    }

    /// The input/target normalisation.
    pub fn normalization(&self) -> &Normalization {
        &self.norm
    }

    /// The weights.
    pub fn weights(&self) -> &Weights {
        &self.weights
    }

    /// The seed the model was first trained (initialised) with.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The training runs that produced the model, oldest first.
    pub fn stages(&self) -> &[TrainingStage] {
        &self.stages
    }

    /// The dataset digest of the first (pretraining) stage, or "".
    pub fn dataset_digest(&self) -> &str {
        self.stages.first().map_or("", |s| s.dataset_digest.as_str())
    }

    /// SHA-256 of the weights ([`Weights::digest`]).
    pub fn digest(&self) -> String {
        self.weights.digest()
    }

    /// The same model with every weight (not the biases) multiplied by
    /// `1 + relative·u`, `u` uniform in ±1 and drawn from `seed`: a copy
    /// that is the same model for any practical purpose, for measuring how
    /// far results move under changes that small (`ftrnav model jitter`).
    /// Its digest is its own. Fails on a `relative` that is negative or
    /// not finite.
    pub fn jittered(&self, relative: f32, seed: u64) -> Result<Model, LstmError> {
        if !(relative.is_finite() && relative >= 0.0) {
            return Err(LstmError::BadConfig(format!("relative jitter {relative}: must be a finite number ≥ 0")));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut out = self.clone();
        let mut jitter = |v: &mut Vec<f32>| {
            for w in v.iter_mut() {
                *w *= 1.0 + relative * rng.random_range(-1.0f32..=1.0);
            }
        };
        for l in &mut out.weights.lstm {
            jitter(&mut l.w_ih);
            jitter(&mut l.w_hh);
        }
        for d in &mut out.weights.dense {
            jitter(&mut d.w);
        }
        Ok(out)
    }

    /// The number of trainable parameters.
    pub fn parameter_count(&self) -> usize {
        self.weights.named().iter().map(|(_, _, d)| d.len()).sum()
    }
}

/// Checks a normalisation against the input it must serve.
pub(crate) fn check_norm(norm: &Normalization, input: InputKind) -> Result<(), String> {
    norm.check()?;
    if norm.width() != input.width() {
        return Err(format!(
            "normalisation has {} entries, the {} input has {}",
            norm.width(),
            input.label(),
            input.width()
        ));
    }
    Ok(())
}

/// Checks that `w` has exactly the shapes `arch` on `inputs` inputs needs.
pub(crate) fn check_shapes(arch: &Arch, inputs: usize, w: &Weights) -> Result<(), String> {
    let want = Weights::zeros(arch, inputs);
    if want.lstm.len() != w.lstm.len() || want.dense.len() != w.dense.len() {
        return Err(format!("expected {} LSTM and {} dense layers", want.lstm.len(), want.dense.len()));
    }
    for ((name, ws, wd), (_, gs, gd)) in want.named().iter().zip(w.named().iter()) {
        if ws != gs || wd.len() != gd.len() {
            return Err(format!("tensor {name}: expected shape {ws:?}, found {gs:?} with {} values", gd.len()));
        }
    }
    let dims_ok = w.lstm.iter().zip(&want.lstm).all(|(a, b)| (a.input, a.hidden) == (b.input, b.hidden))
        && w.dense.iter().zip(&want.dense).all(|(a, b)| (a.input, a.output) == (b.input, b.output));
    if !dims_ok {
        return Err("layer dimensions disagree with the architecture".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn init_is_seeded_and_shaped() {
        let arch: Arch = "L100L50F20".parse().unwrap();
        let a = Weights::init(&arch, INPUTS, 7);
        assert_eq!(a, Weights::init(&arch, INPUTS, 7));
        assert_ne!(a.digest(), Weights::init(&arch, INPUTS, 8).digest());
        assert!(check_shapes(&arch, INPUTS, &a).is_ok());
        assert!(check_shapes(&arch, 45, &a).is_err());
        let names: Vec<String> = a.named().into_iter().map(|(n, _, _)| n).collect();
        assert_eq!(names.first().map(String::as_str), Some("lstm.0.weight_ih"));
        assert!(names.contains(&"lstm.1.weight_hh".to_string()) && names.contains(&"fc.0.weight".to_string()));
        assert_eq!(names.last().map(String::as_str), Some("out.bias"));
        assert!(check_shapes(&"L100L50".parse().unwrap(), INPUTS, &a).is_err());
    }

    #[test]
    fn a_jittered_model_is_seeded_small_and_keeps_its_biases() {
        let m = Model::new("L16F8".parse().unwrap(), Normalization::default(), 1);
        let a = m.jittered(0.001, 3).unwrap();
        assert_eq!(a.weights, m.jittered(0.001, 3).unwrap().weights, "seeded");
        assert_ne!(a.weights, m.jittered(0.001, 4).unwrap().weights);
        assert_ne!(a.digest(), m.digest());
        assert_eq!(m.jittered(0.0, 3).unwrap().weights, m.weights);
        let (l0, l1) = (&m.weights.lstm[0], &a.weights.lstm[0]);
        assert_eq!(l0.bias, l1.bias);
        for (w, j) in l0.w_hh.iter().zip(&l1.w_hh) {
            assert!((j - w).abs() <= 0.001 * w.abs() * 1.0001, "{w} → {j}");
        }
        assert!(l0.w_hh.iter().zip(&l1.w_hh).any(|(w, j)| w != j));
        for bad in [-0.1, f32::NAN, f32::INFINITY] {
            assert!(matches!(m.jittered(bad, 0), Err(LstmError::BadConfig(_))), "{bad}");
        }
    }

    #[test]
    fn normalization_guards_constant_features() {
        let mut s = Track::new(INPUTS);
        for t in 0..10 {
            s.push(&[5.0, t as f32, 0.0, 0.0, 0.0, 0.0, 0.0], 0.1 * t as f32);
        }
        let n = Normalization::fit(INPUTS, std::slice::from_ref(&s), true);
        assert_eq!(n.std[0], 1.0);
        assert_eq!(n.mean[0], 5.0);
        assert!((n.mean[1] - 4.5).abs() < 1e-6 && (n.std[1] - 8.25f32.sqrt()).abs() < 1e-5);
        assert!((n.decode(n.encode(0.3)) - 0.3).abs() < 1e-6);
        assert_eq!(n.apply(s.input(0))[0], 0.0);
        assert_eq!(Normalization::fit(INPUTS, &[s], false).target_std, 1.0);
    }
}
