//! A fitted model as a model file stores it: any of the methods behind one type.

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::{FeatureRegression, GaussianProcess, Linear, Preorganized};

/// A fitted inverse-dynamics model, as a model file stores it.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Model {
    /// A known layer, a residual network, or both.
    Preorganized(Box<Preorganized>),
    /// Random Fourier features with (recursive) least squares.
    Features(Box<FeatureRegression>),
    /// The mean or linear baseline.
    Linear(Box<Linear>),
    /// A Gaussian process, optionally on a known layer's residual.
    Gp(Box<GaussianProcess>),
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
            Model::Linear(m) => m.predict(x),
            Model::Gp(m) => m.predict(x),
        }
    }

    /// Joints of the inputs.
    pub fn dof(&self) -> usize {
        match self {
            Model::Preorganized(m) => m.dof(),
            Model::Features(m) => m.dof(),
            Model::Linear(m) => m.dof(),
            Model::Gp(m) => m.dof(),
        }
    }

    /// Outputs per row.
    pub fn outputs(&self) -> usize {
        match self {
            Model::Preorganized(m) => m.outputs(),
            Model::Features(m) => m.outputs(),
            Model::Linear(m) => m.outputs(),
            Model::Gp(m) => m.outputs(),
        }
    }

    /// The known layer and its parameters, if the model has one (directly, or as a GP's
    /// mean function).
    pub fn known(&self) -> Option<&Preorganized> {
        match self {
            Model::Preorganized(m) if m.layer().is_some() => Some(m),
            Model::Gp(g) => match g.mean_function() {
                Some(crate::MeanFunction::Known(m)) => Some(m),
                _ => None,
            },
            _ => None,
        }
    }
}
