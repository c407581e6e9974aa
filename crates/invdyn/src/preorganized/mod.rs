//! The preorganized model: a known-function layer beside a residual network, trained jointly
//! (Tsuji & Ito, generalised; `docs/papers.md`).

mod file;
mod pass;
mod spec;
mod train;

use neuromotor_nn::Network;
use serde::{Deserialize, Serialize};

pub use spec::{Epoch, FitReport, OptimizerKind, ResidualSpec, Stopping, TrainSpec};

use crate::error::{InvdynError, Result};
use crate::known::KnownLayer;

/// The residual network with its input and output standardisation.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Residual {
    #[serde(with = "file::network_json")]
    network: Network,
    x_mean: Vec<f64>,
    x_scale: Vec<f64>,
    /// Output scale: the network predicts `residual / y_scale`.
    y_scale: Vec<f64>,
}

/// The known layer with its trained parameters θ.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Known {
    layer: KnownLayer,
    theta: Vec<f64>,
}

/// A preorganized inverse-dynamics model: `τ = D(q, q̇, q̈) ψ(θ) + s ⊙ N(standardised x)`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "file::PreorganizedFile")]
pub struct Preorganized {
    dof: usize,
    outputs: usize,
    known: Option<Known>,
    residual: Option<Residual>,
    /// What fitting did.
    pub report: FitReport,
}

/// Buffers for [`Preorganized::predict_into`], sized once.
#[derive(Debug, Clone)]
pub struct PreorganizedWorkspace {
    layer: Option<crate::known::LayerWorkspace>,
    design: Vec<f64>,
    psi: Vec<f64>,
    net: Option<neuromotor_nn::Workspace>,
    xin: Vec<f64>,
    yout: Vec<f64>,
}

impl Preorganized {
    /// Joints of the inputs.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Outputs per row.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// The known layer, if any.
    pub fn layer(&self) -> Option<&KnownLayer> {
        self.known.as_ref().map(|k| &k.layer)
    }

    /// The known layer's trained parameters θ (the physical parameters with a physical tying).
    pub fn parameters(&self) -> Option<&[f64]> {
        self.known.as_ref().map(|k| k.theta.as_slice())
    }

    /// The known layer's design weights ψ(θ): the unit weights (free) or base parameters.
    pub fn design_weights(&self) -> Option<Vec<f64>> {
        self.known.as_ref().map(|k| {
            let mut psi = vec![0.0; k.layer.width()];
            k.layer.weights(&k.theta, &mut psi);
            psi
        })
    }

    /// The standard parameters (physical tyings).
    pub fn standard_parameters(&self) -> Option<Vec<f64>> {
        self.known.as_ref().and_then(|k| k.layer.standard_of(&k.theta))
    }

    /// Switches the residual network's contribution to output `o` off (the prediction is
    /// the known layer's there); whether there was one to switch off.
    pub fn switch_off_residual(&mut self, o: usize) -> bool {
        match self.residual.as_mut().and_then(|r| r.y_scale.get_mut(o)) {
            Some(s) => {
                *s = 0.0;
                true
            }
            None => false,
        }
    }

    /// Whether the model has a residual network.
    pub fn has_network(&self) -> bool {
        self.residual.is_some()
    }

    /// Buffers for [`Preorganized::predict_into`].
    pub fn workspace(&self) -> PreorganizedWorkspace {
        PreorganizedWorkspace {
            layer: self.known.as_ref().map(|k| k.layer.workspace()),
            design: vec![0.0; self.known.as_ref().map_or(0, |k| k.layer.design_len())],
            psi: self.design_weights().unwrap_or_default(),
            net: self.residual.as_ref().map(|r| r.network.workspace()),
            xin: vec![0.0; 3 * self.dof],
            yout: vec![0.0; self.outputs],
        }
    }

    /// The prediction for one sample `x = (q, q̇, q̈)` into `tau`, with buffers from
    /// [`Preorganized::workspace`] (allocation-free).
    ///
    /// # Errors
    /// Wrong lengths.
    pub fn predict_into(
        &self,
        ws: &mut PreorganizedWorkspace,
        x: &[f64],
        tau: &mut [f64],
    ) -> Result<()> {
        if x.len() != 3 * self.dof || tau.len() != self.outputs {
            return Err(InvdynError::Dimension {
                what: "inverse-dynamics sample",
                expected: 3 * self.dof,
                got: x.len(),
            });
        }
        match (&self.known, ws.layer.as_mut()) {
            (Some(k), Some(lw)) => {
                k.layer.design(lw, x, &mut ws.design);
                k.layer.apply(&ws.design, &ws.psi, tau);
            }
            _ => tau.iter_mut().for_each(|t| *t = 0.0),
        }
        if let (Some(r), Some(nw)) = (&self.residual, ws.net.as_mut()) {
            for (k, v) in ws.xin.iter_mut().enumerate() {
                *v = (x[k] - r.x_mean[k]) / r.x_scale[k];
            }
            r.network.evaluate(nw, &ws.xin, &mut ws.yout)?;
            for o in 0..self.outputs {
                tau[o] += r.y_scale[o] * ws.yout[o];
            }
        }
        Ok(())
    }

    /// Predictions for every row of `x` (`rows × 3 dof`).
    ///
    /// # Errors
    /// `x` not a whole number of rows.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<f64>> {
        let w = 3 * self.dof;
        let rows = crate::samples::input_rows(x, self.dof)?;
        let mut out = vec![0.0; rows * self.outputs];
        let mut ws = self.workspace();
        for r in 0..rows {
            let (a, b) = (r * self.outputs, (r + 1) * self.outputs);
            self.predict_into(&mut ws, &x[r * w..(r + 1) * w], &mut out[a..b])?;
        }
        Ok(out)
    }
}
