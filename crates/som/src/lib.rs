//! # neuromotor-som
//!
//! Kohonen self-organizing maps for robots: lattices, schedules, masks, metrics, the motion map
//! of a 2-link arm and path planning over it, and local linear maps for reaching.
//!
//! This crate is empty for now: the maps are the subject of their own issue.
#![deny(missing_docs)]
