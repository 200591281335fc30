//! `ftrnav pretrain --oed`: the orthogonal-array study of §4.4 (Tables 4–5).

use std::process::ExitCode;

use anyhow::{Result, bail};
use ftrnav_data::{Dataset, Sequence, Split};
use ftrnav_lstm::{Arch, FastPlanner, Metrics, TrainConfig, train};
use ftrnav_oed::{BATCH, EPOCHS, Fit, HIDDEN, L25, LR, StudyRun, StudySetup, study_csv, study_markdown};
use indicatif::{ProgressBar, ProgressStyle};

use crate::args::PretrainArgs;
use crate::output::{check_writable_dir, write_atomic};
use crate::success::success_rate;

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
        runs.push(train_run(args, &ds, (&train_set, &test_set), *levels, map.as_ref(), &bar)?);
        bar.set_position(k as u64 + 1);
    }
    bar.finish_and_clear();

    let setup = StudySetup {
        data: args.data.display().to_string(),
        sequences: (train_set.len(), test_set.len()),
        epoch_scale: args.epoch_scale,
        seed: args.seed,
        success: (args.success_pairs, args.success_map.clone()),
    };
    let (csv, md) = (study_csv(&runs), study_markdown(&setup, &runs));
    write_atomic(&args.out.join("oed.csv"), csv.as_bytes())?;
    write_atomic(&args.out.join("oed.md"), md.as_bytes())?;
    #[allow(clippy::print_stdout)]
    {
        print!("{md}");
        println!("\nwrote {} and {}", args.out.join("oed.md").display(), args.out.join("oed.csv").display());
    }
    Ok(ExitCode::SUCCESS)
}

/// One run of the study: trains at the factor levels `levels`, then (with
/// a success map) measures the planner's success rate.
fn train_run(
    args: &PretrainArgs,
    ds: &Dataset,
    (train_set, test_set): (&[Sequence], &[Sequence]),
    levels: [usize; 4],
    map: Option<&ftrnav_map::Map>,
    bar: &ProgressBar,
) -> Result<StudyRun> {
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
    let out = train(&config, train_set, test_set, &mut |r| {
        bar.set_message(format!("{hidden} epoch {}/{} loss {:.5}", r.epoch, r.epochs, r.loss));
    })?;
    let success = match map {
        Some(m) => {
            let model = &out.model;
            success_rate(m, args.success_pairs, || Box::new(FastPlanner::new(model, "lstm")))?.rate()
        }
        None => f64::NAN,
    };
    let fit = |m: &Metrics| Fit { r2: m.r2, rmse: m.rmse, loss: m.loss };
    Ok(StudyRun {
        lr: config.learning_rate,
        batch: config.batch_size,
        epochs,
        hidden,
        train: fit(&out.train),
        test: fit(&out.test),
        success,
    })
}
