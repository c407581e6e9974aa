//! `neuromotor`: the command-line tool (see the `neuromotor_cli` library for what it does).

fn main() -> std::process::ExitCode {
    neuromotor_cli::main()
}
