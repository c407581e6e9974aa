//! `neuromotor dynamics`: a dynamics quantity of a URDF arm for each row of a CSV of states.

use std::io::Write;

use anyhow::{bail, Context as _};
use nalgebra::{DMatrix, Vector3};
use neuromotor_robot::{
    aba, bias_forces, gravity_torque, mass_matrix, regressor, rnea, UrdfOptions, Workspace,
};

use crate::args::{DynamicsArgs, Quantity};

/// Reads the numeric rows of a CSV with a header row; every row must have `allowed` columns.
/// Errors name the file and line.
pub(crate) fn read_rows(
    path: &std::path::Path,
    allowed: &[usize],
) -> anyhow::Result<Vec<Vec<f64>>> {
    let file =
        std::fs::File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    read_rows_from(file, path, allowed)
}

/// [`read_rows`] from any reader; `path` names it in errors.
pub(crate) fn read_rows_from(
    file: impl std::io::Read,
    path: &std::path::Path,
    allowed: &[usize],
) -> anyhow::Result<Vec<Vec<f64>>> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(file);
    let header_len = rdr
        .headers()
        .with_context(|| format!("{}: cannot read the header row", path.display()))?
        .len();
    if !allowed.contains(&header_len) {
        bail!(
            "{}:1: the header has {header_len} columns; expected {}",
            path.display(),
            describe(allowed)
        );
    }
    let mut rows = Vec::new();
    for rec in rdr.records() {
        let rec = rec.with_context(|| format!("{}: malformed CSV", path.display()))?;
        let line = rec.position().map_or(0, |p| p.line());
        if rec.len() != header_len {
            bail!(
                "{}:{line}: {} columns, but the header has {header_len}",
                path.display(),
                rec.len()
            );
        }
        let mut row = Vec::with_capacity(rec.len());
        for (c, cell) in rec.iter().enumerate() {
            let v: f64 = cell.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{}:{line}: column {}: '{cell}' is not a number",
                    path.display(),
                    c + 1
                )
            })?;
            if !v.is_finite() {
                bail!("{}:{line}: column {}: '{cell}' is not finite", path.display(), c + 1);
            }
            row.push(v);
        }
        rows.push(row);
    }
    if rows.is_empty() {
        bail!("{}: no data rows after the header", path.display());
    }
    Ok(rows)
}

fn describe(allowed: &[usize]) -> String {
    allowed.iter().map(|a| a.to_string()).collect::<Vec<_>>().join(" or ")
}

pub(crate) fn run(a: DynamicsArgs) -> anyhow::Result<()> {
    let opt = UrdfOptions {
        tip: a.tip.clone(),
        lock: a.lock.clone(),
        drop_branches: a.drop_branches,
        inertia: a.inertia.into(),
    };
    let chain = super::load_arm(&a.urdf, &opt)?;
    let n = chain.dof();
    let g = Vector3::from(a.gravity);
    let allowed: Vec<usize> = match a.quantity {
        Quantity::Gravity | Quantity::Mass => vec![n, 3 * n],
        _ => vec![3 * n],
    };
    let rows = read_rows(&a.input, &allowed)?;
    let names: Vec<&str> = chain.joints().iter().map(|j| j.name.as_str()).collect();
    let header: Vec<String> = match a.quantity {
        Quantity::Rnea => names.iter().map(|j| format!("tau_{j}")).collect(),
        Quantity::Gravity => names.iter().map(|j| format!("g_{j}")).collect(),
        Quantity::Nle => names.iter().map(|j| format!("nle_{j}")).collect(),
        Quantity::Aba => names.iter().map(|j| format!("qdd_{j}")).collect(),
        Quantity::Mass => (0..n).flat_map(|r| (0..n).map(move |c| format!("M_{r}_{c}"))).collect(),
        Quantity::Regressor => {
            let p = chain.standard_parameter_names();
            (0..n).flat_map(|r| p.iter().map(move |c| format!("Y_{r}_{c}"))).collect()
        }
    };
    let mut ws = Workspace::new(&chain);
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let mut buf = vec![0.0; n];
    let mut m = DMatrix::zeros(n, n);
    let mut y = DMatrix::zeros(n, 10 * n);
    // Build everything first: nothing is written if a row fails.
    let mut lines = vec![header.join(",")];
    for (k, row) in rows.iter().enumerate() {
        let q = &row[..n];
        let values: Vec<f64> = match a.quantity {
            Quantity::Rnea => {
                rnea(&chain, &mut ws, q, &row[n..2 * n], &row[2 * n..], &g, &mut buf)?;
                buf.clone()
            }
            Quantity::Gravity => {
                gravity_torque(&chain, &mut ws, q, &g, &mut buf)?;
                buf.clone()
            }
            Quantity::Nle => {
                bias_forces(&chain, &mut ws, q, &row[n..2 * n], &g, &mut buf)?;
                buf.clone()
            }
            Quantity::Aba => {
                aba(&chain, &mut ws, q, &row[n..2 * n], &row[2 * n..], &g, &mut buf)?;
                buf.clone()
            }
            Quantity::Mass => {
                mass_matrix(&chain, &mut ws, q, &mut m)?;
                m.transpose().iter().copied().collect()
            }
            Quantity::Regressor => {
                regressor(&chain, &mut ws, q, &row[n..2 * n], &row[2 * n..], &g, &mut y)?;
                y.transpose().iter().copied().collect()
            }
        };
        if let Some(c) = values.iter().position(|v| !v.is_finite()) {
            bail!(
                "{}: data row {} gives a non-finite {} ({}); the state is out of the range \
                 this arm's dynamics can be computed in",
                a.input.display(),
                k + 1,
                header[c],
                values[c]
            );
        }
        lines.push(values.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(","));
    }
    for l in lines {
        writeln!(out, "{l}")?;
    }
    out.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

        /// The states CSV reader of `dynamics` answers any file with rows or an error naming
        /// the file, never a panic; rows it accepts are finite and of an allowed width.
        #[test]
        fn any_states_file_is_rows_or_an_error(
            cells in proptest::collection::vec(
                proptest::sample::select(vec!["0.5", "-1", "1e308", "nan", "x", "", " 2 ", "\"", "3,"]),
                0..40,
            ),
            width in 1usize..8,
            junk in proptest::collection::vec(any::<u8>(), 0..200),
        ) {
            let dir = tempfile::tempdir().unwrap();
            let mut text = (0..width).map(|i| format!("c{i}")).collect::<Vec<_>>().join(",") + "\n";
            for row in cells.chunks(width) {
                text.push_str(&row.join(","));
                text.push('\n');
            }
            for (k, bytes) in [text.into_bytes(), junk].iter().enumerate() {
                let p = dir.path().join(format!("{k}.csv"));
                std::fs::write(&p, bytes).unwrap();
                match super::read_rows(&p, &[3, 6]) {
                    Ok(rows) => {
                        prop_assert!(rows.iter().all(|r| (r.len() == 3 || r.len() == 6) && r.iter().all(|v| v.is_finite())));
                    }
                    Err(e) => prop_assert!(e.to_string().contains(&format!("{k}.csv")), "{e}"),
                }
            }
        }
    }
}
