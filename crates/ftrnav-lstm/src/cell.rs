//! The LSTM cell, eqs. (2)–(7), as one fused candle op (forward only), for
//! the step-by-step candle path ([`crate::CandlePlanner`]); training uses
//! the whole-layer op of [`crate::layer`].
//!
//! The op turns the gate pre-activations `G = [x_t, 1, h_{t−1}]·W`
//! (`[n × 4H]`, blocks i, f, g, o) and the previous cell state into
//! `[h_t; c_t]` in one pass. In f32 the activations are the fast ones of
//! [`crate::fastmath`] (the same the training op and the inference kernel
//! use); in f64 (used by the reference and gradient checks) they are the
//! exact ones.

use candle_core::{CpuStorage, CustomOp2, DType, Layout, Result, Shape, Tensor, WithDType, bail};

use crate::fastmath;

/// A float type the cell runs in, with its activation functions.
pub(crate) trait CellFloat:
    WithDType + std::ops::Add<Output = Self> + std::ops::Sub<Output = Self> + std::ops::Mul<Output = Self>
{
    const ONE: Self;
    fn tanh_act(self) -> Self;
    fn sigmoid_act(self) -> Self;
}

impl CellFloat for f32 {
    const ONE: f32 = 1.0;
    #[inline(always)]
    fn tanh_act(self) -> f32 {
        fastmath::tanh(self)
    }
    #[inline(always)]
    fn sigmoid_act(self) -> f32 {
        fastmath::sigmoid(self)
    }
}

impl CellFloat for f64 {
    const ONE: f64 = 1.0;
    #[inline(always)]
    fn tanh_act(self) -> f64 {
        self.tanh()
    }
    #[inline(always)]
    fn sigmoid_act(self) -> f64 {
        1.0 / (1.0 + (-self).exp())
    }
}

/// `σ` over a slice, in place. Kept a plain map so that it vectorises.
#[inline(always)]
pub(crate) fn sigmoid_in_place<T: CellFloat>(v: &mut [T]) {
    for x in v {
        *x = x.sigmoid_act();
    }
}

/// `tanh` over a slice, in place.
#[inline(always)]
pub(crate) fn tanh_in_place<T: CellFloat>(v: &mut [T]) {
    for x in v {
        *x = x.tanh_act();
    }
}

/// One row of the cell, eqs. (2)–(7): `gates` (pre-activations
/// `[i, f, g, o]`, `4H`) become the activations in place; writes `c_t` and
/// `h_t`. Each stage is a separate simple loop so that the compiler
/// vectorises it (one fused loop with five activations did not). Always
/// inlined, so that each compiled copy of the inference kernel vectorises
/// it for its own vector width.
#[inline(always)]
pub(crate) fn cell_row<T: CellFloat>(gates: &mut [T], c_prev: &[T], c_out: &mut [T], h_out: &mut [T]) {
    let hidden = c_out.len();
    let gates = &mut gates[..4 * hidden];
    sigmoid_in_place(&mut gates[..2 * hidden]); // i, f: eqs. (3), (2)
    tanh_in_place(&mut gates[2 * hidden..3 * hidden]); // C̃: eq. (4)
    sigmoid_in_place(&mut gates[3 * hidden..]); // o: eq. (6)
    let (i, rest) = gates.split_at(hidden);
    let (f, rest) = rest.split_at(hidden);
    let (g, o) = rest.split_at(hidden);
    let c_prev = &c_prev[..hidden];
    let h_out = &mut h_out[..hidden];
    for j in 0..hidden {
        c_out[j] = f[j] * c_prev[j] + i[j] * g[j]; // eq. (5)
    }
    h_out.copy_from_slice(c_out);
    tanh_in_place(h_out);
    for (h, &o) in h_out.iter_mut().zip(o) {
        *h = o * *h; // eq. (7)
    }
}

/// The contiguous data of a tensor argument.
fn contiguous<'a, T: WithDType>(s: &'a CpuStorage, l: &Layout, what: &str) -> Result<&'a [T]> {
    let data = s.as_slice::<T>()?;
    match l.contiguous_offsets() {
        Some((a, b)) => Ok(&data[a..b]),
        None => bail!("lstm cell: {what} must be contiguous"),
    }
}

/// Rows `n` of a `[n × width]` argument.
fn rows(l: &Layout, width: usize, what: &str) -> Result<usize> {
    match l.shape().dims() {
        &[n, w] if w == width => Ok(n),
        d => bail!("lstm cell: {what} has shape {d:?}, expected [n, {width}]"),
    }
}

/// One step over `n` rows: `out = [h (n×H) ; c (n×H)]`.
pub(crate) fn cell_forward<T: CellFloat>(gates: &[T], c_prev: &[T], hidden: usize, out: &mut [T]) {
    let n = c_prev.len() / hidden;
    let (h_out, c_out) = out.split_at_mut(n * hidden);
    let mut row = vec![T::zero(); 4 * hidden];
    let rows = gates.chunks_exact(4 * hidden).zip(c_prev.chunks_exact(hidden));
    for ((g, cp), (ho, co)) in rows.zip(h_out.chunks_exact_mut(hidden).zip(c_out.chunks_exact_mut(hidden))) {
        row.copy_from_slice(g);
        cell_row(&mut row, cp, co, ho);
    }
}

/// `(G [n×4H], c' [n×H]) → [2, n, H]` holding `h_t` then `c_t`.
pub(crate) struct LstmCell {
    pub(crate) hidden: usize,
}

impl LstmCell {
    fn run<T: CellFloat>(&self, g: &[T], cp: &[T]) -> Vec<T> {
        let mut out = vec![T::zero(); 2 * cp.len()];
        cell_forward(g, cp, self.hidden, &mut out);
        out
    }
}

impl CustomOp2 for LstmCell {
    fn name(&self) -> &'static str {
        "ftrnav-lstm-cell"
    }

    fn cpu_fwd(&self, s1: &CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<(CpuStorage, Shape)> {
        let h = self.hidden;
        let n = rows(l1, 4 * h, "gates")?;
        if rows(l2, h, "previous cell state")? != n {
            bail!("lstm cell: gates and cell state have different row counts");
        }
        let out = match (s1, s2) {
            (CpuStorage::F32(_), CpuStorage::F32(_)) => {
                CpuStorage::F32(self.run(contiguous::<f32>(s1, l1, "gates")?, contiguous::<f32>(s2, l2, "cell state")?))
            }
            (CpuStorage::F64(_), CpuStorage::F64(_)) => {
                CpuStorage::F64(self.run(contiguous::<f64>(s1, l1, "gates")?, contiguous::<f64>(s2, l2, "cell state")?))
            }
            _ => bail!("lstm cell: arguments must both be f32 or both f64"),
        };
        Ok((out, Shape::from((2, n, h))))
    }
}

/// Applies the fused cell: returns `(h_t, c_t)`, both `[n × H]`.
pub(crate) fn lstm_cell(gates: &Tensor, c_prev: &Tensor, hidden: usize) -> Result<(Tensor, Tensor)> {
    let hc = gates.apply_op2_no_bwd(c_prev, &LstmCell { hidden })?;
    Ok((hc.get(0)?, hc.get(1)?))
}

/// The float type candle should use for `dtype`, or an error.
pub(crate) fn check_dtype(dtype: DType) -> Result<()> {
    match dtype {
        DType::F32 | DType::F64 => Ok(()),
        d => bail!("the LSTM network runs in f32 or f64, not {d:?}"),
    }
}
