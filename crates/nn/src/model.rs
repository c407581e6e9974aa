//! Saving and loading a network with its parameters: versioned JSON, written atomically.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{NnError, Result};
use crate::function::UserFunction;
use crate::network::{Init, Network};
use crate::spec::{NetworkSpec, SPEC_VERSION};

/// Format tag of a model file.
pub const MODEL_FORMAT: &str = "neuromotor-network";

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    format: String,
    version: u32,
    spec: NetworkSpec,
    params: Vec<f64>,
    #[serde(default)]
    frozen: Vec<usize>,
}

impl Network {
    /// The network and its parameters as JSON (refuses non-finite parameters).
    pub fn to_json(&self) -> Result<String> {
        if let Some(i) = self.params().iter().position(|p| !p.is_finite()) {
            return Err(NnError::Spec {
                field: format!("params[{i}]"),
                message: "is not finite; refusing to save".into(),
            });
        }
        let frozen = self.extra_frozen();
        let file = ModelFile {
            format: MODEL_FORMAT.into(),
            version: SPEC_VERSION,
            spec: self.spec().clone(),
            params: self.params().to_vec(),
            frozen,
        };
        serde_json::to_string_pretty(&file)
            .map_err(|e| NnError::Parse { file: "<network>".into(), message: e.to_string() })
    }

    /// Parses [`Network::to_json`]'s output; `file` names the source in errors.
    pub fn from_json(text: &str, file: &str, functions: &[UserFunction]) -> Result<Network> {
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| NnError::Parse { file: file.into(), message: e.to_string() })?;
        match value.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v > SPEC_VERSION as u64 => {
                return Err(NnError::Version {
                    file: file.into(),
                    found: v as u32,
                    supported: SPEC_VERSION,
                })
            }
            Some(_) => {}
            None => {
                return Err(NnError::Parse {
                    file: file.into(),
                    message: "missing field `version`".into(),
                })
            }
        }
        let m: ModelFile = serde_json::from_str(text)
            .map_err(|e| NnError::Parse { file: file.into(), message: e.to_string() })?;
        if m.format != MODEL_FORMAT {
            return Err(NnError::Parse {
                file: file.into(),
                message: format!("field `format` is '{}', not '{MODEL_FORMAT}'", m.format),
            });
        }
        let mut net = Network::with_functions(&m.spec, functions, Init::Uniform { limit: 0.0 }, 0)
            .map_err(|e| match e {
                NnError::Spec { field, message } => {
                    NnError::Spec { field: format!("{file}: spec.{field}"), message }
                }
                other => other,
            })?;
        if m.params.len() != net.params().len() {
            return Err(NnError::Spec {
                field: format!("{file}: params"),
                message: format!(
                    "has {} values; the spec has {} parameters",
                    m.params.len(),
                    net.params().len()
                ),
            });
        }
        if let Some(i) = m.params.iter().position(|p| !p.is_finite()) {
            return Err(NnError::Spec {
                field: format!("{file}: params[{i}]"),
                message: "is not finite".into(),
            });
        }
        net.params_mut().copy_from_slice(&m.params);
        for &i in &m.frozen {
            if i >= m.params.len() {
                return Err(NnError::Spec {
                    field: format!("{file}: frozen"),
                    message: format!("index {i} is out of range"),
                });
            }
            net.set_trainable(i..i + 1, false)?;
        }
        Ok(net)
    }

    /// Writes the network to `path` atomically.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let text = self.to_json()?;
        neuromotor_files::write_atomic(path, text.as_bytes())
            .map_err(|e| NnError::Io { path: path.to_path_buf(), cause: e.into() })
    }

    /// Reads a network saved by [`Network::save`].
    pub fn load(path: impl AsRef<Path>, functions: &[UserFunction]) -> Result<Network> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|cause| NnError::Io { path: path.to_path_buf(), cause })?;
        Network::from_json(&text, &path.display().to_string(), functions)
    }
}
