//! The ARD squared-exponential kernel, its Gram matrices, and the log marginal likelihood
//! with its gradient (GPML Eqs. 5.8–5.9).

use faer::Mat;
use serde::{Deserialize, Serialize};

use super::factor::Factor;
use crate::error::Result;

/// One output's kernel hyper-parameters, as logarithms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hyper {
    /// `log ℓ_d` per standardised input.
    pub log_length: Vec<f64>,
    /// `log σ_f` (standardised target units).
    pub log_signal: f64,
    /// `log σ_n`.
    pub log_noise: f64,
}

impl Hyper {
    /// The start of the fit: `ℓ_d = √inputs`, `σ_f = 1`, `σ_n = 0.1`.
    pub(super) fn start(din: usize) -> Hyper {
        Hyper {
            log_length: vec![0.5 * (din as f64).ln(); din],
            log_signal: 0.0,
            log_noise: 0.1f64.ln(),
        }
    }

    /// Box bounds of the optimised vector: `ℓ ∈ [e⁻³, e⁶]`, `σ_f ∈ [e⁻⁵, e⁵]`,
    /// `σ_n ∈ [10⁻⁴, 1]` (a noise floor keeps the matrix well conditioned).
    pub(super) fn bounds(din: usize) -> Vec<(f64, f64)> {
        let mut b = vec![(-3.0, 6.0); din];
        b.push((-5.0, 5.0));
        b.push((1e-4f64.ln(), 0.0));
        b
    }

    pub(super) fn to_vector(&self) -> Vec<f64> {
        let mut v = self.log_length.clone();
        v.push(self.log_signal);
        v.push(self.log_noise);
        v
    }

    pub(super) fn from_vector(p: &[f64]) -> Hyper {
        let d = p.len() - 2;
        Hyper { log_length: p[..d].to_vec(), log_signal: p[d], log_noise: p[d + 1] }
    }

    /// `σ_n²`.
    pub fn noise_variance(&self) -> f64 {
        (2.0 * self.log_noise).exp()
    }

    /// `k(a, b)` without noise.
    pub fn kernel(&self, a: &[f64], b: &[f64]) -> f64 {
        let mut s = 0.0;
        for d in 0..a.len() {
            let z = (a[d] - b[d]) * (-self.log_length[d]).exp();
            s += z * z;
        }
        (2.0 * self.log_signal - 0.5 * s).exp()
    }
}

/// `K(a, b) + noise·I` (the noise only on a square Gram of one set).
pub(super) fn gram(h: &Hyper, a: &[f64], b: &[f64], din: usize, noise: f64) -> Mat<f64> {
    let (na, nb) = (a.len() / din, b.len() / din);
    if std::ptr::eq(a, b) {
        let mut k = Mat::<f64>::zeros(na, na);
        gram_into(h, a, din, noise, &mut k);
        return k;
    }
    let inv: Vec<f64> = h.log_length.iter().map(|l| (-l).exp()).collect();
    let sa: Vec<f64> = a.iter().enumerate().map(|(i, v)| v * inv[i % din]).collect();
    let sb: Vec<f64> = b.iter().enumerate().map(|(i, v)| v * inv[i % din]).collect();
    let s2 = (2.0 * h.log_signal).exp();
    let mut k = Mat::from_fn(na, nb, |i, j| {
        let (x, y) = (&sa[i * din..(i + 1) * din], &sb[j * din..(j + 1) * din]);
        let d2: f64 = x.iter().zip(y).map(|(p, q)| (p - q) * (p - q)).sum();
        if d2 < super::UNDERFLOW {
            s2 * (-0.5 * d2).exp()
        } else {
            0.0
        }
    });
    if noise > 0.0 && na == nb {
        for i in 0..na {
            k[(i, i)] += noise;
        }
    }
    k
}

/// The buffers of [`log_marginal_likelihood`] on `n` rows, kept between evaluations
/// ([`Factor`]'s reason).
pub(super) struct Work {
    k: Mat<f64>,
    factor: Factor,
}

impl Work {
    pub(super) fn new(n: usize) -> Work {
        Work { k: Mat::zeros(n, n), factor: Factor::new(n) }
    }
}

/// The Gram of one set, `K(xs, xs) + noise·I`, into `k` (every entry written). Symmetric to
/// the bit ((p − q)² = (q − p)²): half the exponentials, the upper triangle mirrored.
fn gram_into(h: &Hyper, xs: &[f64], din: usize, noise: f64, k: &mut Mat<f64>) {
    let n = xs.len() / din;
    let inv: Vec<f64> = h.log_length.iter().map(|l| (-l).exp()).collect();
    let sx: Vec<f64> = xs.iter().enumerate().map(|(i, v)| v * inv[i % din]).collect();
    let s2 = (2.0 * h.log_signal).exp();
    for j in 0..n {
        let y = &sx[j * din..(j + 1) * din];
        for i in j..n {
            let x = &sx[i * din..(i + 1) * din];
            let d2: f64 = x.iter().zip(y).map(|(p, q)| (p - q) * (p - q)).sum();
            let v = if d2 < super::UNDERFLOW { s2 * (-0.5 * d2).exp() } else { 0.0 };
            k[(i, j)] = v;
            k[(j, i)] = v;
        }
    }
    if noise > 0.0 {
        for i in 0..n {
            k[(i, i)] += noise;
        }
    }
}

/// `log p(y | X, h) = −½ yᵀα − Σ log L_ii − n/2 log 2π`; with `grad`, its gradient in
/// `(log ℓ, log σ_f, log σ_n)`: `½ tr((ααᵀ − K⁻¹) ∂K/∂θ)`. `work` is sized for `y.len()` rows.
pub(super) fn log_marginal_likelihood(
    h: &Hyper,
    xs: &[f64],
    y: &[f64],
    din: usize,
    grad: Option<&mut [f64]>,
    work: &mut Work,
) -> Result<f64> {
    let n = y.len();
    let noise = h.noise_variance();
    gram_into(h, xs, din, noise, &mut work.k);
    let (k, factor) = (&work.k, &mut work.factor);
    factor.factor(k.as_ref())?;
    let mut alpha = Mat::from_fn(n, 1, |r, _| y[r]);
    factor.solve_in_place(alpha.as_mut());
    let l = factor.l();
    let logdet: f64 = (0..n).map(|i| l[(i, i)].ln()).sum();
    let fit: f64 = (0..n).map(|i| y[i] * alpha[(i, 0)]).sum();
    let value = -0.5 * fit - logdet - 0.5 * n as f64 * (2.0 * std::f64::consts::PI).ln();
    if let Some(g) = grad {
        let kinv = factor.inverse();
        g.iter_mut().for_each(|v| *v = 0.0);
        let inv2: Vec<f64> = h.log_length.iter().map(|l| (-2.0 * l).exp()).collect();
        let mut trace_w = 0.0;
        let a: Vec<f64> = (0..n).map(|i| alpha[(i, 0)]).collect();
        for i in 0..n {
            // Row i read as column i (contiguous): K and K⁻¹ are symmetric to the bit (the
            // Gram mirrored, the inverse filled from its lower triangle).
            let (kc, ic) = (k.col_as_slice(i), kinv.col_as_slice(i));
            let ai = a[i];
            for j in 0..i {
                g[din] += (ai * a[j] - ic[j]) * kc[j];
            }
            let w = ai * ai - ic[i];
            trace_w += w;
            g[din] += w * (kc[i] - noise);
            let x = &xs[i * din..(i + 1) * din];
            for j in i + 1..n {
                let wk = (ai * a[j] - ic[j]) * kc[j];
                g[din] += wk;
                // Symmetric: the pair (i, j) and (j, i) each contribute ½ w k d².
                let z = &xs[j * din..(j + 1) * din];
                for d in 0..din {
                    let diff = x[d] - z[d];
                    g[d] += wk * diff * diff * inv2[d];
                }
            }
        }
        // ∂K/∂log σ_f = 2 K_f: ½ tr(W 2K_f) = Σ W∘K_f.
        // ∂K/∂log σ_n = 2σ_n² I: ½ tr(W 2σ_n² I) = σ_n² tr W.
        g[din + 1] = noise * trace_w;
    }
    Ok(value)
}
