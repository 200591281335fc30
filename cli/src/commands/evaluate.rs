//! `ftrnav evaluate`: the benchmark suites for every controller → markdown
//! tables on stdout, optionally JSON, figures and an MCAP log.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result};
use ftrnav_controllers::ModelDirs;
use ftrnav_data::LogWriter;
use ftrnav_eval::suites::SuiteOptions;
use ftrnav_eval::{ControllerSpec, EpisodeDone, EvalError, NamedEvaluation, Prepared, Suite};
use ftrnav_world::{EpisodeRecord, Outcome};
use indicatif::{ProgressBar, ProgressStyle};

use crate::args::EvaluateArgs;
use crate::hints;
use crate::output::{check_writable, write_atomic};

/// Figures per map (its first tasks) and per suite, so that a 250-world
/// BARN run or 100 home pairs do not write hundreds of files.
const PLOT_TASKS_PER_MAP: usize = 3;
const PLOTS_PER_SUITE: usize = 12;

/// One episode on its way to the log writer.
struct LogItem {
    index: u32,
    /// Suite and map index, to find the map in the suites.
    map: (usize, usize),
    record: EpisodeRecord,
    extra: BTreeMap<String, String>,
}

/// The metadata an episode's log record carries besides map, controller
/// and outcome.
fn log_extra(ep: &EpisodeDone<'_>, evaluation_seed: u64) -> BTreeMap<String, String> {
    let mut extra = BTreeMap::from([
        ("command".to_string(), "evaluate".to_string()),
        ("suite".to_string(), ep.suite.name().to_string()),
        ("task".to_string(), ep.task_index.to_string()),
        ("seed".to_string(), ep.record.seed.to_string()),
        ("evaluation_seed".to_string(), evaluation_seed.to_string()),
        ("program_version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
    ]);
    if let Some(d) = &ep.controller.model_digest {
        extra.insert("model_digest".into(), d.clone());
    }
    if let Some(f) = ep.map.speed_factor {
        extra.insert("speed_factor".into(), f.to_string());
    }
    extra
}

/// Runs the evaluation.
pub fn run(args: EvaluateArgs) -> Result<ExitCode> {
    let prepared = request(&args).prepare().map_err(|e| {
        let on_controllers = matches!(e, EvalError::Controllers(_));
        let e = anyhow::Error::new(e);
        if on_controllers { e.context("--controllers") } else { e }
    })?;
    for m in &prepared.missing {
        #[allow(clippy::print_stderr)]
        {
            eprintln!("warning: {}", hints::missing(m));
        }
    }
    for path in [&args.record, &args.json].into_iter().flatten() {
        check_writable(path)?;
    }
    let plots = (!args.no_plots).then_some(args.plots.as_path());
    if let Some(dir) = plots {
        crate::output::check_writable_dir(dir)?;
    }
    let bar = ProgressBar::new(prepared.episodes() as u64);
    bar.set_style(
        ProgressStyle::with_template("evaluate [{bar:40}] {pos}/{len} episodes {msg} ({elapsed}, eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let live = crate::live::start(&args.live)?.map(ftrnav_data::LivePlayer::new);
    if let (Some(player), Some(first)) = (&live, prepared.suites.first().and_then(|s| s.maps.first())) {
        player.preview(&first.map);
    }
    let t0 = Instant::now();
    let (report, paths, log) = run_with_outputs(&args, &prepared, &bar, live.as_ref())?;
    let elapsed = t0.elapsed();
    bar.finish_and_clear();
    if let Some(player) = live {
        let played = player.finish(true).map_err(|e| anyhow::anyhow!("--live: {e}"))?;
        #[allow(clippy::print_stderr)]
        {
            eprintln!("live: streamed {played} of the {} episodes", prepared.episodes());
        }
    }
    #[allow(clippy::print_stdout)]
    {
        print!("{}", report.markdown());
        if args.failures {
            print!("\n{}", report.failures_markdown());
        }
        println!(
            "\n_{} episodes ({} controllers) in {:.2} s on {} threads._",
            prepared.episodes(),
            prepared.specs.len(),
            elapsed.as_secs_f64(),
            rayon::current_num_threads()
        );
    }
    write_outputs(&args, &prepared, &report, &paths, log, plots)?;
    Ok(ExitCode::SUCCESS)
}

/// The log, the JSON report and the figures, where asked for.
fn write_outputs(
    args: &EvaluateArgs,
    prepared: &Prepared,
    report: &ftrnav_eval::Report,
    paths: &Paths,
    log: Option<LogWriter>,
    plots: Option<&Path>,
) -> Result<()> {
    if let (Some(log), Some(path)) = (log, &args.record) {
        log.finish_to(path).with_context(|| format!("{}: cannot write the log", path.display()))?;
    }
    if let Some(path) = &args.json {
        write_atomic(path, report.to_json()?.as_bytes())?;
    }
    if let Some(dir) = plots {
        let written = draw(dir, &args.plot_format, &prepared.suites, &prepared.specs, report, paths)?;
        #[allow(clippy::print_stderr)]
        {
            eprintln!("wrote {written} figures to {}", dir.display());
        }
    }
    Ok(())
}

/// The evaluation the arguments ask for.
fn request(args: &EvaluateArgs) -> NamedEvaluation {
    NamedEvaluation {
        suites: args.suites.clone(),
        controllers: args
            .controllers
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| ftrnav_controllers::with_precision_name(s, args.weights))
            .collect(),
        models: ModelDirs::from_lists(&args.model_ft, &args.model_ftr).with_nav(&args.model_nav),
        global: args.global.is_some(),
        options: SuiteOptions {
            pairs: args.pairs,
            seed: args.seed,
            maps: args.maps.clone(),
            scale: args.scale,
            barn_dir: args.barn_dir.clone(),
            barn_scale: args.barn_scale,
            barn_k: args.barn_k,
            unmapped: args.unmapped,
        },
    }
}

/// Runs the evaluation with the progress bar, keeping the paths to draw,
/// with `--record` logging every episode and with `--live` offering each
/// to the live view (which takes it only when idle). The log is written on its
/// own thread, fed in episode order through a bounded channel, so encoding
/// overlaps the simulation.
fn run_with_outputs(
    args: &EvaluateArgs,
    prepared: &Prepared,
    bar: &ProgressBar,
    live: Option<&ftrnav_data::LivePlayer>,
) -> Result<(ftrnav_eval::Report, Paths, Option<LogWriter>)> {
    let suites = &prepared.suites;
    let wanted = plot_tasks(suites);
    let mut paths = Paths::new();
    let suite_index = |s: &Suite| suites.iter().position(|x| std::ptr::eq(x, s)).unwrap_or(0);
    let (report, log) = std::thread::scope(|scope| -> Result<(ftrnav_eval::Report, Option<LogWriter>)> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<LogItem>(256);
        let writer = args.record.as_ref().map(|_| {
            let seed = args.seed;
            scope.spawn(move || -> Result<LogWriter> {
                let mut log = LogWriter::new(true)?;
                log.set_file_entry("command", "evaluate");
                log.set_file_entry("program_version", env!("CARGO_PKG_VERSION"));
                log.set_file_entry("seed", seed.to_string());
                for item in rx {
                    log.add_episode(item.index, &suites[item.map.0].maps[item.map.1].map, &item.record, &item.extra)
                        .context("--record: cannot log an episode")?;
                }
                Ok(log)
            })
        });
        let report = prepared.run(&mut |ep: &EpisodeDone<'_>| {
            bar.set_position(ep.done as u64);
            bar.set_message(format!("({} on {})", ep.controller.name, ep.suite.name()));
            let key = (suite_index(ep.suite), ep.map_index, ep.task_index);
            if wanted.contains(&key) {
                paths.entry(key).or_default().push(PlottedPath {
                    controller: ep.controller_index,
                    outcome: ep.record.outcome,
                    length: ep.record.summary.path_length,
                    points: ep.record.path(),
                });
            }
            if let Some(player) = live {
                player.offer(&suites[key.0].maps[key.1].map, (ep.done - 1) as u32, ep.record);
            }
            if writer.is_some() {
                // A send fails only when the writer has stopped on an
                // error, which its join below reports.
                let _ = tx.send(LogItem {
                    index: (ep.done - 1) as u32,
                    map: (key.0, key.1),
                    record: ep.record.clone(),
                    extra: log_extra(ep, args.seed),
                });
            }
        });
        drop(tx);
        let log = match writer {
            Some(w) => Some(w.join().map_err(|_| anyhow::anyhow!("--record: the log writer panicked"))??),
            None => None,
        };
        Ok((report?, log))
    })?;
    Ok((report, paths, log))
}

/// The (suite, map, task) triples that get a figure.
fn plot_tasks(suites: &[Suite]) -> Vec<(usize, usize, usize)> {
    let mut out = Vec::new();
    for (s, suite) in suites.iter().enumerate() {
        let mut n = 0;
        'maps: for (m, sm) in suite.maps.iter().enumerate() {
            for t in 0..sm.tasks.len().min(PLOT_TASKS_PER_MAP) {
                if n == PLOTS_PER_SUITE {
                    break 'maps;
                }
                out.push((s, m, t));
                n += 1;
            }
        }
    }
    out
}

/// A controller's colour in every figure: the paper's (FL blue, LSTM_FT
/// purple, LSTM_FTR red), then the palette's others.
fn colour(name: &str, index: usize) -> (u8, u8, u8) {
    match name {
        "fl" => ftrnav_plot::palette(8),
        "lstm-ft" => ftrnav_plot::palette(3),
        "lstm-ftr" => ftrnav_plot::palette(0),
        "dwa" => ftrnav_plot::palette(2),
        "apf" => ftrnav_plot::palette(1),
        _ => ftrnav_plot::palette(4 + index),
    }
}

/// A file-name-safe version of a map name (`fig22-dynamic@0.5x` →
/// `fig22-dynamic-0.5x`).
fn file_stem(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '.' || c == '_' || c == '-' { c } else { '-' }).collect()
}

/// One controller's path on a plotted task.
struct PlottedPath {
    controller: usize,
    outcome: Outcome,
    length: f32,
    points: Vec<[f32; 2]>,
}

/// The plotted paths by (suite, map, task).
type Paths = BTreeMap<(usize, usize, usize), Vec<PlottedPath>>;

/// Writes the path figures and the decision-time charts; returns how many.
fn draw(
    dir: &Path,
    ext: &str,
    suites: &[Suite],
    specs: &[ControllerSpec],
    report: &ftrnav_eval::Report,
    paths: &Paths,
) -> Result<usize> {
    let mut written = 0;
    for (&(s, m, t), layers) in paths {
        let suite = &suites[s];
        let sm = &suite.maps[m];
        let task = &sm.tasks[t].task;
        let one = sm.tasks.len() == 1;
        let stem = file_stem(&sm.map.name);
        let file = if one {
            dir.join(format!("{}-{stem}.{ext}", suite.name()))
        } else {
            dir.join(format!("{}-{stem}-pair{t}.{ext}", suite.name()))
        };
        let mut fig = ftrnav_plot::MapFigure::new(&sm.map);
        fig.title = Some(if one { sm.map.name.clone() } else { format!("{} — pair {t}", sm.map.name) });
        fig.tasks.push(([task.start.x, task.start.y], task.goal));
        if layers.iter().any(|p| specs[p.controller].name.contains(ftrnav_baselines::GLOBAL_SUFFIX)) {
            fig.paths.push(ftrnav_plot::PathLayer::new(
                "global plan (known map)",
                (150, 150, 150),
                known_map_plan(&sm.map, task)?,
            ));
        }
        for p in layers {
            let name = &specs[p.controller].name;
            let label = match p.outcome {
                Outcome::Reached => format!("{} {:.1} m", ftrnav_eval::display_name(name), p.length),
                other => format!("{} {}", ftrnav_eval::display_name(name), other.as_str()),
            };
            fig.paths.push(ftrnav_plot::PathLayer::new(label, colour(name, p.controller), p.points.clone()));
        }
        ftrnav_plot::render_map(&fig, &file)?;
        written += 1;
    }
    for suite in suites {
        let bars: Vec<(String, f64)> = report
            .suite_results(suite.name())
            .iter()
            .map(|r| (ftrnav_eval::display_name(&r.controller), r.decision_us_mean))
            .collect();
        let file = dir.join(format!("{}-decision-time.{ext}", suite.name()));
        ftrnav_plot::render_bars(
            &format!("{}: mean decision time per step", suite.name()),
            "decision time (µs)",
            &bars,
            &file,
        )?;
        written += 1;
    }
    Ok(written)
}

/// The `+global` planner's plan for `task` on `map`'s known map (without
/// its unmapped obstacles), before any scan.
fn known_map_plan(map: &ftrnav_map::Map, task: &ftrnav_map::StartGoal) -> Result<Vec<[f32; 2]>> {
    let world = ftrnav_world::World::new(map)?;
    let plan = ftrnav_baselines::CarrotPlanner::global()
        .known_map_plan_in(&world, task)
        .map_err(|e| anyhow::anyhow!("{}: the global plan: {e}", map.name))?;
    Ok(plan.iter().map(|p| [p.x, p.y]).collect())
}
