//! Benchmark suites: which maps, which start–goal tasks, which seeds.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ftrnav_baselines::metrics::{DEFAULT_RESOLUTION, InflatedGrid};
use ftrnav_map::mix_seed;
use ftrnav_map::{Map, Sampler, Split, StartGoal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::EvalError;

/// The kinds of suite `ftrnav evaluate --suite` knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SuiteKind {
    /// The six Fig. 19 maps, one episode each (Table 9).
    PaperStatic,
    /// The home floor plan's seeded pairs (Table 10).
    Home,
    /// Fig. 22's moving obstacles at scaled speeds.
    Dynamic,
    /// BARN grids with their reference paths and the BARN score (every
    /// world of the folder, all splits).
    Barn,
    /// The BARN worlds of the train split (index ≡ 1, 2, 3 mod 6).
    BarnTrain,
    /// The BARN worlds of the validation split (index ≡ 4 mod 6).
    BarnVal,
    /// The BARN worlds of the test split (index ≡ 5, 0 mod 6).
    BarnTest,
    /// `fig10-success-test`'s 100 seeded pairs: the validation scenario
    /// that `pretrain` and `refine` select on.
    Fig10,
    /// Procedural worlds of the validation split
    /// ([`ftrnav_map::generate`], `mixed`, `GENERATED_VAL_WORLDS` worlds).
    GenVal,
    /// Procedural worlds of the test split (`GENERATED_TEST_WORLDS`).
    GenTest,
    /// Procedural `grid` and `warehouse` worlds (alternating) of the
    /// validation split: the structure of MovingAI grids and building maps.
    GridVal,
    /// The same kinds of the test split.
    GridTest,
    /// MovingAI maps and scenarios.
    Movingai,
    /// ROS `map_server` maps.
    Rosmap,
    /// Procedural `clutter` and `rooms` worlds of the validation split with
    /// [`DYNAMIC_MOVERS`] moving boxes ([`ftrnav_map::add_movers`]) at the
    /// [`DYNAMIC_FACTORS`] speeds: where mover handling is chosen.
    DynVal,
    /// [`DYNAMIC_VAL2_WORLDS`] further worlds of the same kind and split,
    /// none of them in `dyn-val`: a larger, fresh validation set to
    /// confirm a choice made on `dyn-val` before the test split is run.
    DynVal2,
    /// The same of the test split.
    DynTest,
    /// Procedural 64 m `building` worlds of the validation split
    /// ([`BUILDING_WORLDS`] worlds, [`BUILDING_PAIRS`] pairs each), with
    /// step budgets scaled to the path ([`task_budget`]): where global
    /// planning is chosen.
    BuildingVal,
    /// The same of the test split.
    BuildingTest,
}

impl SuiteKind {
    /// Every kind, in the order reports list them.
    pub const ALL: [SuiteKind; 19] = [
        SuiteKind::PaperStatic,
        SuiteKind::Home,
        SuiteKind::Dynamic,
        SuiteKind::Barn,
        SuiteKind::Movingai,
        SuiteKind::Rosmap,
        SuiteKind::BarnTrain,
        SuiteKind::BarnVal,
        SuiteKind::BarnTest,
        SuiteKind::Fig10,
        SuiteKind::GenVal,
        SuiteKind::GenTest,
        SuiteKind::GridVal,
        SuiteKind::GridTest,
        SuiteKind::DynVal,
        SuiteKind::DynVal2,
        SuiteKind::DynTest,
        SuiteKind::BuildingVal,
        SuiteKind::BuildingTest,
    ];

    /// The name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            SuiteKind::PaperStatic => "paper-static",
            SuiteKind::Home => "home",
            SuiteKind::Dynamic => "dynamic",
            SuiteKind::Barn => "barn",
            SuiteKind::Movingai => "movingai",
            SuiteKind::Rosmap => "rosmap",
            SuiteKind::BarnTrain => "barn-train",
            SuiteKind::BarnVal => "barn-val",
            SuiteKind::BarnTest => "barn-test",
            SuiteKind::Fig10 => "fig10",
            SuiteKind::GenVal => "gen-val",
            SuiteKind::GenTest => "gen-test",
            SuiteKind::GridVal => "grid-val",
            SuiteKind::GridTest => "grid-test",
            SuiteKind::DynVal => "dyn-val",
            SuiteKind::DynVal2 => "dyn-val2",
            SuiteKind::DynTest => "dyn-test",
            SuiteKind::BuildingVal => "building-val",
            SuiteKind::BuildingTest => "building-test",
        }
    }

    /// The protocol split of every task of the suite (`None` for `barn`,
    /// which mixes all three; see [`ftrnav_map::split`]).
    pub fn split(self) -> Option<Split> {
        match self {
            SuiteKind::BarnTrain => Some(Split::Train),
            SuiteKind::BarnVal
            | SuiteKind::Fig10
            | SuiteKind::GenVal
            | SuiteKind::GridVal
            | SuiteKind::DynVal
            | SuiteKind::DynVal2
            | SuiteKind::BuildingVal => Some(Split::Validation),
            SuiteKind::Barn => None,
            SuiteKind::PaperStatic
            | SuiteKind::Home
            | SuiteKind::Dynamic
            | SuiteKind::BarnTest
            | SuiteKind::GenTest
            | SuiteKind::GridTest
            | SuiteKind::DynTest
            | SuiteKind::BuildingTest
            | SuiteKind::Movingai
            | SuiteKind::Rosmap => Some(Split::Test),
        }
    }

    /// True for the BARN suites.
    pub fn is_barn(self) -> bool {
        matches!(self, SuiteKind::Barn | SuiteKind::BarnTrain | SuiteKind::BarnVal | SuiteKind::BarnTest)
    }

    /// True for the suites on large or external maps, whose tasks get a
    /// step budget scaled to their path ([`task_budget`]): `movingai`,
    /// `rosmap`, `building-*`. The paper's suites, BARN and the 30 m
    /// procedural ones keep the robot profile's 150 steps.
    pub fn scales_budget(self) -> bool {
        matches!(self, SuiteKind::Movingai | SuiteKind::Rosmap | SuiteKind::BuildingVal | SuiteKind::BuildingTest)
    }

    /// The kind called `name`.
    pub fn from_name(name: &str) -> Option<SuiteKind> {
        SuiteKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// A number mixed into the episode seeds, so two suites never share one.
    fn tag(self) -> u64 {
        self as u64 + 1
    }
}

/// One episode's task within a suite, shared by every controller.
#[derive(Debug, Clone, PartialEq)]
pub struct SuiteTask {
    /// Start pose and goal.
    pub task: StartGoal,
    /// Seed of the episode (sensor noise; see [`episode_seed`]).
    pub seed: u64,
    /// Length of the A* shortest path on the known map inflated by the
    /// robot radius (m), the `ℓ` of SPL; `None` when the goal is not
    /// reachable on that grid. Computed once per task.
    pub shortest_length: Option<f32>,
    /// The source's own reference length (m), where it has one: BARN's
    /// `path_N.npy`, a MovingAI scenario's optimal length.
    pub reference_length: Option<f32>,
}

/// One map of a suite with its tasks.
#[derive(Debug, Clone)]
pub struct SuiteMap {
    /// The map (for `dynamic`, a copy with the movers' speeds scaled).
    pub map: Map,
    /// The movers' speed factor (relative to the robot's mean speed) of a
    /// `dynamic` copy.
    pub speed_factor: Option<f32>,
    /// The tasks, in order.
    pub tasks: Vec<SuiteTask>,
}

/// The BARN score's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BarnSettings {
    /// Metres per BARN cell.
    pub scale: f32,
    /// The `k` of `clip(T, k·T_opt, 8·T_opt)`.
    pub k: f32,
    /// The reference speed of `T_opt = reference length / v_ref` (m/step).
    pub v_ref: f32,
}

impl BarnSettings {
    /// The defaults: 1 m per cell, k = 4, and v_ref = the speed law's cap
    /// `speed_cap` of the default robot (0.6 m/step; BARN uses its
    /// robot's 2 m/s).
    pub fn new() -> BarnSettings {
        BarnSettings { scale: DEFAULT_BARN_SCALE, k: 4.0, v_ref: ftrnav_map::RobotProfile::default().speed_cap }
    }

    fn check(&self) -> Result<(), EvalError> {
        let bad = |name: &str, v: f32, what: &str| EvalError::BadSetting {
            name: name.into(),
            reason: format!("must be {what}, got {v}"),
        };
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return Err(bad("barn_scale", self.scale, "a finite number > 0 (m per cell)"));
        }
        if !(self.k.is_finite() && self.k > 0.0 && self.k <= 8.0) {
            return Err(bad("barn_k", self.k, "in (0, 8]"));
        }
        if !(self.v_ref.is_finite() && self.v_ref > 0.0) {
            return Err(bad("v_ref", self.v_ref, "a finite number > 0 (m/step)"));
        }
        Ok(())
    }
}

impl Default for BarnSettings {
    fn default() -> Self {
        BarnSettings::new()
    }
}

/// Default metres per BARN cell. At 1 m/cell the 30 × 30 grid is a
/// 30 m × 30 m field like the paper's maps, and the narrowest BARN gaps
/// (2–3 cells) are 2–3 m: wide enough for the 0.5 m robot, though eq. (9)
/// slows it to a crawl where the beam ahead is under 1.5 m.
pub const DEFAULT_BARN_SCALE: f32 = 1.0;

/// The robot's mean speed the `dynamic` suite scales the movers by
/// (m/step): the speed law's 0.6 m/step cap, close to what FL averages on
/// the Fig. 19 maps (0.58–0.68 m/step).
pub const ROBOT_MEAN_SPEED: f32 = 0.6;

/// The mover speed factors of the `dynamic` sweep (× [`ROBOT_MEAN_SPEED`]).
pub const DYNAMIC_FACTORS: [f32; 3] = [0.5, 1.0, 1.5];

/// Moving boxes asked for in every world of `dyn-val` and `dyn-test`
/// (Fig. 22 has three); a world whose free space has room for fewer keeps
/// those it got (`gen-rooms-900015` of `dyn-test` has one), and the
/// suite's description names it.
pub const DYNAMIC_MOVERS: usize = 3;

/// Worlds of `dyn-val` (each run at every [`DYNAMIC_FACTORS`] speed).
pub const DYNAMIC_VAL_WORLDS: u64 = 20;

/// Worlds of `dyn-val2`: validation worlds `DYNAMIC_VAL_WORLDS ..
/// DYNAMIC_VAL_WORLDS + DYNAMIC_VAL2_WORLDS`, after those of `dyn-val`.
pub const DYNAMIC_VAL2_WORLDS: u64 = 60;

/// Worlds of `dyn-test`.
pub const DYNAMIC_TEST_WORLDS: u64 = 30;

/// The `c` of the scaled step budget [`task_budget`]: a task may take `c`
/// times the steps of its shortest path driven at the speed cap. On
/// `building-val` the successful episodes averaged 0.55–0.57 m/step
/// (DWA+global, lstm-nav+global; APF+global 0.41) with paths 1.13× the
/// shortest, and used at most 80 % (DWA+global) and 65 % (lstm-nav+global)
/// of their budgets.
pub const BUDGET_FACTOR: f32 = 3.0;

/// The step budget of a task with shortest path `length` (m) on a suite
/// that [`SuiteKind::scales_budget`]: `max(base, ceil(c · ℓ / v))` with
/// `c` = [`BUDGET_FACTOR`], `v` the profile's speed cap (0.6 m/step) and
/// `base` its `max_steps` (150); `base` without a length.
pub fn task_budget(profile: &ftrnav_map::RobotProfile, length: Option<f32>) -> usize {
    let base = profile.max_steps;
    length.map_or(base, |l| base.max((BUDGET_FACTOR * l / profile.speed_cap.max(1e-3)).ceil() as usize))
}

/// Worlds of `building-val` and of `building-test`.
pub const BUILDING_WORLDS: u64 = 10;

/// Sampled pairs per `building-*` world (at least
/// [`ftrnav_map::BUILDING_SEPARATION`] apart).
pub const BUILDING_PAIRS: usize = 10;

/// Tasks per map of `movingai` and `rosmap` when `--pairs` is not given.
pub const DEFAULT_SAMPLED_PAIRS: usize = 100;

/// Worlds of the `gen-val` suite.
pub const GENERATED_VAL_WORLDS: u64 = 30;

/// Worlds of the `gen-test` suite.
pub const GENERATED_TEST_WORLDS: u64 = 50;

/// Sampled pairs per generated world (trap worlds add their escape tasks).
pub const GENERATED_PAIRS: usize = 3;

/// A benchmark: maps with their tasks, run by every controller.
#[derive(Debug, Clone)]
pub struct Suite {
    /// Which benchmark.
    pub kind: SuiteKind,
    /// One line saying what it measures.
    pub description: String,
    /// Its maps.
    pub maps: Vec<SuiteMap>,
    /// BARN score settings (`barn` only).
    pub barn: Option<BarnSettings>,
    /// Settings worth reporting (scale, speeds, seeds …), for the JSON.
    pub settings: BTreeMap<String, Value>,
    /// What the reader should know, e.g. a map that was skipped and why.
    pub notes: Vec<String>,
}

/// The seed of episode `task` of map `map` in suite `kind` under the
/// evaluation seed `seed`: the same for every controller, so they all meet
/// the same noise.
pub fn episode_seed(seed: u64, kind: SuiteKind, map: usize, task: usize) -> u64 {
    mix_seed(&[seed, kind.tag(), map as u64, task as u64])
}

/// The map's tasks; with `seed` ≠ 0 its sampler re-draws its pairs from
/// a seed mixed from its own and `seed` (0 keeps the map's own pairs).
fn map_tasks(map: &Map, seed: u64) -> Result<Vec<StartGoal>, EvalError> {
    let mut m = map.clone();
    if seed != 0
        && let Some(s) = &mut m.sampler
    {
        s.seed = mix_seed(&[s.seed, seed]);
    }
    Ok(m.pairs(&m.robot_profile())?)
}

fn inflated(map: &Map) -> Result<InflatedGrid, EvalError> {
    InflatedGrid::new(map, map.robot_profile().radius, DEFAULT_RESOLUTION)
        .map_err(|source| EvalError::ShortestPath { map: map.name.clone(), source })
}

/// A* lengths of `tasks` on `map`, one grid for all, tasks in parallel.
fn shortest_lengths(map: &Map, tasks: &[StartGoal]) -> Result<Vec<Option<f32>>, EvalError> {
    let grid = inflated(map)?;
    shortest_on(&grid, map, tasks)
}

fn shortest_on(grid: &InflatedGrid, map: &Map, tasks: &[StartGoal]) -> Result<Vec<Option<f32>>, EvalError> {
    tasks
        .par_iter()
        .map(|t| {
            grid.shortest_path([t.start.x, t.start.y], t.goal)
                .map(|p| p.map(|p| p.length))
                .map_err(|source| EvalError::ShortestPath { map: map.name.clone(), source })
        })
        .collect()
}

fn suite_map(
    kind: SuiteKind,
    seed: u64,
    index: usize,
    map: Map,
    tasks: Vec<StartGoal>,
    shortest: Vec<Option<f32>>,
) -> SuiteMap {
    let profile = map.robot_profile();
    let tasks = tasks
        .into_iter()
        .zip(shortest)
        .enumerate()
        .map(|(t, (mut task, shortest_length))| {
            if kind.scales_budget() {
                task.max_steps = Some(task_budget(&profile, shortest_length.or(task.optimal_length)));
            }
            SuiteTask {
                seed: episode_seed(seed, kind, index, t),
                reference_length: task.optimal_length,
                task,
                shortest_length,
            }
        })
        .collect();
    SuiteMap { map, speed_factor: None, tasks }
}

impl Suite {
    /// Adds about `density` unmapped obstacles per 100 m² to every map
    /// ([`ftrnav_map::add_unmapped`], seeded from the evaluation seed, the
    /// suite and the map), kept clear of the map's starts and goals, then
    /// recomputes each task's shortest length (and scaled budget) on the
    /// world as it now stands. The map the planners see stays the same.
    pub fn add_unmapped(&mut self, density: f32, seed: u64) -> Result<(), EvalError> {
        if !(density.is_finite() && density >= 0.0) {
            return Err(EvalError::BadSetting {
                name: "unmapped".into(),
                reason: format!("must be a finite number >= 0 (obstacles per 100 m²), got {density}"),
            });
        }
        let mut placed = 0;
        for (i, sm) in self.maps.iter_mut().enumerate() {
            let keep: Vec<[f32; 2]> =
                sm.tasks.iter().flat_map(|t| [[t.task.start.x, t.task.start.y], t.task.goal]).collect();
            let map_seed = mix_seed(&[seed, self.kind.tag(), i as u64, 0x756e6d6170]);
            placed += ftrnav_map::add_unmapped(&mut sm.map, density, map_seed, &keep)?;
            let tasks: Vec<StartGoal> = sm.tasks.iter().map(|t| t.task.clone()).collect();
            let lengths = shortest_lengths(&sm.map, &tasks)?;
            let profile = sm.map.robot_profile();
            for (t, l) in sm.tasks.iter_mut().zip(lengths) {
                t.shortest_length = l;
                if self.kind.scales_budget() {
                    t.task.max_steps = Some(task_budget(&profile, l.or(t.reference_length)));
                }
            }
        }
        self.description.push_str(&format!(
            "; {placed} unmapped obstacles ({density} per 100 m², not in the map the planners see)"
        ));
        self.settings.insert("unmapped_per_100m2".into(), f64::from(density).into());
        Ok(())
    }
}

/// One suite map per speed factor `f` (indices `first`, `first + 1` …):
/// a copy of `map` named `NAME@Fx` whose fastest mover runs at
/// `f · mean_speed` m/step, the others keeping their speeds relative to
/// it, with the same tasks. `map` must have a mover with a speed above 0.
#[allow(clippy::too_many_arguments)]
fn at_speeds(
    kind: SuiteKind,
    seed: u64,
    first: usize,
    map: &Map,
    tasks: &[StartGoal],
    shortest: &[Option<f32>],
    factors: &[f32],
    mean_speed: f32,
) -> Vec<SuiteMap> {
    let fastest = map.movers.iter().map(|m| m.speed).fold(0.0f32, f32::max);
    let at = |(i, &factor): (usize, &f32)| {
        let mut copy = map.clone();
        copy.name = format!("{}@{}x", map.name, factor);
        for m in &mut copy.movers {
            m.speed = m.speed / fastest * factor * mean_speed;
        }
        let mut sm = suite_map(kind, seed, first + i, copy, tasks.to_vec(), shortest.to_vec());
        sm.speed_factor = Some(factor);
        sm
    };
    factors.iter().enumerate().map(at).collect()
}

fn nonempty(suite: Suite) -> Result<Suite, EvalError> {
    if suite.maps.iter().all(|m| m.tasks.is_empty()) {
        return Err(EvalError::Empty { suite: suite.kind.name().into(), reason: "no start–goal task to run".into() });
    }
    Ok(suite)
}

fn cap(limit: Option<usize>, what: &str) -> Result<Option<usize>, EvalError> {
    if limit == Some(0) {
        return Err(EvalError::BadSetting { name: "pairs".into(), reason: format!("must be at least 1 ({what})") });
    }
    Ok(limit)
}

impl Suite {
    /// `paper-static`: one episode per map on each map's first task (the
    /// Fig. 19 maps ship one fixed pair each) → Table 9.
    pub fn paper_static(maps: Vec<Map>, seed: u64) -> Result<Suite, EvalError> {
        let kind = SuiteKind::PaperStatic;
        let mut out = Vec::with_capacity(maps.len());
        for (i, map) in maps.into_iter().enumerate() {
            let tasks: Vec<StartGoal> = map_tasks(&map, seed)?.into_iter().take(1).collect();
            let shortest = shortest_lengths(&map, &tasks)?;
            out.push(suite_map(kind, seed, i, map, tasks, shortest));
        }
        nonempty(Suite {
            kind,
            description: "the Fig. 19 static maps, one episode each (Table 9: path length, mean decision time)".into(),
            maps: out,
            barn: None,
            settings: BTreeMap::from([("seed".into(), seed.into())]),
            notes: Vec::new(),
        })
    }

    /// `home`: the first `limit` (default all, 100 for the shipped map)
    /// seeded pairs of the home floor plan → Table 10.
    pub fn home(map: Map, limit: Option<usize>, seed: u64) -> Result<Suite, EvalError> {
        let what = format!(
            "seeded start–goal pairs on the {} floor plan (Table 10: success rate, mean decision time, time saved \
             vs FL, turning angles)",
            map.name
        );
        Suite::seeded_pairs(SuiteKind::Home, map, limit, seed, &what)
    }

    /// `fig10`: the first `limit` (default all, 100) seeded pairs of the
    /// validation scenario `fig10-success-test`, the one `pretrain`'s
    /// success test and `refine`'s model selection use.
    pub fn fig10(map: Map, limit: Option<usize>, seed: u64) -> Result<Suite, EvalError> {
        let what = format!("seeded start–goal pairs on {} (the validation scenario of §4.4)", map.name);
        Suite::seeded_pairs(SuiteKind::Fig10, map, limit, seed, &what)
    }

    fn seeded_pairs(
        kind: SuiteKind,
        map: Map,
        limit: Option<usize>,
        seed: u64,
        what: &str,
    ) -> Result<Suite, EvalError> {
        let limit = cap(limit, "pairs")?;
        let tasks: Vec<StartGoal> = map_tasks(&map, seed)?.into_iter().take(limit.unwrap_or(usize::MAX)).collect();
        let shortest = shortest_lengths(&map, &tasks)?;
        let n = tasks.len();
        nonempty(Suite {
            kind,
            description: format!("{n} {what}"),
            maps: vec![suite_map(kind, seed, 0, map, tasks, shortest)],
            barn: None,
            settings: BTreeMap::from([("seed".into(), seed.into()), ("pairs".into(), n.into())]),
            notes: Vec::new(),
        })
    }

    /// `dynamic`: the map's tasks (Fig. 22: its fixed pair, then its
    /// sampled ones; at most `limit`) on one copy of the map per factor in
    /// `factors`. In the copy for factor `f` the fastest mover runs at
    /// `f · mean_speed` and the others keep their speeds relative to it,
    /// so at 1× every mover is at most as fast as the robot's mean speed
    /// (the paper's §6.2 setting) and at 1.5× the fastest outruns it.
    pub fn dynamic(
        map: Map,
        factors: &[f32],
        mean_speed: f32,
        limit: Option<usize>,
        seed: u64,
    ) -> Result<Suite, EvalError> {
        let kind = SuiteKind::Dynamic;
        let limit = cap(limit, "dynamic pairs")?;
        if factors.is_empty() || factors.iter().any(|f| !(f.is_finite() && *f >= 0.0)) {
            return Err(EvalError::BadSetting {
                name: "speed factors".into(),
                reason: format!("need at least one finite factor >= 0, got {factors:?}"),
            });
        }
        if !(mean_speed.is_finite() && mean_speed > 0.0) {
            return Err(EvalError::BadSetting {
                name: "robot mean speed".into(),
                reason: format!("must be a finite number > 0 (m/step), got {mean_speed}"),
            });
        }
        let fastest = map.movers.iter().map(|m| m.speed).fold(0.0f32, f32::max);
        if fastest <= 0.0 {
            return Err(EvalError::Empty {
                suite: kind.name().into(),
                reason: format!("{} has no moving obstacle to scale", map.name),
            });
        }
        let tasks: Vec<StartGoal> = map_tasks(&map, seed)?.into_iter().take(limit.unwrap_or(usize::MAX)).collect();
        // The movers do not change the static map: one A* per task.
        let shortest = shortest_lengths(&map, &tasks)?;
        let n = tasks.len();
        let maps = at_speeds(kind, seed, 0, &map, &tasks, &shortest, factors, mean_speed);
        nonempty(Suite {
            kind,
            description: format!(
                "{n} start–goal pairs on {} with the movers' speeds scaled so the fastest runs at {} × the \
                 robot's mean speed ({mean_speed} m/step)",
                map.name,
                factors.iter().map(|f| format!("{f}")).collect::<Vec<_>>().join(" / "),
            ),
            maps,
            barn: None,
            settings: BTreeMap::from([
                ("seed".into(), seed.into()),
                ("pairs".into(), n.into()),
                ("robot_mean_speed".into(), f64::from(mean_speed).into()),
                ("speed_factors".into(), factors.iter().map(|&f| f64::from(f)).collect::<Vec<f64>>().into()),
            ]),
            notes: Vec::new(),
        })
    }

    /// `barn`: the BARN grids in `dir` (`grid_N.txt`, in order of N; the
    /// first `limit` worlds), imported at `settings.scale` m/cell with the
    /// importer's pair: start and goal at the ends of the world's own
    /// reference path (`path_N.npy`), which also gives `T_opt`.
    ///
    /// `kind` picks the worlds by split: [`SuiteKind::Barn`] takes them
    /// all, `BarnTrain` / `BarnVal` / `BarnTest` those of its split
    /// ([`Split::of_barn_index`]).
    pub fn barn(
        kind: SuiteKind,
        dir: &Path,
        settings: BarnSettings,
        limit: Option<usize>,
        seed: u64,
    ) -> Result<Suite, EvalError> {
        if !kind.is_barn() {
            return Err(EvalError::BadSetting {
                name: "suite".into(),
                reason: format!("{} is not a BARN suite", kind.name()),
            });
        }
        settings.check()?;
        let limit = cap(limit, "BARN worlds")?;
        let mut files = barn_files(dir)?;
        if let Some(split) = kind.split() {
            files.retain(|(n, _)| Split::of_barn_index(*n) == split);
        }
        let mut files: Vec<PathBuf> = files.into_iter().map(|(_, p)| p).collect();
        files.truncate(limit.unwrap_or(usize::MAX));
        if files.is_empty() {
            return Err(EvalError::Empty {
                suite: kind.name().into(),
                reason: format!(
                    "no grid_N.txt files{} in {}",
                    kind.split().map_or(String::new(), |s| format!(" of the {s} split")),
                    dir.display()
                ),
            });
        }
        let built: Vec<(Map, Vec<StartGoal>, Vec<Option<f32>>)> = files
            .par_iter()
            .map(|f| {
                let map = ftrnav_map::load(f, Some(settings.scale))?;
                let tasks: Vec<StartGoal> = map_tasks(&map, seed)?.into_iter().take(1).collect();
                let shortest = shortest_lengths(&map, &tasks)?;
                Ok((map, tasks, shortest))
            })
            .collect::<Result<_, EvalError>>()?;
        let n = built.len();
        let maps: Vec<SuiteMap> =
            built.into_iter().enumerate().map(|(i, (m, t, s))| suite_map(kind, seed, i, m, t, s)).collect();
        let mut notes = Vec::new();
        let no_reference = maps.iter().flat_map(|m| &m.tasks).filter(|t| t.reference_length.is_none()).count();
        if no_reference > 0 {
            notes.push(format!("{no_reference} worlds have no path_N.npy: their T_opt uses the A* length instead"));
        }
        // T ≤ the step budget: where k·T_opt is larger, every success
        // scores exactly 1/k and the score stops ranking speed.
        let saturated = maps
            .iter()
            .flat_map(|m| m.tasks.iter().map(move |t| (m, t)))
            .filter(|(m, t)| {
                t.reference_length.or(t.shortest_length).is_some_and(|r| {
                    f64::from(settings.k) * f64::from(r) / f64::from(settings.v_ref)
                        >= m.map.robot_profile().max_steps as f64
                })
            })
            .count();
        if saturated > 0 {
            notes.push(format!(
                "on {saturated} of {n} worlds k·T_opt is at least the {}-step budget, so any success there scores \
                 exactly 1/k = {:.3}; a smaller k (`barn_k`) makes the score rank speed",
                ftrnav_map::RobotProfile::default().max_steps,
                1.0 / settings.k
            ));
        }
        nonempty(Suite {
            kind,
            description: format!(
                "{n} BARN worlds at {} m per cell (a {} m field), start and goal at the ends of each world's \
                 reference path; BARN score success · T_opt / clip(T, {}·T_opt, 8·T_opt), T_opt = reference \
                 length / {} m/step, T = steps",
                settings.scale,
                30.0 * settings.scale,
                settings.k,
                settings.v_ref
            ),
            maps,
            barn: Some(settings),
            settings: BTreeMap::from([
                ("seed".into(), seed.into()),
                ("worlds".into(), n.into()),
                ("dir".into(), dir.display().to_string().into()),
                ("scale_m_per_cell".into(), f64::from(settings.scale).into()),
                ("k".into(), f64::from(settings.k).into()),
                ("v_ref_m_per_step".into(), f64::from(settings.v_ref).into()),
            ]),
            notes,
        })
    }

    /// `movingai` or `rosmap`: for each map, its own pairs (a MovingAI
    /// `.scen`'s, at most `pairs`), or else `pairs` seeded samples. Samples
    /// are drawn in the bounding box of the map's free space, at least
    /// min(10 m, 0.4 × its diagonal) apart, and only pairs joined by an A*
    /// path are kept (a ROS map's free space may come in pieces).
    pub fn sampled(kind: SuiteKind, maps: Vec<Map>, pairs: Option<usize>, seed: u64) -> Result<Suite, EvalError> {
        let pairs = cap(pairs, "pairs per map")?.unwrap_or(DEFAULT_SAMPLED_PAIRS);
        if maps.is_empty() {
            return Err(EvalError::Empty { suite: kind.name().into(), reason: "no map file given".into() });
        }
        let mut out = Vec::with_capacity(maps.len());
        let mut notes = Vec::new();
        for (i, map) in maps.into_iter().enumerate() {
            let grid = inflated(&map)?;
            let own = map.pairs(&map.robot_profile())?;
            let tasks: Vec<StartGoal> = if own.is_empty() {
                let Some((lo, hi)) = free_box(&grid) else {
                    notes.push(format!("{}: skipped: no free space for the robot", map.name));
                    continue;
                };
                let diag = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2)).sqrt();
                let mut sampler = Sampler::new(pairs * 3, mix_seed(&[seed, kind.tag(), i as u64]));
                sampler.region = Some([lo, hi]);
                sampler.min_separation = (0.4 * diag).min(10.0);
                let mut m = map.clone();
                m.sampler = Some(sampler);
                // A map too cramped for the robot (the TurtleBot3 arena's
                // 1 m pillar lattice for a 0.5 m robot) is skipped, not fatal.
                let drawn = match m.pairs(&m.robot_profile()) {
                    Ok(d) => d,
                    Err(e) => {
                        notes.push(format!("{}: skipped: {e}", map.name));
                        continue;
                    }
                };
                let lengths = shortest_on(&grid, &map, &drawn)?;
                drawn.into_iter().zip(lengths).filter(|(_, l)| l.is_some()).map(|(t, _)| t).take(pairs).collect()
            } else {
                own.into_iter().take(pairs).collect()
            };
            if tasks.is_empty() {
                notes.push(format!("{}: skipped: no start–goal pair joined by a path", map.name));
                continue;
            }
            let index = out.len();
            let shortest = shortest_on(&grid, &map, &tasks)?;
            let cut_off: Vec<String> =
                shortest.iter().enumerate().filter(|(_, l)| l.is_none()).map(|(k, _)| k.to_string()).collect();
            if !cut_off.is_empty() {
                notes.push(format!(
                    "{}: pair {}: no path joins start and goal on the map (A*), so no controller can succeed",
                    map.name,
                    cut_off.join(", ")
                ));
            }
            out.push(suite_map(kind, seed, index, map, tasks, shortest));
        }
        let names: Vec<String> = out.iter().map(|m| m.map.name.clone()).collect();
        let episodes: usize = out.iter().map(|m| m.tasks.len()).sum();
        if out.is_empty() {
            return Err(EvalError::Empty { suite: kind.name().into(), reason: notes.join("; ") });
        }
        nonempty(Suite {
            kind,
            description: format!("{episodes} start–goal pairs on {}", names.join(", ")),
            maps: out,
            barn: None,
            settings: BTreeMap::from([
                ("seed".into(), seed.into()),
                ("pairs_per_map".into(), pairs.into()),
                ("maps".into(), names.into()),
            ]),
            notes,
        })
    }

    /// `gen-val`, `gen-test`, `grid-val`, `grid-test`, `dyn-val` or
    /// `dyn-test`: the fixed procedural worlds of the split
    /// ([`ftrnav_map::world_seed`]), `mixed` kind (`gen-*`), `grid` and
    /// `warehouse` in turn (`grid-*`) or `clutter` and `rooms` in turn with
    /// [`DYNAMIC_MOVERS`] movers, each world once per [`DYNAMIC_FACTORS`]
    /// speed as in `dynamic` (`dyn-*`),
    /// `GENERATED_PAIRS` sampled pairs each plus a trap world's escape
    /// tasks, only pairs joined by an A* path. `worlds` caps the number of
    /// worlds.
    pub fn generated(kind: SuiteKind, worlds: Option<usize>, seed: u64) -> Result<Suite, EvalError> {
        use ftrnav_map::WorldKind;
        let (split, count) = match kind {
            SuiteKind::GenVal | SuiteKind::GridVal => (Split::Validation, GENERATED_VAL_WORLDS),
            SuiteKind::DynVal => (Split::Validation, DYNAMIC_VAL_WORLDS),
            SuiteKind::DynVal2 => (Split::Validation, DYNAMIC_VAL2_WORLDS),
            SuiteKind::DynTest => (Split::Test, DYNAMIC_TEST_WORLDS),
            SuiteKind::BuildingVal => (Split::Validation, BUILDING_WORLDS),
            SuiteKind::BuildingTest => (Split::Test, BUILDING_WORLDS),
            _ => (Split::Test, GENERATED_TEST_WORLDS),
        };
        // `dyn-val2` continues the validation worlds where `dyn-val` stops.
        let first = if kind == SuiteKind::DynVal2 { DYNAMIC_VAL_WORLDS } else { 0 };
        let kinds: &[WorldKind] = match kind {
            SuiteKind::GridVal | SuiteKind::GridTest => &[WorldKind::Grid, WorldKind::Warehouse],
            SuiteKind::DynVal | SuiteKind::DynVal2 | SuiteKind::DynTest => &[WorldKind::Clutter, WorldKind::Rooms],
            SuiteKind::BuildingVal | SuiteKind::BuildingTest => &[WorldKind::Building],
            _ => &[WorldKind::Mixed],
        };
        let pairs = if kinds == [WorldKind::Building] { BUILDING_PAIRS } else { GENERATED_PAIRS };
        let dynamic = matches!(kind, SuiteKind::DynVal | SuiteKind::DynVal2 | SuiteKind::DynTest);
        let count = worlds.map_or(count, |w| (w as u64).min(count));
        let mut out = Vec::new();
        for k in first..first + count {
            let world_kind = kinds[k as usize % kinds.len()];
            let world_seed = ftrnav_map::world_seed(split, k, 0);
            let mut map = ftrnav_map::generate(world_kind, world_seed, pairs, split);
            if dynamic && ftrnav_map::add_movers(&mut map, DYNAMIC_MOVERS, world_seed) == 0 {
                continue;
            }
            let drawn = map.pairs(&map.robot_profile())?;
            let lengths = shortest_lengths(&map, &drawn)?;
            let (tasks, shortest): (Vec<StartGoal>, Vec<Option<f32>>) =
                drawn.into_iter().zip(lengths).filter(|(_, l)| l.is_some()).unzip();
            if tasks.is_empty() {
                continue;
            }
            if dynamic {
                let first = out.len();
                out.extend(at_speeds(
                    kind,
                    seed,
                    first,
                    &map,
                    &tasks,
                    &shortest,
                    &crate::DYNAMIC_FACTORS,
                    ROBOT_MEAN_SPEED,
                ));
            } else {
                let index = out.len();
                out.push(suite_map(kind, seed, index, map, tasks, shortest));
            }
        }
        let episodes: usize = out.iter().map(|m| m.tasks.len()).sum();
        let (worlds, speeds) = if dynamic {
            let f = crate::DYNAMIC_FACTORS.map(|f| format!("{f}")).join(" / ");
            let step = crate::DYNAMIC_FACTORS.len();
            let short: Vec<&str> = out
                .iter()
                .step_by(step)
                .filter(|m| m.map.movers.len() < DYNAMIC_MOVERS)
                .map(|m| m.map.name.split('@').next().unwrap_or_default())
                .collect();
            let fewer = if short.is_empty() { String::new() } else { format!(" (fewer in {})", short.join(", ")) };
            (out.len() / step, format!(", {DYNAMIC_MOVERS} movers each{fewer} at {f} × {ROBOT_MEAN_SPEED} m/step"))
        } else {
            (out.len(), String::new())
        };
        nonempty(Suite {
            kind,
            description: format!(
                "{episodes} start–goal pairs on {worlds} procedural worlds of the {} split (`ftrnav map generate --kind {}`){speeds}",
                split.as_str(),
                kinds.iter().map(|k| k.as_str()).collect::<Vec<_>>().join("|")
            ),
            maps: out,
            barn: None,
            settings: BTreeMap::from([("seed".into(), seed.into()), ("worlds".into(), count.into())]),
            notes: Vec::new(),
        })
    }

    /// The suite's name (`home`, `barn` …).
    pub fn name(&self) -> &'static str {
        self.kind.name()
    }

    /// Episodes per controller.
    pub fn episodes(&self) -> usize {
        self.maps.iter().map(|m| m.tasks.len()).sum()
    }
}

/// The bounding box of the free cells of an inflated grid (cell centres).
fn free_box(grid: &InflatedGrid) -> Option<([f32; 2], [f32; 2])> {
    let g = grid.grid();
    let mut lo = [f32::INFINITY; 2];
    let mut hi = [f32::NEG_INFINITY; 2];
    for (i, &occupied) in g.cells().iter().enumerate() {
        if !occupied {
            let c = g.cell_center(i % g.width, i / g.width);
            for k in 0..2 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
    }
    // The sampler needs a non-empty rectangle.
    (lo[0] < hi[0] && lo[1] < hi[1]).then_some((lo, hi))
}

/// The BARN grid files in `dir` (`grid_N.txt`) with their N, in
/// increasing N.
pub fn barn_files(dir: &Path) -> Result<Vec<(u64, PathBuf)>, EvalError> {
    let io = |source| EvalError::Io { path: dir.to_path_buf(), source };
    let mut files: Vec<(u64, PathBuf)> = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let path = entry.map_err(io)?.path();
        let n = path
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.strip_prefix("grid_"))
            .and_then(|n| n.strip_suffix(".txt"))
            .and_then(|n| n.parse::<u64>().ok());
        if let Some(n) = n {
            files.push((n, path));
        }
    }
    files.sort();
    Ok(files)
}
