//! `ftrnav imitate` and `ftrnav map generate`.

use crate::{ftrnav, ftrnav_threads, stderr, stdout};

/// A tiny imitation run: one shipped map, one generated training world and
/// one validation world, one DAgger round, a 4-unit network; `extra`
/// flags after those.
fn tiny(out: &std::path::Path, threads: &str, extra: &[&str]) -> std::process::Output {
    let out = out.to_str().unwrap();
    let base = [
        "imitate",
        "--out",
        out,
        "--maps",
        "empty",
        "--pairs",
        "2",
        "--generated",
        "1",
        "--generated-validation",
        "1",
        "--generated-pairs",
        "2",
        "--train-suite",
        "none",
        "--validation-suite",
        "none",
        "--rounds",
        "1",
        "--first-epochs",
        "1",
        "--round-epochs",
        "1",
        "--hidden",
        "L4",
    ];
    let args: Vec<&str> = base.iter().chain(extra).copied().collect();
    ftrnav_threads(&args, threads)
}

#[test]
fn imitate_writes_a_scan_model_the_same_on_one_or_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let one = tiny(&a, "1", &[]);
    assert!(one.status.success(), "{}", stderr(&one));
    let two = tiny(&b, "2", &[]);
    assert!(two.status.success(), "{}", stderr(&two));
    let text = stdout(&one);
    assert!(text.contains("| round |") && text.contains("scan input"), "{text}");
    let json = |d: &std::path::Path| std::fs::read_to_string(d.join("model.json")).unwrap();
    assert!(json(&a).contains("\"beam_36\"") && json(&a).contains("\"speed_law\": \"clearance\""));
    let digest = |d: &std::path::Path| {
        let v: serde_json::Value = serde_json::from_str(&json(d)).unwrap();
        v["weights_digest"].as_str().unwrap().to_string()
    };
    assert_eq!(digest(&a), digest(&b), "the thread count changed the model");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("imitate.json")).unwrap()).unwrap();
    assert_eq!(report["rounds"].as_array().unwrap().len(), 2);
    // The model drives as lstm-nav.
    let ev = ftrnav(&[
        "evaluate",
        "--suite",
        "fig10",
        "--pairs",
        "2",
        "--controllers",
        "lstm-nav",
        "--model-nav",
        a.to_str().unwrap(),
    ]);
    assert!(ev.status.success(), "{}", stderr(&ev));
    assert!(stdout(&ev).contains("lstm-nav"));
}

#[test]
fn imitate_trains_a_carrot_follower_on_chosen_world_kinds() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c");
    let o = tiny(&out, "2", &["--generated", "grid=1,warehouse=1", "--views", "carrot", "--carrot", "2.5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("imitate.json")).unwrap()).unwrap();
    assert_eq!(report["config"]["carrot"], 2.5);
    assert_eq!(report["config"]["both_views"], false);
    // --generated adds up: 2 pairs on `empty` + 2 on each of the mixed,
    // grid and warehouse worlds (a trap world would add escape tasks).
    assert!(report["train_tasks"].as_u64().unwrap() >= 8, "{}", report["train_tasks"]);
    // A bad kind and a carrot with a controller teacher are refused.
    let o = tiny(&dir.path().join("d"), "2", &["--generated", "moon=3"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("unknown world kind `moon`"), "{}", stderr(&o));
    let o = tiny(&dir.path().join("e"), "2", &["--teacher", "fl"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("carrots come from the A* teacher"), "{}", stderr(&o));
    assert!(!dir.path().join("e").join("model.json").exists());
}

#[test]
fn imitate_refuses_test_maps_and_empty_validation() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    let o = ftrnav(&["imitate", "--out", out.to_str().unwrap(), "--maps", "home", "--train-suite", "none"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("test"), "{}", stderr(&o));
    let o = ftrnav(&[
        "imitate",
        "--out",
        out.to_str().unwrap(),
        "--maps",
        "empty",
        "--pairs",
        "1",
        "--generated",
        "0",
        "--generated-validation",
        "0",
        "--train-suite",
        "none",
        "--validation-suite",
        "none",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("no validation tasks"), "{}", stderr(&o));
    assert!(!out.join("model.json").exists(), "no half-written model");
}

#[test]
fn map_generate_writes_seeded_worlds_that_load() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    for sub in ["x", "y"] {
        let out = format!("{d}/{sub}");
        let o =
            ftrnav(&["map", "generate", "--kind", "rooms", "--seed", "4", "--count", "2", "--out", &out, "--render"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let file = |sub: &str| std::fs::read_to_string(format!("{d}/{sub}/gen-rooms-5.toml")).unwrap();
    assert_eq!(file("x"), file("y"));
    assert!(std::path::Path::new(&format!("{d}/x/gen-rooms-4.svg")).exists());
    let info = ftrnav(&["map", "info", &format!("{d}/x/gen-rooms-4.toml")]);
    assert!(info.status.success(), "{}", stderr(&info));
    assert!(stdout(&info).contains("gen-rooms-4") && stdout(&info).contains("10 sampled"));
    // Movers on request; a world with no room for them is refused by name.
    let o = ftrnav(&["map", "generate", "--kind", "clutter", "--movers", "3", "--out", &format!("{d}/m")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(format!("{d}/m/gen-clutter-0.toml")).unwrap();
    assert_eq!(text.matches("[[mover]]").count(), 3, "{text}");
    let o = ftrnav(&["map", "generate", "--kind", "grid", "--movers", "500", "--out", &format!("{d}/n")]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("gen-grid-0") && stderr(&o).contains("of the 500 movers"), "{}", stderr(&o));
}
