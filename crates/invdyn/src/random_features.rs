//! Random Fourier features with (recursive) least squares: the sparse-spectrum GP regression
//! used for incremental inverse-dynamics learning on streams (predict, then update).

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::error::{config, InvdynError, Result};
use crate::Samples;

/// Settings of a random-feature regression.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureSpec {
    /// Number of random features `D` (cos features; the cost of an update is `O(D²)`).
    pub features: usize,
    /// Length scale of the Gaussian kernel, in standardised input units.
    pub length_scale: f64,
    /// Ridge λ (the GP's noise-to-signal ratio).
    pub ridge: f64,
    /// Seed of the frequencies and phases.
    pub seed: u64,
}

impl Default for FeatureSpec {
    fn default() -> Self {
        FeatureSpec { features: 500, length_scale: 2.0, ridge: 1e-3, seed: 1 }
    }
}

/// What a predict-then-update pass over a stream gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StreamReport {
    /// The prediction made for each row before learning from it (`rows × outputs`).
    pub predictions: Vec<f64>,
    /// nMSE per output of those predictions.
    pub nmse: Vec<f64>,
}

/// `y ≈ Wᵀ z(x)`, `z(x) = √(2/D) cos(Ω x̃ + b)` on standardised inputs `x̃`, with `Ω`
/// Gaussian (scale 1/length) and `b` uniform in `[0, 2π)`: a Gaussian-kernel regression
/// with a fixed budget, trainable in batch or one sample at a time.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "FeatureFile")]
pub struct FeatureRegression {
    dof: usize,
    outputs: usize,
    spec: FeatureSpec,
    x_mean: Vec<f64>,
    x_scale: Vec<f64>,
    y_mean: Vec<f64>,
    /// `D × outputs`, row-major.
    weights: Vec<f64>,
    /// Rows of the fit (for the on-line prior of a model read from a file).
    #[serde(default)]
    fitted_rows: usize,
    /// The inverse of `ZᵀZ + λI` for recursive updates (not stored in files; a loaded model
    /// restarts it from the ridge prior).
    #[serde(skip)]
    precision_inverse: Option<DMatrix<f64>>,
    #[serde(skip)]
    omega: Vec<f64>,
    #[serde(skip)]
    phase: Vec<f64>,
}

/// What a model file holds; the frequencies and phases are drawn again from the seed.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FeatureFile {
    dof: usize,
    outputs: usize,
    spec: FeatureSpec,
    x_mean: Vec<f64>,
    x_scale: Vec<f64>,
    y_mean: Vec<f64>,
    weights: Vec<f64>,
    #[serde(default)]
    fitted_rows: usize,
}

impl TryFrom<FeatureFile> for FeatureRegression {
    type Error = InvdynError;
    fn try_from(f: FeatureFile) -> Result<Self> {
        let bad = |message: String| InvdynError::InvalidModel { kind: "random-feature", message };
        let din = 3 * f.dof;
        if f.dof == 0
            || f.spec.features == 0
            || !(f.spec.length_scale > 0.0)
            || f.x_mean.len() != din
            || f.x_scale.len() != din
            || f.y_mean.len() != f.outputs
            || f.weights.len() != f.spec.features * f.outputs
        {
            return Err(bad("sizes do not match its settings".into()));
        }
        let all = f.x_mean.iter().chain(&f.x_scale).chain(&f.y_mean).chain(&f.weights);
        if let Some(v) = all.clone().find(|v| !v.is_finite()) {
            return Err(bad(format!("a non-finite value ({v})")));
        }
        let mut m = FeatureRegression {
            dof: f.dof,
            outputs: f.outputs,
            spec: f.spec,
            x_mean: f.x_mean,
            x_scale: f.x_scale,
            y_mean: f.y_mean,
            weights: f.weights,
            fitted_rows: f.fitted_rows,
            precision_inverse: None,
            omega: vec![],
            phase: vec![],
        };
        m.draw();
        Ok(m)
    }
}

impl FeatureRegression {
    /// Fits by ridge regression on `data`.
    ///
    /// # Errors
    /// Bad settings or empty data.
    pub fn fit(spec: FeatureSpec, data: &Samples) -> Result<Self> {
        if spec.features == 0 || !(spec.length_scale > 0.0) || !(spec.ridge > 0.0) {
            return Err(config(
                "features",
                "features ≥ 1, length scale > 0 and ridge > 0 are required",
            ));
        }
        if data.is_empty() {
            return Err(InvdynError::TooFewRows { rows: 0, needed: "no rows to fit".into() });
        }
        let din = 3 * data.dof;
        let (x_mean, x_scale) = crate::column_moments(&data.x, din);
        let (y_mean, _) = crate::column_moments(&data.y, data.outputs);
        let mut m = FeatureRegression {
            dof: data.dof,
            outputs: data.outputs,
            spec,
            x_mean,
            x_scale,
            y_mean,
            weights: vec![0.0; spec.features * data.outputs],
            fitted_rows: 0,
            precision_inverse: None,
            omega: vec![],
            phase: vec![],
        };
        m.draw();
        m.solve(data)?;
        Ok(m)
    }

    /// Ridge regression on `data` with this model's features and standardisation (so that
    /// it equals the recursive updates over the same rows from the ridge prior).
    ///
    /// # Errors
    /// Data with other columns.
    pub fn refit(&self, data: &Samples) -> Result<Self> {
        if data.dof != self.dof || data.outputs != self.outputs {
            return Err(InvdynError::Mismatch {
                what: "data",
                message: "the data have other columns than the model".into(),
            });
        }
        let mut m = self.clone();
        m.solve(data)?;
        Ok(m)
    }

    fn solve(&mut self, data: &Samples) -> Result<()> {
        use faer::linalg::solvers::DenseSolveCore;
        use faer::prelude::*;
        let _clean = crate::simd::CleanUpperOnDrop;
        let d = self.spec.features;
        let (rows, outs) = (data.len(), data.outputs);
        let mut zrows = vec![0.0; rows * d];
        for (r, z) in zrows.chunks_exact_mut(d.max(1)).enumerate().take(rows) {
            self.features_of(data.row(r), z);
        }
        let zm = faer::Mat::<f64>::from_fn(rows, d, |r, k| zrows[r * d + k]);
        let t = faer::Mat::<f64>::from_fn(rows, outs, |r, o| data.target(r)[o] - self.y_mean[o]);
        // The normal equations by faer's blocked products (nalgebra's `tr_mul` is one dot
        // product per entry: a tenth of the speed at D = 1000).
        let mut a = zm.transpose() * &zm;
        for k in 0..d {
            a[(k, k)] += self.spec.ridge;
        }
        let b = zm.transpose() * &t;
        let llt = a.llt(faer::Side::Lower).map_err(|_| InvdynError::Numerical {
            what: "random features",
            message: "the feature covariance is not positive definite".into(),
        })?;
        let w = llt.solve(&b);
        for k in 0..d {
            for o in 0..outs {
                self.weights[k * outs + o] = w[(k, o)];
            }
        }
        self.fitted_rows = rows;
        let inv = llt.inverse();
        self.precision_inverse = Some(DMatrix::from_fn(d, d, |i, j| inv[(i, j)]));
        Ok(())
    }

    /// Joints of the inputs.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Outputs per row.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    fn draw(&mut self) {
        let din = 3 * self.dof;
        let d = self.spec.features;
        let mut rng = ChaCha8Rng::seed_from_u64(self.spec.seed);
        self.omega = (0..d * din)
            .map(|_| {
                let g: f64 = StandardNormal.sample(&mut rng);
                g / self.spec.length_scale
            })
            .collect();
        self.phase = (0..d).map(|_| rng.random_range(0.0..std::f64::consts::TAU)).collect();
    }

    /// The prediction of one row `(q, q̇, q̈)` into `out`, with `z` (`features` values) as
    /// scratch: allocation-free; the lengths are the caller's to check.
    pub fn predict_row(&self, row: &[f64], z: &mut [f64], out: &mut [f64]) {
        self.features_of(row, z);
        self.combine(z, out);
    }

    /// Random features per row.
    pub fn features(&self) -> usize {
        self.spec.features
    }

    fn features_of(&self, x: &[f64], z: &mut [f64]) {
        let din = 3 * self.dof;
        let d = self.spec.features;
        let norm = (2.0 / d as f64).sqrt();
        for k in 0..d {
            let w = &self.omega[k * din..(k + 1) * din];
            let mut a = self.phase[k];
            for i in 0..din {
                a += w[i] * (x[i] - self.x_mean[i]) / self.x_scale[i];
            }
            z[k] = norm * a.cos();
        }
    }

    /// Predictions for every row of `x` (`rows × 3 dof`).
    ///
    /// # Errors
    /// `x` not a whole number of rows.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<f64>> {
        let me = self;
        let din = 3 * self.dof;
        let rows = crate::samples::input_rows(x, self.dof)?;
        let mut z = vec![0.0; self.spec.features];
        let mut out = vec![0.0; rows * self.outputs];
        for r in 0..rows {
            me.features_of(&x[r * din..(r + 1) * din], &mut z);
            me.combine(&z, &mut out[r * self.outputs..(r + 1) * self.outputs]);
        }
        Ok(out)
    }

    fn combine(&self, z: &[f64], out: &mut [f64]) {
        let no = self.outputs;
        out.copy_from_slice(&self.y_mean);
        for (k, &zk) in z.iter().enumerate() {
            for o in 0..no {
                out[o] += zk * self.weights[k * no + o];
            }
        }
    }

    /// Buffers of [`FeatureRegression::learn_row`] (and of single-row predictions).
    pub fn online_scratch(&self) -> FeatureScratch {
        let d = self.spec.features;
        FeatureScratch { z: vec![0.0; d], pz: vec![0.0; d], pred: vec![0.0; self.outputs] }
    }

    /// Makes the recursive least squares ready: a model fitted in this process keeps
    /// `(ZᵀZ + λI)⁻¹` of its fit; a model read from a file (which does not store its `D²`
    /// values) starts from the isotropic approximation `(λ + N/D)⁻¹ I` of it about its fitted
    /// weights (`N` rows fitted, `|z|² ≈ 1`: the fit's rows weigh about as much as as many
    /// new ones). Allocates `D²` values once.
    pub fn prepare_online(&mut self) {
        if self.precision_inverse.is_none() {
            let d = self.spec.features;
            let prior = self.spec.ridge + self.fitted_rows as f64 / d as f64;
            self.precision_inverse = Some(DMatrix::identity(d, d) * (1.0 / prior));
        }
    }

    /// Whether [`FeatureRegression::prepare_online`] has been done.
    pub fn is_online(&self) -> bool {
        self.precision_inverse.is_some()
    }

    /// Learns one row `(q, q̇, q̈) → y` by recursive least squares with forgetting factor
    /// `forgetting` in `(0, 1]` (1: none): `k = P z / (λ + zᵀPz)`, `w ← w + k (y − ŷ)ᵀ`,
    /// `P ← (P − k zᵀP) / λ`, on `P`'s lower triangle. Allocation-free after
    /// [`FeatureRegression::prepare_online`] (done here if it was not). A non-finite row is
    /// skipped; the lengths are the caller's to check.
    pub fn learn_row(&mut self, row: &[f64], y: &[f64], forgetting: f64, s: &mut FeatureScratch) {
        if row.iter().chain(y).any(|v| !v.is_finite()) {
            return;
        }
        self.prepare_online();
        let d = self.spec.features;
        let no = self.outputs;
        self.features_of(row, &mut s.z);
        self.combine(&s.z, &mut s.pred);
        let Some(p) = self.precision_inverse.as_mut() else { return };
        s.pz.fill(0.0);
        let ps = p.as_mut_slice();
        for j in 0..d {
            lower_column_product(&ps[j * d..(j + 1) * d], j, &s.z, &mut s.pz);
        }
        let lambda = forgetting.clamp(f64::MIN_POSITIVE, 1.0);
        let denom = lambda + s.z.iter().zip(&s.pz).map(|(a, b)| a * b).sum::<f64>();
        for k in 0..d {
            let gain = s.pz[k] / denom;
            for o in 0..no {
                self.weights[k * no + o] += gain * (y[o] - s.pred[o]);
            }
        }
        for j in 0..d {
            let col = &mut ps[j * d..(j + 1) * d];
            let c = s.pz[j] / denom;
            for (x, &v) in col[j..].iter_mut().zip(&s.pz[j..]) {
                *x = (*x - v * c) / lambda;
            }
        }
    }

    /// Over `data` in order: predict each row, then learn from it by recursive least squares.
    /// The report's predictions are those made before each update (the protocol of
    /// incremental learning on a stream).
    ///
    /// `P = (ZᵀZ + λI)⁻¹` is symmetric and only its lower triangle is read and written; each
    /// row's rank-one update `P ← P − P z zᵀ P / (1 + zᵀ P z)` and the next row's `P z` share
    /// one pass over it (at `D` = 1000, `P` is 8 MB: the passes are memory-bound, and three
    /// full ones a row were the whole cost).
    ///
    /// # Errors
    /// Data with other columns.
    pub fn stream(&mut self, data: &Samples) -> Result<StreamReport> {
        if data.dof != self.dof || data.outputs != self.outputs {
            return Err(InvdynError::Mismatch {
                what: "stream",
                message: "the stream has other columns than the model".into(),
            });
        }
        let (d, no, rows) = (self.spec.features, self.outputs, data.len());
        let ridge = self.spec.ridge;
        let mut p = self
            .precision_inverse
            .take()
            .unwrap_or_else(|| DMatrix::identity(d, d) * (1.0 / ridge));
        let (mut z, mut z_next) = (vec![0.0; d], vec![0.0; d]);
        let (mut pz, mut pz_next) = (vec![0.0; d], vec![0.0; d]);
        let mut pred = vec![0.0; no];
        let mut predictions = Vec::with_capacity(data.y.len());
        if rows > 0 {
            self.features_of(data.row(0), &mut z);
            for j in 0..d {
                lower_column_product(&p.as_slice()[j * d..(j + 1) * d], j, &z, &mut pz);
            }
        }
        for r in 0..rows {
            self.combine(&z, &mut pred);
            predictions.extend_from_slice(&pred);
            let denom = 1.0 + z.iter().zip(&pz).map(|(a, b)| a * b).sum::<f64>();
            let target = data.target(r);
            for k in 0..d {
                let gain = pz[k] / denom;
                for o in 0..no {
                    self.weights[k * no + o] += gain * (target[o] - pred[o]);
                }
            }
            let next = r + 1 < rows;
            if next {
                self.features_of(data.row(r + 1), &mut z_next);
            }
            pz_next.fill(0.0);
            let ps = p.as_mut_slice();
            for j in 0..d {
                let col = &mut ps[j * d..(j + 1) * d];
                let c = pz[j] / denom;
                for (x, &v) in col[j..].iter_mut().zip(&pz[j..]) {
                    *x -= v * c;
                }
                if next {
                    lower_column_product(col, j, &z_next, &mut pz_next);
                }
            }
            std::mem::swap(&mut z, &mut z_next);
            std::mem::swap(&mut pz, &mut pz_next);
        }
        self.precision_inverse = Some(p);
        let nmse = crate::nmse(&data.y, &predictions, self.outputs);
        Ok(StreamReport { predictions, nmse })
    }
}

/// Buffers of [`FeatureRegression::learn_row`]: the features, `P z` and the prediction.
#[derive(Debug, Clone)]
pub struct FeatureScratch {
    z: Vec<f64>,
    pz: Vec<f64>,
    pred: Vec<f64>,
}

impl FeatureScratch {
    /// The features buffer, for single-row predictions.
    pub fn features_mut(&mut self) -> &mut [f64] {
        &mut self.z
    }
}

/// Column `j` of a symmetric matrix held in its lower triangle (`col[i]`, `i ≥ j`) added to
/// `out = P z`: `out[i] += P_ij z_j` below the diagonal and `out[j] += Σ_{i>j} P_ij z_i` (its
/// mirror image), the sum over four independent partial sums.
fn lower_column_product(col: &[f64], j: usize, z: &[f64], out: &mut [f64]) {
    let zj = z[j];
    out[j] += col[j] * zj;
    let (c, zs, o) = (&col[j + 1..], &z[j + 1..], &mut out[j + 1..]);
    let mut acc = [0.0; 4];
    let split = c.len() / 4 * 4;
    for ((cc, zz), oo) in
        c[..split].chunks_exact(4).zip(zs.chunks_exact(4)).zip(o.chunks_exact_mut(4))
    {
        for l in 0..4 {
            oo[l] += cc[l] * zj;
            acc[l] += cc[l] * zz[l];
        }
    }
    for k in split..c.len() {
        o[k] += c[k] * zj;
        acc[0] += c[k] * zs[k];
    }
    out[j] += (acc[0] + acc[1]) + (acc[2] + acc[3]);
}
