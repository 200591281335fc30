//! Orthogonal experimental design (paper §4.4, Tables 4–5).
//!
//! [`L25`] is the L25(5⁴) orthogonal array the paper uses for its four
//! factors at five levels each (learning rate, batch size, training
//! epochs, hidden layers): row `5·i + j` sets the factors to levels
//! `(i, j, (i + j) mod 5, (2i + j) mod 5)`, which is exactly the order of
//! the paper's Table 4. Every pair of columns holds each of the 25 level
//! combinations once, so each factor's effect is estimated from 5 runs per
//! level with the others balanced.
//!
//! [`anova`] computes the analysis of variance of one response over the
//! 25 runs: per factor the sum of squares `SS = 5 Σ_levels (ȳ_level − ȳ)²`
//! with 4 degrees of freedom, the residual `SS_e = SS_total − Σ SS` with
//! 24 − 16 = 8 degrees of freedom as the error term, `F = (SS/4)/(SS_e/8)`
//! and the critical value `F₀.₀₅(4, 8)`. (The paper's Table 5 instead
//! divides by the sum of the four factors' SS over their 16 degrees of
//! freedom — its "Total 1.62, 16" row — hence its F₀.₀₅ = 3.01 =
//! F₀.₀₅(4, 16); [`AnovaTable::paper_f`] gives that variant, and the tests
//! reproduce Table 5 from Table 4's success rates with it.)
//!
//! [`study_markdown`] and [`study_csv`] lay out the paper's own study of
//! the LSTM's training settings (factor levels [`LR`], [`BATCH`],
//! [`EPOCHS`], [`HIDDEN`]) as Tables 4 and 5 do.
//!
//! ```
//! use ftrnav_oed::{L25, anova};
//! // A response driven by factor 0 only.
//! let y: Vec<f64> = L25.iter().map(|row| row[0] as f64 + 0.01 * row[3] as f64).collect();
//! let t = anova(&y, 0.05).unwrap();
//! assert!(t.rows[0].f > t.rows[0].f_critical);
//! assert!(t.rows[1].ss < 1e-9);
//! ```

mod study;

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, FisherSnedecor};
pub use study::{BATCH, EPOCHS, Fit, HIDDEN, LR, RunSettings, StudyRun, StudySetup, study_csv, study_markdown};

/// Number of factors.
pub const FACTORS: usize = 4;
/// Number of levels per factor.
pub const LEVELS: usize = 5;

/// The L25(5⁴) array: 25 runs × 4 factor levels (0-based), in the paper's
/// Table 4 order.
pub const L25: [[usize; FACTORS]; 25] = {
    let mut a = [[0; FACTORS]; 25];
    let mut i = 0;
    while i < 5 {
        let mut j = 0;
        while j < 5 {
            a[5 * i + j] = [i, j, (i + j) % 5, (2 * i + j) % 5];
            j += 1;
        }
        i += 1;
    }
    a
};

/// One factor's line of the ANOVA table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnovaRow {
    /// Sum of squares.
    pub ss: f64,
    /// Degrees of freedom (4).
    pub df: usize,
    /// F statistic against the residual.
    pub f: f64,
    /// Critical F at the chosen significance.
    pub f_critical: f64,
    /// Mean response at each level.
    pub level_means: [f64; LEVELS],
}

/// Analysis of variance of one response over the 25 runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnovaTable {
    /// One row per factor, in array column order.
    pub rows: Vec<AnovaRow>,
    /// Residual sum of squares (error term).
    pub ss_error: f64,
    /// Residual degrees of freedom (8).
    pub df_error: usize,
    /// Total sum of squares about the mean.
    pub ss_total: f64,
    /// Significance level used for `f_critical`.
    pub alpha: f64,
}

impl AnovaTable {
    /// The paper's Table 5 variant of F: `(SS/4) / (Σ SS_factors / 16)`,
    /// with its critical value `F_α(4, 16)`.
    pub fn paper_f(&self, factor: usize) -> (f64, f64) {
        let ms_total = self.rows.iter().map(|r| r.ss).sum::<f64>() / 16.0;
        let f = self.rows[factor].ss / 4.0 / ms_total;
        (f, f_quantile(1.0 - self.alpha, 4.0, 16.0))
    }
}

fn f_quantile(p: f64, d1: f64, d2: f64) -> f64 {
    FisherSnedecor::new(d1, d2).map(|d| d.inverse_cdf(p)).unwrap_or(f64::NAN)
}

/// ANOVA of `y` (one response per row of [`L25`]) at significance `alpha`.
/// `None` unless there are exactly 25 finite responses.
pub fn anova(y: &[f64], alpha: f64) -> Option<AnovaTable> {
    if y.len() != L25.len() || y.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mean = y.iter().sum::<f64>() / 25.0;
    let ss_total: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
    let mut rows = Vec::with_capacity(FACTORS);
    for f in 0..FACTORS {
        let mut sums = [0.0; LEVELS];
        for (row, v) in L25.iter().zip(y) {
            sums[row[f]] += v;
        }
        let level_means = sums.map(|s| s / 5.0);
        let ss = 5.0 * level_means.iter().map(|m| (m - mean).powi(2)).sum::<f64>();
        rows.push(AnovaRow { ss, df: LEVELS - 1, f: 0.0, f_critical: 0.0, level_means });
    }
    let ss_error = (ss_total - rows.iter().map(|r| r.ss).sum::<f64>()).max(0.0);
    let df_error = 24 - FACTORS * (LEVELS - 1);
    let ms_error = ss_error / df_error as f64;
    let crit = f_quantile(1.0 - alpha, 4.0, df_error as f64);
    for r in &mut rows {
        r.f = if ms_error > 0.0 { r.ss / r.df as f64 / ms_error } else { f64::INFINITY };
        r.f_critical = crit;
    }
    Some(AnovaTable { rows, ss_error, df_error, ss_total, alpha })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn l25_is_orthogonal_and_matches_the_papers_order() {
        for a in 0..FACTORS {
            for b in a + 1..FACTORS {
                let mut seen = [[0; LEVELS]; LEVELS];
                for row in &L25 {
                    seen[row[a]][row[b]] += 1;
                }
                assert!(seen.iter().flatten().all(|&n| n == 1), "columns {a},{b}");
            }
        }
        // Table 4 rows 1, 6, 7, 11, 16, 25 (1-based) as level indices.
        assert_eq!(L25[0], [0, 0, 0, 0]);
        assert_eq!(L25[5], [1, 0, 1, 2]); // 0.05, 10, 300, L100F50
        assert_eq!(L25[6], [1, 1, 2, 3]); // 0.05, 20, 400, L128F64
        assert_eq!(L25[10], [2, 0, 2, 4]); // 0.01, 10, 400, L100L50
        assert_eq!(L25[15], [3, 0, 3, 1]); // 0.005, 10, 500, L150
        assert_eq!(L25[24], [4, 4, 3, 2]); // 0.001, 150, 500, L100F50
    }

    #[test]
    fn anova_separates_effects_and_sums_up() {
        // Additive effects on factors 0 and 2 plus a known residual pattern.
        let y: Vec<f64> = L25
            .iter()
            .enumerate()
            .map(|(k, r)| 2.0 * r[0] as f64 + 0.5 * r[2] as f64 + if k % 2 == 0 { 0.1 } else { -0.1 })
            .collect();
        let t = anova(&y, 0.05).unwrap();
        let sum: f64 = t.rows.iter().map(|r| r.ss).sum::<f64>() + t.ss_error;
        assert!((sum - t.ss_total).abs() < 1e-9);
        // SS of factor 0: 5 · Σ (2·(level − 2))² = 5 · 4 · 10 = 200.
        assert!((t.rows[0].ss - 200.0).abs() < 0.2, "{}", t.rows[0].ss);
        assert!(t.rows[0].f > t.rows[0].f_critical && t.rows[2].f > t.rows[2].f_critical);
        assert!(t.rows[1].f < t.rows[1].f_critical);
        // F_0.05(4, 8) = 3.8379; the paper's F_0.05(4, 16) = 3.0069.
        assert!((t.rows[0].f_critical - 3.8379).abs() < 1e-3);
        assert!((t.paper_f(0).1 - 3.0069).abs() < 1e-3);
        assert!(anova(&y[..24], 0.05).is_none());
    }

    /// The paper's Table 4 success rates give its Table 5 sums of squares
    /// (as fractions): LR 1.481, BS 0.017, TT 0.080, HL 0.045.
    #[test]
    fn reproduces_the_papers_table_5_from_table_4() {
        let success =
            [31, 25, 21, 9, 42, 33, 35, 47, 60, 28, 75, 63, 72, 75, 92, 80, 91, 76, 86, 97, 88, 78, 91, 82, 74];
        let y: Vec<f64> = success.iter().map(|&s| s as f64 / 100.0).collect();
        let t = anova(&y, 0.05).unwrap();
        let ss: Vec<f64> = t.rows.iter().map(|r| (r.ss * 1000.0).round() / 1000.0).collect();
        assert!((ss[0] - 1.481).abs() < 0.01, "{ss:?}");
        assert!(
            (ss[1] - 0.017).abs() < 0.002 && (ss[2] - 0.080).abs() < 0.002 && (ss[3] - 0.045).abs() < 0.002,
            "{ss:?}"
        );
        // F as printed in Table 5: LR 3.650, BS 0.042, TT 0.197, HL 0.111.
        for (k, want) in [3.650, 0.042, 0.197, 0.111].into_iter().enumerate() {
            assert!((t.paper_f(k).0 - want).abs() < 0.01, "factor {k}: {}", t.paper_f(k).0);
        }
    }
}
