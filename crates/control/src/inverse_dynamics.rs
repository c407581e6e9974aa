//! Learned inverse-dynamics models `τ = f(q, q̇, q̈)`: linear-in-parameters models on known
//! functions (an arm's base regressor with friction columns, or a generic set of terms for an
//! unknown revolute chain) fitted by least squares, a sigmoid network (MLP), and the two
//! together (least-squares start plus a residual network: the preorganized network of Tsuji &
//! Ito, generalised).

use nalgebra::{DMatrix, DVector, Vector3};
use neuromotor_nn::{
    Activation, Adam, Dataset, Init, Network, NetworkBuilder, Source, TrainConfig, Trainer,
};
use neuromotor_robot::{regressor, BaseParameters, Chain, Workspace};
use serde::{Deserialize, Serialize};

use crate::error::{config, Result};

/// Samples `(q, q̇, q̈) → τ`, row-major, `dof` joints, `outputs` targets.
#[derive(Debug, Clone)]
pub struct Samples {
    /// Joints.
    pub dof: usize,
    /// Targets per sample (the joint torques, or e.g. a force/torque sensor's six values).
    pub outputs: usize,
    /// `rows × 3 dof`: q, then q̇, then q̈.
    pub x: Vec<f64>,
    /// `rows × outputs`.
    pub y: Vec<f64>,
}

impl Samples {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.x.len() / (3 * self.dof).max(1)
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// The rows listed.
    pub fn select(&self, rows: &[usize]) -> Samples {
        let (a, b) = (3 * self.dof, self.outputs);
        Samples {
            dof: self.dof,
            outputs: self.outputs,
            x: rows.iter().flat_map(|&r| self.x[r * a..(r + 1) * a].iter().copied()).collect(),
            y: rows.iter().flat_map(|&r| self.y[r * b..(r + 1) * b].iter().copied()).collect(),
        }
    }
}

/// The known functions of a linear-in-parameters model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Basis {
    /// An arm's base regressor (parameters shared by all joints) plus, per joint, viscous and
    /// Coulomb (`tanh(q̇/ε)`) friction columns.
    RigidBody {
        /// The arm.
        chain: Box<Chain>,
        /// Gravity, base coordinates.
        gravity: [f64; 3],
        /// Coulomb smoothing ε, rad/s.
        smoothing: f64,
    },
    /// For an unknown chain of revolute joints: q̈ᵢ; sin/cos(q_k)·q̈ᵢ; sin/cos(q_k)·q̇ᵢq̇ₘ; sin/cos of
    /// each joint angle and of the cumulative sums (gravity-like terms); q̇ᵢ and tanh(q̇ᵢ/ε);
    /// one weight vector per output.
    Generic {
        /// Joints.
        dof: usize,
        /// Coulomb smoothing ε, rad/s.
        smoothing: f64,
    },
}

/// Evaluates a basis; holds the regressor buffers.
#[derive(Debug, Clone)]
struct BasisEval {
    basis: Basis,
    model: Option<(Workspace, BaseParameters, DMatrix<f64>, DMatrix<f64>)>,
}

impl BasisEval {
    fn new(basis: Basis) -> Self {
        let model = match &basis {
            Basis::RigidBody { chain, gravity, .. } => {
                let n = chain.dof();
                let base = BaseParameters::compute(chain, &Vector3::from(*gravity), 7);
                let c = base.count();
                Some((Workspace::new(chain), base, DMatrix::zeros(n, 10 * n), DMatrix::zeros(n, c)))
            }
            Basis::Generic { .. } => None,
        };
        BasisEval { basis, model }
    }

    /// Columns per output, and whether parameters are shared across outputs.
    fn width(&self, outputs: usize) -> (usize, bool) {
        match (&self.basis, &self.model) {
            (Basis::RigidBody { chain, .. }, Some((_, base, _, _))) => {
                (base.count() + 2 * chain.dof(), true)
            }
            (Basis::Generic { dof, .. }, _) => (generic_count(*dof), outputs == 0),
            _ => (0, true),
        }
    }

    fn names(&self) -> Vec<String> {
        match (&self.basis, &self.model) {
            (Basis::RigidBody { chain, .. }, Some((_, base, _, _))) => {
                base.names()
                    .iter()
                    .cloned()
                    .chain(chain.joints().iter().flat_map(|j| {
                        [format!("{}.viscous", j.name), format!("{}.coulomb", j.name)]
                    }))
                    .collect()
            }
            (Basis::Generic { dof, .. }, _) => generic_names(*dof),
            _ => vec![],
        }
    }

    /// Row `o` of the design matrix for one sample into `row`.
    fn fill(&mut self, x: &[f64], dof: usize, out_rows: &mut [Vec<f64>]) {
        let (q, rest) = x.split_at(dof);
        let (qd, qdd) = rest.split_at(dof);
        match (&self.basis, &mut self.model) {
            (Basis::RigidBody { chain, gravity, smoothing }, Some((ws, base, y, yb))) => {
                regressor(chain, ws, q, qd, qdd, &Vector3::from(*gravity), y)
                    .expect("sizes checked");
                base.reduce(y, yb);
                let c = base.count();
                for (j, row) in out_rows.iter_mut().enumerate() {
                    row.iter_mut().for_each(|v| *v = 0.0);
                    if j < dof {
                        for k in 0..c {
                            row[k] = yb[(j, k)];
                        }
                        row[c + 2 * j] = qd[j];
                        row[c + 2 * j + 1] = (qd[j] / smoothing.max(1e-9)).tanh();
                    }
                }
            }
            (Basis::Generic { smoothing, .. }, _) => {
                let f = generic_terms(q, qd, qdd, *smoothing);
                for row in out_rows.iter_mut() {
                    row.copy_from_slice(&f);
                }
            }
            _ => {}
        }
    }
}

fn generic_count(n: usize) -> usize {
    generic_names(n).len()
}

fn generic_names(n: usize) -> Vec<String> {
    let mut v: Vec<String> = (0..n).map(|i| format!("qdd{i}")).collect();
    for k in 0..n {
        for i in 0..n {
            v.push(format!("sin(q{k})·qdd{i}"));
            v.push(format!("cos(q{k})·qdd{i}"));
        }
    }
    for k in 0..n {
        for i in 0..n {
            for m in i..n {
                v.push(format!("sin(q{k})·qd{i}·qd{m}"));
                v.push(format!("cos(q{k})·qd{i}·qd{m}"));
            }
        }
    }
    for k in 0..n {
        v.push(format!("sin(q{k})"));
        v.push(format!("cos(q{k})"));
        if k > 0 {
            v.push(format!("sin(q0+…+q{k})"));
            v.push(format!("cos(q0+…+q{k})"));
        }
    }
    for i in 0..n {
        v.push(format!("qd{i}"));
        v.push(format!("tanh(qd{i}/ε)"));
    }
    v
}

fn generic_terms(q: &[f64], qd: &[f64], qdd: &[f64], eps: f64) -> Vec<f64> {
    let n = q.len();
    let mut f = Vec::with_capacity(generic_count(n));
    f.extend_from_slice(qdd);
    for k in 0..n {
        let (s, c) = q[k].sin_cos();
        for &a in qdd {
            f.push(s * a);
            f.push(c * a);
        }
    }
    for k in 0..n {
        let (s, c) = q[k].sin_cos();
        for i in 0..n {
            for m in i..n {
                f.push(s * qd[i] * qd[m]);
                f.push(c * qd[i] * qd[m]);
            }
        }
    }
    let mut cum = 0.0;
    for k in 0..n {
        cum += q[k];
        f.extend([q[k].sin(), q[k].cos()]);
        if k > 0 {
            f.extend([cum.sin(), cum.cos()]);
        }
    }
    for &v in qd {
        f.push(v);
        f.push((v / eps.max(1e-9)).tanh());
    }
    f
}

/// A fitted linear-in-parameters model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LinearModel {
    /// The basis.
    pub basis: Basis,
    /// Parameters: shared (one vector) or one vector per output.
    pub weights: Vec<Vec<f64>>,
    /// Names of the parameters.
    pub names: Vec<String>,
}

impl LinearModel {
    /// Least squares over `data`.
    ///
    /// # Errors
    /// Too few rows for the parameter count; a rank-deficient design (the data do not excite
    /// every parameter), naming the parameters that cannot be identified.
    pub fn fit(basis: Basis, data: &Samples) -> Result<Self> {
        let mut ev = BasisEval::new(basis.clone());
        if let Basis::RigidBody { chain, .. } = &basis {
            if chain.dof() != data.dof || data.outputs != data.dof {
                return Err(config(
                    "urdf",
                    format!(
                        "the arm has {} joints; the data have {} joints and {} torques",
                        chain.dof(),
                        data.dof,
                        data.outputs
                    ),
                ));
            }
        }
        let (w, shared) = ev.width(data.outputs);
        let names = ev.names();
        let rows = data.len();
        let nout = data.outputs;
        let mut out_rows = vec![vec![0.0; w]; nout];
        let blocks: Vec<usize> = if shared { vec![0] } else { (0..nout).collect() };
        let need = if shared { w.div_ceil(nout) } else { w };
        if rows < need {
            return Err(config("data", format!("{rows} rows are too few for {w} parameters")));
        }
        let mut weights = Vec::new();
        let mut designs: Vec<(DMatrix<f64>, DVector<f64>)> = blocks
            .iter()
            .map(|_| {
                if shared {
                    (DMatrix::zeros(rows * nout, w), DVector::zeros(rows * nout))
                } else {
                    (DMatrix::zeros(rows, w), DVector::zeros(rows))
                }
            })
            .collect();
        for r in 0..rows {
            ev.fill(&data.x[r * 3 * data.dof..(r + 1) * 3 * data.dof], data.dof, &mut out_rows);
            for o in 0..nout {
                let (a, b) =
                    if shared { (&mut designs[0], r * nout + o) } else { (&mut designs[o], r) };
                for k in 0..w {
                    a.0[(b, k)] = out_rows[o][k];
                }
                a.1[b] = data.y[r * nout + o];
            }
        }
        for (a, b) in designs {
            let scale: Vec<f64> = (0..w).map(|k| a.column(k).norm().max(1e-300)).collect();
            let mut an = a.clone();
            for k in 0..w {
                an.column_mut(k).scale_mut(1.0 / scale[k]);
            }
            let svd = an.svd(true, true);
            let smax = svd.singular_values.max();
            let tol = 1e-9 * smax.max(1e-300);
            if svd.singular_values.iter().any(|&s| s < tol) {
                let vt = svd.v_t.as_ref().expect("computed");
                let mut bad: Vec<String> = Vec::new();
                for (i, &s) in svd.singular_values.iter().enumerate() {
                    if s < tol {
                        let v = vt.row(i);
                        let k =
                            (0..w).max_by(|&x, &y| v[x].abs().total_cmp(&v[y].abs())).unwrap_or(0);
                        bad.push(names.get(k).cloned().unwrap_or_else(|| format!("column {k}")));
                    }
                }
                bad.sort();
                bad.dedup();
                return Err(config(
                    "data",
                    format!(
                        "the data do not excite every parameter; not identifiable: {}",
                        bad.join(", ")
                    ),
                ));
            }
            let sol = svd.solve(&b, 0.0).map_err(|e| config("data", e.to_string()))?;
            weights.push((0..w).map(|k| sol[k] / scale[k]).collect());
        }
        Ok(LinearModel { basis, weights, names })
    }

    /// Predictions for every row of `x` (`rows × 3 dof`) into `out` (`rows × outputs`).
    pub fn predict(&self, dof: usize, outputs: usize, x: &[f64], out: &mut [f64]) {
        let mut ev = BasisEval::new(self.basis.clone());
        let w = self.weights[0].len();
        let mut rows = vec![vec![0.0; w]; outputs];
        for r in 0..x.len() / (3 * dof) {
            ev.fill(&x[r * 3 * dof..(r + 1) * 3 * dof], dof, &mut rows);
            for o in 0..outputs {
                let wv = if self.weights.len() == 1 { &self.weights[0] } else { &self.weights[o] };
                out[r * outputs + o] = rows[o].iter().zip(wv).map(|(a, b)| a * b).sum();
            }
        }
    }
}

/// A tanh network `3 dof → h → h → outputs` on standardised inputs and outputs.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Mlp {
    /// Network spec and weights (as saved by `Network::to_json`).
    pub network: String,
    /// Input mean and scale.
    pub x_norm: (Vec<f64>, Vec<f64>),
    /// Output mean and scale.
    pub y_norm: (Vec<f64>, Vec<f64>),
}

fn norm_of(v: &[f64], w: usize) -> (Vec<f64>, Vec<f64>) {
    let n = (v.len() / w).max(1) as f64;
    let mean: Vec<f64> = (0..w).map(|k| v.iter().skip(k).step_by(w).sum::<f64>() / n).collect();
    let sd: Vec<f64> = (0..w)
        .map(|k| {
            (v.iter().skip(k).step_by(w).map(|x| (x - mean[k]).powi(2)).sum::<f64>() / n)
                .sqrt()
                .max(1e-9)
        })
        .collect();
    (mean, sd)
}

impl Mlp {
    /// Trains on `data` (inputs `x`, targets `y`) with Adam, full batch, `iterations` steps.
    pub fn fit(
        din: usize,
        dout: usize,
        x: &[f64],
        y: &[f64],
        hidden: usize,
        iterations: usize,
        seed: u64,
    ) -> Result<Self> {
        let x_norm = norm_of(x, din);
        let y_norm = norm_of(y, dout);
        let xs: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, v)| (v - x_norm.0[i % din]) / x_norm.1[i % din])
            .collect();
        let ys: Vec<f64> = y
            .iter()
            .enumerate()
            .map(|(i, v)| (v - y_norm.0[i % dout]) / y_norm.1[i % dout])
            .collect();
        let mut b = NetworkBuilder::new(din);
        let h1 = b.dense(&[Source::AllInputs], hidden, Activation::Tanh);
        b.with_bias(h1);
        let h2 = b.dense(&[Source::Node(h1)], hidden, Activation::Tanh);
        b.with_bias(h2);
        let o = b.dense(&[Source::Node(h2)], dout, Activation::Linear);
        b.with_bias(o);
        b.output(Source::Node(o));
        let mut net = Network::new(&b.build(), Init::Xavier, seed)?;
        let data = Dataset::new(din, dout, xs, ys)?;
        let mut opt = Adam::new(net.params().len(), 0.01)?;
        Trainer::new(&net).train(
            &mut net,
            &mut opt,
            &data,
            None,
            &TrainConfig { max_iterations: iterations, ..TrainConfig::default() },
        )?;
        Ok(Mlp { network: net.to_json()?, x_norm, y_norm })
    }

    /// Predictions.
    pub fn predict(&self, din: usize, dout: usize, x: &[f64], out: &mut [f64]) -> Result<()> {
        let net = Network::from_json(&self.network, "<model>", &[])?;
        let mut ws = net.workspace();
        let mut xi = vec![0.0; din];
        let mut yo = vec![0.0; dout];
        for r in 0..x.len() / din {
            for k in 0..din {
                xi[k] = (x[r * din + k] - self.x_norm.0[k]) / self.x_norm.1[k];
            }
            net.evaluate(&mut ws, &xi, &mut yo)?;
            for k in 0..dout {
                out[r * dout + k] = yo[k] * self.y_norm.1[k] + self.y_norm.0[k];
            }
        }
        Ok(())
    }
}

/// A fitted inverse-dynamics model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Model {
    /// Least squares on known functions.
    Linear(LinearModel),
    /// A network alone.
    Mlp(Mlp),
    /// Least squares on known functions, plus a network on what they leave.
    Preorganized(LinearModel, Mlp),
}

impl Model {
    /// Predicts `outputs` values per row of `x` (`rows × 3 dof`).
    pub fn predict(&self, dof: usize, outputs: usize, x: &[f64]) -> Result<Vec<f64>> {
        let rows = x.len() / (3 * dof);
        let mut out = vec![0.0; rows * outputs];
        match self {
            Model::Linear(l) => l.predict(dof, outputs, x, &mut out),
            Model::Mlp(m) => m.predict(3 * dof, outputs, x, &mut out)?,
            Model::Preorganized(l, m) => {
                l.predict(dof, outputs, x, &mut out);
                let mut res = vec![0.0; out.len()];
                m.predict(3 * dof, outputs, x, &mut res)?;
                out.iter_mut().zip(&res).for_each(|(a, b)| *a += b);
            }
        }
        Ok(out)
    }

    /// Fits the preorganized model: least squares, then a network on the residual.
    pub fn fit_preorganized(
        basis: Basis,
        data: &Samples,
        hidden: usize,
        iterations: usize,
        seed: u64,
    ) -> Result<Self> {
        let lin = LinearModel::fit(basis, data)?;
        let mut pred = vec![0.0; data.y.len()];
        lin.predict(data.dof, data.outputs, &data.x, &mut pred);
        let res: Vec<f64> = data.y.iter().zip(&pred).map(|(a, b)| a - b).collect();
        let mlp = Mlp::fit(3 * data.dof, data.outputs, &data.x, &res, hidden, iterations, seed)?;
        Ok(Model::Preorganized(lin, mlp))
    }
}

/// Normalised mean squared error per output: MSE / variance of the target.
pub fn nmse(y: &[f64], pred: &[f64], outputs: usize) -> Vec<f64> {
    (0..outputs)
        .map(|o| {
            let t: Vec<f64> = y.iter().skip(o).step_by(outputs).copied().collect();
            let p: Vec<f64> = pred.iter().skip(o).step_by(outputs).copied().collect();
            let mean = t.iter().sum::<f64>() / t.len().max(1) as f64;
            let var = t.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / t.len().max(1) as f64;
            let mse =
                t.iter().zip(&p).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / t.len().max(1) as f64;
            mse / var.max(1e-300)
        })
        .collect()
}

/// Mean squared error over all outputs.
pub fn mse(y: &[f64], pred: &[f64]) -> f64 {
    y.iter().zip(pred).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / y.len().max(1) as f64
}
