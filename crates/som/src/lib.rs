//! # neuromotor-som
//!
//! Kohonen self-organizing maps for robots, as Sayers reviews them: a [`Som`] on a [`Lattice`]
//! (1–3-D, square or hexagonal, optionally toroidal) with the response `‖x − wᵢ‖²` (or the early
//! dot product), on-line training as a loop over [`Som::winner`] and [`Som::update`] under gain
//! and neighbourhood [`Schedule`]s, batch training, component masks (matching and learning,
//! NaN components skipped), [`metrics`] (quantization and topographic error, U-matrix, hits),
//! versioned JSON files; and the arm applications: the [`motion`] map of a 2-link arm and
//! [`plan`]ning around obstacles on it.
//!
//! ```
//! use neuromotor_som::*;
//!
//! // A 10 × 10 map learning the unit square (Sayers' Fig. 3.4 schedule).
//! let mut som = Som::new(Lattice::grid(10, 10).unwrap(), 2, &Init::Random { low: 0.0, high: 0.05 }, None, 1).unwrap();
//! let data: Vec<f64> = (0..4000).flat_map(|i| [((i * 37) % 101) as f64 / 100.0, ((i * 59) % 103) as f64 / 102.0]).collect();
//! let sched = TrainSchedule {
//!     gain: Schedule::Stepped(vec![(0, 0.1), (20_000, 0.01)]),
//!     neighbourhood: Neighbourhood::square(3, 1),
//! };
//! som.train(&data, 40_000, &sched, Order::Random(7)).unwrap();
//! assert!(metrics::topographic_error(&som, &data, Connectivity::Eight) < 0.1);
//! ```
#![deny(missing_docs)]

pub mod coarse;
mod error;
pub mod hierarchy;
mod lattice;
pub mod llm;
mod map;
pub mod metrics;
pub mod motion;
pub mod plan;
mod schedule;

pub use coarse::CoarseToFine;
pub use error::{InvalidMap, PlanError, Result, SomError};
pub use hierarchy::Hierarchy;
pub use lattice::{Connectivity, Lattice, LatticeKind};
pub use llm::{widrow_hoff_step, Blend, LlmSchedule, LocalLinearMap};
pub use map::{ComponentInit, Init, Order, Response, Som, MAP_FORMAT, MAP_VERSION};
pub use schedule::{Neighbourhood, Schedule, Shape, TrainSchedule, WeightCache};
