//! A fully connected layer `y = act(x·W + b)` as one candle op, for
//! training.
//!
//! Written with candle's tensor ops the head of the network is six graph
//! nodes per layer, each over `[N × out]` elements, and every op of that
//! size goes through candle's spinning worker pool; one op with its own
//! backward pass does the same with two matrix products forward and
//! three backward (through candle's CPU gemm), plus one pass for the bias
//! and the ReLU.

use candle_core::{CpuStorage, CustomOp3, Device, Layout, Result, Shape, Storage, Tensor, bail};

use crate::cell::CellFloat;
use crate::layer::{mm, view, view_t};

/// `(x [N × in], W [in × out], b [1 × out]) → act(x·W + b) [N × out]`, with
/// `act` ReLU or the identity.
pub(crate) struct DenseOp {
    pub(crate) relu: bool,
}

fn cpu(s: &Storage) -> Result<&CpuStorage> {
    match s {
        Storage::Cpu(c) => Ok(c),
        _ => bail!("the dense op runs on the CPU only"),
    }
}

/// `(rows, in, out)` of the arguments, checking shapes and contiguity.
fn dims(xl: &Layout, wl: &Layout, bl: &Layout) -> Result<(usize, usize, usize)> {
    let (&[n, i], &[i2, o], &[1, o2]) = (xl.dims(), wl.dims(), bl.dims()) else {
        bail!("dense op: bad argument ranks {:?} {:?} {:?}", xl.dims(), wl.dims(), bl.dims());
    };
    if i != i2 || o != o2 || !xl.is_contiguous() || !wl.is_contiguous() || !bl.is_contiguous() {
        bail!("dense op: shapes {:?}·{:?} + {:?} do not fit or are not contiguous", xl.dims(), wl.dims(), bl.dims());
    }
    Ok((n, i, o))
}

impl DenseOp {
    fn forward<T: CellFloat>(
        &self,
        x: &CpuStorage,
        xl: &Layout,
        w: &CpuStorage,
        wl: &Layout,
        b: &CpuStorage,
        bl: &Layout,
    ) -> Result<(CpuStorage, Shape)> {
        let (n, i, o) = dims(xl, wl, bl)?;
        let mut y: Vec<T> =
            T::cpu_storage_data(mm(x, &view(n, i, xl.start_offset()), w, &view(i, o, wl.start_offset()))?)?;
        let bias = &T::cpu_storage_as_slice(b)?[bl.start_offset()..bl.start_offset() + o];
        let zero = T::zero();
        for row in y.chunks_exact_mut(o) {
            for (v, &c) in row.iter_mut().zip(bias) {
                let z = *v + c;
                *v = if self.relu && z < zero { zero } else { z };
            }
        }
        Ok((T::to_cpu_storage_owned(y), Shape::from((n, o))))
    }

    /// `(∂x, ∂W, ∂b)`.
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    fn backward<T: CellFloat>(
        &self,
        x: &CpuStorage,
        xl: &Layout,
        w: &CpuStorage,
        wl: &Layout,
        y: &[T],
        dy: &[T],
        n: usize,
        i: usize,
        o: usize,
    ) -> Result<(Vec<T>, Vec<T>, Vec<T>)> {
        let zero = T::zero();
        // ∂ before the activation: ReLU passes the gradient where y > 0.
        let da: Vec<T> = if self.relu {
            y.iter().zip(dy).map(|(&y, &d)| if y > zero { d } else { zero }).collect()
        } else {
            dy.to_vec()
        };
        let mut db = vec![zero; o];
        for row in da.chunks_exact(o) {
            for (a, &v) in db.iter_mut().zip(row) {
                *a += v;
            }
        }
        let da = T::to_cpu_storage_owned(da);
        let dw = T::cpu_storage_data(mm(x, &view_t(n, i, xl.start_offset()), &da, &view(n, o, 0))?)?;
        let dx = T::cpu_storage_data(mm(&da, &view(n, o, 0), w, &view_t(i, o, wl.start_offset()))?)?;
        Ok((dx, dw, db))
    }
}

impl CustomOp3 for DenseOp {
    fn name(&self) -> &'static str {
        "ftrnav-dense"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
        s3: &CpuStorage,
        l3: &Layout,
    ) -> Result<(CpuStorage, Shape)> {
        match (s1, s2, s3) {
            (CpuStorage::F32(_), CpuStorage::F32(_), CpuStorage::F32(_)) => self.forward::<f32>(s1, l1, s2, l2, s3, l3),
            (CpuStorage::F64(_), CpuStorage::F64(_), CpuStorage::F64(_)) => self.forward::<f64>(s1, l1, s2, l2, s3, l3),
            _ => bail!("dense op: arguments must share one float type, f32 or f64"),
        }
    }

    fn bwd(
        &self,
        x: &Tensor,
        w: &Tensor,
        b: &Tensor,
        res: &Tensor,
        grad: &Tensor,
    ) -> Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let grad = grad.contiguous()?;
        let (xs, xl) = x.storage_and_layout();
        let (ws, wl) = w.storage_and_layout();
        let (ys, yl) = res.storage_and_layout();
        let (gs, gl) = grad.storage_and_layout();
        let (n, i, o) = dims(xl, wl, b.layout())?;
        let (xs, ws, ys, gs) = (cpu(&xs)?, cpu(&ws)?, cpu(&ys)?, cpu(&gs)?);
        let (Some((y0, y1)), Some((g0, g1))) = (yl.contiguous_offsets(), gl.contiguous_offsets()) else {
            bail!("dense op: output or gradient not contiguous")
        };
        let dev = Device::Cpu;
        macro_rules! run {
            ($t:ty, $y:expr, $g:expr) => {{
                let (dx, dw, db) = self.backward::<$t>(xs, xl, ws, wl, &$y[y0..y1], &$g[g0..g1], n, i, o)?;
                (
                    Tensor::from_vec(dx, (n, i), &dev)?,
                    Tensor::from_vec(dw, (i, o), &dev)?,
                    Tensor::from_vec(db, (1, o), &dev)?,
                )
            }};
        }
        let (dx, dw, db) = match (ys, gs) {
            (CpuStorage::F32(y), CpuStorage::F32(g)) => run!(f32, y, g),
            (CpuStorage::F64(y), CpuStorage::F64(g)) => run!(f64, y, g),
            _ => bail!("dense op: output and gradient must share one float type"),
        };
        Ok((Some(dx), Some(dw), Some(db)))
    }
}
