//! The baselines in whole episodes, the A* metric on hand-made maps, and
//! (ignored) timing and the home-map success counts.
#![allow(clippy::unwrap_used, clippy::print_stderr, missing_docs)]

use std::f32::consts::FRAC_PI_4;
use std::path::Path;
use std::time::Instant;

use ftrnav_baselines::metrics::{DEFAULT_RESOLUTION, InflatedGrid, astar, spl};
use ftrnav_baselines::{NAMES, by_name};
use ftrnav_map::{Map, Shape, StartGoal};
use ftrnav_world::{Controller, EpisodeRecord, EpisodeSetup, Observation, Outcome, Pose, Seek, World, run_episode};

const RADIUS: f32 = 0.25;

fn run(map: &Map, task: &StartGoal, controller: &mut dyn Controller) -> EpisodeRecord {
    let mut world = World::new(map).unwrap();
    run_episode(&mut world, task, controller, 0).unwrap()
}

fn run_named(map: &Map, task: &StartGoal, name: &str) -> EpisodeRecord {
    run(map, task, by_name(name).unwrap().as_mut())
}

fn wall(from: [f32; 2], to: [f32; 2], thickness: f32) -> Shape {
    Shape::Wall { from, to, thickness }
}

fn room_with(name: &str, obstacles: Vec<Shape>) -> Map {
    let mut m = Map::new(name, [0.0, 0.0], [30.0, 30.0]);
    m.obstacles = obstacles;
    m
}

fn shipped_map(file: &str) -> Map {
    Map::from_toml_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../maps").join(file)).unwrap()
}

// ---- A* and SPL -------------------------------------------------------------

#[test]
fn astar_in_an_empty_room_is_the_straight_line() {
    let map = Map::new("empty", [0.0, 0.0], [20.0, 10.0]);
    let path = astar(&map, RADIUS, [2.0, 5.0], [18.0, 5.0], DEFAULT_RESOLUTION).unwrap().unwrap();
    assert!((path.length - 16.0).abs() <= 2.0 * DEFAULT_RESOLUTION, "{}", path.length);
    assert!((path.grid_length - 16.0).abs() <= 2.0 * DEFAULT_RESOLUTION, "{}", path.grid_length);
    assert_eq!(path.points.first(), Some(&[2.0, 5.0]));
    assert_eq!(path.points.last(), Some(&[18.0, 5.0]));
    // A diagonal: string pulling removes the octile detour of the grid.
    let path = astar(&map, RADIUS, [2.0, 2.0], [14.0, 7.0], DEFAULT_RESOLUTION).unwrap().unwrap();
    assert!((path.length - 13.0).abs() <= 2.0 * DEFAULT_RESOLUTION, "{}", path.length);
    assert!(path.grid_length > path.length + 0.5, "octile {} vs {}", path.grid_length, path.length);
}

#[test]
fn astar_around_a_wall_with_a_gap_matches_the_hand_computed_detour() {
    // A 0.2 m wall at x = 10 from the floor up to y = 7; the gap is
    // 7..10. Inflated by the 0.25 m radius, the wall's top corners become
    // quarter circles of radius 0.25 around (9.9, 7) and (10.1, 7). The
    // taut path from (2, 5): tangent to the first circle, over the top
    // along y = 7.25 for 0.2 m, and symmetrically down to (18, 5).
    let mut map = Map::new("gap", [0.0, 0.0], [20.0, 10.0]);
    map.obstacles.push(wall([10.0, 0.0], [10.0, 7.0], 0.2));
    let (r, dx, dy) = (0.25f32, 7.9f32, 2.0f32);
    let d = (dx * dx + dy * dy).sqrt();
    let tangent = (d * d - r * r).sqrt();
    let arc = r * (dy.atan2(dx) + (r / d).asin());
    let expected = 2.0 * (tangent + arc) + 0.2; // ≈ 16.630 m
    let path = astar(&map, r, [2.0, 5.0], [18.0, 5.0], DEFAULT_RESOLUTION).unwrap().unwrap();
    assert!((path.length - expected).abs() <= 2.0 * DEFAULT_RESOLUTION, "{} vs {expected}", path.length);
    // The path really goes over the top of the wall.
    assert!(path.points.iter().any(|p| p[1] > 7.2), "{:?}", path.points);
}

#[test]
fn astar_through_a_fully_blocking_wall_is_none() {
    let mut map = Map::new("blocked", [0.0, 0.0], [20.0, 10.0]);
    map.obstacles.push(wall([10.0, -1.0], [10.0, 11.0], 0.2));
    assert_eq!(astar(&map, RADIUS, [2.0, 5.0], [18.0, 5.0], DEFAULT_RESOLUTION).unwrap(), None);
    // A gap narrower than the robot (0.4 m < 0.5 m) blocks it too.
    let mut map = Map::new("slot", [0.0, 0.0], [20.0, 10.0]);
    map.obstacles.push(wall([10.0, -1.0], [10.0, 4.8], 0.2));
    map.obstacles.push(wall([10.0, 5.2], [10.0, 11.0], 0.2));
    assert_eq!(astar(&map, RADIUS, [2.0, 5.0], [18.0, 5.0], DEFAULT_RESOLUTION).unwrap(), None);
}

#[test]
fn astar_does_not_cut_a_blocked_corner() {
    // 2 × 2 cells of 1 m, radius 0: cells (0,0) and (1,1) are blocked, so
    // the only move from (0,1) to (1,0) would squeeze between two corners.
    let mut map = Map::new("corner", [0.0, 0.0], [2.0, 2.0]);
    map.obstacles.push(Shape::Box { center: [0.5, 0.5], size: [0.8, 0.8], angle_deg: 0.0 });
    map.obstacles.push(Shape::Box { center: [1.5, 1.5], size: [0.8, 0.8], angle_deg: 0.0 });
    let grid = InflatedGrid::new(&map, 0.0, 1.0).unwrap();
    assert_eq!(grid.grid().occupied_count(), 2);
    assert_eq!(grid.shortest_path([0.5, 1.5], [1.5, 0.5]).unwrap(), None);
}

#[test]
fn astar_snaps_a_start_beside_a_wall_to_the_nearest_free_cell() {
    let mut map = Map::new("snap", [0.0, 0.0], [20.0, 10.0]);
    // The wall's face is at x = 5.12, so the robot may stand at x ≥ 5.37;
    // x = 5.38 lies in the cell [5.3, 5.4] whose centre (5.35) is too
    // close: the start snaps to the next cell's centre (5.45).
    map.obstacles.push(wall([5.0, 0.0], [5.0, 10.0], 0.24));
    let grid = InflatedGrid::new(&map, RADIUS, DEFAULT_RESOLUTION).unwrap();
    assert_eq!(grid.grid().cell_at([5.38, 5.0]).and_then(|(c, r)| grid.grid().get(c, r)), Some(true));
    let path = grid.shortest_path([5.38, 5.0], [15.0, 5.0]).unwrap().unwrap();
    assert_eq!(path.points[0], [5.38, 5.0]);
    assert!((path.length - 9.62).abs() <= 2.0 * DEFAULT_RESOLUTION, "{}", path.length);
    // Points outside the grid snap too; non-finite ones are errors.
    assert!(astar(&map, RADIUS, [25.0, 5.0], [15.0, 5.0], DEFAULT_RESOLUTION).unwrap().is_some());
    assert!(astar(&map, RADIUS, [f32::NAN, 5.0], [15.0, 5.0], DEFAULT_RESOLUTION).is_err());
    assert!(astar(&map, RADIUS, [6.0, 5.0], [15.0, 5.0], 0.0).is_err());
}

#[test]
fn spl_of_a_straight_episode_in_an_empty_map_is_about_one() {
    let map = Map::new("empty", [0.0, 0.0], [20.0, 4.0]);
    let task = StartGoal::facing_goal([2.0, 2.0], [18.0, 2.0]);
    let shortest = astar(&map, RADIUS, [2.0, 2.0], [18.0, 2.0], DEFAULT_RESOLUTION).unwrap().unwrap().length;
    for (name, rec) in [("seek", run(&map, &task, &mut Seek::default())), ("dwa", run_named(&map, &task, "dwa"))] {
        assert_eq!(rec.outcome, Outcome::Reached, "{name}");
        let s = spl(true, shortest, rec.summary.path_length);
        assert!(s > 0.95 && s <= 1.0, "{name}: SPL {s} (ℓ {shortest}, p {})", rec.summary.path_length);
    }
    assert_eq!(spl(false, shortest, shortest), 0.0);
}

// ---- the planners in episodes ------------------------------------------------

#[test]
fn names_resolve_to_controllers_of_that_name() {
    for name in NAMES {
        assert_eq!(by_name(name).unwrap().name(), name);
    }
    assert!(by_name("nope").is_none());
}

#[test]
fn both_reach_a_goal_10_m_away_from_every_heading_in_the_open() {
    let map = room_with("open", vec![]);
    for name in NAMES {
        for k in 0..8 {
            let task = StartGoal::new(Pose::new(15.0, 15.0, k as f32 * FRAC_PI_4), [25.0, 15.0]);
            let rec = run_named(&map, &task, name);
            assert_eq!(rec.outcome, Outcome::Reached, "{name} from heading {}°", k * 45);
            // 10 m plus at most a turn-around loop.
            assert!(rec.summary.path_length < 14.0, "{name} {}°: {} m", k * 45, rec.summary.path_length);
        }
    }
}

#[test]
fn both_get_around_an_oblique_6_m_wall_across_the_line() {
    // 6 m long, crossing the start–goal line at 60°, open at both ends.
    let map = room_with("oblique", vec![wall([13.5, 12.4], [16.5, 17.6], 0.3)]);
    let task = StartGoal::facing_goal([5.0, 15.0], [25.0, 15.0]);
    for name in NAMES {
        let rec = run_named(&map, &task, name);
        assert_eq!(rec.outcome, Outcome::Reached, "{name}: {} steps", rec.summary.steps);
        assert!(rec.summary.path_length < 30.0, "{name}: {} m", rec.summary.path_length);
    }
}

#[test]
fn dwa_gets_around_a_perpendicular_6_m_wall() {
    for (from, to) in [([15.0, 12.0], [15.0, 18.0]), ([15.0, 13.0], [15.0, 19.0])] {
        let map = room_with("wall", vec![wall(from, to, 0.3)]);
        let task = StartGoal::facing_goal([5.0, 15.0], [25.0, 15.0]);
        let rec = run_named(&map, &task, "dwa");
        assert_eq!(rec.outcome, Outcome::Reached, "wall {from:?}–{to:?}: {} steps", rec.summary.steps);
        // The detour around a wall end 3–4 m off the line: ≈ 21–22 m.
        assert!(rec.summary.path_length < 28.0, "{} m", rec.summary.path_length);
    }
}

#[test]
fn apf_is_caught_by_the_local_minimum_of_a_perpendicular_wall() {
    // APF's known weakness (Koren & Borenstein 1991): in front of a wall
    // across its way the forces balance, and it stays there — without
    // touching the wall.
    let map = room_with("wall", vec![wall([15.0, 12.0], [15.0, 18.0], 0.3)]);
    let task = StartGoal::facing_goal([5.0, 15.0], [25.0, 15.0]);
    let rec = run_named(&map, &task, "apf");
    assert_eq!(rec.outcome, Outcome::Timeout);
}

#[test]
fn the_same_episode_twice_gives_the_same_digest() {
    let home = shipped_map("home.toml");
    let pairs = home.pairs(&home.robot_profile()).unwrap();
    for name in NAMES {
        let mut c = by_name(name).unwrap();
        for task in &pairs[..3] {
            let a = run(&home, task, c.as_mut()); // the same instance: reset must clear it
            let b = run(&home, task, c.as_mut());
            let fresh = run_named(&home, task, name);
            assert_eq!(a.digest(), b.digest(), "{name}");
            assert_eq!(a.digest(), fresh.digest(), "{name}");
        }
    }
}

#[test]
fn no_collision_on_the_tuning_maps() {
    for file in ["fig15a-discrete-dense.toml", "fig15b-mixed.toml"] {
        let map = shipped_map(file);
        for task in map.pairs(&map.robot_profile()).unwrap() {
            for name in NAMES {
                let rec = run_named(&map, &task, name);
                assert_ne!(rec.outcome, Outcome::Collision, "{name} on {file} from {:?}", task.start);
            }
        }
    }
}

// ---- measurements (ignored: run with --release -- --ignored --nocapture) -----

/// Mean decision time over the recorded steps of some home episodes,
/// replayed many times (ns).
fn mean_decision_ns(name: &str, reps: usize) -> f64 {
    let home = shipped_map("home.toml");
    let mut world = World::new(&home).unwrap();
    let profile = home.robot_profile();
    let lidar = world.lidar().clone();
    let pairs = home.pairs(&profile).unwrap();
    let mut recs = Vec::new();
    for task in &pairs[..10] {
        recs.push(run_episode(&mut world, task, by_name(name).unwrap().as_mut(), 0).unwrap());
    }
    let mut c = by_name(name).unwrap();
    let (mut total, mut n) = (0u128, 0usize);
    for _ in 0..reps {
        for rec in &recs {
            let goal = ftrnav_geom::Vec2::from(rec.task.goal);
            c.reset(&EpisodeSetup {
                start: rec.task.start,
                goal,
                profile: &profile,
                lidar: &lidar,
                scene: None,
                movers: &[],
            });
            let t0 = Instant::now();
            for s in &rec.steps {
                let obs = Observation {
                    step: s.step as usize,
                    pose: s.pose,
                    goal,
                    scan: &s.scan,
                    features: s.features,
                    profile: &profile,
                    lidar: &lidar,
                };
                std::hint::black_box(c.decide(std::hint::black_box(&obs)).unwrap());
            }
            total += t0.elapsed().as_nanos();
            n += rec.steps.len();
        }
    }
    total as f64 / n as f64
}

#[test]
#[ignore]
fn measure_decision_time() {
    for name in NAMES {
        let ns = mean_decision_ns(name, 200);
        eprintln!("{name}: {:.2} µs per decision", ns / 1000.0);
    }
}

#[test]
#[ignore]
fn measure_home_success_and_spl() {
    let home = shipped_map("home.toml");
    let profile = home.robot_profile();
    let pairs = home.pairs(&profile).unwrap();
    let grid = InflatedGrid::new(&home, profile.radius, DEFAULT_RESOLUTION).unwrap();
    let shortest: Vec<f32> =
        pairs.iter().map(|t| grid.shortest_path([t.start.x, t.start.y], t.goal).unwrap().unwrap().length).collect();
    for name in NAMES {
        let (mut reached, mut collided, mut spl_sum, mut us) = (0, 0, 0.0, 0.0);
        for (task, &l) in pairs.iter().zip(&shortest) {
            let rec = run_named(&home, task, name);
            let ok = rec.outcome == Outcome::Reached;
            reached += ok as usize;
            collided += (rec.outcome == Outcome::Collision) as usize;
            spl_sum += spl(ok, l, rec.summary.path_length);
            us += rec.summary.decision_us_mean;
        }
        let n = pairs.len() as f32;
        eprintln!(
            "{name}: {reached}/{} reached, {collided} collisions, mean SPL {:.3}, mean decision {:.2} µs (in episodes)",
            pairs.len(),
            spl_sum / n,
            us / n as f64
        );
    }
}
