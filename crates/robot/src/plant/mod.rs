//! Plants: what turns torques into motion. Rigid and flexible-joint arms with friction, torque
//! limits and a sensor chain, integrated at a step finer than (and independent of) the control
//! step.

mod flexible;
mod friction;
mod integration;
#[cfg(feature = "mujoco")]
mod mujoco;
mod rigid;
mod sensors;

pub use flexible::FlexibleArm;
pub use friction::{friction_slope, friction_torque};
#[cfg(feature = "mujoco")]
pub use mujoco::MujocoArm;
pub use rigid::RigidArm;
pub use sensors::{SensorConfig, Sensors};

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::chain::Chain;
use crate::error::{Result, RobotError};

/// The numerical integrator of a plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Classical fourth-order Runge–Kutta.
    Rk4,
    /// Semi-implicit (symplectic) Euler: velocity first, then position with the new velocity.
    SemiImplicitEuler,
    /// For the flexible plant at coarse steps (milliseconds to a whole 40 ms tick): first
    /// each motor's velocity by backward Euler in its own friction, the spring's damping and
    /// the spring's own stretch over the step (`K (θ + h v − q)`), from the links' state at
    /// the step's start — a scalar monotone equation per joint, solved by bracketed Newton —
    /// and its position with the new velocity; then the links by semi-implicit Euler under
    /// the spring of the motors' new state. One dynamics evaluation per step. The smoothed
    /// Coulomb friction is what makes the plant stiff (slope F_c / ε, a 1 ms time constant on
    /// the SM²); taken implicitly it no longer limits the step. First order: on the SM² under
    /// a 25 Hz loop over 10 s, 2.3 × 10⁻⁴ rad at 1 ms, 4.6 × 10⁻³ at 20 ms, 9 × 10⁻³ at 40 ms
    /// from RK4 at 0.1 ms (`examples/stiff_plant.rs`; bounds tested). The rigid plant refuses
    /// it.
    ImexEuler,
}

/// Settings shared by the plants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlantConfig {
    /// Gravity in base coordinates, m/s².
    pub gravity: Vector3<f64>,
    /// Integrator.
    pub integrator: Integrator,
    /// Largest integration step, s; a call to [`Plant::step`] with a longer `dt` takes
    /// `ceil(dt / max_step)` equal substeps.
    pub max_step: f64,
    /// Apply the joints' friction.
    pub friction: bool,
    /// ε of the smooth Coulomb term (rad/s); see [`friction_torque`].
    pub friction_smoothing: f64,
    /// Clamp the input torque to the joints' effort limits.
    pub torque_limits: bool,
}

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig {
            gravity: Vector3::new(0.0, 0.0, -9.81),
            integrator: Integrator::Rk4,
            max_step: 1e-3,
            friction: true,
            friction_smoothing: 0.01,
            torque_limits: true,
        }
    }
}

impl PlantConfig {
    fn validate(&self) -> Result<()> {
        if !(self.max_step > 0.0 && self.max_step.is_finite()) {
            return Err(RobotError::InvalidConfig {
                field: "max_step",
                message: format!("must be positive, got {}", self.max_step),
            });
        }
        if !(self.friction_smoothing >= 0.0 && self.friction_smoothing.is_finite()) {
            return Err(RobotError::InvalidConfig {
                field: "friction_smoothing",
                message: "must be ≥ 0".into(),
            });
        }
        if self.gravity.iter().any(|g| !g.is_finite()) {
            return Err(RobotError::InvalidConfig {
                field: "gravity",
                message: "must be finite".into(),
            });
        }
        Ok(())
    }
}

/// A simulated arm.
pub trait Plant: Send + std::fmt::Debug {
    /// Degrees of freedom (joints).
    fn dof(&self) -> usize;
    /// The arm's chain.
    fn chain(&self) -> &Chain;
    /// Simulated time, s.
    fn time(&self) -> f64;
    /// Link-side joint positions.
    fn q(&self) -> &[f64];
    /// Link-side joint velocities.
    fn qd(&self) -> &[f64];
    /// Motor positions (link side of the gear); equal to [`Plant::q`] for a rigid arm.
    fn motor_q(&self) -> &[f64];
    /// The torque actually applied during the last step (after saturation).
    fn applied_torque(&self) -> &[f64];
    /// Applies `tau` (held constant) for `dt` seconds.
    ///
    /// # Errors
    /// [`RobotError::NonFiniteTorque`] for a non-finite input, [`RobotError::NonFinite`] if the
    /// state diverges; the state is then left at its last finite value.
    fn step(&mut self, tau: &[f64], dt: f64) -> Result<()>;
    /// Puts the arm at rest-or-moving state `(q, q̇)` (motors aligned with the links) at t = 0.
    fn reset(&mut self, q: &[f64], qd: &[f64]) -> Result<()>;
    /// Total mechanical energy (kinetic + gravitational + elastic), J.
    fn energy(&mut self) -> f64;
}
