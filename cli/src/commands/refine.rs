//! `ftrnav refine`: reinforcement refinement of a pretrained LSTM planner
//! (LSTM_FT → LSTM_FTR, paper §5), with progress bars, the learning curve
//! (CSV and Figs. 16–17) and resumable checkpoints.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use ftrnav_data::LogWriter;
use ftrnav_lstm::{EpochReport, Model};
use ftrnav_map::Map;
use ftrnav_refine::{
    CurvePoint, IterationReport, LearningMap, Observer, RefineConfig, RefineMaps, RefineState, RefineSummary, Refiner,
    RolloutProgress, RunOptions,
};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

use crate::args::RefineArgs;

/// The figure files written into the output folder after every iteration.
const FIG16: &str = "fig16-success-rate";
const FIG17: &str = "fig17-path-length";

/// Runs (or resumes) the refinement and prints the learning curve.
pub fn run(args: RefineArgs) -> Result<ExitCode> {
    let config = config(&args);
    config.validate()?;
    let maps = load_maps(&args)?;
    let learned_from: Vec<Map> =
        [&maps.dense, &maps.mixed, &maps.test].into_iter().chain(&maps.fl).chain(&maps.validation).cloned().collect();
    crate::maps::guard_learning(&learned_from, &[], "refine", args.allow_test_maps)?;
    let initial = Model::load(&args.model).with_context(|| format!("--model {}", args.model.display()))?;
    crate::output::check_writable_dir(&args.out)?;
    if args.out.join(ftrnav_refine::checkpoint::STATE_FILE).exists() && !args.resume {
        bail!(
            "{}: already holds a refinement (state.json); pass --resume to continue it, or choose another --out",
            args.out.display()
        );
    }
    let learning_maps = [maps.dense.clone(), maps.mixed.clone()];
    let started = Instant::now();
    let mut refiner = Refiner::new(config, maps)?;
    let live = crate::live::start(&args.live)?.map(ftrnav_data::LivePlayer::new);
    if let Some(player) = &live {
        player.preview(&learning_maps[0]);
    }
    let mut observer = Bars::new(&args.out, args.record.is_some(), learning_maps, live)?;
    let options = RunOptions { resume: args.resume, stop_after: args.stop_after };
    let summary = refiner.run(&initial, &args.out, options, &mut observer)?;
    observer.finish();
    if let Some(player) = observer.live.take() {
        let played = player.finish(true).map_err(|e| anyhow::anyhow!("--live: {e}"))?;
        #[allow(clippy::print_stderr)]
        {
            eprintln!("live: streamed {played} chosen paths");
        }
    }
    if let Some(e) = observer.error.take() {
        // The run itself is done and checkpointed; a figure or the
        // recording failed on the way.
        return Err(e.context("the refinement finished, but writing its figures or recording failed"));
    }
    draw_curve(&args.out, &summary.state.curve)?;
    if let (Some(path), Some(log)) = (&args.record, observer.log.take()) {
        log.finish_to(path)?;
    }
    #[allow(clippy::print_stdout)]
    for l in summary_lines(&args, &refiner, &summary, started.elapsed().as_secs_f64()) {
        println!("{l}");
    }
    Ok(ExitCode::SUCCESS)
}

/// The refinement settings the arguments give.
fn config(args: &RefineArgs) -> RefineConfig {
    RefineConfig {
        seed: args.seed,
        epsilon: args.epsilon,
        exploration_start: args.exploration_start,
        exploration_step: args.exploration_step,
        exploration_end: args.exploration_end,
        rounds: args.rounds,
        paths_per_pair: args.paths,
        attempts_per_pair: args.attempts,
        max_steps: args.max_steps,
        dense_pairs: args.dense_pairs,
        mixed_pairs: args.mixed_pairs,
        fl_sequences: args.fl_sequences,
        fl_pool: args.fl_pool,
        mirror: !args.no_mirror,
        learning_rate: args.lr,
        epochs: args.epochs,
        batch_size: args.batch,
        grad_clip: args.grad_clip,
        test_pairs: args.test_pairs,
    }
}

/// The maps the arguments name.
fn load_maps(args: &RefineArgs) -> Result<RefineMaps> {
    let load = |name: &str| -> Result<Map> { Ok(ftrnav_map::load_named(name, None)?) };
    Ok(RefineMaps {
        dense: load(&args.dense_map)?,
        mixed: load(&args.mixed_map)?,
        fl: if args.fl_sequences == 0 { Vec::new() } else { crate::maps::load_list(&args.fl_maps, None)? },
        test: load(&args.test_map)?,
        validation: validation_maps(args)?,
    })
}

/// What the command prints at the end: the run, the learning curve, the
/// best iteration and where everything was written.
fn summary_lines(args: &RefineArgs, refiner: &Refiner, summary: &RefineSummary, elapsed_s: f64) -> Vec<String> {
    let s = &summary.state;
    let mut lines = vec![
        format!(
            "refined     {} → {} ({} iterations run now, {} of {} done, {elapsed_s:.1} s)",
            args.model.display(),
            args.out.display(),
            summary.ran,
            s.last_iteration,
            refiner.config().iterations(),
        ),
        String::new(),
    ];
    lines.extend(ftrnav_refine::to_markdown(&s.curve, s.best_iteration).lines().map(str::to_string));
    lines.push(String::new());
    if let Some(b) = s.best_point() {
        let on = if s.maps.validation.is_empty() {
            s.maps.test.clone()
        } else {
            format!("{} + {} validation maps", s.maps.test, s.maps.validation.len())
        };
        lines.push(format!(
            "best        iteration {} (round {}): {}/{} = {:.0} % on {on}, mean path {} → {}",
            b.iteration,
            b.round,
            b.success.reached,
            b.success.total,
            100.0 * b.success.rate(),
            b.success.mean_path_length.map_or("-".into(), |l| format!("{l:.2} m")),
            args.out.join(ftrnav_refine::checkpoint::BEST_DIR).display()
        ));
        lines.push(format!("digest      {}", b.model_digest));
    }
    lines.push(format!(
        "curve       {} and {}.svg/.png, {}.svg/.png",
        args.out.join(ftrnav_refine::checkpoint::CURVE_FILE).display(),
        args.out.join(FIG16).display(),
        args.out.join(FIG17).display()
    ));
    if let Some(path) = &args.record {
        lines.push(format!("recorded    {} (the chosen path of each pair per iteration)", path.display()));
    }
    if !summary.complete {
        lines.push(format!("stopped     after iteration {}; continue with --resume", s.last_iteration));
    }
    lines
}

/// Figs. 16–17: success rate and mean path length per iteration (iteration
/// 0 is the starting model), each as SVG and PNG.
fn draw_curve(out: &Path, curve: &[CurvePoint]) -> Result<()> {
    let success: Vec<(f64, f64)> = curve.iter().map(|p| (p.iteration as f64, 100.0 * p.success.rate())).collect();
    let length: Vec<(f64, f64)> =
        curve.iter().filter_map(|p| p.success.mean_path_length.map(|l| (p.iteration as f64, l))).collect();
    for ext in ["svg", "png"] {
        ftrnav_plot::render_lines(
            "Success rate on the validation tasks (Fig. 16)",
            "training iteration",
            "success rate (%)",
            &[("LSTM_FTR".to_string(), success.clone())],
            &out.join(format!("{FIG16}.{ext}")),
        )?;
        ftrnav_plot::render_lines(
            "Mean length of the successful test paths (Fig. 17)",
            "training iteration",
            "mean path length (m)",
            &[("LSTM_FTR".to_string(), length.clone())],
            &out.join(format!("{FIG17}.{ext}")),
        )?;
    }
    Ok(())
}

/// Progress bars, the figures after every iteration, and the recording.
struct Bars {
    multi: MultiProgress,
    iterations: ProgressBar,
    inner: ProgressBar,
    out: PathBuf,
    log: Option<LogWriter>,
    next_episode: u32,
    learning_maps: [Map; 2],
    /// `--live`: the chosen paths as they come, and the curve.
    live: Option<ftrnav_data::LivePlayer>,
    /// The first error from drawing or recording inside a callback,
    /// returned at the end (callbacks cannot fail).
    error: Option<anyhow::Error>,
}

fn style(template: &str) -> ProgressStyle {
    ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar()).progress_chars("=> ")
}

impl Bars {
    fn new(out: &Path, record: bool, learning_maps: [Map; 2], live: Option<ftrnav_data::LivePlayer>) -> Result<Bars> {
        let multi = MultiProgress::new();
        let iterations = multi.add(ProgressBar::new(0));
        iterations.set_style(style("refine  [{bar:40}] iteration {pos}/{len} {msg} ({elapsed}, eta {eta})"));
        let inner = multi.add(ProgressBar::new(0));
        inner.set_style(style("  {prefix:9} [{bar:40}] {pos}/{len} {msg}"));
        let log = if record {
            let mut log = LogWriter::new(true)?;
            log.set_file_entry("command", "refine");
            Some(log)
        } else {
            None
        };
        Ok(Bars {
            multi,
            iterations,
            inner,
            out: out.to_path_buf(),
            log,
            next_episode: 0,
            learning_maps,
            live,
            error: None,
        })
    }

    fn finish(&mut self) {
        self.inner.finish_and_clear();
        self.iterations.finish_and_clear();
        let _ = self.multi.clear();
    }

    /// `--live`: the iteration's point on /refine/progress, and its chosen
    /// paths offered to the view (the first it is free for plays).
    fn stream(&self, report: &IterationReport<'_>) -> Result<()> {
        let Some(player) = &self.live else { return Ok(()) };
        progress(player, report.point)?;
        curve(player, &report.state.curve)?;
        for (i, c) in report.chosen.iter().enumerate() {
            let map = &self.learning_maps[if c.pair.map == LearningMap::Dense { 0 } else { 1 }];
            if player.offer(map, i as u32, &c.record) {
                break;
            }
        }
        Ok(())
    }

    fn record(&mut self, report: &IterationReport<'_>) -> Result<()> {
        let Some(log) = &mut self.log else {
            return Ok(());
        };
        let p = report.point;
        for c in report.chosen {
            let map = &self.learning_maps[if c.pair.map == LearningMap::Dense { 0 } else { 1 }];
            let extra = BTreeMap::from([
                ("command".to_string(), "refine".to_string()),
                ("program_version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
                ("iteration".to_string(), p.iteration.to_string()),
                ("round".to_string(), p.round.to_string()),
                ("exploration".to_string(), p.exploration.map(|e| e.to_string()).unwrap_or_default()),
                ("pair".to_string(), c.pair.index.to_string()),
                ("attempt".to_string(), c.attempt.to_string()),
                ("reward".to_string(), c.reward.to_string()),
            ]);
            log.add_episode(self.next_episode, map, &c.record, &extra)?;
            self.next_episode += 1;
        }
        Ok(())
    }
}

/// A curve point as the live view's message.
fn point(p: &CurvePoint) -> ftrnav_data::RefineProgress {
    ftrnav_data::RefineProgress {
        iteration: p.iteration,
        round: p.round,
        reached: p.success.reached,
        total: p.success.total,
        success_rate: 100.0 * p.success.rate(),
        mean_path_length: p.success.mean_path_length,
    }
}

/// One curve point on the live view's /refine/progress.
fn progress(player: &ftrnav_data::LivePlayer, p: &CurvePoint) -> Result<()> {
    player.view().refine_progress(&point(p)).map_err(|e| anyhow::anyhow!("--live: {e}"))
}

/// The whole curve so far on the live view's /refine/curve.
fn curve(player: &ftrnav_data::LivePlayer, points: &[CurvePoint]) -> Result<()> {
    let points: Vec<_> = points.iter().map(point).collect();
    player.view().refine_curve(&ftrnav_data::RefineCurve::of(&points)).map_err(|e| anyhow::anyhow!("--live: {e}"))
}

impl Observer for Bars {
    fn started(&mut self, first: usize, last: usize, state: &RefineState) {
        // The curve so far (the starting model; a resumed run's history).
        if let Some(player) = &self.live
            && let Err(e) =
                state.curve.iter().try_for_each(|p| progress(player, p)).and_then(|()| curve(player, &state.curve))
        {
            self.error.get_or_insert(e);
        }
        self.iterations.set_length(last as u64);
        self.iterations.set_position(first.saturating_sub(1) as u64);
        self.iterations.reset_eta();
        if let Some(p) = state.curve.last() {
            self.iterations.set_message(format!("success {:.0} %", 100.0 * p.success.rate()));
        }
    }

    fn rollouts(&mut self, _iteration: usize, p: RolloutProgress) {
        self.inner.set_prefix("rollouts");
        self.inner.set_length(p.max_episodes as u64);
        self.inner.set_position(p.episodes as u64);
        self.inner.set_message(format!("episodes, {}/{} pairs done", p.pairs_done, p.pairs));
    }

    fn epoch(&mut self, _iteration: usize, r: &EpochReport) {
        if r.epoch == 1 {
            self.inner.set_prefix("fine-tune");
            self.inner.set_length(r.epochs as u64);
        }
        self.inner.set_position(r.epoch as u64);
        self.inner.set_message(format!("epochs, loss {:.5}", r.loss));
    }

    fn evaluating(&mut self, _iteration: usize) {
        self.inner.set_prefix("testing");
        self.inner.set_message("success rate on the validation tasks");
    }

    fn iteration(&mut self, report: &IterationReport<'_>) {
        let p = report.point;
        self.iterations.set_position(p.iteration as u64);
        let best = report.state.best_point().map(|b| (b.iteration, 100.0 * b.success.rate())).unwrap_or_default();
        self.iterations.set_message(format!(
            "success {:.0} %, best {:.0} % at {}",
            100.0 * p.success.rate(),
            best.1,
            best.0
        ));
        self.inner.set_length(0);
        if self.error.is_none()
            && let Err(e) = draw_curve(&self.out, &report.state.curve)
                .and_then(|()| self.record(report))
                .and_then(|()| self.stream(report))
        {
            self.error = Some(e);
        }
    }
}

/// The maps of the `--validation-suite`s (their tasks join the success
/// test); only validation suites are accepted.
fn validation_maps(args: &RefineArgs) -> Result<Vec<Map>> {
    let options = ftrnav_eval::suites::SuiteOptions {
        barn_dir: args.barn_dir.clone(),
        ..ftrnav_eval::suites::SuiteOptions::default()
    };
    ftrnav_eval::suites::validation_maps(&args.validation_suites, &options).context("--validation-suite")
}
