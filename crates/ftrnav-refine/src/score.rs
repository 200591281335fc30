//! The reward of §5.3, eq. (15): `r = 0.5·r_path + 0.5·r_step`.

/// Min-max normalisation of `values` to `[0, 1]`; a constant column (or a
/// single value) normalises to 0.
pub fn min_max(values: &[f64]) -> Vec<f64> {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = hi - lo;
    values.iter().map(|v| if span > 0.0 { (v - lo) / span } else { 0.0 }).collect()
}

/// Eq. (15) for a pair's successful paths, given as `(length m, steps)`:
/// `r_path` and `r_step` are the min-max normalised lengths and step counts
/// over these paths, and `r = 0.5·r_path + 0.5·r_step` (lower is better).
pub fn rewards(paths: &[(f64, usize)]) -> Vec<f64> {
    let lengths: Vec<f64> = paths.iter().map(|p| p.0).collect();
    let steps: Vec<f64> = paths.iter().map(|p| p.1 as f64).collect();
    min_max(&lengths).iter().zip(min_max(&steps)).map(|(rp, rs)| 0.5 * rp + 0.5 * rs).collect()
}

/// The index of the path with the minimum eq. (15) reward (the first on a
/// tie), or `None` for no paths.
pub fn best_path(paths: &[(f64, usize)]) -> Option<usize> {
    let r = rewards(paths);
    let mut best: Option<usize> = None;
    for (i, &v) in r.iter().enumerate() {
        if best.is_none_or(|b| v < r[b]) {
            best = Some(i);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_columns_normalise_to_zero() {
        assert_eq!(min_max(&[3.0, 3.0, 3.0]), vec![0.0, 0.0, 0.0]);
        assert_eq!(min_max(&[7.0]), vec![0.0]);
        assert_eq!(min_max(&[1.0, 3.0, 2.0]), vec![0.0, 1.0, 0.5]);
        assert!(min_max(&[]).is_empty());
    }

    #[test]
    fn eq_15_picks_the_right_path_on_a_hand_made_set() {
        // lengths 30..40 m, steps 50..70:
        //   0: (40, 50) → r_path 1,   r_step 0    → 0.5
        //   1: (30, 70) → 0,          1           → 0.5
        //   2: (32, 56) → 0.2,        0.3         → 0.25   ← best
        //   3: (35, 55) → 0.5,        0.25        → 0.375
        //   4: (31, 60) → 0.1,        0.5         → 0.3
        let paths = [(40.0, 50), (30.0, 70), (32.0, 56), (35.0, 55), (31.0, 60)];
        let r = rewards(&paths);
        let want = [0.5, 0.5, 0.25, 0.375, 0.3];
        for (a, b) in r.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{r:?}");
        }
        assert_eq!(best_path(&paths), Some(2));
        // Neither the shortest (1) nor the fewest steps (0) alone wins.
        // Ties go to the first: 0 and 1 tie at 0.5 and 0 comes first.
        assert_eq!(best_path(&paths[..2]), Some(0));
        // Equal step counts: only the length matters.
        assert_eq!(best_path(&[(12.0, 40), (11.5, 40), (13.0, 40)]), Some(1));
        // One path, or none.
        assert_eq!(best_path(&[(9.0, 20)]), Some(0));
        assert_eq!(best_path(&[]), None);
    }
}
