//! # neuromotor-nn
//!
//! Small, allocation-free neural networks for learning control: a [`Network`] is a static graph
//! over buffers allocated once — dense layers (sigmoid, tanh, linear; biases optional),
//! *known-function* (preorganized) units, product units, embedded sub-networks and temporal
//! filters — described by a serialisable [`NetworkSpec`] (built with [`NetworkBuilder`]), with
//! exact backpropagation. [`Optimizer`]s keep explicit state: [`Sgd`], [`Momentum`],
//! [`DeltaBarDelta`], [`Adam`]; [`LevenbergMarquardt`] solves small full-batch problems.
//! [`Trainer`] runs full-batch or on-line training and returns a [`History`]; every training
//! loop of the workspace stops early by one rule, [`EarlyStopping`], on the held-out error or
//! Tsuji & Ito's [`generalization_index`]. For full-batch
//! work over many rows, [`Network::batch_forward`] / [`Network::batch_backward`] run a block
//! of rows at once, one matrix product per layer (the `matrixmultiply` kernels, SIMD chosen at
//! run time), equal to the per-row passes up to rounding.
//!
//! Why a hand-written engine: the control loop needs a forward + backward + update of a
//! 5 → 13 → 20 → 1 network in well under a microsecond with no allocation, and the papers'
//! graphs (known-function units, product units, filters) are not what general tensor libraries
//! are built for.
//!
//! ```
//! use neuromotor_nn::*;
//!
//! // Tsuji & Ito's type C network: sin, cos and x² units, no hidden layer, no biases.
//! let mut b = NetworkBuilder::new(2);
//! let pre = b.known(&[Source::AllInputs], vec![Function::Sin, Function::Cos, Function::Square]);
//! let out = b.dense(&[Source::Node(pre)], 1, Activation::Linear);
//! b.output(Source::Node(out));
//! let mut net = Network::new(&b.build(), Init::Uniform { limit: 1.0 }, 7).unwrap();
//!
//! // Learn t = sin(x1 + x2) on nine points.
//! let mut xs = Vec::new();
//! let mut ts = Vec::new();
//! for a in [-1.0, 0.0, 1.0] {
//!     for c in [-1.0, 0.0, 1.0] {
//!         xs.extend([a, c]);
//!         ts.push(f64::sin(a + c));
//!     }
//! }
//! let data = Dataset::new(2, 1, xs, ts).unwrap();
//! let mut opt = LevenbergMarquardt::default();
//! let cfg = TrainConfig { target_error: Some(1e-10), max_iterations: 200, ..TrainConfig::default() };
//! let hist = opt.train(&mut net, &data, &cfg).unwrap();
//! assert!(hist.error.last().unwrap() < &1e-6);
//! ```
#![deny(missing_docs)]

mod batch;
mod error;
mod function;
mod fused;
mod lm;
mod model;
mod network;
mod optim;
mod spec;
mod stopping;
mod train;

pub use batch::BatchWorkspace;
pub use error::{NnError, Result};
pub use function::{tanh, tanh_slice, Activation, Function, UserFunction};
pub use fused::{tanh_lanes, DensePlan, Kernel, KERNEL_ENV};
pub use lm::LevenbergMarquardt;
pub use model::MODEL_FORMAT;
pub use network::{Init, Network, Workspace};
pub use optim::{Adam, DeltaBarDelta, Momentum, Optimizer, Sgd};
pub use spec::{FilterKind, NetworkBuilder, NetworkSpec, NodeSpec, Source, SPEC_VERSION};
pub use stopping::{generalization_index, EarlyStopping, Verdict};
pub use train::{sum_squared_error, Dataset, History, Mode, Stop, TrainConfig, Trainer};
