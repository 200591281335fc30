//! `ftrnav refine` as a user meets it, on a tiny configuration: files
//! written, kill-and-resume, thread-count independence, recording.

use std::path::{Path, PathBuf};

use crate::ftrnav_threads as ftrnav;

fn ok(args: &[&str], threads: &str) -> String {
    let o = ftrnav(args, threads);
    assert!(o.status.success(), "ftrnav {args:?}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn test_maps_are_refused_for_learning_unless_allowed() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("home.mcap");
    let collect = ["collect", "--out", s(&data), "--maps", "home", "--episodes", "2", "--test-episodes", "0"];
    let o = ftrnav(&collect, "2");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("home is in the test split") && err.contains("--allow-test-maps"), "{err}");
    assert!(!data.exists());
    let o = ftrnav(&[&collect[..], &["--allow-test-maps"]].concat(), "2");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("warning: --allow-test-maps"));
    // pretrain on it is refused in turn: the dataset's sequences are on home.
    let model = dir.path().join("m");
    let pre = ["pretrain", "--data", s(&data), "--out", s(&model), "--epochs", "1", "--success-pairs", "0"];
    let o = ftrnav(&pre, "2");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("home is in the test split") && err.contains("home.mcap"), "{err}");
    assert!(!model.exists());
}

/// A small `L8F4` planner pretrained on a few FL episodes.
pub(crate) fn tiny_model(dir: &Path) -> PathBuf {
    let data = dir.join("fl.mcap");
    let model = dir.join("lstm-ft");
    ok(&["collect", "--out", s(&data), "--maps", "empty", "--episodes", "6", "--test-episodes", "0"], "2");
    ok(
        &[
            "pretrain",
            "--data",
            s(&data),
            "--out",
            s(&model),
            "--hidden",
            "L8F4",
            "--epochs",
            "20",
            "--batch",
            "12",
            "--lr",
            "0.01",
            "--success-pairs",
            "0",
        ],
        "2",
    );
    model
}

/// 3 iterations (e = 0.5, 0.3, 0.1) of 1 + 1 pairs and 2 FL sequences.
pub(crate) fn refine_args<'a>(model: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "refine",
        "--model",
        s(model),
        "--out",
        s(out),
        "--seed",
        "5",
        "--rounds",
        "1",
        "--exploration-step",
        "0.2",
        "--paths",
        "3",
        "--attempts",
        "6",
        "--dense-map",
        "empty",
        "--dense-pairs",
        "1",
        "--mixed-pairs",
        "1",
        "--fl-maps",
        "empty",
        "--fl-sequences",
        "2",
        "--fl-pool",
        "4",
        "--epochs",
        "2",
        "--batch",
        "8",
        "--test-pairs",
        "4",
    ];
    v.extend_from_slice(extra);
    v
}

fn best_digest(out: &Path) -> String {
    let state: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("state.json")).unwrap()).unwrap();
    assert_eq!(state["last_iteration"], 3);
    state["best_digest"].as_str().unwrap().to_string()
}

#[test]
fn refine_writes_checkpoints_and_resumes_to_the_same_result_on_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let model = tiny_model(dir.path());

    let straight = dir.path().join("straight");
    let rec = dir.path().join("chosen.mcap");
    let out = ok(&refine_args(&model, &straight, &["--record", s(&rec)]), "1");
    assert!(out.contains("| iter | round |"), "{out}");
    assert!(out.contains("best        iteration"), "{out}");
    for f in ["state.json", "curve.csv", "fig16-success-rate.svg", "fig16-success-rate.png", "fig17-path-length.svg"] {
        assert!(straight.join(f).is_file(), "{f} missing");
    }
    for d in ["iter-000", "iter-003", "best"] {
        assert!(straight.join(d).join("model.safetensors").is_file(), "{d} missing");
    }
    let csv = std::fs::read_to_string(straight.join("curve.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5, "{csv}");
    let info = ok(&["log", "info", s(&rec)], "2");
    assert!(info.contains("lstm-explore"), "{info}");

    // The same run split by a stop after iteration 1, on 2 threads.
    let split = dir.path().join("split");
    let out = ok(&refine_args(&model, &split, &["--stop-after", "1"]), "2");
    assert!(out.contains("continue with --resume"), "{out}");
    let o = ftrnav(&refine_args(&model, &split, &[]), "2");
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"));
    ok(&refine_args(&model, &split, &["--resume"]), "2");
    assert_eq!(best_digest(&straight), best_digest(&split));
    let a = std::fs::read(straight.join("best/model.safetensors")).unwrap();
    let b = std::fs::read(split.join("best/model.safetensors")).unwrap();
    assert!(a == b, "best models differ");
}
