//! The oracle-shield ladder: how many mover collisions a reactive shield
//! leaves as it is told more and more of the truth about the movers.
//!
//! Each controller runs bare, behind the scan-based shield (`+shield`),
//! and behind the oracle shield told each [`OracleView`] in turn (hits'
//! true velocities; whole outlines in view; every mover hit so far,
//! carried on at its last velocity; the same where it truly is; every
//! mover), first with the velocities a perfect tracker could measure
//! (over the last step), then the same hedged against turns
//! ([`Shield::hedge_turns`]: each mover also anywhere on its line within
//! its travel, either way), then with foresight (over the coming step:
//! each turn at the end of a track known as it happens). The scan-based
//! shield runs with and without the hedge too, and told one part of the
//! truth at a time ([`TrackerAssist`]: which of its movers are static
//! faces, the velocities of the movers it has not found yet, the
//! velocities of those it tracks), which splits the gap between the scan
//! tracker and the first oracle rung by the tracker's parts. The table
//! pools an LSTM planner's training seeds.
//!
//! ```sh
//! cargo run --release -p ftrnav-eval --example shield-ladder                 # dyn-val,dyn-val2; lstm-nav (3 seeds), dwa
//! cargo run --release -p ftrnav-eval --example shield-ladder -- dyn-test dwa fl
//! ```
//!
//! The first argument is the suites (comma-separated), the rest the
//! controllers (`lstm-nav` runs the shipped model and the two seeds in
//! `models/seeds/`).

use std::collections::BTreeMap;
use std::error::Error;

use ftrnav_controllers::{ControllerFactory, controller, shipped_model_dir};
use ftrnav_eval::suites::{SuiteOptions, build_suites};
use ftrnav_eval::{ControllerSpec, evaluate, stats::wilson};
use ftrnav_world::{Controller, OracleView, Shield, TrackerAssist};

/// A rung of the ladder: no shield, the scan-based one (hedged against
/// turns or not), the scan tracker told part of the truth, or an oracle.
#[derive(Clone, Copy)]
enum Rung {
    Bare,
    /// Whether hedged against turns.
    Scan(bool),
    Assisted(TrackerAssist),
    /// The view, and how it knows turns.
    Oracle(OracleView, Turns),
}

/// How an oracle rung meets the movers' turns.
#[derive(Clone, Copy, PartialEq)]
enum Turns {
    /// Velocities over the last step: a turn is seen a step late.
    Late,
    /// The same, hedged ([`Shield::hedge_turns`]).
    Hedged,
    /// Velocities over the coming step.
    Foreseen,
}

impl Rung {
    fn all() -> Vec<Rung> {
        let oracles = [Turns::Late, Turns::Hedged, Turns::Foreseen]
            .into_iter()
            .flat_map(|t| OracleView::ALL.map(|v| Rung::Oracle(v, t)));
        let told = |no_false_movers, first_sight, velocity| {
            Rung::Assisted(TrackerAssist { no_false_movers, first_sight, velocity })
        };
        let assisted =
            [told(true, false, false), told(false, true, false), told(false, false, true), told(false, true, true)];
        [Rung::Bare, Rung::Scan(false), Rung::Scan(true)].into_iter().chain(assisted).chain(oracles).collect()
    }

    fn name(self) -> String {
        match self {
            Rung::Bare => "no shield".into(),
            Rung::Scan(false) => "shield (scan tracker)".into(),
            Rung::Scan(true) => "shield (scan tracker), turns hedged".into(),
            Rung::Assisted(a) => {
                let parts: Vec<&str> = [
                    (a.no_false_movers, "no false movers"),
                    (a.first_sight, "first-sight velocities"),
                    (a.velocity, "tracked velocities"),
                ]
                .into_iter()
                .filter_map(|(on, name)| on.then_some(name))
                .collect();
                format!("scan tracker told: {}", parts.join(" + "))
            }
            Rung::Oracle(view, Turns::Late) => format!("oracle: {}", view.name()),
            Rung::Oracle(view, Turns::Hedged) => format!("oracle: {}, turns hedged", view.name()),
            Rung::Oracle(view, Turns::Foreseen) => format!("oracle: {}, foresight", view.name()),
        }
    }

    fn wrap(self, inner: Box<dyn Controller>) -> Box<dyn Controller> {
        match self {
            Rung::Bare => inner,
            Rung::Scan(hedge) => {
                let mut shield = Shield::new(inner);
                shield.hedge_turns = hedge;
                Box::new(shield)
            }
            Rung::Assisted(assist) => {
                let mut shield = Shield::new(inner);
                shield.assist = assist;
                Box::new(shield)
            }
            Rung::Oracle(view, turns) => {
                let mut shield = Shield::oracle(inner, view);
                shield.foresight = turns == Turns::Foreseen;
                shield.hedge_turns = turns == Turns::Hedged;
                Box::new(shield)
            }
        }
    }
}

#[allow(clippy::print_stdout)] // the example's own table
fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let suites: Vec<String> =
        args.first().map_or("dyn-val,dyn-val2", String::as_str).split(',').map(str::to_string).collect();
    let names: Vec<String> = if args.len() > 1 { args[1..].to_vec() } else { vec!["lstm-nav".into(), "dwa".into()] };
    // Each base controller with the index of its name in `names` (an LSTM
    // planner's seeds share one).
    let mut bases: Vec<(usize, ControllerFactory)> = Vec::new();
    for (group, name) in names.iter().enumerate() {
        if name == "lstm-nav" {
            let seeds = ["models/seeds/lstm-nav-s1", "models/seeds/lstm-nav-s2"].map(std::path::PathBuf::from);
            for dir in std::iter::once(shipped_model_dir(name)).chain(seeds) {
                bases.push((group, controller(name, Some(&dir))?));
            }
        } else {
            bases.push((group, controller(name, None)?));
        }
    }
    let rungs = Rung::all();
    // Every (base, rung), run as one controller each.
    let jobs: Vec<(usize, usize)> = (0..bases.len()).flat_map(|b| (0..rungs.len()).map(move |r| (b, r))).collect();
    let specs: Vec<ControllerSpec> = jobs
        .iter()
        .enumerate()
        .map(|(i, &(b, r))| ControllerSpec::new(format!("{}#{i} {}", names[bases[b].0], rungs[r].name())))
        .collect();
    let suites = build_suites(&suites, &SuiteOptions::default())?;
    let make = |c: usize| {
        let (b, r) = jobs[c];
        rungs[r].wrap(bases[b].1.make())
    };
    let report = evaluate(&suites, &specs, make, &mut |_| {})?;
    // (name, rung) → episodes, mover collisions, successes.
    let mut table: BTreeMap<(usize, usize), [usize; 3]> = BTreeMap::new();
    for m in &report.results {
        let c = specs.iter().position(|s| s.name == m.controller).ok_or("a result for no controller")?;
        let (b, r) = jobs[c];
        let row = table.entry((bases[b].0, r)).or_default();
        row[0] += m.episodes;
        row[1] += m.failures.collision_mover;
        row[2] += (m.success_rate * m.episodes as f64).round() as usize;
    }
    let suite_names: Vec<&str> = suites.iter().map(|s| s.name()).collect();
    println!("Mover collisions on {} (episodes pooled over suites and seeds; Wilson 95 %):\n", suite_names.join(" + "));
    println!("| what the shield knows | {} |", names.join(" | "));
    println!("|---|{}", "---|".repeat(names.len()));
    for (r, rung) in rungs.iter().enumerate() {
        let cells: Vec<String> = (0..names.len())
            .map(|g| {
                let [n, movers, reached] = table.get(&(g, r)).copied().unwrap_or_default();
                let (lo, hi) = wilson(movers, n);
                let pct = |x: f64| 100.0 * x;
                format!(
                    "{movers} / {n} = {:.2} % [{:.2}–{:.2}], success {:.1} %",
                    pct(movers as f64 / n.max(1) as f64),
                    pct(lo),
                    pct(hi),
                    pct(reached as f64 / n.max(1) as f64)
                )
            })
            .collect();
        println!("| {} | {} |", rung.name(), cells.join(" | "));
    }
    Ok(())
}
