//! A network over a block of rows at once: each affine node is one matrix–matrix product
//! (`matrixmultiply`'s kernels, which pick AVX/FMA at run time) instead of a matrix–vector
//! product per row. Full-batch training spends its time here; the per-row path
//! ([`Network::forward`]) stays the one for control steps.
//!
//! Row-major blocks: row `i` of the block holds what [`crate::Workspace`] holds for one sample.
//! Networks with temporal filters have state across rows and are refused.

use crate::error::{check_len, NnError, Result};
use crate::function::Activation;
use crate::fused::Kernel;
use crate::network::{product_backward, product_forward, Affine, Network, Op};

/// Scratch for [`Network::batch_forward`] and [`Network::batch_backward`] on up to
/// `capacity` rows. Allocated once by [`Network::batch_workspace`]; nothing allocates after.
#[derive(Debug, Clone)]
pub struct BatchWorkspace {
    capacity: usize,
    rows: usize,
    act_len: usize,
    pre_len: usize,
    x_len: usize,
    act: Vec<f64>,
    pre: Vec<f64>,
    x: Vec<f64>,
    dact: Vec<f64>,
    dpre: Vec<f64>,
    dx: Vec<f64>,
}

impl BatchWorkspace {
    /// The most rows one call takes.
    pub fn capacity(&self) -> usize {
        self.capacity
    }
}

/// `C ← α A B + β C` for strided `A` (m × k), `B` (k × n), `C` (m × n), bounds checked.
#[expect(
    clippy::too_many_arguments,
    reason = "BLAS's dgemm signature: shape, α, A and its strides, B, β, C"
)]
fn gemm(
    (m, k, n): (usize, usize, usize),
    a: &[f64],
    (rsa, csa): (usize, usize),
    b: &[f64],
    (rsb, csb): (usize, usize),
    beta: f64,
    c: &mut [f64],
    (rsc, csc): (usize, usize),
) {
    if m == 0 || n == 0 {
        return;
    }
    let last = |r: usize, c: usize, rs: usize, cs: usize| (r - 1) * rs + (c - 1) * cs;
    assert!(k == 0 || last(m, k, rsa, csa) < a.len(), "gemm: A out of bounds");
    assert!(k == 0 || last(k, n, rsb, csb) < b.len(), "gemm: B out of bounds");
    assert!(last(m, n, rsc, csc) < c.len(), "gemm: C out of bounds");
    if k == 0 {
        for i in 0..m {
            for j in 0..n {
                let v = &mut c[i * rsc + j * csc];
                *v = if beta == 0.0 { 0.0 } else { *v * beta };
            }
        }
        return;
    }
    // SAFETY: every element the product reads or writes lies within the slices (checked just
    // above), and `c` does not alias `a` or `b` (it is borrowed mutably).
    unsafe {
        matrixmultiply::dgemm(
            m,
            k,
            n,
            1.0,
            a.as_ptr(),
            rsa as isize,
            csa as isize,
            b.as_ptr(),
            rsb as isize,
            csb as isize,
            beta,
            c.as_mut_ptr(),
            rsc as isize,
            csc as isize,
        );
    }
}

/// `dz = g ⊙ f′` from the outputs `a`, the activation matched once, not per entry (so the
/// loop vectorises).
fn dense_gradient(f: Activation, g: &[f64], a: &[f64], dz: &mut [f64]) {
    let each = |f: Activation, dz: &mut [f64]| {
        for ((dz, &g), &a) in dz.iter_mut().zip(g).zip(a) {
            *dz = g * f.derivative_from_output(a);
        }
    };
    match f {
        Activation::Tanh => each(Activation::Tanh, dz),
        Activation::Sigmoid => each(Activation::Sigmoid, dz),
        Activation::Linear => each(Activation::Linear, dz),
    }
}

/// `Σ_r dz[r · pl + u]` for each unit `u < units`, handed to `add(u, sum)`: each sum over
/// the rows in order, from −0 (as `Iterator::sum` takes them), so the numbers of a sum per
/// unit — but read row by row, a group of units at a time, instead of down each unit's
/// column (one cache line a row for every unit).
fn bias_gradient(
    dz: &[f64],
    pl: usize,
    rows: usize,
    units: usize,
    mut add: impl FnMut(usize, f64),
) {
    const GROUP: usize = 64;
    for u0 in (0..units).step_by(GROUP) {
        let n = GROUP.min(units - u0);
        let mut acc = [-0.0; GROUP];
        for r in 0..rows {
            let row = &dz[r * pl + u0..r * pl + u0 + n];
            for (a, &d) in acc.iter_mut().zip(row) {
                *a += d;
            }
        }
        for (k, &s) in acc[..n].iter().enumerate() {
            add(u0 + k, s);
        }
    }
}

/// The first index when `inputs` are consecutive (read in place, no gather).
fn contiguous(inputs: &[usize]) -> Option<usize> {
    let first = *inputs.first()?;
    inputs.iter().enumerate().all(|(k, &i)| i == first + k).then_some(first)
}

impl Network {
    /// Scratch for blocks of up to `capacity` rows.
    ///
    /// # Errors
    /// A network with temporal filters (its rows are not independent), or `capacity` zero.
    pub fn batch_workspace(&self, capacity: usize) -> Result<BatchWorkspace> {
        if self.n_filters > 0 {
            return Err(NnError::Config {
                field: "batch",
                message: "a network with temporal filters runs one tick at a time, not in blocks"
                    .into(),
            });
        }
        if capacity == 0 {
            return Err(NnError::Config {
                field: "batch", message: "capacity must be ≥ 1".into()
            });
        }
        let (a, p, x) = (self.act_len, self.pre_len, self.x_len);
        Ok(BatchWorkspace {
            capacity,
            rows: 0,
            act_len: a,
            pre_len: p,
            x_len: x,
            act: vec![0.0; capacity * a],
            pre: vec![0.0; capacity * p],
            x: vec![0.0; capacity * x],
            dact: vec![0.0; capacity * a],
            dpre: vec![0.0; capacity * p],
            dx: vec![0.0; capacity * x],
        })
    }

    fn check_batch(&self, ws: &BatchWorkspace) -> Result<()> {
        if ws.act_len != self.act_len || ws.pre_len != self.pre_len || ws.x_len != self.x_len {
            return Err(NnError::Dimension {
                what: "batch workspace (from another network?)",
                expected: self.act_len,
                got: ws.act_len,
            });
        }
        Ok(())
    }

    /// Forward pass over `x` (`rows × inputs`, row-major, `rows ≤ capacity`): writes
    /// `rows × outputs` into `y`. Equal to [`Network::evaluate`] row by row, up to rounding:
    /// tanh layers take their tanh from [`Kernel::best`] ([`Kernel::tanh_slice`]; within 4 ulp
    /// of libm, the same bits on every processor with `NEUROMOTOR_KERNEL=portable`).
    ///
    /// # Errors
    /// Lengths that are not whole rows, more rows than the workspace holds, or a workspace of
    /// another network.
    pub fn batch_forward(&self, ws: &mut BatchWorkspace, x: &[f64], y: &mut [f64]) -> Result<()> {
        self.check_batch(ws)?;
        let (n_in, n_out) = (self.n_inputs, self.outputs.len());
        let rows = x.len() / n_in.max(1);
        if rows * n_in != x.len() || rows > ws.capacity {
            return Err(NnError::Dimension {
                what: "batch input (rows × inputs, at most the capacity)",
                expected: ws.capacity * n_in,
                got: x.len(),
            });
        }
        check_len("batch output", rows * n_out, y.len())?;
        ws.rows = rows;
        let kernel = Kernel::best();
        let (al, pl, xl) = (ws.act_len, ws.pre_len, ws.x_len);
        for r in 0..rows {
            ws.act[r * al..r * al + n_in].copy_from_slice(&x[r * n_in..(r + 1) * n_in]);
        }
        let p = &self.params;
        for op in &self.ops {
            match op {
                Op::Affine { kind, inputs, x: xo, units, bias, w, out, pre } => {
                    let (ni, units) = (inputs.len(), *units);
                    let stride = ni + *bias as usize;
                    let wt = &p[*w..*w + units * stride];
                    // Z = X Wᵀ, X read in place when the inputs are consecutive.
                    let zc = &mut ws.pre[*pre..];
                    if let Some(first) = contiguous(inputs) {
                        let a = &ws.act[first..];
                        gemm((rows, ni, units), a, (al, 1), wt, (1, stride), 0.0, zc, (pl, 1));
                    } else {
                        for r in 0..rows {
                            for (k, &i) in inputs.iter().enumerate() {
                                ws.x[r * xl + xo + k] = ws.act[r * al + i];
                            }
                        }
                        let a = &ws.x[*xo..];
                        gemm((rows, ni, units), a, (xl, 1), wt, (1, stride), 0.0, zc, (pl, 1));
                    }
                    for r in 0..rows {
                        let z = &mut ws.pre[r * pl + pre..r * pl + pre + units];
                        let a = &mut ws.act[r * al + out..r * al + out + units];
                        if *bias {
                            for (u, z) in z.iter_mut().enumerate() {
                                *z += wt[u * stride + ni];
                            }
                        }
                        match kind {
                            Affine::Dense(Activation::Tanh) => kernel.tanh_slice(z, a),
                            Affine::Dense(f) => {
                                a.iter_mut().zip(z.iter()).for_each(|(a, &z)| *a = f.apply(z))
                            }
                            Affine::Known(fs) => {
                                for ((a, &z), f) in a.iter_mut().zip(z.iter()).zip(fs) {
                                    *a = f.apply(z);
                                }
                            }
                        }
                    }
                }
                Op::Product { factors, out } => {
                    for r in 0..rows {
                        product_forward(factors, *out, &mut ws.act[r * al..(r + 1) * al]);
                    }
                }
                Op::Filter { .. } => unreachable!("refused by batch_workspace"),
            }
        }
        for r in 0..rows {
            for (o, &i) in self.outputs.iter().enumerate() {
                y[r * n_out + o] = ws.act[r * al + i];
            }
        }
        Ok(())
    }

    /// Backward pass after [`Network::batch_forward`]: given `dy = ∂L/∂y` (`rows × outputs`),
    /// **adds** `∂L/∂θ`, summed over the rows, into `grad`.
    ///
    /// # Errors
    /// `dy` not of the forward pass's rows, `grad` not of the parameter count, or a workspace
    /// of another network.
    // Over 80 lines: one reverse sweep over the compiled ops, each match arm one op's backward
    // kernel over the block; the arms share the block's strided buffers.
    pub fn batch_backward(
        &self,
        ws: &mut BatchWorkspace,
        dy: &[f64],
        grad: &mut [f64],
    ) -> Result<()> {
        self.check_batch(ws)?;
        let (rows, n_out) = (ws.rows, self.outputs.len());
        check_len("batch output gradient", rows * n_out, dy.len())?;
        check_len("parameter gradient", self.params.len(), grad.len())?;
        let (al, pl, xl) = (ws.act_len, ws.pre_len, ws.x_len);
        ws.dact[..rows * al].iter_mut().for_each(|d| *d = 0.0);
        for r in 0..rows {
            for (o, &i) in self.outputs.iter().enumerate() {
                ws.dact[r * al + i] += dy[r * n_out + o];
            }
        }
        let p = &self.params;
        for op in self.ops.iter().rev() {
            match op {
                Op::Affine { kind, inputs, x: xo, units, bias, w, out, pre } => {
                    let (ni, units) = (inputs.len(), *units);
                    let stride = ni + *bias as usize;
                    // dZ = dA ⊙ f′.
                    for r in 0..rows {
                        let (o, q) = (r * al + out, r * pl + pre);
                        let g = &ws.dact[o..o + units];
                        let dz = &mut ws.dpre[q..q + units];
                        match kind {
                            Affine::Dense(f) => dense_gradient(*f, g, &ws.act[o..o + units], dz),
                            Affine::Known(fs) => {
                                for (((dz, &g), &z), f) in
                                    dz.iter_mut().zip(g).zip(&ws.pre[q..q + units]).zip(fs)
                                {
                                    *dz = g * f.derivative(z);
                                }
                            }
                        }
                    }
                    let first = contiguous(inputs);
                    // ∂W += dZᵀ X (the bias column apart), ∂b += Σ dZ.
                    let dz = &ws.dpre[*pre..];
                    let gw = &mut grad[*w..*w + units * stride];
                    match first {
                        Some(f) => gemm(
                            (units, rows, ni),
                            dz,
                            (1, pl),
                            &ws.act[f..],
                            (al, 1),
                            1.0,
                            gw,
                            (stride, 1),
                        ),
                        None => gemm(
                            (units, rows, ni),
                            dz,
                            (1, pl),
                            &ws.x[*xo..],
                            (xl, 1),
                            1.0,
                            gw,
                            (stride, 1),
                        ),
                    }
                    if *bias {
                        bias_gradient(dz, pl, rows, units, |u, s| gw[u * stride + ni] += s);
                    }
                    // ∂X = dZ W, added into the inputs' gradients.
                    let wt = &p[*w..*w + units * stride];
                    match first {
                        Some(f) => {
                            let c = &mut ws.dact[f..];
                            gemm((rows, units, ni), dz, (pl, 1), wt, (stride, 1), 1.0, c, (al, 1));
                        }
                        None => {
                            let c = &mut ws.dx[*xo..];
                            gemm((rows, units, ni), dz, (pl, 1), wt, (stride, 1), 0.0, c, (xl, 1));
                            for r in 0..rows {
                                for (k, &i) in inputs.iter().enumerate() {
                                    ws.dact[r * al + i] += ws.dx[r * xl + xo + k];
                                }
                            }
                        }
                    }
                }
                Op::Product { factors, out } => {
                    for r in 0..rows {
                        let (act, dact) =
                            (&ws.act[r * al..(r + 1) * al], &mut ws.dact[r * al..(r + 1) * al]);
                        product_backward(factors, *out, act, dact);
                    }
                }
                Op::Filter { .. } => unreachable!("refused by batch_workspace"),
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::bias_gradient;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn bias_gradient_is_the_per_unit_sum_to_the_bit() {
        let mut r = ChaCha8Rng::seed_from_u64(12345);
        // Magnitudes over eight decades, and every seventh entry an exact zero of either sign.
        let mut next = || match r.random_range(0..14) {
            0 => -0.0,
            1 => 0.0,
            _ => r.random_range(-0.5..0.5) * 10f64.powi(r.random_range(-4..5)),
        };
        for (rows, units) in [(0, 3), (1, 1), (7, 5), (100, 64), (33, 65), (50, 130)] {
            let pl = units + 3;
            let dz: Vec<f64> = (0..rows * pl).map(|_| next()).collect();
            let mut got = vec![f64::NAN; units];
            bias_gradient(&dz, pl, rows, units, |u, s| got[u] = s);
            for (u, g) in got.iter().enumerate() {
                let want = (0..rows).map(|r| dz[r * pl + u]).sum::<f64>();
                assert_eq!(want.to_bits(), g.to_bits(), "rows {rows}, unit {u}");
            }
        }
        // All zeros of one sign: the sign of the empty and all-zero sums too.
        let dz = vec![-0.0; 8];
        let mut got = [f64::NAN; 2];
        bias_gradient(&dz, 2, 4, 2, |u, s| got[u] = s);
        assert_eq!(got[0].to_bits(), [-0.0f64; 4].iter().sum::<f64>().to_bits());
    }
}
