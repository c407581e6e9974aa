//! # neuromotor-nn
//!
//! Small allocation-free neural networks for learning control: dense layers, known-function
//! (preorganized) units, product units, temporal filters, exact backpropagation and the
//! optimizers of the papers (delta-bar-delta, Adam, Levenberg–Marquardt).
//!
//! This crate is empty for now: the network engine is the subject of its own issue. Nothing
//! here pretends to work yet.
#![deny(missing_docs)]
