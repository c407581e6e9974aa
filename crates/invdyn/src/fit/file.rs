//! The model file of `neuromotor fit`: the fitted model and everything `predict` needs to read
//! a log as `fit` read its own (the columns, the derivative filter, the training range).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{InvdynError, Result};
use crate::log::ReadOptions;
use crate::{Model, Samples, TrainingRange};

/// The `format` field of every model file.
pub const FORMAT: &str = "neuromotor-inverse-dynamics";
/// The version this build reads and writes.
pub const VERSION: u32 = 4;

/// A model file: the model, and everything `predict` needs to read a log as `fit` read its
/// own. Read with [`ModelFile::read`], which checks its kind, version and every size field.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    format: String,
    version: u32,
    dof: usize,
    outputs: usize,
    method: String,
    /// The joints of the inputs by name, in input order (the arm's, or a log's `q_<joint>`
    /// columns), when known: a controller maps its arm's joints to the model's by them.
    #[serde(default)]
    joints: Option<Vec<String>>,
    /// How the log was read: column names, derivative filter, dt, trajectory column.
    read: ReadOptions,
    /// The training inputs' range, for extrapolation warnings.
    range: TrainingRange,
    model: Model,
}

fn bad(file: &Path, message: impl Into<String>) -> InvdynError {
    InvdynError::ModelFile { file: file.to_path_buf(), message: message.into() }
}

impl ModelFile {
    /// A model file of `model`, fitted by `method` on a log read with `read` (targets are not
    /// required of the logs it will predict), its training inputs' range `range`.
    ///
    /// # Errors
    /// The range is for other joints than the model.
    pub fn new(
        method: &str,
        model: Model,
        read: &ReadOptions,
        range: TrainingRange,
    ) -> Result<Self> {
        let f = ModelFile {
            format: FORMAT.into(),
            version: VERSION,
            dof: model.dof(),
            outputs: model.outputs(),
            method: method.into(),
            joints: None,
            read: ReadOptions { need_targets: false, ..read.clone() },
            range,
            model,
        };
        f.check(|message| InvdynError::Mismatch { what: "model file", message })?;
        Ok(f)
    }

    /// Names the joints of the inputs (input order).
    ///
    /// # Errors
    /// Not one distinct, non-empty name per joint.
    pub fn with_joints(mut self, joints: Option<Vec<String>>) -> Result<Self> {
        self.joints = joints;
        self.check(|message| InvdynError::Mismatch { what: "model file", message })?;
        Ok(self)
    }

    /// The joints of the inputs by name, in input order, when the file names them.
    pub fn joints(&self) -> Option<&[String]> {
        self.joints.as_deref()
    }

    /// Reads and checks a model file.
    ///
    /// # Errors
    /// [`InvdynError::ModelFile`] naming the file: it cannot be read, is not JSON, not a model
    /// file, of another version, or inconsistent (sizes, the training range).
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text =
            std::fs::read_to_string(path).map_err(|e| bad(path, format!("cannot read: {e}")))?;
        Self::parse(&text, path)
    }

    /// [`ModelFile::read`] of text already read; `path` names it in errors.
    ///
    /// # Errors
    /// As [`ModelFile::read`].
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let head: serde_json::Value =
            serde_json::from_str(text).map_err(|e| bad(path, format!("not JSON: {e}")))?;
        let (format, version) = (
            head.get("format").and_then(|v| v.as_str()).unwrap_or(""),
            head.get("version").and_then(|v| v.as_u64()).unwrap_or(0),
        );
        if format != FORMAT {
            return Err(bad(
                path,
                format!("this is not a model file of `neuromotor fit` (its format is '{format}')"),
            ));
        }
        if version != u64::from(VERSION) {
            return Err(bad(
                path,
                format!(
                    "model file version {version}; this build reads version {VERSION} (fit the log again)"
                ),
            ));
        }
        let f: ModelFile = serde_json::from_value(head)
            .map_err(|e| bad(path, format!("not a valid model file: {e}")))?;
        f.check(|m| bad(path, m))?;
        Ok(f)
    }

    /// Every size field against the model and the range; `bad` makes the error of a message.
    fn check(&self, bad: impl Fn(String) -> InvdynError) -> Result<()> {
        if self.dof == 0 || self.outputs == 0 {
            return Err(bad(format!(
                "dof {} and outputs {} must both be ≥ 1",
                self.dof, self.outputs
            )));
        }
        if self.model.dof() != self.dof || self.model.outputs() != self.outputs {
            return Err(bad(format!(
                "the file says {} joints and {} outputs, its model has {} and {}",
                self.dof,
                self.outputs,
                self.model.dof(),
                self.model.outputs()
            )));
        }
        if let Some(j) = &self.joints {
            let mut seen = std::collections::HashSet::new();
            if j.len() != self.dof || j.iter().any(|n| n.is_empty() || !seen.insert(n)) {
                return Err(bad(format!(
                    "joints must be {} distinct names, one per joint (got {})",
                    self.dof,
                    j.join(", ")
                )));
            }
        }
        self.range.validate().map_err(|e| bad(e.to_string()))?;
        if self.range.dof() != self.dof {
            return Err(bad(format!(
                "the training range is for {} joints, not {}",
                self.range.dof(),
                self.dof
            )));
        }
        Ok(())
    }

    /// The file's JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a model file serialises (its numbers are finite)")
    }

    /// Joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Outputs (torques) per row.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// The method that made it (`rigid-body`, `gp`, …).
    pub fn method(&self) -> &str {
        &self.method
    }

    /// How the training log was read (what `predict` reads a log with by default).
    pub fn read_options(&self) -> &ReadOptions {
        &self.read
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Torques for rows of `[q, q̇, q̈]` (3 · dof values a row), `outputs` values a row.
    ///
    /// # Errors
    /// Not a whole number of rows, or a non-finite prediction.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<f64>> {
        let row = 3 * self.dof;
        if x.len() % row != 0 {
            return Err(InvdynError::Mismatch {
                what: "inputs",
                message: format!(
                    "{} values is not a whole number of rows of {row} (q, q̇, q̈ of {} joints)",
                    x.len(),
                    self.dof
                ),
            });
        }
        let pred = self.model.predict(x)?;
        if pred.len() != x.len() / row * self.outputs || pred.iter().any(|v| !v.is_finite()) {
            return Err(InvdynError::Numerical {
                what: "predict",
                message: "the model gave a non-finite or misshapen prediction".into(),
            });
        }
        Ok(pred)
    }

    /// Where rows of `[q, q̇, q̈]` leave the training range, described (`None` when inside).
    pub fn extrapolation(&self, x: &[f64]) -> Option<String> {
        let e = self.range.check(x);
        e.any().then(|| e.describe(self.dof))
    }

    /// `model` in a model file as `fit` writes it (the default reading, a training range over
    /// smooth made-up inputs): the seeds of the model-file fuzz target and its tests.
    pub fn example(model: Model) -> Option<Self> {
        let (dof, outputs) = (model.dof(), model.outputs());
        let x: Vec<f64> = (0..20 * 3 * dof).map(|i| (i as f64 * 0.37).sin()).collect();
        let range =
            TrainingRange::of(&Samples { dof, outputs, x, y: vec![0.0; 20 * outputs] }).ok()?;
        ModelFile::new("seed", model, &ReadOptions::default(), range).ok()
    }
}

/// The path of a model file's companion `EXT` (`model.comparison.csv` beside `model.json`).
pub fn companion(out: &Path, ext: &str) -> PathBuf {
    out.with_extension(ext)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Linear;

    fn linear_file() -> ModelFile {
        let (dof, outputs) = (2, 2);
        let x: Vec<f64> = (0..60 * 3 * dof).map(|i| (i as f64 * 0.71).sin()).collect();
        let y: Vec<f64> = (0..60 * outputs).map(|i| (i as f64 * 0.3).cos()).collect();
        let s = Samples { dof, outputs, x, y };
        let m = Linear::fit(crate::Baseline::Linear, &s, None).unwrap();
        ModelFile::example(Model::Linear(Box::new(m))).unwrap()
    }

    #[test]
    fn a_model_file_reads_back_and_every_size_field_is_checked() {
        let f = linear_file();
        let text = f.to_json();
        let back = ModelFile::parse(&text, Path::new("m.json")).unwrap();
        let x = vec![0.1; 3 * f.dof()];
        assert_eq!(back.predict(&x).unwrap(), f.predict(&x).unwrap());
        for (from, to, want) in [
            ("\"dof\":2", "\"dof\":3", "the file says 3 joints"),
            ("\"outputs\":2", "\"outputs\":0", "must both be ≥ 1"),
            ("\"version\":4", "\"version\":2", "version 2"),
            ("\"joints\":null", "\"joints\":[\"a\",\"a\"]", "2 distinct names"),
            ("neuromotor-inverse-dynamics", "something-else", "not a model file"),
        ] {
            assert!(text.contains(from), "{from}");
            let e = ModelFile::parse(&text.replacen(from, to, 1), Path::new("m.json")).unwrap_err();
            let msg = e.to_string();
            assert!(msg.starts_with("m.json: ") && msg.contains(want), "{msg}");
        }
        let e = f.predict(&[0.0; 5]).unwrap_err().to_string();
        assert!(e.contains("not a whole number of rows of 6"), "{e}");
    }
}
