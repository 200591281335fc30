//! ftrnav's criterion benchmarks, one group per hot path.
//!
//! Run with `cargo bench -p ftrnav-benches` (add `-- scan` to filter).
//! Goals on the 2-core reference machine: one 37-beam scan ≤ 5 µs, one
//! FL decision ≤ 5 µs, one LSTM decision ≤ 3 µs. Run with
//! `RAYON_NUM_THREADS` set (candle re-reads /proc/cpuinfo otherwise).

use std::hint::black_box;

use criterion::{Criterion, criterion_group};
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

/// An FL episode recorded on a map's first pair, whose observations the
/// decision benches replay (so branches and caches see realistic inputs).
struct Recorded {
    world: World,
    task: ftrnav_map::StartGoal,
    rec: ftrnav_world::EpisodeRecord,
    profile: ftrnav_map::RobotProfile,
    lidar: ftrnav_world::Lidar,
    goal: ftrnav_geom::Vec2,
}

impl Recorded {
    fn new(map: &Map) -> Recorded {
        let world = World::new(map).expect("world");
        let task = map.pairs(&map.robot_profile()).expect("pairs")[0].clone();
        let rec =
            run_episode(&mut world.clone(), &task, &mut ftrnav_fuzzy::by_name("fl").expect("fl"), 0).expect("episode");
        let (profile, lidar) = (world.profile().clone(), world.lidar().clone());
        let goal = ftrnav_geom::Vec2::from(task.goal);
        Recorded { world, task, rec, profile, lidar, goal }
    }

    fn len(&self) -> usize {
        self.rec.steps.len()
    }

    /// What the robot saw before step `i`.
    fn observation(&self, i: usize) -> Observation<'_> {
        let s = &self.rec.steps[i];
        Observation {
            step: s.step as usize,
            pose: s.pose,
            goal: self.goal,
            scan: &s.scan,
            features: s.features,
            profile: &self.profile,
            lidar: &self.lidar,
        }
    }
}

/// One decision of `ctl`, cycling through the observations of a recorded
/// episode.
fn bench_decision(c: &mut Criterion, label: &str, map: &Map, ctl: &mut dyn Controller) {
    let r = Recorded::new(map);
    let scene = Some(r.world.scene());
    ctl.reset(&EpisodeSetup {
        start: r.task.start,
        goal: r.goal,
        profile: &r.profile,
        lidar: &r.lidar,
        scene,
        movers: &[],
    });
    let mut i = 0;
    c.bench_function(&format!("decision/{label}"), |b| {
        b.iter(|| {
            i = (i + 1) % r.len();
            black_box(ctl.decide(black_box(&r.observation(i))).expect("decides"))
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
    // lstm-nav behind the seen-map planner: its replans dominate.
    let nav = ftrnav_lstm::Model::load(&ftrnav_benches::repo_root().join("models/lstm-nav")).expect("shipped model");
    let mut seen = ftrnav_baselines::Carrot::seen(Box::new(ftrnav_lstm::FastPlanner::new(&nav, "lstm-nav")));
    c.bench_function("episode/lstm-nav+seen/home pair 0", |b| {
        b.iter(|| run_episode(&mut world, &task, &mut seen, 0).expect("episode").summary.steps)
    });
}

/// One step of 64 sub-environments of the vector environment (the engine
/// of Python's `gym.make_vec`), turns varying with the step; per env-step
/// divide by 64.
fn vector(c: &mut Criterion) {
    use ftrnav_world::vector::{ActionKind, ObservationKind, RewardWeights, StepOutput, VectorEnv, VectorSettings};
    let settings = VectorSettings {
        observation: ObservationKind::Features,
        action: ActionKind::Omega,
        reward: RewardWeights::default(),
    };
    for (label, map) in [("home", shipped_map("home")), ("empty", shipped_map("empty"))] {
        let mut env = VectorEnv::new(vec![map], 64, settings).expect("vector env");
        let mut obs = vec![0.0; 64 * env.observation_len()];
        env.reset(0, &mut obs).expect("reset");
        let mut out = StepOutput::new(64, env.observation_len());
        let mut t = 0u32;
        c.bench_function(&format!("vector/64 envs on {label}/one step of all 64"), |b| {
            b.iter(|| {
                t += 1;
                let actions: Vec<f32> = (0..64).map(|i| 0.6 * ((t + i) as f32 * 0.37).sin()).collect();
                env.step(&actions, &mut out).expect("step");
                out.rewards[0]
            })
        });
    }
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
    // The seen-map planner (`+seen`) on home after the scans of an FL
    // episode: planned anew, and replanned from the field of the scans
    // before the last (what a replan during an episode does).
    let home = shipped_map("home");
    let r = Recorded::new(&home);
    let bounds = (ftrnav_geom::Vec2::from(home.bounds.min), ftrnav_geom::Vec2::from(home.bounds.max));
    let mut grid = ftrnav_world::SeenMap::new(bounds.0, bounds.1, 0.1);
    let range = r.lidar.config().range;
    let last = r.len() - 1;
    for i in 0..last {
        let o = r.observation(i);
        grid.mark_scan(o.pose, o.scan, r.lidar.beam_dirs(), range);
    }
    let here = r.observation(last).pose.position();
    let before = ftrnav_world::CostField::from_grid_toward(&grid, r.goal, here, &config);
    let o = r.observation(last);
    grid.mark_scan(o.pose, o.scan, r.lidar.beam_dirs(), range);
    let start = r.task.start.position();
    c.bench_function("plan/seen map/home, planned anew", |b| {
        b.iter(|| ftrnav_world::CostField::from_grid_toward(&grid, r.goal, black_box(start), &config).cost_at(start))
    });
    c.bench_function("plan/seen map/home, replanned", |b| {
        b.iter_batched(
            || before.clone(),
            |f| f.replan_toward(&grid, r.goal, black_box(start), &config).cost_at(start),
            criterion::BatchSize::LargeInput,
        )
    });
}

/// The raw input rows of `model` along a recorded FL episode on the multi-U
/// map (what the decision benches feed, as rows), and the planner.
fn lstm_rows(name: &str) -> (ftrnav_lstm::FastPlanner, Vec<f32>) {
    let model =
        ftrnav_lstm::Model::load(&ftrnav_benches::repo_root().join("models").join(name)).expect("shipped model");
    let planner = ftrnav_lstm::FastPlanner::new(&model, name);
    let r = Recorded::new(&shipped_map("fig19e-multi-u"));
    let w = planner.input().width();
    let mut rows = vec![0.0; r.len() * w];
    for (i, row) in rows.chunks_exact_mut(w).enumerate() {
        ftrnav_lstm::encode(planner.input(), &r.observation(i), row).expect("encodes");
    }
    (planner, rows)
}

/// One lockstep step of `lanes` lanes, each fed its own recorded row
/// (lane `l` at step `i` reads row `i + 7l`).
fn lockstep_step(
    p: &mut ftrnav_lstm::LockstepPlanner,
    rows: &[f32],
    w: usize,
    i: usize,
    x: &mut [f32],
    out: &mut [f32],
) {
    let n = rows.len() / w;
    let lanes: Vec<usize> = (0..out.len()).collect();
    for (l, row) in x.chunks_exact_mut(w).enumerate() {
        row.copy_from_slice(&rows[((i + 7 * l) % n) * w..][..w]);
    }
    p.predict(&lanes, x, out);
}

/// The LSTM kernel: the memory floor (streaming the packed weights once),
/// one decision alone, and decisions in lockstep batches of B = 1, 8, 32
/// and 128 on one thread and on two (time per decision), for the paper's
/// LSTM_FT (`L128F64`) and lstm-nav (`L64F32`, 45 inputs); then one
/// decision on the int8 copy of the weights (`--weights int8`), alone and
/// in a lockstep batch of 32 on one thread.
fn lstm(c: &mut Criterion) {
    for name in ["lstm-ft", "lstm-nav"] {
        let (mut planner, rows) = lstm_rows(name);
        let w = planner.input().width();
        let kb = planner.weight_bytes() as f64 / 1000.0;
        c.bench_function(&format!("lstm/floor/{name}/stream {kb:.0} KB of weights"), |b| {
            b.iter(|| black_box(&planner).stream_weights())
        });
        let n = rows.len() / w;
        let mut i = 0;
        c.bench_function(&format!("lstm/alone/{name}/one decision"), |b| {
            b.iter(|| {
                i = (i + 1) % n;
                black_box(planner.predict(black_box(&rows[i * w..][..w])))
            })
        });
        for threads in [1, 2] {
            for lanes in [1, 8, 32, 128] {
                let id = format!("lstm/lockstep/{name}/B={lanes}, {threads} thread(s)/per decision");
                c.bench_function(&id, |b| {
                    b.iter_custom(|iters| {
                        let run = || {
                            let mut p = ftrnav_lstm::LockstepPlanner::new(&planner, lanes);
                            let (mut x, mut out) = (vec![0.0; lanes * w], vec![0.0; lanes]);
                            let t0 = std::time::Instant::now();
                            for i in 0..iters as usize {
                                lockstep_step(&mut p, &rows, w, i, &mut x, &mut out);
                                black_box(&out);
                            }
                            t0.elapsed()
                        };
                        let wall = std::thread::scope(|s| {
                            let handles: Vec<_> = (0..threads).map(|_| s.spawn(run)).collect();
                            handles.into_iter().map(|h| h.join().expect("bench thread")).max().expect("a thread")
                        });
                        wall / (lanes * threads) as u32
                    })
                });
            }
        }
        planner.reset_state();
        // The int8 copy of the same weights (`--weights int8`).
        let mut int8 = int8_planner(name);
        let kb = int8.weight_bytes() as f64 / 1000.0;
        c.bench_function(&format!("lstm/alone/{name}/int8 ({kb:.0} KB): one decision"), |b| {
            b.iter(|| {
                i = (i + 1) % n;
                black_box(int8.predict(black_box(&rows[i * w..][..w])))
            })
        });
        let mut lock = ftrnav_lstm::LockstepPlanner::new(&int8, 32);
        let (mut x, mut out) = (vec![0.0; 32 * w], vec![0.0; 32]);
        let mut i = 0;
        c.bench_function(&format!("lstm/lockstep/{name}/int8, B=32, 1 thread(s)/per decision"), |b| {
            b.iter_custom(|iters| {
                let t0 = std::time::Instant::now();
                for _ in 0..iters {
                    i += 1;
                    lockstep_step(&mut lock, &rows, w, i, &mut x, &mut out);
                    black_box(&out);
                }
                t0.elapsed() / 32
            })
        });
    }
}

/// The shipped model `name` on int8 weights.
fn int8_planner(name: &str) -> ftrnav_lstm::FastPlanner {
    let model =
        ftrnav_lstm::Model::load(&ftrnav_benches::repo_root().join("models").join(name)).expect("shipped model");
    ftrnav_lstm::FastPlanner::with_weights(&model, name, ftrnav_lstm::Precision::Int8)
}

/// After the criterion groups: each LSTM bench as a multiple of the memory
/// floor measured in the same run, interleaved so that both see the same
/// machine state (absolute times move 20–40 % between runs here).
#[allow(clippy::print_stdout)] // the bench's own report, beside criterion's
fn floor_ratios() {
    println!("\nLSTM decisions against the memory floor of the same run (medians of 41 interleaved rounds):\n");
    println!(
        "| model | floor | one decision | × floor | lockstep B=32, 1 thread, per decision | × floor | int8: one decision | × floor | int8: lockstep B=32, 1 thread, per decision | × floor |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for name in ["lstm-ft", "lstm-nav"] {
        let (mut planner, rows) = lstm_rows(name);
        let w = planner.input().width();
        let n = rows.len() / w;
        let mut lock = ftrnav_lstm::LockstepPlanner::new(&planner, 32);
        let (mut x, mut out) = (vec![0.0; 32 * w], vec![0.0; 32]);
        let time = |f: &mut dyn FnMut(usize), reps: usize| {
            let t0 = std::time::Instant::now();
            for i in 0..reps {
                f(i);
            }
            t0.elapsed().as_nanos() as f64 / reps as f64
        };
        let mut int8 = int8_planner(name);
        let mut lock8 = ftrnav_lstm::LockstepPlanner::new(&int8, 32);
        let (mut floor, mut alone, mut batch, mut small, mut batch8) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for _ in 0..41 {
            floor.push(time(
                &mut |_| {
                    black_box(planner.stream_weights());
                },
                2000,
            ));
            alone.push(time(
                &mut |i| {
                    black_box(planner.predict(&rows[(i % n) * w..][..w]));
                },
                2000,
            ));
            batch.push(time(&mut |i| lockstep_step(&mut lock, &rows, w, i, &mut x, &mut out), 100) / 32.0);
            small.push(time(
                &mut |i| {
                    black_box(int8.predict(&rows[(i % n) * w..][..w]));
                },
                2000,
            ));
            batch8.push(time(&mut |i| lockstep_step(&mut lock8, &rows, w, i, &mut x, &mut out), 100) / 32.0);
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let (f, a, b, q) = (median(&mut floor), median(&mut alone), median(&mut batch), median(&mut small));
        let b8 = median(&mut batch8);
        println!(
            "| {name} | {:.2} µs | {:.2} µs | {:.2} | {:.2} µs | {:.2} | {:.2} µs | {:.2} | {:.2} µs | {:.2} |",
            f / 1e3,
            a / 1e3,
            a / f,
            b / 1e3,
            b / f,
            q / 1e3,
            q / f,
            b8 / 1e3,
            b8 / f
        );
    }
}

/// One training run's hot path: fine-tuning a shipped model (BPTT through
/// the LSTM layer op, Adam) on tracks built from recorded rows, the size
/// of a refinement iteration's training set for LSTM_FT (100 tracks of 70
/// steps, one mini-batch of 150) and of one lstm-nav mini-batch (64
/// tracks). Each run is 4 epochs, so 4 Adam steps, then the fit metrics
/// over the tracks (the fast kernel, a few per cent of the run).
fn train(c: &mut Criterion) {
    let mut group = c.benchmark_group("train");
    group.sample_size(10);
    for (name, count, batch) in [("lstm-ft", 100, 150), ("lstm-nav", 64, 64)] {
        let model =
            ftrnav_lstm::Model::load(&ftrnav_benches::repo_root().join("models").join(name)).expect("shipped model");
        let (planner, rows) = lstm_rows(name);
        let w = planner.input().width();
        let n = rows.len() / w;
        let tracks: Vec<ftrnav_lstm::Track> = (0..count)
            .map(|k| {
                let mut t = ftrnav_lstm::Track::new(w);
                for s in 0..70 {
                    let i = (k * 13 + s) % n;
                    t.push(&rows[i * w..][..w], (0.1 * (k + s) as f32).sin() * 0.5);
                }
                t
            })
            .collect();
        let config = ftrnav_lstm::FineTuneConfig { batch_size: batch, epochs: 4, ..Default::default() };
        group.bench_function(format!("{name}/fine-tune {count} tracks x 70 steps, batch {batch}, 4 epochs"), |b| {
            b.iter(|| {
                black_box(ftrnav_lstm::fine_tune_tracks(&model, &config, &tracks, &[], &mut |_| {}).expect("trains"))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, scans, decisions, episodes, vector, plans, lstm, train);

fn main() {
    // As the `ftrnav` binary does: training frees and reallocates megabytes
    // per step.
    ftrnav_lstm::keep_freed_memory();
    benches();
    Criterion::default().configure_from_args().final_summary();
    // The ratio table goes with the LSTM benches: printed when they ran
    // (no filter, or one naming them), not in `cargo test`'s quick pass.
    let args: Vec<String> = std::env::args().skip(1).collect();
    let filter = args.iter().find(|a| !a.starts_with('-'));
    let listing = args.iter().any(|a| a == "--list" || a == "--test");
    if !listing && filter.is_none_or(|f| f.starts_with("lstm")) {
        floor_ratios();
    }
}
