//! The one error type of `neuromotor-som`.

/// What can go wrong with a map or a plan.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SomError {
    /// A setting is out of range; `field` names it.
    #[error("invalid setting '{field}': {message}")]
    Config {
        /// The setting.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A vector has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    Dimension {
        /// Which argument.
        what: &'static str,
        /// Expected.
        expected: usize,
        /// Given.
        got: usize,
    },
    /// A map file could not be parsed.
    #[error("{file}: {message}")]
    Parse {
        /// File name.
        file: String,
        /// Parser message with line and column.
        message: String,
    },
    /// The file's format version is newer than this build reads.
    #[error("{file}: format version {found} is newer than the supported {supported}")]
    Version {
        /// File.
        file: String,
        /// Found.
        found: u32,
        /// Supported.
        supported: u32,
    },
    /// File I/O.
    #[error("{path}: {cause}")]
    Io {
        /// Path.
        path: std::path::PathBuf,
        /// Error.
        cause: std::io::Error,
    },
    /// Planning failed; the message says why (unreachable goal, start inside an obstacle…).
    #[error("planning: {0}")]
    Plan(String),
    /// From the arm model.
    #[error(transparent)]
    Robot(#[from] neuromotor_robot::RobotError),
}

/// `Result` with [`SomError`].
pub type Result<T, E = SomError> = std::result::Result<T, E>;

pub(crate) fn config(field: impl Into<String>, message: impl Into<String>) -> SomError {
    SomError::Config { field: field.into(), message: message.into() }
}
