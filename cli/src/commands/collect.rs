//! `ftrnav collect`: the fuzzy controller's demonstrations → dataset.

use std::process::ExitCode;

use anyhow::{Result, bail};
use ftrnav_data::{CollectConfig, Split, collect};
use indicatif::{ProgressBar, ProgressStyle};

use crate::args::CollectArgs;
use crate::maps;
use crate::output::check_writable;

/// Runs a collection and writes the dataset.
pub fn run(args: CollectArgs) -> Result<ExitCode> {
    if args.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    let maps = maps::load_list(&args.maps, None)?;
    maps::guard_learning(&maps, &[], "collect", args.allow_test_maps)?;
    let names: Vec<String> =
        args.controllers.split(',').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect();
    let makers = ftrnav_controllers::controllers(&names)?;
    check_writable(&args.out)?;
    let config = CollectConfig {
        episodes: args.episodes,
        test_episodes: args.test_episodes,
        seed: args.seed,
        controllers: names,
        keep_failures: args.keep_failures,
        mirror: !args.no_mirror,
        attempts_per_episode: args.attempts_per_episode,
    };
    let bar = ProgressBar::new((args.episodes + args.test_episodes) as u64);
    bar.set_style(
        ProgressStyle::with_template("{prefix:>8} [{bar:40}] {pos}/{len} episodes kept ({msg}) {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix("collect");
    let mut train_kept = 0;
    let ds = collect(&maps, &config, &makers, &mut |p| {
        if p.split == Split::Train {
            train_kept = p.kept;
        }
        let kept = if p.split == Split::Train { p.kept } else { train_kept + p.kept };
        bar.set_position(kept as u64);
        bar.set_message(format!("{} attempts on {:?}", p.attempts, p.split).to_lowercase());
    })?;
    bar.finish_and_clear();
    ds.write_mcap(&args.out)?;
    let train = ds.stats(Split::Train);
    let test = ds.stats(Split::Test);
    #[allow(clippy::print_stdout)]
    {
        println!(
            "wrote {}: {} training sequences ({} mirrored, {} steps), {} test sequences ({} steps); {} + {} episodes run",
            args.out.display(),
            train.sequences,
            train.mirrored,
            train.steps,
            test.sequences,
            test.steps,
            ds.info.attempted[0],
            ds.info.attempted[1],
        );
        println!("digest {}", ds.digest());
    }
    Ok(ExitCode::SUCCESS)
}
