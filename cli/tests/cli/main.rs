//! The command line as a user meets it: one test binary, one module per
//! area, sharing the helpers below.

// Helpers may unwrap too: a panic in a test is a failed test.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod basics;
mod disk;
mod evaluate;
mod imitate;
mod kill;
mod live;
mod refine;

/// Runs the built `ftrnav` from the repository root with `threads` worker threads.
pub fn ftrnav_threads(args: &[&str], threads: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ftrnav"))
        .args(args)
        .current_dir(root())
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .expect("runs")
}

/// Runs the built `ftrnav` with 2 worker threads.
pub fn ftrnav(args: &[&str]) -> Output {
    ftrnav_threads(args, "2")
}

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}
