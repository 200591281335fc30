//! ftrnav's criterion benchmarks, one group per hot path.
//!
//! Run with `cargo bench -p ftrnav-benches` (add `-- scan` to filter).
//! Goals on the 2-core reference machine: one 37-beam scan ≤ 5 µs, one
//! FL decision ≤ 5 µs, one LSTM decision ≤ 3 µs. Run with
//! `RAYON_NUM_THREADS` set (candle re-reads /proc/cpuinfo otherwise).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ftrnav_benches::{barn_map, shipped_map};
use ftrnav_map::Map;
use ftrnav_world::{Controller, EpisodeSetup, Observation, Seek, World, run_episode};

/// Scans from every pair's start pose of the map, round robin.
fn bench_scan(c: &mut Criterion, label: &str, map: &Map) {
    let world = World::new(map).expect("bench map builds");
    let poses: Vec<_> = map.pairs(&map.robot_profile()).expect("pairs").into_iter().map(|p| p.start).collect();
    let poses = if poses.is_empty() { vec![ftrnav_world::Pose::new(1.0, 1.0, 0.5)] } else { poses };
    let mut out = vec![0.0; world.lidar().beam_count()];
    let mut i = 0;
    c.bench_function(&format!("scan/37 beams/{label}"), |b| {
        b.iter(|| {
            i = (i + 1) % poses.len();
            world.scan(black_box(poses[i]), None, &mut out);
            black_box(out[18])
        })
    });
}

fn scans(c: &mut Criterion) {
    bench_scan(c, "home", &shipped_map("home"));
    let mut barn = barn_map(1);
    // BARN maps carry one pair; scan from a sampled spread of free poses.
    barn.sampler = Some(ftrnav_map::Sampler { min_separation: 5.0, ..ftrnav_map::Sampler::new(50, 1) });
    bench_scan(c, "barn_1 at 1 m per cell", &barn);
}

/// One decision of `ctl`, cycling through the observations of a recorded
/// episode (so branches and caches see realistic inputs).
fn bench_decision(c: &mut Criterion, label: &str, map: &Map, ctl: &mut dyn Controller) {
    let world = World::new(map).expect("world");
    let task = map.pairs(&map.robot_profile()).expect("pairs")[0].clone();
    let rec =
        run_episode(&mut world.clone(), &task, &mut ftrnav_fuzzy::by_name("fl").expect("fl"), 0).expect("episode");
    let (profile, lidar) = (world.profile().clone(), world.lidar().clone());
    let goal = ftrnav_geom::Vec2::from(task.goal);
    ctl.reset(&EpisodeSetup { start: task.start, goal, profile: &profile, lidar: &lidar, scene: Some(world.scene()) });
    let mut i = 0;
    c.bench_function(&format!("decision/{label}"), |b| {
        b.iter(|| {
            let s = &rec.steps[i];
            i = (i + 1) % rec.steps.len();
            let obs = Observation {
                step: s.step as usize,
                pose: s.pose,
                goal,
                scan: &s.scan,
                features: s.features,
                profile: &profile,
                lidar: &lidar,
            };
            black_box(ctl.decide(black_box(&obs)).expect("decides"))
        })
    });
}

fn decisions(c: &mut Criterion) {
    let map = shipped_map("fig19e-multi-u");
    bench_decision(c, "seek", &map, &mut Seek::default());
    for name in ["fl", "fl-right"] {
        let mut fl = ftrnav_fuzzy::by_name(name).expect("known");
        bench_decision(c, name, &map, &mut fl);
    }
    // The shipped LSTM_FT through the hand kernel and through candle.
    let model = ftrnav_lstm::Model::load(&ftrnav_benches::repo_root().join("models/lstm-ft")).expect("shipped model");
    bench_decision(c, "lstm-ft (fast kernel)", &map, &mut ftrnav_lstm::FastPlanner::new(&model, "lstm-ft"));
    let mut candle = ftrnav_lstm::CandlePlanner::new(&model, "lstm-ft").expect("candle planner");
    bench_decision(c, "lstm-ft (candle)", &map, &mut candle);
    // ftrnav's lstm-nav: 45 inputs (scan + goal), the clearance speed law.
    let nav = ftrnav_lstm::Model::load(&ftrnav_benches::repo_root().join("models/lstm-nav")).expect("shipped model");
    bench_decision(c, "lstm-nav (fast kernel)", &map, &mut ftrnav_lstm::FastPlanner::new(&nav, "lstm-nav"));
    bench_decision(
        c,
        "lstm-nav+shield",
        &map,
        &mut ftrnav_world::Shield::new(Box::new(ftrnav_lstm::FastPlanner::new(&nav, "lstm-nav"))),
    );
    for name in ftrnav_baselines::NAMES {
        let mut ctl = ftrnav_baselines::by_name(name).expect("known");
        bench_decision(c, name, &map, ctl.as_mut());
    }
}

fn episodes(c: &mut Criterion) {
    let map = shipped_map("home");
    let task = map.pairs(&map.robot_profile()).expect("pairs")[0].clone();
    let mut world = World::new(&map).expect("world");
    c.bench_function("episode/seek/home pair 0", |b| {
        b.iter(|| run_episode(&mut world, &task, &mut Seek::default(), 0).expect("episode").summary.steps)
    });
}

/// A 60 m × 30 m warehouse (two generated 30 m ones side by side): a
/// 600 × 300 grid at 0.1 m per cell.
fn warehouse_60x30() -> Map {
    let a = ftrnav_map::generate(ftrnav_map::WorldKind::Warehouse, 7, 0, ftrnav_map::Split::Train);
    let b = ftrnav_map::generate(ftrnav_map::WorldKind::Warehouse, 8, 0, ftrnav_map::Split::Train);
    let mut m = Map::new("warehouse-60x30", [0.0, 0.0], [60.0, 30.0]);
    m.obstacles = a.obstacles.iter().cloned().chain(b.obstacles.iter().map(|s| s.translated([30.0, 0.0]))).collect();
    m
}

/// Global planning: the SPL's A* with string pulling on a 600 × 300 grid,
/// and a whole plan of the `+global` planner (known-map grid, clearance,
/// cost field toward the robot) on a 64 m building.
fn plans(c: &mut Criterion) {
    let map = warehouse_60x30();
    let grid = ftrnav_baselines::metrics::InflatedGrid::new(&map, 0.25, 0.1).expect("grid");
    let (start, goal) = ([1.0, 29.0], [59.0, 1.0]);
    assert!(grid.shortest_path(start, goal).expect("plan").is_some(), "the bench pair is connected");
    c.bench_function("plan/astar+string-pull/600x300 grid", |b| {
        b.iter(|| grid.shortest_path(black_box(start), black_box(goal)).expect("plan").map(|p| p.length))
    });
    let building = ftrnav_map::generate(ftrnav_map::WorldKind::Building, 500_000, 10, ftrnav_map::Split::Validation);
    let task = building.pairs(&building.robot_profile()).expect("pairs")[0].clone();
    let scene = building.static_scene().expect("scene");
    let config = ftrnav_world::FieldConfig { radius: 0.35, ..ftrnav_world::FieldConfig::default() };
    let (s, g) = (task.start.position(), ftrnav_geom::Vec2::from(task.goal));
    c.bench_function("plan/global field/64 m building", |b| {
        b.iter(|| {
            let seen = ftrnav_world::SeenMap::of_scene(&scene, s, g, 0.1, 0.1, true);
            ftrnav_world::CostField::from_grid_focused(&seen, g, s, &config).cost_at(s)
        })
    });
}

criterion_group!(benches, scans, decisions, episodes, plans);
criterion_main!(benches);
