//! # neuromotor-experiments
//!
//! One module per paper table or figure, each with a `run` returning typed results and a
//! `report` turning them into a [`Report`] (tables, figures, text) that the CLI renders. The
//! [`EXPERIMENTS`] table is what `neuromotor reproduce` lists and runs.
//!
//! ```
//! use neuromotor_experiments::{find, Context, NoProgress};
//!
//! let entry = find("dynamics").unwrap();
//! let out = (entry.run)(&Context::new(&NoProgress, 1)).unwrap();
//! assert_eq!(out.report.name, "dynamics");
//! assert!(!out.report.sections.is_empty());
//! ```
#![deny(missing_docs)]

mod context;
pub mod dynamics;
pub mod inverse_dynamics;
pub mod learn;
#[cfg(feature = "mujoco")]
pub mod mujoco;
pub mod newton_xu;
mod registry;
mod report;
pub mod sayers;
pub mod teleop;
pub mod tsuji_arm;
pub mod tsuji_ito;
pub mod tsuji_table1;
pub mod visuomotor;

pub use context::{Context, NoProgress, Outcome, Progress, Scale};
pub use registry::{find, Entry, EXPERIMENTS};
pub use report::{
    format_sig, Better, Block, Cell, Claim, Figure, Report, Section, Series, Style, Table, Verdict,
    FACTOR, VERDICT_RULE,
};

/// Errors of an experiment run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// From the arm models and dynamics.
    #[error(transparent)]
    Robot(#[from] neuromotor_robot::RobotError),
    /// From the network engine.
    #[error(transparent)]
    Nn(#[from] neuromotor_nn::NnError),
    /// From the controllers.
    #[error(transparent)]
    Control(#[from] neuromotor_control::ControlError),
    /// From learned inverse dynamics.
    #[error(transparent)]
    Invdyn(#[from] neuromotor_invdyn::InvdynError),
    /// From the maps.
    #[error(transparent)]
    Som(#[from] neuromotor_som::SomError),
    /// From camera-guided reaching.
    #[error(transparent)]
    Visuomotor(#[from] neuromotor_visuomotor::VisuomotorError),
    /// From teleoperated learning.
    #[error(transparent)]
    Teleop(#[from] neuromotor_teleop::TeleopError),
    /// A data file an experiment reads is malformed (`line` 0: the file as a whole).
    #[error("{}{}: {message}", .file.display(), if *.line > 0 { format!(":{}", .line) } else { String::new() })]
    Data {
        /// The file.
        file: std::path::PathBuf,
        /// The 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// An experiment's own invariant failed (a bug, not bad input).
    #[error("{experiment}: {message}")]
    Invariant {
        /// The experiment.
        experiment: &'static str,
        /// What failed.
        message: String,
    },
    /// Results could not be serialised.
    #[error("serialising results: {0}")]
    Json(#[from] serde_json::Error),
}

/// `Result` with [`ExperimentError`].
pub type Result<T, E = ExperimentError> = std::result::Result<T, E>;
