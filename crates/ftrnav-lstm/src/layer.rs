//! A whole LSTM layer over a packed mini-batch as one candle op, with
//! hand-written back-propagation through time.
//!
//! Built from per-step candle ops, one training step of an `L128F64`
//! network cost ~50 graph nodes (concatenations, narrows, the zero-padded
//! gradients of every narrow, a gradient accumulation per use of `W`), and
//! candle's elementwise `tanh`/`sigmoid` cost 2–15 ns per element; together
//! they took more time than the matrix products. This op does the same
//! arithmetic with only what is inherently sequential left in the step
//! loop:
//!
//! - forward: per step one product `G_t = V_t·W` with `V_t = [x_t, 1,
//!   h_{t−1}]` and `W = [W_x; b; W_h]`, then the fused cell (eqs. 2–7);
//!   the gate activations, cell states and the `V_t` are kept for the
//!   backward pass (in buffers reused from batch to batch);
//! - backward: per step, the cell's backward pass and `∂h_{t−1} =
//!   ∂G_t·W_hᵀ`; then `∂W = Vᵀ·∂G` (weights and bias at once) and, for
//!   layers above the first, `∂X = ∂G·W_xᵀ` as single large products over
//!   all steps.
//!
//! The matrix products go through candle's CPU backend (gemm), directly on
//! the op's own buffers.
//!
//! ## Packing and shards
//! The sequences of a batch are sorted longest first and dealt round-robin
//! into [`SHARDS`] shards (so the shards have near-equal work). Within a
//! shard the rows are stored step by step ("packed", as PyTorch's
//! `PackedSequence`): step `t` holds rows `offsets[t] .. offsets[t+1]`, one
//! per sequence still running, so row `j` of step `t` and row `j` of step
//! `t − 1` belong to the same sequence. The shards follow one another in
//! the batch's row order. Sequences never interact, so the shards run as
//! parallel rayon tasks (as many at once as the pool has threads,
//! `RAYON_NUM_THREADS`); the shard count is fixed, so the arithmetic — and
//! the trained model — does not depend on the number of threads.

use std::sync::{Arc, Mutex};

use candle_core::backend::BackendStorage;
use candle_core::{CpuStorage, CustomOp2, Device, Layout, Result, Shape, Storage, Tensor, bail};
use rayon::prelude::*;

use crate::cell::{CellFloat, cell_row, tanh_in_place};

/// Shards per batch (see the module docs).
pub(crate) const SHARDS: usize = 2;

/// One shard of a packed batch.
#[derive(Debug, Clone)]
pub(crate) struct Shard {
    /// First row of the shard in the batch.
    pub(crate) base: usize,
    /// Rows at each step (non-increasing).
    pub(crate) active: Vec<usize>,
    /// First row of each step, relative to `base`; the last entry is the
    /// shard's row count.
    pub(crate) offsets: Vec<usize>,
}

impl Shard {
    fn rows(&self) -> usize {
        self.offsets.last().copied().unwrap_or(0)
    }
}

/// The row layout of a packed batch.
#[derive(Debug, Clone)]
pub(crate) struct Packing {
    pub(crate) shards: Arc<[Shard]>,
}

impl Packing {
    /// Lays out sequences of the given lengths, which must be sorted
    /// longest first. Returns the packing and, per shard, the indices of
    /// its sequences (into `lengths`) in order.
    pub(crate) fn new(lengths: &[usize]) -> (Packing, Vec<Vec<usize>>) {
        let members: Vec<Vec<usize>> = (0..SHARDS).map(|s| (s..lengths.len()).step_by(SHARDS).collect()).collect();
        let mut base = 0;
        let mut shards = Vec::with_capacity(SHARDS);
        for m in &members {
            let t_max = m.first().map_or(0, |&i| lengths[i]);
            let active: Vec<usize> = (0..t_max).map(|t| m.iter().take_while(|&&i| lengths[i] > t).count()).collect();
            let mut offsets = vec![0];
            for &n in &active {
                offsets.push(offsets[offsets.len() - 1] + n);
            }
            let shard = Shard { base, active, offsets };
            base += shard.rows();
            shards.push(shard);
        }
        (Packing { shards: shards.into() }, members)
    }

    /// Total rows `N`.
    pub(crate) fn rows(&self) -> usize {
        self.shards.iter().map(Shard::rows).sum()
    }
}

/// Spare buffers reused from batch to batch. A training batch needs
/// ~100 MB of scratch per layer; allocated afresh every time, glibc hands
/// much of it back to the kernel and page-faults it in again, which cost
/// ~15 % of the training time. Buffers are matched by length (the largest
/// ones first) and kept up to [`Pool::KEEP`].
#[derive(Debug, Clone, Default)]
pub(crate) struct Pool(Arc<Mutex<Vec<CpuStorage>>>);

impl Pool {
    const KEEP: usize = 32;

    /// A zeroed vector of `len` elements, reusing the smallest spare buffer
    /// whose capacity suffices.
    fn take<T: CellFloat>(&self, len: usize) -> Vec<T> {
        let spare = self.0.lock().ok().and_then(|mut pool| {
            let (i, _) = pool
                .iter()
                .enumerate()
                .filter(|(_, s)| s.dtype() == T::DTYPE)
                .map(|(i, s)| (i, capacity(s)))
                .filter(|&(_, c)| c >= len)
                .min_by_key(|&(_, c)| c)?;
            Some(pool.swap_remove(i))
        });
        match spare.and_then(|s| T::cpu_storage_data(s).ok()) {
            Some(mut v) => {
                v.clear();
                v.resize(len, T::zero());
                v
            }
            None => vec![T::zero(); len],
        }
    }

    /// Keeps a buffer for later use.
    fn give(&self, s: CpuStorage) {
        if let Ok(mut pool) = self.0.lock()
            && pool.len() < Self::KEEP
        {
            pool.push(s);
        }
    }
}

/// The capacity (in elements) of an f32 or f64 storage.
fn capacity(s: &CpuStorage) -> usize {
    match s {
        CpuStorage::F32(v) => v.capacity(),
        CpuStorage::F64(v) => v.capacity(),
        _ => 0,
    }
}

/// Runs `f` on every item (one per shard), as rayon tasks when
/// `parallel`; results in order either way. Rayon rather than plain
/// threads: candle's matrix products split themselves into rayon tasks
/// too, and sharing one pool keeps the two levels from oversubscribing the
/// cores.
fn for_shards<I: Sync, R: Send>(
    items: &[I],
    parallel: bool,
    f: impl Fn(&I) -> Result<R> + Sync + Send,
) -> Result<Vec<R>> {
    if parallel { items.par_iter().map(f).collect() } else { items.iter().map(f).collect() }
}

/// `(X [N × in], W [in + 1 + H, 4H]) → H [N × H]`; `W` stacks `W_x`, the
/// bias row and `W_h`, gate columns in the order i, f, g, o.
pub(crate) struct LstmLayerOp {
    pub(crate) input: usize,
    pub(crate) hidden: usize,
    pub(crate) packing: Packing,
    /// Whether `∂X` is wanted (false for the first layer, whose input is
    /// data).
    pub(crate) need_dx: bool,
    /// Whether the shards may run on separate threads.
    pub(crate) threads: bool,
    /// Scratch buffers shared with the other layers and batches.
    pool: Pool,
    /// Per shard, from the last forward pass: gate activations `[n × 4H]`,
    /// cell states and hidden states `[n × H]`.
    saved: Mutex<Vec<[CpuStorage; 3]>>,
}

impl LstmLayerOp {
    pub(crate) fn new(
        input: usize,
        hidden: usize,
        packing: Packing,
        need_dx: bool,
        threads: bool,
        pool: Pool,
    ) -> LstmLayerOp {
        LstmLayerOp { input, hidden, packing, need_dx, threads, pool, saved: Mutex::new(Vec::new()) }
    }

    /// Whether to run the shards as parallel tasks: when allowed and at
    /// least two have rows.
    fn parallel(&self) -> bool {
        self.threads && self.packing.shards.iter().filter(|s| s.rows() > 0).count() > 1
    }
}

impl Drop for LstmLayerOp {
    /// Hands the saved activations back to the pool once the graph that
    /// held the op is dropped.
    fn drop(&mut self) {
        if let Ok(saved) = self.saved.get_mut() {
            for s in saved.drain(..).flatten() {
                self.pool.give(s);
            }
        }
    }
}

/// A row-major `[rows × cols]` view starting at element `offset`.
pub(crate) fn view(rows: usize, cols: usize, offset: usize) -> Layout {
    Layout::new(Shape::from((rows, cols)), vec![cols, 1], offset)
}

/// The transpose of a row-major `[rows × cols]` block at `offset`.
pub(crate) fn view_t(rows: usize, cols: usize, offset: usize) -> Layout {
    Layout::new(Shape::from((cols, rows)), vec![1, cols], offset)
}

/// `[m × k]·[k × n]` on CPU storages.
pub(crate) fn mm(a: &CpuStorage, al: &Layout, b: &CpuStorage, bl: &Layout) -> Result<CpuStorage> {
    let (m, k) = (al.dims()[0], al.dims()[1]);
    let n = bl.dims()[1];
    a.matmul(b, (1, m, n, k), al, bl)
}

fn data<T: CellFloat>(s: CpuStorage) -> Result<Vec<T>> {
    T::cpu_storage_data(s)
}

fn poisoned() -> candle_core::Error {
    candle_core::Error::Msg("lstm layer: poisoned state".into())
}

impl LstmLayerOp {
    fn forward<T: CellFloat>(
        &self,
        x: &CpuStorage,
        xl: &Layout,
        w: &CpuStorage,
        wl: &Layout,
    ) -> Result<(CpuStorage, Shape)> {
        let (x_off, w_off) = (xl.start_offset(), wl.start_offset());
        let parts =
            for_shards(&self.packing.shards, self.parallel(), |sh| self.shard_forward::<T>(sh, x, x_off, w, w_off))?;
        let n_all = self.packing.rows();
        let mut hs = Vec::with_capacity(n_all * self.hidden);
        let mut saved = Vec::with_capacity(parts.len());
        for (h_s, kept) in parts {
            hs.extend_from_slice(&h_s);
            self.pool.give(T::to_cpu_storage_owned(h_s));
            saved.push(kept);
        }
        *self.saved.lock().map_err(|_| poisoned())? = saved;
        Ok((T::to_cpu_storage_owned(hs), Shape::from((n_all, self.hidden))))
    }

    /// One shard's forward pass: its hidden states and what the backward
    /// pass needs: gate activations `[n × 4H]`, cell states `[n × H]` and
    /// the step inputs `V = [x_t, 1, h_{t−1}]` (`[n × (in + 1 + H)]`).
    fn shard_forward<T: CellFloat>(
        &self,
        sh: &Shard,
        x: &CpuStorage,
        x_off: usize,
        w: &CpuStorage,
        w_off: usize,
    ) -> Result<(Vec<T>, [CpuStorage; 3])> {
        let (inp, h) = (self.input, self.hidden);
        let (g, k) = (4 * h, inp + 1 + h);
        let rows = sh.rows();
        let empty = || {
            [
                T::to_cpu_storage_owned(Vec::new()),
                T::to_cpu_storage_owned(Vec::new()),
                T::to_cpu_storage_owned(Vec::new()),
            ]
        };
        if rows == 0 {
            return Ok((Vec::new(), empty()));
        }
        let x_data = &T::cpu_storage_as_slice(x)?[x_off + sh.base * inp..x_off + (sh.base + rows) * inp];
        let mut v = self.pool.take::<T>(rows * k);
        let mut acts = self.pool.take::<T>(rows * g);
        let mut hs = self.pool.take::<T>(rows * h);
        let mut cells = self.pool.take::<T>(rows * h);
        let zeros = self.pool.take::<T>(sh.active[0] * h);
        let one = T::ONE;
        for (t, &n) in sh.active.iter().enumerate() {
            let off = sh.offsets[t];
            // V_t = [x_t, 1, h_{t−1}]; the first n rows of step t−1 are the
            // same sequences (h_{−1} = 0: `take` zero-fills).
            let prev = if t > 0 { Some(sh.offsets[t - 1]) } else { None };
            for j in 0..n {
                let row = &mut v[(off + j) * k..(off + j + 1) * k];
                row[..inp].copy_from_slice(&x_data[(off + j) * inp..(off + j + 1) * inp]);
                row[inp] = one;
                if let Some(p) = prev {
                    row[inp + 1..].copy_from_slice(&hs[(p + j) * h..(p + j + 1) * h]);
                }
            }
            let vs = T::to_cpu_storage_owned(v);
            let pre: Vec<T> = data(mm(&vs, &view(n, k, off * k), w, &view(k, g, w_off))?)?; // V_t·W
            v = data(vs)?;
            let gates = &mut acts[off * g..(off + n) * g];
            gates.copy_from_slice(&pre);
            let (c_before, c_now) = cells.split_at_mut(off * h);
            let c_prev = match prev {
                Some(p) => &c_before[p * h..(p + n) * h],
                None => &zeros[..n * h],
            };
            let h_now = &mut hs[off * h..(off + n) * h];
            let cell_rows = gates.chunks_exact_mut(g).zip(c_prev.chunks_exact(h));
            for ((gates, cp), (co, ho)) in
                cell_rows.zip(c_now[..n * h].chunks_exact_mut(h).zip(h_now.chunks_exact_mut(h)))
            {
                cell_row(gates, cp, co, ho);
            }
        }
        self.pool.give(T::to_cpu_storage_owned(zeros));
        Ok((hs, [T::to_cpu_storage_owned(acts), T::to_cpu_storage_owned(cells), T::to_cpu_storage_owned(v)]))
    }

    /// `(∂X, ∂W)` from `∂H`.
    fn backward<T: CellFloat>(&self, w: &CpuStorage, wl: &Layout, d_out: &[T]) -> Result<(Option<Vec<T>>, Vec<T>)> {
        let guard = self.saved.lock().map_err(|_| poisoned())?;
        if guard.len() != self.packing.shards.len() {
            bail!("lstm layer: backward before forward");
        }
        let w_off = wl.start_offset();
        let shards: Vec<(&Shard, &[CpuStorage; 3])> = self.packing.shards.iter().zip(guard.iter()).collect();
        let parts =
            for_shards(&shards, self.parallel(), |(sh, saved)| self.shard_backward::<T>(sh, saved, w, w_off, d_out))?;
        // Sum the shards' weight gradients in shard order (deterministic).
        let mut dw: Option<Vec<T>> = None;
        let mut dx = self.need_dx.then(|| Vec::with_capacity(self.packing.rows() * self.input));
        for (dw_s, dx_s) in parts {
            match (&mut dw, dw_s) {
                (None, Some(d)) => dw = Some(d),
                (Some(acc), Some(d)) => acc.iter_mut().zip(&d).for_each(|(a, &b)| *a += b),
                (_, None) => {}
            }
            if let (Some(dx), Some(d)) = (dx.as_mut(), dx_s) {
                dx.extend_from_slice(&d);
            }
        }
        let dw = dw.unwrap_or_else(|| vec![T::zero(); (self.input + 1 + self.hidden) * 4 * self.hidden]);
        Ok((dx, dw))
    }

    /// One shard's backward pass: `(∂W, ∂X)` of its rows (`None` when it
    /// is empty).
    #[allow(clippy::type_complexity)]
    fn shard_backward<T: CellFloat>(
        &self,
        sh: &Shard,
        saved: &[CpuStorage; 3],
        w: &CpuStorage,
        w_off: usize,
        d_out: &[T],
    ) -> Result<(Option<Vec<T>>, Option<Vec<T>>)> {
        let (inp, h) = (self.input, self.hidden);
        let (g, k) = (4 * h, inp + 1 + h);
        let rows = sh.rows();
        if rows == 0 {
            return Ok((None, None));
        }
        let acts = T::cpu_storage_as_slice(&saved[0])?;
        let cells = T::cpu_storage_as_slice(&saved[1])?;
        let d_out = &d_out[sh.base * h..(sh.base + rows) * h];
        let wh_t = view_t(h, g, w_off + (inp + 1) * g);

        let b_max = sh.active[0];
        let mut d_gates = T::to_cpu_storage_owned(self.pool.take::<T>(rows * g));
        // ∂c flowing back into step t (rows beyond the next step's count
        // stay 0: those sequences end at t).
        let mut dc = vec![T::zero(); b_max * h];
        let mut dh = vec![T::zero(); b_max * h];
        let mut rec: Vec<T> = Vec::new();
        let zeros = vec![T::zero(); b_max * h];
        let mut tc = vec![T::zero(); h];
        for t in (0..sh.active.len()).rev() {
            let n = sh.active[t];
            let off = sh.offsets[t];
            dh[..n * h].copy_from_slice(&d_out[off * h..(off + n) * h]);
            for (a, &r) in dh.iter_mut().zip(&rec) {
                *a += r;
            }
            let c_prev = if t > 0 { &cells[sh.offsets[t - 1] * h..][..n * h] } else { &zeros[..n * h] };
            let mut dg_vec: Vec<T> = data(d_gates)?;
            cell_backward_stored(
                &acts[off * g..(off + n) * g],
                &cells[off * h..(off + n) * h],
                c_prev,
                &dh[..n * h],
                &mut dc[..n * h],
                &mut dg_vec[off * g..(off + n) * g],
                &mut tc,
                h,
            );
            d_gates = T::to_cpu_storage_owned(dg_vec);
            if t > 0 {
                rec = data(mm(&d_gates, &view(n, g, off * g), w, &wh_t)?)?; // ∂h_{t−1} = ∂G_t·W_hᵀ
            }
        }
        // ∂W = Vᵀ·∂G: the rows of W are [W_x; b; W_h] as those of V are
        // [x, 1, h_{t−1}].
        let dw = data(mm(&saved[2], &view_t(rows, k, 0), &d_gates, &view(rows, g, 0))?)?;
        let dx =
            if self.need_dx { Some(data(mm(&d_gates, &view(rows, g, 0), w, &view_t(inp, g, w_off))?)?) } else { None };
        self.pool.give(d_gates);
        Ok((Some(dw), dx))
    }
}

/// The cell's backward pass over `n` rows from stored activations: `dh`
/// is the total `∂h_t`, `dc` holds `∂c_t` on entry and `∂c_{t−1}` on exit,
/// `dg` receives `∂G_t` (pre-activation gradients). `tc` is scratch (`H`).
#[allow(clippy::too_many_arguments)]
fn cell_backward_stored<T: CellFloat>(
    acts: &[T],
    c_now: &[T],
    c_prev: &[T],
    dh: &[T],
    dc: &mut [T],
    dg: &mut [T],
    tc: &mut [T],
    hidden: usize,
) {
    let one = T::ONE;
    let rows = acts.chunks_exact(4 * hidden).zip(dg.chunks_exact_mut(4 * hidden));
    let state = c_now.chunks_exact(hidden).zip(c_prev.chunks_exact(hidden));
    let grads = dh.chunks_exact(hidden).zip(dc.chunks_exact_mut(hidden));
    for (((a, d), (c, cp)), (dh, dc)) in rows.zip(state).zip(grads) {
        let tc = &mut tc[..hidden];
        tc.copy_from_slice(c);
        tanh_in_place(tc);
        let (ai, af, ag, ao) =
            (&a[..hidden], &a[hidden..2 * hidden], &a[2 * hidden..3 * hidden], &a[3 * hidden..4 * hidden]);
        let (di, rest) = d.split_at_mut(hidden);
        let (df, rest) = rest.split_at_mut(hidden);
        let (dgg, do_) = rest.split_at_mut(hidden);
        let (di, df, dgg, do_) = (&mut di[..hidden], &mut df[..hidden], &mut dgg[..hidden], &mut do_[..hidden]);
        let (cp, dh, dc) = (&cp[..hidden], &dh[..hidden], &mut dc[..hidden]);
        for j in 0..hidden {
            let (i, f, g, o) = (ai[j], af[j], ag[j], ao[j]);
            let dct = dc[j] + dh[j] * o * (one - tc[j] * tc[j]);
            di[j] = dct * g * i * (one - i);
            df[j] = dct * cp[j] * f * (one - f);
            dgg[j] = dct * i * (one - g * g);
            do_[j] = dh[j] * tc[j] * o * (one - o);
            dc[j] = dct * f;
        }
    }
}

fn cpu(s: &Storage) -> Result<&CpuStorage> {
    match s {
        Storage::Cpu(c) => Ok(c),
        _ => bail!("the LSTM layer op runs on the CPU only"),
    }
}

impl CustomOp2 for LstmLayerOp {
    fn name(&self) -> &'static str {
        "ftrnav-lstm-layer"
    }

    fn cpu_fwd(&self, s1: &CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<(CpuStorage, Shape)> {
        let (inp, h) = (self.input, self.hidden);
        if !l1.is_contiguous() || l1.dims() != [self.packing.rows(), inp] {
            bail!(
                "lstm layer: input must be a contiguous [{}, {inp}] matrix, got {:?}",
                self.packing.rows(),
                l1.dims()
            );
        }
        if !l2.is_contiguous() || l2.dims() != [inp + 1 + h, 4 * h] {
            bail!("lstm layer: weights must be a contiguous [{}, {}] matrix, got {:?}", inp + 1 + h, 4 * h, l2.dims());
        }
        match (s1, s2) {
            (CpuStorage::F32(_), CpuStorage::F32(_)) => self.forward::<f32>(s1, l1, s2, l2),
            (CpuStorage::F64(_), CpuStorage::F64(_)) => self.forward::<f64>(s1, l1, s2, l2),
            _ => bail!("lstm layer: input and weights must both be f32 or both f64"),
        }
    }

    fn bwd(&self, _x: &Tensor, w: &Tensor, _res: &Tensor, grad: &Tensor) -> Result<(Option<Tensor>, Option<Tensor>)> {
        let grad = grad.contiguous()?;
        let (ws, wl) = w.storage_and_layout();
        let (gs, gl) = grad.storage_and_layout();
        let (ws, gs) = (cpu(&ws)?, cpu(&gs)?);
        let Some((g0, g1)) = gl.contiguous_offsets() else { bail!("lstm layer: gradient not contiguous") };
        let dev = Device::Cpu;
        let (n_all, inp, h) = (self.packing.rows(), self.input, self.hidden);
        let (dx, dw) = match gs {
            CpuStorage::F32(g) => {
                let (dx, dw) = self.backward::<f32>(ws, wl, &g[g0..g1])?;
                (
                    dx.map(|d| Tensor::from_vec(d, (n_all, inp), &dev)).transpose()?,
                    Tensor::from_vec(dw, (inp + 1 + h, 4 * h), &dev)?,
                )
            }
            CpuStorage::F64(g) => {
                let (dx, dw) = self.backward::<f64>(ws, wl, &g[g0..g1])?;
                (
                    dx.map(|d| Tensor::from_vec(d, (n_all, inp), &dev)).transpose()?,
                    Tensor::from_vec(dw, (inp + 1 + h, 4 * h), &dev)?,
                )
            }
            _ => bail!("lstm layer: gradient must be f32 or f64"),
        };
        Ok((dx, Some(dw)))
    }
}
