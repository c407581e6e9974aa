//! Which columns of a log hold q, q̇, q̈ and τ: by prefix (`q1, q2, …`) or by name.

use std::path::Path;

use super::{log_error, syntax};
use crate::error::{InvdynError, Result};

/// Which header names hold q, q̇, q̈ and τ.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColumnMap {
    /// Joint positions.
    pub q: Selector,
    /// Joint velocities.
    pub qd: Selector,
    /// Joint accelerations.
    pub qdd: Selector,
    /// Targets (torques, or any outputs).
    pub tau: Selector,
}

/// How one group of columns is named.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Selector {
    /// `PREFIX` followed by a number (`q1`, `q2`, …), in numeric order.
    Prefix(String),
    /// These names, in this order.
    Names(Vec<String>),
}

impl Default for ColumnMap {
    /// `q1…`, `qd1…`, `qdd1…`, `tau1…`.
    fn default() -> Self {
        ColumnMap {
            q: Selector::Prefix("q".into()),
            qd: Selector::Prefix("qd".into()),
            qdd: Selector::Prefix("qdd".into()),
            tau: Selector::Prefix("tau".into()),
        }
    }
}

impl std::str::FromStr for ColumnMap {
    type Err = InvdynError;

    /// Parses `ROLE=SPEC;ROLE=SPEC…` with roles `q`, `qd`, `qdd`, `tau` and each `SPEC` either
    /// `PREFIX*` (the prefix followed by a number) or names separated by `,`
    /// (e.g. `q=pos*;qd=vel*;tau=effort_a,effort_b`). Roles not given keep their defaults.
    ///
    /// # Errors
    /// An unknown role or an empty spec.
    fn from_str(s: &str) -> Result<Self> {
        let mut m = ColumnMap::default();
        for part in s.split(';').map(str::trim).filter(|p| !p.is_empty()) {
            let (role, spec) = part.split_once('=').ok_or_else(|| {
                syntax("--columns", format!("'{part}' is not ROLE=PREFIX* or ROLE=NAME,NAME…"))
            })?;
            let spec = spec.trim();
            if spec.is_empty() || spec == "*" {
                return Err(syntax("--columns", format!("'{part}' names no columns")));
            }
            let sel = match spec.strip_suffix('*') {
                Some(prefix) => Selector::Prefix(prefix.to_string()),
                None => Selector::Names(spec.split(',').map(|v| v.trim().to_string()).collect()),
            };
            match role.trim() {
                "q" => m.q = sel,
                "qd" => m.qd = sel,
                "qdd" => m.qdd = sel,
                "tau" => m.tau = sel,
                other => {
                    return Err(syntax(
                        "--columns",
                        format!("unknown role '{other}' (q, qd, qdd, tau)"),
                    ))
                }
            }
        }
        Ok(m)
    }
}

impl Selector {
    /// Column indices in `header`, or an error naming the missing ones.
    pub(super) fn find(&self, header: &[String], path: &Path) -> Result<Vec<usize>> {
        match self {
            Selector::Prefix(p) => {
                let mut v: Vec<(usize, usize)> = header
                    .iter()
                    .enumerate()
                    .filter_map(|(c, h)| {
                        h.strip_prefix(p.as_str())
                            .filter(|rest| {
                                !rest.is_empty() && rest.bytes().all(|b| b.is_ascii_digit())
                            })
                            .and_then(|rest| rest.parse::<usize>().ok())
                            .map(|k| (k, c))
                    })
                    .collect();
                v.sort();
                Ok(v.into_iter().map(|x| x.1).collect())
            }
            Selector::Names(names) => names
                .iter()
                .map(|n| {
                    header.iter().position(|h| h == n).ok_or_else(|| {
                        log_error(
                            path,
                            1,
                            format!("no column named '{n}' (the header has {})", header.join(",")),
                        )
                    })
                })
                .collect(),
        }
    }

    pub(super) fn describe(&self) -> String {
        match self {
            Selector::Prefix(p) => format!("{p}1, {p}2, …"),
            Selector::Names(n) => n.join(","),
        }
    }
}
