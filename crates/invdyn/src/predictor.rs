//! Predicting one row at a time without allocating: what a controller does every tick with a
//! fitted model as its feedforward.

use crate::error::{InvdynError, Result};
use crate::gp::GpRows;
use crate::{Model, PreorganizedWorkspace};

/// A model made ready to predict single rows `(q, q̇, q̈)` with every buffer allocated once
/// ([`Predictor::new`]); [`Predictor::predict_row`] then allocates nothing.
#[derive(Debug, Clone)]
pub struct Predictor {
    dof: usize,
    outputs: usize,
    kind: Kind,
}

#[derive(Debug, Clone)]
enum Kind {
    Linear(Box<crate::Linear>),
    Preorganized(Box<crate::Preorganized>, Box<PreorganizedWorkspace>),
    Features(Box<crate::FeatureRegression>, Box<crate::FeatureScratch>),
    Gp(Box<GpRows>),
    Lwpr(Box<crate::Lwpr>, Box<crate::lwpr::LwprScratch>),
    Lagrangian(Box<crate::Lagrangian>, Box<crate::lagrangian::LagrangianScratch>),
    /// Each part's predictor and a buffer of its outputs; output `o` is taken from part
    /// `source[o]`.
    PerOutput {
        parts: Vec<(Predictor, Vec<f64>)>,
        source: Vec<usize>,
    },
}

impl Predictor {
    /// The predictor of `model` (the model is copied in).
    pub fn new(model: &Model) -> Predictor {
        let kind = match model {
            Model::Linear(m) => Kind::Linear(m.clone()),
            Model::Preorganized(m) => Kind::Preorganized(m.clone(), Box::new(m.workspace())),
            Model::Features(m) => Kind::Features(m.clone(), Box::new(m.online_scratch())),
            Model::Gp(m) => Kind::Gp(Box::new(m.row_predictor())),
            Model::Lwpr(m) => Kind::Lwpr(m.clone(), Box::new(m.scratch())),
            Model::Lagrangian(m) => Kind::Lagrangian(m.clone(), Box::new(m.scratch())),
            Model::PerOutput(p) => Kind::PerOutput {
                parts: p
                    .parts()
                    .iter()
                    .map(|(_, m)| (Predictor::new(m), vec![0.0; m.outputs()]))
                    .collect(),
                source: p.source().to_vec(),
            },
        };
        Predictor { dof: model.dof(), outputs: model.outputs(), kind }
    }

    /// Joints of the inputs.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Outputs per row.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// The prediction of one row `x = (q, q̇, q̈)` (`3 dof` values) into `out` (`outputs`
    /// values), allocation-free.
    ///
    /// # Errors
    /// Wrong lengths.
    pub fn predict_row(&mut self, x: &[f64], out: &mut [f64]) -> Result<()> {
        if x.len() != 3 * self.dof || out.len() != self.outputs {
            return Err(InvdynError::Dimension {
                what: "inverse-dynamics row",
                expected: 3 * self.dof,
                got: x.len(),
            });
        }
        match &mut self.kind {
            Kind::Linear(m) => m.predict_row(x, out),
            Kind::Preorganized(m, ws) => m.predict_into(ws, x, out)?,
            Kind::Features(m, s) => m.predict_row(x, s.features_mut(), out),
            Kind::Gp(g) => g.predict_row(x, out)?,
            Kind::Lwpr(m, s) => m.predict_row(x, s, out),
            Kind::Lagrangian(m, s) => m.predict_row(x, s, out),
            Kind::PerOutput { parts, source } => {
                for (p, buf) in parts.iter_mut() {
                    p.predict_row(x, buf)?;
                }
                for (o, &k) in source.iter().enumerate() {
                    out[o] = parts[k].1[o];
                }
            }
        }
        Ok(())
    }

    /// Whether the model learns on-line: random features (recursive least squares) and LWPR
    /// do, and a per-output model with such a part.
    pub fn learns(&self) -> bool {
        match &self.kind {
            Kind::Features(..) | Kind::Lwpr(..) => true,
            Kind::PerOutput { parts, .. } => parts.iter().any(|(p, _)| p.learns()),
            _ => false,
        }
    }

    /// Makes on-line learning allocation-free: the recursive least squares' `P` made, LWPR's
    /// fields up to their maximum reserved.
    pub fn prepare_online(&mut self) {
        match &mut self.kind {
            Kind::Features(m, _) => m.prepare_online(),
            Kind::Lwpr(m, _) => m.reserve(),
            Kind::PerOutput { parts, .. } => {
                parts.iter_mut().for_each(|(p, _)| p.prepare_online());
            }
            _ => {}
        }
    }

    /// Learns one row `x = (q, q̇, q̈) → y` on-line (`forgetting` the recursive least
    /// squares' factor in `(0, 1]`; LWPR forgets by its own settings); every part of a
    /// per-output model that learns, learns. Allocation-free after
    /// [`Predictor::prepare_online`].
    ///
    /// # Errors
    /// Wrong lengths, or a model that does not learn on-line (naming its kind).
    pub fn learn_row(&mut self, x: &[f64], y: &[f64], forgetting: f64) -> Result<()> {
        if x.len() != 3 * self.dof {
            return Err(InvdynError::Dimension {
                what: "inverse-dynamics row",
                expected: 3 * self.dof,
                got: x.len(),
            });
        }
        if y.len() != self.outputs {
            return Err(InvdynError::Dimension {
                what: "target row",
                expected: self.outputs,
                got: y.len(),
            });
        }
        let (learns, kind) = (self.learns(), self.kind_name());
        match &mut self.kind {
            Kind::Features(m, s) => m.learn_row(x, y, forgetting, s),
            Kind::Lwpr(m, s) => m.update_row(x, y, s),
            Kind::PerOutput { parts, .. } if learns => {
                for (p, _) in parts.iter_mut().filter(|(p, _)| p.learns()) {
                    p.learn_row(x, y, forgetting)?;
                }
            }
            _ => {
                return Err(crate::error::config(
                    "adapt",
                    format!(
                        "a {} model does not learn on-line; random-feature (features, \
                         features-online) and lwpr models do",
                        kind
                    ),
                ))
            }
        }
        Ok(())
    }

    /// The kind of model, as model files name it.
    pub fn kind_name(&self) -> &'static str {
        match &self.kind {
            Kind::Linear(_) => "linear",
            Kind::Preorganized(..) => "preorganized",
            Kind::Features(..) => "random-feature",
            Kind::Gp(_) => "gaussian-process",
            Kind::Lwpr(..) => "lwpr",
            Kind::Lagrangian(..) => "lagrangian",
            Kind::PerOutput { .. } => "per-output",
        }
    }
}
