//! Fitting the methods side by side on one split of a log, as `neuromotor fit` does.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::error::{InvdynError, Result};
use crate::{
    nmse, FeatureRegression, FeatureSpec, GenericBasis, KnownLayer, LayerSource, LayerSpec, Model,
    Preorganized, ResidualSpec, Samples, Terms, TrainSpec, Tying,
};

/// A way to learn inverse dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Least squares on the known layer alone (the rigid-body model with a URDF).
    Known,
    /// A network alone.
    Mlp,
    /// Known layer and residual network, jointly trained.
    Preorganized,
    /// Random Fourier features, batch ridge regression.
    Features,
    /// Random Fourier features, then learning on the held-out stream: each row is predicted,
    /// then learned from.
    FeaturesOnline,
}

impl Method {
    /// The name used on the command line and in tables.
    pub fn name(self, rigid: bool) -> &'static str {
        match self {
            Method::Known if rigid => "rigid-body",
            Method::Known => "known-functions",
            Method::Mlp => "mlp",
            Method::Preorganized => "preorganized",
            Method::Features => "features",
            Method::FeaturesOnline => "features-online",
        }
    }
}

/// Settings shared by the methods.
#[derive(Debug, Clone)]
pub struct Settings {
    /// The known layer; `None` for the generic layer of the data's joints and outputs (free
    /// tying, `terms`).
    pub layer: Option<LayerSpec>,
    /// Per-joint terms of the generic layer.
    pub terms: Terms,
    /// The residual network (and the MLP).
    pub residual: ResidualSpec,
    /// Joint training.
    pub train: TrainSpec,
    /// Random features; a length scale of 0 picks one on the validation rows.
    pub features: FeatureSpec,
}

/// One method's result on the held-out rows.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The method.
    pub method: Method,
    /// The fitted model (for the on-line method: after the stream).
    pub model: Model,
    /// Fitting time, s.
    pub fit_seconds: f64,
    /// Prediction time per held-out row, µs (for the on-line method: predict and update).
    pub predict_micros: f64,
    /// nMSE per output on the held-out rows.
    pub nmse: Vec<f64>,
    /// MSE over all outputs on the held-out rows.
    pub mse: f64,
    /// The held-out predictions (`rows × outputs`).
    pub predictions: Vec<f64>,
}

fn layer_of(settings: &Settings, data: &Samples) -> Result<KnownLayer> {
    let spec = settings.layer.clone().unwrap_or(LayerSpec {
        source: LayerSource::Generic {
            dof: data.dof,
            outputs: data.outputs,
            basis: GenericBasis::Compact,
        },
        terms: settings.terms,
        tying: Tying::Free,
        seed: settings.train.seed,
        prune_zero: false,
    });
    KnownLayer::new(spec)
}

fn joined(a: &Samples, b: Option<&Samples>) -> Samples {
    let mut s = a.clone();
    if let Some(b) = b {
        s.x.extend_from_slice(&b.x);
        s.y.extend_from_slice(&b.y);
    }
    s
}

/// Fits `method` on `train` (with `validation` for early stopping and hyper-parameters) and
/// scores it on `test`.
///
/// # Errors
/// Those of the method's fit.
pub fn evaluate(
    method: Method,
    settings: &Settings,
    train: &Samples,
    validation: Option<&Samples>,
    test: &Samples,
) -> Result<Outcome> {
    if test.is_empty() {
        return Err(InvdynError::TooFewRows {
            rows: 0,
            needed: "no held-out rows to score".into(),
        });
    }
    let t0 = Instant::now();
    let mut stream_predictions = None;
    let model = match method {
        Method::Known => {
            let l = layer_of(settings, train)?;
            Model::Preorganized(Box::new(Preorganized::fit(
                Some(l),
                None,
                &joined(train, validation),
                None,
                &settings.train,
            )?))
        }
        Method::Mlp => Model::Preorganized(Box::new(Preorganized::fit(
            None,
            Some(&settings.residual),
            train,
            validation,
            &settings.train,
        )?)),
        Method::Preorganized => {
            let l = layer_of(settings, train)?;
            Model::Preorganized(Box::new(Preorganized::fit(
                Some(l),
                Some(&settings.residual),
                train,
                validation,
                &settings.train,
            )?))
        }
        Method::Features | Method::FeaturesOnline => {
            let mut spec = settings.features;
            if spec.length_scale == 0.0 {
                spec.length_scale = pick_length_scale(spec, train, validation)?;
            }
            let f = FeatureRegression::fit(spec, &joined(train, validation))?;
            Model::Features(Box::new(f))
        }
    };
    let fit_seconds = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let model = match (method, model) {
        (Method::FeaturesOnline, Model::Features(mut f)) => {
            let report = f.stream(test)?;
            stream_predictions = Some(report.predictions);
            Model::Features(f)
        }
        (_, m) => m,
    };
    let predictions = match stream_predictions {
        Some(p) => p,
        None => model.predict(&test.x)?,
    };
    let predict_micros = t1.elapsed().as_secs_f64() * 1e6 / test.len() as f64;
    let e = nmse(&test.y, &predictions, test.outputs);
    Ok(Outcome {
        method,
        model,
        fit_seconds,
        predict_micros,
        nmse: e,
        mse: crate::mse(&test.y, &predictions),
        predictions,
    })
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
