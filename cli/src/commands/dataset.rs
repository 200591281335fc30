//! `ftrnav dataset info` and `ftrnav dataset export`.

use std::fmt::Write as _;
use std::process::ExitCode;

use anyhow::{Context, Result};
use ftrnav_data::{Dataset, FEATURES, Split};

use crate::args::DatasetCommand;
use crate::output::write_atomic;

/// Runs a dataset subcommand.
pub fn run(cmd: DatasetCommand) -> Result<ExitCode> {
    match cmd {
        DatasetCommand::Info { file } => {
            let ds = Dataset::read_mcap(&file)?;
            let mut out = String::new();
            let _ = writeln!(out, "file        {}", file.display());
            let _ = writeln!(out, "seed        {}", ds.info.seed);
            let _ = writeln!(out, "maps        {}", ds.info.maps.join(", "));
            let _ = writeln!(out, "controllers {}", ds.info.controllers.join(", "));
            let _ = writeln!(out, "digest      {}", ds.digest());
            for split in [Split::Train, Split::Test] {
                let s = ds.stats(split);
                let _ = writeln!(
                    out,
                    "\n{:?}: {} sequences ({} mirrored), {} steps, length {}–{}",
                    split, s.sequences, s.mirrored, s.steps, s.length_range[0], s.length_range[1]
                );
                let maps: Vec<String> = s.maps.iter().map(|(m, n)| format!("{m} {n}")).collect();
                let _ = writeln!(out, "  per map: {}", maps.join(", "));
                let _ = writeln!(out, "  {:<8} {:>10} {:>10} {:>10}", "column", "min", "max", "mean");
                for (name, [lo, hi, mean]) in FEATURES.iter().zip(&s.columns) {
                    let _ = writeln!(out, "  {name:<8} {lo:>10.4} {hi:>10.4} {mean:>10.4}");
                }
            }
            #[allow(clippy::print_stdout)]
            {
                print!("{out}");
            }
            Ok(ExitCode::SUCCESS)
        }
        DatasetCommand::Export { file, csv } => {
            let ds = Dataset::read_mcap(&file)?;
            std::fs::create_dir_all(&csv).with_context(|| format!("{}: cannot create folder", csv.display()))?;
            let mut index = String::from("file,split,episode,map,controller,seed,mirrored,outcome,steps\n");
            for (i, s) in ds.sequences.iter().enumerate() {
                let name = format!(
                    "{:04}-{}-{}{}.csv",
                    i,
                    format!("{:?}", s.meta.split).to_lowercase(),
                    s.meta.map,
                    if s.meta.mirrored { "-mirrored" } else { "" }
                );
                let mut text = FEATURES.join(",");
                text.push('\n');
                for (row, w) in s.inputs.iter().zip(&s.omega) {
                    for v in row {
                        let _ = write!(text, "{v},");
                    }
                    let _ = writeln!(text, "{w}");
                }
                write_atomic(&csv.join(&name), text.as_bytes())?;
                let _ = writeln!(
                    index,
                    "{name},{},{},{},{},{},{},{},{}",
                    format!("{:?}", s.meta.split).to_lowercase(),
                    s.meta.episode,
                    s.meta.map,
                    s.meta.controller,
                    s.meta.seed,
                    s.meta.mirrored,
                    s.meta.outcome.as_str(),
                    s.len()
                );
            }
            write_atomic(&csv.join("index.csv"), index.as_bytes())?;
            #[allow(clippy::print_stdout)]
            {
                println!("wrote {} sequences and index.csv to {}", ds.sequences.len(), csv.display());
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
