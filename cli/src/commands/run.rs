//! `ftrnav run`: one episode, its outcome on stdout.

use std::process::ExitCode;

use anyhow::{Context, Result};
use ftrnav_map::{StartGoal, TaskChoice};
use ftrnav_world::{World, run_episode};

use crate::args::RunArgs;
use crate::output::write_atomic;

/// Runs one episode.
pub fn run(args: RunArgs) -> Result<ExitCode> {
    let mut map = ftrnav_map::load_named(&args.map.to_string_lossy(), args.scale)?;
    let name = ftrnav_controllers::with_precision_name(&args.controller, args.weights);
    if args.weights != ftrnav_lstm::Precision::F32
        && name == args.controller
        && !args.controller.contains(ftrnav_controllers::PRECISION_MARK)
    {
        anyhow::bail!("--weights {}: controller `{}` has no model weights to choose", args.weights, args.controller);
    }
    let name = match &args.global {
        Some(_) => ftrnav_controllers::with_global(&name)?,
        None => name,
    };
    let mut controller = ftrnav_controllers::controller(&name, args.model.as_deref())?.make();
    // The command line takes the heading in degrees (`TaskChoice::parse`).
    let choice = match (&args.start, &args.goal) {
        (Some(s), Some(g)) => TaskChoice::parse(s, g).context("--start/--goal")?,
        _ => TaskChoice::Pair(args.pair),
    };
    let mut task = StartGoal::choose(&map, &choice).with_context(|| format!("--pair {}", args.pair))?;
    task.max_steps = args.max_steps;
    if let Some(density) = args.unmapped {
        let keep = [[task.start.x, task.start.y], task.goal];
        ftrnav_map::add_unmapped(&mut map, density, args.seed, &keep)
            .with_context(|| format!("--unmapped {density}"))?;
    }
    if args.global.is_some() {
        let which = match (&args.start, &args.goal) {
            (Some(_), Some(_)) => "--start/--goal".to_string(),
            _ => format!("pair {}", args.pair),
        };
        ftrnav_baselines::check_plannable(&map, &task).with_context(|| format!("{}: {which}", args.map.display()))?;
    }
    let live = crate::live::start(&args.live)?;
    let mut world = World::new(&map)?;
    let rec = run_episode(&mut world, &task, controller.as_mut(), args.seed)
        .with_context(|| format!("{}", args.map.display()))?;

    let s = &rec.summary;
    let lines = [
        format!("map          {}", rec.map),
        format!("controller   {}", rec.controller),
        format!(
            "start        ({:.2}, {:.2}) heading {:.1}°",
            task.start.x,
            task.start.y,
            task.start.theta.to_degrees()
        ),
        format!("goal         ({:.2}, {:.2})", task.goal[0], task.goal[1]),
        format!("outcome      {}", rec.outcome.as_str()),
        format!("steps        {}", s.steps),
        format!("path length  {:.3} m", s.path_length),
        format!("turn max     {:.4} rad", s.turn_max),
        format!("turn mean    {:.4} rad", s.turn_mean),
        format!("decision     {:.2} µs mean", s.decision_us_mean),
    ];
    let plans = s.plans.map(|n| format!("plans        {n}"));
    #[allow(clippy::print_stdout)]
    for l in lines.into_iter().chain(plans) {
        println!("{l}");
    }
    if let Some(path) = &args.json {
        let text = serde_json::to_vec_pretty(&rec)?;
        write_atomic(path, &text)?;
    }
    if let Some(path) = &args.record {
        let mut log = ftrnav_data::LogWriter::new(true)?;
        let extra = std::collections::BTreeMap::from([
            ("program_version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
            ("command".to_string(), "run".to_string()),
        ]);
        log.add_episode(0, &map, &rec, &extra)?;
        log.finish_to(path)?;
    }
    if let Some(path) = &args.plot {
        let mut paths = Vec::new();
        if args.global.is_some() {
            // The global planner replayed over the record: its first plan
            // and the carrots it handed out.
            let trace = ftrnav_baselines::CarrotPlanner::global()
                .trace_in(&world, &task, &rec.steps)
                .map_err(|e| anyhow::anyhow!("replaying the global planner: {e}"))?;
            let xy = |v: &[ftrnav_geom::Vec2]| v.iter().map(|p| [p.x, p.y]).collect();
            paths.push(ftrnav_plot::PathLayer::new("global plan (first)", (150, 150, 150), xy(&trace.first_plan)));
            paths.push(ftrnav_plot::PathLayer::new(
                format!("carrots ({} plans)", trace.replans),
                ftrnav_plot::palette(1),
                xy(&trace.carrots),
            ));
        }
        // The robot's path last, on top.
        paths.push(ftrnav_plot::PathLayer {
            label: rec.controller.clone(),
            colour: ftrnav_plot::palette(0),
            points: rec.path(),
        });
        let fig = ftrnav_plot::MapFigure {
            map: &map,
            title: Some(format!("{} — {} ({})", rec.map, rec.controller, rec.outcome.as_str())),
            paths,
            tasks: vec![([task.start.x, task.start.y], task.goal)],
            ..ftrnav_plot::MapFigure::new(&map)
        };
        ftrnav_plot::render_map(&fig, path)?;
    }
    if let Some(view) = live {
        stream(&view, &map, world.profile(), &rec)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Waits for a Foxglove client, streams the episode at the view's pace,
/// then serves until the last client disconnects.
fn stream(
    view: &ftrnav_data::LiveView,
    map: &ftrnav_map::Map,
    profile: &ftrnav_map::RobotProfile,
    rec: &ftrnav_world::EpisodeRecord,
) -> Result<()> {
    #[allow(clippy::print_stderr)]
    let say = |s: &str| eprintln!("{s}");
    say("live: waiting for a Foxglove client to subscribe (Ctrl-C to quit)");
    view.wait_for_subscriber(None);
    // A client may subscribe topic by topic: wait until the count has held
    // still for 0.1 s (at most 1 s), so that no topic misses the start.
    let settle = std::time::Instant::now() + std::time::Duration::from_secs(1);
    let mut seen = view.subscriptions();
    while std::time::Instant::now() < settle {
        std::thread::sleep(std::time::Duration::from_millis(100));
        let now = view.subscriptions();
        if now == seen {
            break;
        }
        seen = now;
    }
    let stage = ftrnav_data::topics::Stage { map, profile, episode: 0 };
    let whole = view
        .play(stage, rec, &std::sync::atomic::AtomicBool::new(false))
        .map_err(|e| anyhow::anyhow!("--live: {e}"))?;
    if whole {
        say(&format!("live: streamed {} steps; serving until the client disconnects", rec.steps.len()));
    } else {
        say("live: the stream stopped early (no topic subscribed); serving until the client disconnects");
    }
    view.wait_until_no_clients(None);
    Ok(())
}
