//! Atomic writes: the workspace's one implementation, `neuromotor-files`, re-exported so that
//! the crates above `robot` (maps, reachers, recordings) write through it without naming
//! another dependency.

pub use neuromotor_files::{write_atomic, WriteError};
