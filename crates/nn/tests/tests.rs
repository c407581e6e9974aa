//! Integration tests of neuromotor-nn (one binary).

mod gradients;
mod serialization;
mod training;
