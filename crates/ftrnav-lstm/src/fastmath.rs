//! Branch-free tanh and sigmoid for f32, used by both the training cell
//! and the inference kernel so a model runs with the very activation it was
//! trained with.
//!
//! `tanh` is the rational approximation Eigen and XLA use
//! (`generic_fast_tanh_float`): the input is clamped to ±7.905311 (where
//! f32 `tanh` is already 1 − 2⁻²³) and `tanh(x) ≈ x·P(x²)/Q(x²)` with a
//! degree-6 numerator polynomial in x² and a degree-3 denominator. Measured
//! over a dense grid against f64 `tanh` (test `tanh_error_bound`), the
//! absolute error is at most 3.95e-7 (about 7 ulp near ±1), bounded by
//! [`TANH_MAX_ABS_ERR`] = 5e-7. The sigmoid is `σ(x) = ½ + ½·tanh(x/2)`:
//! measured error 2.27e-7, bounded by [`SIGMOID_MAX_ABS_ERR`] = 2.5e-7.
//! Both are odd/symmetric exactly and monotone up to rounding (dips of at
//! most 4.2e-7 near saturation). There is no branch (the clamp is
//! `min`/`max`), so loops over slices vectorise.

// Eigen's published coefficients are kept digit for digit, so they can be
// checked against the source; the compiler rounds them to f32.
#![allow(clippy::excessive_precision)]

/// Bound on `|tanh(x) − tanh_f64(x)|` for every finite f32 `x`.
pub const TANH_MAX_ABS_ERR: f32 = 5.0e-7;
/// Bound on `|sigmoid(x) − σ_f64(x)|` for every finite f32 `x`.
pub const SIGMOID_MAX_ABS_ERR: f32 = 2.5e-7;

const CLAMP: f32 = 7.905_311;
const A1: f32 = 4.893_524_558_917_86e-3;
const A3: f32 = 6.372_619_288_754_36e-4;
const A5: f32 = 1.485_722_357_179_79e-5;
const A7: f32 = 5.122_297_090_371_14e-8;
const A9: f32 = -8.604_671_522_137_35e-11;
const A11: f32 = 2.000_187_904_824_77e-13;
const A13: f32 = -2.760_768_477_423_55e-16;
const B0: f32 = 4.893_525_185_543_85e-3;
const B2: f32 = 2.268_434_632_439e-3;
const B4: f32 = 1.185_347_056_866_54e-4;
const B6: f32 = 1.198_258_394_667_02e-6;

/// Fast hyperbolic tangent (see the module docs for the error bound).
/// NaN in gives NaN out.
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    let x = x.clamp(-CLAMP, CLAMP);
    let x2 = x * x;
    let mut p = x2 * A13 + A11;
    p = x2 * p + A9;
    p = x2 * p + A7;
    p = x2 * p + A5;
    p = x2 * p + A3;
    p = x2 * p + A1;
    let p = x * p;
    let mut q = x2 * B6 + B4;
    q = x2 * q + B2;
    q = x2 * q + B0;
    p / q
}

/// Fast logistic sigmoid `1 / (1 + e^−x)`, as `½ + ½·tanh(x/2)`.
#[inline(always)]
pub fn sigmoid(x: f32) -> f32 {
    0.5 + 0.5 * tanh(0.5 * x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> impl Iterator<Item = f32> {
        // Dense near 0 (where the relative behaviour matters) and out to
        // well past the clamp.
        (-2_000_000..=2_000_000).map(|i| i as f32 * 1.0e-5).chain((-20_000..=20_000).map(|i| i as f32 * 1.0e-3))
    }

    #[test]
    fn tanh_error_bound() {
        let worst = grid().map(|x| (f64::from(tanh(x)) - f64::from(x).tanh()).abs()).fold(0.0, f64::max);
        assert!(worst < f64::from(TANH_MAX_ABS_ERR), "max |err| = {worst:e}");
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(1e30), tanh(CLAMP));
        assert!(tanh(f32::NAN).is_nan());
        // Odd symmetry holds exactly.
        for x in [0.1f32, 0.7, 2.5, 6.0] {
            assert_eq!(tanh(-x), -tanh(x));
        }
    }

    #[test]
    fn sigmoid_error_bound() {
        let worst =
            grid().map(|x| (f64::from(sigmoid(x)) - 1.0 / (1.0 + (-f64::from(x)).exp())).abs()).fold(0.0, f64::max);
        assert!(worst < f64::from(SIGMOID_MAX_ABS_ERR), "max |err| = {worst:e}");
        assert!((0.0..=1.0).contains(&sigmoid(-1e30)) && (0.0..=1.0).contains(&sigmoid(1e30)));
    }

    #[test]
    fn tanh_is_monotone_up_to_rounding() {
        let mut last = -2.0f32;
        for i in -100_000..=100_000 {
            let y = tanh(i as f32 * 1e-4);
            assert!(y >= last - 5e-7, "dips by {} at {}", last - y, i as f32 * 1e-4);
            last = y;
        }
    }
}
