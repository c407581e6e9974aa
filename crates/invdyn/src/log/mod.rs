//! The user's logs: CSV files with a header, columns found by name, missing derivatives
//! derived by a named filter, and held-out parts that are contiguous blocks or whole
//! trajectories (neighbouring rows of a log are near-copies, so random rows would leak).

use std::path::Path;

use crate::error::{InvdynError, Result};
use crate::Samples;

fn log_error(file: &Path, line: u64, message: String) -> InvdynError {
    InvdynError::Log { file: file.to_path_buf(), line, message }
}

fn syntax(what: &'static str, message: String) -> InvdynError {
    InvdynError::Syntax { what, message }
}

mod columns;
mod derivative;
mod split;

pub use columns::{ColumnMap, Selector};
pub use derivative::Derivative;
pub use split::{forward_folds, group_order, validation_rows, Split};

/// How to read a log; a model file stores it, so that `predict` derives the same columns.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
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
    /// A column of each row's time, s (a robot's message stamps): derivatives are taken on
    /// this real, irregular time axis instead of a fixed `dt`, and a gap in it (a step not
    /// forward, or over [`GAP_FACTOR`] × the median step) ends a run, so that no derivative
    /// crosses it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
    /// Whether target columns are required (fitting) or ignored (prediction).
    #[serde(skip)]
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
            time: None,
            need_targets: true,
        }
    }
}

/// A step of the time column over this many times its median step is a gap in the log.
pub const GAP_FACTOR: f64 = 5.0;

/// Where a log's time column breaks: a step not forward in time, or over `factor` × the
/// median forward step. Each row's run index, from 0 (a gap starts a new run).
pub fn time_runs(t: &[f64], factor: f64) -> Vec<usize> {
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).filter(|d| *d > 0.0).collect();
    steps.sort_by(f64::total_cmp);
    let median = steps.get(steps.len() / 2).copied().unwrap_or(f64::INFINITY);
    let mut run = 0;
    let mut out = Vec::with_capacity(t.len());
    for (i, &ti) in t.iter().enumerate() {
        if i > 0 {
            let d = ti - t[i - 1];
            if !(d > 0.0 && d <= factor * median) {
                run += 1;
            }
        }
        out.push(run);
    }
    out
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
    /// The joints by name, when the columns follow a robot log's convention
    /// (`q_<joint>`, `position_<joint>`, …).
    pub joints: Option<Vec<String>>,
    /// Which columns became which role, when found by a convention (one line, for people).
    pub roles: Option<String>,
}

impl Log {
    /// Puts the joints of a log read by a column convention in `order` (an arm's joint names):
    /// the q, q̇ and q̈ columns of each joint, and its torque when there is one per joint, move
    /// to the joint's place in `order`. Whether it moved anything.
    ///
    /// # Errors
    /// A log whose joints are not named, or are not the same set as `order` (naming those of
    /// either side the other lacks).
    pub fn in_joint_order(&mut self, order: &[String]) -> Result<bool> {
        let Some(joints) = &self.joints else {
            return Err(InvdynError::Mismatch {
                what: "data",
                message: "the log's columns do not name their joints".into(),
            });
        };
        let lacks: Vec<&str> =
            order.iter().filter(|j| !joints.contains(j)).map(String::as_str).collect();
        let extra: Vec<&str> =
            joints.iter().filter(|j| !order.contains(j)).map(String::as_str).collect();
        if !lacks.is_empty() || !extra.is_empty() || joints.len() != order.len() {
            let mut m = format!("the log's joints ({}) are not the arm's", joints.join(", "));
            if !lacks.is_empty() {
                m.push_str(&format!("; the log has no {}", lacks.join(", ")));
            }
            if !extra.is_empty() {
                m.push_str(&format!("; the arm has no {}", extra.join(", ")));
            }
            return Err(InvdynError::Mismatch { what: "data", message: m });
        }
        if joints.as_slice() == order {
            return Ok(false);
        }
        // Arm joint `k` is log joint `from[k]`.
        let from: Vec<usize> =
            order.iter().map(|j| joints.iter().position(|c| c == j).expect("checked")).collect();
        let s = &mut self.samples;
        let n = s.dof;
        let mut row = vec![0.0; 3 * n];
        for r in s.x.chunks_exact_mut(3 * n) {
            for b in 0..3 {
                for (k, &f) in from.iter().enumerate() {
                    row[b * n + k] = r[b * n + f];
                }
            }
            r.copy_from_slice(&row);
        }
        if s.outputs == n && !s.y.is_empty() {
            let mut out = vec![0.0; n];
            for r in s.y.chunks_exact_mut(n) {
                for (k, &f) in from.iter().enumerate() {
                    out[k] = r[f];
                }
                r.copy_from_slice(&out);
            }
        }
        self.joints = Some(order.to_vec());
        Ok(true)
    }
}

/// Reads a CSV log with a header.
///
/// # Errors
/// A missing file, missing or mismatched columns, a row of the wrong width, a non-numeric or
/// non-finite cell (naming file, line and column), derivatives without `dt`, too few rows.
pub fn read_csv(path: &Path, opts: &ReadOptions) -> Result<Log> {
    let handle =
        std::fs::File::open(path).map_err(|e| log_error(path, 0, format!("cannot open: {e}")))?;
    read_csv_from(handle, path, opts)
}

/// [`read_csv`] from any reader; `path` names it in errors.
///
/// # Errors
/// Those of [`read_csv`], a read error included.
pub fn read_csv_from(reader: impl std::io::Read, path: &Path, opts: &ReadOptions) -> Result<Log> {
    let mut rdr = csv::ReaderBuilder::new().trim(csv::Trim::All).flexible(true).from_reader(reader);
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| log_error(path, 1, format!("cannot read the header: {e}")))?
        .iter()
        .map(str::to_string)
        .collect();
    let (conv, joints, roles) = match convention(&header, opts) {
        Some((map, joints, roles)) => (Some(map), Some(joints), Some(roles)),
        None => (None, None, None),
    };
    let opts = &match conv {
        Some(columns) => ReadOptions { columns, ..opts.clone() },
        None => opts.clone(),
    };
    let cols = Columns::find(path, &header, opts)?;
    let mut raw = read_rows(path, &header, &cols, opts, rdr.records())?;
    let (n, rows) = (cols.q.len(), raw.pos.len() / cols.q.len());
    if rows < 3 {
        return Err(log_error(path, 0, format!("{rows} data rows are too few")));
    }
    let derived = derive_missing(path, &mut raw, &cols, opts, n)?;
    let mut x = Vec::with_capacity(rows * 3 * n);
    for r in 0..rows {
        x.extend_from_slice(&raw.pos[r * n..(r + 1) * n]);
        x.extend_from_slice(&raw.vel[r * n..(r + 1) * n]);
        x.extend_from_slice(&raw.acc[r * n..(r + 1) * n]);
    }
    Ok(Log {
        samples: Samples { dof: n, outputs: cols.tau.len(), x, y: raw.y },
        groups: cols.group.map(|_| raw.groups),
        derived,
        joints,
        roles,
    })
}

/// The prefixes and suffixes of robot logs' columns, per role (q, q̇, q̈, τ): `q_<joint>` /
/// `qd_<joint>` or `dq_<joint>` / `qdd_<joint>` or `ddq_<joint>` / `tau_<joint>` or
/// `effort_<joint>`; `position_<joint>` / `velocity_<joint>` / `acceleration_<joint>` /
/// `effort_<joint>`; and `<joint>_position` … `<joint>_effort`.
const CONVENTIONS: [[&[&str]; 4]; 2] = [
    [&["q_"], &["qd_", "dq_"], &["qdd_", "ddq_"], &["tau_", "effort_"]],
    [&["position_"], &["velocity_"], &["acceleration_"], &["effort_"]],
];
const SUFFIXES: [&[&str]; 4] = [&["_position"], &["_velocity"], &["_acceleration"], &["_effort"]];

/// The joint a column names in one role (0 q, 1 q̇, 2 q̈, 3 τ), under one convention.
type RoleOf = dyn Fn(&str, usize) -> Option<String>;

/// With the default columns (`q1…`) absent, the columns of a robot log's convention: the map
/// by name, the joints in the log's order, and a line saying which column became which role.
fn convention(header: &[String], opts: &ReadOptions) -> Option<(ColumnMap, Vec<String>, String)> {
    if opts.columns != ColumnMap::default() || header.iter().any(|h| h == "q1") {
        return None;
    }
    let strip_pre =
        |h: &str, pre: &[&str]| pre.iter().find_map(|p| h.strip_prefix(p).map(str::to_string));
    let strip_suf =
        |h: &str, suf: &[&str]| suf.iter().find_map(|p| h.strip_suffix(p).map(str::to_string));
    let forms: Vec<Box<RoleOf>> = vec![
        Box::new(move |h, r| strip_pre(h, CONVENTIONS[0][r])),
        Box::new(move |h, r| strip_pre(h, CONVENTIONS[1][r])),
        Box::new(move |h, r| strip_suf(h, SUFFIXES[r])),
    ];
    for form in &forms {
        let joints: Vec<String> =
            header.iter().filter_map(|h| form(h, 0)).filter(|j| !j.is_empty()).collect();
        if joints.is_empty() {
            continue;
        }
        // Each role's column of each joint, when the log has it for every joint.
        let role = |r: usize| -> Option<Vec<String>> {
            joints
                .iter()
                .map(|j| header.iter().find(|h| form(h, r).as_deref() == Some(j.as_str())).cloned())
                .collect()
        };
        let q = role(0)?;
        // An absent role names no columns (so that it is derived, or, for targets, reported
        // missing).
        let sel = |v: Option<Vec<String>>| Selector::Names(v.unwrap_or_default());
        let (qd, qdd, tau) = (role(1), role(2), role(3));
        let describe = |name: &str, v: &Option<Vec<String>>| match v {
            Some(c) => format!("{name} = {}", c.join(",")),
            None => format!("{name} absent"),
        };
        let roles = format!(
            "columns by convention: joints {}; {}; {}; {}; {}",
            joints.join(","),
            describe("q", &Some(q.clone())),
            describe("qd", &qd),
            describe("qdd", &qdd),
            describe("tau", &tau)
        );
        let map = ColumnMap { q: Selector::Names(q), qd: sel(qd), qdd: sel(qdd), tau: sel(tau) };
        return Some((map, joints, roles));
    }
    None
}

/// The header's column indices of each role, checked against each other and the options.
struct Columns {
    q: Vec<usize>,
    qd: Vec<usize>,
    qdd: Vec<usize>,
    tau: Vec<usize>,
    group: Option<usize>,
    time: Option<usize>,
    derive_qd: bool,
    derive_qdd: bool,
}

impl Columns {
    fn find(path: &Path, header: &[String], opts: &ReadOptions) -> Result<Columns> {
        let cm = &opts.columns;
        let q = cm.q.find(header, path)?;
        let qd = cm.qd.find(header, path)?;
        let qdd = cm.qdd.find(header, path)?;
        let tau = if opts.need_targets || matches!(cm.tau, Selector::Names(_)) {
            cm.tau.find(header, path)?
        } else {
            cm.tau.find(header, path).unwrap_or_default()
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
        check_time_axis(opts)?;
        if (derive_qd || derive_qdd) && opts.dt.is_none() && opts.time.is_none() {
            let what = if derive_qd { "velocity" } else { "acceleration" };
            return Err(log_error(
                path,
                1,
                format!(
                    "no {what} columns ({}); give the sample step (--dt) or a time column \
                     (--time) to derive them with a filter",
                    if derive_qd { cm.qd.describe() } else { cm.qdd.describe() }
                ),
            ));
        }
        if opts.need_targets && tau.is_empty() {
            return Err(log_error(
                path,
                1,
                format!("no target columns ({}) in the header", cm.tau.describe()),
            ));
        }
        let group = match &opts.group {
            Some(name) => Some(header.iter().position(|h| h == name).ok_or_else(|| {
                log_error(path, 1, format!("no column named '{name}' (the trajectory column)"))
            })?),
            None => None,
        };
        let time = match &opts.time {
            Some(name) => Some(header.iter().position(|h| h == name).ok_or_else(|| {
                log_error(path, 1, format!("no column named '{name}' (the time column)"))
            })?),
            None => None,
        };
        Ok(Columns { q, qd, qdd, tau, group, time, derive_qd, derive_qdd })
    }
}

/// A time column or a fixed step, not both; a fixed step positive.
fn check_time_axis(opts: &ReadOptions) -> Result<()> {
    if opts.time.is_some() && opts.dt.is_some() {
        return Err(syntax(
            "--dt",
            "the log has a time column (--time): its stamps are the time axis, not a fixed step"
                .into(),
        ));
    }
    if let Some(dt) = opts.dt {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(syntax("--dt", format!("must be a positive step in seconds, got {dt}")));
        }
    }
    Ok(())
}

/// The cells of a log, per role, row-major.
struct Raw {
    pos: Vec<f64>,
    vel: Vec<f64>,
    acc: Vec<f64>,
    y: Vec<f64>,
    groups: Vec<String>,
    times: Vec<f64>,
}

/// Reads every record: a row of the wrong width, or a cell that is not a finite number, is
/// an error naming its line and column.
fn read_rows<R: std::io::Read>(
    path: &Path,
    header: &[String],
    cols: &Columns,
    opts: &ReadOptions,
    records: csv::StringRecordsIter<'_, R>,
) -> Result<Raw> {
    let mut raw = Raw {
        pos: Vec::new(),
        vel: Vec::new(),
        acc: Vec::new(),
        y: Vec::new(),
        groups: Vec::new(),
        times: Vec::new(),
    };
    for rec in records {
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
        let qdd: &[usize] = if opts.qdd_from_q { &[] } else { &cols.qdd };
        for (cs, out) in [
            (&cols.q[..], &mut raw.pos),
            (&cols.qd[..], &mut raw.vel),
            (qdd, &mut raw.acc),
            (&cols.tau[..], &mut raw.y),
        ] {
            for &c in cs {
                out.push(num(c)?);
            }
        }
        if let Some(g) = cols.group {
            raw.groups.push(rec[g].to_string());
        }
        if let Some(t) = cols.time {
            raw.times.push(num(t)?);
        }
    }
    Ok(raw)
}

/// The runs derivatives are taken within, `[start, end)`: each run of equal group values
/// (when there are groups) and, on a time axis, each stretch between its gaps (`gaps`: each
/// row's [`time_runs`] index, when there is a time column).
fn runs(groups: &[String], gaps: &[usize], rows: usize) -> Vec<(usize, usize)> {
    let mut runs = Vec::new();
    let mut start = 0;
    for r in 1..=rows {
        if r == rows
            || (!groups.is_empty() && groups[r] != groups[r - 1])
            || (!gaps.is_empty() && gaps[r] != gaps[r - 1])
        {
            runs.push((start, r));
            start = r;
        }
    }
    runs
}

/// What the time axis is, for the user: its column, median step and the gaps that split it.
fn time_axis(times: &[f64], gaps: &[usize], column: &str) -> String {
    let splits = gaps.last().copied().unwrap_or(0);
    let mut d: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    d.sort_by(f64::total_cmp);
    format!(
        "the time axis from column '{column}' (median step {:.3} ms, {splits} gap{} splitting the \
         log)",
        d.get(d.len() / 2).copied().unwrap_or(0.0) * 1e3,
        if splits == 1 { "" } else { "s" }
    )
}

/// Derives the missing q̇ and q̈ within each trajectory; what was derived, for the user.
///
/// # Errors
/// A filter window that does not fit a trajectory (naming the trajectory and the window).
fn derive_missing(
    path: &Path,
    raw: &mut Raw,
    cols: &Columns,
    opts: &ReadOptions,
    n: usize,
) -> Result<Vec<String>> {
    let rows = raw.pos.len() / n;
    let filter_name = match opts.derivative {
        Derivative::Central => "central differences".to_string(),
        Derivative::SavitzkyGolay { window, order } => {
            format!("Savitzky–Golay, window {window}, order {order}")
        }
    };
    let dt = opts.dt.unwrap_or(1.0);
    let groups = &raw.groups;
    let gaps = if raw.times.is_empty() { Vec::new() } else { time_runs(&raw.times, GAP_FACTOR) };
    let runs = runs(groups, &gaps, rows);
    let mut derived = Vec::new();
    if !gaps.is_empty() && (cols.derive_qd || cols.derive_qdd) {
        derived.push(time_axis(&raw.times, &gaps, opts.time.as_deref().unwrap_or("")));
    }
    let order = if cols.derive_qd || opts.qdd_from_q { 2 } else { 1 };
    if cols.derive_qd || cols.derive_qdd {
        for &(a, b) in &runs {
            let name = match (&opts.group, groups.get(a)) {
                (Some(col), Some(g)) => format!("trajectory '{g}' ({col}, rows {}–{})", a + 1, b),
                _ => "the log".to_string(),
            };
            let k = if cols.derive_qdd { order } else { 1 };
            opts.derivative
                .check(b - a, k, &name)
                .map_err(|e| log_error(path, 0, e.to_string()))?;
        }
    }
    let derive = |src: &[f64], k: usize| -> Vec<f64> {
        let mut out = vec![0.0; rows * n];
        for &(a, b) in &runs {
            for j in 0..n {
                let col: Vec<f64> = (a..b).map(|r| src[r * n + j]).collect();
                let mut d = vec![0.0; b - a];
                if raw.times.is_empty() {
                    opts.derivative.apply(&col, dt, k, &mut d);
                } else {
                    opts.derivative.apply_at(&col, &raw.times[a..b], k, &mut d);
                }
                for (i, r) in (a..b).enumerate() {
                    out[r * n + j] = d[i];
                }
            }
        }
        out
    };
    if cols.derive_qd {
        raw.vel = derive(&raw.pos, 1);
        derived.push(format!("qd from q ({filter_name})"));
    }
    if cols.derive_qdd {
        if opts.qdd_from_q || cols.derive_qd {
            raw.acc = derive(&raw.pos, 2);
            derived.push(format!("qdd from q ({filter_name})"));
        } else {
            raw.acc = derive(&raw.vel, 1);
            derived.push(format!("qdd from qd ({filter_name})"));
        }
    }
    Ok(derived)
}
