//! A deep Lagrangian network (DeLaN; Lutter, Ritter & Peters, ICLR 2019) for arms without a
//! model: the mass matrix `M(q) = L(q) L(q)ᵀ` from a network whose output fills a lower
//! triangle with a positive diagonal (softplus + ε), the potential `V(q)` from another, and the
//! torque from the Euler–Lagrange equation through exact derivatives of both,
//!
//! `τ = M q̈ + Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q + ∂V/∂q + D q̇ + F_c tanh(q̇ / ε)`,
//!
//! with `Ṁ = Σ_k q̇_k ∂M/∂q_k`, `∂M/∂q_k = L_k Lᵀ + L L_kᵀ` (`L_k = ∂L/∂q_k`, the networks'
//! forward-mode tangents), and a dissipation of its own: viscous `D` and Coulomb `F_c` per
//! joint, both kept positive by softplus. Trained with Adam on the torque error (each joint
//! scaled by its variance), gradients back-propagated by hand through the tangents
//! (its `net` module); the epoch of least validation error kept. The mass matrix is positive definite
//! and the model conserves energy but for the dissipation, whatever the data: the structure
//! DeLaN argues generalises beyond the training motions.

mod net;

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{config, InvdynError, Result};
use crate::Samples;
use net::{backward, forward, Net, Tape};

/// The diagonal's floor, ε of `softplus + ε`.
const DIAGONAL_FLOOR: f64 = 1e-4;
/// The Coulomb term's smoothing, rad/s (the known layer's default).
const COULOMB_SMOOTHING: f64 = 0.01;

/// Settings of a Lagrangian network.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LagrangianSpec {
    /// Units per hidden layer.
    pub hidden: usize,
    /// Hidden layers.
    pub layers: usize,
    /// Passes over the training rows at most.
    pub epochs: usize,
    /// Adam's step.
    pub learning_rate: f64,
    /// Rows per step.
    pub batch: usize,
    /// Stop after this many evaluations without a better validation error.
    pub patience: usize,
    /// Evaluate on validation every this many epochs.
    pub every: usize,
    /// Seed of the weights and the row order.
    pub seed: u64,
}

impl Default for LagrangianSpec {
    fn default() -> Self {
        LagrangianSpec {
            hidden: 64,
            layers: 2,
            epochs: 400,
            learning_rate: 2e-3,
            batch: 32,
            patience: 8,
            every: 10,
            seed: 1,
        }
    }
}

/// A fitted Lagrangian network.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "LagrangianFile")]
pub struct Lagrangian {
    dof: usize,
    spec: LagrangianSpec,
    /// The layers of the mass network (`dof` in, `dof (dof + 1) / 2` out) and its parameters.
    l_sizes: Vec<usize>,
    l_theta: Vec<f64>,
    /// The layers of the potential network (`dof` in, 1 out) and its parameters.
    v_sizes: Vec<usize>,
    v_theta: Vec<f64>,
    /// Per joint, the viscous and Coulomb coefficients before softplus.
    viscous: Vec<f64>,
    coulomb: Vec<f64>,
    /// Epochs trained and the one kept.
    epochs: usize,
    kept: usize,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LagrangianFile {
    dof: usize,
    spec: LagrangianSpec,
    l_sizes: Vec<usize>,
    l_theta: Vec<f64>,
    v_sizes: Vec<usize>,
    v_theta: Vec<f64>,
    viscous: Vec<f64>,
    coulomb: Vec<f64>,
    epochs: usize,
    kept: usize,
}

impl TryFrom<LagrangianFile> for Lagrangian {
    type Error = String;
    fn try_from(f: LagrangianFile) -> std::result::Result<Self, String> {
        let n = f.dof;
        if n == 0 {
            return Err("dof must be ≥ 1".into());
        }
        let tri = n * (n + 1) / 2;
        for (name, sizes, out) in [("l_sizes", &f.l_sizes, tri), ("v_sizes", &f.v_sizes, 1)] {
            if sizes.len() < 2
                || sizes[0] != n
                || *sizes.last().unwrap_or(&0) != out
                || sizes.iter().any(|&s| s == 0 || s > 4096)
            {
                return Err(format!("{name} must run from {n} inputs to {out} outputs"));
            }
        }
        for (name, theta, sizes) in
            [("l_theta", &f.l_theta, &f.l_sizes), ("v_theta", &f.v_theta, &f.v_sizes)]
        {
            if theta.len() != Net::parameters(sizes) || theta.iter().any(|v| !v.is_finite()) {
                return Err(format!(
                    "{name}: {} values, {} finite wanted",
                    theta.len(),
                    Net::parameters(sizes)
                ));
            }
        }
        if f.viscous.len() != n
            || f.coulomb.len() != n
            || f.viscous.iter().chain(&f.coulomb).any(|v| !v.is_finite())
        {
            return Err(format!("viscous and coulomb need {n} finite values each"));
        }
        Ok(Lagrangian {
            dof: n,
            spec: f.spec,
            l_sizes: f.l_sizes,
            l_theta: f.l_theta,
            v_sizes: f.v_sizes,
            v_theta: f.v_theta,
            viscous: f.viscous,
            coulomb: f.coulomb,
            epochs: f.epochs,
            kept: f.kept,
        })
    }
}

fn softplus(x: f64) -> f64 {
    if x > 30.0 {
        x
    } else {
        x.exp().ln_1p()
    }
}

fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// Buffers of one row's torque and its gradient.
#[derive(Debug, Clone)]
pub struct LagrangianScratch {
    lt: Tape,
    vt: Tape,
    /// `L` and `∂L/∂q_k` (row-major `n × n`, `n` of them), `A = Σ q̇_k L_k`.
    l: Vec<f64>,
    lk: Vec<f64>,
    a: Vec<f64>,
    w: Vec<f64>,
    u: Vec<f64>,
    v: Vec<f64>,
    /// Adjoints of the same.
    lbar: Vec<f64>,
    lkbar: Vec<f64>,
    abar: Vec<f64>,
    wbar: Vec<f64>,
    /// The adjoints handed to the networks.
    ybar_l: Vec<f64>,
    tbar_l: Vec<f64>,
    ybar_v: Vec<f64>,
    tbar_v: Vec<f64>,
}

/// The lower triangle's entries: diagonal first, then `(i, j)` with `i > j` row by row.
fn entry(n: usize, e: usize) -> (usize, usize) {
    if e < n {
        return (e, e);
    }
    let mut e = e - n;
    for i in 1..n {
        if e < i {
            return (i, e);
        }
        e -= i;
    }
    unreachable!("entry within the triangle")
}

impl Lagrangian {
    /// Joints of the inputs.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Outputs per row (the joint torques).
    pub fn outputs(&self) -> usize {
        self.dof
    }

    /// Epochs trained, and the epoch kept (least validation error).
    pub fn epochs(&self) -> (usize, usize) {
        (self.epochs, self.kept)
    }

    /// Buffers for single rows.
    pub fn scratch(&self) -> LagrangianScratch {
        let n = self.dof;
        let z = |m: usize| vec![0.0; m];
        LagrangianScratch {
            lt: Tape::new(&self.l_sizes),
            vt: Tape::new(&self.v_sizes),
            l: z(n * n),
            lk: z(n * n * n),
            a: z(n * n),
            w: z(n),
            u: z(n),
            v: z(n),
            lbar: z(n * n),
            lkbar: z(n * n * n),
            abar: z(n * n),
            wbar: z(n),
            ybar_l: z(n * (n + 1) / 2),
            tbar_l: z(n * n * (n + 1) / 2),
            ybar_v: z(1),
            tbar_v: z(n),
        }
    }

    /// The mass matrix at `q` (row-major `n × n`), positive definite by construction.
    pub fn mass_matrix(&self, q: &[f64], s: &mut LagrangianScratch, m: &mut [f64]) {
        let n = self.dof;
        self.factor(q, s);
        for i in 0..n {
            for j in 0..n {
                m[i * n + j] = (0..n).map(|k| s.l[i * n + k] * s.l[j * n + k]).sum();
            }
        }
    }

    /// `L` and its tangents at `q` into the scratch (the potential's pass too).
    fn factor(&self, q: &[f64], s: &mut LagrangianScratch) {
        let n = self.dof;
        forward(&self.l_sizes, &self.l_theta, q, &mut s.lt);
        forward(&self.v_sizes, &self.v_theta, q, &mut s.vt);
        s.l.iter_mut().chain(s.lk.iter_mut()).for_each(|v| *v = 0.0);
        let out = s.lt.output();
        for e in 0..n * (n + 1) / 2 {
            let (i, j) = entry(n, e);
            let raw = out[e];
            if i == j {
                s.l[i * n + i] = softplus(raw) + DIAGONAL_FLOOR;
            } else {
                s.l[i * n + j] = raw;
            }
            for k in 0..n {
                let t = s.lt.tangent(k)[e];
                s.lk[k * n * n + i * n + j] = if i == j { sigmoid(raw) * t } else { t };
            }
        }
    }

    /// The torque of one row `(q, q̇, q̈)` into `tau`, allocation-free; the lengths are the
    /// caller's to check.
    pub fn predict_row(&self, x: &[f64], s: &mut LagrangianScratch, tau: &mut [f64]) {
        let n = self.dof;
        let (q, qd, qdd) = (&x[..n], &x[n..2 * n], &x[2 * n..3 * n]);
        self.factor(q, s);
        self.torque(qd, qdd, s, tau);
    }

    /// The torque from the factor in the scratch.
    fn torque(&self, qd: &[f64], qdd: &[f64], s: &mut LagrangianScratch, tau: &mut [f64]) {
        let n = self.dof;
        let (l, lk) = (&s.l, &s.lk);
        for i in 0..n {
            for j in 0..n {
                s.a[i * n + j] = (0..n).map(|k| qd[k] * lk[k * n * n + i * n + j]).sum();
            }
        }
        for j in 0..n {
            s.w[j] = (0..n).map(|i| l[i * n + j] * qd[i]).sum();
            s.u[j] = (0..n).map(|i| l[i * n + j] * qdd[i]).sum();
            s.v[j] = (0..n).map(|i| s.a[i * n + j] * qd[i]).sum();
        }
        for i in 0..n {
            let mut t = 0.0;
            for j in 0..n {
                t += l[i * n + j] * s.u[j] + s.a[i * n + j] * s.w[j] + l[i * n + j] * s.v[j];
            }
            // −q̇ᵀ L_i w, with L_i = ∂L/∂q_i.
            let li = &lk[i * n * n..(i + 1) * n * n];
            let mut c = 0.0;
            for r in 0..n {
                for col in 0..n {
                    c += qd[r] * li[r * n + col] * s.w[col];
                }
            }
            t -= c;
            t += s.vt.tangent(i)[0];
            t += softplus(self.viscous[i]) * qd[i]
                + softplus(self.coulomb[i]) * (qd[i] / COULOMB_SMOOTHING).tanh();
            tau[i] = t;
        }
    }

    // Over 80 lines: one adjoint derivation, each step the transpose of one line of `torque`,
    // read against it.
    /// Adds the gradient of `Σ_i g_i τ_i` (at the row whose torque the scratch holds) to
    /// `grad` (mass network, potential network, viscous, Coulomb, in that order).
    fn gradient(
        &self,
        qd: &[f64],
        qdd: &[f64],
        g: &[f64],
        s: &mut LagrangianScratch,
        grad: &mut [f64],
    ) {
        let n = self.dof;
        let nn = n * n;
        for v in [&mut s.lbar, &mut s.lkbar, &mut s.abar, &mut s.wbar] {
            v.iter_mut().for_each(|x| *x = 0.0);
        }
        for i in 0..n {
            for j in 0..n {
                // τ1 = L u: L̄ += g uᵀ; τ2 = L v: L̄ += g vᵀ; τ2 = A w: Ā += g wᵀ.
                s.lbar[i * n + j] += g[i] * (s.u[j] + s.v[j]);
                s.abar[i * n + j] += g[i] * s.w[j];
            }
        }
        for j in 0..n {
            // ū_j = v̄_j = (Lᵀ g)_j; w̄ += Aᵀ g.
            let ltg: f64 = (0..n).map(|i| s.l[i * n + j] * g[i]).sum();
            let atg: f64 = (0..n).map(|i| s.a[i * n + j] * g[i]).sum();
            s.wbar[j] += atg;
            for i in 0..n {
                // u = Lᵀ q̈: L̄ += q̈ ūᵀ; v = Aᵀ q̇: Ā += q̇ v̄ᵀ.
                s.lbar[i * n + j] += qdd[i] * ltg;
                s.abar[i * n + j] += qd[i] * ltg;
            }
        }
        // τ3_k = −q̇ᵀ L_k w: L̄_k −= g_k q̇ wᵀ; w̄ −= Σ_k g_k L_kᵀ q̇.
        for k in 0..n {
            let lk = &s.lk[k * nn..(k + 1) * nn];
            for c in 0..n {
                let t: f64 = (0..n).map(|r| lk[r * n + c] * qd[r]).sum();
                s.wbar[c] -= g[k] * t;
            }
            for r in 0..n {
                for c in 0..n {
                    s.lkbar[k * nn + r * n + c] -= g[k] * qd[r] * s.w[c];
                }
            }
        }
        // w = Lᵀ q̇: L̄ += q̇ w̄ᵀ; A = Σ q̇_k L_k: L̄_k += q̇_k Ā.
        for i in 0..n {
            for j in 0..n {
                s.lbar[i * n + j] += qd[i] * s.wbar[j];
            }
        }
        for k in 0..n {
            for e in 0..nn {
                s.lkbar[k * nn + e] += qd[k] * s.abar[e];
            }
        }
        // Into the mass network's output and tangents.
        let tri = n * (n + 1) / 2;
        for e in 0..tri {
            let (i, j) = entry(n, e);
            let raw = s.lt.output()[e];
            if i == j {
                let sg = sigmoid(raw);
                let mut yb = s.lbar[i * n + i] * sg;
                for k in 0..n {
                    let lkb = s.lkbar[k * nn + i * n + i];
                    yb += lkb * sg * (1.0 - sg) * s.lt.tangent(k)[e];
                    s.tbar_l[k * tri + e] = lkb * sg;
                }
                s.ybar_l[e] = yb;
            } else {
                s.ybar_l[e] = s.lbar[i * n + j];
                for k in 0..n {
                    s.tbar_l[k * tri + e] = s.lkbar[k * nn + i * n + j];
                }
            }
        }
        let (gl, rest) = grad.split_at_mut(self.l_theta.len());
        let (gv, rest) = rest.split_at_mut(self.v_theta.len());
        backward(&self.l_sizes, &self.l_theta, &mut s.lt, &s.ybar_l, &s.tbar_l, gl);
        // ∂V/∂q_k enters τ_k.
        s.ybar_v[0] = 0.0;
        s.tbar_v.copy_from_slice(g);
        backward(&self.v_sizes, &self.v_theta, &mut s.vt, &s.ybar_v, &s.tbar_v, gv);
        let (gd, gc) = rest.split_at_mut(n);
        for i in 0..n {
            gd[i] += g[i] * qd[i] * sigmoid(self.viscous[i]);
            gc[i] += g[i] * (qd[i] / COULOMB_SMOOTHING).tanh() * sigmoid(self.coulomb[i]);
        }
    }

    // Over 80 lines: the training loop (epochs, batches, the validation check and patience)
    // in one place, as the networks' trainer of nn keeps its own.
    /// Fits on `train`, the epoch of least validation error kept (the last without
    /// validation rows).
    ///
    /// # Errors
    /// Outputs that are not one torque per joint, settings out of range, no rows, a
    /// diverging fit.
    pub fn fit(
        spec: LagrangianSpec,
        train: &Samples,
        validation: Option<&Samples>,
    ) -> Result<Self> {
        let n = train.dof;
        if train.outputs != n {
            return Err(config(
                "method",
                format!(
                    "the Lagrangian network predicts joint torques: {} outputs for {n} joints",
                    train.outputs
                ),
            ));
        }
        if spec.hidden == 0 || spec.layers == 0 || spec.batch == 0 || spec.every == 0 {
            return Err(config("lagrangian", "hidden, layers, batch and every must be ≥ 1"));
        }
        if !(spec.learning_rate > 0.0 && spec.learning_rate.is_finite()) {
            return Err(config("lagrangian.learning_rate", "must be positive"));
        }
        if train.is_empty() {
            return Err(InvdynError::TooFewRows { rows: 0, needed: "rows to fit".into() });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
        let mut m = Lagrangian::initial(spec, n, &mut rng);
        let (_, sd) = crate::column_moments(&train.y, n);
        let weight: Vec<f64> = sd.iter().map(|s| 1.0 / (s * s)).collect();
        let mut adam = Adam::new(m.parameter_count(), spec.learning_rate);
        let mut grad = vec![0.0; m.parameter_count()];
        let mut s = m.scratch();
        let (mut tau, mut g) = (vec![0.0; n], vec![0.0; n]);
        let mut order: Vec<usize> = (0..train.len()).collect();
        let val = validation.filter(|v| !v.is_empty());
        let mut best: Option<(f64, Lagrangian)> = None;
        let mut since = 0;
        for epoch in 1..=spec.epochs {
            order.shuffle(&mut rng);
            for batch in order.chunks(spec.batch) {
                grad.iter_mut().for_each(|v| *v = 0.0);
                for &r in batch {
                    let x = train.row(r);
                    let (qd, qdd) = (&x[n..2 * n], &x[2 * n..]);
                    m.predict_row(x, &mut s, &mut tau);
                    for i in 0..n {
                        g[i] = 2.0 * (tau[i] - train.target(r)[i]) * weight[i] / batch.len() as f64;
                    }
                    m.gradient(qd, qdd, &g, &mut s, &mut grad);
                }
                if grad.iter().any(|v| !v.is_finite()) {
                    return Err(InvdynError::Numerical {
                        what: "lagrangian",
                        message: format!("the gradient left the finite numbers in epoch {epoch}"),
                    });
                }
                adam.step(&grad, &mut m);
            }
            m.epochs = epoch;
            if epoch % spec.every == 0 || epoch == spec.epochs {
                let score = match val {
                    Some(v) => {
                        let e = crate::nmse(&v.y, &m.predict(&v.x)?, n);
                        e.iter().sum::<f64>() / n as f64
                    }
                    None => 0.0,
                };
                if !score.is_finite() {
                    return Err(InvdynError::Numerical {
                        what: "lagrangian",
                        message: format!("the validation error is not finite after epoch {epoch}"),
                    });
                }
                if val.is_none() || best.as_ref().is_none_or(|(b, _)| score < *b) {
                    m.kept = epoch;
                    best = Some((score, m.clone()));
                    since = 0;
                } else {
                    since += 1;
                    if since >= spec.patience {
                        break;
                    }
                }
            }
        }
        let trained = m.epochs;
        let mut out = best.map_or(m, |b| b.1);
        out.epochs = trained;
        Ok(out)
    }

    /// Glorot-initialised networks (outputs scaled down), dissipation near zero.
    fn initial(spec: LagrangianSpec, n: usize, rng: &mut ChaCha8Rng) -> Self {
        let mut sizes = vec![n];
        sizes.extend(std::iter::repeat_n(spec.hidden, spec.layers));
        let (mut l_sizes, mut v_sizes) = (sizes.clone(), sizes);
        l_sizes.push(n * (n + 1) / 2);
        v_sizes.push(1);
        let mut l_theta = vec![0.0; Net::parameters(&l_sizes)];
        let mut v_theta = vec![0.0; Net::parameters(&v_sizes)];
        Net::init(&l_sizes, rng, 0.1, &mut l_theta);
        Net::init(&v_sizes, rng, 0.1, &mut v_theta);
        Lagrangian {
            dof: n,
            spec,
            l_sizes,
            l_theta,
            v_sizes,
            v_theta,
            viscous: vec![-5.0; n],
            coulomb: vec![-5.0; n],
            epochs: 0,
            kept: 0,
        }
    }

    fn parameter_count(&self) -> usize {
        self.l_theta.len() + self.v_theta.len() + 2 * self.dof
    }

    /// Predictions for every row of `x`.
    ///
    /// # Errors
    /// `x` not a whole number of rows.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<f64>> {
        let n = self.dof;
        let rows = crate::samples::input_rows(x, n)?;
        let mut out = vec![0.0; rows * n];
        let mut s = self.scratch();
        for (row, o) in x.chunks_exact(3 * n).zip(out.chunks_exact_mut(n)) {
            self.predict_row(row, &mut s, o);
        }
        Ok(out)
    }
}

/// Adam (Kingma & Ba 2015) over the model's parameters in [`Lagrangian::gradient`]'s order.
struct Adam {
    m: Vec<f64>,
    v: Vec<f64>,
    t: i32,
    rate: f64,
}

impl Adam {
    fn new(n: usize, rate: f64) -> Self {
        Adam { m: vec![0.0; n], v: vec![0.0; n], t: 0, rate }
    }

    fn step(&mut self, grad: &[f64], model: &mut Lagrangian) {
        let (b1, b2, eps) = (0.9f64, 0.999f64, 1e-8);
        self.t += 1;
        let (c1, c2) = (1.0 - b1.powi(self.t), 1.0 - b2.powi(self.t));
        let params = model
            .l_theta
            .iter_mut()
            .chain(model.v_theta.iter_mut())
            .chain(model.viscous.iter_mut())
            .chain(model.coulomb.iter_mut());
        for (k, p) in params.enumerate() {
            let g = grad[k];
            self.m[k] = b1 * self.m[k] + (1.0 - b1) * g;
            self.v[k] = b2 * self.v[k] + (1.0 - b2) * g * g;
            *p -= self.rate * (self.m[k] / c1) / ((self.v[k] / c2).sqrt() + eps);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(n: usize, seed: u64) -> Lagrangian {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let l_sizes = vec![n, 7, 5, n * (n + 1) / 2];
        let v_sizes = vec![n, 6, 1];
        let mut l_theta = vec![0.0; Net::parameters(&l_sizes)];
        let mut v_theta = vec![0.0; Net::parameters(&v_sizes)];
        Net::init(&l_sizes, &mut rng, 1.0, &mut l_theta);
        Net::init(&v_sizes, &mut rng, 1.0, &mut v_theta);
        Lagrangian {
            dof: n,
            spec: LagrangianSpec::default(),
            l_sizes,
            l_theta,
            v_sizes,
            v_theta,
            viscous: vec![0.3; n],
            coulomb: vec![-0.2; n],
            epochs: 0,
            kept: 0,
        }
    }

    fn parameters(m: &mut Lagrangian) -> Vec<&mut f64> {
        m.l_theta
            .iter_mut()
            .chain(m.v_theta.iter_mut())
            .chain(m.viscous.iter_mut())
            .chain(m.coulomb.iter_mut())
            .collect()
    }

    #[test]
    fn the_gradient_is_the_derivative_of_the_torque() {
        let n = 3;
        let mut m = model(n, 4);
        let x = [0.3, -0.7, 1.1, 0.4, -0.2, 0.9, -1.3, 0.5, 0.8];
        let g = [0.7, -1.1, 0.4];
        let mut s = m.scratch();
        let mut tau = vec![0.0; n];
        m.predict_row(&x, &mut s, &mut tau);
        let mut grad = vec![0.0; m.parameter_count()];
        m.gradient(&x[n..2 * n], &x[2 * n..], &g, &mut s, &mut grad);
        let objective = |m: &Lagrangian| {
            let mut s = m.scratch();
            let mut t = vec![0.0; n];
            m.predict_row(&x, &mut s, &mut t);
            t.iter().zip(&g).map(|(a, b)| a * b).sum::<f64>()
        };
        let count = m.parameter_count();
        let mut worst: f64 = 0.0;
        for k in (0..count).step_by(7).chain(count - 2 * n..count) {
            let h = 1e-6;
            let orig = *parameters(&mut m)[k];
            *parameters(&mut m)[k] = orig + h;
            let up = objective(&m);
            *parameters(&mut m)[k] = orig - h;
            let down = objective(&m);
            *parameters(&mut m)[k] = orig;
            let fd = (up - down) / (2.0 * h);
            worst = worst.max((fd - grad[k]).abs() / (1e-6 + fd.abs().max(grad[k].abs())));
        }
        assert!(worst < 1e-5, "relative gradient error {worst:e}");
    }

    #[test]
    fn the_torque_is_the_euler_lagrange_equation_of_its_own_mass_and_potential() {
        // τ − D q̇ − F tanh = M q̈ + C q̇ + ∇V, with M, ∇V and C from finite differences of
        // the mass matrix and the potential's tangent.
        let n = 2;
        let m = model(n, 9);
        let x = [0.4, -0.6, 0.7, -0.3, 0.2, 0.5];
        let (q, qd, qdd) = (&x[..2], &x[2..4], &x[4..]);
        let mut s = m.scratch();
        let mut tau = vec![0.0; n];
        m.predict_row(&x, &mut s, &mut tau);
        let grad_v: Vec<f64> = (0..n).map(|k| s.vt.tangent(k)[0]).collect();
        let mass = |q: &[f64]| {
            let mut s = m.scratch();
            let mut mm = vec![0.0; n * n];
            m.mass_matrix(q, &mut s, &mut mm);
            mm
        };
        let m0 = mass(q);
        let h = 1e-6;
        let dm: Vec<Vec<f64>> = (0..n)
            .map(|k| {
                let (mut a, mut b) = (q.to_vec(), q.to_vec());
                a[k] += h;
                b[k] -= h;
                mass(&a).iter().zip(mass(&b)).map(|(p, q)| (p - q) / (2.0 * h)).collect()
            })
            .collect();
        for i in 0..n {
            let mut want = grad_v[i];
            for j in 0..n {
                want += m0[i * n + j] * qdd[j];
                for k in 0..n {
                    // Ṁ q̇ − ½ ∂(q̇ᵀMq̇)/∂q_i.
                    want +=
                        dm[k][i * n + j] * qd[k] * qd[j] - 0.5 * qd[j] * dm[i][j * n + k] * qd[k];
                }
            }
            want += softplus(m.viscous[i]) * qd[i]
                + softplus(m.coulomb[i]) * (qd[i] / COULOMB_SMOOTHING).tanh();
            assert!((tau[i] - want).abs() < 1e-6 * (1.0 + want.abs()), "{i}: {} vs {want}", tau[i]);
        }
        // M is symmetric positive definite.
        assert!(
            (m0[1] - m0[2]).abs() < 1e-12 && m0[0] > 0.0 && m0[0] * m0[3] - m0[1] * m0[2] > 0.0
        );
    }
}
