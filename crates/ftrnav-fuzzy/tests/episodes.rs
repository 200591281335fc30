//! FL in whole episodes: open field, the multi-U trap, the left/right split.
#![allow(clippy::unwrap_used, clippy::print_stderr, missing_docs)]

use std::f32::consts::FRAC_PI_4;
use std::path::Path;
use std::time::Instant;

use ftrnav_fuzzy::{FuzzyInputs, Mamdani, TurnPreference, by_name};
use ftrnav_map::{Map, Shape, StartGoal};
use ftrnav_world::{EpisodeRecord, Outcome, Pose, World, run_episode};

fn run(map: &Map, task: &StartGoal, name: &str) -> EpisodeRecord {
    let mut world = World::new(map).unwrap();
    let mut fl = by_name(name).unwrap();
    run_episode(&mut world, task, &mut fl, 0).unwrap()
}

fn wall(from: [f32; 2], to: [f32; 2]) -> Shape {
    Shape::Wall { from, to, thickness: 0.5 }
}

#[test]
fn fl_reaches_a_goal_10_m_away_from_every_heading_in_the_open() {
    let map = Map::new("open", [0.0, 0.0], [30.0, 30.0]);
    for name in ["fl", "fl-right", "fl-no-trap"] {
        for k in 0..8 {
            let heading = k as f32 * FRAC_PI_4;
            let task = StartGoal::new(Pose::new(15.0, 15.0, heading), [25.0, 15.0]);
            let rec = run(&map, &task, name);
            assert_eq!(rec.outcome, Outcome::Reached, "{name} from heading {}°", k * 45);
            assert!(rec.summary.steps <= 150);
            // Far from anything the trap strategy never engages, so its
            // path is no longer than 10 m plus the turn-around arc.
            assert!(rec.summary.path_length < 12.5, "{name} {}°: {} m", k * 45, rec.summary.path_length);
        }
    }
}

fn check_trap_strategy(map: &Map, task: &StartGoal) {
    for (with, without) in [("fl", "fl-no-trap"), ("fl-right", "fl-right-no-trap")] {
        let off = run(map, task, without);
        let on = run(map, task, with);
        eprintln!(
            "{}: {without}: {} after {} steps, {:.1} m; {with}: {} after {} steps, {:.1} m",
            map.name,
            off.outcome.as_str(),
            off.summary.steps,
            off.summary.path_length,
            on.outcome.as_str(),
            on.summary.steps,
            on.summary.path_length
        );
        assert_ne!(off.outcome, Outcome::Reached, "{without} should stay trapped in {}", map.name);
        assert_eq!(on.outcome, Outcome::Reached, "{with} should escape {}", map.name);
    }
}

#[test]
fn trap_strategy_escapes_the_shipped_multi_u_map() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../maps/fig19e-multi-u.toml");
    let map = Map::from_toml_file(Path::new(path)).unwrap();
    let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
    check_trap_strategy(&map, &task);
}

/// Our own nested U traps (independent of the shipped map): both open
/// toward the start, the goal behind both bases, corridors ≥ 4 m.
#[test]
fn trap_strategy_escapes_nested_u_traps_built_here() {
    let mut map = Map::new("nested-u", [0.0, 0.0], [30.0, 30.0]);
    // Inner U: base y = 17, arms x = 11 and 19 down to y = 12.
    map.obstacles.push(wall([10.75, 17.0], [19.25, 17.0]));
    map.obstacles.push(wall([11.0, 17.0], [11.0, 12.0]));
    map.obstacles.push(wall([19.0, 17.0], [19.0, 12.0]));
    // Outer U: base y = 22, arms x = 6 and 24 down to y = 16.
    map.obstacles.push(wall([5.75, 22.0], [24.25, 22.0]));
    map.obstacles.push(wall([6.0, 22.0], [6.0, 16.0]));
    map.obstacles.push(wall([24.0, 22.0], [24.0, 16.0]));
    let task = StartGoal::facing_goal([14.0, 4.0], [16.5, 26.5]);
    check_trap_strategy(&map, &task);
}

#[test]
fn left_and_right_fl_pass_an_obstacle_dead_ahead_on_opposite_sides() {
    // A 1 m block straight between start and goal: M/FNF at first.
    let mut map = Map::new("block", [0.0, 0.0], [30.0, 30.0]);
    map.obstacles.push(Shape::Box { center: [15.0, 18.0], size: [1.0, 1.0], angle_deg: 0.0 });
    let task = StartGoal::facing_goal([15.0, 13.0], [15.0, 26.0]);
    for (name, side) in [("fl-left", -1.0f32), ("fl-right", 1.0)] {
        let rec = run(&map, &task, name);
        assert_eq!(rec.outcome, Outcome::Reached, "{name}");
        // Where the robot passes the block's row, it is on its side:
        // left (x < 15) for the left-turn FL, right for the right-turn FL.
        let path = rec.path();
        let pass = path.iter().find(|p| p[1] >= 18.0).unwrap();
        assert!((pass[0] - 15.0) * side > 1.0, "{name} passed at x = {}", pass[0]);
        // The first turn is already to that side (ω > 0 is left).
        let first = rec.steps.iter().map(|s| s.action.omega).find(|w| w.abs() > 0.05).unwrap();
        assert!(first * side < 0.0, "{name} first turned with ω = {first}");
    }
}

/// Decision cost. Not a pass/fail timing: run with
/// `cargo test -p ftrnav-fuzzy --test episodes -- --ignored --nocapture`.
#[test]
#[ignore]
fn decision_time() {
    let fl = Mamdani::new(TurnPreference::Left);
    let n = 1_000_000;
    let mut acc = 0.0f32;
    let t0 = Instant::now();
    for i in 0..n {
        let f = i as f32 * 1e-6;
        let x = FuzzyInputs { d_lm: 5.0 * f, d_m: 5.0 - 4.0 * f, d_rm: 2.5, angle: 6.0 * f - 3.0 };
        let w = fl.infer(std::hint::black_box(x));
        acc += w.v_l - w.v_r;
    }
    let ns = t0.elapsed().as_nanos() as f64 / n as f64;
    eprintln!("Mamdani::infer: {ns:.0} ns per decision (checksum {acc})");
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../maps/fig19e-multi-u.toml");
    let map = Map::from_toml_file(Path::new(path)).unwrap();
    let task = map.pairs(&map.robot_profile()).unwrap().remove(0);
    let rec = run(&map, &task, "fl");
    let mut ns: Vec<u64> = rec.steps.iter().map(|s| s.decision_ns).collect();
    ns.sort_unstable();
    eprintln!(
        "fl in an episode ({} steps): mean {:.2} µs, p50 {} ns, p99 {} ns",
        ns.len(),
        rec.summary.decision_us_mean,
        ns[ns.len() / 2],
        ns[ns.len() * 99 / 100]
    );
}
