//! # neuromotor-control
//!
//! Controllers for learning control of robot arms: the [`Controller`] trait; [`Pid`] (PD when
//! the integral gains are zero; a moving-sum integral with anti-windup, Newton & Xu's friction
//! fix); [`ComputedTorque`] from a model; and feedback-error learning ([`Fel`]): `τ = τ_net + u`
//! with per-joint networks trained on-line toward `τ_net + u` (Newton & Xu's Eq. 1), a learning
//! rate that may change at any tick, a freeze switch, a weight reset and a divergence guard.
//! Trajectories: cycloidal moves ([`Cycloid`]), [`Sequence`]s, and random [`Moves`] between
//! endpoints: uniform in joint space ([`RandomMoves`]) or Newton & Xu's [`Stochastic`] scheme. Runners: [`simulate`], [`run_realtime`], [`run_callback`].
//!
//! ```
//! use neuromotor_control::*;
//!
//! let mut pd = Pid::new(PidGains::pd(&[50.0, 20.0], &[5.0, 2.0])).unwrap();
//! let mut tau = [0.0; 2];
//! let (q, qd) = ([0.0, 0.1], [0.0, 0.0]);
//! let (qr, qdr, qddr) = ([0.1, 0.1], [0.0, 0.0], [0.0, 0.0]);
//! pd.control(&State { q: &q, qd: &qd }, &Reference { q: &qr, qd: &qdr, qdd: &qddr }, 0.001, &mut tau).unwrap();
//! assert!((tau[0] - 5.0).abs() < 1e-12 && tau[1] == 0.0);
//! ```
#![deny(missing_docs)]

mod controller;
mod error;
mod feedforward;
mod fel;
mod inputs;
mod setup;
mod sim;
mod trajectory;

pub use controller::{ComputedTorque, Controller, Pid, PidGains, Reference, State, Terms};
pub use error::{ControlError, Result};
pub use feedforward::{Adaptation, Feedforward, ModelFeedforward};
pub use fel::{Architecture, Fel, FelConfig, FelStatus, Teach};
pub use inputs::{
    newton_xu_features, regressor_features, two_link_features, Feature, FeatureEvaluator,
};
pub use setup::{
    motion_box, velocity_bounds, ArmSetup, BANDWIDTH, DEFAULT_EFFORT, INERTIA_SAMPLES,
};
pub use sim::{
    run_callback, run_realtime, run_realtime_watched, run_realtime_with, simulate, Clock, Log,
    RealtimeStats, RobotState, RunConfig, RunResult, SafeStop, Torques, WallClock, Watchdog,
};
pub use trajectory::{
    Cycloid, Endpoints, JointBox, Moves, PolarEndpoints, PolarWorkspace, RandomMoves, Sequence,
    Stochastic, Trajectory, MAX_DRAWS,
};
