//! Levenberg–Marquardt for small full-batch least-squares problems.

use nalgebra::{DMatrix, DVector};

use crate::error::{NnError, Result};
use crate::network::Network;
use crate::train::{Dataset, History, Stop, TrainConfig};

/// Levenberg–Marquardt settings: the damping λ starts at `lambda`, is divided by `down` after
/// an accepted step and multiplied by `up` after a rejected one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevenbergMarquardt {
    /// Initial damping.
    pub lambda: f64,
    /// Factor on rejection.
    pub up: f64,
    /// Divisor on acceptance.
    pub down: f64,
    /// Give up (stop) when λ exceeds this.
    pub max_lambda: f64,
}

impl Default for LevenbergMarquardt {
    fn default() -> Self {
        LevenbergMarquardt { lambda: 1e-3, up: 10.0, down: 10.0, max_lambda: 1e10 }
    }
}

impl LevenbergMarquardt {
    /// One step search: for the damping `λ`, `up·λ`, … up to `max_lambda`, solves
    /// `(N + λ D) δ = rhs` — `D = I + diag(N)` (Marquardt's scaling) or, with `scaled` false,
    /// `D = I` — and offers `δ` to `try_step`, which applies it and says whether the error
    /// fell (and undoes it if not). On the first acceptance `λ` is divided by `down` (floor
    /// 1e-12) and the result is `true`; `false` when `λ` passed `max_lambda` first. A damped
    /// matrix that is not positive definite counts as a rejection.
    ///
    /// # Errors
    /// Whatever `try_step` returns.
    pub fn damped_step<E>(
        &self,
        normal: &DMatrix<f64>,
        rhs: &DVector<f64>,
        scaled: bool,
        lambda: &mut f64,
        mut try_step: impl FnMut(&DVector<f64>) -> std::result::Result<bool, E>,
    ) -> std::result::Result<bool, E> {
        while *lambda <= self.max_lambda {
            // Cholesky takes the damped matrix by value: one copy per trial damping.
            let mut a = normal.clone();
            for d in 0..a.nrows() {
                a[(d, d)] += if scaled { *lambda * (1.0 + normal[(d, d)]) } else { *lambda };
            }
            if let Some(ch) = a.cholesky() {
                if try_step(&ch.solve(rhs))? {
                    *lambda = (*lambda / self.down).max(1e-12);
                    return Ok(true);
                }
            }
            *lambda *= self.up;
        }
        Ok(false)
    }

    /// Minimises `E = Σ (t − y)²` over the trainable parameters: each iteration solves
    /// `(JᵀJ + λ D) δ = Jᵀ r` with `J = ∂y/∂θ`, `D = 1 + diag(JᵀJ)` (or, with fewer residuals
    /// than parameters, the equivalent `δ = Jᵀ (J Jᵀ + λ I)⁻¹ r`) and retries with a larger λ
    /// until `E` falls.
    /// Allocates the Jacobian once per call and the normal equations per iteration (not for a
    /// real-time loop). An iteration is one
    /// accepted (or final rejected) step.
    // Over 80 lines: the Jacobian, normal equations, damped retries and stopping rule share the
    // iteration's matrices.
    pub fn train(&self, net: &mut Network, data: &Dataset, cfg: &TrainConfig) -> Result<History> {
        if data.n_inputs() != net.n_inputs() || data.n_targets() != net.n_outputs() {
            return Err(NnError::Dimension {
                what: "dataset columns (inputs)",
                expected: net.n_inputs(),
                got: data.n_inputs(),
            });
        }
        let free: Vec<usize> = (0..net.params().len()).filter(|&i| net.trainable()[i]).collect();
        let (n, o, p) = (data.len(), net.n_outputs(), free.len());
        let mut ws = net.workspace();
        let mut y = vec![0.0; o];
        let mut dy = vec![0.0; o];
        let mut grad = vec![0.0; net.params().len()];
        let mut jac = DMatrix::zeros(n * o, p);
        let mut r = DVector::zeros(n * o);
        let mut lambda = self.lambda;
        let mut hist = History {
            error: vec![],
            held_out: vec![],
            iterations: 0,
            stop: Stop::IterationCap,
            best_iteration: None,
        };
        let error = |net: &Network, ws: &mut crate::Workspace, y: &mut [f64]| {
            crate::train::sum_squared_error(net, ws, data, y)
        };
        let mut e = error(net, &mut ws, &mut y)?;
        for it in 0..cfg.max_iterations {
            if !e.is_finite() {
                return Err(NnError::Diverged { iteration: it, error: e });
            }
            hist.error.push(e);
            if cfg.target_error.is_some_and(|t| e < t) {
                hist.iterations = it;
                hist.stop = Stop::TargetReached;
                return Ok(hist);
            }
            for s in 0..n {
                net.evaluate(&mut ws, data.input(s), &mut y)?;
                for k in 0..o {
                    r[s * o + k] = data.target(s)[k] - y[k];
                    dy.iter_mut().for_each(|d| *d = 0.0);
                    dy[k] = 1.0;
                    grad.iter_mut().for_each(|g| *g = 0.0);
                    net.backward(&mut ws, &dy, &mut grad)?;
                    for (c, &i) in free.iter().enumerate() {
                        jac[(s * o + k, c)] = grad[i];
                    }
                }
            }
            // With fewer residuals than parameters, solve in residual space:
            // (JᵀJ + λI)⁻¹ Jᵀ r = Jᵀ (J Jᵀ + λI)⁻¹ r.
            let wide = n * o < p;
            let (normal, rhs) = if wide {
                (&jac * jac.transpose(), r.clone())
            } else {
                (jac.transpose() * &jac, jac.transpose() * &r)
            };
            let saved = net.params().to_vec();
            let accepted = self.damped_step(&normal, &rhs, !wide, &mut lambda, |solved| {
                let mapped = wide.then(|| jac.transpose() * solved);
                let delta = mapped.as_ref().unwrap_or(solved);
                for (c, &i) in free.iter().enumerate() {
                    net.params_mut()[i] = saved[i] + delta[c];
                }
                let e_new = error(net, &mut ws, &mut y)?;
                if e_new.is_finite() && e_new < e {
                    e = e_new;
                    return Ok(true);
                }
                net.params_mut().copy_from_slice(&saved);
                Ok(false)
            })?;
            if !accepted {
                hist.iterations = it + 1;
                return Ok(hist);
            }
        }
        hist.iterations = cfg.max_iterations;
        Ok(hist)
    }
}
