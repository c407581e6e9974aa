//! Fitting the methods side by side on one split of a log, as `neuromotor fit` does.
//!
//! The protocol, the same for every method: hyper-parameters, early stops and the
//! regularisation are chosen on the validation rows with models fitted on the fitting rows
//! alone, and the validation error reported is that of those models. A closed-form method
//! (mean, linear, known layer, random features, GP) is then solved again on fitting and
//! validation rows together with the choices fixed; an iterative one (the networks) keeps
//! its early-stopped weights. The held-out rows are only scored, never read by a choice.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::error::{config, InvdynError, Result};
use crate::{
    nmse, Baseline, FeatureRegression, FeatureSpec, GaussianProcess, GenericBasis, GpSpec,
    KnownLayer, Lagrangian, LagrangianSpec, LayerSource, LayerSpec, Linear, Lwpr, LwprSpec,
    MeanFunction, Model, Preorganized, Regularization, RegularizedFit, ResidualSpec, Samples,
    Terms, TrainSpec, Tying,
};

/// A way to learn inverse dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The training targets' mean (a baseline).
    Mean,
    /// Linear regression on `[q, q̇, q̈, 1]`, ridge chosen on validation (a baseline).
    Linear,
    /// The known layer alone (the rigid-body model with a URDF, else the generic terms),
    /// ridge or truncated SVD chosen on validation.
    Known,
    /// A network alone.
    Mlp,
    /// The known layer (as [`Method::Known`]) and a residual network on what it leaves;
    /// per output never worse than the known layer on validation.
    Preorganized,
    /// Random Fourier features, batch ridge regression.
    Features,
    /// Random Fourier features, then learning on the held-out stream: each row is predicted,
    /// then learned from.
    FeaturesOnline,
    /// A Gaussian process with an ARD squared-exponential kernel (constant mean: the
    /// training targets' mean).
    Gp,
    /// The GP on what linear regression leaves (linear regression its mean function, so that
    /// far from the data it predicts as linear regression does); per output never worse
    /// than linear on validation.
    LinearGp,
    /// A Gaussian process on the known layer's residual (the layer as its mean function);
    /// per output never worse than the known layer on validation.
    KnownGp,
    /// Locally weighted projection regression (Vijayakumar, D'Souza & Schaal 2005).
    Lwpr,
    /// A deep Lagrangian network (Lutter, Ritter & Peters 2019): the torque from a learned
    /// mass matrix and potential through the Euler–Lagrange equation, no URDF needed.
    Lagrangian,
}

impl Method {
    /// The name used on the command line and in tables.
    pub fn name(self, rigid: bool) -> &'static str {
        match self {
            Method::Mean => "mean",
            Method::Linear => "linear",
            Method::Known if rigid => "rigid-body",
            Method::Known => "known-functions",
            Method::Mlp => "mlp",
            Method::Preorganized => "preorganized",
            Method::Features => "features",
            Method::FeaturesOnline => "features-online",
            Method::Gp => "gp",
            Method::LinearGp => "linear-gp",
            Method::KnownGp if rigid => "rigid-body-gp",
            Method::KnownGp => "known-gp",
            Method::Lwpr => "lwpr",
            Method::Lagrangian => "lagrangian",
        }
    }

    /// The method a name of [`Method::name`] (either spelling of the known layer) names.
    pub fn from_name(name: &str) -> Option<Method> {
        Some(match name {
            "mean" => Method::Mean,
            "linear" => Method::Linear,
            "rigid-body" | "known-functions" | "known" => Method::Known,
            "mlp" => Method::Mlp,
            "preorganized" => Method::Preorganized,
            "features" => Method::Features,
            "features-online" => Method::FeaturesOnline,
            "gp" => Method::Gp,
            "linear-gp" => Method::LinearGp,
            "known-gp" | "rigid-body-gp" => Method::KnownGp,
            "lwpr" => Method::Lwpr,
            "lagrangian" | "delan" => Method::Lagrangian,
            _ => return None,
        })
    }

    /// The methods a list of names gives (`all` is [`Method::FIT_ALL`]), each once: the
    /// baselines (mean, linear) first and always, then the others in the order given — what
    /// `neuromotor fit --method` runs.
    ///
    /// # Errors
    /// A name that is no method, listing the valid ones.
    pub fn list<'a>(names: impl IntoIterator<Item = &'a str>) -> Result<Vec<Method>> {
        let mut out = vec![Method::Mean, Method::Linear];
        for name in names {
            let add: Vec<Method> = match name.trim() {
                "all" => Method::FIT_ALL.to_vec(),
                n => vec![Method::from_name(n).ok_or_else(|| {
                    let known: Vec<&str> = Method::ALL.iter().map(|m| m.name(true)).collect();
                    crate::error::config(
                        "method",
                        format!("'{n}' is not a method (one of: {}, all)", known.join(", ")),
                    )
                })?],
            };
            for m in add {
                if !out.contains(&m) {
                    out.push(m);
                }
            }
        }
        Ok(out)
    }

    /// What `neuromotor fit --method all` fits: every method but the on-line one (which
    /// learns from the held-out stream), baselines first.
    pub const FIT_ALL: [Method; 9] = [
        Method::Mean,
        Method::Linear,
        Method::Known,
        Method::Mlp,
        Method::Preorganized,
        Method::Features,
        Method::Gp,
        Method::LinearGp,
        Method::KnownGp,
    ];

    /// Every method, baselines first.
    pub const ALL: [Method; 12] = [
        Method::Mean,
        Method::Linear,
        Method::Known,
        Method::Mlp,
        Method::Preorganized,
        Method::Features,
        Method::FeaturesOnline,
        Method::Gp,
        Method::LinearGp,
        Method::KnownGp,
        Method::Lwpr,
        Method::Lagrangian,
    ];
}

/// Settings shared by the methods. The default: no known layer (the generic one), no
/// friction or armature terms, and each method's own defaults.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The known layer; `None` for the generic layer of the data's joints and outputs (free
    /// tying, `terms`).
    pub layer: Option<LayerSpec>,
    /// Per-joint terms of the generic layer.
    pub terms: Terms,
    /// The generic layer's basis; `None` chooses compact or full on validation.
    pub generic_basis: Option<GenericBasis>,
    /// The residual network (and the MLP).
    pub residual: ResidualSpec,
    /// Network training; `train_known` false keeps the preorganized method's known layer at
    /// its regularised fit.
    pub train: TrainSpec,
    /// Random features; a length scale of 0 picks one on the validation rows.
    pub features: FeatureSpec,
    /// Gaussian processes.
    pub gp: GpSpec,
    /// LWPR.
    pub lwpr: LwprSpec,
    /// The Lagrangian network.
    pub lagrangian: LagrangianSpec,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            layer: None,
            terms: Terms::NONE,
            generic_basis: None,
            residual: ResidualSpec::default(),
            train: TrainSpec::default(),
            features: FeatureSpec::default(),
            gp: GpSpec::default(),
            lwpr: LwprSpec::default(),
            lagrangian: LagrangianSpec::default(),
        }
    }
}

/// One method's result.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The method.
    pub method: Method,
    /// The fitted model (for the on-line method: before the held-out stream).
    pub model: Model,
    /// Fitting time (choices included), s.
    pub fit_seconds: f64,
    /// Prediction time per held-out row, µs (for the on-line method: predict and update).
    pub predict_micros: f64,
    /// nMSE per output on the validation rows, of the model fitted without them (`None`
    /// without validation rows); with several folds, the mean over the folds.
    pub validation: Option<Vec<f64>>,
    /// nMSE per output of each fold's validation block (earliest first), each of a model
    /// fitted on the rows before it.
    pub folds: Vec<Vec<f64>>,
    /// nMSE per output on the held-out rows.
    pub nmse: Vec<f64>,
    /// MSE over all outputs on the held-out rows.
    pub mse: f64,
    /// The held-out predictions (`rows × outputs`).
    pub predictions: Vec<f64>,
    /// What was chosen on validation, for people (e.g. `basis compact; ridge 1e-6 ×6`).
    pub choices: String,
}

fn joined(a: &Samples, b: Option<&Samples>) -> Samples {
    let mut s = a.clone();
    if let Some(b) = b {
        s.x.extend_from_slice(&b.x);
        s.y.extend_from_slice(&b.y);
    }
    s
}

fn mean_of(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Distinct choices with their counts: `ridge 1e-6 ×3, tsvd rank 40`.
fn summarize(choices: &[Regularization]) -> String {
    let mut seen: Vec<(String, usize)> = Vec::new();
    for c in choices {
        let s = c.to_string();
        match seen.iter_mut().find(|(k, _)| *k == s) {
            Some((_, n)) => *n += 1,
            None => seen.push((s, 1)),
        }
    }
    seen.into_iter()
        .map(|(s, n)| if n > 1 { format!("{s} ×{n}") } else { s })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The known layer chosen on validation: the layer (for the generic source, compact or full
/// basis), its regularised fit on `train`, and the validation nMSE.
struct KnownChoice {
    layer: KnownLayer,
    fit: RegularizedFit,
    validation: Option<Vec<f64>>,
    describe: String,
}

fn known_choice(
    settings: &Settings,
    train: &Samples,
    validation: Option<&Samples>,
) -> Result<KnownChoice> {
    let specs: Vec<LayerSpec> = match &settings.layer {
        Some(spec) => vec![spec.clone()],
        None => {
            let bases = match (settings.generic_basis, validation) {
                (Some(b), _) => vec![b],
                (None, Some(_)) => vec![GenericBasis::Compact, GenericBasis::Full],
                (None, None) => vec![GenericBasis::Compact],
            };
            bases
                .into_iter()
                .map(|basis| LayerSpec {
                    source: LayerSource::Generic { dof: train.dof, outputs: train.outputs, basis },
                    terms: settings.terms,
                    tying: Tying::Free,
                    seed: settings.train.seed,
                    prune_zero: false,
                })
                .collect()
        }
    };
    let mut best: Option<(f64, KnownChoice)> = None;
    for spec in specs {
        let basis = match &spec.source {
            LayerSource::Generic { basis, .. } => Some(basis.name()),
            LayerSource::RigidBody { .. } => None,
        };
        let layer = KnownLayer::new(spec)?;
        let fit = layer.regularized(train, validation, None)?;
        let model = Preorganized::from_known(layer.clone(), fit.theta.clone())?;
        let val = score(validation, |x| model.predict(x))?;
        let score = val.as_deref().map_or(0.0, mean_of);
        let describe = format!(
            "{}{}, cond {:.1e}",
            basis.map_or(String::new(), |b| format!("basis {b}; ")),
            summarize(&fit.choices),
            fit.condition
        );
        if best.as_ref().is_none_or(|(s, _)| score < *s) {
            best = Some((score, KnownChoice { layer, fit, validation: val, describe }));
        }
    }
    Ok(best.expect("at least one layer").1)
}

/// What a method gives before scoring: the final model, its validation nMSE, its choices,
/// and (on-line) the held-out stream's predictions.
struct Fitted {
    model: Model,
    validation: Option<Vec<f64>>,
    choices: String,
    stream: Option<Vec<f64>>,
}

/// nMSE per output of `predict` on the validation rows, if any.
fn score(
    v: Option<&Samples>,
    predict: impl Fn(&[f64]) -> Result<Vec<f64>>,
) -> Result<Option<Vec<f64>>> {
    v.map(|v| predict(&v.x).map(|p| nmse(&v.y, &p, v.outputs))).transpose()
}

/// Fits `method` on `train` (with `validation` for every choice) and scores it on `test`.
///
/// # Errors
/// Those of the method's fit, or no held-out rows.
pub fn evaluate(
    method: Method,
    settings: &Settings,
    train: &Samples,
    validation: Option<&Samples>,
    test: &Samples,
) -> Result<Outcome> {
    let validation = validation.filter(|v| !v.is_empty());
    let all = joined(train, validation);
    fit_and_score(method, settings, train, validation, &all, test, Vec::new(), Instant::now())
}

/// A fold of forward-chaining validation: the rows a model is fitted on, and the later rows
/// it is validated on.
#[derive(Debug, Clone, Copy)]
pub struct Fold<'a> {
    /// The rows before the block (less the gap).
    pub fit: &'a Samples,
    /// The validation block.
    pub validation: &'a Samples,
}

/// Fits `method` on each fold's rows and validates it on the fold's block (every choice of
/// the fold made on it); the validation error is the mean over the folds. The model kept is
/// that of the last fold, with its choices: a closed-form method solved again on `all` (every
/// training row), an iterative one keeping its early-stopped weights. Scored on `test`.
///
/// # Errors
/// No folds, those of the method's fit, or no held-out rows.
pub fn evaluate_folds(
    method: Method,
    settings: &Settings,
    folds: &[Fold<'_>],
    all: &Samples,
    test: &Samples,
) -> Result<Outcome> {
    let Some((last, earlier)) = folds.split_last() else {
        return Err(config("folds", "no validation fold"));
    };
    let t0 = Instant::now();
    let mut scores = Vec::with_capacity(folds.len());
    for f in earlier {
        let joined = joined(f.fit, Some(f.validation));
        let fitted =
            fit_method(method, settings, f.fit, Some(f.validation), &joined, f.validation)?;
        scores.push(fitted.validation.unwrap_or_default());
    }
    fit_and_score(method, settings, last.fit, Some(last.validation), all, test, scores, t0)
}

#[allow(clippy::too_many_arguments)]
fn fit_and_score(
    method: Method,
    settings: &Settings,
    train: &Samples,
    validation: Option<&Samples>,
    all: &Samples,
    test: &Samples,
    mut folds: Vec<Vec<f64>>,
    t0: Instant,
) -> Result<Outcome> {
    if test.is_empty() {
        return Err(InvdynError::TooFewRows {
            rows: 0,
            needed: "no held-out rows to score".into(),
        });
    }
    let f = fit_method(method, settings, train, validation, all, test)?;
    let fit_seconds = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let predictions = match f.stream {
        Some(p) => p,
        None => f.model.predict(&test.x)?,
    };
    let predict_micros = t1.elapsed().as_secs_f64() * 1e6 / test.len() as f64;
    if let Some(v) = &f.validation {
        folds.push(v.clone());
    }
    let validation = (!folds.is_empty()).then(|| {
        (0..test.outputs)
            .map(|o| folds.iter().map(|f| f[o]).sum::<f64>() / folds.len() as f64)
            .collect()
    });
    Ok(Outcome {
        method,
        nmse: nmse(&test.y, &predictions, test.outputs),
        mse: crate::mse(&test.y, &predictions),
        model: f.model,
        fit_seconds,
        predict_micros,
        validation,
        folds,
        predictions,
        choices: f.choices,
    })
}

// Over 80 lines: one arm per method, each a few lines; the match is the list of methods.
fn fit_method(
    method: Method,
    settings: &Settings,
    train: &Samples,
    validation: Option<&Samples>,
    all: &Samples,
    test: &Samples,
) -> Result<Fitted> {
    let plain = |model: Model, validation, choices: String| Fitted {
        model,
        validation,
        choices,
        stream: None,
    };
    match method {
        Method::Mean | Method::Linear => {
            let kind = if method == Method::Mean { Baseline::Mean } else { Baseline::Linear };
            let m = Linear::fit(kind, train, validation)?;
            let val = score(validation, |x| m.predict(x))?;
            let choices = summarize(&m.choices);
            Ok(plain(Model::Linear(Box::new(m.refit(all)?)), val, choices))
        }
        Method::Known => {
            let k = known_choice(settings, train, validation)?;
            let refit = k.layer.regularized(all, None, Some(&k.fit.choices))?;
            let m = Preorganized::from_known(k.layer, refit.theta)?;
            Ok(plain(Model::Preorganized(Box::new(m)), k.validation, k.describe))
        }
        Method::Mlp => {
            let m = Preorganized::fit(
                None,
                Some(&settings.residual),
                train,
                validation,
                &settings.train,
            )?;
            let choices = format!("kept iteration {}", m.report.kept_iteration);
            let model = Model::Preorganized(Box::new(m));
            let val = score(validation, |x| model.predict(x))?;
            Ok(plain(model, val, choices))
        }
        Method::Preorganized => preorganized(settings, train, validation),
        Method::Features | Method::FeaturesOnline => {
            let mut spec = settings.features;
            if spec.length_scale == 0.0 {
                spec.length_scale = pick_length_scale(spec, train, validation)?;
            }
            let on_fit = FeatureRegression::fit(spec, train)?;
            let choices = format!("length scale {:.3}", spec.length_scale);
            let final_model = FeatureRegression::fit(spec, all)?;
            if method == Method::Features {
                let val = score(validation, |x| on_fit.predict(x))?;
                return Ok(plain(Model::Features(Box::new(final_model)), val, choices));
            }
            // On-line: validation is the stream over the validation rows from the fit-rows
            // model; held out, the stream over the held-out rows from the final one.
            let val = validation.map(|v| on_fit.clone().stream(v).map(|r| r.nmse)).transpose()?;
            let stream = final_model.clone().stream(test)?.predictions;
            Ok(Fitted {
                model: Model::Features(Box::new(final_model)),
                validation: val,
                choices,
                stream: Some(stream),
            })
        }
        Method::Gp => {
            let g = GaussianProcess::fit(settings.gp, train, None)?;
            let val = score(validation, |x| g.predict(x))?;
            let choices = gp_choices(&g);
            Ok(plain(Model::Gp(Box::new(g.refit(all, None)?)), val, choices))
        }
        Method::LinearGp => linear_gp(settings, train, validation, all),
        Method::KnownGp => known_gp(settings, train, validation, all),
        Method::Lwpr => lwpr(settings, train, validation, all),
        Method::Lagrangian => {
            let m = Lagrangian::fit(settings.lagrangian, train, validation)?;
            let val = score(validation, |x| m.predict(x))?;
            let (epochs, kept) = m.epochs();
            let choices = format!("kept epoch {kept} of {epochs}");
            Ok(plain(Model::Lagrangian(Box::new(m)), val, choices))
        }
    }
}

/// LWPR: the metric and the passes chosen on validation, then the same passes on every row.
fn lwpr(
    settings: &Settings,
    train: &Samples,
    validation: Option<&Samples>,
    all: &Samples,
) -> Result<Fitted> {
    let (m, passes) = Lwpr::fit(settings.lwpr, train, validation)?;
    let val = score(validation, |x| m.predict(x))?;
    let kept = (0..passes.len())
        .min_by(|&a, &b| passes[a].validation.total_cmp(&passes[b].validation))
        .map_or(passes.len(), |k| k + 1);
    let spec = LwprSpec { passes: kept, ..*m.spec() };
    let choices =
        format!("metric {} / input; kept pass {kept}; {} fields", spec.init_d, m.fields());
    let (final_model, _) = Lwpr::fit(spec, all, None)?;
    Ok(Fitted { model: Model::Lwpr(Box::new(final_model)), validation: val, choices, stream: None })
}

fn gp_choices(g: &GaussianProcess) -> String {
    let ll = g.log_likelihoods();
    let noise: Vec<String> =
        g.hyper_parameters().iter().map(|h| format!("{:.2e}", h.log_noise.exp())).collect();
    format!(
        "{}; noise σ {}; log-likelihood/row {:.2}",
        if g.is_sparse() { "sparse" } else { "exact" },
        noise.join(" "),
        mean_of(&ll)
    )
}

/// Per output, which of the two validation errors is worse than the reference.
fn worse(candidate: &[f64], reference: &[f64]) -> Vec<usize> {
    (0..candidate.len()).filter(|&o| candidate[o] > reference[o]).collect()
}

fn preorganized(
    settings: &Settings,
    train: &Samples,
    validation: Option<&Samples>,
) -> Result<Fitted> {
    let k = known_choice(settings, train, validation)?;
    let mut m = Preorganized::fit_on_known(
        k.layer.clone(),
        k.fit.theta.clone(),
        &settings.residual,
        train,
        validation,
        &settings.train,
    )?;
    let mut choices = format!("{}; kept iteration {}", k.describe, m.report.kept_iteration);
    let mut val = score(validation, |x| m.predict(x))?;
    if let (Some(v), Some(kv)) = (&val, &k.validation) {
        let off = worse(v, kv);
        if !off.is_empty() {
            if settings.train.train_known {
                // The known weights moved: fall back to the known layer alone.
                m = Preorganized::from_known(k.layer, k.fit.theta)?;
                choices.push_str("; the residual made validation worse: known layer alone");
            } else {
                for &o in &off {
                    m.switch_off_residual(o);
                }
                let names: Vec<String> = off.iter().map(|o| (o + 1).to_string()).collect();
                choices.push_str(&format!("; residual off for output {}", names.join(", ")));
            }
            val = score(validation, |x| m.predict(x))?;
        }
    }
    Ok(Fitted { model: Model::Preorganized(Box::new(m)), validation: val, choices, stream: None })
}

/// A GP on what `mean` (fitted on `train`) leaves; per output switched off where it
/// validates worse than the mean alone; then solved again on `all` with `refit_mean` as its
/// mean.
fn gp_on(
    settings: &Settings,
    train: &Samples,
    validation: Option<&Samples>,
    mean: MeanFunction,
    refit_mean: impl FnOnce() -> Result<MeanFunction>,
    all: &Samples,
    describe: String,
) -> Result<Fitted> {
    let mean_val = score(validation, |x| mean.predict(x))?;
    let mut g = GaussianProcess::fit(settings.gp, train, Some(mean))?;
    let mut val = score(validation, |x| g.predict(x))?;
    let mut choices = format!("{describe}; {}", gp_choices(&g));
    if let (Some(v), Some(mv)) = (&val, &mean_val) {
        let off = worse(v, mv);
        for &o in &off {
            g.set_active(o, false);
        }
        if !off.is_empty() {
            let names: Vec<String> = off.iter().map(|o| (o + 1).to_string()).collect();
            choices.push_str(&format!("; GP off for output {}", names.join(", ")));
            val = score(validation, |x| g.predict(x))?;
        }
    }
    let model = Model::Gp(Box::new(g.refit(all, Some(refit_mean()?))?));
    Ok(Fitted { model, validation: val, choices, stream: None })
}

/// The GP with linear regression (ridge chosen on validation) as its mean function.
fn linear_gp(
    settings: &Settings,
    train: &Samples,
    validation: Option<&Samples>,
    all: &Samples,
) -> Result<Fitted> {
    let lin = Linear::fit(Baseline::Linear, train, validation)?;
    let describe = format!("linear mean ({})", summarize(&lin.choices));
    let refit = lin.refit(all)?;
    let mean = MeanFunction::Linear(Box::new(lin));
    let refit = || Ok(MeanFunction::Linear(Box::new(refit)));
    gp_on(settings, train, validation, mean, refit, all, describe)
}

/// The GP with the known layer (chosen as [`Method::Known`] is) as its mean function.
fn known_gp(
    settings: &Settings,
    train: &Samples,
    validation: Option<&Samples>,
    all: &Samples,
) -> Result<Fitted> {
    let k = known_choice(settings, train, validation)?;
    let mean = MeanFunction::Known(Box::new(Preorganized::from_known(
        k.layer.clone(),
        k.fit.theta.clone(),
    )?));
    let refit_mean = || -> Result<MeanFunction> {
        let refit = k.layer.regularized(all, None, Some(&k.fit.choices))?;
        Ok(MeanFunction::Known(Box::new(Preorganized::from_known(k.layer.clone(), refit.theta)?)))
    };
    gp_on(settings, train, validation, mean, refit_mean, all, k.describe.clone())
}

/// The length scale of 0.5, 1, 2, 4 or 8 × √inputs / 2 (standardised units) with the least
/// validation nMSE; without validation rows, the middle of that grid.
fn pick_length_scale(
    spec: FeatureSpec,
    train: &Samples,
    validation: Option<&Samples>,
) -> Result<f64> {
    let base = (3.0 * train.dof as f64).sqrt() / 2.0;
    let grid = [0.5, 1.0, 2.0, 4.0, 8.0].map(|m| m * base);
    let Some(val) = validation.filter(|v| !v.is_empty()) else { return Ok(grid[2]) };
    let mut best = (f64::INFINITY, grid[2]);
    for &l in &grid {
        let f = FeatureRegression::fit(FeatureSpec { length_scale: l, ..spec }, train)?;
        let e: f64 = nmse(&val.y, &f.predict(&val.x)?, val.outputs).iter().sum();
        if e < best.0 {
            best = (e, l);
        }
    }
    Ok(best.1)
}

/// One method's outcome, named as tables name it.
#[derive(Debug, Clone)]
pub struct Scored {
    /// The method's name ([`Method::name`]).
    pub name: &'static str,
    /// What it gave.
    pub outcome: Outcome,
}

/// The mean over outputs of a method's validation nMSE (∞ without validation rows).
pub fn validation_mean(o: &Outcome) -> f64 {
    o.validation.as_deref().map_or(f64::INFINITY, mean_of)
}

/// What the selection chose among scored methods.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    /// The index of the method of least mean validation nMSE (the first of equals).
    pub best: usize,
    /// Per output, the index of the method of least validation nMSE on that output (the
    /// first of equals): the saved model takes each output from its method.
    pub per_output: Vec<usize>,
    /// The methods (other than the baselines) that lose to linear regression on validation.
    pub losers: Vec<&'static str>,
}

/// The method of least mean validation nMSE and, per output, the method of least validation
/// nMSE on it (the first of equals); and the methods that lose to linear regression on
/// validation. Only validation scores are read: the held-out rows never decide.
///
/// # Errors
/// No method scored.
pub fn choose(scored: &[Scored]) -> Result<Choice> {
    let best = (0..scored.len())
        .min_by(|&a, &b| {
            validation_mean(&scored[a].outcome).total_cmp(&validation_mean(&scored[b].outcome))
        })
        .ok_or_else(|| crate::error::config("methods", "no method given"))?;
    let on =
        |k: usize, o: usize| scored[k].outcome.validation.as_ref().map_or(f64::INFINITY, |v| v[o]);
    let outputs = scored[best].outcome.nmse.len();
    let per_output = (0..outputs)
        .map(|o| (0..scored.len()).min_by(|&a, &b| on(a, o).total_cmp(&on(b, o))).unwrap_or(best))
        .collect();
    let linear = scored
        .iter()
        .find(|s| s.outcome.method == Method::Linear)
        .map(|s| validation_mean(&s.outcome));
    let losers = scored
        .iter()
        .filter(|s| !matches!(s.outcome.method, Method::Mean | Method::Linear))
        .filter(|s| linear.is_some_and(|l| validation_mean(&s.outcome) > l))
        .map(|s| s.name)
        .collect();
    Ok(Choice { best, per_output, losers })
}

/// The model of a per-output choice: the one method's model when every output chose it,
/// else a [`PerOutput`](crate::PerOutput) of the methods chosen (in the order scored), named
/// `per-output (gp: 1, 3; known-gp: 2)`.
///
/// # Errors
/// None in practice (the methods' models share inputs and outputs).
pub fn chosen_model(scored: &[Scored], per_output: &[usize]) -> Result<(String, Model)> {
    let mut used: Vec<usize> = per_output.to_vec();
    used.sort_unstable();
    used.dedup();
    if let [only] = used[..] {
        return Ok((scored[only].name.to_string(), scored[only].outcome.model.clone()));
    }
    let parts: Vec<(String, Model)> = used
        .iter()
        .map(|&k| (scored[k].name.to_string(), scored[k].outcome.model.clone()))
        .collect();
    let source: Vec<usize> =
        per_output.iter().map(|k| used.iter().position(|u| u == k).expect("used")).collect();
    let name = used
        .iter()
        .map(|&k| {
            let outs: Vec<String> = (0..per_output.len())
                .filter(|&o| per_output[o] == k)
                .map(|o| (o + 1).to_string())
                .collect();
            format!("{}: {}", scored[k].name, outs.join(", "))
        })
        .collect::<Vec<_>>()
        .join("; ");
    Ok((
        format!("per-output ({name})"),
        Model::PerOutput(Box::new(crate::PerOutput::new(parts, source)?)),
    ))
}

/// The held-out nMSE per output of a per-output choice: each output scored by its method's
/// held-out predictions (what the saved model predicts there).
pub fn chosen_heldout(scored: &[Scored], per_output: &[usize]) -> Vec<f64> {
    per_output.iter().enumerate().map(|(o, &k)| scored[k].outcome.nmse[o]).collect()
}
