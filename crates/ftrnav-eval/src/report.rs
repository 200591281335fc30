//! The evaluation report: JSON with stable field names, and markdown
//! tables laid out like the paper's.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use ftrnav_controllers::{ControllerSpec, Missing};

use crate::EvalError;
use crate::failure::{FailureKind, MoverContact};
use crate::metrics::ControllerMetrics;
use crate::stats::{PairedTest, mean_sd};
use crate::suite::{Suite, SuiteKind};

/// The `format` field of the JSON report.
pub const REPORT_FORMAT: &str = "ftrnav.evaluate";
/// The `version` field of the JSON report; bumped when a field changes
/// meaning or disappears (new fields may appear without a bump).
pub const REPORT_VERSION: u32 = 1;

/// What a suite ran on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SuiteInfo {
    /// The suite's name.
    pub suite: String,
    /// Its protocol split (`train`, `validation`, `test`; absent for
    /// `barn`, which mixes them).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub split: Option<ftrnav_map::Split>,
    /// What it measures.
    pub description: String,
    /// Episodes per controller.
    pub episodes: usize,
    /// Its maps' names.
    pub maps: Vec<String>,
    /// Its settings (seed, scale, speeds …).
    pub settings: BTreeMap<String, Value>,
    /// What the reader should know (skipped maps …).
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    pub notes: Vec<String>,
}

/// Everything an evaluation measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Always [`REPORT_FORMAT`].
    pub format: String,
    /// [`REPORT_VERSION`].
    pub version: u32,
    /// The version of the program that wrote it.
    pub program_version: String,
    /// The controllers that ran, in order.
    pub controllers: Vec<String>,
    /// The controllers that were asked for but could not run.
    pub missing: Vec<Missing>,
    /// The suites, in order.
    pub suites: Vec<SuiteInfo>,
    /// One entry per suite and controller (suite-major).
    pub results: Vec<ControllerMetrics>,
    /// Exact paired tests (McNemar) of every two controllers on each
    /// suite's tasks, and of each group of seeds (see [`SeedGroup`])
    /// pooled over its seeds against every other controller.
    #[serde(default)]
    pub paired: Vec<PairedTest>,
    /// Controllers run from several models (`lstm-ftr#1`, `lstm-ftr#2` …,
    /// one per training seed): mean ± sd per suite.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub seeds: Vec<SeedGroup>,
}

/// A controller trained from several seeds, each run as `NAME#k`: its
/// metrics' mean and sample sd over the seeds on one suite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedGroup {
    /// The suite.
    pub suite: String,
    /// The controller's name without `#k`.
    pub controller: String,
    /// The members' names.
    pub members: Vec<String>,
    /// Success rate: `[mean, sd]`.
    pub success_rate: [f64; 2],
    /// Collision rate: `[mean, sd]`.
    pub collision_rate: [f64; 2],
    /// SPL: `[mean, sd]` (members without SPL left out).
    pub spl: Option<[f64; 2]>,
    /// Mean path length of the successes: `[mean, sd]`.
    pub path_length_mean: Option<[f64; 2]>,
}

/// `lstm-ftr#2` → `lstm-ftr`; names without `#` are their own group.
pub fn seed_group(name: &str) -> &str {
    name.split_once('#').map_or(name, |(g, _)| g)
}

/// The suites of `results` in order of first appearance, each with its
/// rows in controller order.
fn by_suite(results: &[ControllerMetrics]) -> Vec<(&str, Vec<&ControllerMetrics>)> {
    let mut out: Vec<(&str, Vec<&ControllerMetrics>)> = Vec::new();
    for r in results {
        match out.iter_mut().find(|(s, _)| *s == r.suite) {
            Some((_, rows)) => rows.push(r),
            None => out.push((r.suite.as_str(), vec![r])),
        }
    }
    out
}

/// The seed groups among `rows` (controllers named `NAME#k`), in order of
/// first appearance, each with its members.
fn seed_members<'a>(rows: &[&'a ControllerMetrics]) -> Vec<(&'a str, Vec<&'a ControllerMetrics>)> {
    let mut out: Vec<(&str, Vec<&ControllerMetrics>)> = Vec::new();
    for r in rows.iter().copied().filter(|r| r.controller.contains('#')) {
        let g = seed_group(&r.controller);
        match out.iter_mut().find(|(x, _)| *x == g) {
            Some((_, members)) => members.push(r),
            None => out.push((g, vec![r])),
        }
    }
    out
}

fn seed_groups(results: &[ControllerMetrics]) -> Vec<SeedGroup> {
    let mut out = Vec::new();
    for (suite, rows) in by_suite(results) {
        for (g, members) in seed_members(&rows) {
            let ms = |f: &dyn Fn(&ControllerMetrics) -> Option<f64>| -> Option<[f64; 2]> {
                let v: Vec<f64> = members.iter().filter_map(|r| f(r)).collect();
                mean_sd(&v).map(|(m, s)| [m, s])
            };
            out.push(SeedGroup {
                suite: suite.to_string(),
                controller: g.to_string(),
                members: members.iter().map(|r| r.controller.clone()).collect(),
                success_rate: ms(&|r| Some(r.success_rate)).unwrap_or([0.0, 0.0]),
                collision_rate: ms(&|r| Some(r.collision_rate)).unwrap_or([0.0, 0.0]),
                spl: ms(&|r| r.spl),
                path_length_mean: ms(&|r| r.path_length_mean),
            });
        }
    }
    out
}

/// Every pair of controllers on each suite; then each seed group pooled
/// over its members (`NAME#*`): against a single controller, every member
/// against it; against a later seed group, member `#k` against its `#k`
/// (the same training seed).
fn paired_tests(results: &[ControllerMetrics]) -> Vec<PairedTest> {
    let ok = |r: &ControllerMetrics| -> Vec<bool> { r.per_episode.iter().map(|e| e.reached()).collect() };
    let seed = |r: &ControllerMetrics| r.controller.rsplit_once('#').map(|(_, k)| k.to_string());
    let mut out = Vec::new();
    for (suite, rows) in by_suite(results) {
        for (i, a) in rows.iter().enumerate() {
            for b in &rows[i + 1..] {
                out.push(PairedTest::new(suite, &a.controller, &b.controller, &ok(a), &ok(b)));
            }
        }
        let groups = seed_members(&rows);
        for (gi, (g, mine)) in groups.iter().enumerate() {
            // Against every single controller: each member against it.
            for other in rows.iter().filter(|r| !r.controller.contains('#')) {
                let (mut a, mut b) = (Vec::new(), Vec::new());
                for m in mine {
                    a.extend(ok(m));
                    b.extend(ok(other));
                }
                out.push(PairedTest::new(suite, &format!("{g}#*"), &other.controller, &a, &b));
            }
            // Against every later group: seed by seed.
            for (h, theirs) in &groups[gi + 1..] {
                let (mut a, mut b) = (Vec::new(), Vec::new());
                for m in mine {
                    if let Some(t) = theirs.iter().find(|t| seed(t) == seed(m)) {
                        a.extend(ok(m));
                        b.extend(ok(t));
                    }
                }
                out.push(PairedTest::new(suite, &format!("{g}#*"), &format!("{h}#*"), &a, &b));
            }
        }
    }
    out
}

impl Report {
    /// A report of `results` (suite-major, controllers in order); fills in
    /// each suite's decision time saved against `fl`.
    pub fn new(suites: &[Suite], controllers: &[ControllerSpec], mut results: Vec<ControllerMetrics>) -> Report {
        let fl: BTreeMap<String, f64> = results
            .iter()
            .filter(|r| r.controller == "fl" && r.decision_us_mean > 0.0)
            .map(|r| (r.suite.clone(), r.decision_us_mean))
            .collect();
        for r in &mut results {
            if r.controller != "fl"
                && let Some(t) = fl.get(&r.suite)
            {
                r.decision_time_saved_vs_fl_pct = Some(100.0 * (1.0 - r.decision_us_mean / t));
            }
        }
        let paired = paired_tests(&results);
        let seeds = seed_groups(&results);
        Report {
            paired,
            seeds,
            format: REPORT_FORMAT.into(),
            version: REPORT_VERSION,
            program_version: env!("CARGO_PKG_VERSION").into(),
            controllers: controllers.iter().map(|c| c.name.clone()).collect(),
            missing: Vec::new(),
            suites: suites
                .iter()
                .map(|s| SuiteInfo {
                    suite: s.name().into(),
                    split: s.kind.split(),
                    description: s.description.clone(),
                    episodes: s.episodes(),
                    maps: s.maps.iter().map(|m| m.map.name.clone()).collect(),
                    settings: s.settings.clone(),
                    notes: s.notes.clone(),
                })
                .collect(),
            results,
        }
    }

    /// The report as pretty-printed JSON.
    pub fn to_json(&self) -> Result<String, EvalError> {
        Ok(serde_json::to_string_pretty(self)?)
    }

    /// The results of one suite, in controller order.
    pub fn suite_results(&self, suite: &str) -> Vec<&ControllerMetrics> {
        self.results.iter().filter(|r| r.suite == suite).collect()
    }

    /// Every suite's tables, then the controllers that did not run.
    pub fn markdown(&self) -> String {
        let mut out = String::new();
        for (i, s) in self.suites.iter().enumerate() {
            if i > 0 {
                out.push('\n');
            }
            out.push_str(&self.suite_markdown(&s.suite));
        }
        if !self.missing.is_empty() {
            out.push_str("\nNot run:\n");
            for m in &self.missing {
                let _ = writeln!(out, "- {}", m.reason);
            }
        }
        out
    }

    /// One suite's tables: the paper's layout where the paper has one
    /// (Table 9 for `paper-static`, Table 10 for `home`), the speed sweep
    /// for `dynamic`, the BARN score for `barn`, then every metric.
    pub fn suite_markdown(&self, suite: &str) -> String {
        let Some(info) = self.suites.iter().find(|s| s.suite == suite) else {
            return String::new();
        };
        let rows = self.suite_results(suite);
        let mut out = String::new();
        let split = info.split.map_or("train + validation + test".to_string(), |s| s.to_string());
        let _ = writeln!(out, "## {suite} ({split})\n\n{}.\n", info.description);
        for n in &info.notes {
            let _ = writeln!(out, "Note: {n}.\n");
        }
        match SuiteKind::from_name(suite) {
            Some(SuiteKind::PaperStatic) => table9(&mut out, &rows),
            Some(SuiteKind::Home) => table10(&mut out, &rows, info.episodes),
            Some(SuiteKind::Dynamic) => dynamic_table(&mut out, &rows),
            Some(k) if k.is_barn() => barn_table(&mut out, &rows, info),
            _ => {}
        }
        if rows.iter().any(|r| r.plans_mean.is_some()) {
            global_table(&mut out, &rows);
        }
        metrics_table(&mut out, &rows);
        self.seeds_table(&mut out, suite);
        self.paired_table(&mut out, suite);
        out
    }

    /// The failure classes per controller on every suite
    /// (`evaluate --failures`).
    pub fn failures_markdown(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "## Failures by class\n\nRules in `ftrnav_eval::failure`: collisions by where the nearest beam was \
             (front ±30°, side, unseen), movers; timeouts as stall (v̄ < 0.05 m/step over the last 30 steps), \
             loop (moving, no new closest approach ≥ 1 m), progressing.\n"
        );
        let mut cols = vec!["suite".to_string(), "controller".to_string(), "failed".to_string()];
        cols.extend(FailureKind::ALL.iter().map(|k| k.as_str().replace('_', " ")));
        header(&mut out, &cols);
        for r in &self.results {
            let mut cells =
                vec![r.suite.clone(), display_name(&r.controller), format!("{} / {}", r.failures.total(), r.episodes)];
            cells.extend(FailureKind::ALL.iter().map(|k| r.failures.get(*k).to_string()));
            row(&mut out, &cells);
        }
        // Mover collisions by how they came about, where there were any.
        let movers: Vec<_> = self.results.iter().filter(|r| r.failures.collision_mover > 0).collect();
        if !movers.is_empty() {
            let _ = writeln!(
                out,
                "\nMover collisions by how they came about (`ftrnav_eval::failure::MoverContact`): behind (the \
                 contact outside the lidar's field of view), rammed (in view, the mover closed the gap faster \
                 than the robot), drove into (in view, the robot closed it at least as fast).\n"
            );
            let mut cols = vec!["suite".to_string(), "controller".to_string(), "collision mover".to_string()];
            cols.extend(MoverContact::ALL.iter().map(|k| k.as_str().replace('_', " ")));
            header(&mut out, &cols);
            for r in movers {
                let mut cells =
                    vec![r.suite.clone(), display_name(&r.controller), r.failures.collision_mover.to_string()];
                cells.extend(MoverContact::ALL.iter().map(|k| r.failures.contact(*k).to_string()));
                row(&mut out, &cells);
            }
        }
        // Tasks most controllers fail: where the difficulty lies in the map.
        for s in &self.suites {
            let rows = self.suite_results(&s.suite);
            if rows.len() < 2 {
                continue;
            }
            let Some(first) = rows.first() else { continue };
            let hard: Vec<String> = (0..first.per_episode.len())
                .filter(|&i| {
                    rows.iter().filter(|r| r.per_episode.get(i).is_some_and(|e| !e.reached())).count() * 2 > rows.len()
                })
                .map(|i| format!("{} #{}", first.per_episode[i].map, first.per_episode[i].task))
                .collect();
            if !hard.is_empty() {
                let _ = writeln!(
                    out,
                    "\n{}: {} of {} tasks fail for more than half the controllers: {}.",
                    s.suite,
                    hard.len(),
                    first.per_episode.len(),
                    if hard.len() > 20 { format!("{} …", hard[..20].join(", ")) } else { hard.join(", ") }
                );
            }
        }
        out
    }

    fn seeds_table(&self, out: &mut String, suite: &str) {
        let groups: Vec<&SeedGroup> = self.seeds.iter().filter(|g| g.suite == suite).collect();
        if groups.is_empty() {
            return;
        }
        let _ = writeln!(out, "\nOver training seeds (mean ± sd):\n");
        header(out, &["controller", "seeds", "success", "collision", "SPL", "path (m)"].map(String::from));
        let pm = |v: Option<[f64; 2]>, scale: f64, d: usize| {
            v.map_or_else(|| "—".into(), |[m, s]| format!("{:.d$} ± {:.d$}", m * scale, s * scale))
        };
        for g in groups {
            row(
                out,
                &[
                    display_name(&g.controller),
                    g.members.len().to_string(),
                    format!("{} %", pm(Some(g.success_rate), 100.0, 1)),
                    format!("{} %", pm(Some(g.collision_rate), 100.0, 1)),
                    pm(g.spl, 1.0, 3),
                    pm(g.path_length_mean, 1.0, 2),
                ],
            );
        }
    }

    fn paired_table(&self, out: &mut String, suite: &str) {
        let tests: Vec<&PairedTest> = self.paired.iter().filter(|t| t.suite == suite).collect();
        if tests.is_empty() {
            return;
        }
        let _ = writeln!(out, "\nPaired on the same tasks (exact McNemar, two-sided):\n");
        for t in tests {
            let rate = |k: usize| if t.tasks == 0 { 0.0 } else { 100.0 * k as f64 / t.tasks as f64 };
            let _ = writeln!(
                out,
                "- {} vs {} on {suite}: {:.0} vs {:.0} % ({} tasks; {} only {}, {} only {}), p = {}",
                display_name(&t.a),
                display_name(&t.b),
                rate(t.a_reached),
                rate(t.b_reached),
                t.tasks,
                t.only_a,
                display_name(&t.a),
                t.only_b,
                display_name(&t.b),
                p_value(t.p_value)
            );
        }
    }
}

/// The paper's names for the paper's controllers; others as they are.
pub fn display_name(controller: &str) -> String {
    if let Some((g, k)) = controller.split_once('#') {
        return format!("{}#{k}", display_name(g));
    }
    for suffix in [ftrnav_world::ORACLE_SHIELD_SUFFIX, ftrnav_world::SHIELD_SUFFIX] {
        if let Some(base) = controller.strip_suffix(suffix) {
            return format!("{}{suffix}", display_name(base));
        }
    }
    for suffix in [ftrnav_baselines::SEEN_SUFFIX, ftrnav_baselines::GLOBAL_SUFFIX] {
        if let Some(base) = controller.strip_suffix(suffix) {
            return format!("{}{suffix}", display_name(base));
        }
    }
    match controller {
        "fl" => "FL".into(),
        "lstm-ft" => "LSTM_FT".into(),
        "lstm-ftr" => "LSTM_FTR".into(),
        "dwa" => "DWA".into(),
        "apf" => "APF".into(),
        other => other.into(),
    }
}

/// `fig19a-near-target` → `a (fig19a-near-target)`: Table 9 names its
/// rows by the figure's panel letter.
fn panel_label(map: &str) -> String {
    match map.strip_prefix("fig19").and_then(|r| r.chars().next()).filter(char::is_ascii_lowercase) {
        Some(letter) => format!("{letter} ({map})"),
        None => map.to_string(),
    }
}

fn header(out: &mut String, cols: &[String]) {
    let _ = writeln!(out, "| {} |", cols.join(" | "));
    let _ = writeln!(out, "|{}|", cols.iter().map(|_| "---").collect::<Vec<_>>().join("|"));
}

fn row(out: &mut String, cells: &[String]) {
    let _ = writeln!(out, "| {} |", cells.join(" | "));
}

fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "—".into(), |v| format!("{v:.decimals$}"))
}

fn pct(v: f64) -> String {
    format!("{:.0} %", 100.0 * v)
}

/// A rate with its Wilson 95 % interval: `70 % [60–78]`.
fn pct_ci(v: f64, ci: [f64; 2]) -> String {
    format!("{:.0} % [{:.0}–{:.0}]", 100.0 * v, 100.0 * ci[0], 100.0 * ci[1])
}

fn p_value(p: f64) -> String {
    if p < 0.001 { format!("{p:.1e}") } else { format!("{p:.3}") }
}

fn us(v: f64) -> String {
    if v >= 100.0 { format!("{v:.0}") } else { format!("{v:.2}") }
}

/// Table 9: one row per map, path length and mean decision time per
/// controller; a failed episode shows its outcome instead of a length.
fn table9(out: &mut String, rows: &[&ControllerMetrics]) {
    let _ = writeln!(
        out,
        "Table 9 layout: path length (m) of the episode, its mean decision time (µs); A* = shortest path.\n"
    );
    let mut cols = vec!["Figure 19".to_string(), "A* (m)".to_string()];
    for r in rows {
        let n = display_name(&r.controller);
        cols.push(format!("{n} path (m)"));
        cols.push(format!("{n} decision (µs)"));
    }
    header(out, &cols);
    let Some(first) = rows.first() else { return };
    for (i, ep) in first.per_episode.iter().enumerate() {
        let mut cells = vec![panel_label(&ep.map), opt(ep.shortest_length.map(f64::from), 2)];
        for r in rows {
            match r.per_episode.get(i) {
                Some(e) if e.reached() => cells.push(format!("{:.2}", e.path_length)),
                Some(e) => cells.push(format!("{} ({:.1})", e.outcome.as_str(), e.path_length)),
                None => cells.push("—".into()),
            }
            cells.push(r.per_episode.get(i).map_or_else(|| "—".into(), |e| us(e.decision_us_mean)));
        }
        row(out, &cells);
    }
    let _ = writeln!(
        out,
        "\nPaper (MATLAB on a Pentium G3260, decision times 0.36–0.79 s): path lengths FL / LSTM_FT / LSTM_FTR \
         a 29.54 / 29.59 / 29.55, b 37.45 / 37.52 / 36.88, c 46.31 / 46.75 / 40.92, d 38.25 / 39.90 / 33.75, \
         e 70.10 / 71.14 / 72.07, f — / — / 59.11 m.\n"
    );
}

/// Table 10: one row per controller.
fn table10(out: &mut String, rows: &[&ControllerMetrics], episodes: usize) {
    header(
        out,
        &[
            format!("home ({episodes} pairs)"),
            "Success rate [95 % CI]".into(),
            "Average decision time (µs)".into(),
            "% of time saving than FL".into(),
            "Max turning angle (rad)".into(),
            "Avg turning angle (rad)".into(),
        ],
    );
    for r in rows {
        row(
            out,
            &[
                display_name(&r.controller),
                pct_ci(r.success_rate, r.success_ci95),
                us(r.decision_us_mean),
                r.decision_time_saved_vs_fl_pct.map_or_else(String::new, |p| format!("{p:.1}")),
                format!("{:.4}", r.turn_max_rad),
                format!("{:.4}", r.turn_mean_rad),
            ],
        );
    }
    let _ = writeln!(
        out,
        "\nPaper (3-D home simulation, MATLAB): FL 64 %, 0.1396 s, max 2.2825 / mean 0.2616 rad; LSTM_FT 68 %, \
         0.0256 s, 81.66 % saved, 1.0297 / 0.1771 rad; LSTM_FTR 93 %, 0.0253 s, 81.88 % saved, 0.8500 / 0.1202 rad.\n"
    );
}

/// Success and collision rates per movers' speed factor.
fn dynamic_table(out: &mut String, rows: &[&ControllerMetrics]) {
    let Some(first) = rows.first() else { return };
    let factors: Vec<f32> = first.by_speed_factor.iter().map(|f| f.speed_factor).collect();
    let mut cols = vec!["movers' speed × robot mean".to_string()];
    for f in &factors {
        cols.push(format!("{f}× success"));
        cols.push(format!("{f}× collision"));
    }
    header(out, &cols);
    for r in rows {
        let mut cells = vec![display_name(&r.controller)];
        for f in &factors {
            match r.by_speed_factor.iter().find(|x| x.speed_factor == *f) {
                Some(x) => {
                    cells.push(pct(x.rates.success_rate));
                    cells.push(pct(x.rates.collision_rate));
                }
                None => cells.extend(["—".to_string(), "—".to_string()]),
            }
        }
        row(out, &cells);
    }
    out.push('\n');
}

/// The BARN Challenge's own summary: success, collision, timeout, score.
fn barn_table(out: &mut String, rows: &[&ControllerMetrics], info: &SuiteInfo) {
    let k = info.settings.get("k").and_then(Value::as_f64).unwrap_or(4.0);
    header(
        out,
        &[
            "BARN".into(),
            "worlds".into(),
            "success".into(),
            "collision".into(),
            "timeout".into(),
            format!("score (k = {k}, max {:.3})", 1.0 / k),
            "SPL".into(),
        ],
    );
    for r in rows {
        row(
            out,
            &[
                display_name(&r.controller),
                r.episodes.to_string(),
                pct_ci(r.success_rate, r.success_ci95),
                pct_ci(r.collision_rate, r.collision_ci95),
                pct(r.timeout_rate),
                opt(r.barn_score, 3),
                opt(r.spl, 3),
            ],
        );
    }
    let _ = writeln!(
        out,
        "\nPublished reference (BARN, ROS move_base DWA, 50 worlds × 10 runs at 0.15 m/cell): success 0.88, \
         collision 0.048, timeout 0.072, score 0.169 (k = 4).\n"
    );
}

/// Local-only and global + local side by side (`--global astar`): what
/// the planner buys and what it costs.
fn global_table(out: &mut String, rows: &[&ControllerMetrics]) {
    header(
        out,
        &[
            "controller",
            "success [95 % CI]",
            "collision",
            "unmapped collisions",
            "SPL",
            "time to goal (steps, successes)",
            "plans per episode",
        ]
        .map(String::from),
    );
    for r in rows {
        row(
            out,
            &[
                display_name(&r.controller),
                pct_ci(r.success_rate, r.success_ci95),
                pct(r.collision_rate),
                r.failures.get(FailureKind::CollisionUnmapped).to_string(),
                opt(r.spl, 3),
                opt(r.steps_to_goal_mean, 1),
                opt(r.plans_mean, 2),
            ],
        );
    }
    out.push('\n');
}

/// Every metric, one row per controller.
fn metrics_table(out: &mut String, rows: &[&ControllerMetrics]) {
    header(
        out,
        &[
            "controller",
            "episodes",
            "success [95 % CI]",
            "collision [95 % CI]",
            "timeout",
            "path (m, successes)",
            "SPL",
            "steps",
            "decision µs mean",
            "p50",
            "p99",
            "turn max (rad)",
            "turn mean (rad)",
        ]
        .map(String::from),
    );
    for r in rows {
        row(
            out,
            &[
                display_name(&r.controller),
                r.episodes.to_string(),
                pct_ci(r.success_rate, r.success_ci95),
                pct_ci(r.collision_rate, r.collision_ci95),
                pct(r.timeout_rate),
                opt(r.path_length_mean, 2),
                opt(r.spl, 3),
                format!("{:.1}", r.steps_mean),
                us(r.decision_us_mean),
                us(r.decision_us_p50),
                us(r.decision_us_p99),
                format!("{:.4}", r.turn_max_rad),
                format!("{:.4}", r.turn_mean_rad),
            ],
        );
    }
}
