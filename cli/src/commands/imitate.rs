//! `ftrnav imitate`: train `lstm-nav` from the A* teacher with DAgger.

use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use ftrnav_eval::suites::{SuiteOptions, build_suites};
use ftrnav_imitate::{BestOf, ImitateConfig, Progress, RoundKind, Task, Tasks};
use ftrnav_lstm::{Arch, InputKind, Model};
use ftrnav_map::{Sampler, Split};
use ftrnav_world::World;
use indicatif::{ProgressBar, ProgressStyle};

use crate::args::ImitateArgs;

/// Name of the per-round report written beside the model.
const REPORT_FILE: &str = "imitate.json";

/// Builds the tasks, runs the rounds, saves the best model and prints the
/// round table.
pub fn run(args: ImitateArgs) -> Result<ExitCode> {
    let arch: Arch = args.hidden.parse().with_context(|| format!("--hidden {}", args.hidden))?;
    let input = match args.input.as_str() {
        "paper" => InputKind::Paper,
        _ => InputKind::Scan { beams: ftrnav_world::RobotProfile::default().lidar.beams },
    };
    crate::output::check_writable_dir(&args.out)?;
    let tasks = build_tasks(&args)?;
    let config = ImitateConfig {
        input,
        arch,
        rounds: args.rounds,
        first_epochs: args.first_epochs,
        round_epochs: args.round_epochs,
        learning_rate: args.lr,
        batch_size: args.batch,
        teacher_noise: args.teacher_noise,
        student_noise: args.student_noise,
        teacher: ftrnav_baselines::TeacherParams {
            lookahead: args.lookahead,
            unblock: args.unblock,
            ..ftrnav_baselines::TeacherParams::default()
        },
        carrot: (args.views != "goal").then_some(args.carrot),
        both_views: args.views == "both",
        seed: args.seed,
        teacher_name: args.teacher.clone(),
        best_of: BestOf {
            rounds: args.best_of_rounds,
            attempts: args.best_of,
            noise: args.explore_noise,
            correlation: args.explore_correlation,
            near_weight: args.near_weight,
            loop_weight: args.loop_weight,
            epochs: args.best_of_epochs,
            ..BestOf::default()
        },
        ..ImitateConfig::default()
    };
    let given = match &args.init {
        Some(dir) => Some(Model::load(dir).with_context(|| format!("--init {}", dir.display()))?),
        None => None,
    };
    let bar = ProgressBar::new((args.rounds + args.best_of_rounds + 1) as u64);
    bar.set_style(
        ProgressStyle::with_template("imitate [{bar:30}] round {pos}/{len} {msg} ({elapsed})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let outcome = ftrnav_imitate::run_from(&config, &tasks, given.as_ref(), &mut |p| match p {
        Progress::Rollouts { round, tasks } => bar.set_message(format!("round {round}: {tasks} rollouts")),
        Progress::Epoch { round, report } => {
            bar.set_message(format!("round {round}: epoch {}/{} loss {:.5}", report.epoch, report.epochs, report.loss))
        }
        Progress::Round(r) => {
            bar.inc(1);
            let line = format!(
                "round {} ({}): rollouts reached {:.0} %, {} tracks / {} steps, loss {:.5}, validation {:.1} % (collisions {:.1} %), {:.0} s",
                r.round,
                kind_label(r.kind),
                100.0 * r.rollout_success,
                r.tracks,
                r.steps,
                r.loss,
                100.0 * r.validation_success,
                100.0 * r.validation_collisions,
                r.elapsed_s
            );
            if bar.is_hidden() {
                #[allow(clippy::print_stderr)]
                {
                    eprintln!("{line}");
                }
            } else {
                bar.println(line);
            }
        }
    })?;
    bar.finish_and_clear();
    outcome.best.save(&args.out)?;
    if args.keep_rounds {
        for (k, student) in outcome.students.iter().enumerate() {
            student.save(&args.out.join(format!("round-{k}")))?;
        }
    }
    let report = serde_json::json!({
        "config": config,
        "train_tasks": tasks.train.len(),
        "validation_tasks": tasks.validation.len(),
        "best_round": outcome.best_round,
        "init": args.init,
        "rounds": outcome.rounds,
        "weights_digest": outcome.best.digest(),
    });
    let path = args.out.join(REPORT_FILE);
    let mut text = serde_json::to_string_pretty(&report)?;
    text.push('\n');
    ftrnav_map::write_atomic(&path, text.as_bytes()).with_context(|| format!("writing {}", path.display()))?;
    #[allow(clippy::print_stdout)]
    {
        println!("| round | kind | rollouts reached | steps | loss | validation success | validation collisions |");
        println!("|---|---|---|---|---|---|---|");
        for r in &outcome.rounds {
            println!(
                "| {}{} | {} | {:.1} % | {} | {:.5} | {:.1} % | {:.1} % |",
                r.round,
                if r.round == outcome.best_round { " (best)" } else { "" },
                kind_label(r.kind),
                100.0 * r.rollout_success,
                r.steps,
                r.loss,
                100.0 * r.validation_success,
                100.0 * r.validation_collisions
            );
        }
        println!(
            "model {} ({} input, {}, round {}), digest {}",
            args.out.display(),
            input.label(),
            args.hidden,
            outcome.best_round,
            outcome.best.digest()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// How the round table names a round's kind.
fn kind_label(kind: RoundKind) -> &'static str {
    match kind {
        RoundKind::Teacher => "teacher",
        RoundKind::Given => "given",
        RoundKind::Dagger => "DAgger",
        RoundKind::BestOf => "best-of",
    }
}

/// The training tasks (seeded pairs on the training maps, the train
/// suites' tasks) and the validation suites' tasks, with the split guard.
fn build_tasks(args: &ImitateArgs) -> Result<Tasks> {
    let mut tasks = Tasks::default();
    let maps = crate::maps::load_list(&args.maps, None)?;
    crate::maps::guard_learning(&maps, &[], "imitate", args.allow_test_maps)?;
    for (i, map) in maps.iter().enumerate() {
        let profile = map.robot_profile();
        let seed = ftrnav_map::mix_seed(&[args.seed, 0x1_0000 + i as u64]);
        let pairs = Sampler::new(args.pairs, seed)
            .sample(map, &profile, seed)
            .with_context(|| format!("sampling pairs on {}", map.name))?;
        let world = World::new(map)?;
        let w = tasks.worlds.len();
        tasks.worlds.push(world);
        for (k, task) in pairs.into_iter().enumerate() {
            tasks.train.push(Task { world: w, task, seed: ftrnav_map::mix_seed(&[seed, k as u64]) });
        }
    }
    // Procedural worlds: train seeds depend on --seed, validation ones are
    // the fixed set of the gen-val suite (ftrnav_map::world_seed).
    let validation = [(ftrnav_map::WorldKind::Mixed, args.generated_validation, Split::Validation)];
    let train = args.generated.iter().map(|&(kind, count)| (kind, count, Split::Train));
    for (kind, count, split) in train.chain(validation) {
        for k in 0..count {
            let world_seed = ftrnav_map::world_seed(split, k, args.seed);
            let map = ftrnav_map::generate(kind, world_seed, args.generated_pairs, split);
            let pairs = map.pairs(&map.robot_profile()).with_context(|| format!("sampling pairs on {}", map.name))?;
            let w = tasks.worlds.len();
            tasks.worlds.push(World::new(&map)?);
            let list = if split == Split::Train { &mut tasks.train } else { &mut tasks.validation };
            list.extend(pairs.into_iter().enumerate().map(|(i, task)| Task {
                world: w,
                task,
                seed: ftrnav_map::mix_seed(&[world_seed, i as u64]),
            }));
        }
    }
    let options = SuiteOptions { barn_dir: args.barn_dir.clone(), ..SuiteOptions::default() };
    let given = |v: &[String]| -> Vec<String> { v.iter().filter(|s| s.as_str() != "none").cloned().collect() };
    let (train_suites, validation_suites) = (given(&args.train_suites), given(&args.validation_suites));
    for (suites, want, flag) in
        [(&train_suites, Split::Train, "--train-suite"), (&validation_suites, Split::Validation, "--validation-suite")]
    {
        if suites.is_empty() {
            continue;
        }
        for s in build_suites(suites, &options)? {
            if s.kind.split() != Some(want) && !args.allow_test_maps {
                bail!("{flag} {}: not a {} suite", s.name(), want.as_str());
            }
            for m in s.maps {
                let w = tasks.worlds.len();
                tasks.worlds.push(World::new(&m.map)?);
                let list = if want == Split::Train { &mut tasks.train } else { &mut tasks.validation };
                list.extend(m.tasks.into_iter().map(|t| Task { world: w, task: t.task, seed: t.seed }));
            }
        }
    }
    Ok(tasks)
}
