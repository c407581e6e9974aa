//! The error type of `neuromotor-teleop`.

/// What can go wrong.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TeleopError {
    /// A setting or an operator input is out of range; `field` names it.
    #[error("invalid setting '{field}': {message}")]
    Config {
        /// The setting or input field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A recording or weights file could not be read.
    #[error("{file}: {message}")]
    Parse {
        /// File.
        file: String,
        /// What is wrong, naming the field.
        message: String,
    },
    /// A client's message is not one the server takes (not JSON, an unknown type or field).
    #[error("bad message: {message}")]
    Message {
        /// What is wrong.
        message: String,
    },
    /// A replay did not reproduce its recording.
    #[error("replay diverged from the recording at tick {tick}: {message}")]
    Replay {
        /// Tick of the first difference.
        tick: u64,
        /// What differed.
        message: String,
    },
    /// File I/O.
    #[error("{path}: {source}")]
    Io {
        /// Path.
        path: String,
        /// Error.
        source: std::io::Error,
    },
    /// From the arm model or plant.
    #[error(transparent)]
    Robot(#[from] neuromotor_robot::RobotError),
    /// From the controller.
    #[error(transparent)]
    Control(#[from] neuromotor_control::ControlError),
}

/// `Result` with [`TeleopError`].
pub type Result<T, E = TeleopError> = std::result::Result<T, E>;

pub(crate) fn config(field: impl Into<String>, message: impl Into<String>) -> TeleopError {
    TeleopError::Config { field: field.into(), message: message.into() }
}
