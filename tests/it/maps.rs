//! The shipped maps in `maps/`: every file loads and yields valid tasks,
//! the names other code loads exist, and the per-map facts the
//! experiments rely on (pair counts, determinism, movers) hold.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use ftrnav_geom::Vec2;
use ftrnav_map::{Map, StartGoal};

/// Every map other code loads by name (the contract of `maps/README.md`).
const EXPECTED: &[&str] = &[
    "fig19a-near-target",
    "fig19b-discrete",
    "fig19c-l-shape",
    "fig19d-u-shape",
    "fig19e-multi-u",
    "fig19f-complex",
    "home",
    "fig15a-discrete-dense",
    "fig15b-mixed",
    "fig10-success-test",
    "empty",
    "fig22-dynamic",
    "collect-common",
    "collect-complex",
    "collect-u",
    "collect-multi-u",
];

/// Straight start–goal distance the 150-step budget allows (m): at most
/// 0.6 m/step, and real paths are longer than the straight line.
const MAX_STRAIGHT: f32 = 40.0;

fn map_files() -> Vec<PathBuf> {
    let dir = ftrnav_tests::maps_dir();
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

fn stem(p: &Path) -> String {
    p.file_stem().expect("file stem").to_string_lossy().into_owned()
}

fn load(name: &str) -> Map {
    let path = ftrnav_tests::maps_dir().join(format!("{name}.toml"));
    Map::from_toml_file(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn tasks(map: &Map) -> Vec<StartGoal> {
    map.pairs(&map.robot_profile()).unwrap_or_else(|e| panic!("{}: pairs: {e}", map.name))
}

#[test]
fn every_shipped_map_loads_and_its_tasks_are_free_for_the_robot() {
    let files = map_files();
    assert!(!files.is_empty(), "no maps in {}", ftrnav_tests::maps_dir().display());
    for path in &files {
        let map = Map::from_toml_file(path).unwrap_or_else(|e| panic!("{e}"));
        let name = stem(path);
        assert_eq!(map.name, name, "{}: `name` must equal the file stem", path.display());
        assert!(!map.description.trim().is_empty(), "{name}: empty description");
        let profile = map.robot_profile();
        let scene = map.static_scene().unwrap_or_else(|e| panic!("{e}"));
        let pairs = tasks(&map);
        assert!(!pairs.is_empty(), "{name}: no start-goal pairs");
        for (i, t) in pairs.iter().enumerate() {
            let start = Vec2::new(t.start.x, t.start.y);
            let goal = Vec2::from(t.goal);
            for (end, p) in [("start", start), ("goal", goal)] {
                assert!(map.bounds.contains(p, profile.radius), "{name}: pair {i} {end} {p:?} is outside the bounds");
                let d = scene.distance_to_point(p);
                assert!(d >= profile.radius, "{name}: pair {i} {end} {p:?} is {d} m from an obstacle");
            }
            let straight = (goal - start).length();
            assert!(straight > profile.goal_radius, "{name}: pair {i} starts at its goal");
            assert!(straight <= MAX_STRAIGHT, "{name}: pair {i} is {straight} m apart, too far for 150 steps");
            assert!(t.start.is_finite(), "{name}: pair {i} start pose {:?}", t.start);
        }
    }
}

#[test]
fn every_contract_map_exists() {
    let have: BTreeSet<String> = map_files().iter().map(|p| stem(p)).collect();
    let missing: Vec<&str> = EXPECTED.iter().copied().filter(|n| !have.contains(*n)).collect();
    assert!(missing.is_empty(), "maps missing from maps/: {missing:?}");
}

#[test]
fn only_the_empty_map_has_no_obstacles() {
    for path in map_files() {
        let map = Map::from_toml_file(&path).unwrap_or_else(|e| panic!("{e}"));
        if map.name == "empty" {
            assert!(map.obstacles.is_empty() && map.movers.is_empty(), "empty.toml must be obstacle-free");
        } else {
            assert!(!map.obstacles.is_empty(), "{}: no static obstacles", map.name);
        }
    }
}

#[test]
fn home_gives_the_same_100_pairs_every_time() {
    let a = tasks(&load("home"));
    let b = tasks(&load("home"));
    assert_eq!(a.len(), 100);
    assert_eq!(a, b, "home.toml's seeded pairs must be deterministic");
    // 100 distinct tasks, not one pair repeated.
    let distinct: BTreeSet<String> = a.iter().map(|t| format!("{t:?}")).collect();
    assert_eq!(distinct.len(), 100);
}

#[test]
fn figure_19_maps_have_one_fixed_pair_and_no_sampler() {
    for name in EXPECTED.iter().filter(|n| n.starts_with("fig19")) {
        let map = load(name);
        assert_eq!(map.pairs.len(), 1, "{name}");
        assert!(map.sampler.is_none(), "{name}");
        assert_eq!(tasks(&map).len(), 1, "{name}");
    }
}

#[test]
fn sampled_maps_give_the_pair_counts_the_experiments_use() {
    // (map, fixed pairs, sampled pairs): §5.4 draws 20 + 15 pairs per
    // refinement iteration, the success-rate scenario has 100 (Fig. 10),
    // the dynamic map's speed sweep 20, data collection 50 per map.
    let expect = [
        ("fig15a-discrete-dense", 0, 20),
        ("fig15b-mixed", 0, 15),
        ("fig10-success-test", 0, 100),
        ("empty", 0, 50),
        ("fig22-dynamic", 1, 20),
        ("collect-common", 0, 50),
        ("collect-complex", 0, 50),
        ("collect-u", 10, 50),
        ("collect-multi-u", 10, 50),
    ];
    for (name, fixed, sampled) in expect {
        let map = load(name);
        assert_eq!(map.pairs.len(), fixed, "{name}: fixed pairs");
        assert_eq!(map.sampler.as_ref().map(|s| s.count), Some(sampled), "{name}: sampler count");
        assert_eq!(tasks(&map).len(), fixed + sampled, "{name}: tasks");
    }
}

#[test]
fn fig22_has_three_movers_at_three_speeds_no_faster_than_the_robot() {
    let map = load("fig22-dynamic");
    assert_eq!(map.movers.len(), 3);
    let speeds: Vec<f32> = map.movers.iter().map(|m| m.speed).collect();
    assert!(speeds.iter().all(|&v| v > 0.0 && v <= 0.4), "speeds {speeds:?}");
    let distinct: BTreeSet<u32> = speeds.iter().map(|v| v.to_bits()).collect();
    assert_eq!(distinct.len(), 3, "speeds {speeds:?} must differ");
    for m in &map.movers {
        assert!(!m.name.is_empty(), "every mover is named");
        // Straight tracks: two waypoints, back and forth.
        assert_eq!(m.waypoints.len(), 2, "{}", m.name);
    }
}

#[test]
fn the_readme_example_is_a_valid_map_using_every_table() {
    let path = ftrnav_tests::maps_dir().join("README.md");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let (_, rest) = text.split_once("```toml\n").expect("README.md has a ```toml example");
    let (example, _) = rest.split_once("```").expect("the example block is closed");
    let map = Map::from_toml_str(example, "maps/README.md example").unwrap_or_else(|e| panic!("{e}"));
    assert!(!map.obstacles.is_empty() && !map.movers.is_empty() && !map.pairs.is_empty());
    assert!(map.sampler.is_some() && map.robot.is_some());
    let kinds: BTreeSet<&str> = map.obstacles.iter().map(|s| s.kind()).collect();
    assert_eq!(kinds.len(), 4, "the example shows every shape type: {kinds:?}");
    let profile = map.robot_profile();
    assert_eq!(profile.max_steps, 200);
    assert_eq!(profile.lidar.beams, 37, "unset lidar fields keep their defaults");
    assert_eq!(tasks(&map).len(), 2 + 5);
}
