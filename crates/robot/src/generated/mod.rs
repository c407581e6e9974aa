//! The built-in arms' generated dynamics ([`crate::codegen`]), written by
//! `neuromotor models codegen NAME --built-in` and kept current by a test: what
//! [`crate::codegen::generate`] writes for an arm, here for [`crate::models::sm2`] and
//! [`crate::models::seven_dof`]. A chain whose specialised constants equal one of these, to
//! the bit, runs its code without being asked.

use crate::codegen::Generated;

#[rustfmt::skip]
pub mod seven_dof;
#[rustfmt::skip]
pub mod sm2;

/// Every built-in arm's generated dynamics.
pub(crate) static BUILT_IN: [&Generated; 2] = [&sm2::DYNAMICS, &seven_dof::DYNAMICS];
