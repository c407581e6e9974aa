//! The baselines everybody tries first: the targets' mean, and linear regression on
//! `[q, q̇, q̈, 1]` with its ridge chosen on validation.

use serde::{Deserialize, Serialize};

use super::{matrix, solve, Regularization, Select};
use crate::error::{InvdynError, Result};
use crate::Samples;

/// Which baseline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Baseline {
    /// The training targets' mean, whatever the inputs.
    Mean,
    /// `τ = W [q, q̇, q̈] + c`, ridge on the centred, unit-RMS inputs (the intercept free).
    Linear,
}

/// A fitted baseline: `τ = W (x − x̄) + c`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "LinearFile")]
pub struct Linear {
    dof: usize,
    outputs: usize,
    baseline: Baseline,
    x_mean: Vec<f64>,
    /// `3 dof × outputs`, row-major (all zero for the mean).
    weights: Vec<f64>,
    intercept: Vec<f64>,
    /// Per output (empty for the mean).
    pub choices: Vec<Regularization>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LinearFile {
    dof: usize,
    outputs: usize,
    baseline: Baseline,
    x_mean: Vec<f64>,
    weights: Vec<f64>,
    intercept: Vec<f64>,
    choices: Vec<Regularization>,
}

impl TryFrom<LinearFile> for Linear {
    type Error = InvdynError;
    fn try_from(f: LinearFile) -> Result<Self> {
        let bad = |message: String| InvdynError::InvalidModel { kind: "linear", message };
        let din = 3 * f.dof;
        if f.dof == 0 || f.outputs == 0 {
            return Err(bad(format!("dof {} and outputs {} must be ≥ 1", f.dof, f.outputs)));
        }
        if f.x_mean.len() != din
            || f.weights.len() != din * f.outputs
            || f.intercept.len() != f.outputs
        {
            return Err(bad(format!(
                "x_mean has {}, weights {}, intercept {} values; {} joints and {} outputs need \
                 {din}, {}, {}",
                f.x_mean.len(),
                f.weights.len(),
                f.intercept.len(),
                f.dof,
                f.outputs,
                din * f.outputs,
                f.outputs
            )));
        }
        if let Some(v) =
            f.x_mean.iter().chain(&f.weights).chain(&f.intercept).find(|v| !v.is_finite())
        {
            return Err(bad(format!("a non-finite value ({v})")));
        }
        Ok(Linear {
            dof: f.dof,
            outputs: f.outputs,
            baseline: f.baseline,
            x_mean: f.x_mean,
            weights: f.weights,
            intercept: f.intercept,
            choices: f.choices,
        })
    }
}

impl Linear {
    /// Fits `baseline` on `train`; the linear ridge per output is chosen on `validation`
    /// (generalised cross-validation without it).
    ///
    /// # Errors
    /// No rows, or mismatched validation data.
    pub fn fit(baseline: Baseline, train: &Samples, validation: Option<&Samples>) -> Result<Self> {
        Self::fit_with(baseline, train, validation, None)
    }

    /// As [`Linear::fit`] with the regularisation given (a refit on more rows).
    ///
    /// # Errors
    /// As [`Linear::fit`], or choices not one per output.
    pub fn refit(&self, train: &Samples) -> Result<Self> {
        Self::fit_with(self.baseline, train, None, Some(&self.choices))
    }

    fn fit_with(
        baseline: Baseline,
        train: &Samples,
        validation: Option<&Samples>,
        fixed: Option<&[Regularization]>,
    ) -> Result<Self> {
        if train.is_empty() {
            return Err(InvdynError::TooFewRows { rows: 0, needed: "no rows to fit".into() });
        }
        if validation.is_some_and(|v| v.dof != train.dof || v.outputs != train.outputs) {
            return Err(InvdynError::Mismatch {
                what: "validation",
                message: "the validation data have other columns".into(),
            });
        }
        let (din, outs) = (3 * train.dof, train.outputs);
        let (x_mean, _) = crate::column_moments(&train.x, din);
        let (y_mean, _) = crate::column_moments(&train.y, outs);
        let mut m = Linear {
            dof: train.dof,
            outputs: outs,
            baseline,
            x_mean,
            weights: vec![0.0; din * outs],
            intercept: y_mean,
            choices: vec![],
        };
        if baseline == Baseline::Mean {
            return Ok(m);
        }
        let centred = |s: &Samples| {
            let x = matrix(&s.x, din);
            let y = matrix(&s.y, outs);
            (
                faer::Mat::from_fn(x.nrows(), din, |r, c| x[(r, c)] - m.x_mean[c]),
                faer::Mat::from_fn(y.nrows(), outs, |r, c| y[(r, c)] - m.intercept[c]),
            )
        };
        let (a, b) = centred(train);
        let val = validation.filter(|v| !v.is_empty()).map(centred);
        let select = match (fixed, &val) {
            (Some(c), _) => Select::Fixed(c),
            (None, Some((va, vb))) => Select::Validation(va.as_ref(), vb.as_ref()),
            (None, None) => Select::Gcv,
        };
        let solved = solve(a.as_ref(), b.as_ref(), select)?;
        for c in 0..din {
            for o in 0..outs {
                m.weights[c * outs + o] = solved.weights[(c, o)];
            }
        }
        m.choices = solved.choices;
        Ok(m)
    }

    /// Which baseline.
    pub fn baseline(&self) -> Baseline {
        self.baseline
    }

    /// Joints of the inputs.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Outputs per row.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// Predictions for every row of `x` (`rows × 3 dof`).
    ///
    /// # Errors
    /// `x` not a whole number of rows.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<f64>> {
        let din = 3 * self.dof;
        let rows = crate::samples::input_rows(x, self.dof)?;
        let mut out = vec![0.0; rows * self.outputs];
        for (row, o) in x.chunks(din).zip(out.chunks_mut(self.outputs)) {
            self.predict_row(row, o);
        }
        Ok(out)
    }

    /// The prediction of one row `(q, q̇, q̈)` into `out` (`outputs` values), allocation-free;
    /// the lengths are the caller's to check.
    pub fn predict_row(&self, row: &[f64], out: &mut [f64]) {
        let din = 3 * self.dof;
        for (o, t) in out.iter_mut().enumerate().take(self.outputs) {
            *t = self.intercept[o];
            for c in 0..din {
                *t += self.weights[c * self.outputs + o] * (row[c] - self.x_mean[c]);
            }
        }
    }
}
