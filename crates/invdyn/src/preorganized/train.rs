//! Fitting: the least-squares start, then joint training of the known weights and the
//! residual network, stopped early on validation data (`docs/papers.md`, Tsuji & Ito Eq. 18).

use nalgebra::{DMatrix, DVector};
use neuromotor_nn::{
    generalization_index, Activation, EarlyStopping, Init, LevenbergMarquardt, Network,
    NetworkBuilder, Optimizer, Source, Verdict,
};

use super::pass::{Cached, LmBuffers, Pass, PassBuffers, BLOCK};
use super::{Known, Preorganized, Residual};
use crate::error::{config, InvdynError, Result};
use crate::{Epoch, FitReport, KnownLayer, OptimizerKind, ResidualSpec, Samples, Stopping};
use crate::{TrainSpec, Tying};

/// Levenberg–Marquardt forms a rows × parameters Jacobian; past this many parameters a
/// first-order optimizer is the right tool.
const LM_MAX_PARAMS: usize = 4000;

impl Preorganized {
    /// Fits the model to `train`: least squares for the known layer (if any), then — with a
    /// residual network — joint training of both with `spec.optimizer` on the mean normalised
    /// squared error, full batch, stopped as `spec.stopping` says on `validation` (data not
    /// used for the gradient). The network's output weights start at zero, so the joint
    /// stage starts exactly at the least-squares fit.
    ///
    /// # Errors
    /// Mismatched data, too few rows, a rank-deficient known layer (naming the parameters),
    /// early stopping without validation data, or divergence (the error names the iteration).
    pub fn fit(
        layer: Option<KnownLayer>,
        residual: Option<&ResidualSpec>,
        train: &Samples,
        validation: Option<&Samples>,
        spec: &TrainSpec,
    ) -> Result<Self> {
        check_fit(layer.is_some(), residual, train, validation, spec)?;
        let known = match layer {
            Some(layer) => {
                let theta = layer.least_squares(train)?;
                Some(Known { layer, theta })
            }
            None => None,
        };
        Self::fit_from(known, residual, train, validation, spec)
    }

    /// A known layer with given parameters θ alone (e.g. a regularised fit).
    ///
    /// # Errors
    /// θ of the wrong length or not finite.
    pub fn from_known(layer: KnownLayer, theta: Vec<f64>) -> Result<Self> {
        if theta.len() != layer.n_params() || theta.iter().any(|v| !v.is_finite()) {
            return Err(InvdynError::Dimension {
                what: "known-layer parameters",
                expected: layer.n_params(),
                got: theta.len(),
            });
        }
        Ok(Preorganized {
            dof: layer.dof(),
            outputs: layer.outputs(),
            known: Some(Known { layer, theta }),
            residual: None,
            report: FitReport { least_squares_train: None, history: vec![], kept_iteration: 0 },
        })
    }

    /// As [`Preorganized::fit`], the known layer starting from `theta` (e.g. a regularised
    /// fit chosen on validation) instead of least squares; `spec.train_known` false keeps it
    /// there.
    ///
    /// # Errors
    /// As [`Preorganized::fit`], or θ of the wrong length.
    pub fn fit_on_known(
        layer: KnownLayer,
        theta: Vec<f64>,
        residual: &ResidualSpec,
        train: &Samples,
        validation: Option<&Samples>,
        spec: &TrainSpec,
    ) -> Result<Self> {
        check_fit(true, Some(residual), train, validation, spec)?;
        let base = Self::from_known(layer, theta)?;
        if spec.train_known {
            return Self::fit_from(base.known, Some(residual), train, validation, spec);
        }
        // The known layer stays: the network learns what it leaves, and the layer's design is
        // evaluated once per row instead of once per row and iteration.
        let left = |s: &Samples| -> Result<Samples> {
            let p = base.predict(&s.x)?;
            Ok(Samples { y: s.y.iter().zip(&p).map(|(y, p)| y - p).collect(), ..s.clone() })
        };
        let val = validation.map(left).transpose()?;
        let net = Self::fit_from(None, Some(residual), &left(train)?, val.as_ref(), spec)?;
        Ok(Preorganized { known: base.known, residual: net.residual, report: net.report, ..base })
    }

    fn fit_from(
        known: Option<Known>,
        residual: Option<&ResidualSpec>,
        train: &Samples,
        validation: Option<&Samples>,
        spec: &TrainSpec,
    ) -> Result<Self> {
        let (dof, outputs) = (train.dof, train.outputs);
        let (residual, output_range) = match residual {
            Some(r) => {
                let (res, range) = Residual::new(r, train, spec.seed)?;
                (Some(res), range)
            }
            None => (None, 0..0),
        };
        let mut model = Preorganized {
            dof,
            outputs,
            known,
            residual,
            report: FitReport { least_squares_train: None, history: vec![], kept_iteration: 0 },
        };
        // The output layer is zero, so this is the known layer's prediction (zero without one).
        let p = model.predict(&train.x)?;
        if model.known.is_some() {
            model.report.least_squares_train = Some(mean_nmse(&train.y, &p, outputs));
        }
        if let Some(res) = model.residual.as_mut() {
            res.start_at_mean(train, &p, output_range);
        }
        if model.residual.is_some() && spec.iterations > 0 {
            model.train_jointly(train, validation, spec)?;
        }
        Ok(model)
    }

    /// The known layer's designs and the network's standardised inputs of every row.
    fn cache<'a>(&self, data: &'a Samples) -> Cached<'a> {
        let mut design = Vec::new();
        if let Some(k) = &self.known {
            let dl = k.layer.design_len();
            design = vec![0.0; dl * data.len()];
            let mut lw = k.layer.workspace();
            for r in 0..data.len() {
                k.layer.design(&mut lw, data.row(r), &mut design[r * dl..(r + 1) * dl]);
            }
        }
        let mut xs = data.x.clone();
        if let Some(res) = &self.residual {
            let w = 3 * self.dof;
            for (i, v) in xs.iter_mut().enumerate() {
                *v = (*v - res.x_mean[i % w]) / res.x_scale[i % w];
            }
        }
        Cached { data, design, xs }
    }

    /// The joint stage: `[θ/s | network parameters]` optimised as one vector, the weights of
    /// the stopping rule's minimum kept.
    // Over 80 lines: one iteration's pass, divergence check, validation, stopping rule and step
    // share the loop's state (the optimised vector, its best copy, the history).
    fn train_jointly(
        &mut self,
        train: &Samples,
        validation: Option<&Samples>,
        spec: &TrainSpec,
    ) -> Result<()> {
        let n_out = self.outputs;
        let tc = self.cache(train);
        let vc = validation.map(|v| self.cache(v));
        let (_, sigma) = crate::column_moments(&train.y, n_out);
        let kp = self.known.as_ref().map_or(0, |k| k.theta.len());
        let s = self.known_scales(&tc, &sigma);
        let res = self.residual.as_mut().expect("checked");
        let np = res.network.params().len();
        let mut all = vec![0.0; kp + np];
        if let Some(k) = &self.known {
            for c in 0..kp {
                all[c] = k.theta[c] / s[c];
            }
        }
        all[kp..].copy_from_slice(res.network.params());
        let mut mask = vec![spec.train_known; kp];
        mask.extend_from_slice(res.network.trainable());
        let mut step = Step::new(spec.optimizer, &mask, train.len(), n_out, kp)?;
        let known = self.known.as_ref();
        let pass = Pass { known, sigma: &sigma, din: 3 * self.dof, n_out, kp };
        let mut j = Joint::new(pass, &s, &res.network)?;
        let mut grad = vec![0.0; kp + np];
        let mut g_theta = vec![0.0; kp];
        let mut best = all.clone();
        let mut kept = 0;
        let mut stopping = EarlyStopping::new(spec.stopping.patience());
        let mut first_error = f64::NAN;
        let mut history = Vec::new();
        for it in 0..spec.iterations {
            j.set_weights(&all);
            grad.iter_mut().for_each(|g| *g = 0.0);
            j.buf.g_psi.iter_mut().for_each(|g| *g = 0.0);
            j.pass.run(&tc, Some(&mut grad), res, &j.psi, &mut j.buf)?;
            let e_train = j.buf.sse.iter().sum::<f64>() / (train.len() * n_out) as f64;
            if it == 0 {
                first_error = e_train;
            }
            // The error is normalised by the targets' variance: ten thousand times the
            // variance (or a thousand times the start) is divergence, not learning.
            if !e_train.is_finite() || e_train > 1e4f64.max(1e3 * first_error) {
                return Err(InvdynError::Diverged { iteration: it, error: e_train });
            }
            let epoch = j.validate(vc.as_ref(), res, e_train)?;
            history.push(epoch);
            let score = match spec.stopping {
                Stopping::Iterations => f64::NAN,
                Stopping::GeneralizationIndex { .. } => epoch.g_index,
                Stopping::HeldOut { .. } => epoch.validation,
            };
            match stopping.observe(it, score) {
                Verdict::Improved => {
                    best.copy_from_slice(&all);
                    kept = it;
                }
                Verdict::Stop => break,
                Verdict::Continue => {}
            }
            match &mut step {
                Step::FirstOrder(opt) => {
                    if let Some(k) = known {
                        k.layer.weights_vjp(&j.theta, &j.buf.g_psi, &mut g_theta);
                        for c in 0..kp {
                            grad[c] = g_theta[c] * s[c];
                        }
                    }
                    opt.step(&mut all, &grad, &mask);
                    res.network.params_mut().copy_from_slice(&all[kp..]);
                }
                Step::Lm { lambda, cols, lm } => {
                    let accepted = j.lm_step(&tc, res, &mut all, e_train, lambda, cols, lm)?;
                    if !accepted {
                        break;
                    }
                }
            }
            if !all.iter().all(|v| v.is_finite()) {
                return Err(InvdynError::Diverged { iteration: it, error: f64::NAN });
            }
        }
        if matches!(spec.stopping, Stopping::Iterations) {
            kept = history.len().saturating_sub(1);
        } else {
            all.copy_from_slice(&best);
        }
        res.network.params_mut().copy_from_slice(&all[kp..]);
        if let Some(k) = self.known.as_mut() {
            for c in 0..kp {
                k.theta[c] = all[c] * s[c];
            }
        }
        self.report.history = history;
        self.report.kept_iteration = kept;
        Ok(())
    }

    /// Scales `s` of the known parameters, optimised as `θ' = θ / s`: from the Gauss–Newton
    /// diagonal at the start, so one learning rate suits weights of any unit. The consistent
    /// tying's map is quadratic, so its curvature at the start says little about the rest of
    /// the path: it is optimised unscaled (adaptive optimizers suit it).
    fn known_scales(&self, tc: &Cached<'_>, sigma: &[f64]) -> Vec<f64> {
        let Some(k) = &self.known else { return Vec::new() };
        let kp = k.theta.len();
        let s = vec![1.0; kp];
        if k.layer.spec().tying == Tying::Consistent {
            return s;
        }
        let (w, dl, rows) = (k.layer.width(), k.layer.design_len(), tc.data.len());
        let mut diag = vec![0.0; kp];
        if matches!(k.layer.spec().tying, Tying::Free | Tying::Base) {
            // ψ = θ: the Gauss–Newton diagonal is each design column's energy, O(rows · width).
            let mut tau = vec![0.0; self.outputs];
            for r in 0..rows {
                for c in 0..kp {
                    k.layer.column_response(&tc.design[r * dl..(r + 1) * dl], c, &mut tau);
                    diag[c] += tau.iter().zip(sigma).map(|(t, sg)| (t / sg).powi(2)).sum::<f64>();
                }
            }
            return clamp_scales(&diag, rows);
        }
        // ∂ψ/∂θ by central differences (exact for the linear tyings).
        let h = 1e-3;
        let mut jac = vec![0.0; w * kp];
        let (mut plus, mut minus) = (vec![0.0; w], vec![0.0; w]);
        let mut th = k.theta.clone();
        for c in 0..kp {
            let step = h * k.theta[c].abs().max(1e-3);
            th[c] = k.theta[c] + step;
            k.layer.weights(&th, &mut plus);
            th[c] = k.theta[c] - step;
            k.layer.weights(&th, &mut minus);
            th[c] = k.theta[c];
            for r in 0..w {
                jac[r * kp + c] = (plus[r] - minus[r]) / (2.0 * step);
            }
        }
        let mut col = vec![0.0; w];
        let mut tau = vec![0.0; self.outputs];
        for c in 0..kp {
            for r in 0..w {
                col[r] = jac[r * kp + c];
            }
            if col.iter().all(|v| *v == 0.0) {
                continue;
            }
            for r in 0..rows {
                k.layer.apply(&tc.design[r * dl..(r + 1) * dl], &col, &mut tau);
                diag[c] += tau.iter().zip(sigma).map(|(t, sg)| (t / sg).powi(2)).sum::<f64>();
            }
        }
        clamp_scales(&diag, rows)
    }
}

/// `1/√(diag/rows)`, clamped to three decades around the median, so that a direction the
/// data barely see (a clipped pseudo-inertia eigenvalue) cannot take giant steps.
fn clamp_scales(diag: &[f64], rows: usize) -> Vec<f64> {
    let mut raw: Vec<f64> =
        diag.iter().filter(|d| **d > 1e-300).map(|d| 1.0 / (d / rows as f64).sqrt()).collect();
    raw.sort_by(f64::total_cmp);
    let med = raw.get(raw.len() / 2).copied().unwrap_or(1.0);
    diag.iter()
        .map(|&d| {
            let d = d / rows as f64;
            if d > 1e-300 {
                (1.0 / d.sqrt()).clamp(med * 1e-3, med * 1e3)
            } else {
                med
            }
        })
        .collect()
}

/// The checks of [`Preorganized::fit`] that need no work.
fn check_fit(
    has_layer: bool,
    residual: Option<&ResidualSpec>,
    train: &Samples,
    validation: Option<&Samples>,
    spec: &TrainSpec,
) -> Result<()> {
    if train.is_empty() || train.y.len() != train.len() * train.outputs {
        return Err(InvdynError::TooFewRows {
            rows: train.len(),
            needed: "no training rows, or targets of the wrong length".into(),
        });
    }
    if let Some(v) = validation {
        if v.dof != train.dof || v.outputs != train.outputs {
            return Err(InvdynError::Mismatch {
                what: "validation",
                message: "the validation data have other columns".into(),
            });
        }
        if v.is_empty() {
            return Err(InvdynError::TooFewRows { rows: 0, needed: "no validation rows".into() });
        }
    }
    if !has_layer && residual.is_none() {
        return Err(config("model", "neither a known layer nor a residual network"));
    }
    let trains = residual.is_some() && spec.iterations > 0;
    if trains && !matches!(spec.stopping, Stopping::Iterations) && validation.is_none() {
        return Err(config("stopping", "early stopping needs validation data"));
    }
    if residual.is_some_and(|r| r.hidden.is_empty() || r.hidden.contains(&0)) {
        return Err(config("hidden", "at least one hidden layer of ≥ 1 unit"));
    }
    Ok(())
}

impl Residual {
    /// A network of `r`'s shape with inputs and outputs standardised on `train`, its output
    /// layer zero; also the output layer's parameter range.
    fn new(
        r: &ResidualSpec,
        train: &Samples,
        seed: u64,
    ) -> Result<(Residual, std::ops::Range<usize>)> {
        let (x_mean, x_scale) = crate::column_moments(&train.x, 3 * train.dof);
        let (_, y_scale) = crate::column_moments(&train.y, train.outputs);
        let mut b = NetworkBuilder::new(3 * train.dof);
        let mut prev = Source::AllInputs;
        for &h in &r.hidden {
            let node = b.dense(&[prev], h, r.activation);
            b.with_bias(node);
            prev = Source::Node(node);
        }
        let o = b.dense(&[prev], train.outputs, Activation::Linear);
        b.with_bias(o);
        b.output(Source::Node(o));
        let mut network = Network::new(&b.build(), Init::Xavier, seed)?;
        let range = network.node_params(o);
        network.params_mut()[range.clone()].iter_mut().for_each(|p| *p = 0.0);
        Ok((Residual { network, x_mean, x_scale, y_scale }, range))
    }

    /// Sets the output biases to the mean of what the known prediction `p` leaves, so that
    /// the network learns the shape of the residual, not its offset (for an MLP: the
    /// targets' mean, e.g. gravity).
    fn start_at_mean(&mut self, train: &Samples, p: &[f64], output: std::ops::Range<usize>) {
        let (rows, outputs) = (train.len() as f64, train.outputs);
        let stride = output.len() / outputs;
        let params = &mut self.network.params_mut()[output];
        for o in 0..outputs {
            let left: f64 =
                train.y.iter().zip(p).skip(o).step_by(outputs).map(|(t, k)| t - k).sum();
            params[o * stride + stride - 1] = left / rows / self.y_scale[o];
        }
    }
}

/// How the joint stage steps: a first-order optimizer, or Levenberg–Marquardt with its
/// damping, the trained columns and its matrices.
enum Step {
    FirstOrder(Box<dyn Optimizer>),
    Lm { lambda: f64, cols: Vec<usize>, lm: Box<LmBuffers> },
}

impl Step {
    /// The step of `kind` for the parameters `mask` marks trainable (the first `kp` known),
    /// over `rows` rows of `n_out` outputs.
    fn new(
        kind: OptimizerKind,
        mask: &[bool],
        rows: usize,
        n_out: usize,
        kp: usize,
    ) -> Result<Step> {
        let residuals = rows * n_out;
        let OptimizerKind::LevenbergMarquardt { lambda } = kind else {
            return Ok(Step::FirstOrder(kind.build(mask.len())?));
        };
        if !(lambda > 0.0 && lambda.is_finite()) {
            return Err(config("lambda", format!("must be > 0, got {lambda}")));
        }
        let cols: Vec<usize> = (0..mask.len()).filter(|&c| mask[c]).collect();
        if cols.len() > LM_MAX_PARAMS {
            return Err(config(
                "optimizer",
                format!(
                    "Levenberg–Marquardt forms a {residuals} × {} Jacobian; use a first-order \
                     optimizer for this many parameters",
                    cols.len()
                ),
            ));
        }
        let lm = Box::new(LmBuffers {
            jac: DMatrix::zeros(residuals, cols.len()),
            r: DVector::zeros(residuals),
            jtj: DMatrix::zeros(cols.len(), cols.len()),
            g: DVector::zeros(cols.len()),
            cand: vec![0.0; mask.len()],
            unit: vec![0.0; n_out],
            g_theta: vec![0.0; kp],
            net_grad: vec![0.0; mask.len() - kp],
        });
        Ok(Step::Lm { lambda, cols, lm })
    }
}

/// The joint stage's pass and its buffers, with the known weights' scales.
struct Joint<'a> {
    pass: Pass<'a>,
    s: &'a [f64],
    psi: Vec<f64>,
    theta: Vec<f64>,
    buf: PassBuffers,
}

impl<'a> Joint<'a> {
    /// The pass's buffers for `network`, sized once.
    fn new(pass: Pass<'a>, s: &'a [f64], network: &Network) -> Result<Self> {
        let (n_out, kp) = (pass.n_out, pass.kp);
        let w = pass.known.map_or(0, |k| k.layer.width());
        Ok(Joint {
            pass,
            s,
            psi: vec![0.0; w],
            theta: vec![0.0; kp],
            buf: PassBuffers {
                net_ws: network.workspace(),
                batch: network.batch_workspace(BLOCK)?,
                yb: vec![0.0; BLOCK * n_out],
                dyb: vec![0.0; BLOCK * n_out],
                g_psi: vec![0.0; w],
                tau_k: vec![0.0; n_out],
                y: vec![0.0; n_out],
                sse: vec![0.0; n_out],
            },
        })
    }

    /// θ = s ⊙ θ' and ψ(θ) from the optimised vector.
    fn set_weights(&mut self, all: &[f64]) {
        for c in 0..self.pass.kp {
            self.theta[c] = all[c] * self.s[c];
        }
        if let Some(k) = self.pass.known {
            k.layer.weights(&self.theta, &mut self.psi);
        }
    }

    /// The epoch's record: `e_train`, and the validation error and G(k) when there are
    /// validation data.
    fn validate(&mut self, vc: Option<&Cached<'_>>, res: &Residual, e_train: f64) -> Result<Epoch> {
        let (mut validation, mut g_index) = (f64::NAN, f64::NAN);
        if let Some(vc) = vc {
            self.pass.run(vc, None, res, &self.psi, &mut self.buf)?;
            let nv = vc.data.len();
            validation = self.buf.sse.iter().sum::<f64>() / (nv * self.pass.n_out) as f64;
            // G(k) of the errors in the targets' own units.
            self.buf.sse.iter_mut().zip(self.pass.sigma).for_each(|(v, sg)| *v *= sg * sg);
            g_index = generalization_index(&self.buf.sse, nv);
        }
        Ok(Epoch { train: e_train, validation, g_index })
    }

    /// One Levenberg–Marquardt step from `all` (λ ×10 on rejection, ÷10 on acceptance, give
    /// up past 1e10); whether a step was accepted. The network holds `all` afterwards.
    #[expect(
        clippy::too_many_arguments,
        reason = "the step's state is the optimizer's, not Joint's"
    )]
    fn lm_step(
        &mut self,
        tc: &Cached<'_>,
        res: &mut Residual,
        all: &mut [f64],
        e_train: f64,
        lambda: &mut f64,
        cols: &[usize],
        lm: &mut LmBuffers,
    ) -> Result<bool> {
        let (kp, rows, n_out) = (self.pass.kp, tc.data.len(), self.pass.n_out);
        self.pass.jacobian(tc, res, &self.psi, &self.theta, self.s, cols, &mut self.buf, lm)?;
        lm.jac.tr_mul_to(&lm.jac, &mut lm.jtj);
        lm.jac.tr_mul_to(&lm.r, &mut lm.g);
        let (jtj, g, cand) = (&lm.jtj, &lm.g, &mut lm.cand);
        let accepted =
            LevenbergMarquardt::default().damped_step(jtj, g, true, lambda, |delta| {
                cand.copy_from_slice(all);
                for (i, &c) in cols.iter().enumerate() {
                    cand[c] -= delta[i];
                }
                self.set_weights(cand);
                res.network.params_mut().copy_from_slice(&cand[kp..]);
                self.pass.run(tc, None, res, &self.psi, &mut self.buf)?;
                let e = self.buf.sse.iter().sum::<f64>() / (rows * n_out) as f64;
                Ok::<_, InvdynError>(e.is_finite() && e < e_train)
            })?;
        if accepted {
            all.copy_from_slice(cand);
        }
        res.network.params_mut().copy_from_slice(&all[kp..]);
        Ok(accepted)
    }
}

fn mean_nmse(y: &[f64], p: &[f64], outputs: usize) -> f64 {
    crate::nmse(y, p, outputs).iter().sum::<f64>() / outputs as f64
}
