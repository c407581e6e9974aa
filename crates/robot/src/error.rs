//! The one error type of `neuromotor-robot`.

use std::path::PathBuf;

/// Everything that can go wrong when building, loading or simulating an arm.
///
/// Errors carry the names a user can act on: the file, the joint or link, the field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RobotError {
    /// The file could not be read.
    #[error("{path}: cannot read: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        cause: std::io::Error,
    },
    /// The URDF text is not well-formed XML or not a URDF document.
    #[error("{file}: not a valid URDF document: {message}")]
    Xml {
        /// File name (or `<string>`).
        file: String,
        /// What the parser said, with its position.
        message: String,
    },
    /// An element of the URDF is invalid: a bad value, a missing field, an unsupported kind.
    #[error("{file}:{line}: {element} '{name}': {message}")]
    Urdf {
        /// File name (or `<string>`).
        file: String,
        /// 1-based line of the offending element (0 when unknown).
        line: u32,
        /// `joint`, `link`, `material` or `robot`.
        element: &'static str,
        /// The joint's or link's name.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// The kinematic tree is not a serial chain (and no tip link was named to pick one).
    #[error("{file}: not a serial chain: {message}")]
    NotSerialChain {
        /// File name (or `<string>`).
        file: String,
        /// Which link branches, or why the chain cannot be found.
        message: String,
    },
    /// A chain built in code is invalid.
    #[error("invalid {element} '{name}': {message}")]
    InvalidModel {
        /// `joint`, `link` or `chain`.
        element: &'static str,
        /// The name.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// A buffer or vector has the wrong length for this chain.
    #[error("{what}: expected length {expected}, got {got}")]
    Dimension {
        /// Which argument.
        what: &'static str,
        /// What the chain needs.
        expected: usize,
        /// What was given.
        got: usize,
    },
    /// No built-in model of this name.
    #[error("no built-in model named '{name}' (known: {known})")]
    UnknownModel {
        /// The name asked for.
        name: String,
        /// The names that exist.
        known: String,
    },
    /// The chain does not have the shape a closed-form inverse kinematics needs.
    #[error("inverse kinematics: '{chain}': {shape}")]
    IkShape {
        /// The chain's name.
        chain: String,
        /// What is wrong with its shape.
        shape: IkShape,
    },
    /// No link or frame of this name.
    #[error("'{chain}' has no link or frame named '{name}'")]
    UnknownFrame {
        /// The chain's name.
        chain: String,
        /// The name asked for.
        name: String,
    },
    /// A torque given to a plant is not finite.
    #[error("torque for joint {joint} is not finite ({value})")]
    NonFiniteTorque {
        /// The joint.
        joint: usize,
        /// The value.
        value: f64,
    },
    /// A plant or sensor setting is out of range.
    #[error("invalid setting '{field}': {message}")]
    InvalidConfig {
        /// The setting.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The simulated state became non-finite (a diverging controller or too coarse a step).
    #[error("plant state became non-finite at t = {time} s (joint {joint}); the step may be too coarse or the input torque unbounded")]
    NonFinite {
        /// Simulated time.
        time: f64,
        /// First joint that went bad.
        joint: usize,
    },
}

/// `Result` with [`RobotError`].
pub type Result<T, E = RobotError> = std::result::Result<T, E>;

/// Why a chain does not have the shape a closed-form inverse kinematics needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum IkShape {
    /// Not this many rotational joints.
    #[error("not a {0}-joint rotational chain")]
    NotRotational(usize),
    /// The two planar joints' axes are not parallel.
    #[error("the two joint axes are not parallel")]
    AxesNotParallel,
    /// The two planar joints' axes point in opposite directions.
    #[error("the joint axes point in opposite directions")]
    AxesOpposed,
    /// A link has no length in the plane of motion.
    #[error("a link has zero length in the plane of motion")]
    ZeroLength,
    /// The second joint is not perpendicular to the first (yaw–pitch–pitch).
    #[error("joint 1 is not perpendicular to joint 0")]
    NotPerpendicular,
    /// The arm does not lie in a plane through the first joint's axis.
    #[error("the arm does not lie in a plane through joint 0's axis")]
    NotPlanar,
}

/// Why an inertia tensor is not a real body's.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InertiaError {
    /// An entry is NaN or infinite.
    #[error("inertia has a non-finite entry")]
    NonFinite,
    /// `I ≠ Iᵀ`.
    #[error("inertia is not symmetric")]
    NotSymmetric,
    /// A principal moment is not positive.
    #[error("inertia is not positive definite (principal moments {:.3e}, {:.3e}, {:.3e})", .0[0], .0[1], .0[2])]
    NotPositiveDefinite([f64; 3]),
    /// The principal moments break the triangle inequality.
    #[error("principal moments {:.3e}, {:.3e}, {:.3e} break the triangle inequality (no real body has them)", .0[0], .0[1], .0[2])]
    Triangle([f64; 3]),
}
