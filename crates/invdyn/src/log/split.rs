//! Holding out part of a log: contiguous blocks or whole trajectories, never random rows
//! (neighbouring rows of a log are near-copies, so random rows would leak).

use super::{syntax, Log};
use crate::error::{InvdynError, Result};

/// How to hold out part of a log.
#[derive(Debug, Clone, PartialEq)]
pub enum Split {
    /// The first `train` fraction of rows trains; the rest is held out.
    Blocks {
        /// Fraction of rows (0, 1) that trains.
        train: f64,
    },
    /// Whole trajectories by the named column; the last `held_out` fraction of them (in order
    /// of first appearance) is held out.
    Trajectories {
        /// The trajectory column.
        column: String,
        /// Fraction of trajectories held out.
        held_out: f64,
    },
}

impl std::str::FromStr for Split {
    type Err = InvdynError;

    /// Parses `blocks:FRACTION` or `trajectory-column:NAME`.
    ///
    /// # Errors
    /// Anything else, or a fraction outside (0, 1).
    fn from_str(s: &str) -> Result<Self> {
        match s.split_once(':') {
            Some(("blocks", f)) => {
                let v =
                    f.parse::<f64>().ok().filter(|v| *v > 0.0 && *v < 1.0).ok_or_else(|| {
                        syntax(
                            "--split",
                            format!("blocks:FRACTION needs 0 < FRACTION < 1, got '{f}'"),
                        )
                    })?;
                Ok(Split::Blocks { train: v })
            }
            Some(("trajectory-column", name)) if !name.is_empty() => {
                Ok(Split::Trajectories { column: name.to_string(), held_out: 0.3 })
            }
            _ => Err(syntax(
                "--split",
                format!("must be blocks:FRACTION or trajectory-column:NAME, got '{s}'"),
            )),
        }
    }
}

impl Split {
    /// The trajectory column, if any.
    pub fn column(&self) -> Option<&str> {
        match self {
            Split::Trajectories { column, .. } => Some(column),
            Split::Blocks { .. } => None,
        }
    }

    /// `(training rows, held-out rows)` of a log.
    ///
    /// # Errors
    /// A single trajectory, or a split that leaves either part empty.
    pub fn rows(&self, log: &Log) -> Result<(Vec<usize>, Vec<usize>)> {
        let rows = log.samples.len();
        match (self, &log.groups) {
            (Split::Trajectories { held_out, .. }, Some(g)) => {
                let order = group_order(g);
                if order.len() < 2 {
                    return Err(InvdynError::TooFewRows {
                        rows,
                        needed: "the trajectory column has one value; nothing to hold out".into(),
                    });
                }
                let cut = ((order.len() as f64 * (1.0 - held_out)).round() as usize)
                    .clamp(1, order.len() - 1);
                let held: std::collections::HashSet<&str> =
                    order[cut..].iter().map(|s| s.as_str()).collect();
                Ok((0..rows).partition(|&r| !held.contains(g[r].as_str())))
            }
            (Split::Blocks { train }, _) => {
                let cut = ((rows as f64 * train).round() as usize).clamp(1, rows - 1);
                Ok(((0..cut).collect(), (cut..rows).collect()))
            }
            (Split::Trajectories { column, .. }, None) => Err(InvdynError::Mismatch {
                what: "split",
                message: format!("the log was read without its trajectory column '{column}'"),
            }),
        }
    }
}

/// Distinct values in order of first appearance.
pub fn group_order(g: &[String]) -> Vec<String> {
    let mut seen = std::collections::HashSet::new();
    g.iter().filter(|v| seen.insert(v.as_str())).cloned().collect()
}

/// Splits training rows into (gradient rows, validation rows) for early stopping: the last
/// `fraction` of the trajectories when `groups` are given (at least one), else the last
/// contiguous `fraction` of the rows.
pub fn validation_rows(
    rows: &[usize],
    groups: Option<&[String]>,
    fraction: f64,
) -> (Vec<usize>, Vec<usize>) {
    match groups {
        Some(g) => {
            let sub: Vec<String> = rows.iter().map(|&r| g[r].clone()).collect();
            let order = group_order(&sub);
            if order.len() < 2 {
                return (rows.to_vec(), vec![]);
            }
            let cut = ((order.len() as f64 * (1.0 - fraction)).round() as usize)
                .clamp(1, order.len() - 1);
            let val: std::collections::HashSet<&str> =
                order[cut..].iter().map(|s| s.as_str()).collect();
            rows.iter().partition(|&&r| !val.contains(g[r].as_str()))
        }
        None => {
            let cut = ((rows.len() as f64 * (1.0 - fraction)).round() as usize)
                .clamp(1, rows.len().saturating_sub(1).max(1));
            (rows[..cut].to_vec(), rows[cut..].to_vec())
        }
    }
}

/// Forward-chaining folds of training rows (scikit-learn's `TimeSeriesSplit` with a gap):
/// the last `fraction` of the rows (or of the trajectories, when `groups` are given) split
/// into `folds` consecutive validation blocks, each fold fitting on every row before its
/// block less the `gap` rows just before it (no gap between whole trajectories). Earliest
/// fold first; a fold whose fitting rows would be empty is left out.
pub fn forward_folds(
    rows: &[usize],
    groups: Option<&[String]>,
    fraction: f64,
    folds: usize,
    gap: usize,
) -> Vec<(Vec<usize>, Vec<usize>)> {
    let folds = folds.max(1);
    match groups {
        Some(g) => {
            let sub: Vec<String> = rows.iter().map(|&r| g[r].clone()).collect();
            let order = group_order(&sub);
            if order.len() < 2 {
                return vec![];
            }
            let val = ((order.len() as f64 * fraction).round() as usize).clamp(1, order.len() - 1);
            let folds = folds.min(val);
            let start = order.len() - val;
            (0..folds)
                .map(|k| {
                    let (a, b) = (start + k * val / folds, start + (k + 1) * val / folds);
                    let block: std::collections::HashSet<&str> =
                        order[a..b].iter().map(String::as_str).collect();
                    let before: std::collections::HashSet<&str> =
                        order[..a].iter().map(String::as_str).collect();
                    let fit = rows.iter().copied().filter(|&r| before.contains(g[r].as_str()));
                    let v = rows.iter().copied().filter(|&r| block.contains(g[r].as_str()));
                    (fit.collect(), v.collect())
                })
                .filter(|(f, v): &(Vec<usize>, Vec<usize>)| !f.is_empty() && !v.is_empty())
                .collect()
        }
        None => {
            let n = rows.len();
            let val = ((n as f64 * fraction).round() as usize).clamp(1, n.saturating_sub(1).max(1));
            let folds = folds.min(val);
            let start = n - val;
            (0..folds)
                .map(|k| {
                    let (a, b) = (start + k * val / folds, start + (k + 1) * val / folds);
                    (rows[..a.saturating_sub(gap)].to_vec(), rows[a..b].to_vec())
                })
                .filter(|(f, v)| !f.is_empty() && !v.is_empty())
                .collect()
        }
    }
}
