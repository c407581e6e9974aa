//! A fitted model as a model file stores it: any of the methods behind one type.

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::{FeatureRegression, GaussianProcess, Lagrangian, Linear, Lwpr, Preorganized};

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
    /// Locally weighted projection regression.
    Lwpr(Box<Lwpr>),
    /// A deep Lagrangian network.
    Lagrangian(Box<Lagrangian>),
    /// A different model per output (the selection's choice per joint).
    PerOutput(Box<PerOutput>),
}

/// Models of the same inputs and outputs, each output taken from one of them: what the
/// selection saves when different methods validate best on different joints.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "PerOutputFile")]
pub struct PerOutput {
    parts: Vec<(String, Model)>,
    source: Vec<usize>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PerOutputFile {
    parts: Vec<(String, Model)>,
    source: Vec<usize>,
}

impl TryFrom<PerOutputFile> for PerOutput {
    type Error = String;
    fn try_from(f: PerOutputFile) -> std::result::Result<Self, String> {
        PerOutput::new(f.parts, f.source).map_err(|e| e.to_string())
    }
}

impl PerOutput {
    /// Output `o` of the model is output `o` of `parts[source[o]]`.
    ///
    /// # Errors
    /// No parts, parts of other inputs or outputs than each other, a nested per-output model,
    /// `source` not one part per output, or a part no output takes.
    pub fn new(parts: Vec<(String, Model)>, source: Vec<usize>) -> Result<Self> {
        let bad = |m: String| crate::error::config("per_output", m);
        let Some((_, first)) = parts.first() else { return Err(bad("no models".into())) };
        let (dof, outputs) = (first.dof(), first.outputs());
        for (name, m) in &parts {
            if m.dof() != dof || m.outputs() != outputs {
                return Err(bad(format!(
                    "'{name}' has {} joints and {} outputs, the first part {dof} and {outputs}",
                    m.dof(),
                    m.outputs()
                )));
            }
            if matches!(m, Model::PerOutput(_)) {
                return Err(bad(format!("'{name}' is itself per output")));
            }
        }
        if source.len() != outputs {
            return Err(bad(format!("{} sources for {outputs} outputs", source.len())));
        }
        if let Some(s) = source.iter().find(|&&s| s >= parts.len()) {
            return Err(bad(format!("source {s} of {} parts", parts.len())));
        }
        if let Some(k) = (0..parts.len()).find(|k| !source.contains(k)) {
            return Err(bad(format!("no output is taken from '{}'", parts[k].0)));
        }
        Ok(PerOutput { parts, source })
    }

    /// The methods' names and models.
    pub fn parts(&self) -> &[(String, Model)] {
        &self.parts
    }

    /// The part each output is taken from.
    pub fn source(&self) -> &[usize] {
        &self.source
    }

    /// The method each output is taken from.
    pub fn methods(&self) -> Vec<&str> {
        self.source.iter().map(|&k| self.parts[k].0.as_str()).collect()
    }

    fn predict(&self, x: &[f64]) -> Result<Vec<f64>> {
        let outputs = self.source.len();
        let preds = self.parts.iter().map(|(_, m)| m.predict(x)).collect::<Result<Vec<_>>>()?;
        let mut out = preds[0].clone();
        for (i, v) in out.iter_mut().enumerate() {
            *v = preds[self.source[i % outputs]][i];
        }
        Ok(out)
    }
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
            Model::Lwpr(m) => m.predict(x),
            Model::Lagrangian(m) => m.predict(x),
            Model::PerOutput(m) => m.predict(x),
        }
    }

    /// Joints of the inputs.
    pub fn dof(&self) -> usize {
        match self {
            Model::Preorganized(m) => m.dof(),
            Model::Features(m) => m.dof(),
            Model::Linear(m) => m.dof(),
            Model::Gp(m) => m.dof(),
            Model::Lwpr(m) => m.dof(),
            Model::Lagrangian(m) => m.dof(),
            Model::PerOutput(m) => m.parts[0].1.dof(),
        }
    }

    /// Outputs per row.
    pub fn outputs(&self) -> usize {
        match self {
            Model::Preorganized(m) => m.outputs(),
            Model::Features(m) => m.outputs(),
            Model::Linear(m) => m.outputs(),
            Model::Gp(m) => m.outputs(),
            Model::Lwpr(m) => m.outputs(),
            Model::Lagrangian(m) => m.outputs(),
            Model::PerOutput(m) => m.source.len(),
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
