//! `ftrnav pretrain`: fit the LSTM planner to the FL dataset → LSTM_FT.

use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use ftrnav_data::{Dataset, Split};
use ftrnav_lstm::{Arch, Pretrained, SuccessTest, TrainConfig, pretrain};
use indicatif::{ProgressBar, ProgressStyle};

use crate::args::PretrainArgs;

/// Trains, saves the model and prints the Table 7-style report.
pub fn run(args: PretrainArgs) -> Result<ExitCode> {
    if args.oed {
        return crate::commands::oed::run(&args);
    }
    let arch: Arch = args.hidden.parse().with_context(|| format!("--hidden {}", args.hidden))?;
    if args.epochs == 0 {
        bail!("--epochs must be at least 1");
    }
    let ds = Dataset::read_mcap(&args.data)?;
    if ds.split(Split::Train).next().is_none() {
        bail!("{}: the dataset has no training sequences", args.data.display());
    }
    guard_splits(&args, &ds)?;
    let mut config = TrainConfig {
        learning_rate: args.lr,
        batch_size: args.batch,
        epochs: args.epochs,
        seed: args.seed,
        ..TrainConfig::default()
    };
    config.model.arch = arch;
    crate::output::check_writable_dir(&args.out)?;
    let map = if args.success_pairs == 0 { None } else { Some(ftrnav_map::load_named(&args.success_map, None)?) };

    let bar = ProgressBar::new(args.epochs as u64);
    bar.set_style(
        ProgressStyle::with_template("pretrain [{bar:40}] epoch {pos}/{len} {msg} ({elapsed}, eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let success = map.as_ref().map(|map| SuccessTest { map, pairs: args.success_pairs });
    let Pretrained { outcome: out, success, sequences } = pretrain(&ds, &config, success, &mut |r| {
        bar.set_position(r.epoch as u64);
        bar.set_message(format!("loss {:.5} rmse {:.4}", r.loss, r.rmse));
    })?;
    bar.finish_and_clear();
    out.model.save(&args.out)?;
    let success = map.as_ref().zip(success).map(|(m, s)| (m.name.clone(), s));
    let last = out.history.last().map(|h| h.elapsed_s).unwrap_or_default();
    let mut lines = vec![
        format!("model       {} ({}, {} parameters)", args.out.display(), args.hidden, out.model.parameter_count()),
        format!("data        {} ({} train / {} test sequences)", args.data.display(), sequences.0, sequences.1),
        format!(
            "training    {} epochs, lr {}, batch {}, seed {} in {:.1} s",
            args.epochs, args.lr, args.batch, args.seed, last
        ),
        String::new(),
        "| set   |     R² |   RMSE |     Loss |".into(),
        "|-------|--------|--------|----------|".into(),
        format!("| train | {:.4} | {:.4} | {:.6} |", out.train.r2, out.train.rmse, out.train.loss),
        format!("| test  | {:.4} | {:.4} | {:.6} |", out.test.r2, out.test.rmse, out.test.loss),
    ];
    if let Some((map, stats)) = &success {
        let path = stats.mean_path_length.map_or("none reached".into(), |m| format!("{m:.2} m"));
        lines.push(String::new());
        lines.push(format!(
            "success     {}/{} = {:.0} % on {map} (seeded pairs, like Table 6's last column); \
             mean path of the successful ones {path}",
            stats.reached,
            stats.total,
            100.0 * stats.rate()
        ));
    }
    lines.push(format!("digest      {}", out.model.digest()));
    #[allow(clippy::print_stdout)]
    for l in lines {
        println!("{l}");
    }
    Ok(ExitCode::SUCCESS)
}

/// Refuses a dataset whose training sequences come from test maps, and a
/// test map as the success test (model selection), unless
/// `--allow-test-maps`.
pub fn guard_splits(args: &PretrainArgs, ds: &Dataset) -> Result<()> {
    let mut names: Vec<String> = ds.split(Split::Train).map(|s| s.meta.map.clone()).collect();
    names.sort();
    names.dedup();
    if args.success_pairs > 0 {
        names.push(args.success_map.clone());
    }
    crate::maps::guard_learning(&[], &names, "pretrain", args.allow_test_maps)
        .with_context(|| format!("{} (its training sequences) or --success-map", args.data.display()))
}
