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
//! - [`log`]: reading the user's logs (CSV by header name), deriving `q̈`, splitting off
//!   contiguous blocks or whole trajectories.
//!
//! ```
//! use neuromotor_control::inverse_dynamics::*;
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

pub mod compare;
mod features;
mod known;
pub mod log;
mod preorganized;

pub use features::{FeatureRegression, FeatureSpec, StreamReport};
pub use known::{
    is_physically_consistent, pseudo_inertia, Coulomb, KnownLayer, LayerSource, LayerSpec,
    LayerWorkspace, Terms, Tying,
};
pub use preorganized::{
    generalization_index, Epoch, FitReport, OptimizerKind, Preorganized, PreorganizedWorkspace,
    ResidualSpec, Stopping, TrainSpec,
};

use serde::{Deserialize, Serialize};

use crate::error::Result;

/// Samples `(q, q̇, q̈) → τ`, row-major, `dof` joints, `outputs` targets.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    /// Joints.
    pub dof: usize,
    /// Targets per sample (the joint torques, or e.g. a force/torque sensor's six values).
    pub outputs: usize,
    /// `rows × 3 dof`: q, then q̇, then q̈.
    pub x: Vec<f64>,
    /// `rows × outputs`.
    pub y: Vec<f64>,
}

impl Samples {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.x.len() / (3 * self.dof).max(1)
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Row `r`'s inputs `(q, q̇, q̈)`.
    pub fn row(&self, r: usize) -> &[f64] {
        &self.x[r * 3 * self.dof..(r + 1) * 3 * self.dof]
    }
    /// Row `r`'s targets.
    pub fn target(&self, r: usize) -> &[f64] {
        &self.y[r * self.outputs..(r + 1) * self.outputs]
    }
    /// `rows` samples of a model's own torques at states drawn uniformly from
    /// `[-bound, bound]` in every coordinate of `(q, q̇, q̈)`: noise-free identification data.
    ///
    /// # Errors
    /// The chain's dynamics failing (it cannot for a valid chain).
    pub fn random_states(
        chain: &neuromotor_robot::Chain,
        gravity: &nalgebra::Vector3<f64>,
        rows: usize,
        bound: f64,
        seed: u64,
    ) -> Result<Samples> {
        use rand::{Rng, SeedableRng};
        let n = chain.dof();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut ws = neuromotor_robot::Workspace::new(chain);
        let (mut x, mut y) = (Vec::with_capacity(rows * 3 * n), Vec::with_capacity(rows * n));
        let mut row = vec![0.0; 3 * n];
        let mut tau = vec![0.0; n];
        for _ in 0..rows {
            row.iter_mut().for_each(|v| *v = rng.random_range(-bound..=bound));
            let (q, rest) = row.split_at(n);
            let (qd, qdd) = rest.split_at(n);
            neuromotor_robot::rnea(chain, &mut ws, q, qd, qdd, gravity, &mut tau)?;
            x.extend_from_slice(&row);
            y.extend_from_slice(&tau);
        }
        Ok(Samples { dof: n, outputs: n, x, y })
    }

    /// The rows listed.
    pub fn select(&self, rows: &[usize]) -> Samples {
        let (a, b) = (3 * self.dof, self.outputs);
        Samples {
            dof: self.dof,
            outputs: self.outputs,
            x: rows.iter().flat_map(|&r| self.x[r * a..(r + 1) * a].iter().copied()).collect(),
            y: rows.iter().flat_map(|&r| self.y[r * b..(r + 1) * b].iter().copied()).collect(),
        }
    }
}

/// A fitted inverse-dynamics model, as a model file stores it.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Model {
    /// A known layer, a residual network, or both.
    Preorganized(Box<Preorganized>),
    /// Random Fourier features with (recursive) least squares.
    Features(Box<FeatureRegression>),
}

impl Model {
    /// Predicts the outputs of every row of `x` (`rows × 3 dof`).
    ///
    /// # Errors
    /// `x` not a whole number of rows.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<f64>> {
        match self {
            Model::Preorganized(m) => m.predict(x),
            Model::Features(m) => m.predict(x),
        }
    }

    /// Joints of the inputs.
    pub fn dof(&self) -> usize {
        match self {
            Model::Preorganized(m) => m.dof(),
            Model::Features(m) => m.dof(),
        }
    }

    /// Outputs per row.
    pub fn outputs(&self) -> usize {
        match self {
            Model::Preorganized(m) => m.outputs(),
            Model::Features(m) => m.outputs(),
        }
    }
}

/// Normalised mean squared error per output: MSE / variance of the target.
pub fn nmse(y: &[f64], pred: &[f64], outputs: usize) -> Vec<f64> {
    (0..outputs)
        .map(|o| {
            let t: Vec<f64> = y.iter().skip(o).step_by(outputs).copied().collect();
            let p: Vec<f64> = pred.iter().skip(o).step_by(outputs).copied().collect();
            let mean = t.iter().sum::<f64>() / t.len().max(1) as f64;
            let var = t.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / t.len().max(1) as f64;
            let mse =
                t.iter().zip(&p).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / t.len().max(1) as f64;
            mse / var.max(1e-300)
        })
        .collect()
}

/// Mean squared error over all outputs.
pub fn mse(y: &[f64], pred: &[f64]) -> f64 {
    y.iter().zip(pred).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / y.len().max(1) as f64
}

/// Per-column mean and standard deviation of a row-major block `w` wide (a constant column
/// gets scale 1, so standardising it cannot divide by zero).
pub(crate) fn column_moments(v: &[f64], w: usize) -> (Vec<f64>, Vec<f64>) {
    let n = (v.len() / w.max(1)).max(1) as f64;
    let mean: Vec<f64> = (0..w).map(|k| v.iter().skip(k).step_by(w).sum::<f64>() / n).collect();
    let sd = (0..w)
        .map(|k| {
            let s = (v.iter().skip(k).step_by(w).map(|x| (x - mean[k]).powi(2)).sum::<f64>() / n)
                .sqrt();
            if s > 1e-12 {
                s
            } else {
                1.0
            }
        })
        .collect();
    (mean, sd)
}
