//! `brace`: the command-line tool. Thin over the library: parse, call, print, write files.

mod dynamics;
mod figures;
mod optimize;
mod paper;
mod run;
mod sweep;
mod plot;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "brace", version, about = "Simulate DC-motor-driven robot arms braced on their environment")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Joint-space dynamics terms of a robot at one state (paper Eq 19).
    Dynamics(dynamics::Args),
    /// Simulate one scenario: timeseries.csv, summary.json and plots.
    Run(run::Args),
    /// The paper study: every experiment, figures, tables and a report (index.html, report.md).
    Paper(paper::Args),
    /// Run a scenario over the Cartesian product of parameter values, in parallel, resumable.
    Sweep(sweep::Args),
    /// Merge the shard folders of one sweep (`brace sweep --shard I/N`) into the whole sweep.
    Merge(sweep::MergeArgs),
    /// Find the parameters (the bracing position) that optimise an objective.
    Optimize(optimize::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Dynamics(a) => dynamics::run(a),
        Command::Run(a) => run::run_cmd(a),
        Command::Paper(a) => paper::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Merge(a) => sweep::merge(a),
        Command::Optimize(a) => optimize::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Print to stdout; a closed pipe (`brace ... | head`) ends quietly instead of panicking.
pub fn print_stdout(text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|_| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => Ok(r?),
    }
}
