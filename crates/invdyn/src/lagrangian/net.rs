//! A small tanh network that carries, beside its output, the output's exact derivatives with
//! respect to each input (forward-mode tangents), and back-propagates through both: what the
//! Lagrangian network needs, whose torque is made of the derivatives of two networks. No crate
//! of ours or of the field's does second derivatives through a network's input Jacobian
//! allocation-free, so it is written out here (see DESIGN.md, "the engines we write").

use rand::Rng;
use serde::{Deserialize, Serialize};

/// Layer sizes and every weight and bias in one flat vector (what Adam steps).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct Net {
    pub(super) sizes: Vec<usize>,
}

impl Net {
    /// The number of parameters of layers `sizes` (input first).
    pub(super) fn parameters(sizes: &[usize]) -> usize {
        sizes.windows(2).map(|w| w[1] * w[0] + w[1]).sum()
    }

    /// Glorot-uniform weights, zero biases, the output layer scaled by `out_gain`.
    pub(super) fn init(sizes: &[usize], rng: &mut impl Rng, out_gain: f64, theta: &mut [f64]) {
        let mut at = 0;
        let layers = sizes.len() - 1;
        for (l, w) in sizes.windows(2).enumerate() {
            let (i, o) = (w[0], w[1]);
            let lim = (6.0 / (i + o) as f64).sqrt() * if l + 1 == layers { out_gain } else { 1.0 };
            for v in &mut theta[at..at + i * o] {
                *v = rng.random_range(-lim..=lim);
            }
            theta[at + i * o..at + i * o + o].iter_mut().for_each(|v| *v = 0.0);
            at += i * o + o;
        }
    }
}

/// The values and tangents of one forward pass, kept for the backward pass: per layer `l`
/// (0 the input), the activations `a[l]` (`sizes[l]`) and their tangents `t[l]`
/// (`inputs × sizes[l]`, tangent `k` the derivative along input `k`).
#[derive(Debug, Clone)]
pub(super) struct Tape {
    pub(super) a: Vec<Vec<f64>>,
    pub(super) t: Vec<Vec<f64>>,
    /// The pre-activations' tangents (the activations' are these times the slope).
    zt: Vec<Vec<f64>>,
    /// Adjoints of the same shapes, for the backward pass.
    abar: Vec<Vec<f64>>,
    tbar: Vec<Vec<f64>>,
}

impl Tape {
    pub(super) fn new(sizes: &[usize]) -> Self {
        let n = sizes[0];
        let mk = |m: usize| sizes.iter().map(|&s| vec![0.0; s * m]).collect::<Vec<_>>();
        Tape { a: mk(1), t: mk(n), zt: mk(n), abar: mk(1), tbar: mk(n) }
    }

    /// The output.
    pub(super) fn output(&self) -> &[f64] {
        self.a.last().expect("layers")
    }

    /// The output's tangent along input `k`.
    pub(super) fn tangent(&self, k: usize) -> &[f64] {
        let t = self.t.last().expect("layers");
        let o = t.len() / self.a[0].len();
        &t[k * o..(k + 1) * o]
    }
}

/// The forward pass of `x` with tangents `∂/∂x_k`, into `tape`.
pub(super) fn forward(sizes: &[usize], theta: &[f64], x: &[f64], tape: &mut Tape) {
    let n = sizes[0];
    let layers = sizes.len() - 1;
    tape.a[0].copy_from_slice(x);
    tape.t[0].iter_mut().for_each(|v| *v = 0.0);
    for k in 0..n {
        tape.t[0][k * n + k] = 1.0;
    }
    let mut at = 0;
    for l in 0..layers {
        let (i, o) = (sizes[l], sizes[l + 1]);
        let w = &theta[at..at + i * o];
        let b = &theta[at + i * o..at + i * o + o];
        at += i * o + o;
        let (lo, hi) = tape.a.split_at_mut(l + 1);
        let (ain, aout) = (&lo[l], &mut hi[0]);
        let (tlo, thi) = tape.t.split_at_mut(l + 1);
        let (tin, tout) = (&tlo[l], &mut thi[0]);
        let hidden = l + 1 < layers;
        for r in 0..o {
            let wr = &w[r * i..(r + 1) * i];
            let z = b[r] + wr.iter().zip(ain.iter()).map(|(p, q)| p * q).sum::<f64>();
            let (act, slope) = if hidden {
                let a = z.tanh();
                (a, 1.0 - a * a)
            } else {
                (z, 1.0)
            };
            aout[r] = act;
            for k in 0..n {
                let tk = &tin[k * i..(k + 1) * i];
                let dz: f64 = wr.iter().zip(tk).map(|(p, q)| p * q).sum();
                tout[k * o + r] = slope * dz;
                tape.zt[l + 1][k * o + r] = dz;
            }
        }
    }
}

/// Back-propagates the adjoints of the output (`ybar`) and of its tangents (`tbar`, tangent
/// `k` at `k × outputs`) through the pass on `tape`, adding the parameters' gradient to
/// `grad`.
pub(super) fn backward(
    sizes: &[usize],
    theta: &[f64],
    tape: &mut Tape,
    ybar: &[f64],
    tbar: &[f64],
    grad: &mut [f64],
) {
    let n = sizes[0];
    let layers = sizes.len() - 1;
    tape.abar[layers].copy_from_slice(ybar);
    tape.tbar[layers].copy_from_slice(tbar);
    let mut at = Net::parameters(sizes);
    for l in (0..layers).rev() {
        let (i, o) = (sizes[l], sizes[l + 1]);
        at -= i * o + o;
        let w = &theta[at..at + i * o];
        let hidden = l + 1 < layers;
        // Adjoints of the pre-activation and its tangents, in place of the layer's own.
        if hidden {
            for r in 0..o {
                let a = tape.a[l + 1][r];
                let (g1, g2) = (1.0 - a * a, -2.0 * a * (1.0 - a * a));
                let mut zbar = tape.abar[l + 1][r] * g1;
                for k in 0..n {
                    // The tangent was slope · ż: its adjoint reaches z through the slope.
                    let dz = tape.zt[l + 1][k * o + r];
                    let tb = tape.tbar[l + 1][k * o + r];
                    zbar += tb * g2 * dz;
                    tape.tbar[l + 1][k * o + r] = tb * g1;
                }
                tape.abar[l + 1][r] = zbar;
            }
        }
        let g = &mut grad[at..at + i * o + o];
        let (gw, gb) = g.split_at_mut(i * o);
        for r in 0..o {
            let zb = tape.abar[l + 1][r];
            gb[r] += zb;
            let row = &mut gw[r * i..(r + 1) * i];
            for c in 0..i {
                let mut v = zb * tape.a[l][c];
                for k in 0..n {
                    v += tape.tbar[l + 1][k * o + r] * tape.t[l][k * i + c];
                }
                row[c] += v;
            }
        }
        if l > 0 {
            let (lo, hi) = tape.abar.split_at_mut(l + 1);
            let (ab, zb) = (&mut lo[l], &hi[0]);
            let (tlo, thi) = tape.tbar.split_at_mut(l + 1);
            let (tb, ztb) = (&mut tlo[l], &thi[0]);
            ab.iter_mut().for_each(|v| *v = 0.0);
            tb.iter_mut().for_each(|v| *v = 0.0);
            for r in 0..o {
                let wr = &w[r * i..(r + 1) * i];
                for c in 0..i {
                    ab[c] += wr[c] * zb[r];
                    for k in 0..n {
                        tb[k * i + c] += wr[c] * ztb[k * o + r];
                    }
                }
            }
        }
    }
}
