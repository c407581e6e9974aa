//! The preorganized model: a known-function layer beside a residual network, trained jointly.

use nalgebra::{DMatrix, DVector};
use neuromotor_nn::{
    Activation, Adam, DeltaBarDelta, Init, LevenbergMarquardt, Momentum, Network, NetworkBuilder,
    Optimizer, Sgd, Source,
};
use serde::{Deserialize, Serialize};

use super::known::KnownLayer;
use super::Samples;
use crate::error::{config, ControlError, Result};

/// The residual network: dense hidden layers with biases, a linear output layer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResidualSpec {
    /// Units per hidden layer (at least one layer).
    pub hidden: Vec<usize>,
    /// Hidden activation (sigmoid as in Tsuji & Ito, or tanh).
    pub activation: Activation,
}

impl Default for ResidualSpec {
    /// Two tanh layers of 32.
    fn default() -> Self {
        ResidualSpec { hidden: vec![32, 32], activation: Activation::Tanh }
    }
}

/// A first-order optimizer of `neuromotor-nn` and its settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum OptimizerKind {
    /// Gradient descent.
    Sgd {
        /// Learning rate.
        lr: f64,
    },
    /// Gradient descent with momentum.
    Momentum {
        /// Learning rate.
        lr: f64,
        /// Momentum β.
        beta: f64,
    },
    /// Jacobs' delta-bar-delta (Tsuji & Ito's choice).
    DeltaBarDelta {
        /// Initial per-weight rate.
        rate: f64,
        /// Additive increase κ.
        kappa: f64,
        /// Multiplicative decrease φ.
        phi: f64,
        /// Averaging θ.
        theta: f64,
    },
    /// Adam.
    Adam {
        /// Learning rate.
        lr: f64,
    },
    /// Levenberg–Marquardt on the whole parameter vector (known weights and network): each
    /// iteration solves `(JᵀJ + λ D) δ = Jᵀ r`, `D = 1 + diag(JᵀJ)`, retrying with a larger λ
    /// until the error falls. For small problems (it forms J, rows × parameters).
    LevenbergMarquardt {
        /// Initial damping λ (divided by 10 on success, multiplied by 10 on failure).
        lambda: f64,
    },
}

impl OptimizerKind {
    fn build(self, n: usize) -> Result<Box<dyn Optimizer>> {
        Ok(match self {
            OptimizerKind::Sgd { lr } => Box::new(Sgd::new(lr)?),
            OptimizerKind::Momentum { lr, beta } => Box::new(Momentum::new(n, lr, beta)?),
            OptimizerKind::DeltaBarDelta { rate, kappa, phi, theta } => {
                Box::new(DeltaBarDelta::new(n, rate, kappa, phi, theta)?)
            }
            OptimizerKind::Adam { lr } => Box::new(Adam::new(n, lr)?),
            OptimizerKind::LevenbergMarquardt { .. } => {
                return Err(config("optimizer", "Levenberg–Marquardt is not a first-order step"))
            }
        })
    }

    /// Parses `adam`, `sgd`, `momentum`, `dbd`, `lm` with this crate's default settings (the loss
    /// is the mean normalised squared error, and the known weights are scaled to unit
    /// curvature, so the defaults suit any data).
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        Ok(match s {
            "adam" => OptimizerKind::Adam { lr: 3e-3 },
            "lm" | "levenberg-marquardt" => OptimizerKind::LevenbergMarquardt { lambda: 1e-3 },
            "sgd" => OptimizerKind::Sgd { lr: 0.05 },
            "momentum" => OptimizerKind::Momentum { lr: 0.02, beta: 0.9 },
            "dbd" | "delta-bar-delta" => {
                OptimizerKind::DeltaBarDelta { rate: 0.02, kappa: 0.002, phi: 0.2, theta: 0.7 }
            }
            _ => return Err(format!("'{s}' is not an optimizer (adam, sgd, momentum, dbd, lm)")),
        })
    }
}

/// When joint training stops.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Stopping {
    /// Run every iteration; keep the last weights.
    Iterations,
    /// Keep the weights where the generalization index (Tsuji & Ito Eq. 18) on the
    /// validation data is minimal; stop after `patience` iterations without a new minimum.
    GeneralizationIndex {
        /// Iterations without improvement before stopping.
        patience: usize,
    },
    /// The same with the validation data's mean normalised squared error.
    HeldOut {
        /// Iterations without improvement before stopping.
        patience: usize,
    },
}

/// How [`Preorganized::fit`] trains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainSpec {
    /// The optimizer of the joint stage.
    pub optimizer: OptimizerKind,
    /// Full-batch iterations of the joint stage (0: least squares only).
    pub iterations: usize,
    /// Early stopping.
    pub stopping: Stopping,
    /// Whether the known weights keep learning in the joint stage (else they stay at the
    /// least-squares solution and only the network learns the residual).
    pub train_known: bool,
    /// Seed of the network's initial weights.
    pub seed: u64,
}

impl Default for TrainSpec {
    fn default() -> Self {
        TrainSpec {
            optimizer: OptimizerKind::Adam { lr: 1e-3 },
            iterations: 3000,
            stopping: Stopping::HeldOut { patience: 500 },
            train_known: true,
            seed: 1,
        }
    }
}

/// One iteration of the joint stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Epoch {
    /// Mean normalised squared error on the training data (before the update).
    pub train: f64,
    /// The same on the validation data (NaN without).
    pub validation: f64,
    /// Generalization index on the validation data (NaN without).
    pub g_index: f64,
}

/// What fitting did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Mean normalised squared error of the least-squares start on the training data.
    pub least_squares_train: Option<f64>,
    /// Per iteration of the joint stage.
    pub history: Vec<Epoch>,
    /// The iteration whose weights were kept.
    pub kept_iteration: usize,
}

/// The network and its parameters, stored in model files as the network's own JSON.
mod network_json {
    use neuromotor_nn::Network;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub(super) fn serialize<S: Serializer>(net: &Network, s: S) -> Result<S::Ok, S::Error> {
        let text = net.to_json().map_err(serde::ser::Error::custom)?;
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(serde::ser::Error::custom)?;
        v.serialize(s)
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Network, D::Error> {
        let v = serde_json::Value::deserialize(d)?;
        Network::from_json(&v.to_string(), "<model>", &[]).map_err(serde::de::Error::custom)
    }
}

/// The residual network with its input and output standardisation.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Residual {
    #[serde(with = "network_json")]
    network: Network,
    x_mean: Vec<f64>,
    x_scale: Vec<f64>,
    /// Output scale: the network predicts `residual / y_scale`.
    y_scale: Vec<f64>,
}

/// The known layer with its trained parameters θ.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Known {
    layer: KnownLayer,
    theta: Vec<f64>,
}

/// A preorganized inverse-dynamics model: `τ = D(q, q̇, q̈) ψ(θ) + s ⊙ N(standardised x)`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "PreorganizedFile")]
pub struct Preorganized {
    dof: usize,
    outputs: usize,
    known: Option<Known>,
    residual: Option<Residual>,
    /// What fitting did.
    pub report: FitReport,
}

/// A model file's contents, checked before use.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PreorganizedFile {
    dof: usize,
    outputs: usize,
    known: Option<Known>,
    residual: Option<Residual>,
    report: FitReport,
}

impl TryFrom<PreorganizedFile> for Preorganized {
    type Error = String;
    fn try_from(f: PreorganizedFile) -> std::result::Result<Self, String> {
        if f.dof == 0 || f.outputs == 0 || (f.known.is_none() && f.residual.is_none()) {
            return Err("preorganized model: no joints, no outputs, or no parts".into());
        }
        if let Some(k) = &f.known {
            if k.layer.dof() != f.dof || k.layer.outputs() != f.outputs {
                return Err("preorganized model: the known layer has other sizes".into());
            }
            if k.theta.len() != k.layer.n_params() || k.theta.iter().any(|v| !v.is_finite()) {
                return Err(format!(
                    "preorganized model: {} known parameters, the layer needs {} finite ones",
                    k.theta.len(),
                    k.layer.n_params()
                ));
            }
        }
        if let Some(r) = &f.residual {
            let din = 3 * f.dof;
            let ok = r.network.n_inputs() == din
                && r.network.n_outputs() == f.outputs
                && r.x_mean.len() == din
                && r.x_scale.len() == din
                && r.y_scale.len() == f.outputs
                && r.x_mean.iter().chain(&r.x_scale).chain(&r.y_scale).all(|v| v.is_finite())
                && r.x_scale.iter().all(|v| *v != 0.0);
            if !ok {
                return Err("preorganized model: the residual network has other sizes".into());
            }
        }
        Ok(Preorganized {
            dof: f.dof,
            outputs: f.outputs,
            known: f.known,
            residual: f.residual,
            report: f.report,
        })
    }
}

/// Buffers for [`Preorganized::predict_into`], sized once.
#[derive(Debug, Clone)]
pub struct PreorganizedWorkspace {
    layer: Option<super::known::LayerWorkspace>,
    design: Vec<f64>,
    psi: Vec<f64>,
    net: Option<neuromotor_nn::Workspace>,
    xin: Vec<f64>,
    yout: Vec<f64>,
}

/// Eq. 18 of Tsuji & Ito: `G = (N/2) Σ_j log(2π (1/N) Σ_i e_ij²) + N L / 2`, from the
/// per-output sums of squared errors over `n` samples.
pub fn generalization_index(sse: &[f64], n: usize) -> f64 {
    let nf = n as f64;
    (nf / 2.0) * sse.iter().map(|v| (std::f64::consts::TAU * v / nf).ln()).sum::<f64>()
        + nf * sse.len() as f64 / 2.0
}

/// Rows per block of the network's batched passes: large enough for the matrix kernels,
/// small enough that a block's activations stay in cache.
const BLOCK: usize = 256;

/// Scratch of one pass over a data set.
struct PassBuffers {
    net_ws: neuromotor_nn::Workspace,
    /// The network over blocks of rows, and the block's outputs and output gradients.
    batch: neuromotor_nn::BatchWorkspace,
    yb: Vec<f64>,
    dyb: Vec<f64>,
    g_psi: Vec<f64>,
    tau_k: Vec<f64>,
    y: Vec<f64>,
    /// Per-output sum of squared errors, in units of σ².
    sse: Vec<f64>,
}

/// What a pass needs of the model being trained.
struct Pass<'a> {
    known: Option<&'a Known>,
    sigma: &'a [f64],
    din: usize,
    n_out: usize,
    kp: usize,
}

impl Pass<'_> {
    /// One pass over a data set, filling `buf.sse`; with `grad`, also accumulates the
    /// gradient of the mean normalised squared error (known part into `buf.g_psi`, network
    /// part into `grad[kp..]`).
    fn run(
        &self,
        c: &Cached<'_>,
        mut grad: Option<&mut [f64]>,
        res: &Residual,
        psi: &[f64],
        buf: &mut PassBuffers,
    ) -> Result<()> {
        let (n_out, din, net) = (self.n_out, self.din, &res.network);
        buf.sse.iter_mut().for_each(|v| *v = 0.0);
        let rows = c.data.len();
        let inv = 1.0 / rows as f64;
        // The network runs a block of rows at a time (one matrix product per layer).
        let block = buf.batch.capacity();
        for start in (0..rows).step_by(block) {
            let nb = block.min(rows - start);
            let (yb, dyb) = (&mut buf.yb[..nb * n_out], &mut buf.dyb[..nb * n_out]);
            net.batch_forward(&mut buf.batch, &c.xs[start * din..(start + nb) * din], yb)?;
            for i in 0..nb {
                let r = start + i;
                let design = self.known.map(|k| {
                    let dl = k.layer.design_len();
                    (k, &c.design[r * dl..(r + 1) * dl])
                });
                match design {
                    Some((k, d)) => k.layer.apply(d, psi, &mut buf.tau_k),
                    None => buf.tau_k.iter_mut().for_each(|v| *v = 0.0),
                }
                let t = c.data.target(r);
                let dy = &mut dyb[i * n_out..(i + 1) * n_out];
                for o in 0..n_out {
                    let pred = buf.tau_k[o] + res.y_scale[o] * yb[i * n_out + o];
                    let e = (pred - t[o]) / self.sigma[o];
                    buf.sse[o] += e * e;
                    dy[o] = 2.0 * e * inv / self.sigma[o];
                }
                if grad.is_some() {
                    if let Some((k, d)) = design {
                        k.layer.add_gradient(d, dy, &mut buf.g_psi);
                    }
                    for o in 0..n_out {
                        dy[o] *= res.y_scale[o];
                    }
                }
            }
            if let Some(g) = grad.as_deref_mut() {
                net.batch_backward(&mut buf.batch, dyb, &mut g[self.kp..])?;
            }
        }
        Ok(())
    }
}

impl Pass<'_> {
    /// The Jacobian of the normalised residuals `r = (τ̂ − t) / (σ √(N L))` with respect to
    /// the parameters listed in `cols` (known θ' first, then the network's), and `r`.
    #[allow(clippy::too_many_arguments)]
    fn jacobian(
        &self,
        c: &Cached<'_>,
        res: &Residual,
        psi: &[f64],
        theta: &[f64],
        s: &[f64],
        cols: &[usize],
        buf: &mut PassBuffers,
        lm: &mut LmBuffers,
    ) -> Result<()> {
        let (n_out, din, kp) = (self.n_out, self.din, self.kp);
        let rows = c.data.len();
        let norm = 1.0 / ((rows * n_out) as f64).sqrt();
        let LmBuffers { jac, r, unit, g_theta, net_grad, .. } = lm;
        for row in 0..rows {
            let design = self.known.map(|k| {
                let dl = k.layer.design_len();
                &c.design[row * dl..(row + 1) * dl]
            });
            match (self.known, design) {
                (Some(k), Some(d)) => k.layer.apply(d, psi, &mut buf.tau_k),
                _ => buf.tau_k.iter_mut().for_each(|v| *v = 0.0),
            }
            res.network.forward(&mut buf.net_ws, &c.xs[row * din..(row + 1) * din], &mut buf.y)?;
            let t = c.data.target(row);
            for o in 0..n_out {
                let i = row * n_out + o;
                let scale = norm / self.sigma[o];
                r[i] = (buf.tau_k[o] + res.y_scale[o] * buf.y[o] - t[o]) * scale;
                if let (Some(k), Some(d)) = (self.known, design) {
                    unit.iter_mut().for_each(|v| *v = 0.0);
                    unit[o] = 1.0;
                    buf.g_psi.iter_mut().for_each(|v| *v = 0.0);
                    k.layer.add_gradient(d, unit, &mut buf.g_psi);
                    k.layer.weights_vjp(theta, &buf.g_psi, g_theta);
                }
                unit.iter_mut().for_each(|v| *v = 0.0);
                unit[o] = res.y_scale[o];
                net_grad.iter_mut().for_each(|v| *v = 0.0);
                res.network.backward(&mut buf.net_ws, unit, net_grad)?;
                for (j, &col) in cols.iter().enumerate() {
                    jac[(i, j)] =
                        scale * if col < kp { g_theta[col] * s[col] } else { net_grad[col - kp] };
                }
            }
        }
        Ok(())
    }
}

/// Levenberg–Marquardt's matrices, sized once per fit: the Jacobian of the normalised
/// residuals and the residuals, the normal equations, the candidate step, and the per-row
/// gradient scratch of [`Pass::jacobian`].
struct LmBuffers {
    jac: DMatrix<f64>,
    r: DVector<f64>,
    jtj: DMatrix<f64>,
    g: DVector<f64>,
    cand: Vec<f64>,
    unit: Vec<f64>,
    g_theta: Vec<f64>,
    net_grad: Vec<f64>,
}

/// Cached designs of a data set.
struct Cached<'a> {
    data: &'a Samples,
    design: Vec<f64>,
    xs: Vec<f64>,
}

impl Preorganized {
    /// Fits the model to `train`: least squares for the known layer (if any), then — with a
    /// residual network — joint training of both with `spec.optimizer` on the mean normalised
    /// squared error, full batch, stopped as `spec.stopping` says on `validation` (data not
    /// used for the gradient). The network's output weights start at zero, so the joint
    /// stage starts exactly at the least-squares fit.
    ///
    /// # Errors
    /// Mismatched data, too few rows, a rank-deficient known layer (naming the parameters),
    /// early stopping without validation data, or divergence (the error names the iteration).
    pub fn fit(
        layer: Option<KnownLayer>,
        residual: Option<&ResidualSpec>,
        train: &Samples,
        validation: Option<&Samples>,
        spec: &TrainSpec,
    ) -> Result<Self> {
        let (dof, outputs) = (train.dof, train.outputs);
        if train.is_empty() || train.y.len() != train.len() * outputs {
            return Err(config("data", "no training rows, or targets of the wrong length"));
        }
        if let Some(v) = validation {
            if v.dof != dof || v.outputs != outputs {
                return Err(config("validation", "the validation data have other columns"));
            }
            if v.is_empty() {
                return Err(config("validation", "no validation rows"));
            }
        }
        if layer.is_none() && residual.is_none() {
            return Err(config("model", "neither a known layer nor a residual network"));
        }
        let trains = residual.is_some() && spec.iterations > 0;
        if trains && !matches!(spec.stopping, Stopping::Iterations) && validation.is_none() {
            return Err(config("stopping", "early stopping needs validation data"));
        }
        let known = match layer {
            Some(layer) => {
                let theta = layer.least_squares(train)?;
                Some(Known { layer, theta })
            }
            None => None,
        };
        let mut output_range = 0..0;
        let residual = match residual {
            Some(r) => {
                if r.hidden.is_empty() || r.hidden.contains(&0) {
                    return Err(config("hidden", "at least one hidden layer of ≥ 1 unit"));
                }
                let (x_mean, x_scale) = super::column_moments(&train.x, 3 * dof);
                let (_, y_scale) = super::column_moments(&train.y, outputs);
                let mut b = NetworkBuilder::new(3 * dof);
                let mut prev = Source::AllInputs;
                for &h in &r.hidden {
                    let node = b.dense(&[prev], h, r.activation);
                    b.with_bias(node);
                    prev = Source::Node(node);
                }
                let o = b.dense(&[prev], outputs, Activation::Linear);
                b.with_bias(o);
                b.output(Source::Node(o));
                let mut network = Network::new(&b.build(), Init::Xavier, spec.seed)?;
                let range = network.node_params(o);
                network.params_mut()[range.clone()].iter_mut().for_each(|p| *p = 0.0);
                output_range = range;
                Some(Residual { network, x_mean, x_scale, y_scale })
            }
            None => None,
        };
        let mut model = Preorganized {
            dof,
            outputs,
            known,
            residual,
            report: FitReport { least_squares_train: None, history: vec![], kept_iteration: 0 },
        };
        // The output layer is zero, so this is the known layer's prediction (zero without one).
        let p = model.predict(&train.x)?;
        if model.known.is_some() {
            model.report.least_squares_train = Some(mean_nmse(&train.y, &p, outputs));
        }
        // The network starts at the mean of what is left, so that it learns the shape of the
        // residual, not its offset (for an MLP: the targets' mean, e.g. gravity).
        if let Some(res) = model.residual.as_mut() {
            let rows = train.len() as f64;
            let stride = output_range.len() / outputs;
            let params = &mut res.network.params_mut()[output_range];
            for o in 0..outputs {
                let left: f64 =
                    train.y.iter().zip(&p).skip(o).step_by(outputs).map(|(t, k)| t - k).sum();
                params[o * stride + stride - 1] = left / rows / res.y_scale[o];
            }
        }
        if model.residual.is_some() && spec.iterations > 0 {
            model.train_jointly(train, validation, spec)?;
        }
        Ok(model)
    }

    fn cache<'a>(&self, data: &'a Samples) -> Cached<'a> {
        let mut design = Vec::new();
        if let Some(k) = &self.known {
            let dl = k.layer.design_len();
            design = vec![0.0; dl * data.len()];
            let mut lw = k.layer.workspace();
            for r in 0..data.len() {
                k.layer.design(&mut lw, data.row(r), &mut design[r * dl..(r + 1) * dl]);
            }
        }
        let mut xs = data.x.clone();
        if let Some(res) = &self.residual {
            let w = 3 * self.dof;
            for (i, v) in xs.iter_mut().enumerate() {
                *v = (*v - res.x_mean[i % w]) / res.x_scale[i % w];
            }
        }
        Cached { data, design, xs }
    }

    fn train_jointly(
        &mut self,
        train: &Samples,
        validation: Option<&Samples>,
        spec: &TrainSpec,
    ) -> Result<()> {
        let (n_out, din) = (self.outputs, 3 * self.dof);
        let tc = self.cache(train);
        let vc = validation.map(|v| self.cache(v));
        let (_, sigma) = super::column_moments(&train.y, n_out);
        let kp = self.known.as_ref().map_or(0, |k| k.theta.len());
        let res = self.residual.as_mut().expect("checked");
        let np = res.network.params().len();
        // Known parameters are optimised as θ' = θ / s with s from the Gauss–Newton diagonal
        // at the start, so one learning rate suits weights of any unit.
        // The consistent tying's map is quadratic, so its curvature at the start says little
        // about the rest of the path: it is optimised unscaled (adaptive optimizers suit it).
        let mut s = vec![1.0; kp];
        let consistent =
            self.known.as_ref().is_some_and(|k| k.layer.spec().tying == super::Tying::Consistent);
        if let (Some(k), false) = (&self.known, consistent) {
            let w = k.layer.width();
            let dl = k.layer.design_len();
            let h = 1e-3;
            let mut jac = vec![0.0; w * kp];
            let (mut plus, mut minus) = (vec![0.0; w], vec![0.0; w]);
            let mut th = k.theta.clone();
            for c in 0..kp {
                let step = h * k.theta[c].abs().max(1e-3);
                th[c] = k.theta[c] + step;
                k.layer.weights(&th, &mut plus);
                th[c] = k.theta[c] - step;
                k.layer.weights(&th, &mut minus);
                th[c] = k.theta[c];
                for r in 0..w {
                    jac[r * kp + c] = (plus[r] - minus[r]) / (2.0 * step);
                }
            }
            let mut diag = vec![0.0; kp];
            let mut col = vec![0.0; w];
            let mut tau = vec![0.0; n_out];
            for c in 0..kp {
                for r in 0..w {
                    col[r] = jac[r * kp + c];
                }
                if col.iter().all(|v| *v == 0.0) {
                    continue;
                }
                for r in 0..train.len() {
                    k.layer.apply(&tc.design[r * dl..(r + 1) * dl], &col, &mut tau);
                    diag[c] += tau.iter().zip(&sigma).map(|(t, sg)| (t / sg).powi(2)).sum::<f64>();
                }
            }
            // Clamped to three decades around the median, so that a direction the data
            // barely see (a clipped pseudo-inertia eigenvalue) cannot take giant steps.
            let mut raw: Vec<f64> = diag
                .iter()
                .filter(|d| **d > 1e-300)
                .map(|d| 1.0 / (d / train.len() as f64).sqrt())
                .collect();
            raw.sort_by(f64::total_cmp);
            let med = raw.get(raw.len() / 2).copied().unwrap_or(1.0);
            for c in 0..kp {
                let d = diag[c] / train.len() as f64;
                s[c] = if d > 1e-300 { (1.0 / d.sqrt()).clamp(med * 1e-3, med * 1e3) } else { med };
            }
        }
        let mut all = vec![0.0; kp + np];
        if let Some(k) = &self.known {
            for c in 0..kp {
                all[c] = k.theta[c] / s[c];
            }
        }
        all[kp..].copy_from_slice(res.network.params());
        let mut mask = vec![spec.train_known; kp];
        mask.extend_from_slice(res.network.trainable());
        let mut lm_lambda = match spec.optimizer {
            OptimizerKind::LevenbergMarquardt { lambda } if lambda > 0.0 && lambda.is_finite() => {
                Some(lambda)
            }
            OptimizerKind::LevenbergMarquardt { lambda } => {
                return Err(config("lambda", format!("must be > 0, got {lambda}")))
            }
            _ => None,
        };
        let mut opt = match lm_lambda {
            Some(_) => None,
            None => Some(spec.optimizer.build(kp + np)?),
        };
        let cols: Vec<usize> = (0..kp + np).filter(|&c| mask[c]).collect();
        if lm_lambda.is_some() && cols.len() > 4000 {
            return Err(config(
                "optimizer",
                format!(
                    "Levenberg–Marquardt forms a {} × {} Jacobian; use a first-order optimizer \
                     for this many parameters",
                    train.len() * n_out,
                    cols.len()
                ),
            ));
        }
        let mut lm = lm_lambda.map(|_| LmBuffers {
            jac: DMatrix::zeros(train.len() * n_out, cols.len()),
            r: DVector::zeros(train.len() * n_out),
            jtj: DMatrix::zeros(cols.len(), cols.len()),
            g: DVector::zeros(cols.len()),
            cand: vec![0.0; kp + np],
            unit: vec![0.0; n_out],
            g_theta: vec![0.0; kp],
            net_grad: vec![0.0; np],
        });
        let mut grad = vec![0.0; kp + np];
        let mut best = all.clone();
        let mut best_score = f64::INFINITY;
        let mut kept = 0;
        let mut since = 0usize;
        let w = self.known.as_ref().map_or(0, |k| k.layer.width());
        let (mut psi, mut theta, mut g_theta) = (vec![0.0; w], vec![0.0; kp], vec![0.0; kp]);
        let mut buf = PassBuffers {
            net_ws: res.network.workspace(),
            batch: res.network.batch_workspace(BLOCK)?,
            yb: vec![0.0; BLOCK * n_out],
            dyb: vec![0.0; BLOCK * n_out],
            g_psi: vec![0.0; w],
            tau_k: vec![0.0; n_out],
            y: vec![0.0; n_out],
            sse: vec![0.0; n_out],
        };
        let first_error = std::cell::Cell::new(f64::NAN);
        let known = self.known.as_ref();
        let pass = Pass { known, sigma: &sigma, din, n_out, kp };
        let mut history = Vec::new();
        for it in 0..spec.iterations {
            for c in 0..kp {
                theta[c] = all[c] * s[c];
            }
            if let Some(k) = known {
                k.layer.weights(&theta, &mut psi);
            }
            grad.iter_mut().for_each(|g| *g = 0.0);
            buf.g_psi.iter_mut().for_each(|g| *g = 0.0);
            pass.run(&tc, Some(&mut grad), res, &psi, &mut buf)?;
            let e_train = buf.sse.iter().sum::<f64>() / (train.len() * n_out) as f64;
            if it == 0 {
                first_error.set(e_train);
            }
            // The error is normalised by the targets' variance: ten thousand times the
            // variance (or a thousand times the start) is divergence, not learning.
            if !e_train.is_finite() || e_train > 1e4f64.max(1e3 * first_error.get()) {
                return Err(config(
                    "training",
                    format!(
                        "diverged at iteration {it} (normalised error {e_train:.3e}); lower \
                         the learning rate"
                    ),
                ));
            }
            let (mut e_val, mut g_val) = (f64::NAN, f64::NAN);
            if let Some(vc) = &vc {
                pass.run(vc, None, res, &psi, &mut buf)?;
                let nv = vc.data.len();
                e_val = buf.sse.iter().sum::<f64>() / (nv * n_out) as f64;
                // G(k) of the errors in the targets' own units.
                buf.sse.iter_mut().zip(&sigma).for_each(|(v, sg)| *v *= sg * sg);
                g_val = generalization_index(&buf.sse, nv);
            }
            history.push(Epoch { train: e_train, validation: e_val, g_index: g_val });
            let score = match spec.stopping {
                Stopping::Iterations => f64::NAN,
                Stopping::GeneralizationIndex { .. } => g_val,
                Stopping::HeldOut { .. } => e_val,
            };
            if score < best_score {
                best_score = score;
                best.copy_from_slice(&all);
                kept = it;
                since = 0;
            } else {
                since += 1;
            }
            let patience = match spec.stopping {
                Stopping::Iterations => usize::MAX,
                Stopping::GeneralizationIndex { patience } | Stopping::HeldOut { patience } => {
                    patience
                }
            };
            if since > patience {
                break;
            }
            if let Some(opt) = opt.as_mut() {
                if let Some(k) = known {
                    k.layer.weights_vjp(&theta, &buf.g_psi, &mut g_theta);
                    for c in 0..kp {
                        grad[c] = g_theta[c] * s[c];
                    }
                }
                opt.step(&mut all, &grad, &mask);
                res.network.params_mut().copy_from_slice(&all[kp..]);
            } else if let (Some(lambda), Some(lm)) = (lm_lambda.as_mut(), lm.as_mut()) {
                pass.jacobian(&tc, res, &psi, &theta, &s, &cols, &mut buf, lm)?;
                lm.jac.tr_mul_to(&lm.jac, &mut lm.jtj);
                lm.jac.tr_mul_to(&lm.r, &mut lm.g);
                let (jtj, g, cand) = (&lm.jtj, &lm.g, &mut lm.cand);
                // λ ×10 on rejection, ÷10 on acceptance, give up past 1e10.
                let accepted =
                    LevenbergMarquardt::default().damped_step(jtj, g, true, lambda, |delta| {
                        cand.copy_from_slice(&all);
                        for (i, &c) in cols.iter().enumerate() {
                            cand[c] -= delta[i];
                        }
                        for c in 0..kp {
                            theta[c] = cand[c] * s[c];
                        }
                        if let Some(k) = known {
                            k.layer.weights(&theta, &mut psi);
                        }
                        res.network.params_mut().copy_from_slice(&cand[kp..]);
                        pass.run(&tc, None, res, &psi, &mut buf)?;
                        let e = buf.sse.iter().sum::<f64>() / (train.len() * n_out) as f64;
                        Ok::<_, ControlError>(e.is_finite() && e < e_train)
                    })?;
                if accepted {
                    all.copy_from_slice(cand);
                }
                res.network.params_mut().copy_from_slice(&all[kp..]);
                if !accepted {
                    break;
                }
            }
            if !all.iter().all(|v| v.is_finite()) {
                return Err(config("training", format!("diverged at iteration {it}")));
            }
        }
        if matches!(spec.stopping, Stopping::Iterations) {
            kept = history.len().saturating_sub(1);
        } else {
            all.copy_from_slice(&best);
        }
        res.network.params_mut().copy_from_slice(&all[kp..]);
        if let Some(k) = self.known.as_mut() {
            for c in 0..kp {
                k.theta[c] = all[c] * s[c];
            }
        }
        self.report.history = history;
        self.report.kept_iteration = kept;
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

    /// The known layer, if any.
    pub fn layer(&self) -> Option<&KnownLayer> {
        self.known.as_ref().map(|k| &k.layer)
    }

    /// The known layer's trained parameters θ (the physical parameters with a physical tying).
    pub fn parameters(&self) -> Option<&[f64]> {
        self.known.as_ref().map(|k| k.theta.as_slice())
    }

    /// The known layer's design weights ψ(θ): the unit weights (free) or base parameters.
    pub fn design_weights(&self) -> Option<Vec<f64>> {
        self.known.as_ref().map(|k| {
            let mut psi = vec![0.0; k.layer.width()];
            k.layer.weights(&k.theta, &mut psi);
            psi
        })
    }

    /// The standard parameters (physical tyings).
    pub fn standard_parameters(&self) -> Option<Vec<f64>> {
        self.known.as_ref().and_then(|k| k.layer.standard_of(&k.theta))
    }

    /// Whether the model has a residual network.
    pub fn has_network(&self) -> bool {
        self.residual.is_some()
    }

    /// Buffers for [`Preorganized::predict_into`].
    pub fn workspace(&self) -> PreorganizedWorkspace {
        PreorganizedWorkspace {
            layer: self.known.as_ref().map(|k| k.layer.workspace()),
            design: vec![0.0; self.known.as_ref().map_or(0, |k| k.layer.design_len())],
            psi: self.design_weights().unwrap_or_default(),
            net: self.residual.as_ref().map(|r| r.network.workspace()),
            xin: vec![0.0; 3 * self.dof],
            yout: vec![0.0; self.outputs],
        }
    }

    /// The prediction for one sample `x = (q, q̇, q̈)` into `tau`, with buffers from
    /// [`Preorganized::workspace`] (allocation-free).
    ///
    /// # Errors
    /// Wrong lengths.
    pub fn predict_into(
        &self,
        ws: &mut PreorganizedWorkspace,
        x: &[f64],
        tau: &mut [f64],
    ) -> Result<()> {
        if x.len() != 3 * self.dof || tau.len() != self.outputs {
            return Err(ControlError::Dimension {
                what: "inverse-dynamics sample",
                expected: 3 * self.dof,
                got: x.len(),
            });
        }
        match (&self.known, ws.layer.as_mut()) {
            (Some(k), Some(lw)) => {
                k.layer.design(lw, x, &mut ws.design);
                k.layer.apply(&ws.design, &ws.psi, tau);
            }
            _ => tau.iter_mut().for_each(|t| *t = 0.0),
        }
        if let (Some(r), Some(nw)) = (&self.residual, ws.net.as_mut()) {
            for (k, v) in ws.xin.iter_mut().enumerate() {
                *v = (x[k] - r.x_mean[k]) / r.x_scale[k];
            }
            r.network.evaluate(nw, &ws.xin, &mut ws.yout)?;
            for o in 0..self.outputs {
                tau[o] += r.y_scale[o] * ws.yout[o];
            }
        }
        Ok(())
    }

    /// Predictions for every row of `x` (`rows × 3 dof`).
    ///
    /// # Errors
    /// `x` not a whole number of rows.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<f64>> {
        let w = 3 * self.dof;
        if x.len() % w != 0 {
            return Err(ControlError::Dimension { what: "inputs", expected: w, got: x.len() % w });
        }
        let rows = x.len() / w;
        let mut out = vec![0.0; rows * self.outputs];
        let mut ws = self.workspace();
        for r in 0..rows {
            let (a, b) = (r * self.outputs, (r + 1) * self.outputs);
            self.predict_into(&mut ws, &x[r * w..(r + 1) * w], &mut out[a..b])?;
        }
        Ok(out)
    }
}

fn mean_nmse(y: &[f64], p: &[f64], outputs: usize) -> f64 {
    super::nmse(y, p, outputs).iter().sum::<f64>() / outputs as f64
}
