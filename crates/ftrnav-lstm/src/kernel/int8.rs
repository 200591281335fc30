//! Compact weights: the LSTM gates in int8, for `--weights int8`.
//!
//! One f32 decision streams every weight from L2 (316 KB for `L128F64`),
//! which sets its pace. Here the bulk of them, the gates' weights on
//! `h_{t−1}` (and, above the first layer, on the layer below), take one
//! byte each: 121 KB a decision for `L128F64`, 38 % of f32's.
//!
//! - **What stays f32.** The first layer's weights on the features (in
//!   their own ranges, so one scale would blur them) and the FC head:
//!   quantising those too made ω's error three times larger. A matrix's
//!   first `exact` inputs are f32, the rest int8.
//! - **Weights.** The int8 inputs of each row are cut into *segments* (a
//!   layer above the first: its input, then `h_{t−1}`), and each (row,
//!   segment) has its own scale `s = max|w| / 127`; a weight is stored as
//!   `q = round(w / s)`, in `[−127, 127]`.
//! - **Input.** Before each product every segment of the input vector is
//!   quantised with its own scale `t = max|v| / 63`: `u = round(v / t) +
//!   64`, an unsigned byte in `[1, 127]` (7 bits, so that the pairwise
//!   products below cannot saturate 16 bits: 2·127·127 < 2¹⁵).
//! - **Product.** Integer sums `Σ q·u` are exact, so their order does not
//!   matter; the output is `b + (Σ q·u − 64·Σ q) as f32 · (s·t)`, summed
//!   over the segments in order, in the same f32 operations on every copy.
//!   So, like the f32 kernel, every compiled copy gives the very same bits.
//! - **Layout.** A block of up to 64 outputs is stored as groups of four
//!   inputs: `[block][segment][group][register]`, each register 8 outputs
//!   × 4 inputs (32 bytes, output-major). With AVX2 a step of four inputs
//!   is one broadcast, then per register `vpmaddubsw` (u8 × i8 → pairs of
//!   i16) and `vpmaddwd` by ones (→ i32 sums of four) added to an
//!   accumulator. With AVX-512 VNNI two adjacent registers (16 outputs × 4
//!   inputs, 64 bytes) are one `vpdpbusd`, which adds the four products
//!   to each i32 lane in one instruction, and the f32 parts run on
//!   512-bit vectors.
//!
//! The error this adds to ω over whole episodes, and what it does to the
//! success rate, is measured in `ftrnav_lstm`'s tests and the README.

use super::{Kernel, Layer, Matrix, Packed};

/// Outputs per accumulator register (i32 lanes of 256 bits).
const LANES: usize = 8;

/// Inputs summed per lane by one register (four bytes per i32 lane).
const GROUP: usize = 4;

/// Episodes the lockstep int8 product sums in one pass over a block's
/// weights: with 8 registers (64 outputs) a block is four 512-bit
/// accumulators per episode, so four episodes fill 16 of the 32 vector
/// registers, beside the block's four weight registers and a broadcast.
pub(super) const LANE_GROUP: usize = 4;

/// The largest quantised weight magnitude.
const Q_MAX: f32 = 127.0;

/// The largest quantised input magnitude, and the offset that makes it
/// unsigned.
const U_MAX: f32 = 63.0;
const U_ZERO: i32 = 64;

/// The largest input magnitude a segment may have and still count as zero.
const TINY: f32 = 7.5e-37;

/// One register of weights: 8 outputs × 4 inputs, output-major.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(32))]
pub(super) struct Reg([i8; LANES * GROUP]);

/// A segment of the input vector, quantised with one scale.
#[derive(Debug, Clone, Copy)]
struct Segment {
    /// First input of the segment.
    start: usize,
    /// Inputs in the segment.
    len: usize,
}

impl Segment {
    /// Groups of four inputs (the last padded).
    fn groups(self) -> usize {
        self.len.div_ceil(GROUP)
    }
}

/// An int8 row-blocked matrix with its bias: `y ≈ W·v + b`.
#[derive(Debug, Clone)]
pub(crate) struct Int8 {
    rows: usize,
    /// The first inputs, kept in f32 (the first layer's features).
    exact: usize,
    /// `[block][exact][reg]` f32 weights of those, 8 outputs each.
    wx: Vec<[f32; LANES]>,
    /// The rest of the inputs, in int8.
    segments: Vec<Segment>,
    /// Accumulator registers per block: blocks are `8·regs` outputs.
    regs: usize,
    /// `[block][segment][group][reg]`.
    q: Vec<Reg>,
    /// Per segment, per (padded) output: the weight scale `s`.
    scale: Vec<f32>,
    /// Per segment, per (padded) output: `64·Σ q`, the input offset's share.
    offset: Vec<i32>,
    /// Per (padded) output.
    bias: Vec<f32>,
}

/// The quantised input vector of one product, and each segment's scale.
#[derive(Debug, Clone, Default)]
pub(crate) struct Quantised {
    /// Per segment, its groups of four bytes.
    u: Vec<[u8; GROUP]>,
    /// Per segment.
    scale: Vec<f32>,
}

impl Matrix for Int8 {
    type Scratch = Quantised;
    fn rows(&self) -> usize {
        self.rows
    }
    fn padded(&self) -> usize {
        self.bias.len()
    }
    fn scratch(&self) -> Quantised {
        Quantised {
            u: vec![[0; GROUP]; self.segments.iter().map(|s| s.groups()).sum()],
            scale: vec![0.0; self.segments.len()],
        }
    }
    fn larger(a: Quantised, b: Quantised) -> Quantised {
        Quantised {
            u: if a.u.len() >= b.u.len() { a.u } else { b.u },
            scale: if a.scale.len() >= b.scale.len() { a.scale } else { b.scale },
        }
    }
}

impl Int8 {
    /// The int8 copy of `p`: its first `exact` inputs kept in f32, the
    /// others cut into int8 segments of the lengths `cuts` (which sum to
    /// the rest of its width).
    fn new(p: &Packed, exact: usize, cuts: &[usize]) -> Int8 {
        let mut segments = Vec::new();
        let mut start = exact;
        for &len in cuts {
            segments.push(Segment { start, len });
            start += len;
        }
        assert_eq!(start, p.k, "segments cover the input");
        let regs = p.rows.div_ceil(LANES).next_power_of_two().min(8);
        let width = regs * LANES;
        let blocks = p.rows.div_ceil(width);
        let padded = blocks * width;
        let groups: usize = segments.iter().map(|s| s.groups()).sum();
        let mut q = vec![Reg([0; LANES * GROUP]); blocks * groups * regs];
        let mut scale = vec![0.0; segments.len() * padded];
        let mut offset = vec![0; segments.len() * padded];
        let bias = (0..padded).map(|r| if r < p.rows { p.bias(r) } else { 0.0 }).collect();
        let mut wx = vec![[0.0; LANES]; blocks * regs * exact];
        for r in 0..p.rows {
            let (blk, lane) = (r / width, r % width);
            for j in 0..exact {
                wx[(blk * exact + j) * regs + lane / LANES][lane % LANES] = p.weight(r, j);
            }
            let mut g0 = 0;
            for (si, seg) in segments.iter().enumerate() {
                let row = (seg.start..seg.start + seg.len).map(|j| p.weight(r, j));
                let max = row.clone().fold(0.0f32, |m, w| m.max(w.abs()));
                let s = if max > 0.0 { max / Q_MAX } else { 1.0 };
                scale[si * padded + r] = s;
                let mut sum = 0;
                for (j, w) in row.enumerate() {
                    let v = (w / s).round().clamp(-Q_MAX, Q_MAX) as i8;
                    sum += i32::from(v);
                    let (g, t) = (g0 + j / GROUP, j % GROUP);
                    q[(blk * groups + g) * regs + lane / LANES].0[(lane % LANES) * GROUP + t] = v;
                }
                offset[si * padded + r] = U_ZERO * sum;
                g0 += seg.groups();
            }
        }
        Int8 { rows: p.rows, exact, wx, segments, regs, q, scale, offset, bias }
    }

    /// Bytes one product reads: the weights, scales, offsets and bias.
    pub(crate) fn bytes(&self) -> usize {
        self.q.len() * size_of::<Reg>()
            + 4 * (LANES * self.wx.len() + self.scale.len() + self.offset.len() + self.bias.len())
    }

    /// The f32 part as a matrix of its own: the first `exact` inputs'
    /// weights and the bias, packed one line wide for the lockstep kernel.
    /// Its product `b + Σ_{j<exact} w_j·x_j` is, bit for bit, what
    /// [`Int8::matvec_with`] has before it adds the int8 segments.
    pub(super) fn exact_part(&self) -> Packed {
        let width = self.regs * LANES;
        let w =
            |r: usize, j: usize| self.wx[((r / width) * self.exact + j) * self.regs + (r % width) / LANES][r % LANES];
        Packed::new(1, self.rows, self.exact, w, |r| self.bias[r])
    }

    /// The int8 segments' share, added to the outputs of a group of (at
    /// most [`LANE_GROUP`]) lanes: for lane `lanes[i]`, whose input
    /// `q[i]` holds quantised, `z[lanes[i]·zs ..][..rows] += Σ_segments
    /// (Σ q·u − 64·Σ q) · (s·t)`, segment by segment in order, in the very
    /// f32 operations of [`Int8::matvec_with`]. `sums` gives the integer
    /// sums of one block and segment for every lane of the group.
    #[inline(always)]
    pub(super) fn add_lanes_with(
        &self,
        lanes: &[usize],
        q: &[Quantised],
        z: &mut [f32],
        zs: usize,
        sums: impl LaneSums,
    ) {
        debug_assert!(lanes.len() <= LANE_GROUP && q.len() >= lanes.len(), "a quantised input per lane");
        let m = lanes.len();
        let width = self.regs * LANES;
        let padded = self.bias.len();
        let groups: usize = self.segments.iter().map(|s| s.groups()).sum();
        let per = groups * self.regs;
        let mut acc = [[[0i32; LANES]; 8]; LANE_GROUP];
        for blk in 0..padded / width {
            let wb = &self.q[blk * per..][..per];
            let live = (self.rows - blk * width).min(width);
            let mut g0 = 0;
            for (si, seg) in self.segments.iter().enumerate() {
                let n = seg.groups();
                let us: [&[[u8; GROUP]]; LANE_GROUP] =
                    std::array::from_fn(|i| q.get(i).map_or(&[][..], |q| &q.u[g0..g0 + n]));
                sums(self.regs, &wb[g0 * self.regs..(g0 + n) * self.regs], &us[..m], &mut acc[..m]);
                let base = si * padded + blk * width;
                let (scale, offset) = (&self.scale[base..][..live], &self.offset[base..][..live]);
                for ((&s, acc), q) in lanes.iter().zip(&acc).zip(q) {
                    let t = q.scale[si];
                    let y = &mut z[s * zs + blk * width..][..live];
                    for (((y, &a), &sc), &off) in y.iter_mut().zip(acc.as_flattened()).zip(scale).zip(offset) {
                        *y += (a - off) as f32 * (sc * t);
                    }
                }
                g0 += n;
            }
        }
    }

    /// Quantises `v` into `out`, segment by segment.
    #[inline(always)]
    pub(super) fn quantise(&self, v: &[f32], out: &mut Quantised) {
        let mut g0 = 0;
        for (si, seg) in self.segments.iter().enumerate() {
            let v = &v[seg.start..seg.start + seg.len];
            // A NaN or infinite input makes every output NaN, as in f32.
            let (max, finite) = max_abs(v);
            // (Below 2⁻¹²⁰, `U_MAX / max` would overflow: such a segment
            // counts as zero.)
            let (t, inv) = if max > TINY { (max / U_MAX, U_MAX / max) } else { (1.0, 0.0) };
            out.scale[si] = if finite { t } else { f32::NAN };
            let bytes = out.u[g0..g0 + seg.groups()].as_flattened_mut();
            bytes[v.len()..].fill(U_ZERO as u8);
            for (u, &x) in bytes.iter_mut().zip(v) {
                *u = quantise(x * inv);
            }
            g0 += seg.groups();
        }
    }

    /// `out = W·v + b` (`out.len() ≥ padded`), the integer sums of each
    /// block and segment by `sums(weights [groups·regs], input groups,
    /// accumulators)`.
    #[inline(always)]
    fn matvec_with<const N: usize>(
        &self,
        v: &[f32],
        out: &mut [f32],
        scratch: &mut Quantised,
        sums: impl Fn(&[Reg], &[[u8; GROUP]], &mut [[i32; LANES]; 8]),
    ) {
        assert_eq!(self.regs, N, "matrix packed {} registers wide", self.regs);
        self.quantise(v, scratch);
        let width = self.regs * LANES;
        let padded = self.bias.len();
        let groups: usize = self.segments.iter().map(|s| s.groups()).sum();
        let per = groups * N;
        let blocks = padded / width;
        for (blk, o) in out[..padded].chunks_exact_mut(width).enumerate().take(blocks) {
            let wb = &self.q[blk * per..][..per];
            o.copy_from_slice(&self.bias[blk * width..][..width]);
            // The f32 inputs, in order, a separate multiply and add; all
            // the block's outputs at once, so that the additions of
            // different outputs overlap.
            if self.exact > 0 {
                let wx = &self.wx[blk * N * self.exact..][..N * self.exact];
                let (y, _) = o.as_chunks_mut::<LANES>();
                let mut acc: [[f32; LANES]; N] = std::array::from_fn(|c| y[c]);
                for (w, &x) in wx.as_chunks::<N>().0.iter().zip(&v[..self.exact]) {
                    for (acc, w) in acc.iter_mut().zip(w) {
                        for (a, &w) in acc.iter_mut().zip(w) {
                            *a += w * x;
                        }
                    }
                }
                y[..N].copy_from_slice(&acc);
            }
            let mut g0 = 0;
            for (si, seg) in self.segments.iter().enumerate() {
                let n = seg.groups();
                let mut acc = [[0i32; LANES]; 8];
                sums(&wb[g0 * self.regs..(g0 + n) * self.regs], &scratch.u[g0..g0 + n], &mut acc);
                let t = scratch.scale[si];
                let base = si * padded + blk * width;
                let (scale, offset) = (&self.scale[base..][..width], &self.offset[base..][..width]);
                for (((y, &a), &s), &off) in o.iter_mut().zip(acc.as_flattened()).zip(scale).zip(offset) {
                    *y += (a - off) as f32 * (s * t);
                }
                g0 += n;
            }
        }
    }

    /// The portable product: the same integer sums in plain Rust.
    #[inline(always)]
    fn matvec_portable(&self, v: &[f32], out: &mut [f32], scratch: &mut Quantised) {
        match self.regs {
            1 => self.matvec_with::<1>(v, out, scratch, sums_portable::<1>),
            2 => self.matvec_with::<2>(v, out, scratch, sums_portable::<2>),
            4 => self.matvec_with::<4>(v, out, scratch, sums_portable::<4>),
            _ => self.matvec_with::<8>(v, out, scratch, sums_portable::<8>),
        }
    }

    /// Every stored byte and word summed, in memory order.
    fn stream(&self) -> f32 {
        let bytes: i64 = self.q.iter().flat_map(|r| r.0).map(i64::from).sum();
        let words: f32 = self.wx.as_flattened().iter().chain(&self.scale).chain(&self.bias).sum();
        let offsets: i64 = self.offset.iter().map(|&o| i64::from(o)).sum();
        bytes as f32 + words + offsets as f32
    }
}

/// The integer sums of one block and segment with `N` registers, in plain
/// Rust: `acc[i][lane] = Σ_g Σ_t q·u`.
#[inline(always)]
fn sums_portable<const N: usize>(w: &[Reg], u: &[[u8; GROUP]], acc: &mut [[i32; LANES]; 8]) {
    for (wg, ug) in w.chunks_exact(N).zip(u) {
        for (a, reg) in acc.iter_mut().zip(wg) {
            for (lane, ws) in a.iter_mut().zip(reg.0.chunks_exact(GROUP)) {
                *lane += ws.iter().zip(ug).map(|(&q, &u)| i32::from(q) * i32::from(u)).sum::<i32>();
            }
        }
    }
}

/// The integer sums of one block and segment for a group of lanes:
/// `sums(regs, weights [groups·regs], inputs, acc)` sets
/// `acc[i][r][lane] = Σ_g Σ_t q·u` for the input `inputs[i]` of each lane
/// `i` of the group (`regs` registers of the block, the rest of `acc[i]`
/// unspecified).
pub(super) trait LaneSums: Fn(usize, &[Reg], &[&[[u8; GROUP]]], &mut [[[i32; LANES]; 8]]) + Copy {}

impl<F: Fn(usize, &[Reg], &[&[[u8; GROUP]]], &mut [[[i32; LANES]; 8]]) + Copy> LaneSums for F {}

/// The portable [`LaneSums`]: each lane in turn.
#[inline(always)]
pub(super) fn lanes_portable(regs: usize, w: &[Reg], us: &[&[[u8; GROUP]]], acc: &mut [[[i32; LANES]; 8]]) {
    match regs {
        1 => each_lane(w, us, acc, sums_portable::<1>),
        2 => each_lane(w, us, acc, sums_portable::<2>),
        4 => each_lane(w, us, acc, sums_portable::<4>),
        _ => each_lane(w, us, acc, sums_portable::<8>),
    }
}

/// A [`LaneSums`] from the one-lane sums `sums` (which may add to their
/// accumulators or overwrite them: each lane's are zeroed first), lane
/// after lane.
#[inline(always)]
fn each_lane(
    w: &[Reg],
    us: &[&[[u8; GROUP]]],
    acc: &mut [[[i32; LANES]; 8]],
    sums: impl Fn(&[Reg], &[[u8; GROUP]], &mut [[i32; LANES]; 8]),
) {
    for (u, a) in us.iter().zip(acc) {
        *a = [[0; LANES]; 8];
        sums(w, u, a);
    }
}

/// `1.5·2²³`: added to an `|x| ≤ 2²²`, it leaves `x` rounded to the
/// nearest integer (ties to even) in the low bits of the sum.
const ROUNDER: f32 = 12_582_912.0;

/// `x` (in units of the segment's scale) as an input byte: rounded to
/// the nearest integer, ties to even, clamped to ±63, offset by 64. Plain
/// float and integer arithmetic (no float-to-integer conversion, which
/// Rust saturates and LLVM then does not vectorise), the same bits on
/// every copy.
#[inline(always)]
fn quantise(x: f32) -> u8 {
    let r = x.clamp(-U_MAX, U_MAX) + ROUNDER;
    (r.to_bits().wrapping_sub(ROUNDER.to_bits()) as i32 + U_ZERO) as u8
}

/// The largest `|x|` of `v` (0 for none), and whether every `x` is
/// finite; eight lanes at a time.
#[inline(always)]
fn max_abs(v: &[f32]) -> (f32, bool) {
    let (whole, rest) = v.as_chunks::<LANES>();
    let (mut m, mut bad) = ([0.0f32; LANES], [false; LANES]);
    for c in whole {
        for ((m, bad), &x) in m.iter_mut().zip(&mut bad).zip(c) {
            let a = x.abs();
            *m = if a > *m { a } else { *m };
            *bad |= !a.is_finite();
        }
    }
    let max = m.into_iter().chain(rest.iter().map(|x| x.abs())).fold(0.0, |a, b| if b > a { b } else { a });
    (max, !bad.contains(&true) && rest.iter().all(|x| x.is_finite()))
}

#[cfg(target_arch = "x86_64")]
pub(super) mod avx2 {
    use std::arch::x86_64::{
        __m256i, _mm256_add_epi32, _mm256_load_si256, _mm256_madd_epi16, _mm256_maddubs_epi16, _mm256_set1_epi16,
        _mm256_set1_epi32, _mm256_setzero_si256, _mm256_storeu_si256,
    };

    use super::{GROUP, Int8, LANES, Quantised, Reg};

    /// [`Int8::matvec_portable`] with AVX2: the same integer sums, so the
    /// same bits.
    #[target_feature(enable = "avx2")]
    pub(super) fn matvec(p: &Int8, v: &[f32], out: &mut [f32], scratch: &mut Quantised) {
        match p.regs {
            1 => p.matvec_with::<1>(v, out, scratch, |w, u, acc| sums::<1>(w, u, acc)),
            2 => p.matvec_with::<2>(v, out, scratch, |w, u, acc| sums::<2>(w, u, acc)),
            4 => p.matvec_with::<4>(v, out, scratch, |w, u, acc| sums::<4>(w, u, acc)),
            _ => p.matvec_with::<8>(v, out, scratch, |w, u, acc| sums::<8>(w, u, acc)),
        }
    }

    /// The lockstep [`super::LaneSums`] with AVX2: each lane in turn, the
    /// same integer sums as [`super::lanes_portable`].
    #[target_feature(enable = "avx2")]
    pub(crate) fn lanes(regs: usize, w: &[Reg], us: &[&[[u8; GROUP]]], acc: &mut [[[i32; LANES]; 8]]) {
        match regs {
            1 => super::each_lane(w, us, acc, |w, u, a| sums::<1>(w, u, a)),
            2 => super::each_lane(w, us, acc, |w, u, a| sums::<2>(w, u, a)),
            4 => super::each_lane(w, us, acc, |w, u, a| sums::<4>(w, u, a)),
            _ => super::each_lane(w, us, acc, |w, u, a| sums::<8>(w, u, a)),
        }
    }

    /// The integer sums of one block and segment with `N` accumulator
    /// registers: `acc[i][lane] = Σ_g Σ_t q·u`. Each group of four inputs
    /// is one broadcast; each register, `vpmaddubsw` (u8 × i8, adjacent
    /// pairs added to i16: at most 2·127·127, no saturation) then
    /// `vpmaddwd` by ones (pairs of those added to i32).
    #[target_feature(enable = "avx2")]
    pub(super) fn sums<const N: usize>(w: &[Reg], u: &[[u8; GROUP]], acc: &mut [[i32; LANES]; 8]) {
        let ones = _mm256_set1_epi16(1);
        let mut a: [__m256i; N] = [_mm256_setzero_si256(); N];
        for (wg, ug) in w.chunks_exact(N).zip(u) {
            let x = _mm256_set1_epi32(i32::from_le_bytes(*ug));
            for (a, reg) in a.iter_mut().zip(wg) {
                *a = _mm256_add_epi32(*a, _mm256_madd_epi16(_mm256_maddubs_epi16(x, load(reg)), ones));
            }
        }
        for (o, a) in acc.iter_mut().zip(a) {
            // SAFETY: writes the eight i32 `o` refers to; AVX2 is enabled.
            #[allow(unsafe_code)]
            unsafe {
                _mm256_storeu_si256(std::ptr::from_mut(o).cast(), a);
            }
        }
    }

    #[target_feature(enable = "avx2")]
    fn load(reg: &Reg) -> __m256i {
        // SAFETY: reads the 32 bytes `reg` refers to, which `Reg`'s
        // alignment puts on a 32-byte boundary; AVX2 is enabled.
        #[allow(unsafe_code)]
        unsafe {
            _mm256_load_si256(std::ptr::from_ref(reg).cast())
        }
    }
}

#[cfg(target_arch = "x86_64")]
pub(super) mod avx512 {
    use std::arch::x86_64::{
        __m512i, _mm512_dpbusd_epi32, _mm512_loadu_si512, _mm512_set1_epi32, _mm512_setzero_si512, _mm512_storeu_si512,
    };

    use super::{GROUP, Int8, LANE_GROUP, LANES, Quantised, Reg};

    /// [`Int8::matvec_portable`] with AVX-512 VNNI: the same integer sums,
    /// so the same bits; the f32 inputs and the FC head on 512-bit vectors.
    #[target_feature(enable = "avx512f,avx512bw,avx512vnni")]
    pub(super) fn matvec(p: &Int8, v: &[f32], out: &mut [f32], scratch: &mut Quantised) {
        match p.regs {
            1 => p.matvec_with::<1>(v, out, scratch, |w, u, acc| super::avx2::sums::<1>(w, u, acc)),
            2 => p.matvec_with::<2>(v, out, scratch, |w, u, acc| sums::<2, 1>(w, u, acc)),
            4 => p.matvec_with::<4>(v, out, scratch, |w, u, acc| sums::<4, 2>(w, u, acc)),
            _ => p.matvec_with::<8>(v, out, scratch, |w, u, acc| sums::<8, 4>(w, u, acc)),
        }
    }

    /// The integer sums of one block and segment with `N` registers of 8
    /// outputs, as `Z = N / 2` accumulators of 16: `acc[i][lane] = Σ_g Σ_t
    /// q·u`. Each group of four inputs is one broadcast; two adjacent
    /// registers (16 outputs × 4 inputs, 64 bytes) are one `vpdpbusd`
    /// (u8 × i8, four products added to each i32 lane, exactly).
    #[target_feature(enable = "avx512f,avx512bw,avx512vnni")]
    fn sums<const N: usize, const Z: usize>(w: &[Reg], u: &[[u8; GROUP]], acc: &mut [[i32; LANES]; 8]) {
        debug_assert_eq!(2 * Z, N, "two registers per accumulator");
        let mut a: [__m512i; Z] = [_mm512_setzero_si512(); Z];
        for (wg, ug) in w.chunks_exact(N).zip(u) {
            let x = _mm512_set1_epi32(i32::from_le_bytes(*ug));
            let (pairs, _) = wg.as_chunks::<2>();
            for (a, pair) in a.iter_mut().zip(pairs) {
                *a = _mm512_dpbusd_epi32(*a, x, load(pair));
            }
        }
        let (out, _) = acc.as_chunks_mut::<2>();
        for (o, a) in out.iter_mut().zip(a) {
            // SAFETY: writes the sixteen i32 (two rows of eight) `o`
            // refers to; AVX-512F is enabled.
            #[allow(unsafe_code)]
            unsafe {
                _mm512_storeu_si512(std::ptr::from_mut(o).cast(), a);
            }
        }
    }

    /// The lockstep [`super::LaneSums`] with AVX-512 VNNI, the same
    /// integer sums as [`super::lanes_portable`]: each weight pair is
    /// loaded once and multiplied into every lane of the group.
    #[target_feature(enable = "avx512f,avx512bw,avx512vnni")]
    pub(crate) fn lanes(regs: usize, w: &[Reg], us: &[&[[u8; GROUP]]], acc: &mut [[[i32; LANES]; 8]]) {
        match regs {
            1 => super::each_lane(w, us, acc, |w, u, a| super::avx2::sums::<1>(w, u, a)),
            2 => lanes_n::<2, 1>(w, us, acc),
            4 => lanes_n::<4, 2>(w, us, acc),
            _ => lanes_n::<8, 4>(w, us, acc),
        }
    }

    /// [`lanes`] on blocks of `N` registers, `Z = N / 2` accumulators of
    /// 16 outputs per lane, for a group of up to [`LANE_GROUP`] lanes (a
    /// smaller group repeats its last lane, whose repeated sums are
    /// dropped).
    #[target_feature(enable = "avx512f,avx512bw,avx512vnni")]
    fn lanes_n<const N: usize, const Z: usize>(w: &[Reg], us: &[&[[u8; GROUP]]], acc: &mut [[[i32; LANES]; 8]]) {
        debug_assert_eq!(2 * Z, N, "two registers per accumulator");
        let m = us.len().min(acc.len());
        assert!((1..=LANE_GROUP).contains(&m), "a group of 1 to {LANE_GROUP} lanes");
        let n = w.len() / N;
        let u: [&[[u8; GROUP]]; LANE_GROUP] = std::array::from_fn(|i| &us[i.min(m - 1)][..n]);
        let mut a = [[_mm512_setzero_si512(); Z]; LANE_GROUP];
        for g in 0..n {
            let (pairs, _) = w[g * N..][..N].as_chunks::<2>();
            let wv: [__m512i; Z] = std::array::from_fn(|z| load(&pairs[z]));
            for (a, u) in a.iter_mut().zip(&u) {
                let x = _mm512_set1_epi32(i32::from_le_bytes(u[g]));
                for (a, &w) in a.iter_mut().zip(&wv) {
                    *a = _mm512_dpbusd_epi32(*a, x, w);
                }
            }
        }
        for (o, a) in acc.iter_mut().zip(&a).take(m) {
            let (out, _) = o.as_chunks_mut::<2>();
            for (o, &a) in out.iter_mut().zip(a) {
                // SAFETY: writes the sixteen i32 (two rows of eight) `o`
                // refers to; AVX-512F is enabled.
                #[allow(unsafe_code)]
                unsafe {
                    _mm512_storeu_si512(std::ptr::from_mut(o).cast(), a);
                }
            }
        }
    }

    #[target_feature(enable = "avx512f")]
    fn load(pair: &[Reg; 2]) -> __m512i {
        // SAFETY: reads the 64 bytes of the two registers `pair` refers
        // to (`Reg` is 32 bytes, so they are contiguous); AVX-512F is
        // enabled.
        #[allow(unsafe_code)]
        unsafe {
            _mm512_loadu_si512(std::ptr::from_ref(pair).cast())
        }
    }
}

impl Kernel<Int8> {
    /// The int8 copy of an f32 kernel, on the widest copy this CPU has
    /// (AVX-512 VNNI, AVX2, or portable).
    pub(crate) fn int8(f32: &Kernel) -> Kernel<Int8> {
        // The first layer's inputs (the features, in their own ranges)
        // and the FC head stay f32; the gates' inputs that are an `h` in
        // (−1, 1) are quantised.
        let layers: Vec<Layer<Int8>> = f32
            .layers
            .iter()
            .enumerate()
            .map(|(i, l)| Layer {
                hidden: l.hidden,
                input: l.input,
                gates: if i == 0 {
                    Int8::new(&l.gates, l.input, &[l.hidden])
                } else {
                    Int8::new(&l.gates, 0, &[l.input, l.hidden])
                },
                v: vec![0.0; l.v.len()],
                c: vec![0.0; l.c.len()],
            })
            .collect();
        let dense: Vec<Int8> = f32.dense.iter().map(|d| Int8::new(d, d.k, &[])).collect();
        let matrices = layers.iter().map(|l| &l.gates).chain(&dense);
        let scratch = matrices.clone().map(Int8::scratch).reduce(Int8::larger).unwrap_or_default();
        let z = matrices.map(Matrix::padded).max().unwrap_or(0);
        Kernel {
            isa: int8_isa(),
            norm: f32.norm.clone(),
            layers,
            dense,
            scratch,
            z: vec![0.0; z],
            a: f32.a.clone(),
            b: f32.b.clone(),
            c_prev: f32.c_prev.clone(),
        }
    }

    /// The same on the copy `isa` (`Avx` is the AVX2 copy, `Avx512` the
    /// AVX-512 VNNI one), if this CPU can run it; for tests.
    #[cfg(test)]
    pub(crate) fn int8_with(f32: &Kernel, isa: super::Isa) -> Option<Kernel<Int8>> {
        let supported = match isa {
            super::Isa::Portable => true,
            super::Isa::Avx => avx2(),
            super::Isa::Avx512 => vnni(),
        };
        supported.then(|| Kernel { isa, ..Kernel::int8(f32) })
    }

    /// One step on the raw inputs; returns ω, not clamped.
    pub(crate) fn step_raw(&mut self, x: &[f32]) -> f32 {
        #[cfg(target_arch = "x86_64")]
        match self.isa {
            super::Isa::Avx512 => {
                #[allow(unsafe_code)]
                // SAFETY: `isa` is `Avx512` only where `vnni()` found
                // AVX-512F, BW and VNNI on this CPU (`Kernel::int8`), all
                // `step_avx512` needs.
                unsafe {
                    return self.step_avx512(x);
                }
            }
            super::Isa::Avx => {
                #[allow(unsafe_code)]
                // SAFETY: `isa` is `Avx` only where `avx2()` found AVX2 on
                // this CPU (`Kernel::int8`), all `step_avx2` needs.
                unsafe {
                    return self.step_avx2(x);
                }
            }
            super::Isa::Portable => {}
        }
        self.step_with(x, |p, v, out, q| p.matvec_portable(v, out, q))
    }

    /// The step compiled for AVX-512 VNNI.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512bw,avx512vnni")]
    fn step_avx512(&mut self, x: &[f32]) -> f32 {
        self.step_with(x, |p, v, out, q| avx512::matvec(p, v, out, q))
    }

    /// The step compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn step_avx2(&mut self, x: &[f32]) -> f32 {
        self.step_with(x, |p, v, out, q| avx2::matvec(p, v, out, q))
    }

    /// One step; returns ω clamped to ±π/2 (§3.2).
    pub(crate) fn step(&mut self, x: &[f32]) -> f32 {
        self.step_raw(x).clamp(-crate::model::OMEGA_LIMIT, crate::model::OMEGA_LIMIT)
    }

    /// Bytes of weights, scales and biases one step reads.
    pub(crate) fn weight_bytes(&self) -> usize {
        self.matrices().map(Int8::bytes).sum()
    }

    /// Reads them once, in memory order, and sums them. Not a floor:
    /// widening and adding the bytes costs more than reading them, so the
    /// benchmarks set int8 decisions against the f32 weights' floor.
    pub(crate) fn stream(&self) -> f32 {
        self.matrices().map(Int8::stream).sum()
    }

    fn matrices(&self) -> impl Iterator<Item = &Int8> {
        self.layers.iter().map(|l| &l.gates).chain(&self.dense)
    }
}

/// The widest int8 copy this CPU runs: `Avx512` for AVX-512 VNNI, `Avx`
/// for AVX2.
fn int8_isa() -> super::Isa {
    if vnni() {
        super::Isa::Avx512
    } else if avx2() {
        super::Isa::Avx
    } else {
        super::Isa::Portable
    }
}

/// Whether this CPU has AVX-512F, BW and VNNI.
fn vnni() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx512f")
        && std::arch::is_x86_feature_detected!("avx512bw")
        && std::arch::is_x86_feature_detected!("avx512vnni");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// Whether this CPU has AVX2.
fn avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rounding trick is rounding to the nearest integer, ties to
    /// even, clamped to ±63 and offset by 64.
    #[test]
    fn quantise_rounds_half_to_even_and_clamps() {
        for (x, q) in [
            (0.0, 0),
            (0.5, 0),
            (1.5, 2),
            (2.5, 2),
            (-0.5, 0),
            (-1.5, -2),
            (-2.49, -2),
            (62.7, 63),
            (1e9, 63),
            (-70.0, -63),
        ] {
            assert_eq!(i32::from(quantise(x)) - U_ZERO, q, "{x}");
        }
        for i in -700..=700 {
            let x = i as f32 * 0.1;
            let want = x.round_ties_even().clamp(-U_MAX, U_MAX) as i32;
            assert_eq!(i32::from(quantise(x)) - U_ZERO, want, "{x}");
        }
    }

    /// A product of the portable copy is within the quantisation error of
    /// the f32 product, and padding rows and inputs change nothing.
    #[test]
    fn a_product_is_close_to_f32() {
        let (rows, k) = (37, 21);
        let w = |r: usize, j: usize| ((r * 31 + j * 17) % 23) as f32 / 11.0 - 1.0;
        let p = Packed::new(2, rows, k, w, |r| r as f32 * 0.01);
        let m = Int8::new(&p, 3, &[18]);
        let v: Vec<f32> = (0..k).map(|j| (j as f32 * 0.37).sin()).collect();
        let mut scratch = m.scratch();
        let mut out = vec![0.0; m.padded()];
        m.matvec_portable(&v, &mut out, &mut scratch);
        for (r, &y) in out.iter().enumerate().take(rows) {
            let exact: f32 = r as f32 * 0.01 + v.iter().enumerate().map(|(j, &x)| w(r, j) * x).sum::<f32>();
            assert!((y - exact).abs() < 0.05, "row {r}: {y} vs {exact}");
        }
        assert!(out[rows..].iter().all(|&y| y == 0.0), "padding rows stay zero");
    }
}
