//! `ftrnav pretrain --oed`: the orthogonal-array study of §4.4 (Tables 4–5).

use std::fmt::Write as _;
use std::process::ExitCode;

use anyhow::{Result, bail};
use ftrnav_data::{Dataset, Sequence, Split};
use ftrnav_lstm::{Arch, FastPlanner, Metrics, TrainConfig, train};
use ftrnav_oed::{L25, anova};
use indicatif::{ProgressBar, ProgressStyle};

use crate::args::PretrainArgs;
use crate::output::{check_writable_dir, write_atomic};
use crate::success::success_rate;

/// The paper's factor levels, in Table 4's order.
const LR: [f64; 5] = [0.1, 0.05, 0.01, 0.005, 0.001];
const BATCH: [usize; 5] = [10, 20, 50, 100, 150];
const EPOCHS: [usize; 5] = [200, 300, 400, 500, 600];
const HIDDEN: [&str; 5] = ["L128", "L150", "L100F50", "L128F64", "L100L50"];

struct Run {
    lr: f64,
    batch: usize,
    epochs: usize,
    hidden: &'static str,
    train: Metrics,
    test: Metrics,
    success: f64,
}

/// Runs the 25 trainings, then writes the Table 4 and Table 5 layouts.
pub fn run(args: &PretrainArgs) -> Result<ExitCode> {
    if !(args.epoch_scale.is_finite() && args.epoch_scale > 0.0) {
        bail!("--epoch-scale must be a number > 0");
    }
    let ds = Dataset::read_mcap(&args.data)?;
    crate::commands::pretrain::guard_splits(args, &ds)?;
    let train_set: Vec<Sequence> = ds.split(Split::Train).cloned().collect();
    let test_set: Vec<Sequence> = ds.split(Split::Test).cloned().collect();
    if train_set.is_empty() {
        bail!("{}: the dataset has no training sequences", args.data.display());
    }
    check_writable_dir(&args.out)?;
    let map = if args.success_pairs > 0 { Some(ftrnav_map::load_named(&args.success_map, None)?) } else { None };
    let bar = ProgressBar::new(L25.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("oed [{bar:30}] run {pos}/{len} {msg} ({elapsed}, eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let mut runs = Vec::with_capacity(L25.len());
    for (k, levels) in L25.iter().enumerate() {
        let epochs = ((EPOCHS[levels[2]] as f64 * args.epoch_scale).round() as usize).max(1);
        let hidden = HIDDEN[levels[3]];
        let mut config = TrainConfig {
            learning_rate: LR[levels[0]],
            batch_size: BATCH[levels[1]],
            epochs,
            seed: args.seed,
            dataset_digest: ds.digest(),
            ..TrainConfig::default()
        };
        config.model.arch = hidden.parse::<Arch>()?;
        bar.set_message(format!("lr {} batch {} epochs {epochs} {hidden}", config.learning_rate, config.batch_size));
        let out = train(&config, &train_set, &test_set, &mut |r| {
            bar.set_message(format!("{hidden} epoch {}/{} loss {:.5}", r.epoch, r.epochs, r.loss));
        })?;
        let success = match &map {
            Some(m) => {
                let model = &out.model;
                let rep = success_rate(m, args.success_pairs, |_| Box::new(FastPlanner::new(model, "lstm")))?;
                rep.reached as f64 / rep.total.max(1) as f64
            }
            None => f64::NAN,
        };
        runs.push(Run {
            lr: config.learning_rate,
            batch: config.batch_size,
            epochs,
            hidden,
            train: out.train,
            test: out.test,
            success,
        });
        bar.set_position(k as u64 + 1);
    }
    bar.finish_and_clear();

    let mut csv = String::from(
        "no,lr,batch,epochs,hidden,train_r2,train_rmse,train_loss,test_r2,test_rmse,test_loss,success_rate\n",
    );
    let mut md = format!(
        "# Orthogonal experimental design (L25(5^4))\n\nData: `{}` ({} train / {} test sequences); epochs × {}; seed {}; \
         success rate on {} pairs of `{}`.\n\n## Runs (Table 4 layout)\n\n\
         | No. | LR | BS | TT | HL | train R² | train RMSE | train loss | test R² | test RMSE | test loss | success |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
        args.data.display(),
        train_set.len(),
        test_set.len(),
        args.epoch_scale,
        args.seed,
        args.success_pairs,
        args.success_map
    );
    for (i, r) in runs.iter().enumerate() {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.4}",
            i + 1,
            r.lr,
            r.batch,
            r.epochs,
            r.hidden,
            r.train.r2,
            r.train.rmse,
            r.train.loss,
            r.test.r2,
            r.test.rmse,
            r.test.loss,
            r.success
        );
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {:.4} | {:.4} | {:.5} | {:.4} | {:.4} | {:.5} | {:.0} % |",
            i + 1,
            r.lr,
            r.batch,
            r.epochs,
            r.hidden,
            r.train.r2,
            r.train.rmse,
            r.train.loss,
            r.test.r2,
            r.test.rmse,
            r.test.loss,
            100.0 * r.success
        );
    }
    let responses: [(&str, Vec<f64>); 2] = [
        ("success rate", runs.iter().map(|r| r.success).collect()),
        ("test R²", runs.iter().map(|r| r.test.r2).collect()),
    ];
    for (name, y) in &responses {
        let _ = writeln!(md, "\n## ANOVA of the {name} (Table 5 layout)\n");
        match anova(y, 0.05) {
            None => {
                let _ = writeln!(md, "Not computed: some runs gave no finite {name}.");
            }
            Some(t) => {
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
        }
    }
    write_atomic(&args.out.join("oed.csv"), csv.as_bytes())?;
    write_atomic(&args.out.join("oed.md"), md.as_bytes())?;
    #[allow(clippy::print_stdout)]
    {
        print!("{md}");
        println!("\nwrote {} and {}", args.out.join("oed.md").display(), args.out.join("oed.csv").display());
    }
    Ok(ExitCode::SUCCESS)
}
