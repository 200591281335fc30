//! Many episodes of one model advanced together: the lockstep form of
//! [`super::Kernel`].
//!
//! A single decision streams the whole weight matrix from L2 for 77k
//! multiply–adds, so it is bound by how fast L2 feeds the core. Here the
//! step of `n` episodes is a matrix–matrix product: each weight line is
//! loaded once and multiplied into [`Isa::group`] episodes' accumulators
//! held in registers, and a block's weights (16 outputs × `k` inputs,
//! ~9 KB) stay in L1 while every group of episodes passes over them. The
//! inputs of a group are interleaved first (`[j][lane]`), so the inner
//! loop reads both operands strictly in order.
//!
//! **Bit-identical to the one-episode kernel.** Each output of each lane
//! starts from its bias and adds `w_j·x_j` for `j = 0, 1, …, k − 1` in that
//! order, a separate multiply and add each, exactly as
//! [`super::Packed::matvec_portable`] does; the cell and the FC head are
//! the same code. So an episode gives the same bits whether it runs alone
//! or in a batch of any size, beside any other episodes (test
//! `lockstep_lanes_give_the_bits_of_single_steps`).
//!
//! Copies: portable (groups of two), AVX (groups of four lanes, two
//! 256-bit accumulators each) and AVX-512F (groups of eight, one 512-bit
//! accumulator each). The batch is bound by arithmetic, so the widest
//! copy the CPU has is the one that runs.
//!
//! **int8** ([`Lockstep::int8`]). The batch of an [`Int8`] kernel splits
//! each of its matrices in two: the f32 part (the first layer's weights on
//! the features, the FC head, every bias) runs the f32 products above,
//! then each lane's input is quantised as the one-episode kernel does it,
//! and the int8 segments' integer sums are added for [`LANE_GROUP`] lanes
//! at a time: with AVX-512 VNNI each block's weights are loaded once per
//! group (four `vpdpbusd` accumulators of 16 outputs per lane); the
//! portable and AVX2 copies sum lane after lane, the block's weights in
//! L1 after the first. Integer
//! sums are exact and their scaling is the same f32 operations in the same
//! order, so a lane gives the very bits of its one-episode int8 kernel.

use super::int8::{self, LANE_GROUP, LaneSums, Quantised};
use super::{Int8, Isa, LINE, Line, Matrix, Packed};
use crate::cell::cell_row;
use crate::model::{Normalization, OMEGA_LIMIT};

/// One LSTM layer of every lane.
#[derive(Debug, Clone)]
pub(super) struct Layer {
    hidden: usize,
    input: usize,
    /// The gates (of an int8 kernel, their f32 part), packed one line (16
    /// outputs) per block.
    gates: Packed,
    /// Of an int8 kernel: its gates, whose int8 segments are added to the
    /// f32 part's outputs, and a quantised input per lane of a group.
    int8: Option<(Int8, Vec<Quantised>)>,
    /// `[lane][input + hidden]`: each lane's `[x; h_{t−1}]`.
    pub(super) v: Vec<f32>,
    /// `[lane][hidden]`: each lane's cell state.
    pub(super) c: Vec<f32>,
}

/// The lockstep kernel of `lanes` episodes.
#[derive(Debug, Clone)]
pub(crate) struct Lockstep {
    /// The copy that runs, that of the kernel it was made from: for an
    /// int8 kernel ([`Lockstep::is_int8`]) `Avx` stands for AVX2 and
    /// `Avx512` for AVX-512 VNNI, as in [`super::Kernel`].
    isa: Isa,
    norm: Normalization,
    lanes: usize,
    pub(super) layers: Vec<Layer>,
    dense: Vec<Packed>,
    /// `[lane][zs]`: the products' outputs.
    z: Vec<f32>,
    zs: usize,
    /// `[lane][ws]`: FC activations, ping-pong between `a` and `b`.
    a: Vec<f32>,
    b: Vec<f32>,
    ws: usize,
    c_prev: Vec<f32>,
}

impl Lockstep {
    /// The lockstep form of `kernel` for `lanes` episodes, all reset.
    pub(crate) fn new(kernel: &super::Kernel, lanes: usize) -> Lockstep {
        let layers: Vec<Layer> = kernel
            .layers
            .iter()
            .map(|l| Layer {
                hidden: l.hidden,
                input: l.input,
                gates: l.gates.repacked(1),
                int8: None,
                v: vec![0.0; lanes * (l.input + l.hidden)],
                c: vec![0.0; lanes * l.hidden],
            })
            .collect();
        let dense: Vec<Packed> = kernel.dense.iter().map(|d| d.repacked(1)).collect();
        Lockstep::with(kernel.isa, &kernel.norm, layers, dense, kernel.a.len(), lanes)
    }

    /// The lockstep form of the int8 `kernel` for `lanes` episodes, all
    /// reset; each lane gives the bits of `kernel` itself.
    pub(crate) fn int8(kernel: &super::Kernel<Int8>, lanes: usize) -> Lockstep {
        let layers: Vec<Layer> = kernel
            .layers
            .iter()
            .map(|l| Layer {
                hidden: l.hidden,
                input: l.input,
                gates: l.gates.exact_part(),
                int8: Some((l.gates.clone(), vec![l.gates.scratch(); LANE_GROUP])),
                v: vec![0.0; lanes * (l.input + l.hidden)],
                c: vec![0.0; lanes * l.hidden],
            })
            .collect();
        let dense: Vec<Packed> = kernel.dense.iter().map(Int8::exact_part).collect();
        Lockstep::with(kernel.isa, &kernel.norm, layers, dense, kernel.a.len(), lanes)
    }

    /// The lockstep kernel of these matrices, all lanes reset; `ws` is the
    /// widest FC activation.
    fn with(
        isa: Isa,
        norm: &Normalization,
        layers: Vec<Layer>,
        dense: Vec<Packed>,
        ws: usize,
        lanes: usize,
    ) -> Lockstep {
        let zs = layers.iter().map(|l| l.gates.padded()).chain(dense.iter().map(Packed::padded)).max().unwrap_or(0);
        let c_prev = vec![0.0; layers.iter().map(|l| l.hidden).max().unwrap_or(0)];
        Lockstep {
            isa,
            norm: norm.clone(),
            lanes,
            layers,
            dense,
            z: vec![0.0; lanes * zs],
            zs,
            a: vec![0.0; lanes * ws],
            b: vec![0.0; lanes * ws],
            ws,
            c_prev,
        }
    }

    /// Whether it steps an int8 kernel.
    fn is_int8(&self) -> bool {
        self.layers.iter().any(|l| l.int8.is_some())
    }

    /// Episodes it holds.
    pub(crate) fn lanes(&self) -> usize {
        self.lanes
    }

    /// Inputs per step and lane.
    pub(crate) fn width(&self) -> usize {
        self.norm.width()
    }

    /// Zeroes lane `lane`'s recurrent state (start of its episode).
    pub(crate) fn reset(&mut self, lane: usize) {
        for l in &mut self.layers {
            let k = l.input + l.hidden;
            l.v[lane * k..][..k].fill(0.0);
            l.c[lane * l.hidden..][..l.hidden].fill(0.0);
        }
    }

    /// One step of the lanes `lanes` (distinct, each `< self.lanes()`) on
    /// their raw input rows `x` (`lanes.len()` rows in that order); writes
    /// each lane's ω, clamped to ±π/2, to `out`. The other lanes keep
    /// their state.
    pub(crate) fn step(&mut self, lanes: &[usize], x: &[f32], out: &mut [f32]) {
        let w = self.width();
        assert_eq!(x.len(), lanes.len() * w, "input rows of {w} per lane");
        assert!(out.len() >= lanes.len(), "an output per lane");
        assert!(lanes.iter().all(|&l| l < self.lanes), "lane out of range");
        #[cfg(target_arch = "x86_64")]
        match self.isa {
            Isa::Avx512 if self.is_int8() => {
                #[allow(unsafe_code)]
                // SAFETY: `self.isa` is that of the int8 kernel it was
                // made from, `Avx512` only where `Kernel::int8` found
                // AVX-512F, BW and VNNI on this CPU, all `step_vnni` needs.
                unsafe {
                    return self.step_vnni(lanes, x, out);
                }
            }
            Isa::Avx if self.is_int8() => {
                #[allow(unsafe_code)]
                // SAFETY: as above, `Avx` only where it found AVX2, all
                // `step_avx2` needs.
                unsafe {
                    return self.step_avx2(lanes, x, out);
                }
            }
            Isa::Avx512 => {
                #[allow(unsafe_code)]
                // SAFETY: `self.isa` is the copy of the kernel it was made
                // from, which runs only a copy this CPU supports
                // (`Kernel::with_isa`); `step_avx512` needs AVX-512F.
                unsafe {
                    return self.step_avx512(lanes, x, out);
                }
            }
            Isa::Avx => {
                #[allow(unsafe_code)]
                // SAFETY: as above; `step_avx` needs only AVX.
                unsafe {
                    return self.step_avx(lanes, x, out);
                }
            }
            Isa::Portable => {}
        }
        self.step_with(lanes, x, out, Isa::Portable.group(), lanes_portable, int8::lanes_portable);
    }

    /// The int8 step compiled for AVX-512 VNNI.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512bw,avx512vnni")]
    fn step_vnni(&mut self, lanes: &[usize], x: &[f32], out: &mut [f32]) {
        self.step_with(
            lanes,
            x,
            out,
            Isa::Avx512.group(),
            |wb, b, xs, acc| super::x86::lanes_avx512(wb, b, xs, acc),
            |r, w, us, acc| int8::avx512::lanes(r, w, us, acc),
        );
    }

    /// The int8 step compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn step_avx2(&mut self, lanes: &[usize], x: &[f32], out: &mut [f32]) {
        self.step_with(
            lanes,
            x,
            out,
            Isa::Avx.group(),
            |wb, b, xs, acc| super::x86::lanes_avx(wb, b, xs, acc),
            |r, w, us, acc| int8::avx2::lanes(r, w, us, acc),
        );
    }

    /// The step compiled for AVX-512F.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn step_avx512(&mut self, lanes: &[usize], x: &[f32], out: &mut [f32]) {
        self.step_with(
            lanes,
            x,
            out,
            Isa::Avx512.group(),
            |wb, b, xs, acc| super::x86::lanes_avx512(wb, b, xs, acc),
            int8::lanes_portable,
        );
    }

    /// The step compiled for AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn step_avx(&mut self, lanes: &[usize], x: &[f32], out: &mut [f32]) {
        self.step_with(
            lanes,
            x,
            out,
            Isa::Avx.group(),
            |wb, b, xs, acc| super::x86::lanes_avx(wb, b, xs, acc),
            int8::lanes_portable,
        );
    }

    /// One step, each group's block products by `product` (see
    /// [`lanes_portable`]) and an int8 kernel's integer sums by `sums`
    /// (unused on an f32 one); inlined into each compiled copy.
    #[inline(always)]
    fn step_with(
        &mut self,
        lanes: &[usize],
        x: &[f32],
        out: &mut [f32],
        group: usize,
        product: impl Fn(&[Line], &[Line], &[&[f32]], &mut [[f32; LINE]]) + Copy,
        sums: impl LaneSums,
    ) {
        let w = self.norm.width();
        for li in 0..self.layers.len() {
            let (lo, hi) = self.layers.split_at_mut(li);
            let layer = &mut hi[0];
            let k = layer.input + layer.hidden;
            for (n, &s) in lanes.iter().enumerate() {
                let v = &mut layer.v[s * k..][..layer.input];
                match lo.last() {
                    None => self.norm.apply_into(&x[n * w..][..w], v),
                    Some(below) => {
                        let bk = below.input + below.hidden;
                        v.copy_from_slice(&below.v[s * bk + below.input..][..below.hidden]);
                    }
                }
            }
            matmul(&layer.gates, &layer.v, k, lanes, &mut self.z, self.zs, group, product);
            if let Some((m, q)) = &mut layer.int8 {
                for g in lanes.chunks(LANE_GROUP) {
                    for (q, &s) in q.iter_mut().zip(g) {
                        m.quantise(&layer.v[s * k..][..k], q);
                    }
                    m.add_lanes_with(g, &q[..g.len()], &mut self.z, self.zs, sums);
                }
            }
            let h = layer.hidden;
            for &s in lanes {
                self.c_prev[..h].copy_from_slice(&layer.c[s * h..][..h]);
                let c = &mut layer.c[s * h..][..h];
                let hv = &mut layer.v[s * k + layer.input..][..h];
                cell_row(&mut self.z[s * self.zs..][..4 * h], &self.c_prev[..h], c, hv); // eqs. (2)–(7)
            }
        }
        let ws = self.ws;
        let mut width = 0;
        if let Some(l) = self.layers.last() {
            let k = l.input + l.hidden;
            for &s in lanes {
                self.a[s * ws..][..l.hidden].copy_from_slice(&l.v[s * k + l.input..][..l.hidden]);
            }
            width = l.hidden;
        }
        let n_dense = self.dense.len();
        for (i, d) in self.dense.iter().enumerate() {
            debug_assert_eq!(d.k, width, "FC input width");
            matmul(d, &self.a, ws, lanes, &mut self.z, self.zs, group, product);
            let hidden = i + 1 < n_dense;
            for &s in lanes {
                for (o, &y) in self.b[s * ws..][..d.rows].iter_mut().zip(&self.z[s * self.zs..][..d.rows]) {
                    *o = if hidden { y.max(0.0) } else { y }; // ReLU on hidden FC layers
                }
            }
            std::mem::swap(&mut self.a, &mut self.b);
            width = d.rows;
        }
        for (o, &s) in out.iter_mut().zip(lanes) {
            *o = self.norm.decode(self.a[s * ws]).clamp(-OMEGA_LIMIT, OMEGA_LIMIT);
        }
    }
}

/// `z[s] = W·v[s] + b` for every lane `s` of `lanes`, where lane `s`'s
/// input is `v[s·vs ..][..k]` and its output `z[s·zs ..][..padded]`.
/// Lanes go in groups of `group` (the last one smaller). `product`
/// multiplies one block `(weights [k], bias [1])` into the inputs of a
/// group's lanes (`k` each), one line of outputs per lane of the group.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn matmul(
    p: &Packed,
    v: &[f32],
    vs: usize,
    lanes: &[usize],
    z: &mut [f32],
    zs: usize,
    group: usize,
    product: impl Fn(&[Line], &[Line], &[&[f32]], &mut [[f32; LINE]]),
) {
    debug_assert_eq!(p.lines, 1, "lockstep matrices are packed one line wide");
    let k = p.k;
    let mut acc = [[0.0f32; LINE]; MAX_GROUP];
    let mut xs: [&[f32]; MAX_GROUP] = [&[]; MAX_GROUP];
    for g in lanes.chunks(group) {
        let m = g.len();
        for (x, &s) in xs.iter_mut().zip(g) {
            *x = &v[s * vs..][..k];
        }
        let acc = &mut acc[..m];
        for (blk, (wb, b)) in p.blocks().enumerate() {
            product(wb, b, &xs[..m], acc);
            for (a, &s) in acc.iter().zip(g) {
                z[s * zs + blk * LINE..][..LINE].copy_from_slice(a);
            }
        }
    }
}

/// The widest group any copy uses.
pub(super) const MAX_GROUP: usize = 8;

/// The portable block product: for each lane `i` of the group,
/// `acc[i] = b + Σ_j w_j · xs[i][j]`, in order of `j`.
#[inline(always)]
fn lanes_portable(wb: &[Line], b: &[Line], xs: &[&[f32]], acc: &mut [[f32; LINE]]) {
    match acc.len() {
        1 => product_n::<1>(wb, b, xs, acc),
        _ => product_n::<2>(wb, b, xs, acc),
    }
}

/// [`lanes_portable`] for a group of `G` lanes; the compiler vectorises
/// along the outputs of the line.
#[inline(always)]
fn product_n<const G: usize>(wb: &[Line], b: &[Line], xs: &[&[f32]], acc: &mut [[f32; LINE]]) {
    let acc: &mut [[f32; LINE]; G] = acc.try_into().expect("a group of G lanes");
    let xs: &[&[f32]; G] = xs.try_into().expect("an input per lane");
    let xs = xs.map(|x| &x[..wb.len()]);
    *acc = [b[0].0; G];
    for (j, w) in wb.iter().enumerate() {
        for (a, x) in acc.iter_mut().zip(&xs) {
            for (a, &w) in a.iter_mut().zip(&w.0) {
                *a += w * x[j];
            }
        }
    }
}

impl Isa {
    /// Lanes per group of the lockstep copy: as many accumulator lines as
    /// fit the registers beside a weight line and a broadcast.
    pub(crate) const fn group(self) -> usize {
        match self {
            Isa::Portable => 2,
            Isa::Avx => 4,
            Isa::Avx512 => 8,
        }
    }
}
