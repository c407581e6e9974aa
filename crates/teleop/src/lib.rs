//! # neuromotor-teleop
//!
//! Teleoperated learning, Newton & Xu's Section 5: an operator steers the arm by a Cartesian
//! target (through inverse kinematics), sets the networks' learning rate by pressure (no
//! pressure, no learning), resets the weights, and hears a joint's network output.
//!
//! - [`Session`]: the simulated arm under PID + feedback-error learning, one control tick at a
//!   time, driven by operator [`Input`]s; allocation-free ticks; a [`Telemetry`] per tick.
//! - [`Beam`], [`TaskRun`]: the four-mark beam task of Fig. 12, timed from the first touch to
//!   the last, with each move's settling pause.
//! - [`SimulatedOperator`], [`run_subject`]: scripted subjects (reaction delay, Fitts' law,
//!   aiming noise, move-and-wait) doing the paper's PID / PID + NN protocol, for tests and
//!   `neuromotor reproduce teleop` beside Table 3.
//! - [`Recorder`], [`Recording`], [`replay`]: a run recorded and replayed bit for bit.
//! - [`server`]: `neuromotor serve` — an axum server running the session in real time on its
//!   own thread and serving the page (three.js, urdf-loader and uPlot vendored).
//!
//! ```
//! use neuromotor_teleop::{Arm, Input, Session, SessionConfig};
//!
//! let mut s = Session::new(Arm::builtin("sm2").unwrap(), SessionConfig::default()).unwrap();
//! let start = s.tool();
//! s.apply(&Input::Target { x: start.x, y: start.y + 0.1, z: start.z }).unwrap();
//! s.apply(&Input::Pressure { value: 1.0 }).unwrap();
//! for _ in 0..50 {
//!     s.tick().unwrap();
//! }
//! assert!(s.tool().y > start.y + 0.05);
//! assert!(s.controller().status().updates > 0);
//! ```
#![deny(missing_docs)]

mod arm;
mod error;
mod operator;
mod protocol;
mod record;
pub mod server;
mod session;
mod task;
mod weights;

pub use arm::{Arm, ArmSource, Ik, MAX_JOINTS, SM2_HOME};
pub use error::{Result, TeleopError};
pub use operator::{subjects, Activity, SimulatedOperator, Subject};
pub use protocol::{run_subject, Protocol, SubjectResult};
pub use record::{replay, Checkpoint, Event, Recorder, Recording, ReplayReport, FORMAT, VERSION};
pub use session::{Input, Session, SessionConfig, Telemetry, ValidInput, MAX_DELAY};
pub use task::{Beam, Mode, MoveRecord, TaskResult, TaskRun, MOVES, SEQUENCE};
pub use weights::{read_weights, WeightsName, WeightsStore, WEIGHTS_FORMAT};
