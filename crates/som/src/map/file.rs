//! Map files: a map as versioned JSON, written atomically, checked when read.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::Som;
use crate::error::{config, InvalidMap, Result, SomError};
use crate::lattice::Lattice;

/// Version of the map file format.
pub const MAP_VERSION: u32 = 1;

/// Format tag of a map file.
pub const MAP_FORMAT: &str = "neuromotor-som";

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MapFile {
    format: String,
    version: u32,
    map: Som,
}

impl Som {
    /// The map as JSON.
    pub fn to_json(&self) -> Result<String> {
        if let Some(i) = self.weights.iter().position(|w| !w.is_finite()) {
            return Err(config(format!("weights[{i}]"), "is not finite; refusing to save"));
        }
        let f = MapFile { format: MAP_FORMAT.into(), version: MAP_VERSION, map: self.clone() };
        serde_json::to_string(&f)
            .map_err(|e| SomError::Parse { file: "<map>".into(), message: e.to_string() })
    }

    /// Parses [`Som::to_json`]'s output; `file` names the source in errors.
    pub fn from_json(text: &str, file: &str) -> Result<Som> {
        let parse =
            |e: serde_json::Error| SomError::Parse { file: file.into(), message: e.to_string() };
        let v: serde_json::Value = serde_json::from_str(text).map_err(parse)?;
        if let Some(format) = v.get("format").and_then(|f| f.as_str()) {
            if format != MAP_FORMAT {
                return Err(SomError::Parse {
                    file: file.into(),
                    message: format!("this is not a map file (its format is '{format}')"),
                });
            }
        }
        match v.get("version").and_then(|v| v.as_u64()) {
            Some(found) if found > MAP_VERSION as u64 => {
                return Err(SomError::Version {
                    file: file.into(),
                    found: found as u32,
                    supported: MAP_VERSION,
                })
            }
            Some(_) => {}
            None => {
                return Err(SomError::Parse {
                    file: file.into(),
                    message: "missing field `version`".into(),
                })
            }
        }
        let f: MapFile = serde_json::from_str(text).map_err(parse)?;
        if f.format != MAP_FORMAT {
            return Err(SomError::Parse {
                file: file.into(),
                message: format!("field `format` is '{}', not '{MAP_FORMAT}'", f.format),
            });
        }
        let m = f.map;
        m.validate().map_err(|e| SomError::Parse { file: file.into(), message: e.to_string() })?;
        Ok(m)
    }

    /// Re-checks what deserialisation cannot (the lattice, the sizes, finite weights); the
    /// message names the field under `map.`. For maps read inside other files.
    pub fn validate(&self) -> std::result::Result<(), InvalidMap> {
        let n = self.lattice.len();
        Lattice::new(self.lattice.dims(), self.lattice.kind(), self.lattice.is_toroidal())
            .map_err(|e| InvalidMap::new("map.lattice", e.to_string()))?;
        if self.weights.len() != n * self.dim
            || self.matching.len() != self.dim
            || self.learning.len() != self.dim
        {
            return Err(InvalidMap::new(
                "map.weights",
                format!(
                    "{} values; {} neurons × {} components need {}",
                    self.weights.len(),
                    n,
                    self.dim,
                    n * self.dim
                ),
            ));
        }
        if let Some(i) = self.weights.iter().position(|w| !w.is_finite()) {
            return Err(InvalidMap::new(format!("map.weights[{i}]"), "not finite"));
        }
        Ok(())
    }

    /// Saves atomically ([`neuromotor_robot::write_atomic`]).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let text = self.to_json()?;
        neuromotor_robot::write_atomic(path, text.as_bytes())
            .map_err(|e| SomError::Io { path: path.to_path_buf(), cause: e.into() })
    }

    /// Loads a map saved by [`Som::save`].
    pub fn load(path: impl AsRef<Path>) -> Result<Som> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|cause| SomError::Io { path: path.to_path_buf(), cause })?;
        Som::from_json(&text, &path.display().to_string())
    }
}
