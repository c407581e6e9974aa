//! Command-line arguments (clap), validated before use.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// neuromotor: neural-network learning control of robot arms.
#[derive(Debug, Parser)]
#[command(name = "neuromotor", version, about)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Debug, Subcommand)]
pub(crate) enum Command {
    /// List the built-in arms, or export one as URDF.
    Models(ModelsArgs),
    /// Rigid-body dynamics of a URDF arm for each row of a CSV of states.
    Dynamics(DynamicsArgs),
    /// Run experiments and write the report (all of them into ./report/ by default).
    Reproduce(ReproduceArgs),
}

#[derive(Debug, Args)]
pub(crate) struct ModelsArgs {
    #[command(subcommand)]
    pub(crate) action: Option<ModelsAction>,
}

#[derive(Debug, Subcommand)]
pub(crate) enum ModelsAction {
    /// Write a built-in arm's URDF (to stdout, or to --out).
    Export {
        /// Model name (see `neuromotor models`).
        name: String,
        /// Output file (written atomically); stdout when absent.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// Which dynamics quantity to compute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Quantity {
    /// Inverse dynamics τ = M q̈ + C q̇ + g (input q, q̇, q̈).
    Rnea,
    /// Gravity torque g(q) (input q, or q, q̇, q̈ with the rest ignored).
    Gravity,
    /// Bias forces C q̇ + g (input q, q̇, q̈ with q̈ ignored).
    Nle,
    /// Mass matrix M(q), row-major `M_r_c` (input as for gravity).
    Mass,
    /// Forward dynamics q̈ (input q, q̇, τ).
    Aba,
    /// The regressor Y(q, q̇, q̈), row-major `Y_r_c` over 10 standard parameters per link.
    Regressor,
}

#[derive(Debug, Args)]
pub(crate) struct DynamicsArgs {
    /// The arm.
    #[arg(long)]
    pub(crate) urdf: PathBuf,
    /// The tip link, when the URDF tree branches.
    #[arg(long)]
    pub(crate) tip: Option<String>,
    /// What to compute.
    #[arg(long, value_enum)]
    pub(crate) quantity: Quantity,
    /// CSV with a header row, then n columns of q, n of q̇, n of q̈ (τ for aba), in the chain's joint order.
    #[arg(long)]
    pub(crate) input: PathBuf,
    /// Gravity in base coordinates, m/s².
    #[arg(long, default_value = "0,0,-9.81", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub(crate) gravity: [f64; 3],
}

fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        return Err(format!("expected X,Y,Z, got '{s}'"));
    }
    let mut v = [0.0f64; 3];
    for (o, p) in v.iter_mut().zip(parts) {
        *o = p.trim().parse().map_err(|_| format!("'{p}' is not a number"))?;
        if !o.is_finite() {
            return Err(format!("'{p}' is not finite"));
        }
    }
    Ok(v)
}

#[derive(Debug, Args)]
pub(crate) struct ReproduceArgs {
    /// Experiments to run (see --list); none or `all` runs every one.
    pub(crate) names: Vec<String>,
    /// Output directory.
    #[arg(long, default_value = "report")]
    pub(crate) out: PathBuf,
    /// Base seed of every random thing.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// List the experiments and exit.
    #[arg(long)]
    pub(crate) list: bool,
    /// No progress bars.
    #[arg(long)]
    pub(crate) quiet: bool,
}
