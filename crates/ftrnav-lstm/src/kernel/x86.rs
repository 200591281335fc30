//! The AVX and AVX-512F matrix–vector products, written with intrinsics so
//! that the accumulators are sure to stay in registers (left to itself,
//! the compiler may vectorise these loops along `k` instead, with gathers
//! and the accumulators in memory).
//!
//! Both compute exactly what [`Packed::matvec_portable`] does: each lane is
//! one output, which starts from its bias and adds `w_j·x_j` for `j = 0, 1,
//! …, k − 1` in order, with a separate multiply and add (`_mm*_mul_ps`
//! then `_mm*_add_ps`, never a fused multiply–add).
//!
//! The functions are safe to call from code compiled with the same
//! features; each load or store is on a reference of exactly the floats it
//! reads or writes.

use std::arch::x86_64::{
    __m256, __m512, _mm256_add_ps, _mm256_loadu_ps, _mm256_mul_ps, _mm256_set1_ps, _mm256_storeu_ps, _mm512_add_ps,
    _mm512_loadu_ps, _mm512_mul_ps, _mm512_set1_ps, _mm512_storeu_ps,
};

use super::{LINE, Line, Packed, prefetch};

/// Floats in one 256-bit vector.
const HALF: usize = LINE / 2;

/// `out = W·v + b` with AVX (`out.len() ≥ padded`), for a matrix packed at
/// most four lines (64 outputs, eight registers) wide.
#[target_feature(enable = "avx")]
pub(super) fn matvec_avx(p: &Packed, v: &[f32], out: &mut [f32]) {
    match p.lines {
        1 => avx::<2>(p, v, out),
        2 => avx::<4>(p, v, out),
        _ => avx::<8>(p, v, out),
    }
}

/// [`matvec_avx`] with `N` 256-bit accumulators (`N / 2` lines).
#[target_feature(enable = "avx")]
fn avx<const N: usize>(p: &Packed, v: &[f32], out: &mut [f32]) {
    let lines = N / 2;
    assert_eq!(p.lines, lines, "matrix packed {} lines wide", p.lines);
    let (out, _) = out.as_chunks_mut::<HALF>();
    for ((wb, b), o) in p.blocks().zip(out.chunks_exact_mut(N)) {
        let mut acc: [__m256; N] = std::array::from_fn(|i| load8(half(&b[i / 2], i % 2)));
        for (wk, &x) in wb.chunks_exact(lines).zip(&v[..p.k]) {
            prefetch(wk);
            let x = _mm256_set1_ps(x);
            for (i, a) in acc.iter_mut().enumerate() {
                *a = _mm256_add_ps(*a, _mm256_mul_ps(load8(half(&wk[i / 2], i % 2)), x));
            }
        }
        for (o, &a) in o.iter_mut().zip(&acc) {
            store8(o, a);
        }
    }
}

/// `out = W·v + b` with AVX-512F (`out.len() ≥ padded`), for a matrix
/// packed at most eight lines (128 outputs, eight registers) wide.
#[target_feature(enable = "avx512f")]
pub(super) fn matvec_avx512(p: &Packed, v: &[f32], out: &mut [f32]) {
    match p.lines {
        1 => avx512::<1>(p, v, out),
        2 => avx512::<2>(p, v, out),
        4 => avx512::<4>(p, v, out),
        _ => avx512::<8>(p, v, out),
    }
}

/// [`matvec_avx512`] with `N` 512-bit accumulators (`N` lines).
#[target_feature(enable = "avx512f")]
fn avx512<const N: usize>(p: &Packed, v: &[f32], out: &mut [f32]) {
    assert_eq!(p.lines, N, "matrix packed {} lines wide", p.lines);
    let (out, _) = out.as_chunks_mut::<LINE>();
    for ((wb, b), o) in p.blocks().zip(out.chunks_exact_mut(N)) {
        let mut acc: [__m512; N] = std::array::from_fn(|i| load16(&b[i]));
        for (wk, &x) in wb.chunks_exact(N).zip(&v[..p.k]) {
            prefetch(wk);
            let x = _mm512_set1_ps(x);
            for (a, w) in acc.iter_mut().zip(wk) {
                *a = _mm512_add_ps(*a, _mm512_mul_ps(load16(w), x));
            }
        }
        for (o, &a) in o.iter_mut().zip(&acc) {
            store16(o, a);
        }
    }
}

/// The first (`i = 0`) or second half of a line.
#[inline(always)]
fn half(line: &Line, i: usize) -> &[f32; HALF] {
    &line.0.as_chunks::<HALF>().0[i]
}

#[target_feature(enable = "avx")]
fn load8(x: &[f32; HALF]) -> __m256 {
    // SAFETY: reads the eight floats `x` refers to; AVX is enabled.
    #[allow(unsafe_code)]
    unsafe {
        _mm256_loadu_ps(x.as_ptr())
    }
}

#[target_feature(enable = "avx")]
fn store8(out: &mut [f32; HALF], v: __m256) {
    // SAFETY: writes the eight floats `out` refers to; AVX is enabled.
    #[allow(unsafe_code)]
    unsafe {
        _mm256_storeu_ps(out.as_mut_ptr(), v);
    }
}

#[target_feature(enable = "avx512f")]
fn load16(x: &Line) -> __m512 {
    // SAFETY: reads the sixteen floats `x` refers to; AVX-512F is enabled.
    #[allow(unsafe_code)]
    unsafe {
        _mm512_loadu_ps(x.0.as_ptr())
    }
}

#[target_feature(enable = "avx512f")]
fn store16(out: &mut [f32; LINE], v: __m512) {
    // SAFETY: writes the sixteen floats `out` refers to; AVX-512F is
    // enabled.
    #[allow(unsafe_code)]
    unsafe {
        _mm512_storeu_ps(out.as_mut_ptr(), v);
    }
}

/// The AVX block product of the lockstep kernel: for each lane `i` of a
/// group of up to four, `acc[i] = b + Σ_j w_j · xs[i][j]` in order of `j`,
/// a separate multiply and add, like every other copy. Two 256-bit
/// accumulators per lane take each weight line once.
#[target_feature(enable = "avx")]
pub(super) fn lanes_avx(wb: &[Line], b: &[Line], xs: &[&[f32]], acc: &mut [[f32; LINE]]) {
    match acc.len() {
        1 => lanes_avx_n::<1>(wb, b, xs, acc),
        2 => lanes_avx_n::<2>(wb, b, xs, acc),
        3 => lanes_avx_n::<3>(wb, b, xs, acc),
        _ => lanes_avx_n::<4>(wb, b, xs, acc),
    }
}

/// [`lanes_avx`] for a group of `G` lanes.
#[target_feature(enable = "avx")]
fn lanes_avx_n<const G: usize>(wb: &[Line], b: &[Line], xs: &[&[f32]], acc: &mut [[f32; LINE]]) {
    let acc: &mut [[f32; LINE]; G] = acc.try_into().expect("a group of G lanes");
    let xs = rows::<G>(xs, wb.len());
    let bias = [load8(half(&b[0], 0)), load8(half(&b[0], 1))];
    let mut r: [[__m256; 2]; G] = [bias; G];
    for (j, w) in wb.iter().enumerate() {
        let (w0, w1) = (load8(half(w, 0)), load8(half(w, 1)));
        for (r, &x) in r.iter_mut().zip(&xs) {
            // SAFETY: `j < wb.len()`, the length `rows` checked each row has.
            #[allow(unsafe_code)]
            let x = _mm256_set1_ps(unsafe { *x.add(j) });
            r[0] = _mm256_add_ps(r[0], _mm256_mul_ps(w0, x));
            r[1] = _mm256_add_ps(r[1], _mm256_mul_ps(w1, x));
        }
    }
    for (o, r) in acc.iter_mut().zip(&r) {
        let (o, _) = o.as_chunks_mut::<HALF>();
        store8(&mut o[0], r[0]);
        store8(&mut o[1], r[1]);
    }
}

/// The AVX-512F block product of the lockstep kernel: for each lane `i`
/// of a group of up to eight, `acc[i] = b + Σ_j w_j · xs[i][j]` in order
/// of `j`, a separate multiply and add, like every other copy. One 512-bit
/// accumulator per lane; each weight line is loaded once per group, each
/// input broadcast from its lane's row.
#[target_feature(enable = "avx512f")]
pub(super) fn lanes_avx512(wb: &[Line], b: &[Line], xs: &[&[f32]], acc: &mut [[f32; LINE]]) {
    match acc.len() {
        1 => lanes_avx512_n::<1>(wb, b, xs, acc),
        2 => lanes_avx512_n::<2>(wb, b, xs, acc),
        3 => lanes_avx512_n::<3>(wb, b, xs, acc),
        4 => lanes_avx512_n::<4>(wb, b, xs, acc),
        5 => lanes_avx512_n::<5>(wb, b, xs, acc),
        6 => lanes_avx512_n::<6>(wb, b, xs, acc),
        7 => lanes_avx512_n::<7>(wb, b, xs, acc),
        _ => lanes_avx512_n::<8>(wb, b, xs, acc),
    }
}

/// [`lanes_avx512`] for a group of `G` lanes.
#[target_feature(enable = "avx512f")]
fn lanes_avx512_n<const G: usize>(wb: &[Line], b: &[Line], xs: &[&[f32]], acc: &mut [[f32; LINE]]) {
    let acc: &mut [[f32; LINE]; G] = acc.try_into().expect("a group of G lanes");
    let xs = rows::<G>(xs, wb.len());
    let mut r: [__m512; G] = [load16(&b[0]); G];
    for (j, w) in wb.iter().enumerate() {
        let w = load16(w);
        for (r, &x) in r.iter_mut().zip(&xs) {
            // SAFETY: `j < wb.len()`, the length `rows` checked each row has.
            #[allow(unsafe_code)]
            let x = unsafe { *x.add(j) };
            *r = _mm512_add_ps(*r, _mm512_mul_ps(w, _mm512_set1_ps(x)));
        }
    }
    for (o, &r) in acc.iter_mut().zip(&r) {
        store16(o, r);
    }
}

/// The start of each of the `G` input rows of a lockstep group, each
/// checked to hold at least `k` floats (so that the products may read
/// `x.add(j)` for `j < k` without a bounds check per input and lane,
/// which the compiler does not lift out of their loop).
#[inline(always)]
fn rows<const G: usize>(xs: &[&[f32]], k: usize) -> [*const f32; G] {
    assert_eq!(xs.len(), G, "an input row per lane");
    let mut p = [std::ptr::null(); G];
    for (p, x) in p.iter_mut().zip(xs) {
        assert!(x.len() >= k, "an input per weight line");
        *p = x.as_ptr();
    }
    p
}
