//! The network as a candle graph, for training (BPTT) and for the
//! reference (candle) forward pass.
//!
//! Each LSTM layer keeps one fused gate matrix `W = [W_x; b; W_h]` of shape
//! `[in + 1 + H, 4H]` (columns: gates i, f, g, o), so a step is one matrix
//! product `[x_t, 1, h_{t−1}]·W` — the bias rides on a constant-1 input
//! column instead of costing a broadcast add — followed by the fused cell
//! op of [`crate::cell`]. For training, each LSTM layer runs over the whole
//! batch as one op ([`crate::layer`]) and so does each FC layer
//! ([`crate::dense`]); the step-by-step path uses candle's own ops.
//!
//! ## Batches, padding and the mask
//! A mini-batch of sequences is sorted by length, longest first, and
//! conceptually padded to `[T_max × B]` steps. Its mask is the number of
//! real rows at each step, `active[t]`: because of the sort, the real rows
//! of step `t` are exactly rows `0..active[t]`. The padded rows are never
//! stored or computed: the batch keeps only the real rows, step by step
//! ("packed", `[N × 7]` with `N = Σ lengths`, in shards; see
//! [`crate::layer`]), so padded steps add neither loss nor work. The
//! targets are packed the same way, and the loss is the mean squared error
//! over the `N` real steps: every real step weighs the same, whatever its
//! sequence's length.

use candle_core::{DType, Device, Result, Tensor, Var};

use crate::cell::{check_dtype, lstm_cell};
use crate::dense::DenseOp;
use crate::layer::{LstmLayerOp, Packing, Pool};
use crate::model::{DenseWeights, LstmWeights, Normalization, Weights};
use crate::track::Track;

/// One LSTM layer: `w` is `[input + 1 + hidden, 4·hidden]`.
struct LstmLayer {
    w: Tensor,
    input: usize,
    hidden: usize,
}

/// One dense layer: `w` is `[input, output]`, `b` is `[1, output]`.
struct DenseLayer {
    w: Tensor,
    b: Tensor,
}

/// A packed, sorted mini-batch (see the module docs).
pub(crate) struct Batch {
    /// `[N, width]` normalised inputs, step-major.
    x: Tensor,
    /// Row layout (shards, rows per step).
    packing: Packing,
    /// `[N, 1]` encoded targets, in the same order.
    pub(crate) target: Tensor,
    /// `N`, the number of real steps.
    pub(crate) steps: usize,
}

impl Batch {
    /// Builds the batch from sequences in any order (empty ones are
    /// skipped).
    pub(crate) fn new(seqs: &[&Track], norm: &Normalization, dtype: DType, dev: &Device) -> Result<Batch> {
        let width = norm.width();
        let mut order: Vec<&Track> = seqs.iter().copied().filter(|s| !s.is_empty()).collect();
        // Stable: equal lengths keep the caller's order.
        order.sort_by_key(|s| std::cmp::Reverse(s.len()));
        let lengths: Vec<usize> = order.iter().map(|s| s.len()).collect();
        let (packing, members) = Packing::new(&lengths);
        let mut x = Vec::new();
        let mut target = Vec::new();
        for (shard, m) in packing.shards.iter().zip(&members) {
            for t in 0..shard.active.len() {
                for &i in m.iter().take_while(|&&i| lengths[i] > t) {
                    let at = x.len();
                    x.resize(at + width, 0.0);
                    norm.apply_into(order[i].input(t), &mut x[at..]);
                    target.push(norm.encode(order[i].omega[t]));
                }
            }
        }
        let steps = target.len();
        debug_assert_eq!(steps, packing.rows());
        let x = Tensor::from_vec(x, (steps, width), dev)?.to_dtype(dtype)?;
        let target = Tensor::from_vec(target, (steps, 1), dev)?.to_dtype(dtype)?;
        Ok(Batch { x, packing, target, steps })
    }
}

/// The LSTM network in candle.
pub(crate) struct Net {
    lstm: Vec<LstmLayer>,
    dense: Vec<DenseLayer>,
    vars: Vec<Var>,
    dtype: DType,
    device: Device,
    /// Whether LSTM shards may run on separate threads (the results are
    /// the same either way; tests turn it off to prove it).
    pub(crate) threads: bool,
    /// Scratch buffers of the LSTM layer ops.
    pool: Pool,
}

impl Net {
    /// Builds the graph's parameters from `weights`. With `trainable` they
    /// are candle `Var`s (see [`Net::vars`]); otherwise plain tensors.
    pub(crate) fn new(weights: &Weights, dtype: DType, trainable: bool) -> Result<Net> {
        check_dtype(dtype)?;
        let device = Device::Cpu;
        let mut vars = Vec::new();
        let mut param = |data: Vec<f32>, shape: (usize, usize)| -> Result<Tensor> {
            let t = Tensor::from_vec(data, shape, &device)?.to_dtype(dtype)?;
            if trainable {
                let v = Var::from_tensor(&t)?;
                let t = v.as_tensor().clone();
                vars.push(v);
                Ok(t)
            } else {
                Ok(t)
            }
        };
        let mut lstm = Vec::new();
        for l in &weights.lstm {
            lstm.push(LstmLayer {
                w: param(fuse(l), (l.input + 1 + l.hidden, 4 * l.hidden))?,
                input: l.input,
                hidden: l.hidden,
            });
        }
        let mut dense = Vec::new();
        for d in &weights.dense {
            let w = param(transpose(&d.w, d.output, d.input), (d.input, d.output))?;
            let b = param(d.bias.clone(), (1, d.output))?;
            dense.push(DenseLayer { w, b });
        }
        Ok(Net { lstm, dense, vars, dtype, device, threads: true, pool: Pool::default() })
    }

    /// The trainable variables (empty unless built `trainable`).
    pub(crate) fn vars(&self) -> &[Var] {
        &self.vars
    }

    pub(crate) fn device(&self) -> &Device {
        &self.device
    }

    /// Reads the current parameters back.
    pub(crate) fn weights(&self) -> Result<Weights> {
        let read = |t: &Tensor| -> Result<Vec<f32>> { t.to_dtype(DType::F32)?.flatten_all()?.to_vec1::<f32>() };
        let mut lstm = Vec::new();
        for l in &self.lstm {
            lstm.push(unfuse(&read(&l.w)?, l.input, l.hidden));
        }
        let mut dense = Vec::new();
        for d in &self.dense {
            let (input, output) = d.w.dims2()?;
            dense.push(DenseWeights { input, output, w: transpose(&read(&d.w)?, input, output), bias: read(&d.b)? });
        }
        Ok(Weights { lstm, dense })
    }

    /// The encoded outputs `[N, 1]` of every real step of `batch`, in the
    /// batch's step-major order.
    pub(crate) fn forward(&self, batch: &Batch) -> Result<Tensor> {
        if batch.steps == 0 {
            return Tensor::zeros((0, 1), self.dtype, &self.device);
        }
        let mut z = batch.x.clone();
        for (li, layer) in self.lstm.iter().enumerate() {
            let op = LstmLayerOp::new(
                layer.input,
                layer.hidden,
                batch.packing.clone(),
                li > 0,
                self.threads,
                self.pool.clone(),
            );
            z = z.apply_op2(&layer.w, op)?;
        }
        let last = self.dense.len().saturating_sub(1);
        for (k, d) in self.dense.iter().enumerate() {
            z = z.apply_op3(&d.w, &d.b, DenseOp { relu: k < last })?;
        }
        Ok(z)
    }

    /// The FC layers on `[N, H]` hidden outputs, in place, with candle's
    /// own ops (the step-by-step reference path; training uses
    /// [`DenseOp`]).
    fn head(&self, z: &mut Tensor) -> Result<()> {
        let last = self.dense.len().saturating_sub(1);
        for (k, d) in self.dense.iter().enumerate() {
            *z = z.matmul(&d.w)?.broadcast_add(&d.b)?;
            if k < last {
                *z = z.relu()?;
            }
        }
        Ok(())
    }

    /// Mean squared error over the real steps of `batch` (encoded units).
    pub(crate) fn loss(&self, batch: &Batch) -> Result<Tensor> {
        (self.forward(batch)? - &batch.target)?.sqr()?.mean_all()
    }

    /// A fresh per-episode state: `(h, c)` per LSTM layer, `[1, H]` zeros.
    pub(crate) fn zero_state(&self) -> Result<Vec<(Tensor, Tensor)>> {
        self.lstm
            .iter()
            .map(|l| {
                let z = Tensor::zeros((1, l.hidden), self.dtype, &self.device)?;
                Ok((z.clone(), z))
            })
            .collect()
    }

    /// One step for a single sequence: `x` is the normalised input row; the
    /// state is updated in place; returns the encoded output.
    pub(crate) fn step(&self, x: &[f32], state: &mut [(Tensor, Tensor)]) -> Result<f64> {
        let mut row = vec![1f32; x.len() + 1];
        row[..x.len()].copy_from_slice(x);
        let mut inp = Tensor::from_slice(&row, (1, x.len() + 1), &self.device)?.to_dtype(self.dtype)?;
        let one = Tensor::ones((1, 1), self.dtype, &self.device)?;
        for (li, (layer, (h, c))) in self.lstm.iter().zip(state.iter_mut()).enumerate() {
            let v = if li == 0 { Tensor::cat(&[&inp, &*h], 1)? } else { Tensor::cat(&[&inp, &one, &*h], 1)? };
            let (hn, cn) = lstm_cell(&v.matmul(&layer.w)?, c, layer.hidden)?;
            (*h, *c) = (hn.clone(), cn);
            inp = hn;
        }
        self.head(&mut inp)?;
        inp.flatten_all()?
            .to_dtype(DType::F64)?
            .to_vec1::<f64>()?
            .first()
            .copied()
            .ok_or_else(|| candle_core::Error::Msg("empty network output".into()))
    }
}

/// `[4H × in]`, `[4H × H]`, `[4H]` → `[in + 1 + H, 4H]` (row-major).
fn fuse(l: &LstmWeights) -> Vec<f32> {
    let g = 4 * l.hidden;
    let k = l.input + 1 + l.hidden;
    let mut w = vec![0f32; k * g];
    for col in 0..g {
        for i in 0..l.input {
            w[i * g + col] = l.w_ih[col * l.input + i];
        }
        w[l.input * g + col] = l.bias[col];
        for j in 0..l.hidden {
            w[(l.input + 1 + j) * g + col] = l.w_hh[col * l.hidden + j];
        }
    }
    w
}

/// The inverse of [`fuse`].
fn unfuse(w: &[f32], input: usize, hidden: usize) -> LstmWeights {
    let g = 4 * hidden;
    let mut l =
        LstmWeights { input, hidden, w_ih: vec![0.0; g * input], w_hh: vec![0.0; g * hidden], bias: vec![0.0; g] };
    for col in 0..g {
        for i in 0..input {
            l.w_ih[col * input + i] = w[i * g + col];
        }
        l.bias[col] = w[input * g + col];
        for j in 0..hidden {
            l.w_hh[col * hidden + j] = w[(input + 1 + j) * g + col];
        }
    }
    l
}

/// Transposes a row-major `[rows × cols]` matrix.
fn transpose(w: &[f32], rows: usize, cols: usize) -> Vec<f32> {
    let mut t = vec![0f32; w.len()];
    for r in 0..rows {
        for c in 0..cols {
            t[c * rows + r] = w[r * cols + c];
        }
    }
    t
}
