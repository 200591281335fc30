//! `f32` to `i64` rounding without the C library.
//!
//! On the baseline x86-64 target (no SSE4.1) `f32::round`, `floor` and
//! `ceil` are calls into libm. Cell lookups and the lidar's culling make
//! dozens of them per step; these give the same integers (`v.round() as
//! i64` and so on: half away from zero, saturating at the `i64` range,
//! NaN → 0) from a truncating conversion. `v - trunc(v)` is exact for
//! every finite `v`, so the corrections are exact too.

/// `v.round() as i64`.
#[inline]
pub fn round_i64(v: f32) -> i64 {
    let t = v as i64;
    let frac = v - t as f32;
    if frac >= 0.5 {
        t.saturating_add(1)
    } else if frac <= -0.5 {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// `v.floor() as i64`.
#[inline]
pub fn floor_i64(v: f32) -> i64 {
    let t = v as i64;
    if (t as f32) > v { t.saturating_sub(1) } else { t }
}

/// `v.ceil() as i64`.
#[inline]
pub fn ceil_i64(v: f32) -> i64 {
    let t = v as i64;
    if (t as f32) < v { t.saturating_add(1) } else { t }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every function against its libm twin to the bit: a stride through
    /// all `f32` bit patterns and the edge cases (halves, the float just
    /// below ½, 2²³ and beyond, beyond the `i64` range, infinities, NaN).
    #[test]
    fn the_same_integers_as_the_c_library() {
        let edges = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            0.499_999_97,
            -0.499_999_97,
            0.999_999_94,
            -0.999_999_94,
            8_388_607.5,
            8_388_608.0,
            -8_388_607.5,
            9.223_372e18,
            -9.223_372e18,
            1e19,
            -1e19,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        for v in edges.into_iter().chain((0..u32::MAX).step_by(997).map(f32::from_bits)) {
            let at = || format!("{v:e} ({:#x})", v.to_bits());
            assert_eq!(round_i64(v), v.round() as i64, "round {}", at());
            assert_eq!(floor_i64(v), v.floor() as i64, "floor {}", at());
            assert_eq!(ceil_i64(v), v.ceil() as i64, "ceil {}", at());
        }
    }
}
