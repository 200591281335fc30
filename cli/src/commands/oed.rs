//! `ftrnav pretrain --oed`: the orthogonal-array study of §4.4 (Tables 4–5).

use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use ftrnav_data::{Dataset, Split};
use ftrnav_lstm::{Arch, Metrics, Pretrained, SuccessTest, TrainConfig, pretrain};
use ftrnav_oed::{Fit, L25, RunSettings, StudyRun, StudySetup, study_csv, study_markdown};
use indicatif::{ProgressBar, ProgressStyle};

use crate::args::PretrainArgs;
use crate::output::{check_writable_dir, write_atomic};

/// Runs the 25 trainings, then writes the Table 4 and Table 5 layouts.
pub fn run(args: &PretrainArgs) -> Result<ExitCode> {
    if !(args.epoch_scale.is_finite() && args.epoch_scale > 0.0) {
        bail!("--epoch-scale must be a number > 0");
    }
    let ds = Dataset::read_mcap(&args.data)?;
    crate::commands::pretrain::guard_splits(args, &ds)?;
    let sequences = (ds.split(Split::Train).count(), ds.split(Split::Test).count());
    if sequences.0 == 0 {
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
    for k in 0..L25.len() {
        runs.push(train_run(args, &ds, k, map.as_ref(), &bar)?);
        bar.set_position(k as u64 + 1);
    }
    bar.finish_and_clear();

    let setup = StudySetup {
        data: args.data.display().to_string(),
        sequences,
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

/// One run of the study: trains with run `k`'s settings, then (with a
/// success map) measures the planner's success rate.
fn train_run(
    args: &PretrainArgs,
    ds: &Dataset,
    k: usize,
    map: Option<&ftrnav_map::Map>,
    bar: &ProgressBar,
) -> Result<StudyRun> {
    let settings = RunSettings::of_run(k, args.epoch_scale).context("the study has 25 runs")?;
    let mut config = TrainConfig {
        learning_rate: settings.lr,
        batch_size: settings.batch,
        epochs: settings.epochs,
        seed: args.seed,
        ..TrainConfig::default()
    };
    config.model.arch = settings.hidden.parse::<Arch>()?;
    let hidden = settings.hidden;
    bar.set_message(format!("lr {} batch {} epochs {} {hidden}", settings.lr, settings.batch, settings.epochs));
    let success = map.map(|map| SuccessTest { map, pairs: args.success_pairs });
    let out = pretrain(ds, &config, success, &mut |r| {
        bar.set_message(format!("{hidden} epoch {}/{} loss {:.5}", r.epoch, r.epochs, r.loss));
    })?;
    Ok(study_run(settings, &out))
}

/// A pretraining's row of the study (success `NaN` when not measured).
fn study_run(settings: RunSettings, out: &Pretrained) -> StudyRun {
    let fit = |m: &Metrics| Fit { r2: m.r2, rmse: m.rmse, loss: m.loss };
    StudyRun {
        lr: settings.lr,
        batch: settings.batch,
        epochs: settings.epochs,
        hidden: settings.hidden,
        train: fit(&out.outcome.train),
        test: fit(&out.outcome.test),
        success: out.success.map_or(f64::NAN, |s| s.rate()),
    }
}
