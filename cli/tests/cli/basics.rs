//! `run`, `map`, `collect`, `dataset`, `model`: outputs, exit codes, error messages.

use crate::{ftrnav, root, stderr, stdout};

#[test]
fn run_prints_the_outcome_and_writes_plot_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("p.svg");
    let json = dir.path().join("p.json");
    let o = ftrnav(&[
        "run",
        "--map",
        "maps/fig19e-multi-u.toml",
        "--controller",
        "fl",
        "--plot",
        svg.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Everything but the wall-clock decision time is a function of the seed.
    insta::with_settings!({ filters => vec![(r"decision     [0-9.]+ µs mean", "decision     [t] µs mean")] }, {
        insta::assert_snapshot!(stdout(&o));
    });
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    let rec: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(rec["outcome"], "reached");
    assert!(rec["steps"].as_array().unwrap().len() > 20);
}

#[test]
fn run_behind_the_global_planner_draws_its_plan_and_refuses_what_it_cannot_plan() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("g.svg");
    let svg_s = svg.to_str().unwrap();
    let o = ftrnav(&["run", "--map", "maps/home.toml", "--controller", "dwa", "--global", "astar", "--plot", svg_s]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("controller   dwa+global") && out.contains("plans        "), "{out}");
    let drawing = std::fs::read_to_string(&svg).unwrap();
    assert!(drawing.contains("global plan (first)") && drawing.contains("carrots ("), "legend lacks the plan");
    // A goal sealed in a box of walls: refused before the episode, naming
    // the map and the task.
    let sealed = dir.path().join("sealed.toml");
    let mut text = String::from("format = 1\nname = \"sealed\"\nbounds = { min = [0.0, 0.0], max = [20.0, 20.0] }\n");
    for (from, to) in [
        ("[4.0, 4.0]", "[8.0, 4.0]"),
        ("[4.0, 8.0]", "[8.0, 8.0]"),
        ("[4.0, 3.9]", "[4.0, 8.1]"),
        ("[8.0, 3.9]", "[8.0, 8.1]"),
    ] {
        text += &format!("[[obstacle]]\ntype = \"wall\"\nfrom = {from}\nto = {to}\nthickness = 0.2\n");
    }
    std::fs::write(&sealed, text).unwrap();
    let sealed_s = sealed.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "run",
                "--map",
                sealed_s,
                "--controller",
                "dwa",
                "--global",
                "astar",
                "--start",
                "2,10",
                "--goal",
                "6,6",
            ],
            "--start/--goal: the goal (6, 6) cannot be reached",
        ),
        (vec!["run", "--map", "maps/home.toml", "--global", "astar", "--unmapped=-1"], "--unmapped -1"),
        (vec!["run", "--map", "maps/home.toml", "--global", "rrt"], "rrt"),
    ];
    for (args, needle) in cases {
        let o = ftrnav(&args);
        let err = stderr(&o);
        assert!(!o.status.success() && err.contains(needle), "{args:?}: expected `{needle}` in: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    assert!(
        stderr(&ftrnav(&["run", "--map", sealed_s, "--global", "astar", "--start", "2,10", "--goal", "6,6"]))
            .contains("sealed.toml")
    );
}

#[test]
fn map_info_reads_every_format() {
    // Every shipped map, and one file of each imported format.
    let mut files: Vec<String> = std::fs::read_dir(root().join("maps"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| format!("maps/{}", p.file_name().unwrap().to_string_lossy()))
        .collect();
    files.sort();
    files.extend(
        [
            "data/barn/grid/grid_1.txt",
            "data/rosmaps/depot.yaml",
            "data/rosmaps/turtlebot3_map.yaml",
            "data/movingai/maps/maze-32-32-4.map",
            "data/movingai/scen/random-32-32-10-random-1.scen",
        ]
        .map(String::from),
    );
    assert!(files.len() > 15, "{files:?}");
    for file in &files {
        let o = ftrnav(&["map", "info", file]);
        assert!(o.status.success(), "{file}: {}", stderr(&o));
        let name = file.replace(['/', '.'], "_");
        insta::assert_snapshot!(format!("map_info__{name}"), stdout(&o));
    }
}

#[test]
fn map_render_writes_png() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("m.png");
    let o = ftrnav(&["map", "render", "maps/home.toml", "-o", png.to_str().unwrap(), "--pairs", "5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
}

/// Every bad input: non-zero exit, a message naming the problem, no panic,
/// no output file left behind.
#[test]
fn bad_input_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let bad_map = dir.path().join("bad.toml");
    std::fs::write(&bad_map, "format = 1\nname = \"x\"\nbounds = { min = [0.0, 0.0], max = [10.0, 10.0] }\n[[obstacle]]\ntype = \"disc\"\ncenter = [5.0, 5.0]\nradius = nan\n").unwrap();
    let out = dir.path().join("out.mcap");
    let out_s = out.to_str().unwrap();
    // A file where the output's folder should be: no folder can be made
    // there, even by root.
    let blocker = dir.path().join("blocker");
    std::fs::write(&blocker, "a file").unwrap();
    let under_file = blocker.join("d.mcap");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["run", "--map", bad_map.to_str().unwrap()], "obstacle[0]"),
        (vec!["run", "--map", "maps/nope.toml"], "nope.toml"),
        (vec!["run", "--map", "maps/home.toml", "--controller", "magic"], "unknown controller `magic`"),
        (vec!["run", "--map", "maps/home.toml", "--start", "16,23", "--goal", "25,25"], "inside an obstacle"),
        // Outside the map: refused, not a planner grid of 40 GB.
        (
            vec!["run", "--map", "maps/home.toml", "--controller", "astar", "--start", "2,2", "--goal", "10000,10000"],
            "goal [10000.0, 10000.0]: outside the map (x 0..30, y 0..30 m)",
        ),
        (vec!["run", "--map", "maps/home.toml", "--start", "-3,2", "--goal", "5,5"], "outside the map"),
        (vec!["run", "--map", "maps/home.toml", "--start", "1,x", "--goal", "5,5"], "--start"),
        (vec!["run", "--map", "maps/home.toml", "--pair", "500"], "--pair 500"),
        (vec!["collect", "--out", out_s, "--episodes", "0"], "--episodes"),
        (vec!["collect", "--out", out_s, "--maps", "empty,atlantis"], "unknown map `atlantis`"),
        (vec!["collect", "--out", under_file.to_str().unwrap(), "--episodes", "1"], "cannot write"),
        (vec!["collect", "--out", out_s, "--maps", "empty,home"], "home is in the test split"),
        (
            vec!["refine", "--model", "models/lstm-ft", "--out", out_s, "--mixed-map", "fig19d-u-shape"],
            "fig19d-u-shape is in the test split",
        ),
        (vec!["refine", "--model", "models/lstm-ft", "--out", out_s, "--test-map", "home"], "--allow-test-maps"),
        (vec!["dataset", "info", "maps/home.toml"], "not an MCAP file"),
    ];
    for (args, needle) in cases {
        let o = ftrnav(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: expected `{needle}` in: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    assert!(!out.exists(), "no partial dataset");
    // An unknown flag is clap's usage error.
    let o = ftrnav(&["run", "--map", "maps/home.toml", "--warp-speed"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--warp-speed"));
}

#[test]
fn collect_then_dataset_info_and_export() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("d.mcap");
    let o =
        ftrnav(&["collect", "--out", ds.to_str().unwrap(), "--episodes", "10", "--test-episodes", "4", "--seed", "5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("20 training sequences (10 mirrored"), "{}", stdout(&o));
    let o = ftrnav(&["dataset", "info", ds.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let info = stdout(&o);
    assert!(info.contains("Train: 20 sequences (10 mirrored)") && info.contains("Test: 4 sequences"), "{info}");
    let csv = dir.path().join("csv");
    let o = ftrnav(&["dataset", "export", ds.to_str().unwrap(), "--csv", csv.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let index = std::fs::read_to_string(csv.join("index.csv")).unwrap();
    assert_eq!(index.lines().count(), 1 + 24);
    let first = index.lines().nth(1).unwrap().split(',').next().unwrap();
    let rows = std::fs::read_to_string(csv.join(first)).unwrap();
    assert!(rows.starts_with("d_L,d_LM,d_M,d_RM,d_R,angle,r_GR,omega\n"));
    // A truncated copy is refused with the file's name.
    let bytes = std::fs::read(&ds).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let o = ftrnav(&["dataset", "info", cut.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("cut.mcap") && stderr(&o).contains("truncated"), "{}", stderr(&o));
}

#[test]
fn run_drives_the_shipped_lstm_planners() {
    for name in ["lstm-ft", "lstm-ftr", "lstm-nav", "astar"] {
        let o = ftrnav(&["run", "--map", "maps/fig19a-near-target.toml", "--controller", name]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let out = stdout(&o);
        assert!(out.contains(&format!("controller   {name}")) && out.contains("outcome      reached"), "{out}");
    }
}

#[test]
fn run_takes_a_model_folder_for_lstm_and_requires_one() {
    let o = ftrnav(&["run", "--map", "fig19a-near-target", "--controller", "lstm", "--model", "models/lstm-ft"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("outcome      reached"), "{}", stdout(&o));
    let o = ftrnav(&["run", "--map", "fig19a-near-target", "--controller", "lstm"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("lstm") && stderr(&o).contains("model"), "{}", stderr(&o));
    let o = ftrnav(&["run", "--map", "fig19a-near-target", "--controller", "lstm", "--model", "no/such/dir"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no/such/dir"), "{}", stderr(&o));
}

#[test]
fn model_jitter_writes_a_seeded_variant_and_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let shipped = root().join("models/lstm-ft");
    let out = |name: &str| dir.path().join(name);
    let jitter = |to: &str, seed: &str| {
        let to = out(to);
        ftrnav(&["model", "jitter", shipped.to_str().unwrap(), "--out", to.to_str().unwrap(), "--seed", seed])
    };
    for (to, seed) in [("a", "1"), ("b", "1"), ("c", "2")] {
        let o = jitter(to, seed);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let load = |to: &str| ftrnav_lstm::Model::load(&out(to)).unwrap();
    let original = ftrnav_lstm::Model::load(&shipped).unwrap();
    assert_eq!(load("a").digest(), load("b").digest(), "the same seed, the same model");
    assert_ne!(load("a").digest(), load("c").digest());
    assert_ne!(load("a").digest(), original.digest());
    assert_eq!(load("a").weights().lstm[0].bias, original.weights().lstm[0].bias);
    let bad =
        ftrnav(&["model", "jitter", shipped.to_str().unwrap(), "--out", out("d").to_str().unwrap(), "--relative=-1"]);
    assert!(!bad.status.success() && stderr(&bad).contains("must be a finite number ≥ 0"), "{}", stderr(&bad));
    assert!(!out("d").exists(), "nothing written");
    let twice = jitter("a", "3");
    assert!(!twice.status.success() && stderr(&twice).contains("already holds a model"), "{}", stderr(&twice));
    assert_eq!(load("a").digest(), load("b").digest(), "the older copy is untouched");
    let missing = ftrnav(&["model", "jitter", "/no/such/model", "--out", out("e").to_str().unwrap()]);
    assert!(
        !missing.status.success() && stderr(&missing).contains("/no/such/model/model.json"),
        "{}",
        stderr(&missing)
    );
}
