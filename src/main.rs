//! The probecut command line: parses arguments, calls the library, prints, sets the exit code.
//! Exit status: 0 success; 1 some frames failed (the others are still written); 2 unusable
//! input or arguments.

mod cli;

use clap::Parser;
use cli::{Cli, Command};
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Before any thread starts: under `ulimit -v` the allocator's per-thread arenas would
    // take address space the memory budget cannot see.
    probecut::io::memory::fit_allocator_to_limits();
    let result = match cli.command {
        Command::Extract(args) => cli::extract(args),
        Command::Track(args) => cli::track(args),
        Command::Report(args) => cli::report(args),
        Command::Smooth(args) => cli::smooth(args),
        Command::Check(args) => cli::check_reports(args),
        Command::Merge(args) => cli::merge(args),
        Command::Eval(args) => cli::eval(args),
        Command::Preview(args) => cli::preview(args),
        Command::Render(args) => cli::render(args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!(
                "probecut: error: {}",
                cli::with_hint(&e.to_string(), e.remedy())
            );
            ExitCode::from(2)
        }
    }
}
