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
    /// Planning failed; the variant says why (unreachable goal, start inside an obstacle…).
    #[error("planning: {0}")]
    Plan(#[from] PlanError),
    /// A map whose parts disagree.
    #[error("invalid map: {0}")]
    InvalidMap(#[from] InvalidMap),
    /// From the arm model.
    #[error(transparent)]
    Robot(#[from] neuromotor_robot::RobotError),
}

/// A map whose parts disagree (read from a file, or assembled from parts): the field, as a
/// path from the map (`map.weights[3]`, `inner[2]: theta`), and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct InvalidMap {
    /// The field, a path from the outermost map.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl InvalidMap {
    pub(crate) fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        InvalidMap { field: field.into(), message: message.into() }
    }

    /// The same error one level down: `part` prefixed to the field.
    pub fn within(self, part: &str) -> Self {
        InvalidMap { field: format!("{part}: {}", self.field), message: self.message }
    }
}

/// Why a plan could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// An obstacle with non-finite values, a non-positive radius or `min ≥ max`.
    #[error("obstacle {index} is invalid (it needs finite values, a positive radius, min < max)")]
    InvalidObstacle {
        /// Its index in the list given.
        index: usize,
    },
    /// The map is not a motion map.
    #[error("a motion map has 4 components (θ1, θ2, x, y); this one has {0}")]
    NotAMotionMap(usize),
    /// The arm is not a 2-joint planar arm.
    #[error("planning on a motion map needs a 2-joint planar arm; '{chain}' has {dof} joints")]
    NotTwoLink {
        /// The chain's name.
        chain: String,
        /// Its joints.
        dof: usize,
    },
    /// A start or goal coordinate is NaN or infinite.
    #[error("start and goal must be finite")]
    NonFinite,
    /// The start posture is outside the joint limits.
    #[error("start ({:.3}, {:.3}) is outside the joint limits", .0[0], .0[1])]
    StartOutsideLimits([f64; 2]),
    /// The arm at the start posture touches an obstacle.
    #[error("the arm at the start ({:.3}, {:.3}) touches an obstacle", .0[0], .0[1])]
    StartInObstacle([f64; 2]),
    /// The goal point lies inside an obstacle.
    #[error("the goal ({:.3}, {:.3}) lies inside obstacle {index}", .goal[0], .goal[1])]
    GoalInObstacle {
        /// The goal.
        goal: [f64; 2],
        /// The obstacle's index.
        index: usize,
    },
    /// No posture within the limits reaches the goal.
    #[error("the goal ({:.3}, {:.3}) is out of the arm's reach (or outside its joint limits)", .0[0], .0[1])]
    Unreachable([f64; 2]),
    /// Every posture reaching the goal touches an obstacle.
    #[error("every arm posture reaching ({:.3}, {:.3}) touches an obstacle", .0[0], .0[1])]
    GoalBlocked([f64; 2]),
    /// No neuron is left enabled.
    #[error("the obstacles disable every neuron of the map")]
    AllDisabled,
    /// No neuron near the start is reachable from it.
    #[error("no neuron near the start can be reached without touching an obstacle")]
    StartCutOff,
    /// No lattice path joins start and goal.
    #[error("the obstacles separate the start from the goal on the map")]
    Separated,
}

/// `Result` with [`SomError`].
pub type Result<T, E = SomError> = std::result::Result<T, E>;

pub(crate) fn config(field: impl Into<String>, message: impl Into<String>) -> SomError {
    SomError::Config { field: field.into(), message: message.into() }
}
