//! # neuromotor-control
//!
//! Controllers (PD, PID with a moving-sum integral, computed torque, feedback-error learning),
//! trajectories and the control loop.
//!
//! This crate is empty for now: the controllers are the subject of their own issue.
#![deny(missing_docs)]
