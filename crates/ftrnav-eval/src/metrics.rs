//! Per-episode rows and their aggregation per suite and controller.

use ftrnav_world::{EpisodeRecord, Outcome};
use serde::{Deserialize, Serialize};

use crate::failure::{FailureCounts, FailureKind, MoverContact};
use crate::suite::{BarnSettings, SuiteTask};

/// One episode as the JSON report lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRow {
    /// The map's name (a `dynamic` copy's name ends in `@<factor>x`).
    pub map: String,
    /// Index of the task in its map's task list.
    pub task: usize,
    /// The episode seed.
    pub seed: u64,
    /// Start position (m).
    pub start: [f32; 2],
    /// Start heading (rad, counter-clockwise from +x).
    pub start_heading_rad: f32,
    /// Goal position (m).
    pub goal: [f32; 2],
    /// `reached`, `collision` or `timeout`.
    pub outcome: Outcome,
    /// Decisions taken.
    pub steps: usize,
    /// Distance driven (m).
    pub path_length: f32,
    /// The A* shortest path on the inflated known map (m), `null` when
    /// the goal is unreachable on that grid.
    pub shortest_length: Option<f32>,
    /// The source's reference length (m), where it has one.
    pub reference_length: Option<f32>,
    /// SPL of this episode: `success · ℓ / max(p, ℓ)`, `null` without ℓ.
    pub spl: Option<f32>,
    /// Largest |ω| of a step (rad).
    pub turn_max_rad: f32,
    /// Mean |ω| per step (rad).
    pub turn_mean_rad: f32,
    /// Mean decision time (µs, wall clock: differs run to run).
    pub decision_us_mean: f64,
    /// The task's own step budget, where its suite scales budgets to the
    /// path ([`crate::task_budget`]); absent: the robot profile's.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub budget: Option<usize>,
    /// Global plans made (`NAME+global`, `astar-seen`: the first and every
    /// replan); absent for a local controller.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub plans: Option<usize>,
    /// The movers' speed factor (`dynamic` only).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub speed_factor: Option<f32>,
    /// The BARN score of this episode (`barn` only).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub barn_score: Option<f64>,
    /// Why it failed ([`crate::failure`]); absent for a success.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub failure: Option<FailureKind>,
    /// How a collision with a mover came about ([`crate::failure::mover_contact`]).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub mover_contact: Option<MoverContact>,
}

impl EpisodeRow {
    /// The row of `rec`, the episode of `task` on `map`; `barn` adds the
    /// BARN score.
    pub fn new(
        rec: &EpisodeRecord,
        map: &ftrnav_map::Map,
        index: usize,
        task: &SuiteTask,
        speed_factor: Option<f32>,
        barn: Option<&BarnSettings>,
    ) -> Self {
        let success = rec.outcome == Outcome::Reached;
        let s = &rec.summary;
        let (failure, mover_contact) = crate::failure::classify_with_contact(rec, map);
        let spl = task.shortest_length.map(|l| ftrnav_baselines::metrics::spl(success, l, s.path_length));
        let barn_score = barn.map(|b| {
            let reference = task.reference_length.or(task.shortest_length);
            reference
                .map_or(0.0, |r| barn_score(success, f64::from(r) / f64::from(b.v_ref), s.steps as f64, b.k.into()))
        });
        EpisodeRow {
            map: rec.map.clone(),
            task: index,
            seed: rec.seed,
            start: [rec.task.start.x, rec.task.start.y],
            start_heading_rad: rec.task.start.theta,
            goal: rec.task.goal,
            outcome: rec.outcome,
            steps: s.steps,
            path_length: s.path_length,
            shortest_length: task.shortest_length,
            reference_length: task.reference_length,
            spl,
            turn_max_rad: s.turn_max,
            turn_mean_rad: s.turn_mean,
            decision_us_mean: s.decision_us_mean,
            budget: task.task.max_steps,
            plans: s.plans,
            speed_factor,
            barn_score,
            failure,
            mover_contact,
        }
    }

    /// Whether the robot reached the goal.
    pub fn reached(&self) -> bool {
        self.outcome == Outcome::Reached
    }
}

/// The BARN Challenge score of one run (Perille et al. 2020; the
/// challenge's metric): `success · T_opt / clip(T, k·T_opt, 8·T_opt)`.
/// 0 for a failure or a `T_opt` that is not a positive number.
pub fn barn_score(success: bool, t_opt: f64, t: f64, k: f64) -> f64 {
    if !(success && t_opt.is_finite() && t_opt > 0.0) {
        return 0.0;
    }
    t_opt / t.clamp(k * t_opt, 8.0 * t_opt)
}

/// The `p`-th percentile (0–100) of sorted values by the nearest-rank
/// method: the smallest value with at least `p` % of the values at or
/// below it. `None` for no values.
pub fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let n = sorted.len();
    let rank = ((p / 100.0) * n as f64).ceil() as usize;
    Some(sorted[rank.clamp(1, n) - 1])
}

/// Outcome rates of a set of rows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rates {
    /// Episodes.
    pub episodes: usize,
    /// Fraction that reached the goal (0–1).
    pub success_rate: f64,
    /// Fraction that ended in a collision (0–1).
    pub collision_rate: f64,
    /// Fraction that ran out of steps (0–1).
    pub timeout_rate: f64,
    /// Mean SPL over the rows with a shortest path, `null` without any.
    pub spl: Option<f64>,
}

impl Rates {
    /// The rates of `rows`.
    pub fn of<'a>(rows: impl IntoIterator<Item = &'a EpisodeRow>) -> Rates {
        let (mut n, mut ok, mut col, mut out, mut spl_n, mut spl_sum) =
            (0usize, 0usize, 0usize, 0usize, 0usize, 0.0f64);
        for r in rows {
            n += 1;
            match r.outcome {
                Outcome::Reached => ok += 1,
                Outcome::Collision => col += 1,
                Outcome::Timeout => out += 1,
            }
            if let Some(s) = r.spl {
                spl_n += 1;
                spl_sum += f64::from(s);
            }
        }
        let frac = |k: usize| if n == 0 { 0.0 } else { k as f64 / n as f64 };
        Rates {
            episodes: n,
            success_rate: frac(ok),
            collision_rate: frac(col),
            timeout_rate: frac(out),
            spl: (spl_n > 0).then(|| spl_sum / spl_n as f64),
        }
    }
}

/// The metrics of one controller on one suite (one entry of the JSON's
/// `results`). Field names are stable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerMetrics {
    /// The suite's name.
    pub suite: String,
    /// The controller's name.
    pub controller: String,
    /// Digest of the controller's model (LSTM controllers).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub model_digest: Option<String>,
    /// Episodes run.
    pub episodes: usize,
    /// Fraction of episodes that reached the goal (0–1).
    pub success_rate: f64,
    /// Wilson 95 % interval of the success rate ([`crate::stats::wilson`]).
    pub success_ci95: [f64; 2],
    /// Fraction that ended in a collision (0–1).
    pub collision_rate: f64,
    /// Wilson 95 % interval of the collision rate.
    pub collision_ci95: [f64; 2],
    /// Fraction that ran out of steps (0–1).
    pub timeout_rate: f64,
    /// The failures by class ([`crate::failure`]).
    pub failures: FailureCounts,
    /// Mean path length of the successful episodes (m); `null` when none
    /// succeeded.
    pub path_length_mean: Option<f64>,
    /// Mean SPL over the episodes with an A* shortest path (failures count
    /// 0); `null` when none has one.
    pub spl: Option<f64>,
    /// Mean steps per episode (all episodes).
    pub steps_mean: f64,
    /// Mean steps of the successful episodes: the time to goal; `null`
    /// when none succeeded.
    #[serde(default)]
    pub steps_to_goal_mean: Option<f64>,
    /// Mean global plans per episode, for a controller with a planner
    /// (`NAME+global`, `astar-seen`).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub plans_mean: Option<f64>,
    /// Mean decision time over every step of every episode (µs).
    pub decision_us_mean: f64,
    /// Median decision time over every step (µs, nearest rank).
    pub decision_us_p50: f64,
    /// 99th percentile of the decision time over every step (µs).
    pub decision_us_p99: f64,
    /// Decision time saved against `fl` on this suite (%), `100·(1 − t/t_FL)`
    /// of the mean decision times (Table 10's column); `null` for `fl`
    /// itself or when `fl` did not run.
    pub decision_time_saved_vs_fl_pct: Option<f64>,
    /// Largest |ω| of any step of any episode (rad).
    pub turn_max_rad: f32,
    /// Mean |ω| over every step of every episode (rad).
    pub turn_mean_rad: f64,
    /// Mean BARN score (`barn` only).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub barn_score: Option<f64>,
    /// Outcome rates per movers' speed factor (`dynamic` only).
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    pub by_speed_factor: Vec<FactorRates>,
    /// Every episode, in task order.
    pub per_episode: Vec<EpisodeRow>,
}

/// Rates at one movers' speed factor of the `dynamic` suite.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FactorRates {
    /// The factor (× the robot's mean speed).
    pub speed_factor: f32,
    /// The rates.
    #[serde(flatten)]
    pub rates: Rates,
}

/// Builds [`ControllerMetrics`] from the episodes of one controller on
/// one suite, added in task order.
#[derive(Debug, Clone, Default)]
pub struct Aggregator {
    rows: Vec<EpisodeRow>,
    /// Every step's decision time (ns).
    decision_ns: Vec<u64>,
    turn_sum: f64,
    turn_max: f32,
    steps: usize,
}

impl Aggregator {
    /// An empty aggregator.
    pub fn new() -> Aggregator {
        Aggregator::default()
    }

    /// Adds one episode: its row, and its steps' decision times and turns.
    pub fn add(&mut self, row: EpisodeRow, rec: &EpisodeRecord) {
        for s in &rec.steps {
            self.decision_ns.push(s.decision_ns);
            let turn = s.action.omega.abs();
            self.turn_sum += f64::from(turn);
            self.turn_max = self.turn_max.max(turn);
        }
        self.steps += rec.steps.len();
        self.rows.push(row);
    }

    /// Adds a row whose steps are summarised only (tests, rows read back):
    /// its mean decision time stands for each of its steps.
    pub fn add_row(&mut self, row: EpisodeRow) {
        let ns = (row.decision_us_mean * 1000.0).round().max(0.0) as u64;
        self.decision_ns.extend(std::iter::repeat_n(ns, row.steps));
        self.turn_sum += f64::from(row.turn_mean_rad) * row.steps as f64;
        self.turn_max = self.turn_max.max(row.turn_max_rad);
        self.steps += row.steps;
        self.rows.push(row);
    }

    /// The metrics. `decision_time_saved_vs_fl_pct` is left `None`
    /// (see [`crate::Report`], which knows FL's time).
    pub fn finish(self, suite: &str, controller: &str, model_digest: Option<String>) -> ControllerMetrics {
        let rates = Rates::of(&self.rows);
        let ok: Vec<&EpisodeRow> = self.rows.iter().filter(|r| r.reached()).collect();
        let path_length_mean =
            (!ok.is_empty()).then(|| ok.iter().map(|r| f64::from(r.path_length)).sum::<f64>() / ok.len() as f64);
        let steps_to_goal_mean =
            (!ok.is_empty()).then(|| ok.iter().map(|r| r.steps as f64).sum::<f64>() / ok.len() as f64);
        let plans: Vec<f64> = self.rows.iter().filter_map(|r| r.plans.map(|p| p as f64)).collect();
        let plans_mean = (!plans.is_empty()).then(|| plans.iter().sum::<f64>() / plans.len() as f64);
        let mut us: Vec<f64> = self.decision_ns.iter().map(|&ns| ns as f64 / 1000.0).collect();
        us.sort_by(f64::total_cmp);
        let n_steps = us.len().max(1) as f64;
        let mut factors: Vec<f32> = self.rows.iter().filter_map(|r| r.speed_factor).collect();
        factors.sort_by(f32::total_cmp);
        factors.dedup();
        let by_speed_factor = factors
            .into_iter()
            .map(|f| FactorRates {
                speed_factor: f,
                rates: Rates::of(self.rows.iter().filter(|r| r.speed_factor == Some(f))),
            })
            .collect();
        let barn: Vec<f64> = self.rows.iter().filter_map(|r| r.barn_score).collect();
        let mut failures = FailureCounts::default();
        for k in self.rows.iter().filter_map(|r| r.failure) {
            failures.add(k);
        }
        for how in self.rows.iter().filter_map(|r| r.mover_contact) {
            failures.add_contact(how);
        }
        let n = rates.episodes;
        let count = |rate: f64| (rate * n as f64).round() as usize;
        let ci = |rate: f64| {
            let (lo, hi) = crate::stats::wilson(count(rate), n);
            [lo, hi]
        };
        ControllerMetrics {
            suite: suite.to_string(),
            controller: controller.to_string(),
            model_digest,
            episodes: rates.episodes,
            success_rate: rates.success_rate,
            success_ci95: ci(rates.success_rate),
            collision_rate: rates.collision_rate,
            collision_ci95: ci(rates.collision_rate),
            timeout_rate: rates.timeout_rate,
            failures,
            path_length_mean,
            spl: rates.spl,
            steps_mean: if self.rows.is_empty() { 0.0 } else { self.steps as f64 / self.rows.len() as f64 },
            steps_to_goal_mean,
            plans_mean,
            decision_us_mean: us.iter().sum::<f64>() / n_steps,
            decision_us_p50: percentile(&us, 50.0).unwrap_or(0.0),
            decision_us_p99: percentile(&us, 99.0).unwrap_or(0.0),
            decision_time_saved_vs_fl_pct: None,
            turn_max_rad: self.turn_max,
            turn_mean_rad: self.turn_sum / n_steps,
            barn_score: (!barn.is_empty()).then(|| barn.iter().sum::<f64>() / barn.len() as f64),
            by_speed_factor,
            per_episode: self.rows,
        }
    }
}
