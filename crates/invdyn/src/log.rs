//! The user's logs: CSV files with a header, columns found by name, missing derivatives
//! derived by a named filter, and held-out parts that are contiguous blocks or whole
//! trajectories (neighbouring rows of a log are near-copies, so random rows would leak).

use std::path::Path;

use nalgebra::{DMatrix, DVector};

use crate::error::{InvdynError, Result};
use crate::Samples;

fn log_error(file: &Path, line: u64, message: String) -> InvdynError {
    InvdynError::Log { file: file.to_path_buf(), line, message }
}

fn syntax(what: &'static str, message: String) -> InvdynError {
    InvdynError::Syntax { what, message }
}

/// Which header names hold q, q̇, q̈ and τ.
#[derive(Debug, Clone, PartialEq, Eq)]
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
#[derive(Debug, Clone, PartialEq, Eq)]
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
    fn find(&self, header: &[String], path: &Path) -> Result<Vec<usize>> {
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

    fn describe(&self) -> String {
        match self {
            Selector::Prefix(p) => format!("{p}1, {p}2, …"),
            Selector::Names(n) => n.join(","),
        }
    }
}

/// A filter that derives a time derivative from samples at a fixed step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Derivative {
    /// Central differences (one-sided at the ends of a trajectory); applied twice for q̈
    /// from q.
    Central,
    /// Savitzky–Golay: a least-squares polynomial of `order` over `window` (odd) samples,
    /// differentiated at each sample (the window shifts inward at the ends).
    SavitzkyGolay {
        /// Samples per window (odd, > order).
        window: usize,
        /// Polynomial order (≥ 2 for q̈ from q).
        order: usize,
    },
}

impl std::str::FromStr for Derivative {
    type Err = InvdynError;

    /// Parses `central` or `savgol:WINDOW:ORDER` (`savgol:WINDOW` has order 3).
    ///
    /// # Errors
    /// Anything else, an even window, or an order the window cannot hold.
    fn from_str(s: &str) -> Result<Self> {
        let bad = || {
            syntax(
                "--filter",
                format!("'{s}' is not 'central' or 'savgol:WINDOW[:ORDER]' (odd WINDOW > ORDER)"),
            )
        };
        if s == "central" {
            return Ok(Derivative::Central);
        }
        let rest = s.strip_prefix("savgol:").ok_or_else(bad)?;
        let mut it = rest.split(':');
        let window: usize = it.next().and_then(|v| v.parse().ok()).ok_or_else(bad)?;
        let order: usize = match it.next() {
            Some(v) => v.parse().map_err(|_| bad())?,
            None => 3,
        };
        if it.next().is_some() || window % 2 == 0 || window <= order || order < 1 {
            return Err(bad());
        }
        Ok(Derivative::SavitzkyGolay { window, order })
    }
}

impl Derivative {
    /// The `k`-th derivative (1 or 2) of `v` sampled at step `dt`, into `out`.
    fn apply(self, v: &[f64], dt: f64, k: usize, out: &mut [f64]) {
        let n = v.len();
        match self {
            Derivative::Central => {
                if k == 2 {
                    let mut d1 = vec![0.0; n];
                    self.apply(v, dt, 1, &mut d1);
                    self.apply(&d1, dt, 1, out);
                    return;
                }
                for i in 0..n {
                    let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                    out[i] = if b > a { (v[b] - v[a]) / ((b - a) as f64 * dt) } else { 0.0 };
                }
            }
            Derivative::SavitzkyGolay { window, order } => {
                if n < window || order < k {
                    // Too short a trajectory for the window: fall back to central differences.
                    Derivative::Central.apply(v, dt, k, out);
                    return;
                }
                let half = window / 2;
                // Least-squares polynomial over the window: coefficients c = pinv(V) v; the
                // k-th derivative at offset t is Σ_j c_j j!/(j−k)! t^(j−k) / dt^k.
                let vm = DMatrix::from_fn(window, order + 1, |r, c| {
                    (r as f64 - half as f64).powi(c as i32)
                });
                let pinv = (vm.transpose() * &vm)
                    .try_inverse()
                    .map(|inv| inv * vm.transpose())
                    .expect("a Vandermonde matrix of distinct points has full rank");
                for i in 0..n {
                    let start = i.saturating_sub(half).min(n - window);
                    let t = i as f64 - (start + half) as f64;
                    let seg = DVector::from_column_slice(&v[start..start + window]);
                    let c = &pinv * seg;
                    let mut d = 0.0;
                    for j in k..=order {
                        let fall: f64 = ((j - k + 1)..=j).map(|x| x as f64).product();
                        d += c[j] * fall * t.powi((j - k) as i32);
                    }
                    out[i] = d / dt.powi(k as i32);
                }
            }
        }
    }
}

/// How to read a log.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadOptions {
    /// Column names.
    pub columns: ColumnMap,
    /// Sample step, s: needed when q̇ or q̈ columns are absent.
    pub dt: Option<f64>,
    /// The filter deriving missing q̇ (from q) and q̈ (from q̇, or from q with `from_q`).
    pub derivative: Derivative,
    /// Derive q̈ from q even when q̇ columns exist.
    pub qdd_from_q: bool,
    /// A column naming each row's trajectory (derivatives never cross trajectories).
    pub group: Option<String>,
    /// Whether target columns are required (fitting) or ignored (prediction).
    pub need_targets: bool,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            columns: ColumnMap::default(),
            dt: None,
            derivative: Derivative::Central,
            qdd_from_q: false,
            group: None,
            need_targets: true,
        }
    }
}

/// A log read into samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Log {
    /// The samples (targets empty when not required and absent).
    pub samples: Samples,
    /// Each row's trajectory, when a group column was named.
    pub groups: Option<Vec<String>>,
    /// What was derived, e.g. `qdd from qd (central)`.
    pub derived: Vec<String>,
}

/// Reads a CSV log with a header.
///
/// # Errors
/// A missing file, missing or mismatched columns, a row of the wrong width, a non-numeric or
/// non-finite cell (naming file, line and column), derivatives without `dt`, too few rows.
pub fn read_csv(path: &Path, opts: &ReadOptions) -> Result<Log> {
    let handle =
        std::fs::File::open(path).map_err(|e| log_error(path, 0, format!("cannot open: {e}")))?;
    let mut rdr = csv::ReaderBuilder::new().trim(csv::Trim::All).flexible(true).from_reader(handle);
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| log_error(path, 1, format!("cannot read the header: {e}")))?
        .iter()
        .map(str::to_string)
        .collect();
    let cm = &opts.columns;
    let q = cm.q.find(&header, path)?;
    let qd = cm.qd.find(&header, path)?;
    let qdd = cm.qdd.find(&header, path)?;
    let tau = if opts.need_targets || matches!(cm.tau, Selector::Names(_)) {
        cm.tau.find(&header, path)?
    } else {
        cm.tau.find(&header, path).unwrap_or_default()
    };
    let n = q.len();
    if n == 0 {
        return Err(log_error(
            path,
            1,
            format!(
                "no joint-position columns ({}) in the header ({})",
                cm.q.describe(),
                header.join(",")
            ),
        ));
    }
    for (what, cols, sel) in [("velocity", &qd, &cm.qd), ("acceleration", &qdd, &cm.qdd)] {
        if !cols.is_empty() && cols.len() != n {
            return Err(log_error(
                path,
                1,
                format!(
                    "{n} position columns but {} {what} columns ({})",
                    cols.len(),
                    sel.describe()
                ),
            ));
        }
    }
    let derive_qd = qd.is_empty();
    let derive_qdd = qdd.is_empty() || opts.qdd_from_q;
    if (derive_qd || derive_qdd) && opts.dt.is_none() {
        let what = if derive_qd { "velocity" } else { "acceleration" };
        return Err(log_error(
            path,
            1,
            format!(
                "no {what} columns ({}); give the sample step (--dt) to derive them \
             with a filter",
                if derive_qd { cm.qd.describe() } else { cm.qdd.describe() }
            ),
        ));
    }
    if let Some(dt) = opts.dt {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(syntax("--dt", format!("must be a positive step in seconds, got {dt}")));
        }
    }
    if opts.need_targets && tau.is_empty() {
        return Err(log_error(
            path,
            1,
            format!("no target columns ({}) in the header", cm.tau.describe()),
        ));
    }
    let gcol = match &opts.group {
        Some(name) => Some(header.iter().position(|h| h == name).ok_or_else(|| {
            log_error(path, 1, format!("no column named '{name}' (the trajectory column)"))
        })?),
        None => None,
    };
    let (mut pos, mut vel, mut acc, mut y, mut groups) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            log_error(path, line, format!("malformed CSV: {e}"))
        })?;
        let line = rec.position().map_or(0, |p| p.line());
        if rec.len() != header.len() {
            return Err(log_error(
                path,
                line,
                format!("{} columns, but the header has {}", rec.len(), header.len()),
            ));
        }
        let num = |c: usize| -> Result<f64> {
            let cell = &rec[c];
            let v: f64 = cell.parse().map_err(|_| {
                log_error(path, line, format!("column '{}': '{cell}' is not a number", header[c]))
            })?;
            if !v.is_finite() {
                return Err(log_error(
                    path,
                    line,
                    format!("column '{}': '{cell}' is not finite", header[c]),
                ));
            }
            Ok(v)
        };
        for &c in &q {
            pos.push(num(c)?);
        }
        for &c in &qd {
            vel.push(num(c)?);
        }
        if !opts.qdd_from_q {
            for &c in &qdd {
                acc.push(num(c)?);
            }
        }
        for &c in &tau {
            y.push(num(c)?);
        }
        if let Some(g) = gcol {
            groups.push(rec[g].to_string());
        }
    }
    let rows = pos.len() / n;
    if rows < 3 {
        return Err(log_error(path, 0, format!("{rows} data rows are too few")));
    }
    let mut derived = Vec::new();
    let filter_name = match opts.derivative {
        Derivative::Central => "central differences".to_string(),
        Derivative::SavitzkyGolay { window, order } => {
            format!("Savitzky–Golay, window {window}, order {order}")
        }
    };
    let dt = opts.dt.unwrap_or(1.0);
    // Trajectory boundaries: derivatives are taken within each run of equal group values.
    let runs: Vec<(usize, usize)> = {
        let mut v = Vec::new();
        let mut start = 0;
        for r in 1..=rows {
            if r == rows || (!groups.is_empty() && groups[r] != groups[r - 1]) {
                v.push((start, r));
                start = r;
            }
        }
        v
    };
    let derive = |src: &[f64], k: usize| -> Vec<f64> {
        let mut out = vec![0.0; rows * n];
        for &(a, b) in &runs {
            for j in 0..n {
                let col: Vec<f64> = (a..b).map(|r| src[r * n + j]).collect();
                let mut d = vec![0.0; b - a];
                opts.derivative.apply(&col, dt, k, &mut d);
                for (i, r) in (a..b).enumerate() {
                    out[r * n + j] = d[i];
                }
            }
        }
        out
    };
    if derive_qd {
        vel = derive(&pos, 1);
        derived.push(format!("qd from q ({filter_name})"));
    }
    if derive_qdd {
        if opts.qdd_from_q || derive_qd {
            acc = derive(&pos, 2);
            derived.push(format!("qdd from q ({filter_name})"));
        } else {
            acc = derive(&vel, 1);
            derived.push(format!("qdd from qd ({filter_name})"));
        }
    }
    let mut x = Vec::with_capacity(rows * 3 * n);
    for r in 0..rows {
        x.extend_from_slice(&pos[r * n..(r + 1) * n]);
        x.extend_from_slice(&vel[r * n..(r + 1) * n]);
        x.extend_from_slice(&acc[r * n..(r + 1) * n]);
    }
    Ok(Log {
        samples: Samples { dof: n, outputs: tau.len(), x, y },
        groups: gcol.map(|_| groups),
        derived,
    })
}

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
