//! Kill -9 at any instant: `collect`, `pretrain`, `refine`, `evaluate
//! --json --record` and `run --record` on small configurations, each
//! killed with SIGKILL at seeded random instants spread over an
//! uninterrupted run's duration. After each kill every file at a final
//! path is absent or accepted by its reader (temporary files, whose names
//! start with a dot, aside); then the command runs again (`refine` with
//! `--resume`) and must end with what the uninterrupted run wrote: the
//! same files, the same bytes where the command is deterministic, the same
//! model digests for `refine`, and files every reader accepts.
//!
//! `FTRNAV_KILL_TRIALS` sets the kills per command (default
//! [`DEFAULT_TRIALS`]); `scripts/kill9` runs 20 or more and prints the table.

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use ftrnav_refine::RefineState;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{RngCore, SeedableRng};

use super::{ftrnav, root, stderr};
use crate::refine::{refine_args, tiny_model};

/// Kills per command in an ordinary test run.
const DEFAULT_TRIALS: usize = 4;

/// SIGKILL's number (`Child::kill` sends it on Unix).
const SIGKILL: i32 = 9;

/// A command's arguments, writing into the folder given.
type Args = Box<dyn Fn(&Path) -> Vec<String>>;

/// A command under test.
struct Case {
    name: &'static str,
    args: Args,
    /// Added to the run after a kill.
    rerun: &'static [&'static str],
    /// Added to write other, older outputs that odd trials start from (so
    /// a kill while replacing them is seen); none: every trial starts
    /// from an empty folder.
    older: Option<&'static [&'static str]>,
    /// The outputs (paths relative to the folder) every run reproduces
    /// byte for byte.
    same_bytes: fn(&str) -> bool,
}

/// What the kills of one command found.
#[derive(Default)]
struct Tally {
    /// The uninterrupted run's duration, over which the kills spread.
    duration: Duration,
    trials: usize,
    /// Kills that landed before the command ended.
    landed: usize,
    /// Files at final paths that a reader refused, or that the
    /// uninterrupted run does not write.
    corrupt: Vec<String>,
    /// Temporary files the kills left.
    temps_after_kill: usize,
    /// Temporary files still there after the rerun (ignored by it).
    temps_after_rerun: usize,
    /// Reruns that ended with the uninterrupted run's outputs.
    matching: usize,
    /// What went wrong in a rerun.
    failures: Vec<String>,
}

/// The path as text.
fn s(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// The commands, reading their inputs from `fixtures`.
fn cases(fixtures: &Path) -> Vec<Case> {
    let model = tiny_model(fixtures);
    let data = fixtures.join("fl.mcap");
    let all = |_: &str| true;
    let none = |_: &str| false;
    vec![
        Case {
            name: "collect",
            args: Box::new(|d| args(&["collect", "--out", &s(&d.join("dataset.mcap")), "--episodes", "200"])),
            rerun: &[],
            older: Some(&["--seed", "1"]),
            same_bytes: all,
        },
        Case {
            name: "pretrain",
            args: Box::new(move |d| {
                let out = s(&d.join("model"));
                args(&["pretrain", "--data", &s(&data), "--out", &out, "--hidden", "L8F4", "--epochs", "60"])
                    .into_iter()
                    .chain(args(&["--batch", "12", "--lr", "0.01", "--success-pairs", "0"]))
                    .collect()
            }),
            rerun: &[],
            older: Some(&["--seed", "1"]),
            same_bytes: all,
        },
        Case {
            name: "refine",
            args: Box::new(move |d| args(&refine_args(&model, &d.join("refine"), &[]))),
            rerun: &["--resume"],
            // Another refinement in the folder is refused, not replaced.
            older: None,
            // Models and figures are reproduced bit for bit; the state,
            // the curve and the iterations' summaries hold wall times (the
            // state's digests are compared).
            same_bytes: |rel| rel.contains("/model.") || rel.contains("/fig"),
        },
        Case {
            name: "evaluate",
            args: Box::new(|d| {
                let (json, log) = (s(&d.join("report.json")), s(&d.join("log.mcap")));
                args(&["evaluate", "--suite", "home", "--controllers", "fl", "--no-plots", "--json", &json])
                    .into_iter()
                    .chain(args(&["--record", &log]))
                    .collect()
            }),
            rerun: &[],
            older: Some(&["--seed", "1"]),
            // Reports and logs hold decision times.
            same_bytes: none,
        },
        Case {
            name: "run",
            // A planner that replans, on a longer task: a run of ~0.1 s
            // rather than one of little more than the start-up.
            args: Box::new(|d| {
                let log = s(&d.join("run.mcap"));
                args(&["run", "--map", "maps/home.toml", "--controller", "astar-seen", "--pair", "1", "--record", &log])
            }),
            rerun: &[],
            older: Some(&["--seed", "1"]),
            same_bytes: none,
        },
    ]
}

fn args(a: &[&str]) -> Vec<String> {
    a.iter().map(|s| s.to_string()).collect()
}

/// The files under `dir` as sorted relative paths: the final ones, and
/// the temporary ones apart (a name starting with a dot anywhere on the
/// path: `.ftrnav-*.tmp`, refine's `.ftrnav-iter-NNN.partial/`).
fn files(dir: &Path) -> (Vec<String>, Vec<String>) {
    fn walk(dir: &Path, rel: &str, temp: bool, out: &mut (Vec<String>, Vec<String>)) {
        for e in std::fs::read_dir(dir).unwrap() {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            let path = if rel.is_empty() { name.clone() } else { format!("{rel}/{name}") };
            let temp = temp || name.starts_with('.');
            if e.file_type().unwrap().is_dir() {
                walk(&e.path(), &path, temp, out);
            } else if temp {
                out.1.push(path);
            } else {
                out.0.push(path);
            }
        }
    }
    let mut out = (Vec::new(), Vec::new());
    walk(dir, "", false, &mut out);
    out.0.sort();
    out.1.sort();
    out
}

/// Reads `dir/rel` back with the reader for its kind. A model is there
/// once its `model.json` (which names the weights' digest) is: weights
/// alone are a model not written yet.
fn read_back(dir: &Path, rel: &str) -> Result<(), String> {
    let path = dir.join(rel);
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let bytes = std::fs::read(&path).map_err(|e| e.to_string())?;
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let ext = name.rsplit('.').next().unwrap_or_default();
    match (name.as_str(), ext) {
        ("model.json" | "model.safetensors", _) => {
            let dir = path.parent().unwrap();
            if dir.join("model.json").exists() {
                ftrnav_lstm::Model::load(dir).map(drop).map_err(|e| err(&e))?;
            }
            Ok(())
        }
        ("state.json", _) => RefineState::read(&path).map(drop).map_err(|e| err(&e)),
        ("report.json", _) => match serde_json::from_slice::<serde_json::Value>(&bytes) {
            Ok(v) if v["format"] == "ftrnav.evaluate" && v["suites"].is_array() => Ok(()),
            Ok(_) => Err("not an evaluation report".into()),
            Err(e) => Err(err(&e)),
        },
        (_, "json") => serde_json::from_slice::<serde_json::Value>(&bytes).map(drop).map_err(|e| err(&e)),
        ("dataset.mcap", _) => ftrnav_data::Dataset::read_mcap(&path).map(drop).map_err(|e| err(&e)),
        (_, "mcap") => ftrnav_data::read_log(&path).map(drop).map_err(|e| err(&e)),
        (_, "csv") => {
            let text = String::from_utf8(bytes).map_err(|e| err(&e))?;
            let fields = |l: &str| l.split(',').count();
            let header = ftrnav_refine::CSV_HEADER;
            let whole = text.starts_with(header) && text.ends_with('\n');
            match whole && text.lines().all(|l| fields(l) == fields(header)) {
                true => Ok(()),
                false => Err("not a whole learning curve".into()),
            }
        }
        (_, "svg") => match String::from_utf8_lossy(&bytes).trim_end().ends_with("</svg>") {
            true => Ok(()),
            false => Err("not a whole SVG".into()),
        },
        // The signature, and the IEND chunk with its CRC last.
        (_, "png") => match bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.ends_with(b"IEND\xaeB`\x82") {
            true => Ok(()),
            false => Err("not a whole PNG".into()),
        },
        _ => Err("no reader for this file".into()),
    }
}

/// Whether `rel` in `dir` holds what the uninterrupted run wrote in `reference`.
fn same_content(case: &Case, reference: &Path, dir: &Path, rel: &str) -> bool {
    if (case.same_bytes)(rel) {
        return std::fs::read(reference.join(rel)).unwrap() == std::fs::read(dir.join(rel)).unwrap();
    }
    if rel.ends_with("state.json") {
        let digests = |d: &Path| {
            let st = RefineState::read(&d.join(rel)).unwrap();
            (st.last_iteration, st.current_digest, st.best_iteration, st.best_digest)
        };
        return digests(reference) == digests(dir);
    }
    true
}

/// A uniform number in [0, 1).
fn fraction(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// Runs `case` uninterrupted in `base/<name>-ref`, then `trials` times
/// killed at a seeded random instant of that run's duration, each
/// followed by the rerun.
fn kill_trials(case: &Case, base: &Path, trials: usize, seed: u64) -> Tally {
    let (reference, duration) = uninterrupted(case, base, "ref", &[]);
    // A second run: the shorter time spreads the kills (the first also
    // pays for cold caches), and the same outputs show which bytes are
    // reproducible.
    let (again, d2) = uninterrupted(case, base, "again", &[]);
    let duration = duration.min(d2);
    let (expected, _) = files(&reference);
    for f in &expected {
        assert!(same_content(case, &reference, &again, f), "{}: {f} differs between two runs", case.name);
    }
    let older = case.older.map(|extra| uninterrupted(case, base, "older", extra).0);
    readers_refuse_damage(case, base, &reference, older.as_deref());

    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut tally = Tally { duration, trials, ..Tally::default() };
    for k in 0..trials {
        let dir = base.join(format!("{}-{k}", case.name));
        match &older {
            Some(older) if k % 2 == 1 => copy_dir(older, &dir),
            _ => std::fs::create_dir(&dir).unwrap(),
        }
        let args = (case.args)(&dir);
        let at = duration.mul_f64(fraction(&mut rng));
        let status = kill_at(&args, at);
        let what = format!("{} trial {k} (kill at {:.3} s)", case.name, at.as_secs_f64());
        if status.signal() == Some(SIGKILL) {
            tally.landed += 1;
        } else if !status.success() {
            tally.failures.push(format!("{what}: exited with {status} before the kill"));
        }
        let (finals, temps) = files(&dir);
        tally.temps_after_kill += temps.len();
        for f in &finals {
            let refused = match expected.contains(f) {
                true => read_back(&dir, f).err(),
                false => Some("not an output of the uninterrupted run".into()),
            };
            if let Some(why) = refused {
                tally.corrupt.push(format!("{what}: {f}: {why}"));
            }
        }
        for t in &temps {
            if !t.split('/').find(|c| c.starts_with('.')).is_some_and(|c| c.starts_with(".ftrnav-")) {
                tally.failures.push(format!("{what}: the temporary {t} is not named .ftrnav-*"));
            }
        }

        let rerun: Vec<&str> = str_args(&args).into_iter().chain(case.rerun.iter().copied()).collect();
        let o = ftrnav(&rerun);
        if !o.status.success() {
            tally.failures.push(format!("{what}: the rerun failed: {}", stderr(&o)));
            continue;
        }
        let (finals, temps) = files(&dir);
        tally.temps_after_rerun += temps.len();
        let differ: Vec<&String> = expected
            .iter()
            .filter(|f| !finals.contains(f) || read_back(&dir, f).is_err() || !same_content(case, &reference, &dir, f))
            .collect();
        if finals != expected || !differ.is_empty() {
            tally
                .failures
                .push(format!("{what}: the rerun wrote {finals:?}; missing, refused or different: {differ:?}"));
        } else {
            tally.matching += 1;
        }
    }
    tally
}

/// Starts `ftrnav args` and sends it SIGKILL `at` after the start; its
/// exit status.
fn kill_at(args: &[String], at: Duration) -> ExitStatus {
    let t0 = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_ftrnav"))
        .args(args)
        .current_dir(root())
        .env("RAYON_NUM_THREADS", "2")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(at.saturating_sub(t0.elapsed()));
    // A child that has already exited is not reaped yet, so this cannot
    // hit another process.
    child.kill().unwrap();
    child.wait().unwrap()
}

/// The check has teeth: every output cut short by two bytes is refused
/// by its reader, and so is a model whose `model.json` sits beside the
/// older run's weights.
fn readers_refuse_damage(case: &Case, base: &Path, reference: &Path, older: Option<&Path>) {
    let cut = base.join(format!("{}-cut", case.name));
    copy_dir(reference, &cut);
    for f in files(reference).0 {
        let bytes = std::fs::read(reference.join(&f)).unwrap();
        std::fs::write(cut.join(&f), &bytes[..bytes.len() - 2]).unwrap();
        assert!(read_back(&cut, &f).is_err(), "{}: {f} cut short is accepted", case.name);
        std::fs::write(cut.join(&f), &bytes).unwrap();
        if let (Some(older), Some(model)) = (older, f.strip_suffix("model.json")) {
            let weights = format!("{model}model.safetensors");
            std::fs::copy(older.join(&weights), cut.join(&weights)).unwrap();
            assert!(read_back(&cut, &f).is_err(), "{}: {f} beside other weights is accepted", case.name);
        }
    }
}

/// Runs `case` (with `extra` arguments) to its end in `base/<name>-<tag>`:
/// the folder and the run's duration.
fn uninterrupted(case: &Case, base: &Path, tag: &str, extra: &[&str]) -> (PathBuf, Duration) {
    let dir = base.join(format!("{}-{tag}", case.name));
    std::fs::create_dir(&dir).unwrap();
    let args = (case.args)(&dir);
    let t0 = Instant::now();
    let o = ftrnav(&[&str_args(&args)[..], extra].concat());
    let duration = t0.elapsed();
    assert!(o.status.success(), "{} ({tag}): {}", case.name, stderr(&o));
    let temps = files(&dir).1;
    assert!(temps.is_empty(), "{}: an uninterrupted run left {temps:?}", case.name);
    (dir, duration)
}

/// Copies the folder `from` (files and folders) to a new folder `to`.
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        match e.file_type().unwrap().is_dir() {
            true => copy_dir(&e.path(), &to.join(e.file_name())),
            false => drop(std::fs::copy(e.path(), to.join(e.file_name())).unwrap()),
        }
    }
}

fn str_args(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
#[allow(clippy::print_stderr)] // the table, in the test output
fn a_kill_at_any_instant_leaves_no_corrupt_file_and_the_rerun_ends_as_a_straight_run() {
    let trials = std::env::var("FTRNAV_KILL_TRIALS").map_or(DEFAULT_TRIALS, |v| v.parse().unwrap());
    let dir = tempfile::tempdir().unwrap();
    let fixtures = dir.path().join("fixtures");
    std::fs::create_dir(&fixtures).unwrap();
    let mut rows = Vec::new();
    for (i, case) in cases(&fixtures).iter().enumerate() {
        rows.push((case.name, kill_trials(case, dir.path(), trials, 16 + i as u64)));
    }
    eprintln!(
        "| command | run (s) | trials | killed before the end | files refused | temporaries left by the kill | \
         left after the rerun | reruns = straight run |"
    );
    eprintln!("|---|---|---|---|---|---|---|---|");
    for (name, t) in &rows {
        eprintln!(
            "| {name} | {:.3} | {} | {} | {} | {} | {} | {} |",
            t.duration.as_secs_f64(),
            t.trials,
            t.landed,
            t.corrupt.len(),
            t.temps_after_kill,
            t.temps_after_rerun,
            t.matching
        );
    }
    for (name, t) in &rows {
        assert!(t.corrupt.is_empty(), "{name}: {:#?}", t.corrupt);
        assert!(t.failures.is_empty(), "{name}: {:#?}", t.failures);
        assert_eq!(t.matching, t.trials, "{name}");
    }
}
