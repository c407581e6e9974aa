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
        let d = self.spec.features;
        let rows = data.len();
        let mut zm = DMatrix::<f64>::zeros(rows, d);
        let mut t = DMatrix::<f64>::zeros(rows, data.outputs);
        let mut z = vec![0.0; d];
        for r in 0..rows {
            self.features_of(data.row(r), &mut z);
            for k in 0..d {
                zm[(r, k)] = z[k];
            }
            for o in 0..data.outputs {
                t[(r, o)] = data.target(r)[o] - self.y_mean[o];
            }
        }
        let a = zm.tr_mul(&zm) + DMatrix::<f64>::identity(d, d) * self.spec.ridge;
        let b = zm.tr_mul(&t);
        let chol = a.cholesky().ok_or_else(|| InvdynError::Numerical {
            what: "random features",
            message: "the feature covariance is not positive definite".into(),
        })?;
        let w = chol.solve(&b);
        for k in 0..d {
            for o in 0..data.outputs {
                self.weights[k * data.outputs + o] = w[(k, o)];
            }
        }
        self.precision_inverse = Some(chol.inverse());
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

    /// One recursive-least-squares update from a sample.
    fn update(&mut self, z: &[f64], target: &[f64], pz: &mut [f64], pred: &mut [f64]) {
        let d = self.spec.features;
        let ridge = self.spec.ridge;
        let p =
            self.precision_inverse.get_or_insert_with(|| DMatrix::identity(d, d) * (1.0 / ridge));
        // P is symmetric: P z = Pᵀ z, column by column (contiguous in memory).
        for (i, v) in pz.iter_mut().enumerate() {
            *v = p.column(i).iter().zip(z).map(|(a, b)| a * b).sum();
        }
        let denom = 1.0 + z.iter().zip(pz.iter()).map(|(a, b)| a * b).sum::<f64>();
        for j in 0..d {
            let c = pz[j] / denom;
            for i in 0..d {
                p[(i, j)] -= pz[i] * c;
            }
        }
        let no = self.outputs;
        self.combine(z, pred);
        for k in 0..d {
            let gain = pz[k] / denom;
            for o in 0..no {
                self.weights[k * no + o] += gain * (target[o] - pred[o]);
            }
        }
    }

    /// Over `data` in order: predict each row, then learn from it. The report's predictions
    /// are those made before each update (the protocol of incremental learning on a stream).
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
        let d = self.spec.features;
        let (mut z, mut pz) = (vec![0.0; d], vec![0.0; d]);
        let mut pred = vec![0.0; self.outputs];
        let mut predictions = Vec::with_capacity(data.y.len());
        for r in 0..data.len() {
            self.features_of(data.row(r), &mut z);
            self.combine(&z, &mut pred);
            predictions.extend_from_slice(&pred);
            self.update(&z, data.target(r), &mut pz, &mut pred);
        }
        let nmse = crate::nmse(&data.y, &predictions, self.outputs);
        Ok(StreamReport { predictions, nmse })
    }
}
