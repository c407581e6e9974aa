//! The one error type of `neuromotor-control`.

/// What can go wrong in a controller, a trajectory or a run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A setting is out of range.
    #[error("invalid setting '{field}': {message}")]
    Config {
        /// The setting.
        field: String,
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
    /// No endpoint of a random trajectory was accepted.
    #[error("trajectory: no endpoint passed the acceptance test (e.g. the critical differences) in {draws} draws")]
    NoEndpoint {
        /// Draws tried.
        draws: usize,
    },
    /// From the plant or the arm model.
    #[error(transparent)]
    Robot(#[from] neuromotor_robot::RobotError),
    /// From the networks.
    #[error(transparent)]
    Nn(#[from] neuromotor_nn::NnError),
    /// From a fitted inverse-dynamics model.
    #[error(transparent)]
    Invdyn(#[from] neuromotor_invdyn::InvdynError),
}

/// `Result` with [`ControlError`].
pub type Result<T, E = ControlError> = std::result::Result<T, E>;

pub(crate) fn config(field: impl Into<String>, message: impl Into<String>) -> ControlError {
    ControlError::Config { field: field.into(), message: message.into() }
}
