//! The allocation-free f32 inference kernel behind [`crate::FastPlanner`].
//!
//! A batch-1 LSTM step is a matrix–vector product of the fused gate matrix
//! `[4H × (in + H)]` with `[x_t; h_{t−1}]`, then the cell update. Candle
//! spends 10–17 µs per batch-1 step, mostly per-op overhead; this kernel
//! does the same arithmetic with no allocation and no dispatch:
//!
//! - **Packing.** The gate matrix is stored in row blocks of [`BLOCK`]
//!   outputs, each block column-interleaved (`[block][k][BLOCK]`), rows
//!   padded with zeros to a multiple of [`BLOCK`]. A block's [`BLOCK`]
//!   accumulators live in SIMD registers while the weights stream through
//!   strictly sequentially, one cache line after the other.
//! - **Fixed-size arrays.** The inner loops run over `[f32; BLOCK]` and
//!   `[f32; 8]` arrays (each input pre-splatted over eight lanes), so there
//!   are no bounds checks inside and the compiler keeps the accumulators
//!   in SIMD registers. The binary targets baseline x86-64 (SSE2); where
//!   the CPU has AVX, the matrix–vector product runs a copy of the same
//!   code compiled for 256-bit vectors (picked at run time; one audited
//!   `unsafe` call). No fused multiply–add: both paths give bit-identical
//!   results. A multiply and an add per lane-weight bound an `L128F64`
//!   step (69k multiply–adds) at ~5 µs with SSE2 and about half with AVX.
//! - **Activations** are [`crate::fastmath`]'s branch-free rational tanh
//!   and the sigmoid built on it, the same the training cell uses.
//! - **State** (`h`, `c` per layer and the matrix–vector buffers) is
//!   allocated once, when the kernel is built.

use crate::cell::cell_row;
use crate::model::{INPUTS, Model, Normalization, OMEGA_LIMIT};

/// Outputs computed together by one pass over the input vector.
pub const BLOCK: usize = 32;

/// Width of the accumulator vectors: 8 lanes, one 256-bit register with
/// AVX, two 128-bit ones without.
const LANES: usize = 8;

/// One accumulator vector.
type Lanes = [f32; LANES];

/// A row-blocked matrix with its bias: `y = W·v + b`.
#[derive(Debug, Clone)]
struct Packed {
    /// Logical output rows.
    rows: usize,
    /// Input width `k`.
    k: usize,
    /// `[rows / BLOCK][k]` arrays of [`BLOCK`] weights.
    w: Vec<[f32; BLOCK]>,
    /// `rows / BLOCK` arrays of bias.
    b: Vec<[f32; BLOCK]>,
}

impl Packed {
    /// Packs `rows` logical rows given by `weight(r, j)` (`j < k`) and
    /// `bias(r)`.
    fn new(rows: usize, k: usize, weight: impl Fn(usize, usize) -> f32, bias: impl Fn(usize) -> f32) -> Packed {
        let blocks = rows.div_ceil(BLOCK);
        let mut w = vec![[0f32; BLOCK]; blocks * k];
        let mut b = vec![[0f32; BLOCK]; blocks];
        for r in 0..rows {
            let (blk, lane) = (r / BLOCK, r % BLOCK);
            b[blk][lane] = bias(r);
            for j in 0..k {
                w[blk * k + j][lane] = weight(r, j);
            }
        }
        Packed { rows, k, w, b }
    }

    /// `out = W·v + b` over whole blocks (`out.len() = blocks·BLOCK`);
    /// `splat` is scratch of at least `k` entries.
    ///
    /// On x86-64 CPUs with AVX the same code runs compiled for 256-bit
    /// vectors. The arithmetic is unchanged — the same multiplies and adds
    /// in the same order in every lane, no fused multiply–add — so both
    /// paths give bit-identical results and a model behaves the same on
    /// every machine.
    #[inline]
    fn matvec(&self, v: &[f32], splat: &mut [Lanes], out: &mut [[f32; BLOCK]]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: `matvec_avx` only needs the AVX instructions its
            // `target_feature` enables, and the check above found them on
            // this CPU.
            #[allow(unsafe_code)]
            unsafe {
                return self.matvec_avx(v, splat, out);
            }
        }
        self.matvec_portable(v, splat, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn matvec_avx(&self, v: &[f32], splat: &mut [Lanes], out: &mut [[f32; BLOCK]]) {
        self.matvec_portable(v, splat, out);
    }

    #[inline(always)]
    fn matvec_portable(&self, v: &[f32], splat: &mut [Lanes], out: &mut [[f32; BLOCK]]) {
        // Each input repeated over the lanes once, so the inner loop loads
        // it as one vector instead of broadcasting it for every block.
        let splat = &mut splat[..self.k];
        for (s, &x) in splat.iter_mut().zip(&v[..self.k]) {
            *s = [x; LANES];
        }
        for ((wb, b), o) in self.w.chunks_exact(self.k).zip(&self.b).zip(out.iter_mut()) {
            let mut acc: [Lanes; BLOCK / LANES] = std::array::from_fn(|q| std::array::from_fn(|l| b[LANES * q + l]));
            for (wk, x) in wb.iter().zip(splat.iter()) {
                let (wk, _) = wk.as_chunks::<LANES>();
                for (a, w) in acc.iter_mut().zip(wk) {
                    for l in 0..LANES {
                        a[l] += w[l] * x[l];
                    }
                }
            }
            *o = std::array::from_fn(|r| acc[r / LANES][r % LANES]);
        }
    }

    fn blocks(&self) -> usize {
        self.b.len()
    }
}

/// One LSTM layer: packed gates and its state.
#[derive(Debug, Clone)]
struct Layer {
    hidden: usize,
    input: usize,
    gates: Packed,
    /// `[x; h_{t−1}]`: the layer input followed by its own last output.
    v: Vec<f32>,
    c: Vec<f32>,
}

/// The stateful fast forward pass of a [`Model`].
#[derive(Debug, Clone)]
pub(crate) struct Kernel {
    norm: Normalization,
    layers: Vec<Layer>,
    /// Hidden FC layers (ReLU) then the output layer (one row).
    dense: Vec<Packed>,
    /// Gate pre-activations, sized for the widest layer.
    z: Vec<[f32; BLOCK]>,
    /// FC activations, ping-pong between `a` and `b`.
    a: Vec<f32>,
    b: Vec<f32>,
    /// The previous cell state of the layer being stepped.
    c_prev: Vec<f32>,
    /// Matrix–vector scratch (inputs repeated over four lanes).
    splat: Vec<Lanes>,
}

impl Kernel {
    pub(crate) fn new(model: &Model) -> Kernel {
        let w = &model.weights;
        let mut layers = Vec::new();
        for l in &w.lstm {
            let (input, hidden) = (l.input, l.hidden);
            let k = input + hidden;
            let gates = Packed::new(
                4 * hidden,
                k,
                |r, j| if j < input { l.w_ih[r * input + j] } else { l.w_hh[r * hidden + (j - input)] },
                |r| l.bias[r],
            );
            layers.push(Layer { hidden, input, gates, v: vec![0.0; k], c: vec![0.0; hidden] });
        }
        let dense: Vec<Packed> = w
            .dense
            .iter()
            .map(|d| Packed::new(d.output, d.input, |r, j| d.w[r * d.input + j], |r| d.bias[r]))
            .collect();
        let zb = layers.iter().map(|l| l.gates.blocks()).chain(dense.iter().map(Packed::blocks)).max().unwrap_or(0);
        let widest = w.dense.iter().map(|d| d.input.max(d.output)).max().unwrap_or(1);
        let c_prev = vec![0.0; layers.iter().map(|l| l.hidden).max().unwrap_or(0)];
        let k_max = layers.iter().map(|l| l.gates.k).chain(dense.iter().map(|d| d.k)).max().unwrap_or(0);
        Kernel {
            norm: model.norm.clone(),
            layers,
            dense,
            z: vec![[0.0; BLOCK]; zb],
            a: vec![0.0; widest],
            b: vec![0.0; widest],
            c_prev,
            splat: vec![[0.0; LANES]; k_max],
        }
    }

    /// Zeroes the recurrent state (start of an episode).
    pub(crate) fn reset(&mut self) {
        for l in &mut self.layers {
            l.v.fill(0.0);
            l.c.fill(0.0);
        }
    }

    /// One step on the raw (unnormalised) inputs; returns ω, not clamped.
    pub(crate) fn step_raw(&mut self, x: &[f32; INPUTS]) -> f32 {
        let z = self.z.as_flattened_mut();
        for li in 0..self.layers.len() {
            // The layer's input: the normalised features, or the new output
            // of the layer below.
            let (lo, hi) = self.layers.split_at_mut(li);
            let layer = &mut hi[0];
            match lo.last() {
                None => layer.v[..INPUTS].copy_from_slice(&self.norm.apply(x)),
                Some(below) => layer.v[..below.hidden].copy_from_slice(&below.v[below.input..]),
            }
            let h = layer.hidden;
            layer.gates.matvec(&layer.v, &mut self.splat, as_blocks(&mut z[..layer.gates.blocks() * BLOCK]));
            let (c, hv) = (&mut layer.c, &mut layer.v[layer.input..]);
            self.c_prev[..h].copy_from_slice(c);
            cell_row(&mut z[..4 * h], &self.c_prev[..h], c, hv); // eqs. (2)–(7)
        }
        let last = self.layers.last().map_or(&[][..], |l| &l.v[l.input..]);
        let mut width = last.len();
        self.a[..width].copy_from_slice(last);
        let n_dense = self.dense.len();
        for (k, d) in self.dense.iter().enumerate() {
            d.matvec(&self.a[..width], &mut self.splat, as_blocks(&mut z[..d.blocks() * BLOCK]));
            let hidden = k + 1 < n_dense;
            for (o, &y) in self.b[..d.rows].iter_mut().zip(&z[..d.rows]) {
                *o = if hidden { y.max(0.0) } else { y }; // ReLU on hidden FC layers
            }
            std::mem::swap(&mut self.a, &mut self.b);
            width = d.rows;
        }
        self.norm.decode(self.a[0])
    }

    /// One step; returns ω clamped to ±π/2 (§3.2).
    pub(crate) fn step(&mut self, x: &[f32; INPUTS]) -> f32 {
        self.step_raw(x).clamp(-OMEGA_LIMIT, OMEGA_LIMIT)
    }
}

/// Views a flat slice whose length is a multiple of [`BLOCK`] as blocks.
fn as_blocks(s: &mut [f32]) -> &mut [[f32; BLOCK]] {
    s.as_chunks_mut::<BLOCK>().0
}

#[cfg(test)]
mod avx_tests {
    use super::*;

    /// The AVX copy of the matrix–vector product must give the very bits of
    /// the portable one, so a model behaves the same on every CPU.
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn avx_and_portable_products_are_bit_identical() {
        if !std::arch::is_x86_feature_detected!("avx") {
            return;
        }
        let (rows, k) = (512, 136);
        let w = |r: usize, j: usize| ((r * 31 + j * 17) % 97) as f32 / 97.0 - 0.5;
        let p = Packed::new(rows, k, w, |r| (r % 7) as f32 * 0.01);
        let v: Vec<f32> = (0..k).map(|j| ((j * 13) % 11) as f32 * 0.3 - 1.4).collect();
        let mut splat = vec![[0.0; LANES]; k];
        let (mut a, mut b) = (vec![[0.0; BLOCK]; p.blocks()], vec![[0.0; BLOCK]; p.blocks()]);
        p.matvec_portable(&v, &mut splat, &mut a);
        #[allow(unsafe_code)]
        // SAFETY: AVX was detected above.
        unsafe {
            p.matvec_avx(&v, &mut splat, &mut b)
        };
        let bits = |x: &[[f32; BLOCK]]| x.iter().flatten().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
    }
}
