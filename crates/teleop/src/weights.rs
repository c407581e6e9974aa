//! The weights store of `neuromotor serve`: the networks' weights saved under a name in the
//! data folder (`DIR/weights/NAME.json`, versioned, naming the arm) and loaded back, every field
//! checked against the session that loads them.

use std::path::{Path, PathBuf};

use serde_json::json;

use crate::error::{config, Result, TeleopError};
use crate::session::{Input, Session};

/// The `format` of a weights file.
pub const WEIGHTS_FORMAT: &str = "neuromotor-teleop-weights";

/// A weights file's name, checked where it enters: 1–64 of `A–Z a–z 0–9 _ -` (no path).
#[derive(Debug, Clone, PartialEq, Eq, serde::Deserialize)]
#[serde(try_from = "String")]
pub struct WeightsName(String);

impl TryFrom<String> for WeightsName {
    type Error = TeleopError;
    fn try_from(name: String) -> Result<Self> {
        if name.is_empty()
            || name.len() > 64
            || !name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
        {
            return Err(config(
                "name",
                format!("'{name}' must be 1 to 64 letters, digits, '_' or '-'"),
            ));
        }
        Ok(WeightsName(name))
    }
}

impl WeightsName {
    /// The name.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

/// The folder the weights live in.
#[derive(Debug, Clone)]
pub struct WeightsStore {
    dir: PathBuf,
}

impl WeightsStore {
    /// The store in `data_dir/weights/` (created).
    ///
    /// # Errors
    /// The folder cannot be made.
    pub fn new(data_dir: &Path) -> Result<Self> {
        let dir = data_dir.join("weights");
        std::fs::create_dir_all(&dir)
            .map_err(|e| TeleopError::Io { path: dir.display().to_string(), source: e })?;
        Ok(WeightsStore { dir })
    }

    fn path(&self, name: &WeightsName) -> PathBuf {
        self.dir.join(format!("{}.json", name.as_str()))
    }

    /// Saves the session's weights under `name`; returns the file written.
    ///
    /// # Errors
    /// The write.
    pub fn save(&self, name: &WeightsName, s: &Session) -> Result<PathBuf> {
        let path = self.path(name);
        let body = json!({
            "format": WEIGHTS_FORMAT,
            "version": 1,
            "arm": s.arm().source_name(),
            "weights": s.controller().weights(),
        });
        neuromotor_robot::write_atomic(&path, body.to_string().as_bytes())
            .map_err(|e| TeleopError::Io { path: path.display().to_string(), source: e.into() })?;
        Ok(path)
    }

    /// Reads the weights saved under `name`, checked against `s`.
    ///
    /// # Errors
    /// As [`read_weights`].
    pub fn load(&self, name: &WeightsName, s: &Session) -> Result<Vec<Vec<f64>>> {
        read_weights(&self.path(name), s)
    }

    /// The names saved so far, sorted.
    pub fn names(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(&self.dir)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .filter_map(|e| {
                        e.file_name()
                            .to_str()
                            .and_then(|n| n.strip_suffix(".json"))
                            .map(String::from)
                    })
                    .filter(|n| WeightsName::try_from(n.clone()).is_ok())
                    .collect()
            })
            .unwrap_or_default();
        names.sort();
        names
    }
}

/// Reads a weights file written by the page's "save": its format, version, arm and sizes
/// checked, the message naming the file and field.
///
/// # Errors
/// [`TeleopError::Parse`] naming the file and field.
pub fn read_weights(path: &Path, s: &Session) -> Result<Vec<Vec<f64>>> {
    let file = path.display().to_string();
    let bad = |message: String| TeleopError::Parse { file: file.clone(), message };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    if v.get("format").and_then(|f| f.as_str()) != Some(WEIGHTS_FORMAT) {
        return Err(bad(format!("field 'format': expected \"{WEIGHTS_FORMAT}\"")));
    }
    if v.get("version").and_then(|f| f.as_u64()) != Some(1) {
        return Err(bad("field 'version': this build reads 1".into()));
    }
    let arm = v.get("arm").and_then(|a| a.as_str()).unwrap_or("");
    if arm != s.arm().source_name() {
        return Err(bad(format!(
            "field 'arm': weights of '{arm}', but this session drives '{}'",
            s.arm().source_name()
        )));
    }
    let w: Vec<Vec<f64>> = serde_json::from_value(v.get("weights").cloned().unwrap_or_default())
        .map_err(|e| bad(format!("field 'weights': {e}")))?;
    s.check(&Input::Weights { weights: w.clone() }).map_err(|e| bad(e.to_string()))?;
    Ok(w)
}
