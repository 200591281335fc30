//! The evaluation library on hand-made rows and small maps: metric
//! aggregation, the BARN score, suites, thread-count independence and the
//! report's tables.

// Helpers may unwrap too: a panic in a test is a failed test.
#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;

use ftrnav_eval::{
    Aggregator, BarnSettings, ControllerSpec, EpisodeRow, Report, Suite, SuiteInfo, SuiteKind, barn_score, evaluate,
    percentile,
};
use ftrnav_map::{Map, Mover, Sampler, Shape, Split};
use ftrnav_world::{Outcome, Seek};

fn row(outcome: Outcome, path: f32, shortest: Option<f32>, steps: usize, decision_us: f64) -> EpisodeRow {
    let spl = shortest.map(|l| ftrnav_baselines::metrics::spl(outcome == Outcome::Reached, l, path));
    EpisodeRow {
        map: "m".into(),
        task: 0,
        seed: 0,
        start: [0.0, 0.0],
        start_heading_rad: 0.0,
        goal: [1.0, 1.0],
        outcome,
        steps,
        budget: None,
        plans: None,
        path_length: path,
        shortest_length: shortest,
        reference_length: None,
        spl,
        turn_max_rad: 0.5,
        turn_mean_rad: 0.1,
        decision_us_mean: decision_us,
        speed_factor: None,
        barn_score: None,
        failure: match outcome {
            Outcome::Reached => None,
            Outcome::Collision => Some(ftrnav_eval::failure::FailureKind::CollisionFront),
            Outcome::Timeout => Some(ftrnav_eval::failure::FailureKind::Loop),
        },
        mover_contact: None,
    }
}

#[test]
fn percentiles_use_the_nearest_rank() {
    let v: Vec<f64> = (1..=100).map(f64::from).collect();
    assert_eq!(percentile(&v, 50.0), Some(50.0));
    assert_eq!(percentile(&v, 99.0), Some(99.0));
    assert_eq!(percentile(&v, 100.0), Some(100.0));
    assert_eq!(percentile(&v, 0.0), Some(1.0));
    assert_eq!(percentile(&[1.0, 2.0, 3.0, 4.0], 50.0), Some(2.0));
    assert_eq!(percentile(&[7.0], 99.0), Some(7.0));
    assert_eq!(percentile(&[], 50.0), None);
}

#[test]
fn aggregation_of_hand_made_rows() {
    let mut agg = Aggregator::new();
    // Two successes (SPL 1 and 0.8), a collision, a timeout; decision times
    // 1, 2, 3, 4 µs on 10 steps each.
    agg.add_row(row(Outcome::Reached, 10.0, Some(10.0), 10, 1.0));
    agg.add_row(row(Outcome::Reached, 20.0, Some(16.0), 10, 2.0));
    agg.add_row(row(Outcome::Collision, 5.0, Some(12.0), 10, 3.0));
    agg.add_row(row(Outcome::Timeout, 30.0, None, 10, 4.0));
    let m = agg.finish("home", "fl", None);
    assert_eq!(m.episodes, 4);
    assert_eq!((m.success_rate, m.collision_rate, m.timeout_rate), (0.5, 0.25, 0.25));
    // Path length over the successes only.
    assert_eq!(m.path_length_mean, Some(15.0));
    // SPL over the three episodes with a shortest path: (1 + 0.8 + 0) / 3.
    assert!((m.spl.unwrap() - 0.6).abs() < 1e-6, "{:?}", m.spl);
    assert_eq!(m.steps_mean, 10.0);
    // 40 steps: 10 × 1 µs, 10 × 2, 10 × 3, 10 × 4.
    assert!((m.decision_us_mean - 2.5).abs() < 1e-9);
    assert_eq!(m.decision_us_p50, 2.0);
    assert_eq!(m.decision_us_p99, 4.0);
    assert_eq!(m.turn_max_rad, 0.5);
    assert!((m.turn_mean_rad - 0.1).abs() < 1e-6);
    assert_eq!(m.per_episode.len(), 4);
}

#[test]
fn no_success_gives_no_path_length_and_no_shortest_gives_no_spl() {
    let mut agg = Aggregator::new();
    agg.add_row(row(Outcome::Timeout, 30.0, None, 150, 1.0));
    let m = agg.finish("s", "c", None);
    assert_eq!(m.success_rate, 0.0);
    assert_eq!(m.path_length_mean, None);
    assert_eq!(m.spl, None);
    let json = serde_json::to_value(&m).unwrap();
    assert!(json["path_length_mean"].is_null() && json["spl"].is_null());
}

#[test]
fn barn_score_follows_the_challenge_formula() {
    // T_opt = 50 steps, k = 4: anything faster than 200 steps scores 1/4.
    assert_eq!(barn_score(true, 50.0, 60.0, 4.0), 0.25);
    assert_eq!(barn_score(true, 50.0, 300.0, 4.0), 50.0 / 300.0);
    assert_eq!(barn_score(true, 50.0, 1000.0, 4.0), 0.125);
    assert_eq!(barn_score(true, 50.0, 75.0, 1.0), 50.0 / 75.0);
    assert_eq!(barn_score(false, 50.0, 60.0, 4.0), 0.0);
    assert_eq!(barn_score(true, 0.0, 60.0, 4.0), 0.0);
}

fn room(pairs: usize) -> Map {
    let mut map = Map::new("room", [0.0, 0.0], [20.0, 20.0]);
    map.obstacles.push(Shape::Box { center: [10.0, 10.0], size: [2.0, 6.0], angle_deg: 0.0 });
    map.sampler = Some(Sampler::new(pairs, 11));
    map
}

#[test]
fn home_suite_takes_the_first_pairs_and_shares_a_star_lengths() {
    let all = Suite::home(room(6), None, 0).unwrap();
    let four = Suite::home(room(6), Some(4), 0).unwrap();
    assert_eq!((all.episodes(), four.episodes()), (6, 4));
    assert_eq!(all.maps[0].tasks[..4], four.maps[0].tasks[..]);
    for t in &all.maps[0].tasks {
        let l = t.shortest_length.unwrap();
        let straight = ((t.task.goal[0] - t.task.start.x).powi(2) + (t.task.goal[1] - t.task.start.y).powi(2)).sqrt();
        assert!(l >= straight - 0.05, "{l} < {straight}");
    }
    // Another evaluation seed draws other pairs; seed 0 keeps the map's own.
    let other = Suite::home(room(6), None, 5).unwrap();
    assert_ne!(other.maps[0].tasks[0].task, all.maps[0].tasks[0].task);
    assert!(Suite::home(room(6), Some(0), 0).is_err());
}

#[test]
fn dynamic_suite_scales_the_fastest_mover_to_the_factor() {
    let mut map = room(3);
    for (speed, y) in [(0.1, 3.0), (0.2, 17.0)] {
        map.movers.push(Mover {
            name: String::new(),
            shape: Shape::Disc { center: [0.0, 0.0], radius: 0.3 },
            waypoints: vec![[2.0, y], [18.0, y]],
            speed,
            mode: Default::default(),
            phase: 0.0,
        });
    }
    let suite = Suite::dynamic(map, &[0.5, 1.5], 0.6, None, 0).unwrap();
    assert_eq!(suite.maps.len(), 2);
    assert_eq!(suite.episodes(), 6);
    let speeds: Vec<Vec<f32>> = suite.maps.iter().map(|m| m.map.movers.iter().map(|v| v.speed).collect()).collect();
    assert!((speeds[0][1] - 0.3).abs() < 1e-6 && (speeds[0][0] - 0.15).abs() < 1e-6, "{speeds:?}");
    assert!((speeds[1][1] - 0.9).abs() < 1e-6 && (speeds[1][0] - 0.45).abs() < 1e-6, "{speeds:?}");
    assert_eq!(suite.maps[0].map.name, "room@0.5x");
    assert_eq!(
        suite.maps[0].tasks.iter().map(|t| &t.task).collect::<Vec<_>>(),
        suite.maps[1].tasks.iter().map(|t| &t.task).collect::<Vec<_>>()
    );
    // Without movers there is nothing to sweep.
    assert!(Suite::dynamic(room(3), &[1.0], 0.6, None, 0).is_err());
}

#[test]
fn barn_suite_reads_a_folder_and_checks_its_settings() {
    let dir = tempfile::tempdir().unwrap();
    let mut grid = String::new();
    for r in 0..30 {
        let line: String =
            (0..30).map(|c| if r == 0 || r == 29 || (c == 15 && (5..12).contains(&r)) { '1' } else { '0' }).collect();
        grid.push_str(&line);
        grid.push('\n');
    }
    for n in [10, 2] {
        std::fs::write(dir.path().join(format!("grid_{n}.txt")), &grid).unwrap();
    }
    std::fs::write(dir.path().join("notes.txt"), "not a grid").unwrap();
    let suite = Suite::barn(SuiteKind::Barn, dir.path(), BarnSettings::new(), None, 0).unwrap();
    let names: Vec<&str> = suite.maps.iter().map(|m| m.map.name.as_str()).collect();
    assert_eq!(names, ["grid_2", "grid_10"]); // numeric order, other files ignored
    assert!(suite.barn.is_some());
    let one = Suite::barn(SuiteKind::Barn, dir.path(), BarnSettings::new(), Some(1), 0).unwrap();
    assert_eq!(one.episodes(), 1);
    let bad = BarnSettings { k: 9.0, ..BarnSettings::new() };
    assert!(Suite::barn(SuiteKind::Barn, dir.path(), bad, None, 0).unwrap_err().to_string().contains("barn_k"));
}

fn report_json(suites: &[Suite], threads: usize) -> serde_json::Value {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let controllers = [ControllerSpec::new("seek"), ControllerSpec::new("dwa")];
    let report = pool
        .install(|| {
            evaluate(
                suites,
                &controllers,
                |i| if i == 0 { Box::new(Seek::default()) } else { ftrnav_baselines::by_name("dwa").unwrap() },
                &mut |_| {},
            )
        })
        .unwrap();
    let mut v = serde_json::to_value(&report).unwrap();
    strip_decision_times(&mut v);
    v
}

/// Decision times are wall-clock: drop every field named `decision…`.
fn strip_decision_times(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(map) => {
            map.retain(|k, _| !k.starts_with("decision"));
            map.values_mut().for_each(strip_decision_times);
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(strip_decision_times),
        _ => {}
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let suites = [Suite::home(room(12), None, 3).unwrap()];
    let one = report_json(&suites, 1);
    let two = report_json(&suites, 2);
    let four = report_json(&suites, 4);
    assert_eq!(one, two);
    assert_eq!(one, four);
    assert_eq!(one["results"].as_array().unwrap().len(), 2);
    assert_eq!(one["results"][1]["per_episode"].as_array().unwrap().len(), 12);
}

#[test]
fn progress_arrives_in_job_order_with_every_record() {
    let suites = [Suite::home(room(3), None, 0).unwrap()];
    let controllers = [ControllerSpec::new("a"), ControllerSpec::new("b")];
    let mut seen = Vec::new();
    evaluate(&suites, &controllers, |_| Box::new(Seek::default()), &mut |ep| {
        assert_eq!(ep.total, 6);
        assert_eq!(ep.record.task, ep.task.task);
        seen.push((ep.done, ep.task_index, ep.controller_index));
    })
    .unwrap();
    assert_eq!(seen, [(1, 0, 0), (2, 0, 1), (3, 1, 0), (4, 1, 1), (5, 2, 0), (6, 2, 1)]);
}

#[test]
fn seek_goes_straight_in_an_empty_room() {
    let mut map = Map::new("empty", [0.0, 0.0], [30.0, 30.0]);
    map.sampler = Some(Sampler::new(5, 1));
    let suites = [Suite::home(map, None, 0).unwrap()];
    let report = evaluate(&suites, &[ControllerSpec::new("seek")], |_| Box::new(Seek::default()), &mut |_| {}).unwrap();
    let m = &report.results[0];
    assert_eq!(m.success_rate, 1.0);
    assert!(m.spl.unwrap() > 0.97, "{:?}", m.spl);
}

fn metrics(suite: &str, controller: &str, rows: Vec<EpisodeRow>) -> ftrnav_eval::ControllerMetrics {
    let mut agg = Aggregator::new();
    rows.into_iter().for_each(|r| agg.add_row(r));
    agg.finish(suite, controller, None)
}

fn info(suite: &str, episodes: usize) -> SuiteInfo {
    SuiteInfo {
        suite: suite.into(),
        split: SuiteKind::from_name(suite).and_then(SuiteKind::split),
        description: format!("the {suite} suite"),
        episodes,
        maps: vec![],
        settings: BTreeMap::new(),
        notes: vec![],
    }
}

#[test]
fn tables_are_laid_out_like_the_papers() {
    let fig = |name: &str, outcome| {
        let mut r = row(outcome, 29.5, Some(29.0), 40, 0.2);
        r.map = name.into();
        r
    };
    let results = vec![
        metrics(
            "paper-static",
            "fl",
            vec![fig("fig19a-near-target", Outcome::Reached), fig("fig19f-complex", Outcome::Timeout)],
        ),
        metrics(
            "paper-static",
            "lstm-ftr",
            vec![fig("fig19a-near-target", Outcome::Reached), fig("fig19f-complex", Outcome::Reached)],
        ),
        metrics("home", "fl", vec![row(Outcome::Reached, 10.0, Some(10.0), 10, 1.0)]),
        metrics("home", "lstm-ftr", vec![row(Outcome::Reached, 10.0, Some(10.0), 10, 0.25)]),
    ];
    let mut report = Report {
        format: ftrnav_eval::REPORT_FORMAT.into(),
        version: ftrnav_eval::REPORT_VERSION,
        program_version: "test".into(),
        controllers: vec!["fl".into(), "lstm-ftr".into()],
        missing: vec![ftrnav_eval::Missing {
            controller: "lstm-ft".into(),
            reason: "lstm-ft: model not found at x".into(),
        }],
        suites: vec![info("paper-static", 2), info("home", 1)],
        results: vec![],
        paired: vec![],
        seeds: vec![],
    };
    // Report::new fills in the time saved against FL; do the same here.
    report.results = results;
    let filled = Report::new(&[], &[], report.results.clone());
    report.results = filled.results;
    report.paired = filled.paired;
    let md = report.markdown();
    for needle in [
        "## paper-static (test)",
        "| Figure 19 | A* (m) | FL path (m) | FL decision (µs) | LSTM_FTR path (m) | LSTM_FTR decision (µs) |",
        "| a (fig19a-near-target) | 29.00 | 29.50 | 0.20 | 29.50 | 0.20 |",
        "| f (fig19f-complex) | 29.00 | timeout (29.5) |",
        "## home (test)",
        "| home (1 pairs) | Success rate [95 % CI] | Average decision time (µs) | % of time saving than FL | Max turning angle (rad) | Avg turning angle (rad) |",
        "| LSTM_FTR | 100 % [21–100] | 0.25 | 75.0 | 0.5000 | 0.1000 |",
        "- FL vs LSTM_FTR on paper-static: 50 vs 100 % (2 tasks; 0 only FL, 1 only LSTM_FTR), p = 1.000",
        "| controller | episodes | success [95 % CI] | collision [95 % CI] | timeout | path (m, successes) | SPL | steps | decision µs mean | p50 | p99 | turn max (rad) | turn mean (rad) |",
        "Not run:\n- lstm-ft: model not found at x",
    ] {
        assert!(md.contains(needle), "missing {needle:?} in\n{md}");
    }
    assert_eq!(SuiteKind::from_name("paper-static"), Some(SuiteKind::PaperStatic));
}

#[test]
fn json_field_names_are_stable() {
    let m = metrics("home", "fl", vec![row(Outcome::Reached, 10.0, Some(10.0), 10, 1.0)]);
    let v = serde_json::to_value(&m).unwrap();
    for key in [
        "suite",
        "controller",
        "episodes",
        "success_rate",
        "success_ci95",
        "collision_rate",
        "collision_ci95",
        "failures",
        "timeout_rate",
        "path_length_mean",
        "spl",
        "decision_us_mean",
        "decision_us_p50",
        "decision_us_p99",
        "turn_max_rad",
        "turn_mean_rad",
        "per_episode",
    ] {
        assert!(v.get(key).is_some(), "no {key} in {v}");
    }
    for key in ["map", "task", "seed", "outcome", "steps", "path_length", "shortest_length", "spl"] {
        assert!(v["per_episode"][0].get(key).is_some(), "no per_episode.{key}");
    }
    assert_eq!(v["per_episode"][0]["outcome"], "reached");
}

#[test]
fn seed_groups_pool_their_members_seed_by_seed() {
    let rows = |pattern: &[bool]| {
        pattern
            .iter()
            .map(|&ok| row(if ok { Outcome::Reached } else { Outcome::Timeout }, 5.0, Some(5.0), 9, 1.0))
            .collect()
    };
    let results = vec![
        metrics("home", "fl", rows(&[true, false, true])),
        metrics("home", "ft#1", rows(&[false, false, true])),
        metrics("home", "ft#2", rows(&[true, false, false])),
        metrics("home", "ftr#1", rows(&[true, true, true])),
        metrics("home", "ftr#2", rows(&[true, true, false])),
    ];
    let report = Report::new(&[], &[], results);
    let find =
        |a: &str, b: &str| report.paired.iter().find(|t| t.a == a && t.b == b).unwrap_or_else(|| panic!("{a} vs {b}"));
    // Each member against FL, pooled: ft#1 + ft#2 = 2 of 6 against FL's 4 of 6.
    let t = find("ft#*", "fl");
    assert_eq!((t.tasks, t.a_reached, t.b_reached, t.only_a, t.only_b), (6, 2, 4, 0, 2));
    // Group against group: #1 with #1, #2 with #2, once.
    let t = find("ft#*", "ftr#*");
    assert_eq!((t.tasks, t.a_reached, t.b_reached, t.only_a, t.only_b), (6, 2, 5, 0, 3));
    assert!(!report.paired.iter().any(|t| t.a == "ftr#*" && t.b == "ft#*"));
    let g = report.seeds.iter().find(|g| g.controller == "ftr").unwrap();
    assert_eq!(g.members, ["ftr#1", "ftr#2"]);
    assert!((g.success_rate[0] - 5.0 / 6.0).abs() < 1e-9);
}

#[test]
fn generated_suites_hold_their_split_and_kinds() {
    for (kind, split, kinds) in [
        (SuiteKind::GridVal, Split::Validation, ["gen-grid-500000", "gen-warehouse-500001"]),
        (SuiteKind::GridTest, Split::Test, ["gen-grid-900000", "gen-warehouse-900001"]),
    ] {
        let suite = Suite::generated(kind, Some(2), 0).unwrap();
        assert_eq!(kind.split(), Some(split));
        let names: Vec<&str> = suite.maps.iter().map(|m| m.map.name.as_str()).collect();
        assert_eq!(names, kinds);
        assert!(suite.maps.iter().all(|m| m.map.split == Some(split) && !m.tasks.is_empty()));
        assert!(suite.description.contains("grid|warehouse"), "{}", suite.description);
    }
    // gen-val keeps drawing the first five kinds (`mixed`).
    let mixed = Suite::generated(SuiteKind::GenVal, Some(3), 0).unwrap();
    assert!(mixed.maps.iter().all(|m| m.map.name.starts_with("gen-mixed-")));
}

#[test]
fn dynamic_generated_suites_run_each_world_at_every_speed() {
    use ftrnav_eval::{DYNAMIC_FACTORS, DYNAMIC_MOVERS, ROBOT_MEAN_SPEED};
    for (kind, split, first) in [
        (SuiteKind::DynVal, Split::Validation, "gen-clutter-500000"),
        (SuiteKind::DynTest, Split::Test, "gen-clutter-900000"),
    ] {
        let suite = Suite::generated(kind, Some(2), 0).unwrap();
        assert_eq!(kind.split(), Some(split));
        assert_eq!(suite.maps.len(), 2 * DYNAMIC_FACTORS.len());
        let names: Vec<&str> = suite.maps.iter().map(|m| m.map.name.as_str()).collect();
        assert_eq!(names[0], format!("{first}@0.5x"));
        assert!(names[3].starts_with("gen-rooms-"), "{names:?}");
        for (m, f) in suite.maps.iter().zip(DYNAMIC_FACTORS.iter().cycle()) {
            assert_eq!(m.speed_factor, Some(*f));
            assert_eq!(m.map.movers.len(), DYNAMIC_MOVERS);
            let fastest = m.map.movers.iter().map(|m| m.speed).fold(0.0f32, f32::max);
            assert!((fastest - f * ROBOT_MEAN_SPEED).abs() < 1e-5, "{} {fastest}", m.map.name);
        }
        // The same tasks at every speed, with their own noise seeds.
        assert_eq!(suite.maps[0].tasks.len(), suite.maps[1].tasks.len());
        assert_eq!(suite.maps[0].tasks[0].task, suite.maps[2].tasks[0].task);
        assert_ne!(suite.maps[0].tasks[0].seed, suite.maps[1].tasks[0].seed);
        assert!(suite.description.contains("3 movers"), "{}", suite.description);
    }
}

#[test]
fn dyn_val2_continues_where_dyn_val_stops() {
    use ftrnav_eval::{DYNAMIC_FACTORS, DYNAMIC_VAL_WORLDS, DYNAMIC_VAL2_WORLDS};
    let worlds = |kind| -> std::collections::BTreeSet<String> {
        let suite = Suite::generated(kind, None, 0).unwrap();
        suite.maps.iter().map(|m| m.map.name.split('@').next().unwrap().to_string()).collect()
    };
    let (first, second) = (worlds(SuiteKind::DynVal), worlds(SuiteKind::DynVal2));
    assert_eq!(first.len() as u64, DYNAMIC_VAL_WORLDS);
    // A world whose free space takes no mover, or that has no pair joined
    // by a path, is left out (3 of the 60).
    assert!((50..=DYNAMIC_VAL2_WORLDS).contains(&(second.len() as u64)), "{}", second.len());
    assert!(first.is_disjoint(&second), "{:?}", first.intersection(&second).collect::<Vec<_>>());
    let seeds = |names: &std::collections::BTreeSet<String>| -> Vec<u64> {
        names.iter().map(|n| n.rsplit('-').next().unwrap().parse().unwrap()).collect()
    };
    assert!(seeds(&first).iter().all(|&s| s < 500_000 + DYNAMIC_VAL_WORLDS));
    assert!(
        seeds(&second)
            .iter()
            .all(|&s| (500_000 + DYNAMIC_VAL_WORLDS..500_000 + DYNAMIC_VAL_WORLDS + DYNAMIC_VAL2_WORLDS).contains(&s))
    );
    let suite = Suite::generated(SuiteKind::DynVal2, Some(4), 0).unwrap();
    assert_eq!(SuiteKind::DynVal2.split(), Some(Split::Validation));
    assert!(suite.maps.iter().all(|m| m.map.split == Some(Split::Validation) && !m.map.movers.is_empty()));
    assert_eq!(suite.maps.len() % DYNAMIC_FACTORS.len(), 0);
}

#[test]
fn building_suites_scale_the_budget_to_the_path_and_take_unmapped_obstacles() {
    use ftrnav_eval::{BUDGET_FACTOR, task_budget};
    let profile = ftrnav_map::RobotProfile::default();
    // Short paths keep the profile's 150 steps; long ones get c·ℓ/0.6.
    assert_eq!(task_budget(&profile, None), profile.max_steps);
    assert_eq!(task_budget(&profile, Some(10.0)), profile.max_steps);
    assert_eq!(task_budget(&profile, Some(60.0)), (BUDGET_FACTOR * 60.0 / profile.speed_cap).ceil() as usize);

    let mut suite = Suite::generated(SuiteKind::BuildingVal, Some(2), 0).unwrap();
    assert_eq!(SuiteKind::BuildingVal.split(), Some(Split::Validation));
    assert!(SuiteKind::BuildingVal.scales_budget() && !SuiteKind::Home.scales_budget());
    for m in &suite.maps {
        let [w, h] = m.map.bounds.size();
        assert!(w >= 60.0 && h >= 60.0, "{} is {w} × {h} m", m.map.name);
        for t in &m.tasks {
            let l = t.shortest_length.expect("every building pair is connected");
            assert!(l >= ftrnav_map::BUILDING_SEPARATION, "{l}");
            assert_eq!(t.task.max_steps, Some(task_budget(&profile, Some(l))));
        }
    }
    let known: Vec<_> = suite.maps.iter().map(|m| m.map.obstacles.len()).collect();
    suite.add_unmapped(2.0, 0).unwrap();
    for (m, k) in suite.maps.iter().zip(known) {
        assert!(!m.map.unmapped.is_empty() && m.map.obstacles.len() == k, "{}", m.map.name);
        // Paths and budgets are re-measured around the new obstacles.
        for t in &m.tasks {
            assert_eq!(t.task.max_steps, Some(task_budget(&profile, t.shortest_length)));
        }
    }
    assert_eq!(suite.settings["unmapped_per_100m2"], 2.0);
    assert!(suite.description.contains("unmapped obstacles"), "{}", suite.description);
    let e = suite.add_unmapped(f32::NAN, 0).unwrap_err();
    assert!(e.to_string().starts_with("unmapped:"), "{e}");
}

#[test]
fn a_global_planner_gets_its_side_by_side_table() {
    let planned = |outcome, steps, plans| {
        let mut r = row(outcome, 30.0, Some(28.0), steps, 50.0);
        r.plans = Some(plans);
        r
    };
    let local = metrics(
        "building-val",
        "dwa",
        vec![row(Outcome::Reached, 30.0, Some(28.0), 60, 20.0), row(Outcome::Timeout, 9.0, Some(28.0), 150, 20.0)],
    );
    let global =
        metrics("building-val", "dwa+global", vec![planned(Outcome::Reached, 50, 1), planned(Outcome::Reached, 70, 4)]);
    assert_eq!((local.steps_to_goal_mean, local.plans_mean), (Some(60.0), None));
    assert_eq!((global.steps_to_goal_mean, global.plans_mean), (Some(60.0), Some(2.5)));
    let mut report = Report::new(&[], &[], vec![local, global]);
    report.suites = vec![info("building-val", 2)];
    let md = report.markdown();
    for needle in [
        "| controller | success [95 % CI] | collision | unmapped collisions | SPL | time to goal (steps, successes) | plans per episode |",
        "| DWA | 50 % [9–91] | 0 % | 0 | 0.467 | 60.0 | — |",
        "| DWA+global | 100 % [34–100] | 0 % | 0 | 0.933 | 60.0 | 2.50 |",
    ] {
        assert!(md.contains(needle), "missing {needle:?} in\n{md}");
    }
    // Without a planner in any row the table is left out.
    let mut plain =
        Report::new(&[], &[], vec![metrics("home", "fl", vec![row(Outcome::Reached, 10.0, Some(10.0), 10, 1.0)])]);
    plain.suites = vec![info("home", 1)];
    assert!(!plain.markdown().contains("plans per episode"));
}

#[test]
fn a_fixed_pair_no_path_joins_is_named_in_the_notes() {
    // A goal sealed in a box of walls, as a map's own pair.
    let mut map = Map::new("sealed", [0.0, 0.0], [20.0, 20.0]);
    for (from, to) in
        [([4.0, 4.0], [8.0, 4.0]), ([4.0, 8.0], [8.0, 8.0]), ([4.0, 3.9], [4.0, 8.1]), ([8.0, 3.9], [8.0, 8.1])]
    {
        map.obstacles.push(Shape::Wall { from, to, thickness: 0.2 });
    }
    let pair = |goal: [f32; 2]| ftrnav_map::Pair {
        start: [15.0, 15.0],
        heading_deg: None,
        goal,
        reference_path: None,
        optimal_length: None,
    };
    map.pairs = vec![pair([15.0, 5.0]), pair([6.0, 6.0])];
    let suite = Suite::sampled(SuiteKind::Rosmap, vec![map], None, 0).unwrap();
    assert_eq!(suite.maps[0].tasks.len(), 2);
    assert!(suite.maps[0].tasks[0].shortest_length.is_some() && suite.maps[0].tasks[1].shortest_length.is_none());
    assert!(
        suite.notes.iter().any(|n| n.starts_with("sealed: pair 1: no path joins start and goal")),
        "{:?}",
        suite.notes
    );
}

/// The report's markdown for the paper's maps and a few home pairs, with
/// every wall-clock decision time set to fixed numbers (they differ run to
/// run; everything else is a pure function of the seed).
#[test]
fn the_report_markdown_is_stable() {
    let request = ftrnav_eval::NamedEvaluation {
        suites: vec!["paper-static".into(), "home".into()],
        controllers: vec!["fl".into(), "dwa".into(), "lstm-ftr".into()],
        options: ftrnav_eval::suites::SuiteOptions { pairs: Some(4), ..Default::default() },
        ..Default::default()
    };
    let mut report = request.prepare().unwrap().run(&mut |_| {}).unwrap();
    for r in &mut report.results {
        (r.decision_us_mean, r.decision_us_p50, r.decision_us_p99) = (1.0, 1.0, 2.0);
        r.decision_time_saved_vs_fl_pct = r.decision_time_saved_vs_fl_pct.map(|_| 0.0);
        for e in &mut r.per_episode {
            e.decision_us_mean = 1.0;
        }
    }
    insta::assert_snapshot!(report.markdown());
}
