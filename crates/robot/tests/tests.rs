//! Integration tests of neuromotor-robot (one binary).

mod common;
mod dynamics_invariants;
mod generated;
mod kinematics;
mod plants;
mod properties;
mod real_arms;
mod urdf_io;
