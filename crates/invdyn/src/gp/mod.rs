//! Gaussian-process regression (GPML, Rasmussen & Williams 2006, Ch. 2 and 5): one GP per
//! output with an ARD squared-exponential kernel
//! `k(a, b) = σ_f² exp(−½ Σ_d (a_d − b_d)² / ℓ_d²)` on standardised inputs, Gaussian noise
//! `σ_n²`, and the hyper-parameters `(log ℓ, log σ_f, log σ_n)` maximising the log marginal
//! likelihood (Eq. 5.8, gradient Eq. 5.9) by L-BFGS.
//!
//! Exact (Cholesky) up to [`GpSpec::max_exact`] training rows; beyond, the subset-of-regressors
//! / DTC predictive mean on [`GpSpec::inducing`] seeded random inducing rows (GPML §8.3.1).
//! The hyper-parameters are fitted on at most [`GpSpec::optimize_rows`] rows (a seeded random
//! subset), the `O(n³)` step of each iteration; the weights then use every row. A mean
//! function (GPML §2.7) — the linear baseline, or the known layer (a physics-informed GP) —
//! is fitted first and the GP learns what it leaves; far from the training rows the
//! prediction returns to the mean function instead of to a constant.

mod factor;
mod kernel;
mod lbfgs;

use faer::prelude::*;
use faer::{Mat, Side};
use rand::seq::index::sample;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{config, InvdynError, Result};
use crate::{Linear, Preorganized, Samples};
pub use kernel::Hyper;
use kernel::{gram, log_marginal_likelihood};

/// Squared scaled distances beyond which a kernel value (`exp(−d²/2)`) is taken as 0.
pub(crate) const UNDERFLOW: f64 = 200.0;

/// A GP's mean function, fitted before it.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeanFunction {
    /// The linear baseline.
    Linear(Box<Linear>),
    /// A known layer (no residual network).
    Known(Box<Preorganized>),
}

impl MeanFunction {
    /// Predictions for every row of `x`.
    ///
    /// # Errors
    /// `x` not a whole number of rows.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<f64>> {
        match self {
            MeanFunction::Linear(m) => m.predict(x),
            MeanFunction::Known(m) => m.predict(x),
        }
    }

    /// Joints of the inputs.
    pub fn dof(&self) -> usize {
        match self {
            MeanFunction::Linear(m) => m.dof(),
            MeanFunction::Known(m) => m.dof(),
        }
    }

    /// Outputs per row.
    pub fn outputs(&self) -> usize {
        match self {
            MeanFunction::Linear(m) => m.outputs(),
            MeanFunction::Known(m) => m.outputs(),
        }
    }
}

/// Settings of a Gaussian-process fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GpSpec {
    /// Training rows up to which the GP is exact; beyond, the sparse (DTC) form.
    pub max_exact: usize,
    /// Inducing rows of the sparse form.
    pub inducing: usize,
    /// Rows on which the hyper-parameters are fitted.
    pub optimize_rows: usize,
    /// L-BFGS iterations of the hyper-parameter fit.
    pub iterations: usize,
    /// Seed of the row subsets.
    pub seed: u64,
}

impl Default for GpSpec {
    fn default() -> Self {
        GpSpec { max_exact: 3000, inducing: 1000, optimize_rows: 500, iterations: 60, seed: 1 }
    }
}

/// One output's GP.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct OutputGp {
    hyper: Hyper,
    y_mean: f64,
    y_scale: f64,
    /// Per basis row (`K⁻¹ y` exact, the DTC weights sparse), in standardised target units.
    weights: Vec<f64>,
    /// The log marginal likelihood of the hyper-parameter fit (per row).
    log_likelihood: f64,
    /// Whether the GP adds to the mean function for this output (switched off when it made
    /// the validation error of the mean function worse).
    active: bool,
}

/// A fitted Gaussian-process model.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "GpFile")]
pub struct GaussianProcess {
    dof: usize,
    outputs: usize,
    spec: GpSpec,
    x_mean: Vec<f64>,
    x_scale: Vec<f64>,
    /// The rows the weights multiply (standardised), `rows × 3 dof`: the training rows
    /// (exact) or the inducing rows (sparse).
    basis: Vec<f64>,
    sparse: bool,
    per_output: Vec<OutputGp>,
    /// The mean function: a known layer fitted before the GP.
    mean: Option<MeanFunction>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GpFile {
    dof: usize,
    outputs: usize,
    spec: GpSpec,
    x_mean: Vec<f64>,
    x_scale: Vec<f64>,
    basis: Vec<f64>,
    sparse: bool,
    per_output: Vec<OutputGp>,
    mean: Option<MeanFunction>,
}

impl TryFrom<GpFile> for GaussianProcess {
    type Error = InvdynError;
    fn try_from(f: GpFile) -> Result<Self> {
        let bad = |message: String| InvdynError::InvalidModel { kind: "gaussian-process", message };
        let din = 3 * f.dof;
        if f.dof == 0 || f.outputs == 0 {
            return Err(bad(format!("dof {} and outputs {} must be ≥ 1", f.dof, f.outputs)));
        }
        if f.x_mean.len() != din || f.x_scale.len() != din || f.basis.len() % din != 0 {
            return Err(bad(format!("x_mean, x_scale and basis rows must have {din} values")));
        }
        let rows = f.basis.len() / din;
        if f.per_output.len() != f.outputs {
            return Err(bad(format!(
                "{} output GPs for {} outputs",
                f.per_output.len(),
                f.outputs
            )));
        }
        for (o, g) in f.per_output.iter().enumerate() {
            if g.weights.len() != rows || g.hyper.log_length.len() != din {
                return Err(bad(format!(
                    "output {}: {} weights and {} length scales; {rows} and {din} expected",
                    o + 1,
                    g.weights.len(),
                    g.hyper.log_length.len()
                )));
            }
            let vals = g.weights.iter().chain(&g.hyper.log_length);
            if vals.chain([&g.y_mean, &g.y_scale]).any(|v| !v.is_finite()) || g.y_scale <= 0.0 {
                return Err(bad(format!("output {}: a non-finite value or scale", o + 1)));
            }
        }
        if f.x_mean.iter().chain(&f.x_scale).chain(&f.basis).any(|v| !v.is_finite())
            || f.x_scale.iter().any(|v| *v <= 0.0)
        {
            return Err(bad("a non-finite value or a scale ≤ 0".into()));
        }
        if let Some(m) = &f.mean {
            if m.dof() != f.dof || m.outputs() != f.outputs {
                return Err(bad("the mean function has other sizes".into()));
            }
        }
        Ok(GaussianProcess {
            dof: f.dof,
            outputs: f.outputs,
            spec: f.spec,
            x_mean: f.x_mean,
            x_scale: f.x_scale,
            basis: f.basis,
            sparse: f.sparse,
            per_output: f.per_output,
            mean: f.mean,
        })
    }
}

/// Row indices of a seeded random subset of at most `k` of `n` (all, in order, when `k ≥ n`).
fn subset(n: usize, k: usize, seed: u64) -> Vec<usize> {
    if k >= n {
        return (0..n).collect();
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut v = sample(&mut rng, n, k).into_vec();
    v.sort_unstable();
    v
}

impl GaussianProcess {
    /// Fits one GP per output on `train` (minus `mean`'s prediction, when a mean function is
    /// given); outputs in parallel, each deterministic.
    ///
    /// # Errors
    /// Bad settings, no rows, a mean function of other sizes, or a kernel matrix that stays
    /// indefinite with jitter.
    pub fn fit(spec: GpSpec, train: &Samples, mean: Option<MeanFunction>) -> Result<Self> {
        if spec.max_exact == 0 || spec.inducing == 0 || spec.optimize_rows < 2 {
            return Err(config("gp", "max_exact, inducing ≥ 1 and optimize_rows ≥ 2 are required"));
        }
        if train.len() < 2 {
            return Err(InvdynError::TooFewRows { rows: train.len(), needed: "2 rows".into() });
        }
        if mean.as_ref().is_some_and(|m| m.dof() != train.dof || m.outputs() != train.outputs) {
            return Err(InvdynError::Mismatch {
                what: "mean function",
                message: "the known layer has other sizes than the data".into(),
            });
        }
        let (din, outs, rows) = (3 * train.dof, train.outputs, train.len());
        let (x_mean, x_scale) = crate::column_moments(&train.x, din);
        let p = Prepared::new(&spec, train, mean.as_ref(), &x_mean, &x_scale)?;
        let opt_rows = subset(rows, spec.optimize_rows, spec.seed);
        let (xs, targets, basis, sparse) = (&p.xs, &p.targets, &p.basis, p.sparse);
        let per_output = (0..outs)
            .into_par_iter()
            .map(|o| {
                let y: Vec<f64> = (0..rows).map(|r| targets[r * outs + o]).collect();
                fit_output(&spec, xs, &y, din, &opt_rows, sparse.then_some(&basis[..]))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(GaussianProcess {
            dof: train.dof,
            outputs: outs,
            spec,
            x_mean,
            x_scale,
            basis: p.basis,
            sparse,
            per_output,
            mean,
        })
    }

    /// The same hyper-parameters and switches, the weights solved again on `train` (a refit
    /// on more rows); with `mean`, a new mean function (e.g. the known layer refitted on the
    /// same rows).
    ///
    /// # Errors
    /// As [`GaussianProcess::fit`].
    pub fn refit(&self, train: &Samples, mean: Option<MeanFunction>) -> Result<Self> {
        if train.dof != self.dof || train.outputs != self.outputs || train.len() < 2 {
            return Err(InvdynError::Mismatch {
                what: "data",
                message: "the data have other columns than the model, or too few rows".into(),
            });
        }
        let mean = mean.or_else(|| self.mean.clone());
        let (din, outs, rows) = (3 * train.dof, train.outputs, train.len());
        // The standardisation the length scales were fitted in.
        let p = Prepared::new(&self.spec, train, mean.as_ref(), &self.x_mean, &self.x_scale)?;
        let (xs, targets, basis, sparse) = (&p.xs, &p.targets, &p.basis, p.sparse);
        let per_output = self
            .per_output
            .par_iter()
            .enumerate()
            .map(|(o, g)| {
                let y: Vec<f64> = (0..rows).map(|r| targets[r * outs + o]).collect();
                let (y_mean, y_scale, ys) = standardized(&y);
                let weights = solve_weights(&g.hyper, xs, &ys, din, sparse.then_some(&basis[..]))?;
                Ok(OutputGp { weights, y_mean, y_scale, ..g.clone() })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(GaussianProcess {
            dof: self.dof,
            outputs: outs,
            spec: self.spec,
            x_mean: self.x_mean.clone(),
            x_scale: self.x_scale.clone(),
            basis: p.basis,
            sparse,
            per_output,
            mean,
        })
    }

    /// Switches output `o`'s GP off (the prediction is the mean function's) or on.
    pub fn set_active(&mut self, o: usize, active: bool) {
        if let Some(g) = self.per_output.get_mut(o) {
            g.active = active;
        }
    }

    /// Whether each output's GP adds to the mean function.
    pub fn active(&self) -> Vec<bool> {
        self.per_output.iter().map(|g| g.active).collect()
    }

    /// The hyper-parameters of each output.
    pub fn hyper_parameters(&self) -> Vec<&Hyper> {
        self.per_output.iter().map(|g| &g.hyper).collect()
    }

    /// The log marginal likelihood per row of each output's hyper-parameter fit.
    pub fn log_likelihoods(&self) -> Vec<f64> {
        self.per_output.iter().map(|g| g.log_likelihood).collect()
    }

    /// Whether the sparse (DTC) form is used.
    pub fn is_sparse(&self) -> bool {
        self.sparse
    }

    /// The mean function, if any.
    pub fn mean_function(&self) -> Option<&MeanFunction> {
        self.mean.as_ref()
    }

    /// Joints of the inputs.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Outputs per row.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// Predictive means for every row of `x` (`rows × 3 dof`).
    ///
    /// # Errors
    /// `x` not a whole number of rows.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<f64>> {
        let din = 3 * self.dof;
        let rows = crate::samples::input_rows(x, self.dof)?;
        let mut out = vec![0.0; rows * self.outputs];
        let mut p = self.row_predictor();
        for (row, o) in x.chunks_exact(din).zip(out.chunks_exact_mut(self.outputs)) {
            p.predict_row(row, o)?;
        }
        Ok(out)
    }

    /// A predictor of single rows, allocation-free once made: the basis rows divided by each
    /// output's length scales, so that a kernel value is one exp of a squared distance.
    pub fn row_predictor(&self) -> GpRows {
        let din = 3 * self.dof;
        let scaled = self
            .per_output
            .iter()
            .map(|g| {
                let inv: Vec<f64> = g.hyper.log_length.iter().map(|l| (-l).exp()).collect();
                let b = self.basis.iter().enumerate().map(|(i, v)| v * inv[i % din]).collect();
                ScaledOutput {
                    inv,
                    basis: b,
                    weight: g.y_scale * (2.0 * g.hyper.log_signal).exp(),
                    weights: g.weights.clone(),
                    y_mean: g.y_mean,
                    active: g.active,
                }
            })
            .collect();
        GpRows {
            din,
            x_mean: self.x_mean.clone(),
            x_scale: self.x_scale.clone(),
            scaled,
            mean: self.mean.as_ref().map(|m| Box::new(MeanRows::new(m))),
            xs: vec![0.0; din],
        }
    }
}

/// One output's GP as [`GpRows`] evaluates it.
#[derive(Debug, Clone)]
struct ScaledOutput {
    inv: Vec<f64>,
    basis: Vec<f64>,
    weight: f64,
    weights: Vec<f64>,
    y_mean: f64,
    active: bool,
}

/// A mean function's predictor of single rows.
#[derive(Debug, Clone)]
enum MeanRows {
    Linear(Box<Linear>),
    Known(Box<Preorganized>, Box<crate::PreorganizedWorkspace>),
}

impl MeanRows {
    fn new(m: &MeanFunction) -> Self {
        match m {
            MeanFunction::Linear(l) => MeanRows::Linear(l.clone()),
            MeanFunction::Known(k) => MeanRows::Known(k.clone(), Box::new(k.workspace())),
        }
    }

    fn predict_row(&mut self, row: &[f64], out: &mut [f64]) -> Result<()> {
        match self {
            MeanRows::Linear(l) => l.predict_row(row, out),
            MeanRows::Known(k, ws) => k.predict_into(ws, row, out)?,
        }
        Ok(())
    }
}

/// A GP's predictor of single rows ([`GaussianProcess::row_predictor`]).
#[derive(Debug, Clone)]
pub struct GpRows {
    din: usize,
    x_mean: Vec<f64>,
    x_scale: Vec<f64>,
    scaled: Vec<ScaledOutput>,
    mean: Option<Box<MeanRows>>,
    xs: Vec<f64>,
}

impl GpRows {
    /// The predictive mean of one row `(q, q̇, q̈)` into `out`, allocation-free.
    ///
    /// # Errors
    /// Those of the mean function's prediction (wrong lengths).
    pub fn predict_row(&mut self, row: &[f64], out: &mut [f64]) -> Result<()> {
        match self.mean.as_mut() {
            Some(m) => m.predict_row(row, out)?,
            None => out.iter_mut().for_each(|v| *v = 0.0),
        }
        let din = self.din;
        for (o, g) in self.scaled.iter().enumerate() {
            if !g.active {
                continue;
            }
            for d in 0..din {
                self.xs[d] = (row[d] - self.x_mean[d]) / self.x_scale[d] * g.inv[d];
            }
            let mut f = 0.0;
            for (b, w) in g.basis.chunks_exact(din).zip(&g.weights) {
                let d2: f64 = self.xs.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum();
                // Past e⁻⁷⁰⁰ the term is below 1e-304 of the weight, and libm's exp takes a
                // slow path near underflow: far rows are skipped.
                if d2 < UNDERFLOW {
                    f += w * (-0.5 * d2).exp();
                }
            }
            out[o] += g.y_mean + g.weight * f;
        }
        Ok(())
    }
}

/// `(mean, scale, (y − mean) / scale)` of one output's targets (a constant output gets
/// scale 1).
fn standardized(y: &[f64]) -> (f64, f64, Vec<f64>) {
    let (m, sd) = crate::column_moments(y, 1);
    (m[0], sd[0], y.iter().map(|v| (v - m[0]) / sd[0]).collect())
}

/// What fitting and refitting share: the standardised inputs, the targets less the mean
/// function, and the basis rows (every row, or the seeded inducing rows past `max_exact`).
struct Prepared {
    xs: Vec<f64>,
    targets: Vec<f64>,
    basis: Vec<f64>,
    sparse: bool,
}

impl Prepared {
    fn new(
        spec: &GpSpec,
        train: &Samples,
        mean: Option<&MeanFunction>,
        x_mean: &[f64],
        x_scale: &[f64],
    ) -> Result<Self> {
        let (din, rows) = (3 * train.dof, train.len());
        let xs: Vec<f64> = train
            .x
            .iter()
            .enumerate()
            .map(|(i, v)| (v - x_mean[i % din]) / x_scale[i % din])
            .collect();
        let targets = match mean {
            Some(m) => {
                let p = m.predict(&train.x)?;
                train.y.iter().zip(&p).map(|(y, p)| y - p).collect()
            }
            None => train.y.clone(),
        };
        let sparse = rows > spec.max_exact;
        let basis = if sparse {
            subset(rows, spec.inducing, spec.seed ^ 0x5eed)
                .iter()
                .flat_map(|&r| xs[r * din..(r + 1) * din].iter().copied())
                .collect()
        } else {
            xs.clone()
        };
        Ok(Prepared { xs, targets, basis, sparse })
    }
}

/// One output: hyper-parameters by L-BFGS on the subset `opt_rows`, then the weights on all
/// rows (exact) or the inducing `sparse` rows.
fn fit_output(
    spec: &GpSpec,
    xs: &[f64],
    y: &[f64],
    din: usize,
    opt_rows: &[usize],
    sparse: Option<&[f64]>,
) -> Result<OutputGp> {
    let _clean = crate::simd::CleanUpperOnDrop;
    let (y_mean, y_scale, ys) = standardized(y);
    let sx: Vec<f64> =
        opt_rows.iter().flat_map(|&r| xs[r * din..(r + 1) * din].iter().copied()).collect();
    let sy: Vec<f64> = opt_rows.iter().map(|&r| ys[r]).collect();
    let start = Hyper::start(din);
    let n = sy.len() as f64;
    let mut work = kernel::Work::new(sy.len());
    let mut objective = |p: &[f64], g: &mut [f64]| -> f64 {
        let h = Hyper::from_vector(p);
        match log_marginal_likelihood(&h, &sx, &sy, din, Some(g), &mut work) {
            Ok(l) => {
                g.iter_mut().for_each(|v| *v = -*v / n);
                -l / n
            }
            Err(_) => f64::INFINITY,
        }
    };
    let p = lbfgs::minimize(&mut objective, start.to_vector(), spec.iterations, Hyper::bounds(din));
    let hyper = Hyper::from_vector(&p);
    let log_likelihood = log_marginal_likelihood(&hyper, &sx, &sy, din, None, &mut work)? / n;
    let weights = solve_weights(&hyper, xs, &ys, din, sparse)?;
    Ok(OutputGp { hyper, y_mean, y_scale, weights, log_likelihood, active: true })
}

/// `α = (K + σ_n² I)⁻¹ y` (exact), or the DTC weights `(σ_n² K_mm + K_mn K_nm)⁻¹ K_mn y` on
/// the inducing rows `sparse`.
fn solve_weights(
    h: &Hyper,
    xs: &[f64],
    y: &[f64],
    din: usize,
    sparse: Option<&[f64]>,
) -> Result<Vec<f64>> {
    let _clean = crate::simd::CleanUpperOnDrop;
    let noise = h.noise_variance();
    let Some(z) = sparse else {
        let llt = cholesky_with_jitter(gram(h, xs, xs, din, noise))?;
        let w = llt.solve(Mat::from_fn(y.len(), 1, |r, _| y[r]));
        return Ok((0..w.nrows()).map(|r| w[(r, 0)]).collect());
    };
    // The stable form (as GPflow's SGPR): K_mm = L Lᵀ, A = L⁻¹ K_mn / σ_n, B = I + A Aᵀ = L_B L_Bᵀ,
    // c = L_B⁻¹ A y / σ_n; the weights on k(x, Z) are L⁻ᵀ L_B⁻ᵀ c.
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    let sn = noise.sqrt();
    let m = z.len() / din;
    let l = cholesky_with_jitter(gram(h, z, z, din, 0.0))?;
    let mut a = gram(h, z, xs, din, 0.0);
    solve_lower_triangular_in_place(l.L(), a.as_mut(), Par::Seq);
    for col in a.col_iter_mut() {
        col.iter_mut().for_each(|v| *v /= sn);
    }
    let mut b = &a * a.transpose();
    for i in 0..m {
        b[(i, i)] += 1.0;
    }
    let lb = cholesky_with_jitter(b)?;
    let mut c = &a * Mat::from_fn(y.len(), 1, |r, _| y[r] / sn);
    solve_lower_triangular_in_place(lb.L(), c.as_mut(), Par::Seq);
    solve_upper_triangular_in_place(lb.L().transpose(), c.as_mut(), Par::Seq);
    solve_upper_triangular_in_place(l.L().transpose(), c.as_mut(), Par::Seq);
    Ok((0..m).map(|r| c[(r, 0)]).collect())
}

/// The Cholesky factor of `a`, adding diagonal jitter (1e-10 … 1e-4 of the mean diagonal)
/// while it is not positive definite.
pub(crate) fn cholesky_with_jitter(mut a: Mat<f64>) -> Result<faer::linalg::solvers::Llt<f64>> {
    let n = a.nrows();
    let mean_diag = (0..n).map(|i| a[(i, i)]).sum::<f64>() / n.max(1) as f64;
    let mut added = 0.0;
    for k in 0..=6 {
        if let Ok(l) = a.llt(Side::Lower) {
            return Ok(l);
        }
        let jitter = mean_diag.abs().max(1e-300) * 10f64.powi(-10 + k);
        for i in 0..n {
            a[(i, i)] += jitter - added;
        }
        added = jitter;
    }
    Err(InvdynError::Numerical {
        what: "Gaussian process",
        message: "the kernel matrix is not positive definite, even with jitter".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::kernel::{log_marginal_likelihood, Hyper};
    use super::{GaussianProcess, GpSpec};
    use crate::Samples;
    use nalgebra::{DMatrix, DVector};

    fn data(rows: usize) -> Samples {
        let mut s = Samples { dof: 1, outputs: 1, x: vec![], y: vec![] };
        for r in 0..rows {
            let t = r as f64 * 0.37;
            let x = [t.sin(), (1.7 * t).cos(), (0.3 * t).sin() * 2.0];
            s.y.push(x[0] * 2.0 - x[1] * x[2] + 0.05 * (13.0 * t).sin());
            s.x.extend(x);
        }
        s
    }

    #[test]
    fn likelihood_gradient_matches_finite_differences() {
        let s = data(25);
        let h = Hyper { log_length: vec![0.2, -0.3, 0.5], log_signal: 0.1, log_noise: -1.5 };
        let mut g = vec![0.0; 5];
        let w = &mut super::kernel::Work::new(s.len());
        log_marginal_likelihood(&h, &s.x, &s.y, 3, Some(&mut g), w).unwrap();
        let p = h.to_vector();
        for k in 0..5 {
            let e = 1e-6;
            let (mut a, mut b) = (p.clone(), p.clone());
            a[k] += e;
            b[k] -= e;
            let fa = log_marginal_likelihood(&Hyper::from_vector(&a), &s.x, &s.y, 3, None, w);
            let fb = log_marginal_likelihood(&Hyper::from_vector(&b), &s.x, &s.y, 3, None, w);
            let (fa, fb) = (fa.unwrap(), fb.unwrap());
            let fd = (fa - fb) / (2.0 * e);
            assert!((fd - g[k]).abs() < 1e-6 * fd.abs().max(1.0), "{k}: {fd} vs {}", g[k]);
        }
    }

    #[test]
    fn the_kept_buffers_give_faer_s_factor_solve_and_inverse_to_the_bit() {
        use super::factor::Factor;
        use faer::linalg::solvers::{DenseSolveCore, Solve};
        use faer::{Mat, MatRef, Side};
        // Positive definite at sizes from one to past faer's blocking, and a rank-3 matrix
        // that needs jitter.
        for (n, ridge) in [(1, 0.1), (7, 0.1), (130, 0.1), (40, 0.0)] {
            let x = |i: usize, d: usize| ((i * 3 + d) as f64 * 0.77).sin();
            let a = Mat::from_fn(n, n, |i, j| {
                (0..3).map(|d| x(i, d) * x(j, d)).sum::<f64>() + if i == j { ridge } else { 0.0 }
            });
            // The rank-3 case does need the jitter.
            assert_eq!(a.llt(Side::Lower).is_err(), ridge == 0.0, "n = {n}");
            let llt = super::cholesky_with_jitter(a.clone()).unwrap();
            let rhs = Mat::from_fn(n, 1, |i, _| (i as f64 * 1.3).cos());
            let (want_x, want_inv) = (llt.solve(&rhs), llt.inverse());
            let mut f = Factor::new(n);
            // A different matrix first: the buffers hold its numbers when `a` comes.
            f.factor(Mat::<f64>::identity(n, n).as_ref()).unwrap();
            let _ = f.inverse();
            f.factor(a.as_ref()).unwrap();
            let bits = |m: MatRef<'_, f64>| -> Vec<u64> {
                (0..m.ncols())
                    .flat_map(|j| (0..m.nrows()).map(move |i| m[(i, j)].to_bits()))
                    .collect()
            };
            assert_eq!(bits(f.l()), bits(llt.L()), "factor, n = {n}");
            let mut got_x = rhs.clone();
            f.solve_in_place(got_x.as_mut());
            assert_eq!(bits(got_x.as_ref()), bits(want_x.as_ref()), "solve, n = {n}");
            assert_eq!(bits(f.inverse().as_ref()), bits(want_inv.as_ref()), "inverse, n = {n}");
        }
    }

    #[test]
    fn prediction_equals_the_closed_form_posterior_mean() {
        let s = data(12);
        let gp =
            GaussianProcess::fit(GpSpec { iterations: 5, ..GpSpec::default() }, &s, None).unwrap();
        let h = gp.hyper_parameters()[0].clone();
        let (mean, scale) = crate::column_moments(&s.x, 3);
        let z = |x: &[f64]| -> Vec<f64> { (0..3).map(|d| (x[d] - mean[d]) / scale[d]).collect() };
        let n = s.len();
        let k = DMatrix::from_fn(n, n, |i, j| {
            h.kernel(&z(s.row(i)), &z(s.row(j))) + if i == j { h.noise_variance() } else { 0.0 }
        });
        let ym = s.y.iter().sum::<f64>() / n as f64;
        let alpha =
            k.cholesky().unwrap().solve(&DVector::from_iterator(n, s.y.iter().map(|y| y - ym)));
        let star = [0.3, -0.2, 0.9];
        let ks = DVector::from_iterator(n, (0..n).map(|i| h.kernel(&z(&star), &z(s.row(i)))));
        let want = ym + ks.dot(&alpha);
        let got = gp.predict(&star).unwrap()[0];
        assert!((got - want).abs() < 1e-9 * want.abs().max(1.0), "{got} vs {want}");
        // The fit raised the likelihood above its start.
        let (ysd, ymean) = {
            let sd = (s.y.iter().map(|y| (y - ym).powi(2)).sum::<f64>() / n as f64).sqrt();
            (sd, ym)
        };
        let xs: Vec<f64> = (0..n).flat_map(|r| z(s.row(r))).collect();
        let ys: Vec<f64> = s.y.iter().map(|y| (y - ymean) / ysd).collect();
        let w = &mut super::kernel::Work::new(n);
        let start = log_marginal_likelihood(&Hyper::start(3), &xs, &ys, 3, None, w).unwrap();
        let end = log_marginal_likelihood(&h, &xs, &ys, 3, None, w).unwrap();
        assert!(end > start, "{end} ≤ {start}");
    }

    #[test]
    fn sparse_form_with_every_row_inducing_equals_the_exact_one() {
        let s = data(40);
        let spec = GpSpec { iterations: 10, ..GpSpec::default() };
        let exact = GaussianProcess::fit(spec, &s, None).unwrap();
        let sparse =
            GaussianProcess::fit(GpSpec { max_exact: 10, inducing: 40, ..spec }, &s, None).unwrap();
        assert!(sparse.is_sparse() && !exact.is_sparse());
        let x = [0.1, 0.4, -0.5, 0.7, -0.9, 0.2];
        let (a, b) = (exact.predict(&x).unwrap(), sparse.predict(&x).unwrap());
        for (p, q) in a.iter().zip(&b) {
            assert!((p - q).abs() < 1e-5 * p.abs().max(1.0), "{p} vs {q}");
        }
    }
}
