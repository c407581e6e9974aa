//! Command-line arguments (clap), validated before use.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use neuromotor_invdyn::log::{ColumnMap, Derivative, Split};
use neuromotor_invdyn::Coulomb;
use neuromotor_robot::models::Model;

use crate::values::{
    self, ActivationArg, BasisArg, ExperimentArg, FrictionArg, LengthScale, MethodArg, ObstacleArg,
    OptimizerArg, SearchArg, StopArg, TyingArg,
};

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
    /// Camera-guided reaching (Martinez & Schulten): train a reacher in the simulated scene,
    /// or run one on random targets.
    Reach(ReachArgs),
    /// Regenerate (or check) the result tables of a Markdown file from a report.
    Readme(ReadmeArgs),
    /// Teleoperated learning in the browser (Newton & Xu, Section 5): run the arm under PID +
    /// feedback-error learning in real time and serve the page that drives it.
    Serve(ServeArgs),
    /// Feedback-error learning on any arm, on our plant or MuJoCo's: PID alone along held-out
    /// random moves, on-line training along others, and the same test with the networks frozen.
    Learn(LearnArgs),
    /// Replay a teleoperation recording tick for tick and check it reproduces bit for bit.
    Replay(ReplayArgs),
    /// Seeds × settings of an experiment or of `fit` (a TOML file): run locally (resumable,
    /// finished cells skipped), one cell (a cluster task), gather the tables, or emit a Slurm
    /// array job.
    Sweep(SweepArgs),
    /// On a real robot: a ROS 2 node driving an arm through ros2_control's effort interface,
    /// or a simulated robot behind the same topics.
    #[command(subcommand)]
    Ros2(Ros2Command),
}

#[derive(Debug, Subcommand)]
pub(crate) enum Ros2Command {
    /// Drive the arm: joint states in (`sensor_msgs/JointState`, by name), efforts out
    /// (`std_msgs/Float64MultiArray` in the URDF's joint order), a watchdog on the states.
    Control(Ros2ControlArgs),
    /// A simulated robot behind the same topics: publishes its joint states, applies the
    /// effort commands.
    Sim(Ros2SimArgs),
}

/// What both ROS 2 commands share.
#[derive(Debug, Args)]
pub(crate) struct Ros2Common {
    /// The arm.
    #[arg(long)]
    pub(crate) urdf: PathBuf,
    /// Rate, Hz.
    #[arg(long, default_value_t = 250.0, value_parser = values::positive)]
    pub(crate) rate: f64,
    /// The DDS domain (ROS_DOMAIN_ID), 0–232.
    #[arg(long, default_value_t = 0, env = "ROS_DOMAIN_ID",
          value_parser = clap::value_parser!(u16).range(0..=232))]
    pub(crate) domain: u16,
    /// Keep DDS on loopback (one machine).
    #[arg(long, conflicts_with = "interface")]
    pub(crate) only_loopback: bool,
    /// Use only this interface's address (repeatable); default: every interface, as ROS 2.
    #[arg(long)]
    pub(crate) interface: Vec<std::net::IpAddr>,
    /// DDS Security as SROS2 configures it: an enclave's folder of a keystore
    /// (`KEYSTORE/enclaves/neuromotor`, made by `ros2 security create_enclave`); only
    /// participants it authenticates and permits are heard.
    #[arg(long, env = "NEUROMOTOR_SECURITY_ENCLAVE")]
    pub(crate) security_enclave: Option<PathBuf>,
    /// The joint states' topic.
    #[arg(long, default_value = "/joint_states")]
    pub(crate) joint_states: String,
    /// The effort commands' topic.
    #[arg(long, default_value = "/effort_controller/commands")]
    pub(crate) command: String,
    /// Stop after this many seconds (default: run until the watchdog or Ctrl-C).
    #[arg(long, value_parser = values::positive)]
    pub(crate) duration: Option<f64>,
    /// A link's inertia that no real body has: refuse, keep as-is, or balance.
    #[arg(long, value_enum, default_value = "refuse")]
    pub(crate) inertia: values::InertiaArg,
    /// Run under SCHED_FIFO at this priority (1–99; ros2_control's controller manager uses
    /// 50) with the memory locked, as on a real arm; needs root, CAP_SYS_NICE or an rtprio
    /// limit. Default: Linux's normal time sharing.
    #[arg(long, value_parser = clap::value_parser!(i32).range(1..=99))]
    pub(crate) realtime_priority: Option<i32>,
}

#[derive(Debug, Args)]
pub(crate) struct Ros2ControlArgs {
    #[command(flatten)]
    pub(crate) common: Ros2Common,
    /// The controller: PID alone, PID + feedback-error learning, or computed torque from the
    /// URDF.
    #[arg(long, value_enum, default_value = "pid")]
    pub(crate) controller: values::Ros2Controller,
    /// A model file of `neuromotor fit` as feedforward under the PID (or the networks, with
    /// `--controller fel`).
    #[arg(long)]
    pub(crate) feedforward: Option<PathBuf>,
    /// What the arm follows: the built-in cycloidal random moves within the URDF's limits,
    /// Newton & Xu's stochastic rule (moves kept only when a joint moves more than 0.35 rad),
    /// or trajectories on the reference topic.
    #[arg(long, value_enum, default_value = "random")]
    pub(crate) reference: values::Ros2Reference,
    /// The reference topic (`trajectory_msgs/JointTrajectory`).
    #[arg(long, default_value = "/neuromotor/reference")]
    pub(crate) reference_topic: String,
    /// The telemetry topic (`std_msgs/Float64MultiArray`: the controller's terms, the
    /// networks' share, the learning rate, the counters).
    #[arg(long, default_value = "/neuromotor/telemetry")]
    pub(crate) telemetry: String,
    /// The networks' learning rate (also the node's ROS 2 parameter `learning_rate`).
    #[arg(long, default_value_t = 0.01, value_parser = values::non_negative)]
    pub(crate) learning_rate: f64,
    /// Start the networks from this weights file (of `--save-weights`).
    #[arg(long)]
    pub(crate) load_weights: Option<PathBuf>,
    /// Save the networks' weights to this file when the node ends.
    #[arg(long)]
    pub(crate) save_weights: Option<PathBuf>,
    /// No joint state for this long (ms) trips the watchdog.
    #[arg(long, default_value_t = 50.0, value_parser = values::positive)]
    pub(crate) state_timeout_ms: f64,
    /// Seed of the built-in reference's random moves and the networks' initial weights.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
}

#[derive(Debug, Args)]
pub(crate) struct Ros2SimArgs {
    #[command(flatten)]
    pub(crate) common: Ros2Common,
    /// The plant: ours, or MuJoCo's (a build with `--features mujoco`).
    #[arg(long, value_enum, default_value = "ours")]
    pub(crate) plant: values::PlantArg,
    /// Standard deviation of the joint states' position noise, rad.
    #[arg(long, default_value_t = 0.0, value_parser = values::non_negative)]
    pub(crate) position_noise: f64,
    /// Standard deviation of the joint states' velocity noise, rad/s.
    #[arg(long, default_value_t = 0.0, value_parser = values::non_negative)]
    pub(crate) velocity_noise: f64,
    /// From a command's arrival to its torque on the joints, ms.
    #[arg(long, default_value_t = 0.0, value_parser = values::non_negative)]
    pub(crate) latency_ms: f64,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
}

#[derive(Debug, Args)]
pub(crate) struct SweepArgs {
    /// The sweep's TOML file.
    pub(crate) config: PathBuf,
    /// Run only this cell (0-based): what a Slurm array task or a Ray task runs.
    #[arg(long, conflicts_with_all = ["gather", "emit", "list"])]
    pub(crate) cell: Option<usize>,
    /// Only gather the finished cells' tables.
    #[arg(long, conflicts_with_all = ["emit", "list"])]
    pub(crate) gather: bool,
    /// Print a job script for a cluster engine instead of running.
    #[arg(long, value_enum)]
    pub(crate) emit: Option<EmitArg>,
    /// List the cells (index, seed, settings, done or not) and exit.
    #[arg(long)]
    pub(crate) list: bool,
    /// Cells run at once locally.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..))]
    pub(crate) jobs: u16,
}

/// Cluster engines a sweep can be emitted for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum EmitArg {
    /// A Slurm array job (`sbatch`).
    Slurm,
}

#[derive(Debug, Args)]
pub(crate) struct ServeArgs {
    /// A built-in arm (`neuromotor models` lists them).
    #[arg(long, value_enum, default_value = "sm2", conflicts_with = "urdf")]
    pub(crate) arm: values::ArmArg,
    /// A URDF arm instead (moving gravity-compensated, as the SM² testbed did; gains from its
    /// inertia at home).
    #[arg(long)]
    pub(crate) urdf: Option<PathBuf>,
    /// A link's inertia that no real body has (not positive definite, or breaking the
    /// triangle inequality): refuse it, keep it as Pinocchio does, or balance it as MuJoCo's
    /// balanceinertia does.
    #[arg(long, value_enum, default_value = "refuse")]
    pub(crate) inertia: values::InertiaArg,
    /// Address to serve; any but loopback needs --token.
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub(crate) bind: std::net::SocketAddr,
    /// A token every request must present (at least 8 printable characters); the page's
    /// address carries it.
    #[arg(long, env = "NEUROMOTOR_TOKEN")]
    pub(crate) token: Option<String>,
    /// Where saved weights and recordings go.
    #[arg(long, default_value = "teleop-data")]
    pub(crate) data_dir: PathBuf,
    /// Write the session's recording here when the server stops (replay it with
    /// `neuromotor replay`).
    #[arg(long)]
    pub(crate) record: Option<PathBuf>,
    /// The networks' learning rate at full pressure.
    #[arg(long, default_value_t = 0.01, value_parser = values::non_negative)]
    pub(crate) max_learning_rate: f64,
    /// Seed of the networks' initial weights.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Stop after this many seconds (default: run until interrupted).
    #[arg(long, value_parser = values::positive)]
    pub(crate) duration: Option<f64>,
    /// A model file of `neuromotor fit` as feedforward under the networks and the PID
    /// (τ = model(q_r, q̇_r, q̈_r) + τ_net + u); its joints are matched to the arm's by name,
    /// and the recording keeps it.
    #[arg(long)]
    pub(crate) feedforward: Option<PathBuf>,
    /// Transmission delay of the hand's targets to the arm, ms (Newton & Xu's loop had 50),
    /// rounded to whole control ticks (40 ms).
    #[arg(long, default_value_t = 0.0, value_parser = values::non_negative)]
    pub(crate) delay_ms: f64,
}

#[derive(Debug, Args)]
pub(crate) struct LearnArgs {
    /// A built-in arm (`neuromotor models` lists them), under its own gravity.
    #[arg(long, value_enum, default_value = "seven-dof", conflicts_with = "urdf")]
    pub(crate) arm: values::ArmArg,
    /// A URDF arm instead, under −9.81 m/s² along z.
    #[arg(long)]
    pub(crate) urdf: Option<PathBuf>,
    /// A link's inertia that no real body has (not positive definite, or breaking the
    /// triangle inequality): refuse it, keep it as Pinocchio does, or balance it as MuJoCo's
    /// balanceinertia does.
    #[arg(long, value_enum, default_value = "refuse")]
    pub(crate) inertia: values::InertiaArg,
    /// With --urdf: hold a joint at a value and lump what it carries into its parent body
    /// (JOINT=VALUE, rad or m; repeatable), e.g. a gripper's fingers.
    #[arg(long = "lock", value_parser = values::lock, requires = "urdf")]
    pub(crate) lock: Vec<(String, f64)>,
    /// The simulator: ours, or MuJoCo (a build with `--features mujoco`).
    #[arg(long, value_enum, default_value = "ours")]
    pub(crate) plant: values::PlantArg,
    /// Simulated seconds of on-line training.
    #[arg(long, default_value_t = 300.0, value_parser = values::non_negative)]
    pub(crate) train: f64,
    /// Moves of the held-out test.
    #[arg(long, default_value_t = 15, value_parser = clap::value_parser!(u32).range(1..))]
    pub(crate) test_moves: u32,
    /// Control rate, Hz (at most 1000).
    #[arg(long, default_value_t = 250.0, value_parser = values::positive)]
    pub(crate) rate: f64,
    /// The networks' learning rate.
    #[arg(long, default_value_t = 0.01, value_parser = values::non_negative)]
    pub(crate) learning_rate: f64,
    /// Seed of the training moves, the networks and the sensors.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Also write the results as JSON here.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// A model file of `neuromotor fit` as feedforward under the PID and the networks
    /// (τ = model(q_r, q̇_r, q̈_r) + τ_net + u; the networks learn what it leaves). Its joints
    /// are matched to the arm's by name.
    #[arg(long)]
    pub(crate) feedforward: Option<PathBuf>,
    /// With --feedforward: the model itself adapts on-line under the PID, in the networks'
    /// place (a `features` model by recursive least squares, an `lwpr` model by its updates),
    /// learning every this many ticks.
    #[arg(long, requires = "feedforward", value_parser = clap::value_parser!(u32).range(1..))]
    pub(crate) adapt_every: Option<u32>,
    /// The recursive least squares' forgetting factor with --adapt-every, in (0, 1].
    #[arg(long, default_value_t = 1.0, requires = "adapt_every")]
    pub(crate) forgetting: f64,
}

#[derive(Debug, Args)]
pub(crate) struct ReplayArgs {
    /// A recording written by `neuromotor serve --record` or the page's "save recording".
    pub(crate) file: PathBuf,
}

#[derive(Debug, Args)]
pub(crate) struct ReadmeArgs {
    /// The Markdown file; its tables between `<!-- table EXPERIMENT/NAME -->` and
    /// `<!-- /table -->` are the report's tables of that name (timing columns left out).
    #[arg(default_value = "README.md")]
    pub(crate) file: PathBuf,
    /// The report folder written by `neuromotor reproduce`.
    #[arg(long, default_value = "report")]
    pub(crate) report: PathBuf,
    /// Change nothing; fail when a checked table differs from the report's (a marker ending
    /// in `unchecked` is regenerated but not compared: its numbers depend on the machine or
    /// on data outside the project).
    #[arg(long)]
    pub(crate) check: bool,
}

#[derive(Debug, Args)]
pub(crate) struct FitArgs {
    /// The log: a CSV with a header naming the joint positions, velocities, accelerations and
    /// targets (q1…, qd1…, qdd1…, tau1… unless --columns says otherwise) — or rosbag2
    /// recordings of the robot's joint states (`.mcap`, `.db3`, or a bag folder; several
    /// bags in one fit: `--data a.mcap b.mcap`), read on their stamps' time axis.
    #[arg(long, required = true, num_args = 1..)]
    pub(crate) data: Vec<PathBuf>,
    /// The joint states' topic in a bag (`sensor_msgs/msg/JointState`; effort is the target).
    #[arg(long, default_value = "/joint_states")]
    pub(crate) topic: String,
    /// A bag's joints to fit, by name, comma-separated (default: the URDF's with --urdf, else
    /// every joint of the first message).
    #[arg(long, value_delimiter = ',', conflicts_with = "urdf")]
    pub(crate) joints: Vec<String>,
    /// A column of each row's time (s): derivatives on this real, irregular axis, a gap in it
    /// splitting the log (a bag's stamps are its time axis without it).
    #[arg(long, conflicts_with = "dt")]
    pub(crate) time: Option<String>,
    /// Column names: ROLE=PREFIX* or ROLE=NAME,NAME… for the roles q, qd, qdd, tau, separated by
    /// ';' (e.g. "q=pos*;qd=vel*;tau=effort1,effort2"). Missing roles keep q*, qd*, qdd*, tau*.
    #[arg(long)]
    pub(crate) columns: Option<ColumnMap>,
    /// The arm, for the rigid-body model and the preorganized layer (without it, the generic
    /// layer of sin/cos terms).
    #[arg(long)]
    pub(crate) urdf: Option<PathBuf>,
    /// With --urdf: keep only the joints on the way to this link (the others locked at zero).
    #[arg(long, requires = "urdf")]
    pub(crate) tip: Option<String>,
    /// With --urdf: hold a joint at a value, its bodies lumped (JOINT=VALUE; repeatable).
    #[arg(long = "lock", value_parser = values::lock, requires = "urdf")]
    pub(crate) lock: Vec<(String, f64)>,
    /// With --tip: leave out the bodies off the path instead of lumping them (reported).
    #[arg(long, requires = "tip")]
    pub(crate) drop_branches: bool,
    /// A link's inertia that no real body has (not positive definite, or breaking the
    /// triangle inequality): refuse it, keep it as Pinocchio does, or balance it as MuJoCo's
    /// balanceinertia does.
    #[arg(long, value_enum, default_value = "refuse")]
    pub(crate) inertia: values::InertiaArg,
    /// Gravity for the URDF arm, m/s².
    #[arg(long, default_value = "0,0,-9.81", value_parser = values::vec3, allow_hyphen_values = true)]
    pub(crate) gravity: [f64; 3],
    /// Methods, comma-separated (all: every method but features-online). The baselines mean and
    /// linear are always fitted too.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "all")]
    pub(crate) method: Vec<MethodArg>,
    /// Save this method's model (it must be among --method) instead of each output's method of
    /// least validation error: e.g. an lwpr or features model to adapt on-line
    /// (`learn --feedforward … --adapt-every N`). Every method is still scored and reported.
    #[arg(long, value_enum)]
    pub(crate) save: Option<MethodArg>,
    /// Held-out part: blocks:FRACTION (the first FRACTION of rows trains) or trajectory-column:NAME
    /// (whole trajectories; the last 30 % of them are held out).
    #[arg(long, default_value = "blocks:0.7")]
    pub(crate) split: Split,
    /// Fraction of the training part (its last rows or trajectories) that validates every
    /// choice (hyper-parameters, early stops, the saved method per output), split into
    /// --folds forward-chaining blocks.
    #[arg(long, default_value_t = 0.3, value_parser = values::fraction)]
    pub(crate) validation: f64,
    /// Forward-chaining folds: each validates on one block of the validation part with
    /// models fitted on every training row before it (scikit-learn's TimeSeriesSplit).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=20))]
    pub(crate) folds: u32,
    /// Rows left out between a fold's fitting rows and its block (default 1 % of the
    /// training rows; none between whole trajectories).
    #[arg(long)]
    pub(crate) gap: Option<usize>,
    /// Sample step (s), to derive absent qd (from q) or qdd (from qd, or q) columns.
    #[arg(long, value_parser = values::positive)]
    pub(crate) dt: Option<f64>,
    /// The derivative filter: central, savgol:WINDOW or savgol:WINDOW:ORDER.
    #[arg(long, default_value = "central")]
    pub(crate) filter: Derivative,
    /// Derive qdd from q (twice) even when qd columns exist.
    #[arg(long)]
    pub(crate) qdd_from_q: bool,
    /// A column naming each row's trajectory: derivatives never cross trajectories, and the
    /// validation part is whole trajectories (implied by --split trajectory-column:NAME).
    #[arg(long)]
    pub(crate) trajectory: Option<String>,
    /// The generic layer's terms (without --urdf): auto picks compact or full on validation.
    #[arg(long, value_enum, default_value = "auto")]
    pub(crate) basis: BasisArg,
    /// How the known layer's weights are tied. Default: base with --urdf, else free.
    #[arg(long, value_enum)]
    pub(crate) tying: Option<TyingArg>,
    /// Per-joint friction columns, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "viscous,coulomb")]
    pub(crate) friction: Vec<FrictionArg>,
    /// The Coulomb column: sign, or tanh:EPSILON (rad/s).
    #[arg(long, default_value = "tanh:0.01", value_parser = values::coulomb)]
    pub(crate) coulomb: Coulomb,
    /// No armature (reflected rotor inertia) column per joint.
    #[arg(long)]
    pub(crate) no_armature: bool,
    /// Keep only the parameters the URDF has: those zero in it (a centre of mass on an axis)
    /// are taken as structurally zero.
    #[arg(long)]
    pub(crate) prune_zero: bool,
    /// Optimizer of the network and joint training.
    #[arg(long, value_enum, default_value = "adam")]
    pub(crate) optimizer: OptimizerArg,
    /// Learning rate, or for lm the initial damping (default: the optimizer's own).
    #[arg(long, value_parser = values::positive)]
    pub(crate) lr: Option<f64>,
    /// Full-batch training iterations.
    #[arg(long, default_value_t = 3000)]
    pub(crate) iterations: usize,
    /// Early stopping on the validation rows.
    #[arg(long, value_enum, default_value = "held-out")]
    pub(crate) stop: StopArg,
    /// Iterations without a new validation minimum before stopping.
    #[arg(long, default_value_t = 500)]
    pub(crate) patience: usize,
    /// The preorganized method trains the known weights with the network (by default they
    /// stay at their regularised fit, and the residual is switched off per output where it
    /// makes validation worse).
    #[arg(long)]
    pub(crate) train_known: bool,
    /// Hidden layer widths, comma-separated.
    #[arg(long, default_value = "32,32", value_delimiter = ',', value_parser = values::count)]
    pub(crate) hidden: Vec<usize>,
    /// Hidden activation.
    #[arg(long, value_enum, default_value = "tanh")]
    pub(crate) activation: ActivationArg,
    /// Random Fourier features.
    #[arg(long, default_value_t = 500, value_parser = values::count)]
    pub(crate) features: usize,
    /// Their kernel length scale in standardised units, or auto (chosen on the validation rows).
    #[arg(long, default_value = "auto", value_parser = values::length_scale)]
    pub(crate) length_scale: LengthScale,
    /// Their ridge.
    #[arg(long, default_value_t = 1e-3, value_parser = values::positive)]
    pub(crate) ridge: f64,
    /// Gaussian processes: training rows up to which they are exact (beyond, sparse).
    #[arg(long, default_value_t = 3000, value_parser = values::count)]
    pub(crate) gp_exact: usize,
    /// Inducing rows of the sparse Gaussian process.
    #[arg(long, default_value_t = 1000, value_parser = values::count)]
    pub(crate) gp_inducing: usize,
    /// Rows on which the Gaussian processes' hyper-parameters are fitted.
    #[arg(long, default_value_t = 500, value_parser = values::count)]
    pub(crate) gp_optimize_rows: usize,
    /// L-BFGS iterations of the hyper-parameter fit.
    #[arg(long, default_value_t = 60)]
    pub(crate) gp_iterations: usize,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Where to save the model of least validation error, JSON, written atomically; beside it
    /// MODEL.comparison.csv and, for a known layer, MODEL.parameters.csv.
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Write the rigid-body method's identified standard parameters (mass, centre of mass,
    /// inertia, friction, armature) into a copy of --urdf at this path, with a per-link table
    /// of old and new values beside it (B.changes.csv); needs --tying physical or consistent
    /// and the rigid-body method.
    #[arg(long, requires = "urdf")]
    pub(crate) write_urdf: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub(crate) struct PredictArgs {
    /// Model file from `neuromotor fit`.
    #[arg(long)]
    pub(crate) model: PathBuf,
    /// CSV with the joint columns (as for fit), or a rosbag2 recording.
    #[arg(long)]
    pub(crate) data: PathBuf,
    /// The joint states' topic in a bag.
    #[arg(long, default_value = "/joint_states")]
    pub(crate) topic: String,
    /// Column names, as for fit (default: the fit's).
    #[arg(long)]
    pub(crate) columns: Option<ColumnMap>,
    /// Sample step (s), to derive absent qd or qdd columns (default: the fit's).
    #[arg(long, value_parser = values::positive)]
    pub(crate) dt: Option<f64>,
    /// The derivative filter: central, savgol:WINDOW or savgol:WINDOW:ORDER (default: the fit's).
    #[arg(long)]
    pub(crate) filter: Option<Derivative>,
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
        #[arg(long, default_value = "sayers", conflicts_with = "urdf", value_parser = values::arm)]
        model: Model,
        /// Or a URDF arm with two joints moving in the x–y plane.
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// Lattice rows × columns.
        #[arg(long, default_value = "20x20", value_parser = values::size)]
        size: (usize, usize),
        /// Training trials.
        #[arg(long, default_value_t = 60_000, value_parser = values::count)]
        trials: usize,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output map file (JSON, written atomically).
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Debug, Args)]
pub(crate) struct ReachArgs {
    #[command(subcommand)]
    pub(crate) action: ReachAction,
}

/// The scene's cameras, shared by both actions.
#[derive(Debug, Clone, Args)]
pub(crate) struct CameraArgs {
    /// Gaussian pixel noise on every image coordinate (σ, px).
    #[arg(long, default_value_t = 0.0, value_parser = values::non_negative)]
    pub(crate) noise: f64,
    /// Round image coordinates to whole pixels.
    #[arg(long)]
    pub(crate) quantize: bool,
    /// How far the gripper's markers reach beyond a grasped target's ends (m); shorter
    /// markers are hidden by the target more often.
    #[arg(long, default_value_t = 0.06, value_parser = values::positive)]
    pub(crate) marker_reach: f64,
}

#[derive(Debug, Subcommand)]
pub(crate) enum ReachAction {
    /// Learn to reach from trials in the simulated scene and save the reacher (JSON).
    Train {
        /// Outer 3-D lattice over the target's image positions, as A,B,C.
        #[arg(long, default_value = "6,6,4", value_parser = values::dims3)]
        outer: [usize; 3],
        /// Inner 2-D lattice per outer neuron over the target's image angles, as A,B.
        #[arg(long, default_value = "4,4", value_parser = values::dims2)]
        inner: [usize; 2],
        /// Trials (each a coarse move and corrective moves).
        #[arg(long, default_value_t = 2000)]
        trials: usize,
        /// Corrective moves per trial.
        #[arg(long, default_value_t = 8)]
        corrections: usize,
        #[command(flatten)]
        cameras: CameraArgs,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The reacher file to write (atomically).
        #[arg(long)]
        out: PathBuf,
    },
    /// Reach for random targets with a trained reacher; prints each reach's errors as CSV.
    Run {
        /// A reacher file (from `reach train` or `report/visuomotor/reacher.json`).
        #[arg(long)]
        model: PathBuf,
        /// Targets.
        #[arg(long, default_value_t = 20)]
        targets: usize,
        /// Corrective moves per reach.
        #[arg(long, default_value_t = 6)]
        moves: usize,
        /// Blend the neighbours' expansions for the coarse move (σ in lattice units; 0: the
        /// winner's own).
        #[arg(long, default_value_t = 0.0, value_parser = values::non_negative)]
        blend: f64,
        #[command(flatten)]
        cameras: CameraArgs,
        /// Seed of the targets.
        #[arg(long, default_value_t = 7)]
        seed: u64,
    },
}

#[derive(Debug, Args)]
pub(crate) struct PlanArgs {
    /// Motion map file (from `neuromotor som motion-map` or `report/sayers/motion_map.json`).
    #[arg(long)]
    pub(crate) map: PathBuf,
    /// The arm: a built-in 2-link model.
    #[arg(long, default_value = "sayers", value_parser = values::arm)]
    pub(crate) model: Model,
    /// Start posture θ1,θ2 (rad).
    #[arg(long, value_parser = values::pair, allow_hyphen_values = true)]
    pub(crate) from: [f64; 2],
    /// Goal point x,y of the end effector.
    #[arg(long, value_parser = values::pair, allow_hyphen_values = true)]
    pub(crate) to: [f64; 2],
    /// Obstacles: circle:x,y,r or box:x0,y0,x1,y1 (repeatable).
    #[arg(long = "obstacle", value_parser = values::obstacle, allow_hyphen_values = true)]
    pub(crate) obstacles: Vec<ObstacleArg>,
    /// The path search over the lattice.
    #[arg(long, value_enum, default_value = "wavefront")]
    pub(crate) search: SearchArg,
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
        #[arg(value_parser = values::arm)]
        model: Model,
        /// Output file (written atomically); stdout when absent.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Write straight-line Rust for an arm's RNEA, CRBA and ABA, its constants folded in (a
    /// module to compile into a program and attach with `Chain::with_generated`, or with
    /// --crate a crate around it; the same numbers as the built-in kernels, sooner), for
    /// serial chains and trees. Also reports whether the arm already runs generated code.
    Codegen {
        /// A built-in model's name (or give --urdf).
        #[arg(value_parser = values::arm, required_unless_present = "urdf", conflicts_with = "urdf")]
        model: Option<Model>,
        /// A URDF arm.
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// With --urdf: a tip link (the joints on the way to it kept, the others locked).
        #[arg(long, requires = "urdf")]
        tip: Option<String>,
        /// With --urdf: hold a joint at a value (JOINT=VALUE, repeatable).
        #[arg(long = "lock", value_parser = values::lock, requires = "urdf")]
        lock: Vec<(String, f64)>,
        /// With --urdf: a link's inertia that no real body has — refuse it, keep it as
        /// Pinocchio does, or balance it as MuJoCo's balanceinertia does.
        #[arg(long, value_enum, default_value = "refuse", requires = "urdf")]
        inertia: values::InertiaArg,
        /// Write a crate into this directory instead of a module: Cargo.toml, src/lib.rs
        /// (`chain()`: the arm as loaded, running the code; `attach(chain)`; a test against
        /// the kernels), src/dynamics.rs, chain.json. Each file written atomically.
        #[arg(long = "crate", conflicts_with_all = ["out", "built_in"])]
        krate: Option<PathBuf>,
        /// With --crate: the crate's name (default: the arm's name, e.g. `uf-robot-dynamics`).
        #[arg(long, requires = "krate")]
        name: Option<String>,
        /// With --crate: the neuromotor-robot crate to depend on, a directory (default: the
        /// source tree this program was built from, when it is still there; else the
        /// published version).
        #[arg(long, requires = "krate")]
        robot: Option<PathBuf>,
        /// The module of a built-in arm inside neuromotor-robot (crates/robot/src/generated/),
        /// naming that crate `crate`.
        #[arg(long, requires = "model")]
        built_in: bool,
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
    /// A tip link: keep only the joints on the way to it (the others locked at zero, their
    /// bodies lumped, each reported).
    #[arg(long)]
    pub(crate) tip: Option<String>,
    /// Hold a joint at a value and lump what it carries into its parent body
    /// (JOINT=VALUE, rad or m; repeatable), e.g. a gripper's fingers.
    #[arg(long = "lock", value_parser = values::lock)]
    pub(crate) lock: Vec<(String, f64)>,
    /// With --tip: leave out the bodies off the path instead of lumping them (reported).
    #[arg(long, requires = "tip")]
    pub(crate) drop_branches: bool,
    /// A link's inertia that no real body has (not positive definite, or breaking the
    /// triangle inequality): refuse it, keep it as Pinocchio does, or balance it as MuJoCo's
    /// balanceinertia does.
    #[arg(long, value_enum, default_value = "refuse")]
    pub(crate) inertia: values::InertiaArg,
    /// What to compute.
    #[arg(long, value_enum)]
    pub(crate) quantity: Quantity,
    /// CSV with a header row, then n columns of q, n of q̇, n of q̈ (τ for aba), in the chain's joint order.
    #[arg(long)]
    pub(crate) input: PathBuf,
    /// Gravity in base coordinates, m/s².
    #[arg(long, default_value = "0,0,-9.81", value_parser = values::vec3, allow_hyphen_values = true)]
    pub(crate) gravity: [f64; 3],
}

#[derive(Debug, Args)]
pub(crate) struct ReproduceArgs {
    /// Experiments to run (see --list); none or `all` runs every one.
    #[arg(value_parser = values::experiment)]
    pub(crate) names: Vec<ExperimentArg>,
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
    /// One experiment at a time (each still on every thread), so that its timings are not
    /// shared with another experiment's; by default independent experiments run side by side.
    #[arg(long)]
    pub(crate) sequential: bool,
    /// Folders where experiments look for the data sets they read: the project's `data/` (the
    /// DeLaN characters it ships) by default; add the folders of data sets it does not ship
    /// (the iCub logs in `icub-arm-dynamics/`), e.g. `--data-dir data --data-dir ~/datasets`;
    /// repeatable, or ':'-separated in NEUROMOTOR_DATA.
    #[arg(
        long = "data-dir",
        env = "NEUROMOTOR_DATA",
        value_delimiter = ':',
        default_value = "data"
    )]
    pub(crate) data_dirs: Vec<PathBuf>,
}
