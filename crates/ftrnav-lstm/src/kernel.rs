//! The allocation-free f32 inference kernel behind [`crate::FastPlanner`].
//!
//! A batch-1 LSTM step is a matrix–vector product of the fused gate matrix
//! `[4H × (in + H)]` with `[x_t; h_{t−1}]`, then the cell update. Candle
//! spends 10–17 µs per batch-1 step, mostly per-op overhead; this kernel
//! does the same arithmetic with no allocation and no dispatch.
//!
//! - **Packing.** Each matrix is stored in row blocks, each block
//!   column-interleaved (`[block][k][width]`), rows padded with zeros to a
//!   multiple of the block width, in 64-byte-aligned cache lines (vector
//!   loads that straddle two lines made the product ~40 % slower, the
//!   weights streaming from L2). A block's outputs live in eight SIMD
//!   accumulators while its weights stream through strictly sequentially,
//!   prefetched 4 KiB ahead.
//! - **Three compiled copies, picked at run time** ([`Isa`]). The binary
//!   targets baseline x86-64 (SSE2); the *portable* copy is plain Rust over
//!   fixed-size arrays that the compiler vectorises (blocks of 32 outputs).
//!   Where the CPU has AVX or AVX-512F, the whole step — the products, the
//!   cell and the FC head — runs a copy compiled for that instruction set,
//!   its products written with intrinsics ([`x86`]): blocks of 64 outputs
//!   in eight 256-bit registers, or of 128 in eight 512-bit ones. A narrow
//!   matrix (the FC head) gets narrower blocks, so that little is padding.
//! - **Bit-identical everywhere.** Every output starts from its bias and
//!   adds `w_j·x_j` for `j = 0, 1, …, k − 1` in that order, a separate
//!   multiply and add each — never a fused multiply–add, whose single
//!   rounding would change the bits. The lanes of a vector are independent
//!   outputs, so the block width and vector width do not change any
//!   output's arithmetic, and the activations are the same branch-free
//!   `+ − × ÷ min max` code in every copy. So a model gives the very same
//!   numbers on every x86-64 machine whatever copy it runs (tests
//!   `every_copy_gives_the_recorded_bits*`, whose digests were recorded
//!   with the first, SSE2/AVX-only kernel).
//! - **Activations** are [`crate::fastmath`]'s branch-free rational tanh
//!   and the sigmoid built on it, the same the training cell uses.
//! - **State** (`h`, `c` per layer and the matrix–vector buffers) is
//!   allocated once, when the kernel is built.
//! - **Speed.** An `L128F64` step (77k multiply–adds over 310 KB of
//!   weights, which stay in L2) takes ~5 µs with SSE2, ~3 µs with AVX and
//!   ~2.5 µs with AVX-512 on the project's Xeon; the wide copies are bound
//!   by how fast L2 feeds the weights to the core.
//!
//! `unsafe` is confined to: the dispatch to a copy whose instruction set
//! was detected on this CPU, the vector loads and stores of [`x86`] (each
//! on a reference of exactly the size loaded or stored) and the prefetch
//! hint (which reads nothing and cannot fault).

use crate::cell::cell_row;
#[cfg(test)]
use crate::model::INPUTS;
use crate::model::{Model, Normalization, OMEGA_LIMIT};

mod int8;
mod lockstep;
#[cfg(target_arch = "x86_64")]
mod x86;

pub(crate) use int8::Int8;
pub(crate) use lockstep::Lockstep;

/// Outputs of one packed row block of the portable kernel; the AVX and
/// AVX-512 kernels pack blocks up to 2 and 4 times as wide.
pub const BLOCK: usize = 32;

/// Floats in one 64-byte cache line.
const LINE: usize = 16;

/// How far ahead of the row it multiplies a matrix–vector product asks for
/// the weights, in bytes.
const PREFETCH_AHEAD: usize = 4096;

/// One cache line of weights. Packed matrices are vectors of lines, so
/// every vector load is aligned.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Line([f32; LINE]);

/// An instruction-set level the kernel has a compiled copy for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Isa {
    /// Whatever the build targets (SSE2 on baseline x86-64).
    Portable,
    /// AVX: 256-bit vectors.
    Avx,
    /// AVX-512F: 512-bit vectors.
    Avx512,
}

impl Isa {
    /// Every level, narrowest first.
    pub(crate) const ALL: [Isa; 3] = [Isa::Portable, Isa::Avx, Isa::Avx512];

    /// Whether this CPU can run the level's copy.
    pub(crate) fn supported(self) -> bool {
        match self {
            Isa::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx => std::arch::is_x86_feature_detected!("avx"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The widest level this CPU supports.
    fn best() -> Isa {
        Isa::ALL.into_iter().rev().find(|i| i.supported()).unwrap_or(Isa::Portable)
    }

    /// The widest block the level's copy packs, in cache lines per row:
    /// eight accumulator registers' worth of outputs (32, 64 or 128).
    const fn lines(self) -> usize {
        match self {
            Isa::Portable => BLOCK / LINE,
            Isa::Avx => 2 * BLOCK / LINE,
            Isa::Avx512 => 4 * BLOCK / LINE,
        }
    }
}

/// A row-blocked matrix with its bias: `y = W·v + b`.
#[derive(Debug, Clone)]
pub(crate) struct Packed {
    /// Logical output rows.
    rows: usize,
    /// Input width `k`.
    k: usize,
    /// Cache lines per row of a block: blocks are `16·lines` outputs.
    lines: usize,
    /// `[blocks][k][lines]` lines of weights.
    w: Vec<Line>,
    /// `[blocks][lines]` lines of bias.
    b: Vec<Line>,
}

/// A packed matrix a [`Kernel`] steps with: the f32 [`Packed`] or the
/// int8 [`Int8`].
pub(crate) trait Matrix: std::fmt::Debug + Clone {
    /// What one product needs besides its input and output (the int8
    /// matrices' quantised input); made once, with the kernel.
    type Scratch: std::fmt::Debug + Clone;
    /// Logical output rows.
    fn rows(&self) -> usize;
    /// Outputs including the padding (the length `out` must have).
    fn padded(&self) -> usize;
    /// A scratch large enough for products with `self`.
    fn scratch(&self) -> Self::Scratch;
    /// The larger of `a` and `b`.
    fn larger(a: Self::Scratch, b: Self::Scratch) -> Self::Scratch;
}

impl Matrix for Packed {
    type Scratch = ();
    fn rows(&self) -> usize {
        self.rows
    }
    fn padded(&self) -> usize {
        Packed::padded(self)
    }
    fn scratch(&self) {}
    fn larger((): (), (): ()) {}
}

impl Packed {
    /// Packs `rows` logical rows given by `weight(r, j)` (`j < k`) and
    /// `bias(r)` in blocks of up to `max_lines` lines per row (fewer,
    /// down to one, for a narrow matrix), padded with zero rows.
    fn new(
        max_lines: usize,
        rows: usize,
        k: usize,
        weight: impl Fn(usize, usize) -> f32,
        bias: impl Fn(usize) -> f32,
    ) -> Packed {
        let lines = rows.div_ceil(LINE).next_power_of_two().min(max_lines);
        let width = lines * LINE;
        let blocks = rows.div_ceil(width);
        let mut w = vec![Line([0.0; LINE]); blocks * k * lines];
        let mut b = vec![Line([0.0; LINE]); blocks * lines];
        for r in 0..rows {
            let (blk, lane) = (r / width, r % width);
            b[r / LINE].0[r % LINE] = bias(r);
            for j in 0..k {
                w[(blk * k + j) * lines + lane / LINE].0[lane % LINE] = weight(r, j);
            }
        }
        Packed { rows, k, lines, w, b }
    }

    /// The weight of row `r`, input `j`.
    fn weight(&self, r: usize, j: usize) -> f32 {
        let width = self.lines * LINE;
        let (blk, lane) = (r / width, r % width);
        self.w[(blk * self.k + j) * self.lines + lane / LINE].0[lane % LINE]
    }

    /// The bias of row `r`.
    fn bias(&self, r: usize) -> f32 {
        self.b[r / LINE].0[r % LINE]
    }

    /// The same matrix packed in blocks of at most `max_lines` lines.
    fn repacked(&self, max_lines: usize) -> Packed {
        Packed::new(max_lines, self.rows, self.k, |r, j| self.weight(r, j), |r| self.bias(r))
    }

    /// Outputs including the padding.
    fn padded(&self) -> usize {
        self.b.len() * LINE
    }

    /// The blocks: `(weights [k·lines], bias [lines])`; with no inputs
    /// (`k = 0`) each block's weights are empty.
    fn blocks(&self) -> impl Iterator<Item = (&[Line], &[Line])> {
        let per = self.k * self.lines;
        self.b.chunks_exact(self.lines).enumerate().map(move |(blk, b)| (&self.w[blk * per..][..per], b))
    }

    /// The portable `out = W·v + b` (`out.len() ≥ padded`).
    #[inline(always)]
    fn matvec_portable(&self, v: &[f32], out: &mut [f32]) {
        match self.lines {
            1 => self.matvec_lines::<1>(v, out),
            _ => self.matvec_lines::<2>(v, out),
        }
    }

    /// [`Packed::matvec_portable`] on blocks of `L` lines per row: the
    /// compiler vectorises the inner loop along the outputs of a line.
    #[inline(always)]
    fn matvec_lines<const L: usize>(&self, v: &[f32], out: &mut [f32]) {
        assert_eq!(self.lines, L, "matrix packed {} lines wide", self.lines);
        let (out, _) = out.as_chunks_mut::<LINE>();
        for ((wb, b), o) in self.blocks().zip(out.chunks_exact_mut(L)) {
            let mut acc: [[f32; LINE]; L] = std::array::from_fn(|i| b[i].0);
            for (wk, &x) in wb.chunks_exact(L).zip(&v[..self.k]) {
                prefetch(wk);
                for (a, w) in acc.iter_mut().zip(wk) {
                    for (a, &w) in a.iter_mut().zip(&w.0) {
                        *a += w * x;
                    }
                }
            }
            o.copy_from_slice(&acc);
        }
    }
}

/// Asks for the cache lines [`PREFETCH_AHEAD`] bytes past `row` to be
/// brought into L1 (a hint: nothing is read, nothing can fault).
#[inline(always)]
fn prefetch(row: &[Line]) {
    #[cfg(target_arch = "x86_64")]
    for line in row {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let p = std::ptr::from_ref(line).cast::<i8>().wrapping_add(PREFETCH_AHEAD);
        #[allow(unsafe_code)]
        // SAFETY: a prefetch reads no memory and cannot fault, whatever
        // the address (formed with `wrapping_add`, so without UB);
        // `prefetcht0` is SSE, part of baseline x86-64.
        unsafe {
            _mm_prefetch::<_MM_HINT_T0>(p);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = row;
}

/// One LSTM layer: packed gates and its state.
#[derive(Debug, Clone)]
struct Layer<M = Packed> {
    hidden: usize,
    input: usize,
    gates: M,
    /// `[x; h_{t−1}]`: the layer input followed by its own last output.
    v: Vec<f32>,
    c: Vec<f32>,
}

/// The stateful fast forward pass of a [`Model`], on f32 matrices
/// ([`Packed`], the default) or int8 ones ([`Int8`]).
#[derive(Debug, Clone)]
pub(crate) struct Kernel<M: Matrix = Packed> {
    /// The compiled copy [`Kernel::step_raw`] runs, which the matrices are
    /// packed for; always one this CPU supports (for [`Int8`] matrices,
    /// `Avx` stands for AVX2 and `Avx512` for AVX-512 VNNI).
    isa: Isa,
    norm: Normalization,
    layers: Vec<Layer<M>>,
    /// Hidden FC layers (ReLU) then the output layer (one row).
    dense: Vec<M>,
    /// The products' scratch.
    scratch: M::Scratch,
    /// Matrix–vector outputs, sized for the widest (padded) matrix.
    z: Vec<f32>,
    /// FC activations, ping-pong between `a` and `b`.
    a: Vec<f32>,
    b: Vec<f32>,
    /// The previous cell state of the layer being stepped.
    c_prev: Vec<f32>,
}

impl<M: Matrix> Kernel<M> {
    /// Inputs per step.
    pub(crate) fn width(&self) -> usize {
        self.norm.width()
    }

    /// Zeroes the recurrent state (start of an episode).
    pub(crate) fn reset(&mut self) {
        for l in &mut self.layers {
            l.v.fill(0.0);
            l.c.fill(0.0);
        }
    }

    /// One step, the products by `matvec` (`out = W·v + b`); inlined into
    /// each compiled copy, so that the cell and FC loops are vectorised
    /// for the copy's instruction set too.
    #[inline(always)]
    fn step_with(&mut self, x: &[f32], matvec: impl Fn(&M, &[f32], &mut [f32], &mut M::Scratch)) -> f32 {
        let z = &mut self.z[..];
        for li in 0..self.layers.len() {
            // The layer's input: the normalised features, or the new output
            // of the layer below.
            let (lo, hi) = self.layers.split_at_mut(li);
            let layer = &mut hi[0];
            match lo.last() {
                None => self.norm.apply_into(x, &mut layer.v[..layer.input]),
                Some(below) => layer.v[..below.hidden].copy_from_slice(&below.v[below.input..]),
            }
            let h = layer.hidden;
            matvec(&layer.gates, &layer.v, z, &mut self.scratch);
            let (c, hv) = (&mut layer.c, &mut layer.v[layer.input..]);
            self.c_prev[..h].copy_from_slice(c);
            cell_row(&mut z[..4 * h], &self.c_prev[..h], c, hv); // eqs. (2)–(7)
        }
        let last = self.layers.last().map_or(&[][..], |l| &l.v[l.input..]);
        let mut width = last.len();
        self.a[..width].copy_from_slice(last);
        let n_dense = self.dense.len();
        for (k, d) in self.dense.iter().enumerate() {
            matvec(d, &self.a[..width], z, &mut self.scratch);
            let hidden = k + 1 < n_dense;
            for (o, &y) in self.b[..d.rows()].iter_mut().zip(&z[..d.rows()]) {
                *o = if hidden { y.max(0.0) } else { y }; // ReLU on hidden FC layers
            }
            std::mem::swap(&mut self.a, &mut self.b);
            width = d.rows();
        }
        self.norm.decode(self.a[0])
    }
}

impl Kernel {
    /// The kernel of `model`, on the widest copy this CPU supports.
    pub(crate) fn new(model: &Model) -> Kernel {
        Kernel::for_isa(model, Isa::best())
    }

    /// The kernel of `model` on the copy for `isa`, or `None` where this
    /// CPU lacks it.
    #[cfg(test)]
    pub(crate) fn with_isa(model: &Model, isa: Isa) -> Option<Kernel> {
        isa.supported().then(|| Kernel::for_isa(model, isa))
    }

    /// The kernel of `model` on `isa`, which this CPU supports.
    fn for_isa(model: &Model, isa: Isa) -> Kernel {
        let lines = isa.lines();
        let w = &model.weights;
        let mut layers = Vec::new();
        for l in &w.lstm {
            let (input, hidden) = (l.input, l.hidden);
            let k = input + hidden;
            let gates = Packed::new(
                lines,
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
            .map(|d| Packed::new(lines, d.output, d.input, |r, j| d.w[r * d.input + j], |r| d.bias[r]))
            .collect();
        let z = layers.iter().map(|l| l.gates.padded()).chain(dense.iter().map(Packed::padded)).max().unwrap_or(0);
        let widest = w.dense.iter().map(|d| d.input.max(d.output)).max().unwrap_or(1);
        let c_prev = vec![0.0; layers.iter().map(|l| l.hidden).max().unwrap_or(0)];
        Kernel {
            isa,
            norm: model.norm.clone(),
            layers,
            dense,
            scratch: (),
            z: vec![0.0; z],
            a: vec![0.0; widest],
            b: vec![0.0; widest],
            c_prev,
        }
    }

    /// One step on the raw (unnormalised) inputs; returns ω, not clamped.
    pub(crate) fn step_raw(&mut self, x: &[f32]) -> f32 {
        debug_assert_eq!(x.len(), self.norm.width(), "input row width");
        #[cfg(target_arch = "x86_64")]
        #[allow(unsafe_code)]
        // SAFETY: `step_avx` and `step_avx512` need only the instructions
        // their `target_feature` enables, and `self.isa` is only ever a
        // level `Isa::supported` found on this CPU (`Kernel::new` takes
        // `Isa::best`, `Kernel::with_isa` checks).
        unsafe {
            match self.isa {
                Isa::Avx512 => return self.step_avx512(x),
                Isa::Avx => return self.step_avx(x),
                Isa::Portable => {}
            }
        }
        self.step_with(x, |p, v, out, ()| p.matvec_portable(v, out))
    }

    /// The step compiled for AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn step_avx(&mut self, x: &[f32]) -> f32 {
        self.step_with(x, |p, v, out, ()| x86::matvec_avx(p, v, out))
    }

    /// The step compiled for AVX-512F.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn step_avx512(&mut self, x: &[f32]) -> f32 {
        self.step_with(x, |p, v, out, ()| x86::matvec_avx512(p, v, out))
    }

    /// One step; returns ω clamped to ±π/2 (§3.2).
    pub(crate) fn step(&mut self, x: &[f32]) -> f32 {
        self.step_raw(x).clamp(-OMEGA_LIMIT, OMEGA_LIMIT)
    }

    /// Bytes of packed weights and biases one step reads.
    pub(crate) fn weight_bytes(&self) -> usize {
        self.matrices().map(|p| (p.w.len() + p.b.len()) * size_of::<Line>()).sum()
    }

    /// Reads every packed weight and bias once, in memory order, and
    /// returns their sum: the memory floor of one step, for benchmarks.
    pub(crate) fn stream(&self) -> f32 {
        #[cfg(target_arch = "x86_64")]
        if self.isa != Isa::Portable {
            #[allow(unsafe_code)]
            // SAFETY: `stream_avx` needs only AVX, which every level but
            // `Portable` includes, and `self.isa` is a level this CPU has.
            unsafe {
                return self.stream_avx();
            }
        }
        self.stream_with()
    }

    /// [`Kernel::stream`] compiled for AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn stream_avx(&self) -> f32 {
        self.stream_with()
    }

    /// The sum of [`Kernel::stream`] into four lines of independent
    /// accumulators (so that the adds overlap and memory sets the pace).
    #[inline(always)]
    fn stream_with(&self) -> f32 {
        let mut acc = [[0.0f32; LINE]; 4];
        for p in self.matrices() {
            for lines in [&p.w, &p.b] {
                let (chunks, rest) = lines.as_chunks::<4>();
                for c in chunks {
                    for (a, l) in acc.iter_mut().zip(c) {
                        for (a, &w) in a.iter_mut().zip(&l.0) {
                            *a += w;
                        }
                    }
                }
                for (a, l) in acc.iter_mut().zip(rest) {
                    for (a, &w) in a.iter_mut().zip(&l.0) {
                        *a += w;
                    }
                }
            }
        }
        acc.iter().flatten().sum()
    }

    /// Every packed matrix: the layers' gates, then the FC layers.
    fn matrices(&self) -> impl Iterator<Item = &Packed> {
        self.layers.iter().map(|l| &l.gates).chain(&self.dense)
    }
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use sha2::{Digest, Sha256};

    use super::*;

    /// SHA-256 over the bits of the output and of every layer's `h` and
    /// `c` after each of 400 steps (a reset halfway), on inputs that now
    /// and then saturate the gates.
    fn digest(k: Kernel) -> String {
        digest_with(k, Kernel::<Packed>::step_raw)
    }

    /// [`digest`] of a kernel on any matrices, stepped by `step`.
    fn digest_with<M: Matrix>(mut k: Kernel<M>, step: fn(&mut Kernel<M>, &[f32]) -> f32) -> String {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut h = Sha256::new();
        for t in 0..400 {
            if t == 200 {
                k.reset();
            }
            let scale = if t % 50 < 10 { 6.0 } else { 1.0 };
            let x: [f32; INPUTS] = std::array::from_fn(|_| rng.random_range(-3.0f32..3.0) * scale);
            h.update(step(&mut k, &x).to_bits().to_le_bytes());
            for l in &k.layers {
                for v in l.v.iter().chain(&l.c) {
                    h.update(v.to_bits().to_le_bytes());
                }
            }
        }
        format!("{:x}", h.finalize())
    }

    /// Every compiled copy this CPU can run (the others are skipped) gives
    /// the very bits recorded here with the original SSE2/AVX kernel, so a
    /// model behaves the same on every CPU and across kernel changes. The
    /// sizes cover blocks of one, two, four and eight lines per row, one
    /// to five blocks per matrix and padded ones.
    #[test]
    fn every_copy_gives_the_recorded_bits() {
        let golden = [
            ("L128F64", "d7c095fd3f91a51e6e7ed733532a0fdd8c4ef25de6b4be7df5aa53c0779e7432"),
            ("L100L50", "c219ee325d53551677c46f1ee43d623587f2c61c93c9f6b37046896bfbdb8ff7"),
            ("L7L3F5F2", "ba1fad15261a094a7ca7db4035777a18f1ef08f6935b61c853604bb4bc836fb9"),
            ("L150", "faa763c95022be5dbb257b47613bc74f4d2cf2824cec5d54e9b3e405ac639a81"),
            ("L33F17F9", "8bc44353da201df87c8c858b5c1baf694135abdd2cab7c85b63da79a8e052d71"),
        ];
        for (spec, want) in golden {
            let mut m = Model::new(spec.parse().expect("arch"), Normalization::default(), 3);
            for b in m.weights.buffers_mut() {
                for v in b.iter_mut() {
                    *v *= 1.5;
                }
            }
            for isa in Isa::ALL {
                if let Some(k) = Kernel::with_isa(&m, isa) {
                    assert_eq!(digest(k), want, "{spec} on {isa:?}");
                }
            }
        }
    }

    /// The golden tests' model of `spec`, with weights large enough that
    /// the gates sometimes saturate.
    fn scaled_model(spec: &str) -> Model {
        let mut m = Model::new(spec.parse().expect("arch"), Normalization::default(), 3);
        for b in m.weights.buffers_mut() {
            for v in b.iter_mut() {
                *v *= 1.5;
            }
        }
        m
    }

    /// Every lane of a lockstep batch gives the very bits of its own
    /// one-episode kernel, f32 and int8, on every copy this CPU runs,
    /// whichever lanes step together and in whatever order: batches of
    /// one, two and three lanes first, then a changing, shuffled subset
    /// each time (the last group smaller), one lane reset midway, and the
    /// lanes' `h` and `c` match at the end too. `L2L1` has int8 blocks of
    /// a single register.
    #[test]
    fn lockstep_lanes_give_the_bits_of_single_steps() {
        for spec in ["L128F64", "L100L50", "L7L3F5F2", "L33F17F9", "L2L1"] {
            let m = scaled_model(spec);
            for isa in Isa::ALL {
                if let Some(kernel) = Kernel::with_isa(&m, isa) {
                    let batch = Lockstep::new(&kernel, 11);
                    lanes_match_single_steps(&format!("{spec} on {isa:?}"), &kernel, batch, Kernel::<Packed>::step);
                }
                if let Some(kernel) = Kernel::int8_with(&Kernel::new(&m), isa) {
                    let batch = Lockstep::int8(&kernel, 11);
                    lanes_match_single_steps(&format!("{spec} int8 on {isa:?}"), &kernel, batch, Kernel::<Int8>::step);
                }
            }
        }
    }

    /// [`lockstep_lanes_give_the_bits_of_single_steps`] for one kernel and
    /// its lockstep form `batch`, the single episodes stepped by `step`.
    fn lanes_match_single_steps<M: Matrix>(
        what: &str,
        kernel: &Kernel<M>,
        mut batch: Lockstep,
        step: fn(&mut Kernel<M>, &[f32]) -> f32,
    ) {
        use rand::seq::SliceRandom;
        let lanes = batch.lanes();
        let mut single = vec![kernel.clone(); lanes];
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut out = vec![0.0; lanes];
        for t in 0..150 {
            let mut active: Vec<usize> = match t {
                0..3 => (0..lanes).skip(2 * t).take(t + 1).collect(),
                _ => (0..lanes).filter(|_| rng.random_bool(0.7)).collect(),
            };
            active.shuffle(&mut rng);
            if t == 70 {
                batch.reset(3);
                single[3].reset();
            }
            let scale = if t % 50 < 10 { 6.0 } else { 1.0 };
            let rows: Vec<f32> = (0..active.len() * INPUTS).map(|_| rng.random_range(-3.0f32..3.0) * scale).collect();
            batch.step(&active, &rows, &mut out);
            for (n, &l) in active.iter().enumerate() {
                let want = step(&mut single[l], &rows[n * INPUTS..][..INPUTS]);
                assert_eq!(out[n].to_bits(), want.to_bits(), "{what}, step {t}, lane {l}");
            }
        }
        for (l, k) in single.iter().enumerate() {
            for (bl, sl) in batch.layers.iter().zip(&k.layers) {
                let w = sl.v.len();
                assert_eq!(&bl.v[l * w..][..w], &sl.v[..], "{what}: lane {l}'s h");
                assert_eq!(&bl.c[l * sl.hidden..][..sl.hidden], &sl.c[..], "{what}: lane {l}'s c");
            }
        }
    }

    /// The int8 copies (portable, and AVX2 and AVX-512 VNNI where this
    /// CPU has them) give
    /// the very bits recorded here, on every block width, on padded
    /// matrices and on layers above the first.
    #[test]
    fn int8_copies_give_the_recorded_bits() {
        let golden = [
            ("L128F64", "2c0b791dd225e1e8a2eb57c66fc5f3e298cbfef1f7d480e2acc807ff01887163"),
            ("L100L50", "ed3b0cb1b32c6274e646937d10c49a660075904de3462b6a1adc1cfd39d45956"),
            ("L7L3F5F2", "724cc323e204c198cb809a4d277457be55849cbb9d471f48d5674e454fe879e1"),
            ("L150", "e5d33dc05a60eed5647158c6b94bef4a2af82d1fcbb3c42de624be2acc2b0a6a"),
            ("L33F17F9", "c16b47340b519a0a6f199a678520af1c2486a9a0202b512037ac98b2ddfb0583"),
        ];
        for (spec, want) in golden {
            let f32 = Kernel::new(&scaled_model(spec));
            for isa in Isa::ALL {
                let Some(k) = Kernel::int8_with(&f32, isa) else {
                    eprintln!("{spec}: this CPU lacks the int8 copy {isa:?}, not checked");
                    continue;
                };
                assert_eq!(digest_with(k, Kernel::<Int8>::step_raw), want, "{spec} on {isa:?}");
            }
        }
    }

    /// A two-layer LSTM, whose second layer is int8 on both its input
    /// and `h`, follows f32 as closely as the one-layer model does.
    #[test]
    fn int8_follows_f32_on_a_two_layer_model() {
        let m = Model::new("L100L50".parse().expect("arch"), Normalization::default(), 3);
        let mut f32 = Kernel::new(&m);
        let mut int8 = Kernel::int8(&f32);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut sum, mut size) = (0.0f32, 0.0f32);
        for _ in 0..400 {
            let x: [f32; INPUTS] = std::array::from_fn(|_| rng.random_range(-2.0f32..2.0));
            let y = f32.step_raw(&x);
            sum += (y - int8.step_raw(&x)).abs();
            size += y.abs();
        }
        assert!(sum > 0.0, "the second layer is quantised too");
        assert!(sum < 0.02 * size, "mean error {} against mean |y| {}", sum / 400.0, size / 400.0);
    }

    /// The int8 copy of the shipped LSTM_FT follows its f32 kernel closely
    /// over 400 steps of inputs in the features' range (a reset halfway).
    #[test]
    fn int8_follows_f32_on_the_shipped_model() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/lstm-ft");
        let m = Model::load(&dir).expect("shipped model");
        let mut f32 = Kernel::new(&m);
        let mut int8 = Kernel::int8(&f32);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut worst, mut sum) = (0.0f32, 0.0f32);
        for t in 0..400 {
            if t == 200 {
                f32.reset();
                int8.reset();
            }
            // Distances 0–5 m, the goal's angle ±π, its distance 0–30 m.
            let mut x: [f32; INPUTS] = std::array::from_fn(|_| rng.random_range(0.0f32..5.0));
            x[5] = rng.random_range(-3.1f32..3.1);
            x[6] = rng.random_range(0.0f32..30.0);
            let d = (f32.step(&x) - int8.step(&x)).abs();
            worst = worst.max(d);
            sum += d;
        }
        // Measured: mean 0.0025 rad, worst 0.022 rad (README).
        assert!(sum / 400.0 < 0.005 && worst < 0.05, "mean {} rad, worst {worst} rad", sum / 400.0);
        // A NaN or infinite feature (which the planner refuses before
        // the kernel) reaches the int8 copy's f32 inputs and goes where
        // it goes in f32.
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let mut x = [1.0; INPUTS];
            x[2] = bad;
            let (a, b) = (int8.step_raw(&x), f32.step_raw(&x));
            assert!(a.is_nan() == b.is_nan() && (a.is_nan() || (a - b).abs() < 0.1), "{bad}: int8 {a}, f32 {b}");
        }
    }

    /// The floor reads every packed weight: its sum is the weights' sum.
    #[test]
    fn the_floor_streams_every_weight() {
        let m = scaled_model("L33F17F9");
        let k = Kernel::new(&m);
        let all = || k.matrices().flat_map(|p| p.w.iter().chain(&p.b)).flat_map(|l| l.0).map(f64::from);
        let (want, size): (f64, f64) = (all().sum(), all().map(f64::abs).sum());
        assert!(size > 1.0, "the weights are not all zero");
        assert!((f64::from(k.stream()) - want).abs() < 1e-5 * size, "{} vs {want}", k.stream());
        let lines: usize = k.matrices().map(|p| p.w.len() + p.b.len()).sum();
        assert_eq!(k.weight_bytes(), lines * 64);
    }

    /// The same for the shipped LSTM_FT model.
    #[test]
    fn every_copy_gives_the_recorded_bits_on_the_shipped_model() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/lstm-ft");
        let m = Model::load(&dir).expect("shipped model");
        for isa in Isa::ALL {
            if let Some(k) = Kernel::with_isa(&m, isa) {
                assert_eq!(digest(k), "14064c717cef97168c5a5bc4d99d3672a69c1753e11b9e618c099318b3272859", "{isa:?}");
            }
        }
    }
}
