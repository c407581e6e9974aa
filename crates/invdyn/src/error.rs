//! The one error type of `neuromotor-invdyn`.

use std::path::PathBuf;

/// What can go wrong reading a log, building a known layer, fitting or using a model.
///
/// Each variant carries what a caller acts on: the file and line, the setting, the parameters
/// the data cannot identify, the iteration at which training diverged.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum InvdynError {
    /// A setting is out of range.
    #[error("invalid setting '{field}': {message}")]
    Config {
        /// The setting.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// A slice has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    Dimension {
        /// Which argument.
        what: &'static str,
        /// Expected.
        expected: usize,
        /// Given.
        got: usize,
    },
    /// Two data sets, or data and a model, disagree in their columns.
    #[error("{what}: {message}")]
    Mismatch {
        /// Which data (`data`, `validation`, `stream`).
        what: &'static str,
        /// What differs.
        message: String,
    },
    /// Too few rows for what is asked of them.
    #[error("{rows} rows are too few: {needed}")]
    TooFewRows {
        /// Rows given.
        rows: usize,
        /// What they are too few for.
        needed: String,
    },
    /// The data do not excite every parameter of the known layer.
    #[error("{}; not identifiable: {}", if *.never_excited { "the data never excite (all zero)" } else { "the data do not excite every parameter" }, .parameters.join(", "))]
    NotIdentifiable {
        /// The parameters (one per null direction of the design, the one that dominates it).
        parameters: Vec<String>,
        /// Whether their columns are all zero (rather than linearly dependent).
        never_excited: bool,
    },
    /// A linear solve failed (a covariance not positive definite, a singular system).
    #[error("{what}: {message}")]
    Numerical {
        /// Which solve.
        what: &'static str,
        /// What failed.
        message: String,
    },
    /// Joint training diverged.
    #[error("training diverged at iteration {iteration} (normalised error {error:.3e}); lower the learning rate")]
    Diverged {
        /// Iteration at which it happened.
        iteration: usize,
        /// The normalised error then (NaN when the parameters went non-finite).
        error: f64,
    },
    /// A specification string (`--columns`, `--split`, `--filter`, `--dt`) is malformed.
    #[error("{what}: {message}")]
    Syntax {
        /// Which specification.
        what: &'static str,
        /// What is wrong, quoting it.
        message: String,
    },
    /// A log file is malformed; `line` is 1-based (1 is the header, 0 the whole file).
    #[error("{}{}: {message}", .file.display(), if *.line > 0 { format!(":{}", .line) } else { String::new() })]
    Log {
        /// The file.
        file: PathBuf,
        /// The line (0: the file as a whole).
        line: u64,
        /// What is wrong, naming the column where there is one.
        message: String,
    },
    /// A model read from a file is inconsistent.
    #[error("{kind} model: {message}")]
    InvalidModel {
        /// `preorganized` or `random-feature`.
        kind: &'static str,
        /// What is inconsistent.
        message: String,
    },
    /// A model file cannot be read, or is not one this build reads.
    #[error("{}: {message}", .file.display())]
    ModelFile {
        /// The file.
        file: PathBuf,
        /// What is wrong (not JSON, another format or version, inconsistent sizes).
        message: String,
    },
    /// A method of a comparison failed.
    #[error("{method}: {source}")]
    Method {
        /// The method's name.
        method: &'static str,
        /// Why.
        source: Box<InvdynError>,
    },
    /// A file could not be written (atomically: the old file, if any, is kept).
    #[error(transparent)]
    Write(#[from] neuromotor_files::WriteError),
    /// From the arm model and its dynamics.
    #[error(transparent)]
    Robot(#[from] neuromotor_robot::RobotError),
    /// From the network engine.
    #[error(transparent)]
    Nn(#[from] neuromotor_nn::NnError),
}

/// `Result` with [`InvdynError`].
pub type Result<T, E = InvdynError> = std::result::Result<T, E>;

pub(crate) fn config(field: &'static str, message: impl Into<String>) -> InvdynError {
    InvdynError::Config { field, message: message.into() }
}
