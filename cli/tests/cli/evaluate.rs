//! `ftrnav evaluate` as a user meets it: tables, JSON, figures, logs,
//! missing models, thread-count independence.

use std::path::Path;

use crate::{ftrnav_threads as ftrnav, root, stderr, stdout};

/// Decision times are wall-clock: drop every field named `decision…`.
fn strip_decision_times(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(map) => {
            map.retain(|k, _| !k.starts_with("decision"));
            map.values_mut().for_each(strip_decision_times);
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(strip_decision_times),
        _ => {}
    }
}

fn json_of(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

#[test]
fn evaluate_json_is_identical_on_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    for threads in ["1", "2"] {
        let json = dir.path().join(format!("t{threads}.json"));
        let o = ftrnav(
            &[
                "evaluate",
                "--suite",
                "home",
                "--pairs",
                "10",
                "--controllers",
                "fl,dwa",
                "--seed",
                "3",
                "--no-plots",
                "--json",
                json.to_str().unwrap(),
            ],
            threads,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stdout(&o).contains("| Success rate [95 % CI] |"), "{}", stdout(&o));
        let mut v = json_of(&json);
        strip_decision_times(&mut v);
        runs.push(v);
    }
    assert_eq!(runs[0], runs[1]);
    let results = runs[0]["results"].as_array().unwrap();
    assert_eq!(results.len(), 2);
    assert_eq!(results[0]["controller"], "fl");
    assert_eq!(results[0]["suite"], "home");
    assert_eq!(results[0]["episodes"], 10);
    assert_eq!(results[1]["per_episode"].as_array().unwrap().len(), 10);
}

#[test]
fn a_missing_model_is_reported_while_the_others_run() {
    let dir = tempfile::tempdir().unwrap();
    let absent = dir.path().join("no-such-model");
    let json = dir.path().join("r.json");
    let o = ftrnav(
        &[
            "evaluate",
            "--suite",
            "paper-static",
            "--controllers",
            "fl,lstm-ft,apf",
            "--model-ft",
            absent.to_str().unwrap(),
            "--no-plots",
            "--json",
            json.to_str().unwrap(),
        ],
        "2",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let want = format!("lstm-ft: model not found at {} (run `ftrnav", absent.display());
    assert!(stderr(&o).contains(&want), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("Not run:") && out.contains(&want), "{out}");
    assert!(out.contains("| FL path (m) | FL decision (µs) | APF path (m) |"), "{out}");
    assert!(!out.contains("LSTM_FT path"), "{out}");
    let v = json_of(&json);
    assert_eq!(v["missing"][0]["controller"], "lstm-ft");
    assert_eq!(v["controllers"], serde_json::json!(["fl", "apf"]));
    assert_eq!(v["results"][0]["episodes"], 6);

    // A folder that exists but holds no model names the missing file.
    let empty = dir.path().join("empty-model");
    std::fs::create_dir(&empty).unwrap();
    let o = ftrnav(
        &[
            "evaluate",
            "--suite",
            "home",
            "--pairs",
            "2",
            "--controllers",
            "lstm-ftr,fl",
            "--model-ftr",
            empty.to_str().unwrap(),
            "--no-plots",
        ],
        "2",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("lstm-ftr: cannot load the model at") && stderr(&o).contains("model.json"),
        "{}",
        stderr(&o)
    );

    // Nothing left to run is an error.
    let o =
        ftrnav(&["evaluate", "--controllers", "lstm-ft", "--model-ft", absent.to_str().unwrap(), "--no-plots"], "2");
    assert!(!o.status.success());
    assert!(stderr(&o).contains("no controller can run"), "{}", stderr(&o));
}

#[test]
fn an_lstm_model_runs_and_its_digest_is_reported_and_logged() {
    let dir = tempfile::tempdir().unwrap();
    let model_dir = dir.path().join("model");
    let model = ftrnav_lstm::Model::new("L8F4".parse().unwrap(), ftrnav_lstm::Normalization::default(), 1);
    model.save(&model_dir).unwrap();
    let json = dir.path().join("r.json");
    let log = dir.path().join("r.mcap");
    let plots = dir.path().join("figs");
    let o = ftrnav(
        &[
            "evaluate",
            "--suite",
            "home",
            "--pairs",
            "3",
            "--controllers",
            "lstm-ft,dwa",
            "--model-ft",
            model_dir.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
            "--record",
            log.to_str().unwrap(),
            "--plots",
            plots.to_str().unwrap(),
        ],
        "2",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("| LSTM_FT |"), "{}", stdout(&o));
    let v = json_of(&json);
    assert_eq!(v["results"][0]["model_digest"], model.digest());
    // Every episode is in the log.
    let info = ftrnav(&["log", "info", log.to_str().unwrap()], "2");
    assert!(info.status.success(), "{}", stderr(&info));
    assert!(stdout(&info).contains("episodes  6 "), "{}", stdout(&info));
    // Figures: each plotted pair and the decision-time chart.
    for f in ["home-home-pair0.svg", "home-home-pair2.svg", "home-decision-time.svg"] {
        let text = std::fs::read_to_string(plots.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(text.contains("<svg"), "{f}");
    }
    assert!(std::fs::read_to_string(plots.join("home-home-pair0.svg")).unwrap().contains("LSTM_FT"));
}

#[test]
fn int8_weights_are_chosen_by_flag_or_name_and_reported() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("r.json");
    let o = ftrnav(
        &[
            "evaluate",
            "--suite",
            "fig10",
            "--pairs",
            "4",
            "--controllers",
            "fl,lstm-ft,lstm-ftr@int8",
            "--weights",
            "int8",
            "--no-plots",
            "--json",
            json.to_str().unwrap(),
        ],
        "2",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json_of(&json);
    let names: Vec<&str> = v["results"].as_array().unwrap().iter().map(|r| r["controller"].as_str().unwrap()).collect();
    assert_eq!(names, ["fl", "lstm-ft@int8", "lstm-ftr@int8"]);
    let shipped = ftrnav_lstm::Model::load(&root().join("models/lstm-ft")).unwrap();
    assert_eq!(v["results"][1]["model_digest"], shipped.digest(), "the same model, another copy of its weights");
    let run = ftrnav(&["run", "--map", "home", "--controller", "lstm-ft", "--weights", "int8", "--pair", "3"], "2");
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(stdout(&run).contains("lstm-ft@int8"), "{}", stdout(&run));
}

#[test]
fn bad_evaluate_arguments_fail_cleanly() {
    for (args, want) in [
        (vec!["evaluate", "--suite", "nope"], "invalid value 'nope'"),
        (vec!["evaluate", "--controllers", "fl,warp", "--no-plots"], "unknown controller `warp`"),
        (vec!["evaluate", "--controllers", "fl,fl", "--no-plots"], "listed twice"),
        (vec!["evaluate", "--suite", "home", "--pairs", "0", "--no-plots"], "--pairs"),
        (vec!["evaluate", "--map", "maps/home.toml", "--no-plots"], "movingai suite takes"),
        (vec!["evaluate", "--suite", "barn", "--barn-dir", "/no/such/dir", "--no-plots"], "/no/such/dir"),
        (vec!["evaluate", "--suite", "home", "--unmapped=-2", "--no-plots"], "--unmapped"),
        (vec!["evaluate", "--weights", "bf16", "--no-plots"], "unknown weights `bf16` (known: f32, int8)"),
        (vec!["evaluate", "--controllers", "fl@int8", "--no-plots"], "only the LSTM planners"),
        (vec!["run", "--map", "home", "--controller", "dwa@int8"], "only the LSTM planners"),
        (vec!["run", "--map", "home", "--controller", "dwa", "--weights", "int8"], "`dwa` has no model weights"),
    ] {
        let o = ftrnav(&args, "2");
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn evaluate_runs_the_external_map_suites() {
    let data = root().join("data");
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("r.json");
    let scen = data.join("movingai/scen/random-32-32-10-random-1.scen");
    let o = ftrnav(
        &[
            "evaluate",
            "--suite",
            "barn,movingai,dynamic",
            "--map",
            scen.to_str().unwrap(),
            "--pairs",
            "3",
            "--controllers",
            "apf",
            "--no-plots",
            "--json",
            json.to_str().unwrap(),
        ],
        "2",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("| BARN | worlds |") && out.contains("score (k = 4"), "{out}");
    assert!(out.contains("0.5× success"), "{out}");
    let v = json_of(&json);
    let eps: Vec<u64> = v["results"].as_array().unwrap().iter().map(|r| r["episodes"].as_u64().unwrap()).collect();
    assert_eq!(eps, [3, 3, 9]); // 3 BARN worlds, 3 scenario pairs, 3 pairs × 3 speeds
    assert!(v["results"][0]["barn_score"].as_f64().is_some());
    assert_eq!(v["results"][2]["by_speed_factor"].as_array().unwrap().len(), 3);
}

#[test]
fn evaluate_reports_intervals_paired_tests_failures_and_seed_groups() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("e.json");
    let ft = root().join("models/lstm-ft");
    let ftr = root().join("models/lstm-ftr");
    let models = format!("{},{}", ftr.display(), ft.display());
    let o = ftrnav(
        &[
            "evaluate",
            "--suite",
            "home",
            "--pairs",
            "12",
            "--controllers",
            "fl,dwa,lstm-ftr",
            "--model-ftr",
            &models,
            "--failures",
            "--no-plots",
            "--json",
            json.to_str().unwrap(),
        ],
        "2",
    );
    let out = stdout(&o);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json_of(&json);
    let results = v["results"].as_array().unwrap();
    let names: Vec<&str> = results.iter().map(|r| r["controller"].as_str().unwrap()).collect();
    assert_eq!(names, ["fl", "dwa", "lstm-ftr#1", "lstm-ftr#2"]);
    for r in results {
        // The interval holds the rate, and the failure classes add up to
        // the failures.
        let (rate, ci) = (r["success_rate"].as_f64().unwrap(), r["success_ci95"].as_array().unwrap());
        assert!(ci[0].as_f64().unwrap() <= rate && rate <= ci[1].as_f64().unwrap(), "{r}");
        let failed = r["per_episode"].as_array().unwrap().iter().filter(|e| e["outcome"] != "reached").count();
        let classes: u64 = r["failures"].as_object().unwrap().values().map(|c| c.as_u64().unwrap()).sum();
        assert_eq!(classes as usize, failed, "{r}");
        for e in r["per_episode"].as_array().unwrap() {
            assert_eq!(e["failure"].is_null(), e["outcome"] == "reached", "{e}");
        }
    }
    // Every pair of controllers, then the seed group against the others.
    let paired = v["paired"].as_array().unwrap();
    assert_eq!(paired.len(), 6 + 2, "{paired:?}");
    let pooled = paired.iter().find(|t| t["a"] == "lstm-ftr#*" && t["b"] == "fl").unwrap();
    assert_eq!(pooled["tasks"], 24);
    let p = pooled["p_value"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&p));
    assert_eq!(v["suites"][0]["split"], "test");
    let group = &v["seeds"][0];
    assert_eq!((group["controller"].as_str(), group["members"].as_array().unwrap().len()), (Some("lstm-ftr"), 2));
    for needle in [
        "## home (test)",
        "Paired on the same tasks",
        "- FL vs DWA on home:",
        "Over training seeds",
        "## Failures by class",
    ] {
        assert!(out.contains(needle), "no {needle:?} in\n{out}");
    }
}

#[test]
fn global_planning_runs_side_by_side_and_draws_the_plan() {
    let dir = tempfile::tempdir().unwrap();
    let plots = dir.path().join("figs");
    let o = ftrnav(
        &[
            "evaluate",
            "--suite",
            "paper-static",
            "--controllers",
            "dwa",
            "--global",
            "astar",
            "--unmapped",
            "1",
            "--plots",
            plots.to_str().unwrap(),
        ],
        "2",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("| controller | success [95 % CI] | collision | unmapped collisions |"), "{out}");
    assert!(out.contains("| DWA+global |") && out.contains("unmapped obstacles"), "{out}");
    let fig = std::fs::read_to_string(plots.join("paper-static-fig19d-u-shape.svg")).unwrap();
    assert!(fig.contains("global plan (known map)") && fig.contains("unmapped obstacle"), "figure lacks the plan");
}
