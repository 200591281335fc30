//! The paper's L25 study of the LSTM's training settings (Tables 4–5): its
//! factor levels, one row per run, and the CSV and markdown reports
//! (`ftrnav pretrain --oed` trains; this module lays the results out).

use std::fmt::Write as _;

use serde::Serialize;

use crate::{L25, anova};

/// Learning rates, in Table 4's level order.
pub const LR: [f64; 5] = [0.1, 0.05, 0.01, 0.005, 0.001];
/// Batch sizes.
pub const BATCH: [usize; 5] = [10, 20, 50, 100, 150];
/// Training epochs (before `--epoch-scale`).
pub const EPOCHS: [usize; 5] = [200, 300, 400, 500, 600];
/// Hidden layers, as the paper writes them.
pub const HIDDEN: [&str; 5] = ["L128", "L150", "L100F50", "L128F64", "L100L50"];

/// The training settings of run `k` (0-based, [`L25`] order) of the
/// study, with its epochs multiplied by `epoch_scale` (rounded, at least 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunSettings {
    /// Learning rate.
    pub lr: f64,
    /// Batch size.
    pub batch: usize,
    /// Epochs (scaled).
    pub epochs: usize,
    /// Hidden layers, as the paper writes them.
    pub hidden: &'static str,
}

impl RunSettings {
    /// Run `k` of [`L25`] at `epoch_scale`; `None` past the 25th run.
    pub fn of_run(k: usize, epoch_scale: f64) -> Option<RunSettings> {
        let levels = L25.get(k)?;
        Some(RunSettings {
            lr: LR[levels[0]],
            batch: BATCH[levels[1]],
            epochs: ((EPOCHS[levels[2]] as f64 * epoch_scale).round() as usize).max(1),
            hidden: HIDDEN[levels[3]],
        })
    }
}

/// Fit of one trained network on one split.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// Coefficient of determination.
    pub r2: f64,
    /// Root-mean-square error.
    pub rmse: f64,
    /// Training loss.
    pub loss: f64,
}

/// One of the 25 runs, in [`L25`] order.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyRun {
    /// Learning rate.
    pub lr: f64,
    /// Batch size.
    pub batch: usize,
    /// Epochs trained.
    pub epochs: usize,
    /// Hidden layers.
    pub hidden: &'static str,
    /// Fit on the training split.
    pub train: Fit,
    /// Fit on the test split.
    pub test: Fit,
    /// Success rate of the trained planner (`NaN` when not measured).
    pub success: f64,
}

impl StudyRun {
    /// Train R², RMSE, loss, then the same on the test split.
    fn fits(&self) -> [f64; 6] {
        let (a, b) = (self.train, self.test);
        [a.r2, a.rmse, a.loss, b.r2, b.rmse, b.loss]
    }
}

/// What the report's first line says the study ran on.
#[derive(Debug, Clone, PartialEq)]
pub struct StudySetup {
    /// The dataset file, as given.
    pub data: String,
    /// Training and test sequences.
    pub sequences: (usize, usize),
    /// The factor the epochs were scaled by.
    pub epoch_scale: f64,
    /// The training seed.
    pub seed: u64,
    /// Pairs of the success test, and its map.
    pub success: (usize, String),
}

/// The runs as CSV, one line per run, with a header.
pub fn study_csv(runs: &[StudyRun]) -> String {
    let mut csv = String::from(
        "no,lr,batch,epochs,hidden,train_r2,train_rmse,train_loss,test_r2,test_rmse,test_loss,success_rate\n",
    );
    for (i, r) in runs.iter().enumerate() {
        let fits = r.fits().map(|v| format!("{v:.6}")).join(",");
        let _ = writeln!(csv, "{},{},{},{},{},{fits},{:.4}", i + 1, r.lr, r.batch, r.epochs, r.hidden, r.success);
    }
    csv
}

/// The runs in Table 4's layout, then the ANOVA of the success rate and
/// of the test R² in Table 5's ([`anova`], with the paper's F beside ours).
pub fn study_markdown(setup: &StudySetup, runs: &[StudyRun]) -> String {
    let mut md = format!(
        "# Orthogonal experimental design (L25(5^4))\n\nData: `{}` ({} train / {} test sequences); epochs × {}; seed {}; \
         success rate on {} pairs of `{}`.\n\n## Runs (Table 4 layout)\n\n\
         | No. | LR | BS | TT | HL | train R² | train RMSE | train loss | test R² | test RMSE | test loss | success |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
        setup.data,
        setup.sequences.0,
        setup.sequences.1,
        setup.epoch_scale,
        setup.seed,
        setup.success.0,
        setup.success.1
    );
    for (i, r) in runs.iter().enumerate() {
        // R² and RMSE to 4 decimals, losses to 5, as Table 4 prints them.
        let fits: Vec<String> =
            r.fits().iter().zip([4, 4, 5, 4, 4, 5]).map(|(v, d)| format!("{v:.d$}", d = d)).collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {:.0} % |",
            i + 1,
            r.lr,
            r.batch,
            r.epochs,
            r.hidden,
            fits.join(" | "),
            100.0 * r.success
        );
    }
    let responses: [(&str, Vec<f64>); 2] = [
        ("success rate", runs.iter().map(|r| r.success).collect()),
        ("test R²", runs.iter().map(|r| r.test.r2).collect()),
    ];
    for (name, y) in &responses {
        let _ = writeln!(md, "\n## ANOVA of the {name} (Table 5 layout)\n");
        let Some(t) = (y.len() == L25.len()).then(|| anova(y, 0.05)).flatten() else {
            let _ = writeln!(md, "Not computed: some runs gave no finite {name}.");
            continue;
        };
        let _ = writeln!(md, "| Source | SS | df | F | F₀.₀₅ | F (paper's form) | F₀.₀₅(4, 16) | best level |");
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
        let names = ["LR", "BS", "TT", "HL"];
        for (k, row) in t.rows.iter().enumerate() {
            let best = row.level_means.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).map_or(0, |b| b.0);
            let best = match k {
                0 => LR[best].to_string(),
                1 => BATCH[best].to_string(),
                2 => EPOCHS[best].to_string(),
                _ => HIDDEN[best].to_string(),
            };
            let (pf, pcrit) = t.paper_f(k);
            let _ = writeln!(
                md,
                "| {} | {:.4} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {} |",
                names[k], row.ss, row.df, row.f, row.f_critical, pf, pcrit, best
            );
        }
        let _ = writeln!(md, "| Error | {:.4} | {} | | | | | |", t.ss_error, t.df_error);
        let _ = writeln!(md, "| Total | {:.4} | 24 | | | | | |", t.ss_total);
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    fn runs(success: impl Fn(usize) -> f64) -> Vec<StudyRun> {
        L25.iter()
            .enumerate()
            .map(|(k, l)| StudyRun {
                lr: LR[l[0]],
                batch: BATCH[l[1]],
                epochs: EPOCHS[l[2]],
                hidden: HIDDEN[l[3]],
                train: Fit { r2: 0.9, rmse: 0.1, loss: 0.01 },
                test: Fit { r2: 0.8 + 0.01 * l[3] as f64, rmse: 0.2, loss: 0.04 },
                success: success(k),
            })
            .collect()
    }

    fn setup() -> StudySetup {
        StudySetup {
            data: "fl.mcap".into(),
            sequences: (300, 30),
            epoch_scale: 1.0,
            seed: 0,
            success: (100, "fig10".into()),
        }
    }

    #[test]
    fn the_report_lays_out_every_run_and_both_anovas() {
        // Success driven by the learning rate alone: LR must come out best
        // at its highest-success level.
        let r = runs(|k| 1.0 - 0.1 * L25[k][0] as f64);
        let md = study_markdown(&setup(), &r);
        assert_eq!(md.matches("\n| ").count(), 1 + 25 + 2 * (1 + 4 + 2), "{md}");
        assert!(
            md.contains("| LR | ") && md.lines().any(|l| l.starts_with("| LR |") && l.ends_with("| 0.1 |")),
            "{md}"
        );
        assert!(md.lines().any(|l| l.starts_with("| HL |") && l.ends_with("| L100L50 |")), "{md}");
        let csv = study_csv(&r);
        assert_eq!(csv.lines().count(), 26);
        assert!(csv.lines().nth(1).is_some_and(|l| l.starts_with("1,0.1,10,200,L128,")), "{csv}");
    }

    #[test]
    fn a_response_without_numbers_is_not_analysed() {
        let md = study_markdown(&setup(), &runs(|_| f64::NAN));
        assert!(md.contains("Not computed: some runs gave no finite success rate."), "{md}");
        assert!(md.contains("## ANOVA of the test R²"));
    }
}
