//! The learning curve (Figs. 16–17): one point per iteration.

use serde::{Deserialize, Serialize};

use ftrnav_world::SuccessStats;

/// One iteration of the learning curve. Iteration 0 is the starting
/// model (LSTM_FT), measured before any refinement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Iteration, from 1 (0: the starting model).
    pub iteration: usize,
    /// Round, from 1 (0 for iteration 0).
    pub round: usize,
    /// Exploration factor e of the iteration's rollouts (none for 0).
    pub exploration: Option<f64>,
    /// Success test of the model after the iteration.
    pub success: SuccessStats,
    /// Rollouts run on the learning maps.
    pub rollouts: usize,
    /// Sequences fine-tuned on (after mirroring).
    pub sequences: usize,
    /// Pairs that gave at least one reachable path.
    pub pairs_with_paths: usize,
    /// Training loss (MSE, rad²) of the fine-tuned model on its sequences.
    pub train_loss: Option<f64>,
    /// Wall-clock seconds the iteration took (not part of any result).
    pub wall_s: f64,
    /// SHA-256 of the model's weights after the iteration.
    pub model_digest: String,
}

/// The CSV header of [`to_csv`].
pub const CSV_HEADER: &str = "iteration,round,exploration,success_rate,mean_path_length,rollouts,sequences,wall_s,\
reached,total,pairs_with_paths,train_loss,model_digest";

/// The curve as CSV: [`CSV_HEADER`], then one row per point; an absent
/// value is an empty field. Success rate as a fraction, lengths in m,
/// wall time in s.
pub fn to_csv(curve: &[CurvePoint]) -> String {
    let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    for p in curve {
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{:.3},{},{},{},{},{}\n",
            p.iteration,
            p.round,
            opt(p.exploration),
            p.success.rate(),
            opt(p.success.mean_path_length),
            p.rollouts,
            p.sequences,
            p.wall_s,
            p.success.reached,
            p.success.total,
            p.pairs_with_paths,
            opt(p.train_loss),
            p.model_digest,
        ));
    }
    out
}

/// The curve as a markdown table, one row per point; `best` (an
/// iteration) is marked `← best`.
pub fn to_markdown(curve: &[CurvePoint], best: Option<usize>) -> String {
    let mut out = String::from(
        "| iter | round |   e | success | mean path (m) | rollouts | seqs | wall (s) |\n\
         |-----:|------:|----:|--------:|--------------:|---------:|-----:|---------:|\n",
    );
    for p in curve {
        out.push_str(&format!(
            "| {:>4} | {:>5} | {} | {:>6.0} % | {} | {:>8} | {:>4} | {:>8.1} |{}\n",
            p.iteration,
            p.round,
            p.exploration.map_or("  -".to_string(), |e| format!("{e:.1}")),
            100.0 * p.success.rate(),
            p.success.mean_path_length.map_or(format!("{:>13}", "-"), |l| format!("{l:>13.2}")),
            p.rollouts,
            p.sequences,
            p.wall_s,
            if Some(p.iteration) == best { " ← best" } else { "" }
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_has_one_row_per_point_and_empty_fields_for_none() {
        let p = CurvePoint {
            iteration: 0,
            round: 0,
            exploration: None,
            success: SuccessStats { reached: 9, total: 10, mean_path_length: Some(20.5) },
            rollouts: 0,
            sequences: 0,
            pairs_with_paths: 0,
            train_loss: None,
            wall_s: 1.23456,
            model_digest: "ab".into(),
        };
        let csv = to_csv(&[p]);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 2);
        assert_eq!(lines[1], "0,0,,0.9,20.5,0,0,1.235,9,10,0,,ab");
        assert_eq!(lines[0].split(',').count(), lines[1].split(',').count());
    }

    #[test]
    fn the_markdown_table_marks_the_best_iteration() {
        let point = |iteration: usize, reached: usize| CurvePoint {
            iteration,
            round: iteration,
            exploration: (iteration > 0).then_some(0.5),
            success: SuccessStats { reached, total: 10, mean_path_length: (reached > 0).then_some(30.0) },
            rollouts: 100,
            sequences: 20,
            pairs_with_paths: 5,
            train_loss: None,
            wall_s: 2.0,
            model_digest: "d".into(),
        };
        let md = to_markdown(&[point(0, 0), point(1, 7)], Some(1));
        let rows: Vec<&str> = md.lines().collect();
        assert_eq!(rows.len(), 4, "{md}");
        assert!(rows[2].contains("   0 % |             - |") && !rows[2].ends_with("best"), "{md}");
        assert!(rows[3].contains("| 0.5 |") && rows[3].contains("70 %") && rows[3].ends_with("← best"), "{md}");
    }
}
