//! What a preorganized model is made of and how it trains: the residual network, the
//! optimizer, the stopping rule, and what a fit reports.

use neuromotor_nn::{Activation, Adam, DeltaBarDelta, Momentum, Optimizer, Sgd};
use serde::{Deserialize, Serialize};

use crate::error::{config, Result};

/// The residual network: dense hidden layers with biases, a linear output layer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResidualSpec {
    /// Units per hidden layer (at least one layer).
    pub hidden: Vec<usize>,
    /// Hidden activation (sigmoid as in Tsuji & Ito, or tanh).
    pub activation: Activation,
}

impl Default for ResidualSpec {
    /// Two tanh layers of 32.
    fn default() -> Self {
        ResidualSpec { hidden: vec![32, 32], activation: Activation::Tanh }
    }
}

/// A first-order optimizer of `neuromotor-nn` and its settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum OptimizerKind {
    /// Gradient descent.
    Sgd {
        /// Learning rate.
        lr: f64,
    },
    /// Gradient descent with momentum.
    Momentum {
        /// Learning rate.
        lr: f64,
        /// Momentum β.
        beta: f64,
    },
    /// Jacobs' delta-bar-delta (Tsuji & Ito's choice).
    DeltaBarDelta {
        /// Initial per-weight rate.
        rate: f64,
        /// Additive increase κ.
        kappa: f64,
        /// Multiplicative decrease φ.
        phi: f64,
        /// Averaging θ.
        theta: f64,
    },
    /// Adam.
    Adam {
        /// Learning rate.
        lr: f64,
    },
    /// Levenberg–Marquardt on the whole parameter vector (known weights and network): each
    /// iteration solves `(JᵀJ + λ D) δ = Jᵀ r`, `D = 1 + diag(JᵀJ)`, retrying with a larger λ
    /// until the error falls. For small problems (it forms J, rows × parameters).
    LevenbergMarquardt {
        /// Initial damping λ (divided by 10 on success, multiplied by 10 on failure).
        lambda: f64,
    },
}

impl OptimizerKind {
    pub(super) fn build(self, n: usize) -> Result<Box<dyn Optimizer>> {
        Ok(match self {
            OptimizerKind::Sgd { lr } => Box::new(Sgd::new(lr)?),
            OptimizerKind::Momentum { lr, beta } => Box::new(Momentum::new(n, lr, beta)?),
            OptimizerKind::DeltaBarDelta { rate, kappa, phi, theta } => {
                Box::new(DeltaBarDelta::new(n, rate, kappa, phi, theta)?)
            }
            OptimizerKind::Adam { lr } => Box::new(Adam::new(n, lr)?),
            OptimizerKind::LevenbergMarquardt { .. } => {
                return Err(config("optimizer", "Levenberg–Marquardt is not a first-order step"))
            }
        })
    }

    /// Adam at this crate's default rate. The defaults suit any data: the loss is the mean
    /// normalised squared error and the known weights are scaled to unit curvature.
    pub const ADAM: OptimizerKind = OptimizerKind::Adam { lr: 3e-3 };
    /// Levenberg–Marquardt from λ = 1e-3.
    pub const LEVENBERG_MARQUARDT: OptimizerKind =
        OptimizerKind::LevenbergMarquardt { lambda: 1e-3 };
    /// Gradient descent at this crate's default rate.
    pub const SGD: OptimizerKind = OptimizerKind::Sgd { lr: 0.05 };
    /// Momentum at this crate's default rate.
    pub const MOMENTUM: OptimizerKind = OptimizerKind::Momentum { lr: 0.02, beta: 0.9 };
    /// Delta-bar-delta with this crate's default constants.
    pub const DELTA_BAR_DELTA: OptimizerKind =
        OptimizerKind::DeltaBarDelta { rate: 0.02, kappa: 0.002, phi: 0.2, theta: 0.7 };
}

/// When joint training stops.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Stopping {
    /// Run every iteration; keep the last weights.
    Iterations,
    /// Keep the weights where the generalization index (Tsuji & Ito Eq. 18) on the
    /// validation data is minimal; stop after `patience` iterations without a new minimum.
    GeneralizationIndex {
        /// Iterations without improvement before stopping.
        patience: usize,
    },
    /// The same with the validation data's mean normalised squared error.
    HeldOut {
        /// Iterations without improvement before stopping.
        patience: usize,
    },
}

impl Stopping {
    /// Non-improving iterations tolerated before stopping (`usize::MAX`: never stop early).
    pub fn patience(self) -> usize {
        match self {
            Stopping::Iterations => usize::MAX,
            Stopping::GeneralizationIndex { patience } | Stopping::HeldOut { patience } => patience,
        }
    }
}

/// How [`Preorganized::fit`](crate::Preorganized::fit) trains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainSpec {
    /// The optimizer of the joint stage.
    pub optimizer: OptimizerKind,
    /// Full-batch iterations of the joint stage (0: least squares only).
    pub iterations: usize,
    /// Early stopping.
    pub stopping: Stopping,
    /// Whether the known weights keep learning in the joint stage (else they stay at the
    /// least-squares solution and only the network learns the residual).
    pub train_known: bool,
    /// Seed of the network's initial weights.
    pub seed: u64,
}

impl Default for TrainSpec {
    fn default() -> Self {
        TrainSpec {
            optimizer: OptimizerKind::Adam { lr: 1e-3 },
            iterations: 3000,
            stopping: Stopping::HeldOut { patience: 500 },
            train_known: true,
            seed: 1,
        }
    }
}

/// One iteration of the joint stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Epoch {
    /// Mean normalised squared error on the training data (before the update).
    pub train: f64,
    /// The same on the validation data (NaN without).
    pub validation: f64,
    /// Generalization index on the validation data (NaN without).
    pub g_index: f64,
}

/// What fitting did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Mean normalised squared error of the least-squares start on the training data.
    pub least_squares_train: Option<f64>,
    /// Per iteration of the joint stage.
    pub history: Vec<Epoch>,
    /// The iteration whose weights were kept.
    pub kept_iteration: usize,
}
