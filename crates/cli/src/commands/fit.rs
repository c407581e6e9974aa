//! `neuromotor fit` and `neuromotor predict`: inverse-dynamics models from the user's logs.

use std::collections::HashMap;
use std::io::Write;
use std::time::Instant;

use anyhow::{bail, Context as _};
use neuromotor_control::inverse_dynamics::{nmse, Basis, LinearModel, Mlp, Model, Samples};
use neuromotor_robot::load_urdf;
use serde::{Deserialize, Serialize};

use crate::args::{FitArgs, PredictArgs};
use crate::output::write_atomic;

const FORMAT: &str = "neuromotor-inverse-dynamics";

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    format: String,
    version: u32,
    dof: usize,
    outputs: usize,
    method: String,
    model: Model,
}

/// A log read by header names.
struct Log {
    samples: Samples,
    groups: Option<Vec<String>>,
}

fn read_log(
    path: &std::path::Path,
    dt: Option<f64>,
    group_col: Option<&str>,
    need_tau: bool,
) -> anyhow::Result<Log> {
    let file =
        std::fs::File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    let mut rdr = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(file);
    let header: Vec<String> = rdr
        .headers()
        .with_context(|| format!("{}: cannot read the header", path.display()))?
        .iter()
        .map(str::to_string)
        .collect();
    let find = |prefix: &str| -> Vec<usize> {
        let mut v: Vec<(usize, usize)> = header
            .iter()
            .enumerate()
            .filter_map(|(c, h)| {
                h.strip_prefix(prefix).and_then(|rest| rest.parse::<usize>().ok()).map(|k| (k, c))
            })
            .collect();
        v.sort();
        v.into_iter().map(|x| x.1).collect()
    };
    let (q, qd, qdd, tau) = (find("q"), find("qd"), find("qdd"), find("tau"));
    let n = q.len();
    if n == 0 {
        bail!("{}:1: no q1, q2, … columns in the header ({})", path.display(), header.join(","));
    }
    if qd.len() != n {
        bail!("{}:1: {} q columns but {} qd columns", path.display(), n, qd.len());
    }
    if !qdd.is_empty() && qdd.len() != n {
        bail!("{}:1: {} q columns but {} qdd columns", path.display(), n, qdd.len());
    }
    if qdd.is_empty() && dt.is_none() {
        bail!(
            "{}:1: no qdd columns; give --dt to derive them from qd by central differences",
            path.display()
        );
    }
    if need_tau && tau.is_empty() {
        bail!("{}:1: no tau1, tau2, … columns", path.display());
    }
    let gcol = match group_col {
        Some(name) => Some(
            header
                .iter()
                .position(|h| h == name)
                .with_context(|| format!("{}:1: no column named '{name}'", path.display()))?,
        ),
        None => None,
    };
    let (mut x, mut y, mut groups) = (Vec::new(), Vec::new(), Vec::new());
    let mut qd_rows: Vec<Vec<f64>> = Vec::new();
    for rec in rdr.records() {
        let rec = rec.with_context(|| format!("{}: malformed CSV", path.display()))?;
        let line = rec.position().map_or(0, |p| p.line());
        if rec.len() != header.len() {
            bail!(
                "{}:{line}: {} columns, but the header has {}",
                path.display(),
                rec.len(),
                header.len()
            );
        }
        let num = |c: usize| -> anyhow::Result<f64> {
            let cell = &rec[c];
            let v: f64 = cell.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{}:{line}: column '{}': '{cell}' is not a number",
                    path.display(),
                    header[c]
                )
            })?;
            if !v.is_finite() {
                bail!("{}:{line}: column '{}': '{cell}' is not finite", path.display(), header[c]);
            }
            Ok(v)
        };
        for &c in q.iter().chain(&qd) {
            x.push(num(c)?);
        }
        if qdd.is_empty() {
            qd_rows.push(qd.iter().map(|&c| num(c)).collect::<anyhow::Result<_>>()?);
            x.extend(std::iter::repeat_n(0.0, n));
        } else {
            for &c in &qdd {
                x.push(num(c)?);
            }
        }
        for &c in &tau {
            y.push(num(c)?);
        }
        if let Some(g) = gcol {
            groups.push(rec[g].to_string());
        }
    }
    let rows = x.len() / (3 * n);
    if rows < 3 {
        bail!("{}: {rows} data rows are too few", path.display());
    }
    if let (true, Some(dt)) = (qdd.is_empty(), dt) {
        // Central differences of qd, within each trajectory (one-sided at its ends).
        for r in 0..rows {
            let same = |a: usize| groups.is_empty() || groups[a] == groups[r];
            let prev = if r > 0 && same(r - 1) { r - 1 } else { r };
            let next = if r + 1 < rows && same(r + 1) { r + 1 } else { r };
            let span = (next - prev) as f64 * dt;
            for j in 0..n {
                x[r * 3 * n + 2 * n + j] =
                    if span > 0.0 { (qd_rows[next][j] - qd_rows[prev][j]) / span } else { 0.0 };
            }
        }
    }
    Ok(Log { samples: Samples { dof: n, outputs: tau.len(), x, y }, groups: gcol.map(|_| groups) })
}

pub(crate) fn run(a: FitArgs) -> anyhow::Result<()> {
    let (group, frac) = match a.split.split_once(':') {
        Some(("blocks", f)) => (
            None,
            f.parse::<f64>().ok().filter(|v| *v > 0.0 && *v < 1.0).with_context(|| {
                format!("--split blocks:FRACTION needs 0 < FRACTION < 1, got '{f}'")
            })?,
        ),
        Some(("trajectory-column", name)) => (Some(name.to_string()), 0.7),
        _ => bail!("--split must be blocks:FRACTION or trajectory-column:NAME, got '{}'", a.split),
    };
    let log = read_log(&a.data, a.dt, group.as_deref(), true)?;
    let s = &log.samples;
    let rows = s.len();
    let (train_rows, test_rows): (Vec<usize>, Vec<usize>) = match &log.groups {
        Some(g) => {
            let mut order: Vec<&String> = Vec::new();
            for v in g {
                if !order.contains(&v) {
                    order.push(v);
                }
            }
            if order.len() < 2 {
                bail!(
                    "{}: the trajectory column has one value; nothing to hold out",
                    a.data.display()
                );
            }
            let cut = ((order.len() as f64 * 0.7).round() as usize).clamp(1, order.len() - 1);
            let held: HashMap<&String, bool> =
                order.iter().enumerate().map(|(i, v)| (*v, i >= cut)).collect();
            (0..rows).partition(|&r| !held[&g[r]])
        }
        None => {
            let cut = ((rows as f64 * frac).round() as usize).clamp(1, rows - 1);
            ((0..cut).collect(), (cut..rows).collect())
        }
    };
    let train = s.select(&train_rows);
    let test = s.select(&test_rows);
    let chain = a.urdf.as_ref().map(load_urdf).transpose()?;
    if let Some(c) = &chain {
        if c.dof() != s.dof {
            bail!(
                "{}: the arm has {} joints but {} has {} q columns",
                a.urdf.as_ref().expect("some").display(),
                c.dof(),
                a.data.display(),
                s.dof
            );
        }
    }
    let basis = match &chain {
        Some(c) if s.outputs == s.dof => {
            Basis::RigidBody { chain: Box::new(c.clone()), gravity: a.gravity, smoothing: 0.01 }
        }
        _ => Basis::Generic { dof: s.dof, smoothing: 0.01 },
    };
    let methods: Vec<&str> = match a.method.as_str() {
        "all" => {
            if matches!(basis, Basis::RigidBody { .. }) {
                vec!["rigid-body", "mlp", "preorganized"]
            } else {
                vec!["known-functions", "mlp", "preorganized"]
            }
        }
        "rigid-body" if chain.is_none() => bail!("--method rigid-body needs --urdf"),
        m @ ("rigid-body" | "mlp" | "preorganized") => vec![m],
        other => bail!("unknown method '{other}' (rigid-body, mlp, preorganized, all)"),
    };
    println!(
        "{} rows ({} training, {} held out), {} joints, {} outputs",
        rows,
        train.len(),
        test.len(),
        s.dof,
        s.outputs
    );
    println!(
        "{:<16} {:>10} {:>14} {:>10}  nMSE per output (held out)",
        "method", "fit (s)", "predict (µs)", "MSE"
    );
    let mut best: Option<(f64, String, Model)> = None;
    let mut table = format!(
        "method,fit_s,predict_us_per_sample,mse,{}\n",
        (1..=s.outputs).map(|k| format!("nmse_{k}")).collect::<Vec<_>>().join(",")
    );
    for m in methods {
        let t0 = Instant::now();
        let model = match m {
            "rigid-body" | "known-functions" => {
                Model::Linear(LinearModel::fit(basis.clone(), &train)?)
            }
            "mlp" => Model::Mlp(Mlp::fit(
                3 * s.dof,
                s.outputs,
                &train.x,
                &train.y,
                a.hidden,
                a.iterations,
                a.seed,
            )?),
            _ => Model::fit_preorganized(basis.clone(), &train, a.hidden, a.iterations, a.seed)?,
        };
        let fit_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let pred = model.predict(s.dof, s.outputs, &test.x)?;
        let per = t1.elapsed().as_secs_f64() * 1e6 / test.len().max(1) as f64;
        let e = nmse(&test.y, &pred, s.outputs);
        let mse = neuromotor_control::inverse_dynamics::mse(&test.y, &pred);
        println!(
            "{m:<16} {fit_s:>10.3} {per:>14.2} {mse:>10.3e}  {}",
            e.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>().join(" ")
        );
        table.push_str(&format!(
            "{m},{fit_s:?},{per:?},{mse:?},{}\n",
            e.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(",")
        ));
        let score = e.iter().sum::<f64>();
        if best.as_ref().is_none_or(|b| score < b.0) {
            best = Some((score, m.to_string(), model));
        }
    }
    let (_, method, model) = best.expect("at least one method");
    let file = ModelFile {
        format: FORMAT.into(),
        version: 1,
        dof: s.dof,
        outputs: s.outputs,
        method: method.clone(),
        model,
    };
    write_atomic(&a.out, serde_json::to_string(&file)?.as_bytes())?;
    let cmp = a.out.with_extension("comparison.csv");
    write_atomic(&cmp, table.as_bytes())?;
    eprintln!(
        "saved the {method} model to {} and the comparison to {}",
        a.out.display(),
        cmp.display()
    );
    Ok(())
}

pub(crate) fn predict(a: PredictArgs) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&a.model)
        .with_context(|| format!("{}: cannot read", a.model.display()))?;
    let f: ModelFile = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a model file", a.model.display()))?;
    if f.format != FORMAT || f.version > 1 {
        bail!(
            "{}: format '{}' version {} is not a model this build reads",
            a.model.display(),
            f.format,
            f.version
        );
    }
    let log = read_log(&a.data, None, None, false)?;
    if log.samples.dof != f.dof {
        bail!(
            "{}: the model has {} joints; {} has {}",
            a.model.display(),
            f.dof,
            a.data.display(),
            log.samples.dof
        );
    }
    let pred = f.model.predict(f.dof, f.outputs, &log.samples.x)?;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    writeln!(
        out,
        "{}",
        (1..=f.outputs).map(|k| format!("tau{k}_pred")).collect::<Vec<_>>().join(",")
    )?;
    for r in pred.chunks(f.outputs) {
        writeln!(out, "{}", r.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(","))?;
    }
    Ok(())
}
