//! One full-batch pass of the joint stage over a data set (error and gradient), and the
//! Jacobian of its residuals for Levenberg–Marquardt.

use nalgebra::{DMatrix, DVector};

use super::{Known, Residual};
use crate::error::Result;
use crate::Samples;

/// Rows per block of the network's batched passes: large enough for the matrix kernels,
/// small enough that a block's activations stay in cache.
pub(super) const BLOCK: usize = 256;

/// Scratch of one pass over a data set.
pub(super) struct PassBuffers {
    pub(super) net_ws: neuromotor_nn::Workspace,
    /// The network over blocks of rows, and the block's outputs and output gradients.
    pub(super) batch: neuromotor_nn::BatchWorkspace,
    pub(super) yb: Vec<f64>,
    pub(super) dyb: Vec<f64>,
    pub(super) g_psi: Vec<f64>,
    pub(super) tau_k: Vec<f64>,
    pub(super) y: Vec<f64>,
    /// Per-output sum of squared errors, in units of σ².
    pub(super) sse: Vec<f64>,
}

/// What a pass needs of the model being trained.
pub(super) struct Pass<'a> {
    pub(super) known: Option<&'a Known>,
    pub(super) sigma: &'a [f64],
    pub(super) din: usize,
    pub(super) n_out: usize,
    pub(super) kp: usize,
}

impl Pass<'_> {
    /// One pass over a data set, filling `buf.sse`; with `grad`, also accumulates the
    /// gradient of the mean normalised squared error (known part into `buf.g_psi`, network
    /// part into `grad[kp..]`).
    pub(super) fn run(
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
    #[expect(
        clippy::too_many_arguments,
        reason = "the joint stage's state, each borrowed differently"
    )]
    pub(super) fn jacobian(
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
pub(super) struct LmBuffers {
    pub(super) jac: DMatrix<f64>,
    pub(super) r: DVector<f64>,
    pub(super) jtj: DMatrix<f64>,
    pub(super) g: DVector<f64>,
    pub(super) cand: Vec<f64>,
    pub(super) unit: Vec<f64>,
    pub(super) g_theta: Vec<f64>,
    pub(super) net_grad: Vec<f64>,
}

/// Cached designs of a data set.
pub(super) struct Cached<'a> {
    pub(super) data: &'a Samples,
    pub(super) design: Vec<f64>,
    pub(super) xs: Vec<f64>,
}
