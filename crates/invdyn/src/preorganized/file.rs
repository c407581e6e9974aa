//! The model file: a preorganized model as JSON, checked (sizes, finite parameters) before use.

use serde::Deserialize;

use super::{Known, Preorganized, Residual};
use crate::error::InvdynError;
use crate::FitReport;

/// The network and its parameters, stored in model files as the network's own JSON.
pub(super) mod network_json {
    use neuromotor_nn::Network;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub(in crate::preorganized) fn serialize<S: Serializer>(
        net: &Network,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        let text = net.to_json().map_err(serde::ser::Error::custom)?;
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(serde::ser::Error::custom)?;
        v.serialize(s)
    }

    pub(in crate::preorganized) fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Network, D::Error> {
        let v = serde_json::Value::deserialize(d)?;
        Network::from_json(&v.to_string(), "<model>", &[]).map_err(serde::de::Error::custom)
    }
}

/// A model file's contents, checked before use.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PreorganizedFile {
    dof: usize,
    outputs: usize,
    known: Option<Known>,
    residual: Option<Residual>,
    report: FitReport,
}

impl TryFrom<PreorganizedFile> for Preorganized {
    type Error = InvdynError;
    fn try_from(f: PreorganizedFile) -> Result<Self, InvdynError> {
        let bad = |message: String| InvdynError::InvalidModel { kind: "preorganized", message };
        if f.dof == 0 || f.outputs == 0 || (f.known.is_none() && f.residual.is_none()) {
            return Err(bad("no joints, no outputs, or no parts".into()));
        }
        if let Some(k) = &f.known {
            if k.layer.dof() != f.dof || k.layer.outputs() != f.outputs {
                return Err(bad("the known layer has other sizes".into()));
            }
            if k.theta.len() != k.layer.n_params() || k.theta.iter().any(|v| !v.is_finite()) {
                return Err(bad(format!(
                    "{} known parameters, the layer needs {} finite ones",
                    k.theta.len(),
                    k.layer.n_params()
                )));
            }
        }
        if let Some(r) = &f.residual {
            let din = 3 * f.dof;
            let ok = r.network.n_inputs() == din
                && r.network.n_outputs() == f.outputs
                && r.x_mean.len() == din
                && r.x_scale.len() == din
                && r.y_scale.len() == f.outputs
                && r.x_mean.iter().chain(&r.x_scale).chain(&r.y_scale).all(|v| v.is_finite())
                && r.x_scale.iter().all(|v| *v != 0.0);
            if !ok {
                return Err(bad("the residual network has other sizes".into()));
            }
        }
        Ok(Preorganized {
            dof: f.dof,
            outputs: f.outputs,
            known: f.known,
            residual: f.residual,
            report: f.report,
        })
    }
}
