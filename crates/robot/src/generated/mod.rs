//! The built-in arms' generated dynamics ([`crate::codegen`]), written by
//! `neuromotor models codegen NAME --built-in` and kept current by a test: what
//! [`crate::codegen::generate`] writes for an arm, here for every arm of [`crate::models`].
//! A chain whose specialised constants equal one of these, to the bit (the arm itself, or
//! one loaded from its exported URDF), runs its code without being asked.

use crate::codegen::Generated;

#[rustfmt::skip]
pub mod reach5;
#[rustfmt::skip]
pub mod sayers;
#[rustfmt::skip]
pub mod seven_dof;
#[rustfmt::skip]
pub mod sm2;
#[rustfmt::skip]
pub mod tsuji_ito;

/// Every built-in arm's generated dynamics.
pub(crate) static BUILT_IN: [&Generated; 5] = [
    &tsuji_ito::DYNAMICS,
    &sm2::DYNAMICS,
    &sayers::DYNAMICS,
    &reach5::DYNAMICS,
    &seven_dof::DYNAMICS,
];
