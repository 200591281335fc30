//! `ftrnav`: local path planning for a differential-drive robot with a 180°
//! lidar — simulation, data collection, training and evaluation.
//!
//! The binary is thin: it parses arguments and calls the library crates.
//! Each subcommand lives in `commands/`.

use std::process::ExitCode;

use clap::Parser;

mod args;
mod commands;
mod hints;
mod live;
mod maps;
mod output;

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    ftrnav_lstm::keep_freed_memory();
    set_thread_count(cli.threads);
    match commands::run(cli) {
        Ok(code) => code,
        Err(err) => {
            #[allow(clippy::print_stderr)]
            {
                eprintln!("error: {}", hints::describe(&err));
            }
            ExitCode::FAILURE
        }
    }
}

/// rayon and candle size their pools from `RAYON_NUM_THREADS`; unset,
/// candle re-reads /proc/cpuinfo on every matrix product (~17 µs each).
/// Set it once from `--threads` (or the core count when neither is given),
/// before any thread exists.
fn set_thread_count(threads: Option<usize>) {
    let current = std::env::var("RAYON_NUM_THREADS").ok().and_then(|v| v.parse::<usize>().ok()).filter(|&n| n > 0);
    let n = threads.filter(|&n| n > 0).or(current);
    if threads.is_some() || current.is_none() {
        let n = n.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
        // SAFETY: called in `main` right after argument parsing, while the process has a
        // single thread, so no other thread can read the environment.
        #[allow(unsafe_code)]
        unsafe {
            std::env::set_var("RAYON_NUM_THREADS", n.to_string());
        }
    }
}
