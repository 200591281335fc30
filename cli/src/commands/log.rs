//! `ftrnav log info`.

use std::fmt::Write as _;
use std::process::ExitCode;

use anyhow::Result;
use ftrnav_data::{log_summary, read_log};

use crate::args::LogCommand;

/// Runs a log subcommand.
pub fn run(cmd: LogCommand) -> Result<ExitCode> {
    let LogCommand::Info { file } = cmd;
    let s = log_summary(&read_log(&file)?);
    let mut out = String::new();
    let _ = writeln!(out, "file      {}", file.display());
    let _ = writeln!(out, "format    {} (written by {})", s.format_version, s.program_version);
    let outcomes: Vec<String> = s.outcomes.iter().map(|(k, n)| format!("{n} {k}")).collect();
    let _ = writeln!(out, "episodes  {} ({}), {} steps", s.episodes.len(), outcomes.join(", "), s.steps);
    let _ = writeln!(out, "\n{:<12} {:<24} {:>9}", "channel", "schema", "messages");
    for (topic, c) in &s.channels {
        let _ = writeln!(out, "{topic:<12} {:<24} {:>9}", c.schema, c.messages);
    }
    let _ = writeln!(
        out,
        "\n{:>5}  {:<20} {:<12} {:<10} {:>6} {:>9}",
        "index", "map", "controller", "outcome", "steps", "path (m)"
    );
    for e in &s.episodes {
        let len = e.path_length.map(|l| format!("{l:.3}")).unwrap_or_else(|| "-".into());
        let _ = writeln!(
            out,
            "{:>5}  {:<20} {:<12} {:<10} {:>6} {:>9}",
            e.index, e.map, e.controller, e.outcome, e.steps, len
        );
    }
    #[allow(clippy::print_stdout)]
    {
        print!("{out}");
    }
    Ok(ExitCode::SUCCESS)
}
