//! One receptive field of LWPR: a Gaussian window, its incremental partial least squares, and
//! the gradient step of its distance metric. Our reading of Vijayakumar, D'Souza & Schaal
//! (2005), Tables 3 and 4, for a diagonal metric without second-order meta-learning.

use serde::{Deserialize, Serialize};

use super::LwprSpec;

/// A receptive field. Arrays of projections hold `max_projections` rows of `inputs` values,
/// of which the first `n_reg` are in use.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct Field {
    /// Centre.
    c: Vec<f64>,
    /// The diagonal of the metric's factor `M` (`D = M²`).
    m: Vec<f64>,
    /// The metric's learning rate per input.
    alpha: Vec<f64>,
    /// The weighted input mean and target mean.
    x0: Vec<f64>,
    beta0: f64,
    /// Projections in use.
    n_reg: usize,
    /// Per projection: the accumulated direction `Σ w x_res y_res`, its unit vector, the
    /// deflation `p`, and the statistics `Σ w s x_res`.
    sxy: Vec<f64>,
    u: Vec<f64>,
    p: Vec<f64>,
    ssx: Vec<f64>,
    /// Per projection: `β`, `Σ w s²`, `Σ w s y_res`, the leave-one-out error sums, the
    /// gradient statistics `H` and `r`, the weights and the data counts.
    beta: Vec<f64>,
    ss2: Vec<f64>,
    ssy: Vec<f64>,
    sum_e_cv2: Vec<f64>,
    h: Vec<f64>,
    r: Vec<f64>,
    sum_w: Vec<f64>,
    n_data: Vec<f64>,
    /// The fitted error sum (after update) of the last projection.
    sum_e2: f64,
    /// Forgetting factor.
    lambda: f64,
    trusted: bool,
}

/// Buffers of a field's update and prediction.
#[derive(Debug, Clone)]
pub(super) struct Scratch {
    /// `x − c`.
    dx: Vec<f64>,
    /// `x − x0`.
    z: Vec<f64>,
    /// Input residuals per projection stage (`max_projections + 1` rows).
    xres: Vec<f64>,
    s: Vec<f64>,
    e_cv: Vec<f64>,
    target: Vec<f64>,
}

impl Scratch {
    pub(super) fn new(din: usize, r: usize) -> Self {
        Scratch {
            dx: vec![0.0; din],
            z: vec![0.0; din],
            xres: vec![0.0; (r + 1) * din],
            s: vec![0.0; r],
            e_cv: vec![0.0; r],
            target: vec![0.0; r],
        }
    }
}

impl Field {
    /// A field with every array made, not yet started.
    pub(super) fn blank(din: usize, r: usize) -> Self {
        Field {
            c: vec![0.0; din],
            m: vec![0.0; din],
            alpha: vec![0.0; din],
            x0: vec![0.0; din],
            beta0: 0.0,
            n_reg: 0,
            sxy: vec![0.0; r * din],
            u: vec![0.0; r * din],
            p: vec![0.0; r * din],
            ssx: vec![0.0; r * din],
            beta: vec![0.0; r],
            ss2: vec![0.0; r],
            ssy: vec![0.0; r],
            sum_e_cv2: vec![0.0; r],
            h: vec![0.0; r],
            r: vec![0.0; r],
            sum_w: vec![0.0; r],
            n_data: vec![0.0; r],
            sum_e2: 0.0,
            lambda: 0.0,
            trusted: false,
        }
    }

    /// The field's sizes and numbers checked (a model file's).
    pub(super) fn validate(&self, din: usize, r: usize) -> std::result::Result<(), String> {
        let vecs: [(&str, &Vec<f64>, usize); 16] = [
            ("c", &self.c, din),
            ("m", &self.m, din),
            ("alpha", &self.alpha, din),
            ("x0", &self.x0, din),
            ("sxy", &self.sxy, r * din),
            ("u", &self.u, r * din),
            ("p", &self.p, r * din),
            ("ssx", &self.ssx, r * din),
            ("beta", &self.beta, r),
            ("ss2", &self.ss2, r),
            ("ssy", &self.ssy, r),
            ("sum_e_cv2", &self.sum_e_cv2, r),
            ("h", &self.h, r),
            ("r", &self.r, r),
            ("sum_w", &self.sum_w, r),
            ("n_data", &self.n_data, r),
        ];
        for (name, v, len) in vecs {
            if v.len() != len || v.iter().any(|x| !x.is_finite()) {
                return Err(format!("a field's {name}: {} values, {len} finite wanted", v.len()));
            }
        }
        if self.n_reg == 0 || self.n_reg > r {
            return Err(format!("a field has {} projections (1 to {r})", self.n_reg));
        }
        if !(self.beta0.is_finite() && self.lambda > 0.0 && self.lambda < 1.0) {
            return Err("a field's beta0 or lambda is out of range".into());
        }
        Ok(())
    }

    /// Starts the field at `x` with target `y`: the metric `parent`'s or the initial one, two
    /// projections (one where the inputs are one-dimensional), nothing learnt.
    pub(super) fn start(&mut self, spec: &LwprSpec, x: &[f64], y: f64, parent: Option<&[f64]>) {
        let din = x.len();
        let r = self.beta.len();
        self.c.copy_from_slice(x);
        match parent {
            Some(m) => self.m.copy_from_slice(m),
            None => self.m.iter_mut().for_each(|v| *v = (spec.init_d / din as f64).sqrt()),
        }
        self.alpha.iter_mut().for_each(|a| *a = spec.init_alpha);
        self.x0.copy_from_slice(x);
        self.beta0 = y;
        self.n_reg = 2.min(r).min(din);
        for v in [&mut self.sxy, &mut self.p, &mut self.ssx, &mut self.u] {
            v.iter_mut().for_each(|a| *a = 0.0);
        }
        // Until data turn them, the first projections follow the first inputs.
        for k in 0..r.min(din) {
            self.u[k * din + k] = 1.0;
        }
        for v in [
            &mut self.beta,
            &mut self.ssy,
            &mut self.sum_e_cv2,
            &mut self.h,
            &mut self.r,
            &mut self.n_data,
        ] {
            v.iter_mut().for_each(|a| *a = 0.0);
        }
        self.ss2.iter_mut().for_each(|a| *a = 1e-10);
        self.sum_w.iter_mut().for_each(|a| *a = 1e-10);
        self.sum_e2 = 0.0;
        self.lambda = spec.init_lambda;
        self.trusted = false;
    }

    /// Whether enough data have passed through to predict with.
    pub(super) fn trusted(&self) -> bool {
        self.trusted
    }

    /// The metric's factor.
    pub(super) fn metric(&self) -> &[f64] {
        &self.m
    }

    fn activation(&self, x: &[f64], dx: &mut [f64]) -> f64 {
        let mut q = 0.0;
        for i in 0..x.len() {
            dx[i] = x[i] - self.c[i];
            q += self.m[i] * self.m[i] * dx[i] * dx[i];
        }
        (-0.5 * q).exp()
    }

    /// The projections of `z` (zero-mean input) into `s`, the input residual before each
    /// stage into `xres` (stage `k` at row `k`).
    fn project(&self, z: &[f64], s: &mut [f64], xres: &mut [f64]) {
        let din = z.len();
        xres[..din].copy_from_slice(z);
        for k in 0..self.n_reg {
            let (done, rest) = xres.split_at_mut((k + 1) * din);
            let cur = &done[k * din..];
            let u = &self.u[k * din..(k + 1) * din];
            let sk: f64 = cur.iter().zip(u).map(|(a, b)| a * b).sum();
            s[k] = sk;
            let p = &self.p[k * din..(k + 1) * din];
            for i in 0..din {
                rest[i] = cur[i] - sk * p[i];
            }
        }
    }

    /// The local prediction at `x` and the activation, when the field is trusted and active.
    pub(super) fn predict(&self, x: &[f64], sc: &mut Scratch) -> Option<(f64, f64)> {
        if !self.trusted {
            return None;
        }
        let w = self.activation(x, &mut sc.dx);
        if w <= 1e-3 {
            return None;
        }
        let din = x.len();
        for i in 0..din {
            sc.dx[i] = x[i] - self.x0[i];
        }
        self.project(&sc.dx, &mut sc.s, &mut sc.xres);
        let last = self.n_reg - 1;
        let mut y = self.beta0;
        for k in 0..self.n_reg {
            // A projection with little data behind it does not predict yet.
            if k == last && self.n_data[k] <= 2.0 * din as f64 {
                continue;
            }
            y += self.beta[k] * sc.s[k];
        }
        Some((w, y))
    }

    /// Learns from `(x, y)` (standardised) if the field is active; its activation.
    pub(super) fn update(&mut self, spec: &LwprSpec, x: &[f64], y: f64, sc: &mut Scratch) -> f64 {
        let w = self.activation(x, &mut sc.dx);
        if w <= 1e-3 {
            return w;
        }
        let din = x.len();
        let lam = self.lambda;
        // The weighted means.
        let wold = lam * self.sum_w[0];
        let wnew = wold + w;
        for i in 0..din {
            self.x0[i] = (wold * self.x0[i] + w * x[i]) / wnew;
        }
        self.beta0 = (wold * self.beta0 + w * y) / wnew;
        let ymz = y - self.beta0;
        for i in 0..din {
            sc.z[i] = x[i] - self.x0[i];
        }
        // Projections before the update; leave-one-out errors and each stage's target.
        self.project(&sc.z, &mut sc.s, &mut sc.xres);
        let n = self.n_reg;
        let mut acc = 0.0;
        for k in 0..n {
            sc.target[k] = ymz - acc;
            acc += self.beta[k] * sc.s[k];
            sc.e_cv[k] = ymz - acc;
        }
        let slow = 0.9 + 0.1 * lam;
        for k in 0..n {
            let xr = &sc.xres[k * din..(k + 1) * din];
            let row = k * din..(k + 1) * din;
            let (sxy, ssx) = (&mut self.sxy[row.clone()], &mut self.ssx[row.clone()]);
            for i in 0..din {
                sxy[i] = slow * sxy[i] + w * sc.target[k] * xr[i];
                ssx[i] = lam * ssx[i] + w * sc.s[k] * xr[i];
            }
            let norm = sxy.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm > 1e-12 {
                for (u, v) in self.u[row.clone()].iter_mut().zip(sxy.iter()) {
                    *u = v / norm;
                }
            }
            self.ss2[k] = lam * self.ss2[k] + w * sc.s[k] * sc.s[k];
            self.ssy[k] = lam * self.ssy[k] + w * sc.target[k] * sc.s[k];
            self.beta[k] = self.ssy[k] / self.ss2[k];
            for (p, v) in self.p[row].iter_mut().zip(ssx.iter()) {
                *p = v / self.ss2[k];
            }
        }
        // The fitted error after the update.
        self.project(&sc.z, &mut sc.s, &mut sc.xres);
        if self.n_data[n - 1] <= 2.0 * din as f64 {
            sc.s[n - 1] = 0.0;
        }
        let yp: f64 = (0..n).map(|k| self.beta[k] * sc.s[k]).sum();
        let e = ymz - yp;
        if self.n_data[0] * (1.0 - lam) > 0.1 {
            for k in 0..n {
                self.sum_e_cv2[k] = lam * self.sum_e_cv2[k] + w * sc.e_cv[k] * sc.e_cv[k];
            }
            self.sum_e2 = lam * self.sum_e2 + w * e * e;
        }
        if self.n_data[0] > 2.0 * din as f64 {
            self.trusted = true;
        }
        if spec.update_d {
            // sc.dx still holds x − c, from the activation.
            self.update_metric(spec, w, sc.e_cv[n - 1], e, &sc.s, &sc.dx);
        }
        self.maybe_add_projection(spec, din);
        for k in 0..self.n_reg {
            self.sum_w[k] = lam * self.sum_w[k] + w;
            self.n_data[k] = lam * self.n_data[k] + 1.0;
        }
        self.lambda = spec.tau_lambda * lam + spec.final_lambda * (1.0 - spec.tau_lambda);
        w
    }

    /// The metric's gradient step (Table 4, diagonal, first order).
    fn update_metric(&mut self, spec: &LwprSpec, w: f64, e_cv: f64, e: f64, s: &[f64], dx: &[f64]) {
        let (din, n, lam) = (dx.len(), self.n_reg, self.lambda);
        if self.n_data[0] <= 0.1 / (1.0 - lam) {
            return;
        }
        let mut h = 0.0;
        for k in 0..n {
            h += s[k] * s[k] / self.ss2[k];
        }
        let h = w * h;
        let big_w = lam * self.sum_w[0] + w;
        let big_e = self.sum_e_cv2[n - 1];
        let tm = (self.sum_e2 / (big_e + 1e-10)).powi(4).min(1.0);
        let mut dj1dw = -big_e / (big_w * big_w) + e_cv * e_cv / big_w;
        for k in 0..n {
            let ps = s[k] / self.ss2[k];
            dj1dw -= (2.0 * ps * e * self.h[k] + 2.0 * ps * ps * self.r[k]) / big_w;
        }
        let penalty = spec.penalty / din as f64;
        let max_m = self.m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let dwdq = -0.5 * w;
        for i in 0..din {
            let mi = self.m[i];
            let dwdm = dwdq * dx[i] * dx[i] * 2.0 * mi;
            let dj2dm = 2.0 * penalty * mi * mi * 2.0 * mi;
            let djdm = dwdm * dj1dw + w / big_w * dj2dm;
            let delta = self.alpha[i] * djdm * tm;
            if delta > 0.1 * max_m {
                self.alpha[i] *= 0.5;
            } else if delta.is_finite() {
                self.m[i] = mi - delta;
            }
        }
        let one_h = (1.0 - h).max(1e-10);
        for k in 0..n {
            self.h[k] = lam * self.h[k] + w / one_h * s[k] * e_cv * tm;
            self.r[k] = lam * self.r[k] + w * w * e_cv * e_cv / one_h * s[k] * s[k] * tm;
        }
    }

    /// Adds a projection when the last one's leave-one-out error is below `add_threshold` of
    /// the one before and both have seen enough data.
    fn maybe_add_projection(&mut self, spec: &LwprSpec, din: usize) {
        let n = self.n_reg;
        if n >= self.beta.len() || n >= din || n < 2 {
            return;
        }
        let mse = |k: usize| self.sum_e_cv2[k] / self.sum_w[k];
        let enough = self.n_data[n - 1] / self.n_data[0].max(1e-300) > 0.99
            && self.n_data[n - 1] * (1.0 - self.lambda) > 0.5;
        if enough && mse(n - 1) / mse(n - 2).max(1e-300) < spec.add_threshold {
            self.n_reg = n + 1;
            let k = n;
            for v in [&mut self.sxy, &mut self.p, &mut self.ssx] {
                v[k * din..(k + 1) * din].iter_mut().for_each(|a| *a = 0.0);
            }
            (self.beta[k], self.ssy[k], self.sum_e_cv2[k]) = (0.0, 0.0, 0.0);
            (self.h[k], self.r[k], self.n_data[k]) = (0.0, 0.0, 0.0);
            (self.ss2[k], self.sum_w[k]) = (1e-10, 1e-10);
        }
    }
}
