//! # neuromotor (the command line)
//!
//! The `neuromotor` tool — built-in arms, dynamics of any URDF arm, `fit` / `predict` on
//! logs, maps and planning, and the reproduction of the papers' tables and figures as a report
//! — as a library, so that the binary is one call and the CLI's own input parsers can be
//! fuzzed ([`inputs`]).
//!
//! ```text
//! neuromotor models                      # list the built-in arms
//! neuromotor models export sm2 > sm2.urdf
//! neuromotor dynamics --urdf arm.urdf --quantity rnea --input states.csv
//! neuromotor reproduce                   # every experiment into ./report/
//! ```
//!
//! ```
//! // The option parsers answer any text with a value or an error.
//! neuromotor_cli::inputs::option_values(b"circle:1,2,0.5\nbox:0,0,1\n20x20\n");
//! neuromotor_cli::inputs::states_csv(b"q0,q1,q2\n0,0.5,nan\n");
//! ```

use std::process::ExitCode;

use clap::Parser;

mod args;
mod commands;
mod output;
mod progress;
mod render;
mod values;

pub mod inputs;

/// Parses the process's arguments and runs the command; errors are printed to standard
/// error and give a failing exit code.
pub fn main() -> ExitCode {
    let cli = args::Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Runs one command given as its arguments (without the program name), as the binary would:
/// the same parsing, the same checks, the same messages — for the Python package, which calls
/// `fit`, `som` and `plan` this way. A usage error is returned with clap's text.
///
/// # Errors
/// Whatever the command reports (the binary prints it after `error:`).
pub fn run_args<I, S>(args: I) -> anyhow::Result<()>
where
    I: IntoIterator<Item = S>,
    S: Into<std::ffi::OsString> + Clone,
{
    let argv = std::iter::once(std::ffi::OsString::from("neuromotor"))
        .chain(args.into_iter().map(Into::into));
    let cli = args::Cli::try_parse_from(argv).map_err(|e| anyhow::anyhow!("{}", e.render()))?;
    run(cli)
}

/// One cell of a sweep (`neuromotor sweep`).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepCell {
    /// Its index (what `--cell` takes).
    pub index: usize,
    /// Its seed.
    pub seed: u64,
    /// Each swept or fixed option and its value.
    pub settings: Vec<(String, String)>,
    /// Whether it has finished.
    pub done: bool,
}

/// The cells of a sweep file, as `neuromotor sweep FILE --list` lists them — for running
/// them on another engine (the Python package's Ray runner), each with `sweep FILE --cell K`.
///
/// # Errors
/// The file cannot be read or is not a valid sweep (the message names it and the field).
pub fn sweep_cells(path: &std::path::Path) -> anyhow::Result<Vec<SweepCell>> {
    commands::sweep::cells(path)
}

fn run(cli: args::Cli) -> anyhow::Result<()> {
    // A misspelt kernel choice is an error, not a silent fallback to another kernel's numbers.
    neuromotor_nn::Kernel::from_env().map_err(anyhow::Error::msg)?;
    match cli.command {
        args::Command::Models(a) => commands::models::run(a),
        args::Command::Dynamics(a) => commands::dynamics::run(a),
        args::Command::Reproduce(a) => commands::reproduce::run(a),
        args::Command::Som(a) => commands::som::run(a),
        args::Command::Plan(a) => commands::plan::run(a),
        args::Command::Fit(a) => commands::fit::run(*a),
        args::Command::Predict(a) => commands::fit::predict(a),
        args::Command::Readme(a) => commands::readme::run(a),
        args::Command::Reach(a) => commands::reach::run(a),
        args::Command::Serve(a) => commands::serve::serve(a),
        args::Command::Learn(a) => commands::learn::run(a),
        args::Command::Replay(a) => commands::serve::replay(a),
        args::Command::Sweep(a) => commands::sweep::run(a),
        args::Command::Ros2(c) => commands::ros2::run(c),
    }
}
