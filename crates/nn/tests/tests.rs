//! Integration tests of neuromotor-nn (one binary).

mod fused;
mod gradients;
mod serialization;
mod training;
