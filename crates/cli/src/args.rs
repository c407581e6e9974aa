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
    /// Train a self-organizing map: the motion map of a 2-link arm.
    Som(SomArgs),
    /// Plan a path around obstacles on a motion map (Saxon & Mukerjee, Sayers Fig. 5.2).
    Plan(PlanArgs),
    /// Fit inverse-dynamics models to a log (CSV with q…, qd…, qdd…, tau… columns) and compare them.
    Fit(Box<FitArgs>),
    /// Predict torques with a fitted model.
    Predict(PredictArgs),
}

#[derive(Debug, Args)]
pub(crate) struct FitArgs {
    /// The log: a CSV with a header naming the joint positions, velocities, accelerations and
    /// targets (q1…, qd1…, qdd1…, tau1… unless --columns says otherwise).
    #[arg(long)]
    pub(crate) data: PathBuf,
    /// Column names: ROLE=PREFIX* or ROLE=NAME,NAME… for the roles q, qd, qdd, tau, separated by
    /// ';' (e.g. "q=pos*;qd=vel*;tau=effort1,effort2"). Missing roles keep q*, qd*, qdd*, tau*.
    #[arg(long)]
    pub(crate) columns: Option<String>,
    /// The arm, for the rigid-body model and the preorganized layer (without it, the generic
    /// layer of sin/cos terms).
    #[arg(long)]
    pub(crate) urdf: Option<PathBuf>,
    /// Gravity for the URDF arm, m/s².
    #[arg(long, default_value = "0,0,-9.81", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub(crate) gravity: [f64; 3],
    /// Methods, comma-separated: rigid-body (or known-functions), mlp, preorganized, features,
    /// features-online, or all (the first three and features).
    #[arg(long, default_value = "all")]
    pub(crate) method: String,
    /// Held-out part: blocks:FRACTION (the first FRACTION of rows trains) or trajectory-column:NAME
    /// (whole trajectories; the last 30 % of them are held out).
    #[arg(long, default_value = "blocks:0.7")]
    pub(crate) split: String,
    /// Fraction of the training part (its last rows or trajectories) kept aside for early
    /// stopping and hyper-parameters.
    #[arg(long, default_value_t = 0.2)]
    pub(crate) validation: f64,
    /// Sample step (s), to derive absent qd (from q) or qdd (from qd, or q) columns.
    #[arg(long)]
    pub(crate) dt: Option<f64>,
    /// The derivative filter: central, savgol:WINDOW or savgol:WINDOW:ORDER.
    #[arg(long, default_value = "central")]
    pub(crate) filter: String,
    /// Derive qdd from q (twice) even when qd columns exist.
    #[arg(long)]
    pub(crate) qdd_from_q: bool,
    /// How the known layer's weights are tied: free (one per unit and joint, as Tsuji & Ito's
    /// Fig. 4), base (the base parameters), physical (the links' standard parameters) or
    /// consistent (physical, kept physically consistent). Default: base with --urdf, else free.
    #[arg(long)]
    pub(crate) tying: Option<String>,
    /// Per-joint friction columns: none, viscous, coulomb or both (viscous,coulomb).
    #[arg(long, default_value = "viscous,coulomb")]
    pub(crate) friction: String,
    /// The Coulomb column: sign, or tanh:EPSILON (rad/s).
    #[arg(long, default_value = "tanh:0.01")]
    pub(crate) coulomb: String,
    /// No armature (reflected rotor inertia) column per joint.
    #[arg(long)]
    pub(crate) no_armature: bool,
    /// Keep only the parameters the URDF has: those zero in it (a centre of mass on an axis)
    /// are taken as structurally zero.
    #[arg(long)]
    pub(crate) prune_zero: bool,
    /// Optimizer of the network and joint training: adam, sgd, momentum, dbd (delta-bar-delta)
    /// or lm (Levenberg–Marquardt, for small problems).
    #[arg(long, default_value = "adam")]
    pub(crate) optimizer: String,
    /// Learning rate, or for lm the initial damping (default: the optimizer's own).
    #[arg(long)]
    pub(crate) lr: Option<f64>,
    /// Full-batch training iterations.
    #[arg(long, default_value_t = 3000)]
    pub(crate) iterations: usize,
    /// Early stopping on the validation rows: g-index (Tsuji & Ito's generalization index),
    /// held-out (their nMSE) or none.
    #[arg(long, default_value = "held-out")]
    pub(crate) stop: String,
    /// Iterations without a new validation minimum before stopping.
    #[arg(long, default_value_t = 500)]
    pub(crate) patience: usize,
    /// Only the network learns in the joint stage; the known weights stay at least squares.
    #[arg(long)]
    pub(crate) freeze_known: bool,
    /// Hidden layer widths, comma-separated.
    #[arg(long, default_value = "32,32")]
    pub(crate) hidden: String,
    /// Hidden activation: tanh or sigmoid.
    #[arg(long, default_value = "tanh")]
    pub(crate) activation: String,
    /// Random Fourier features.
    #[arg(long, default_value_t = 500)]
    pub(crate) features: usize,
    /// Their kernel length scale in standardised units, or auto (chosen on the validation rows).
    #[arg(long, default_value = "auto")]
    pub(crate) length_scale: String,
    /// Their ridge.
    #[arg(long, default_value_t = 1e-3)]
    pub(crate) ridge: f64,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Where to save the best model (by held-out nMSE), JSON, written atomically; beside it
    /// MODEL.comparison.csv and, for a known layer, MODEL.parameters.csv.
    #[arg(long)]
    pub(crate) out: PathBuf,
}

#[derive(Debug, Args)]
pub(crate) struct PredictArgs {
    /// Model file from `neuromotor fit`.
    #[arg(long)]
    pub(crate) model: PathBuf,
    /// CSV with the joint columns (as for fit).
    #[arg(long)]
    pub(crate) data: PathBuf,
    /// Column names, as for fit.
    #[arg(long)]
    pub(crate) columns: Option<String>,
    /// Sample step (s), to derive absent qd or qdd columns.
    #[arg(long)]
    pub(crate) dt: Option<f64>,
    /// The derivative filter: central, savgol:WINDOW or savgol:WINDOW:ORDER.
    #[arg(long, default_value = "central")]
    pub(crate) filter: String,
    /// Where to write the predictions (CSV; default standard output), atomically.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub(crate) struct SomArgs {
    #[command(subcommand)]
    pub(crate) action: SomAction,
}

#[derive(Debug, Subcommand)]
pub(crate) enum SomAction {
    /// Train the motion map (θ1, θ2, x, y) of a planar 2-link arm (Sayers' Fig. 5.3 settings).
    MotionMap {
        /// Built-in arm (2-link planar).
        #[arg(long, default_value = "sayers", conflicts_with = "urdf")]
        model: String,
        /// Or a URDF arm with two joints moving in the x–y plane.
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// Lattice rows × columns.
        #[arg(long, default_value = "20x20", value_parser = parse_size)]
        size: (usize, usize),
        /// Training trials.
        #[arg(long, default_value_t = 60_000)]
        trials: usize,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output map file (JSON, written atomically).
        #[arg(long)]
        out: PathBuf,
    },
}

fn parse_size(s: &str) -> Result<(usize, usize), String> {
    let (a, b) =
        s.split_once(['x', 'X', '×']).ok_or_else(|| format!("expected ROWSxCOLS, got '{s}'"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<usize>()
            .map_err(|_| format!("'{v}' is not a positive integer"))
            .and_then(|n| if n > 0 { Ok(n) } else { Err("sizes must be positive".into()) })
    };
    Ok((p(a)?, p(b)?))
}

/// An obstacle given on the command line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum ObstacleArg {
    Circle([f64; 3]),
    Box([f64; 4]),
}

fn parse_obstacle(s: &str) -> Result<ObstacleArg, String> {
    let (kind, rest) = s
        .split_once(':')
        .ok_or_else(|| format!("expected circle:x,y,r or box:x0,y0,x1,y1, got '{s}'"))?;
    let nums: Vec<f64> = rest
        .split(',')
        .map(|v| v.trim().parse::<f64>().map_err(|_| format!("'{v}' is not a number")))
        .collect::<Result<_, _>>()?;
    if nums.iter().any(|v| !v.is_finite()) {
        return Err("obstacle values must be finite".into());
    }
    match (kind, nums.as_slice()) {
        ("circle", &[x, y, r]) if r > 0.0 => Ok(ObstacleArg::Circle([x, y, r])),
        ("circle", &[_, _, _]) => Err("a circle needs a positive radius".into()),
        ("box", &[x0, y0, x1, y1]) if x0 < x1 && y0 < y1 => Ok(ObstacleArg::Box([x0, y0, x1, y1])),
        ("box", &[_, _, _, _]) => Err("a box needs x0 < x1 and y0 < y1".into()),
        ("circle", _) => Err(format!("circle needs x,y,r (3 numbers), got {}", nums.len())),
        ("box", _) => Err(format!("box needs x0,y0,x1,y1 (4 numbers), got {}", nums.len())),
        (k, _) => Err(format!("unknown obstacle kind '{k}' (circle or box)")),
    }
}

fn parse_pair(s: &str) -> Result<[f64; 2], String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 2 {
        return Err(format!("expected two comma-separated numbers, got '{s}'"));
    }
    let mut v = [0.0f64; 2];
    for (o, p) in v.iter_mut().zip(parts) {
        *o = p.trim().parse().map_err(|_| format!("'{p}' is not a number"))?;
        if !o.is_finite() {
            return Err(format!("'{p}' is not finite"));
        }
    }
    Ok(v)
}

#[derive(Debug, Args)]
pub(crate) struct PlanArgs {
    /// Motion map file (from `neuromotor som motion-map` or `report/sayers/motion_map.json`).
    #[arg(long)]
    pub(crate) map: PathBuf,
    /// The arm: a built-in 2-link model.
    #[arg(long, default_value = "sayers")]
    pub(crate) model: String,
    /// Start posture θ1,θ2 (rad).
    #[arg(long, value_parser = parse_pair, allow_hyphen_values = true)]
    pub(crate) from: [f64; 2],
    /// Goal point x,y of the end effector.
    #[arg(long, value_parser = parse_pair, allow_hyphen_values = true)]
    pub(crate) to: [f64; 2],
    /// Obstacles: circle:x,y,r or box:x0,y0,x1,y1 (repeatable).
    #[arg(long = "obstacle", value_parser = parse_obstacle, allow_hyphen_values = true)]
    pub(crate) obstacles: Vec<ObstacleArg>,
    /// Search: the wavefront of Fig. 5.2, or a shortest path on the lattice.
    #[arg(long, default_value = "wavefront")]
    pub(crate) search: String,
    /// Plot of the plan (PNG, or SVG by extension).
    #[arg(long)]
    pub(crate) plot: Option<PathBuf>,
    /// Write the plan as JSON here.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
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
