//! A fitted model as a model file stores it: any of the methods behind one type.

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::{FeatureRegression, Preorganized};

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
