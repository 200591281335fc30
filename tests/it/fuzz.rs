//! Replays every fuzz target's seeds (`fuzz/seeds/TARGET/`), kept findings
//! (`fuzz/regressions/TARGET/`), minimised corpus (`fuzz/min/TARGET/`,
//! `scripts/fuzz --min`) and, where `scripts/fuzz` has grown one here, its
//! whole corpus (`fuzz/corpus/TARGET/`, not in git) through the same
//! bodies the fuzzer runs (`ftrnav_tests::fuzz`), on the stable toolchain:
//! a past finding that comes back fails here.

use std::path::Path;

use ftrnav_tests::fuzz::TARGETS;
use ftrnav_tests::repo_root;

/// The files of `dir`, sorted (none when it does not exist).
fn inputs(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .map(|d| d.filter_map(Result::ok).map(|e| e.path()).filter(|p| p.is_file()).collect())
        .unwrap_or_default();
    files.sort();
    files
}

#[test]
fn every_target_has_a_fuzz_target_file_and_seeds() {
    let fuzz = repo_root().join("fuzz");
    for (name, _) in TARGETS {
        let target = fuzz.join("fuzz_targets").join(format!("{name}.rs"));
        let text = std::fs::read_to_string(&target).unwrap_or_else(|e| panic!("{}: {e}", target.display()));
        assert!(
            text.contains(&format!("ftrnav_tests::fuzz::{name}(data)")),
            "{} does not call its body",
            target.display()
        );
        assert!(!inputs(&fuzz.join("seeds").join(name)).is_empty(), "fuzz/seeds/{name} is empty");
        assert!(
            !inputs(&fuzz.join("min").join(name)).is_empty(),
            "fuzz/min/{name} is empty: run scripts/fuzz --min {name}"
        );
    }
    // And no target file without a body.
    let files = inputs(&fuzz.join("fuzz_targets"));
    assert_eq!(files.len(), TARGETS.len(), "{files:?}");
}

#[test]
fn corpora_and_kept_findings_replay_without_a_panic() {
    let fuzz = repo_root().join("fuzz");
    for (name, body) in TARGETS {
        let mut accepted = 0;
        for place in ["seeds", "regressions", "min", "corpus"] {
            for file in inputs(&fuzz.join(place).join(name)) {
                let data = std::fs::read(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
                let run = std::panic::catch_unwind(|| body(&data));
                assert!(run.is_ok(), "{name}: {} panics", file.display());
                accepted += usize::from(run.unwrap_or(false));
            }
        }
        // The seeds are real inputs: the fuzzer starts past the readers'
        // first checks.
        assert!(accepted > 0, "{name}: the reader accepts none of its seeds");
    }
}
