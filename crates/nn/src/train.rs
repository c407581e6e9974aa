//! Training loops: full-batch and on-line, with stopping on a target error, an iteration cap or
//! a held-out criterion, and a history returned as data.

use serde::{Deserialize, Serialize};

use crate::error::{check_len, NnError, Result};
use crate::network::{Network, Workspace};
use crate::optim::Optimizer;
use crate::stopping::{EarlyStopping, Verdict};

/// Input/target pairs, row-major.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dataset {
    n_inputs: usize,
    n_targets: usize,
    inputs: Vec<f64>,
    targets: Vec<f64>,
}

impl Dataset {
    /// From row-major inputs (`len × n_inputs`) and targets (`len × n_targets`).
    ///
    /// # Errors
    /// Mismatched lengths, or a non-finite value (named by sample and column).
    pub fn new(
        n_inputs: usize,
        n_targets: usize,
        inputs: Vec<f64>,
        targets: Vec<f64>,
    ) -> Result<Self> {
        if n_inputs == 0 || n_targets == 0 || inputs.len() % n_inputs != 0 {
            return Err(NnError::Dimension {
                what: "dataset inputs (multiple of n_inputs)",
                expected: n_inputs,
                got: inputs.len(),
            });
        }
        let n = inputs.len() / n_inputs;
        check_len("dataset targets", n * n_targets, targets.len())?;
        for (what, v, w) in [("input", &inputs, n_inputs), ("target", &targets, n_targets)] {
            if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                return Err(NnError::NonFiniteData {
                    what,
                    sample: k / w,
                    column: k % w,
                    value: v[k],
                });
            }
        }
        Ok(Dataset { n_inputs, n_targets, inputs, targets })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.inputs.len() / self.n_inputs
    }

    /// `true` when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.inputs.is_empty()
    }

    /// Inputs per sample.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Targets per sample.
    pub fn n_targets(&self) -> usize {
        self.n_targets
    }

    /// Sample `i`'s inputs.
    pub fn input(&self, i: usize) -> &[f64] {
        &self.inputs[i * self.n_inputs..(i + 1) * self.n_inputs]
    }

    /// Sample `i`'s targets.
    pub fn target(&self, i: usize) -> &[f64] {
        &self.targets[i * self.n_targets..(i + 1) * self.n_targets]
    }
}

/// One update per iteration over all samples, or one update per sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Sum the gradient over the data set, then update (an iteration = one update).
    FullBatch,
    /// Update after each sample in order (an iteration = one pass).
    Online,
}

/// How training stops.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// Full batch or on-line.
    pub mode: Mode,
    /// Iteration cap.
    pub max_iterations: usize,
    /// Stop once the training error `E = Σ (t − y)²` is below this.
    pub target_error: Option<f64>,
    /// With a held-out set: stop when its error has not improved for more than this many
    /// iterations ([`crate::EarlyStopping`]), and restore the weights of its minimum.
    pub patience: Option<usize>,
    /// An error above this counts as divergence.
    pub divergence_limit: f64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            mode: Mode::FullBatch,
            max_iterations: 10_000,
            target_error: None,
            patience: None,
            divergence_limit: 1e12,
        }
    }
}

/// Why training stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stop {
    /// The training error fell below the target.
    TargetReached,
    /// The iteration cap.
    IterationCap,
    /// The held-out error stopped improving.
    HeldOut,
}

/// What happened during training.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct History {
    /// Training error `E = Σ (t − y)²` at the start of each iteration (before its update).
    pub error: Vec<f64>,
    /// Held-out error per iteration (empty without a held-out set).
    pub held_out: Vec<f64>,
    /// Iterations performed (updates in full batch, passes on-line).
    pub iterations: usize,
    /// Why it stopped.
    pub stop: Stop,
    /// Iteration of the held-out minimum (when a held-out set was given).
    pub best_iteration: Option<usize>,
}

impl History {
    /// Whether the target error was reached.
    pub fn converged(&self) -> bool {
        self.stop == Stop::TargetReached
    }
}

/// `E = Σ (t − y)²` of `net` over `data` (no filters advanced).
pub fn sum_squared_error(
    net: &Network,
    ws: &mut Workspace,
    data: &Dataset,
    y: &mut [f64],
) -> Result<f64> {
    let mut e = 0.0;
    for i in 0..data.len() {
        net.evaluate(ws, data.input(i), y)?;
        e += y.iter().zip(data.target(i)).map(|(a, b)| (b - a) * (b - a)).sum::<f64>();
    }
    Ok(e)
}

/// Reusable buffers of a training run, sized once.
#[derive(Debug, Clone)]
pub struct Trainer {
    ws: Workspace,
    grad: Vec<f64>,
    y: Vec<f64>,
    dy: Vec<f64>,
    last_good: Vec<f64>,
    best: Vec<f64>,
}

impl Trainer {
    /// Buffers for `net`.
    pub fn new(net: &Network) -> Self {
        let p = net.params().len();
        Trainer {
            ws: net.workspace(),
            grad: vec![0.0; p],
            y: vec![0.0; net.n_outputs()],
            dy: vec![0.0; net.n_outputs()],
            last_good: net.params().to_vec(),
            best: net.params().to_vec(),
        }
    }

    /// One update from a single sample, toward `target` with loss `Σ (t − y)²`; returns the
    /// sample's squared error before the update. Allocation-free.
    pub fn online_step(
        &mut self,
        net: &mut Network,
        opt: &mut dyn Optimizer,
        x: &[f64],
        target: &[f64],
    ) -> Result<f64> {
        net.forward(&mut self.ws, x, &mut self.y)?;
        let mut e = 0.0;
        for ((d, &y), &t) in self.dy.iter_mut().zip(&self.y).zip(target) {
            *d = 2.0 * (y - t);
            e += (t - y) * (t - y);
        }
        self.grad.iter_mut().for_each(|g| *g = 0.0);
        net.backward(&mut self.ws, &self.dy, &mut self.grad)?;
        let (params, trainable) = net.params_and_mask();
        opt.step(params, &self.grad, trainable);
        Ok(e)
    }

    /// Trains `net` on `data` with `opt`; with `held_out`, records its error each iteration and,
    /// if `cfg.patience` is set, stops when it stops improving (restoring its best weights).
    ///
    /// # Errors
    /// Size mismatches; [`NnError::Diverged`] when the error becomes non-finite or exceeds
    /// `cfg.divergence_limit` (the network keeps the last finite weights).
    // Over 80 lines: one iteration's passes, divergence check, held-out score, stopping and step
    // share the trainer's buffers; full batch and on-line differ in two places.
    pub fn train(
        &mut self,
        net: &mut Network,
        opt: &mut dyn Optimizer,
        data: &Dataset,
        held_out: Option<&Dataset>,
        cfg: &TrainConfig,
    ) -> Result<History> {
        for d in std::iter::once(data).chain(held_out) {
            if d.n_inputs() != net.n_inputs() || d.n_targets() != net.n_outputs() {
                return Err(NnError::Dimension {
                    what: "dataset columns (inputs)",
                    expected: net.n_inputs(),
                    got: d.n_inputs(),
                });
            }
        }
        if data.is_empty() {
            return Err(NnError::Dimension { what: "dataset samples", expected: 1, got: 0 });
        }
        let mut hist = History {
            error: Vec::new(),
            held_out: Vec::new(),
            iterations: 0,
            stop: Stop::IterationCap,
            best_iteration: None,
        };
        let mut stopping = EarlyStopping::new(cfg.patience.unwrap_or(usize::MAX));
        self.last_good.copy_from_slice(net.params());
        for it in 0..cfg.max_iterations {
            let e = match cfg.mode {
                Mode::FullBatch => {
                    self.grad.iter_mut().for_each(|g| *g = 0.0);
                    let mut e = 0.0;
                    for i in 0..data.len() {
                        net.evaluate(&mut self.ws, data.input(i), &mut self.y)?;
                        for ((d, &y), &t) in self.dy.iter_mut().zip(&self.y).zip(data.target(i)) {
                            *d = 2.0 * (y - t);
                            e += (t - y) * (t - y);
                        }
                        net.backward(&mut self.ws, &self.dy, &mut self.grad)?;
                    }
                    e
                }
                Mode::Online => sum_squared_error(net, &mut self.ws, data, &mut self.y)?,
            };
            if !e.is_finite() || e > cfg.divergence_limit {
                net.params_mut().copy_from_slice(&self.last_good);
                return Err(NnError::Diverged { iteration: it, error: e });
            }
            self.last_good.copy_from_slice(net.params());
            hist.error.push(e);
            if let Some(h) = held_out {
                let he = sum_squared_error(net, &mut self.ws, h, &mut self.y)?;
                hist.held_out.push(he);
                let verdict = stopping.observe(it, he);
                if verdict == Verdict::Improved {
                    hist.best_iteration = Some(it);
                    self.best.copy_from_slice(net.params());
                }
                if verdict == Verdict::Stop {
                    net.params_mut().copy_from_slice(&self.best);
                    hist.iterations = it;
                    hist.stop = Stop::HeldOut;
                    return Ok(hist);
                }
            }
            if cfg.target_error.is_some_and(|t| e < t) {
                hist.iterations = it;
                hist.stop = Stop::TargetReached;
                return Ok(hist);
            }
            match cfg.mode {
                Mode::FullBatch => {
                    let (params, trainable) = net.params_and_mask();
                    opt.step(params, &self.grad, trainable);
                }
                Mode::Online => {
                    for i in 0..data.len() {
                        self.online_step(net, opt, data.input(i), data.target(i))?;
                    }
                }
            }
            if !net.is_finite() {
                net.params_mut().copy_from_slice(&self.last_good);
                return Err(NnError::Diverged { iteration: it, error: f64::NAN });
            }
        }
        hist.iterations = cfg.max_iterations;
        if held_out.is_some() && cfg.patience.is_some() {
            net.params_mut().copy_from_slice(&self.best);
        }
        Ok(hist)
    }
}
