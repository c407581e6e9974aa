//! # neuromotor-robot
//!
//! Arm models, kinematics, rigid-body dynamics and simulated plants for neuromotor.
//!
//! - [`Chain`]: a validated serial chain with a runtime DOF (joints with limits, friction,
//!   optional elasticity and gearing; links with mass, centre of mass and inertia), from
//!   [`load_urdf`], from [`models`], or built in code; [`to_urdf`] writes it back.
//! - Dynamics on a [`Workspace`] sized once, allocation-free: [`rnea`], [`mass_matrix`]
//!   (CRBA), [`bias_forces`], [`gravity_torque`], [`aba`], [`kinetic_energy`],
//!   [`potential_energy`], the regressor [`regressor`] with [`BaseParameters`].
//! - [`codegen`]: straight-line RNEA, CRBA and ABA generated for one arm (its constants
//!   folded in), attached with [`Chain::with_generated`]; every built-in arm ships its own
//!   ([`generated`]).
//! - Kinematics: [`forward_kinematics`], [`jacobian`], closed-form [`PlanarTwoLinkIk`] and
//!   [`YawPitchPitchIk`], and [`dls_ik`] for any chain.
//! - Plants behind [`Plant`]: [`RigidArm`] and [`FlexibleArm`], with friction, torque limits,
//!   RK4 or semi-implicit Euler at a step finer than the control step, and a [`Sensors`] chain.
//!
//! ```
//! use neuromotor_robot::{models, rnea, aba, Workspace};
//!
//! let arm = models::tsuji_ito();
//! let mut ws = Workspace::new(&arm.chain);
//! let (q, qd, qdd) = ([0.3, 1.2], [0.5, -0.4], [1.0, 2.0]);
//! let mut tau = [0.0; 2];
//! rnea(&arm.chain, &mut ws, &q, &qd, &qdd, &arm.gravity, &mut tau).unwrap();
//! // Forward dynamics undoes inverse dynamics.
//! let mut back = [0.0; 2];
//! aba(&arm.chain, &mut ws, &q, &qd, &tau, &arm.gravity, &mut back).unwrap();
//! assert!((back[0] - qdd[0]).abs() < 1e-10 && (back[1] - qdd[1]).abs() < 1e-10);
//! ```
#![deny(missing_docs)]

mod chain;
pub mod codegen;
mod dynamics;
mod error;
mod fast;
mod files;
pub mod generated;
mod kinematics;
mod lanes;
pub mod models;
mod plant;
mod regressor;
mod sincos;
mod spatial;
mod urdf;
mod workspace;

pub use chain::{
    pose, Chain, Flexibility, Frame, Friction, Joint, JointKind, Limits, Link, Stribeck,
};
pub use dynamics::{
    aba, aba_general, bias_forces, gravity_torque, kinetic_energy, mass_matrix,
    mass_matrix_general, potential_energy, rnea, rnea_batch, rnea_general,
};
pub use error::{IkShape, InertiaError, Result, RobotError};
pub use files::{write_atomic, WriteError};
pub use kinematics::{
    dls_ik, forward_kinematics, frame_jacobian, frame_pose, jacobian, joint_positions,
    tool_jacobian, tool_pose, tool_position, DlsOptions, DlsResult, IkChoice, PlanarTwoLinkIk,
    Solutions, YawPitchPitchIk,
};
#[cfg(feature = "mujoco")]
pub use plant::MujocoArm;
pub use plant::{
    friction_slope, friction_torque, FlexibleArm, Integrator, Plant, PlantConfig, RigidArm,
    SensorConfig, Sensors,
};
pub use regressor::{regressor, BaseParameters};
pub use urdf::{
    load_urdf, load_urdf_with, load_urdf_with_notes, parameter_changes_csv, parse_urdf,
    parse_urdf_with_notes, to_urdf, write_parameters, InertiaPolicy, ParameterChange, UrdfNote,
    UrdfOptions,
};
pub use workspace::Workspace;

pub use nalgebra;
