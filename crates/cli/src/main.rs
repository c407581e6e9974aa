//! `neuromotor`: the command-line tool — built-in arms, dynamics of any URDF arm, and the
//! reproduction of the papers' tables and figures as a report.
//!
//! ```text
//! neuromotor models                      # list the built-in arms
//! neuromotor models export sm2 > sm2.urdf
//! neuromotor dynamics --urdf arm.urdf --quantity rnea --input states.csv
//! neuromotor reproduce                   # every experiment into ./report/
//! ```

use std::process::ExitCode;

use clap::Parser;

mod args;
mod commands;
mod output;
mod progress;
mod render;
mod values;

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: args::Cli) -> anyhow::Result<()> {
    match cli.command {
        args::Command::Models(a) => commands::models::run(a),
        args::Command::Dynamics(a) => commands::dynamics::run(a),
        args::Command::Reproduce(a) => commands::reproduce::run(a),
        args::Command::Som(a) => commands::som::run(a),
        args::Command::Plan(a) => commands::plan::run(a),
        args::Command::Fit(a) => commands::fit::run(*a),
        args::Command::Predict(a) => commands::fit::predict(a),
        args::Command::Readme(a) => commands::readme::run(a),
    }
}
