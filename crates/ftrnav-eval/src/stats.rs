//! Uncertainty of the reported rates: Wilson intervals, exact paired tests
//! between controllers on the same tasks, and mean ± sd over training
//! seeds.
//!
//! - [`wilson`]: the Wilson score interval of a binomial proportion
//!   (Wilson 1927), which unlike the normal approximation stays inside
//!   [0, 1] and keeps its coverage near 0 % and 100 %. With 100 tasks a
//!   70 % success rate is 60–78 %.
//! - [`mcnemar_exact`]: McNemar's test in its exact form. Two controllers
//!   ran the same tasks; only the *discordant* tasks (one reached, the
//!   other did not) carry information, and under "no difference" each is
//!   equally likely to go either way, so the count `b` of one kind among
//!   `n = b + c` is Binomial(n, ½). The two-sided p-value is
//!   `min(1, 2·P(X ≤ min(b, c)))` (the binomial tail from `statrs`).
//! - [`mean_sd`]: the mean and the sample standard deviation (n − 1) of a
//!   metric over models trained from several seeds.
//!
//! ```
//! use ftrnav_eval::stats::{mcnemar_exact, wilson};
//!
//! let (lo, hi) = wilson(70, 100);
//! assert!((lo - 0.6041).abs() < 1e-3 && (hi - 0.7810).abs() < 1e-3);
//! assert_eq!(mcnemar_exact(0, 0), 1.0);            // no discordant task: no evidence
//! assert!((mcnemar_exact(1, 9) - 0.02148).abs() < 1e-4); // 9 of 10 one way
//! ```

use serde::{Deserialize, Serialize};
use statrs::distribution::{Binomial, DiscreteCDF};

/// The 97.5 % quantile of the standard normal: a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score 95 % interval `(lo, hi)` of `k` successes in `n`
/// trials; `(0, 1)` for `n = 0`.
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n, z) = (k.min(n) as f64, n as f64, Z95);
    let p = k / n;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// The two-sided exact McNemar p-value of `b` tasks where only the first
/// controller succeeded and `c` where only the second did.
pub fn mcnemar_exact(b: usize, c: usize) -> f64 {
    let n = b + c;
    if n == 0 {
        return 1.0;
    }
    // Binomial::new fails only for p outside [0, 1].
    let Ok(bin) = Binomial::new(0.5, n as u64) else {
        return 1.0;
    };
    (2.0 * bin.cdf(b.min(c) as u64)).min(1.0)
}

/// Mean and sample standard deviation (n − 1; 0 for a single value) of
/// `values`; `None` when empty.
pub fn mean_sd(values: &[f64]) -> Option<(f64, f64)> {
    if values.is_empty() {
        return None;
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let sd = if values.len() < 2 {
        0.0
    } else {
        (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    };
    Some((mean, sd))
}

/// An exact paired comparison of two controllers' successes on the same
/// tasks of one suite (an entry of the JSON's `paired` list).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairedTest {
    /// The suite.
    pub suite: String,
    /// The first controller.
    pub a: String,
    /// The second controller.
    pub b: String,
    /// Tasks both ran.
    pub tasks: usize,
    /// Tasks `a` reached.
    pub a_reached: usize,
    /// Tasks `b` reached.
    pub b_reached: usize,
    /// Tasks only `a` reached.
    pub only_a: usize,
    /// Tasks only `b` reached.
    pub only_b: usize,
    /// Two-sided exact McNemar p-value.
    pub p_value: f64,
}

impl PairedTest {
    /// The test of `a` against `b` from their per-task successes (same
    /// tasks, same order).
    pub fn new(suite: &str, a: &str, b: &str, a_ok: &[bool], b_ok: &[bool]) -> PairedTest {
        let pairs = a_ok.iter().zip(b_ok);
        let only_a = pairs.clone().filter(|(x, y)| **x && !**y).count();
        let only_b = pairs.filter(|(x, y)| !**x && **y).count();
        PairedTest {
            suite: suite.to_string(),
            a: a.to_string(),
            b: b.to_string(),
            tasks: a_ok.len().min(b_ok.len()),
            a_reached: a_ok.iter().filter(|x| **x).count(),
            b_reached: b_ok.iter().filter(|x| **x).count(),
            only_a,
            only_b,
            p_value: mcnemar_exact(only_a, only_b),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_published_values() {
        // Newcombe (1998), Table I: 81/263 → 0.2553–0.3662; 15/148 → 0.0624–0.1605.
        let (lo, hi) = wilson(81, 263);
        assert!((lo - 0.2553).abs() < 5e-4 && (hi - 0.3662).abs() < 5e-4, "{lo} {hi}");
        let (lo, hi) = wilson(15, 148);
        assert!((lo - 0.0624).abs() < 5e-4 && (hi - 0.1605).abs() < 5e-4, "{lo} {hi}");
        // The edges stay inside [0, 1] and are not degenerate.
        let (lo, hi) = wilson(0, 10);
        assert!(lo.abs() < 1e-12 && (hi - 0.2775).abs() < 5e-4, "{lo} {hi}");
        let (lo, hi) = wilson(10, 10);
        assert!((hi - 1.0).abs() < 1e-12 && (lo - 0.7225).abs() < 5e-4, "{lo} {hi}");
        assert_eq!(wilson(0, 0), (0.0, 1.0));
    }

    #[test]
    fn mcnemar_is_the_exact_binomial_tail() {
        // 2·Σ_{k≤2} C(12, k)/2¹² = 2·79/4096.
        assert!((mcnemar_exact(2, 10) - 2.0 * 79.0 / 4096.0).abs() < 1e-12);
        assert_eq!(mcnemar_exact(10, 2), mcnemar_exact(2, 10));
        assert_eq!(mcnemar_exact(5, 5), 1.0);
        assert!((mcnemar_exact(0, 6) - 2.0 / 64.0).abs() < 1e-12);
        // Larger samples: symmetric, and monotone in the imbalance.
        let ps: Vec<f64> = (0..=20).map(|b| mcnemar_exact(b, 40 - b)).collect();
        assert!(ps.windows(2).all(|w| w[0] < w[1]), "{ps:?}");
    }

    #[test]
    fn paired_test_counts_discordant_tasks() {
        let a = [true, true, false, true, false, true];
        let b = [true, false, false, false, true, false];
        let t = PairedTest::new("home", "x", "y", &a, &b);
        assert_eq!((t.tasks, t.a_reached, t.b_reached, t.only_a, t.only_b), (6, 4, 2, 3, 1));
        assert_eq!(t.p_value, mcnemar_exact(3, 1));
    }

    #[test]
    fn mean_and_sample_sd() {
        let (m, s) = mean_sd(&[0.7, 0.8, 0.9]).unwrap();
        assert!((m - 0.8).abs() < 1e-12 && (s - 0.1).abs() < 1e-12);
        assert_eq!(mean_sd(&[0.5]), Some((0.5, 0.0)));
        assert_eq!(mean_sd(&[]), None);
    }
}
