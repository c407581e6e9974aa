//! Gradient optimizers with explicit state, sized once for a parameter count.

use crate::error::{NnError, Result};

/// A first-order optimizer: one update from the gradient `∂E/∂θ`, touching only trainable
/// parameters. Allocation-free.
pub trait Optimizer: Send + std::fmt::Debug {
    /// `θ ← θ − step(∇E)` for the entries where `trainable` is true.
    fn step(&mut self, params: &mut [f64], grad: &[f64], trainable: &[bool]);
    /// Clears the state (moments, per-weight rates) as at construction.
    fn reset(&mut self);
    /// The (base) learning rate.
    fn learning_rate(&self) -> f64;
    /// Changes the (base) learning rate; may be called at any tick (an operator's setting).
    fn set_learning_rate(&mut self, lr: f64);
}

fn check_rate(field: &'static str, v: f64) -> Result<()> {
    if !(v >= 0.0 && v.is_finite()) {
        return Err(NnError::Config {
            field, message: format!("must be finite and ≥ 0, got {v}")
        });
    }
    Ok(())
}

/// Plain gradient descent `θ ← θ − η ∇E`.
#[derive(Debug, Clone)]
pub struct Sgd {
    lr: f64,
}

impl Sgd {
    /// With learning rate `lr`.
    pub fn new(lr: f64) -> Result<Self> {
        check_rate("lr", lr)?;
        Ok(Sgd { lr })
    }
}

impl Optimizer for Sgd {
    fn step(&mut self, params: &mut [f64], grad: &[f64], trainable: &[bool]) {
        // A select rather than a branch, so the loop vectorises.
        for ((p, g), &t) in params.iter_mut().zip(grad).zip(trainable) {
            let next = *p - self.lr * g;
            *p = if t { next } else { *p };
        }
    }
    fn reset(&mut self) {}
    fn learning_rate(&self) -> f64 {
        self.lr
    }
    fn set_learning_rate(&mut self, lr: f64) {
        self.lr = lr;
    }
}

/// Gradient descent with momentum: `v ← β v − η ∇E`, `θ ← θ + v`.
#[derive(Debug, Clone)]
pub struct Momentum {
    lr: f64,
    beta: f64,
    velocity: Vec<f64>,
}

impl Momentum {
    /// For `n` parameters.
    pub fn new(n: usize, lr: f64, beta: f64) -> Result<Self> {
        check_rate("lr", lr)?;
        if !(0.0..1.0).contains(&beta) {
            return Err(NnError::Config {
                field: "beta",
                message: format!("must be in [0, 1), got {beta}"),
            });
        }
        Ok(Momentum { lr, beta, velocity: vec![0.0; n] })
    }
}

impl Optimizer for Momentum {
    fn step(&mut self, params: &mut [f64], grad: &[f64], trainable: &[bool]) {
        for (((p, g), &t), v) in params.iter_mut().zip(grad).zip(trainable).zip(&mut self.velocity)
        {
            if t {
                *v = self.beta * *v - self.lr * g;
                *p += *v;
            }
        }
    }
    fn reset(&mut self) {
        self.velocity.iter_mut().for_each(|v| *v = 0.0);
    }
    fn learning_rate(&self) -> f64 {
        self.lr
    }
    fn set_learning_rate(&mut self, lr: f64) {
        self.lr = lr;
    }
}

/// Jacobs' (1988) delta-bar-delta rule: a learning rate per weight, raised by `κ` while the
/// gradient keeps the sign of its exponential average `δ̄ ← (1 − θ) δ + θ δ̄`, multiplied by
/// `(1 − φ)` when it flips.
#[derive(Debug, Clone)]
pub struct DeltaBarDelta {
    initial_rate: f64,
    kappa: f64,
    phi: f64,
    theta: f64,
    rates: Vec<f64>,
    bar: Vec<f64>,
}

impl DeltaBarDelta {
    /// For `n` parameters: initial rate η₀, increment κ, decrement factor φ, averaging θ.
    pub fn new(n: usize, initial_rate: f64, kappa: f64, phi: f64, theta: f64) -> Result<Self> {
        check_rate("initial_rate", initial_rate)?;
        check_rate("kappa", kappa)?;
        if !(0.0..1.0).contains(&phi) {
            return Err(NnError::Config {
                field: "phi",
                message: format!("must be in [0, 1), got {phi}"),
            });
        }
        if !(0.0..1.0).contains(&theta) {
            return Err(NnError::Config {
                field: "theta",
                message: format!("must be in [0, 1), got {theta}"),
            });
        }
        Ok(DeltaBarDelta {
            initial_rate,
            kappa,
            phi,
            theta,
            rates: vec![initial_rate; n],
            bar: vec![0.0; n],
        })
    }

    /// The current per-weight rates.
    pub fn rates(&self) -> &[f64] {
        &self.rates
    }
}

impl Optimizer for DeltaBarDelta {
    fn step(&mut self, params: &mut [f64], grad: &[f64], trainable: &[bool]) {
        for i in 0..params.len().min(grad.len()) {
            if !trainable[i] {
                continue;
            }
            let d = grad[i];
            let s = self.bar[i] * d;
            if s > 0.0 {
                self.rates[i] += self.kappa;
            } else if s < 0.0 {
                self.rates[i] *= 1.0 - self.phi;
            }
            self.bar[i] = (1.0 - self.theta) * d + self.theta * self.bar[i];
            params[i] -= self.rates[i] * d;
        }
    }
    fn reset(&mut self) {
        self.rates.iter_mut().for_each(|r| *r = self.initial_rate);
        self.bar.iter_mut().for_each(|b| *b = 0.0);
    }
    fn learning_rate(&self) -> f64 {
        self.initial_rate
    }
    /// Rescales every per-weight rate so that the base rate becomes `lr`.
    fn set_learning_rate(&mut self, lr: f64) {
        if self.initial_rate > 0.0 {
            let k = lr / self.initial_rate;
            self.rates.iter_mut().for_each(|r| *r *= k);
        } else {
            self.rates.iter_mut().for_each(|r| *r = lr);
        }
        self.initial_rate = lr;
    }
}

/// Adam (Kingma & Ba 2015) with bias correction.
#[derive(Debug, Clone)]
pub struct Adam {
    lr: f64,
    beta1: f64,
    beta2: f64,
    eps: f64,
    m: Vec<f64>,
    v: Vec<f64>,
    t: i32,
}

impl Adam {
    /// For `n` parameters with the usual β₁ = 0.9, β₂ = 0.999, ε = 1e-8.
    pub fn new(n: usize, lr: f64) -> Result<Self> {
        Self::with_betas(n, lr, 0.9, 0.999, 1e-8)
    }

    /// With explicit constants.
    pub fn with_betas(n: usize, lr: f64, beta1: f64, beta2: f64, eps: f64) -> Result<Self> {
        check_rate("lr", lr)?;
        for (field, b) in [("beta1", beta1), ("beta2", beta2)] {
            if !(0.0..1.0).contains(&b) {
                return Err(NnError::Config {
                    field,
                    message: format!("must be in [0, 1), got {b}"),
                });
            }
        }
        if !(eps > 0.0) {
            return Err(NnError::Config { field: "eps", message: "must be positive".into() });
        }
        Ok(Adam { lr, beta1, beta2, eps, m: vec![0.0; n], v: vec![0.0; n], t: 0 })
    }
}

impl Optimizer for Adam {
    fn step(&mut self, params: &mut [f64], grad: &[f64], trainable: &[bool]) {
        self.t = self.t.saturating_add(1);
        let c1 = 1.0 - self.beta1.powi(self.t);
        let c2 = 1.0 - self.beta2.powi(self.t);
        for i in 0..params.len().min(grad.len()) {
            if !trainable[i] {
                continue;
            }
            let g = grad[i];
            self.m[i] = self.beta1 * self.m[i] + (1.0 - self.beta1) * g;
            self.v[i] = self.beta2 * self.v[i] + (1.0 - self.beta2) * g * g;
            params[i] -= self.lr * (self.m[i] / c1) / ((self.v[i] / c2).sqrt() + self.eps);
        }
    }
    fn reset(&mut self) {
        self.m.iter_mut().for_each(|m| *m = 0.0);
        self.v.iter_mut().for_each(|v| *v = 0.0);
        self.t = 0;
    }
    fn learning_rate(&self) -> f64 {
        self.lr
    }
    fn set_learning_rate(&mut self, lr: f64) {
        self.lr = lr;
    }
}
