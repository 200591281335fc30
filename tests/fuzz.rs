//! The bodies of the fuzz targets (`fuzz/`, `cargo +nightly fuzz`): one
//! function per entry point that takes outside bytes. The same functions
//! replay the seeds and the kept findings in an ordinary `cargo test`
//! (`tests/it/fuzz.rs`), so every past finding stays checked on the
//! stable toolchain.
//!
//! A body may return early on any error the reader reports (that is the
//! reader doing its job); it panics only where ftrnav is wrong: a panic
//! inside a reader, or a map a loader accepts on which the engine panics or
//! produces a non-finite pose or command.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use arbitrary::{Arbitrary, Unstructured};
use ftrnav_map::{Map, Shape, StartGoal, TaskChoice};
use ftrnav_world::{World, run_episode};

/// A target's body: true when the reader accepted the input.
pub type Body = fn(&[u8]) -> bool;

/// Every target: its name (the file in `fuzz/fuzz_targets/` and the
/// folders under `fuzz/seeds/`, `fuzz/corpus/` and `fuzz/regressions/`)
/// and its body.
pub const TARGETS: &[(&str, Body)] = &[
    ("map_toml", map_toml),
    ("map_structured", map_structured),
    ("ros_yaml", ros_yaml),
    ("pgm", pgm),
    ("barn_grid", barn_grid),
    ("barn_path", barn_path),
    ("movingai_map", movingai_map),
    ("movingai_scen", movingai_scen),
    ("dataset_mcap", dataset_mcap),
    ("log_mcap", log_mcap),
    ("model_folder", model_folder),
    ("cli_values", cli_values),
];

/// Steps a loaded map is driven for with FL.
const DRIVE_STEPS: usize = 12;

/// A fresh scratch folder for one input (the readers take paths, as a
/// user's files are paths). Removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new() -> Scratch {
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let base = if Path::new("/dev/shm").is_dir() { PathBuf::from("/dev/shm") } else { std::env::temp_dir() };
        let dir = base.join(format!("ftrnav-fuzz-{}-{n}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch folder");
        Scratch(dir)
    }

    /// Writes `bytes` at `name` inside the scratch folder.
    fn file(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let path = self.0.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).expect("scratch subfolder");
        }
        std::fs::write(&path, bytes).expect("scratch file");
        path
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Drives FL for a few steps on a map a loader accepted: from the map's
/// first pair, or across the middle when it has none. The engine may
/// refuse the task (a start inside an obstacle) but must not panic, and
/// every pose and command it produces must be finite.
pub fn drive(map: &Map) {
    let Ok(mut world) = World::new(map) else { return };
    let task = match map.pairs(&map.robot_profile()) {
        Ok(pairs) if !pairs.is_empty() => pairs[0].clone(),
        _ => {
            let [x0, y0] = map.bounds.min;
            let [x1, y1] = map.bounds.max;
            let y = 0.5 * (y0 + y1);
            StartGoal::facing_goal([x0 + 0.25 * (x1 - x0), y], [x0 + 0.75 * (x1 - x0), y])
        }
    };
    let task = StartGoal { max_steps: Some(DRIVE_STEPS), ..task };
    let mut fl = ftrnav_fuzzy::by_name("fl").expect("FL is registered");
    if let Ok(rec) = run_episode(&mut world, &task, &mut fl, 0) {
        for s in &rec.steps {
            let finite = [s.pose.x, s.pose.y, s.pose.theta, s.action.v, s.action.omega].iter().all(|v| v.is_finite());
            assert!(finite, "{}: step {} is not finite: {:?} {:?}", map.name, s.step, s.pose, s.action);
        }
        let p = rec.final_pose;
        assert!(p.x.is_finite() && p.y.is_finite() && p.theta.is_finite(), "{}: final pose {p:?}", map.name);
    }
}

fn load_and_drive(path: &Path) -> bool {
    let Ok(map) = ftrnav_map::load(path, None) else { return false };
    drive(&map);
    true
}

/// A native TOML map.
pub fn map_toml(data: &[u8]) -> bool {
    let Ok(text) = std::str::from_utf8(data) else { return false };
    let Ok(map) = Map::from_toml_str(text, "fuzz.toml") else { return false };
    drive(&map);
    true
}

/// A map built field by field from the bytes (`arbitrary`), so the fuzzer
/// reaches validation and the simulator rather than the TOML syntax.
pub fn map_structured(data: &[u8]) -> bool {
    let Ok(m) = FuzzMap::arbitrary_take_rest(Unstructured::new(data)) else { return false };
    let map = m.to_map();
    // Through the file format: what its validation accepts must drive.
    let Ok(text) = toml::to_string(&map) else { return false };
    let Ok(parsed) = Map::from_toml_str(&text, "fuzz.toml") else { return false };
    drive(&parsed);
    true
}

/// A small valid PGM for the YAML target's `image:`.
const PGM_4X4: &[u8] = b"P2\n4 4\n255\n254 254 254 254\n254 0 0 254\n254 254 254 254\n254 254 254 254\n";

/// A ROS map_server YAML (its `image:` may name `map.pgm`, a valid 4 × 4).
pub fn ros_yaml(data: &[u8]) -> bool {
    let s = Scratch::new();
    s.file("map.pgm", PGM_4X4);
    load_and_drive(&s.file("map.yaml", data))
}

/// A PGM named by a fixed, valid map_server YAML.
pub fn pgm(data: &[u8]) -> bool {
    let s = Scratch::new();
    s.file("map.pgm", data);
    let yaml = "image: map.pgm\nresolution: 0.5\norigin: [0.0, 0.0, 0.0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\n";
    load_and_drive(&s.file("map.yaml", yaml.as_bytes()))
}

/// A BARN `grid_N.txt` (no reference path: the fallback pair).
pub fn barn_grid(data: &[u8]) -> bool {
    let s = Scratch::new();
    load_and_drive(&s.file("grid/grid_0.txt", data))
}

/// A BARN reference path `.npy` beside a free grid.
pub fn barn_path(data: &[u8]) -> bool {
    let s = Scratch::new();
    let free = "0".repeat(ftrnav_map::import::barn::SIZE) + "\n";
    s.file("path/path_0.npy", data);
    load_and_drive(&s.file("grid/grid_0.txt", free.repeat(ftrnav_map::import::barn::SIZE).as_bytes()))
}

/// A MovingAI `.map`.
pub fn movingai_map(data: &[u8]) -> bool {
    let s = Scratch::new();
    load_and_drive(&s.file("fuzz.map", data))
}

/// A MovingAI `.scen`; the map it names may be `m.map`, a valid 8 × 8.
pub fn movingai_scen(data: &[u8]) -> bool {
    let s = Scratch::new();
    let grid = "type octile\nheight 8\nwidth 8\nmap\n".to_string()
        + &"........\n".repeat(3)
        + "..@@@@..\n"
        + &"........\n".repeat(4);
    s.file("m.map", grid.as_bytes());
    load_and_drive(&s.file("fuzz.scen", data))
}

/// A dataset MCAP (`collect`'s output, `pretrain`'s input).
pub fn dataset_mcap(data: &[u8]) -> bool {
    let s = Scratch::new();
    let Ok(d) = ftrnav_data::Dataset::read_mcap(&s.file("d.mcap", data)) else { return false };
    for split in [ftrnav_data::Split::Train, ftrnav_data::Split::Test] {
        let _ = d.stats(split);
    }
    true
}

/// An episode log MCAP (`--record`'s output).
pub fn log_mcap(data: &[u8]) -> bool {
    let s = Scratch::new();
    let Ok(log) = ftrnav_data::read_log(&s.file("l.mcap", data)) else { return false };
    let _ = ftrnav_data::log_summary(&log);
    true
}

/// A model folder: the first 4 bytes (little-endian) give the length of
/// `model.json`, the rest is `model.safetensors`. An accepted model is run
/// for a few decisions on zero, large and NaN inputs, on f32 and on int8
/// weights, alone and as the lanes of a lockstep batch.
pub fn model_folder(data: &[u8]) -> bool {
    let Some((len, rest)) = data.split_first_chunk::<4>() else { return false };
    let n = (u32::from_le_bytes(*len) as usize).min(rest.len());
    let (json, weights) = rest.split_at(n);
    let s = Scratch::new();
    s.file("m/model.json", json);
    s.file("m/model.safetensors", weights);
    let Ok(model) = ftrnav_lstm::Model::load(&s.0.join("m")) else { return false };
    let width = model.input().width();
    let rows = [vec![0.0f32; width], vec![1e6f32; width], vec![f32::NAN; width]];
    for weights in ftrnav_lstm::Precision::ALL {
        let mut planner = ftrnav_lstm::FastPlanner::with_weights(&model, "fuzz", weights);
        for row in &rows {
            let _ = planner.predict(row);
        }
        // The same model in a lockstep batch: three lanes, then one.
        let mut batch = ftrnav_lstm::LockstepPlanner::new(&planner, 3);
        let mut out = [0.0f32; 3];
        batch.predict(&[2, 0, 1], &rows.concat(), &mut out);
        batch.predict(&[1], &rows[0], &mut out);
    }
    true
}

/// The settings a user types: `--hidden` layer strings, controller names
/// (with `+shield` / `+seen` suffixes), `--generated` items (`KIND=N`)
/// and a start and goal (`x,y[,θ] x,y`, as `run --start --goal` parses
/// them, driven on a shipped map). Lines of the input are tried as each;
/// true when any was accepted as any of them.
pub fn cli_values(data: &[u8]) -> bool {
    let Ok(text) = std::str::from_utf8(data) else { return false };
    let mut accepted = false;
    for line in text.lines().take(8) {
        accepted |= line.parse::<ftrnav_lstm::Arch>().is_ok();
        if let Ok(factory) = ftrnav_controllers::controller(line, Some(Path::new("/nonexistent-model"))) {
            accepted |= !factory.make().name().is_empty();
        }
        accepted |= ftrnav_map::WorldKind::parse_count(line).is_ok();
        // A start and a goal, as `run --start S --goal G` takes them.
        let Some((start, goal)) = line.split_once(' ') else { continue };
        if let Ok(choice) = TaskChoice::parse(start, goal) {
            let map = ftrnav_map::shipped::load("empty").expect("the empty map ships");
            if let Ok(task) = StartGoal::choose(&map, &choice) {
                accepted = true;
                let Ok(mut world) = World::new(&map) else { continue };
                let mut fl = ftrnav_fuzzy::by_name("fl").expect("FL is registered");
                let _ = run_episode(&mut world, &StartGoal { max_steps: Some(DRIVE_STEPS), ..task }, &mut fl, 0);
            }
        }
    }
    accepted
}

/// A map as the structure-aware target builds it.
#[derive(Debug, Arbitrary)]
pub struct FuzzMap {
    size: (u8, u8),
    obstacles: Vec<FuzzShape>,
    pairs: Vec<([i8; 2], [i8; 2])>,
    radius: Option<u8>,
}

/// One obstacle of a [`FuzzMap`] (coordinates in quarter metres).
#[derive(Debug, Arbitrary)]
pub enum FuzzShape {
    /// A box.
    Box([i16; 2], [u8; 2], i16),
    /// A disc.
    Disc([i16; 2], u8),
    /// A wall.
    Wall([i16; 2], [i16; 2], u8),
    /// A polygon.
    Polygon(Vec<[i16; 2]>),
}

impl FuzzMap {
    /// The map, in metres.
    pub fn to_map(&self) -> Map {
        let q = |v: i16| f32::from(v) * 0.25;
        let w = f32::from(self.size.0.max(1)) * 0.25;
        let h = f32::from(self.size.1.max(1)) * 0.25;
        let mut map = Map::new("fuzz", [0.0, 0.0], [w, h]);
        for s in self.obstacles.iter().take(64) {
            map.obstacles.push(match s {
                FuzzShape::Box(c, size, angle) => Shape::Box {
                    center: [q(c[0]), q(c[1])],
                    size: [f32::from(size[0]) * 0.25, f32::from(size[1]) * 0.25],
                    angle_deg: f32::from(*angle),
                },
                FuzzShape::Disc(c, r) => Shape::Disc { center: [q(c[0]), q(c[1])], radius: f32::from(*r) * 0.25 },
                FuzzShape::Wall(a, b, t) => {
                    Shape::Wall { from: [q(a[0]), q(a[1])], to: [q(b[0]), q(b[1])], thickness: f32::from(*t) * 0.05 }
                }
                FuzzShape::Polygon(points) => {
                    Shape::Polygon { points: points.iter().take(32).map(|p| [q(p[0]), q(p[1])]).collect() }
                }
            });
        }
        for (s, g) in self.pairs.iter().take(4) {
            let m = |v: i8| f32::from(v) * 0.25;
            map.pairs.push(ftrnav_map::Pair {
                start: [m(s[0]), m(s[1])],
                heading_deg: None,
                goal: [m(g[0]), m(g[1])],
                reference_path: None,
                optimal_length: None,
            });
        }
        if let Some(r) = self.radius {
            map.robot = Some(ftrnav_map::RobotProfile { radius: f32::from(r) * 0.01, ..Default::default() });
        }
        map
    }
}
