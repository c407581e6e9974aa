//! # neuromotor-invdyn
//!
//! Learned inverse-dynamics models `τ = f(q, q̇, q̈)`: the preorganized network of Tsuji & Ito,
//! generalised to any arm.
//!
//! - [`KnownLayer`]: the known-function units, derived from an arm's dynamics regressor (with
//!   friction and armature columns) or, without a model, a generic set of trigonometric terms;
//!   its output weights free, or tied to the base, standard or physically consistent
//!   parameters ([`Tying`]).
//! - [`Preorganized`]: the known layer beside a residual sigmoid/tanh network that learns what
//!   the model lacks; least-squares start, then joint training with any first-order optimizer
//!   of `neuromotor-nn`, stopped early by the generalization index or a held-out split.
//!   With no known layer it is a plain network (MLP); with no network, least squares alone.
//! - [`FeatureRegression`]: random Fourier features with recursive least squares, learning
//!   on-line (predict, then update) over a stream.
//! - [`compare`]: the methods run side by side on one split, as `neuromotor fit` and the
//!   experiments do.
//! - [`fit`]: the front door of `neuromotor fit` — a log and a [`fit::FitConfig`] in, the
//!   methods compared, the model of least validation error chosen, and the model file
//!   ([`fit::ModelFile`]) with its comparison out; `predict` on a model file.
//! - [`log`]: reading the user's logs (CSV by header name), deriving `q̈`, splitting off
//!   contiguous blocks or whole trajectories.
//!
//! ```
//! use neuromotor_invdyn::*;
//! use neuromotor_robot::{models, rnea, Workspace};
//!
//! // Noise-free torques of the Tsuji–Ito arm; least squares recovers p1, p2, p3.
//! let arm = models::tsuji_ito();
//! let mut ws = Workspace::new(&arm.chain);
//! let (mut x, mut y) = (Vec::new(), Vec::new());
//! for k in 0..60 {
//!     let t = k as f64 * 0.1;
//!     let s = [t.sin(), (1.3 * t).cos(), t.cos(), -1.3 * (1.3 * t).sin(), -t.sin(), (2.0 * t).sin()];
//!     let mut tau = [0.0; 2];
//!     rnea(&arm.chain, &mut ws, &s[0..2], &s[2..4], &s[4..6], &arm.gravity, &mut tau).unwrap();
//!     x.extend(s);
//!     y.extend(tau);
//! }
//! let data = Samples { dof: 2, outputs: 2, x, y };
//! let layer = KnownLayer::new(LayerSpec {
//!     source: LayerSource::RigidBody { chain: Box::new(arm.chain.clone()), gravity: [0.0; 3] },
//!     terms: Terms::NONE,
//!     tying: Tying::Base,
//!     seed: 1,
//!     prune_zero: false,
//! })
//! .unwrap();
//! let theta = layer.least_squares(&data).unwrap();
//! let truth = layer.nominal_weights().unwrap();
//! assert!(theta.iter().zip(&truth).all(|(a, b)| (a - b).abs() < 1e-9));
//! ```

#![deny(missing_docs)]

pub mod compare;
mod error;
mod extrapolation;
pub mod fit;
mod gp;
mod known;
pub mod lagrangian;
pub mod log;
pub mod lwpr;
mod metrics;
mod model;
mod predictor;
mod preorganized;
mod random_features;
mod regression;
mod samples;
mod simd;

pub use error::{InvdynError, Result};
pub use extrapolation::{input_name, Extrapolation, TrainingRange};
pub use gp::{GaussianProcess, GpRows, GpSpec, Hyper, MeanFunction};
pub use known::{
    is_physically_consistent, pseudo_inertia, Coulomb, GenericBasis, KnownLayer, LayerSource,
    LayerSpec, LayerWorkspace, RegularizedFit, Terms, Tying,
};
pub use lagrangian::{Lagrangian, LagrangianScratch, LagrangianSpec};
pub use lwpr::{Lwpr, LwprPass, LwprScratch, LwprSpec};
pub use metrics::{column_moments, mse, nmse};
pub use model::{Model, PerOutput};
pub use predictor::Predictor;
pub use preorganized::{
    Epoch, FitReport, OptimizerKind, Preorganized, PreorganizedWorkspace, ResidualSpec, Stopping,
    TrainSpec,
};
pub use random_features::{FeatureRegression, FeatureScratch, FeatureSpec, StreamReport};
pub use regression::{Baseline, Linear, Regularization};
pub use samples::Samples;
