//! `neuromotor fit` and `neuromotor predict`: inverse-dynamics models from the user's logs.

use std::fmt::Write as _;

use anyhow::{bail, Context as _};
use neuromotor_control::inverse_dynamics::compare::{evaluate, Method, Settings};
use neuromotor_control::inverse_dynamics::log::{
    read_csv, validation_rows, ColumnMap, Derivative, ReadOptions, Split,
};
use neuromotor_control::inverse_dynamics::{
    Coulomb, FeatureSpec, LayerSource, LayerSpec, Model, OptimizerKind, ResidualSpec, Stopping,
    Terms, TrainSpec, Tying,
};
use neuromotor_nn::Activation;
use neuromotor_robot::load_urdf;
use serde::{Deserialize, Serialize};

use crate::args::{FitArgs, PredictArgs};
use crate::output::write_atomic;

const FORMAT: &str = "neuromotor-inverse-dynamics";
const VERSION: u32 = 2;

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    format: String,
    version: u32,
    dof: usize,
    outputs: usize,
    method: String,
    model: Model,
}

fn column_map(spec: Option<&str>) -> anyhow::Result<ColumnMap> {
    Ok(match spec {
        Some(c) => ColumnMap::parse(c)?,
        None => ColumnMap::default(),
    })
}

fn terms(a: &FitArgs) -> anyhow::Result<Terms> {
    let coulomb = match a.coulomb.as_str() {
        "sign" => Coulomb::Sign,
        s => match s.strip_prefix("tanh:").and_then(|v| v.parse::<f64>().ok()) {
            Some(eps) if eps > 0.0 && eps.is_finite() => Coulomb::Tanh { smoothing: eps },
            _ => bail!("--coulomb must be sign or tanh:EPSILON with EPSILON > 0, got '{s}'"),
        },
    };
    let parts: Vec<&str> = a.friction.split(',').map(str::trim).collect();
    for p in &parts {
        if !matches!(*p, "none" | "viscous" | "coulomb") {
            bail!("--friction takes none, viscous, coulomb or viscous,coulomb, got '{p}'");
        }
    }
    Ok(Terms {
        viscous: parts.contains(&"viscous"),
        coulomb: if parts.contains(&"coulomb") { coulomb } else { Coulomb::Off },
        armature: !a.no_armature,
    })
}

fn train_spec(a: &FitArgs) -> anyhow::Result<TrainSpec> {
    let mut optimizer = OptimizerKind::parse(&a.optimizer).map_err(anyhow::Error::msg)?;
    if let Some(lr) = a.lr {
        if !(lr > 0.0 && lr.is_finite()) {
            bail!("--lr must be > 0, got {lr}");
        }
        match &mut optimizer {
            OptimizerKind::Sgd { lr: r }
            | OptimizerKind::Momentum { lr: r, .. }
            | OptimizerKind::Adam { lr: r } => *r = lr,
            OptimizerKind::DeltaBarDelta { rate, .. } => *rate = lr,
            OptimizerKind::LevenbergMarquardt { lambda } => *lambda = lr,
        }
    }
    let stopping = match a.stop.as_str() {
        "g-index" => Stopping::GeneralizationIndex { patience: a.patience },
        "held-out" => Stopping::HeldOut { patience: a.patience },
        "none" => Stopping::Iterations,
        s => bail!("--stop must be g-index, held-out or none, got '{s}'"),
    };
    Ok(TrainSpec {
        optimizer,
        iterations: a.iterations,
        stopping,
        train_known: !a.freeze_known,
        seed: a.seed,
    })
}

fn residual(a: &FitArgs) -> anyhow::Result<ResidualSpec> {
    let hidden: Vec<usize> = a
        .hidden
        .split(',')
        .map(|v| v.trim().parse::<usize>().ok().filter(|h| *h > 0))
        .collect::<Option<_>>()
        .with_context(|| format!("--hidden takes widths like 32,32, got '{}'", a.hidden))?;
    let activation = match a.activation.as_str() {
        "tanh" => Activation::Tanh,
        "sigmoid" => Activation::Sigmoid,
        s => bail!("--activation must be tanh or sigmoid, got '{s}'"),
    };
    Ok(ResidualSpec { hidden, activation })
}

pub(crate) fn run(a: FitArgs) -> anyhow::Result<()> {
    let split = Split::parse(&a.split)?;
    if !(a.validation > 0.0 && a.validation < 1.0) {
        bail!("--validation must be a fraction in (0, 1), got {}", a.validation);
    }
    let opts = ReadOptions {
        columns: column_map(a.columns.as_deref())?,
        dt: a.dt,
        derivative: Derivative::parse(&a.filter)?,
        qdd_from_q: a.qdd_from_q,
        group: split.column().map(str::to_string),
        need_targets: true,
    };
    let terms = terms(&a)?;
    let train_spec = train_spec(&a)?;
    let residual = residual(&a)?;
    let length_scale = match a.length_scale.as_str() {
        "auto" => 0.0,
        s => s.parse::<f64>().ok().filter(|v| *v > 0.0).with_context(|| {
            format!("--length-scale must be auto or a positive number, got '{s}'")
        })?,
    };
    if a.features == 0 || !(a.ridge > 0.0) {
        bail!("--features must be ≥ 1 and --ridge > 0");
    }
    let chain = a.urdf.as_ref().map(load_urdf).transpose()?;
    let log = read_csv(&a.data, &opts)?;
    let s = &log.samples;
    if let Some(c) = &chain {
        if c.dof() != s.dof {
            bail!(
                "{}: the arm has {} joints but {} has {} position columns",
                a.urdf.as_ref().expect("some").display(),
                c.dof(),
                a.data.display(),
                s.dof
            );
        }
        if s.outputs != s.dof {
            bail!(
                "{}: {} target columns for {} joints; the rigid-body layer predicts joint \
                 torques (leave out --urdf for other outputs)",
                a.data.display(),
                s.outputs,
                s.dof
            );
        }
    }
    let tying: Tying = match &a.tying {
        Some(t) => t.parse().map_err(anyhow::Error::msg)?,
        None if chain.is_some() => Tying::Base,
        None => Tying::Free,
    };
    if chain.is_none() && tying != Tying::Free {
        bail!("--tying {} ties weights to an arm's parameters and needs --urdf", tying.name());
    }
    let layer = chain.as_ref().map(|c| LayerSpec {
        source: LayerSource::RigidBody { chain: Box::new(c.clone()), gravity: a.gravity },
        terms,
        tying,
        seed: a.seed,
        prune_zero: a.prune_zero,
    });
    let rigid = layer.is_some();
    let methods: Vec<Method> = if a.method == "all" {
        vec![Method::Known, Method::Mlp, Method::Preorganized, Method::Features]
    } else {
        a.method
            .split(',')
            .map(|m| Method::parse(m.trim()).map_err(anyhow::Error::msg))
            .collect::<anyhow::Result<_>>()?
    };
    let (train_rows, test_rows) = split.rows(&log)?;
    let (fit_rows, val_rows) = validation_rows(&train_rows, log.groups.as_deref(), a.validation);
    let (fit, test) = (s.select(&fit_rows), s.select(&test_rows));
    let val = (!val_rows.is_empty()).then(|| s.select(&val_rows));
    let settings = Settings {
        layer,
        terms,
        residual,
        train: train_spec,
        features: FeatureSpec { features: a.features, length_scale, ridge: a.ridge, seed: a.seed },
    };
    for d in &log.derived {
        eprintln!("derived {d}");
    }
    println!(
        "{} rows: {} fit, {} validation, {} held out; {} joints, {} outputs",
        s.len(),
        fit.len(),
        val.as_ref().map_or(0, |v| v.len()),
        test.len(),
        s.dof,
        s.outputs
    );
    println!(
        "{:<16} {:>9} {:>13} {:>10}  nMSE per output (held out)",
        "method", "fit (s)", "predict (µs)", "MSE"
    );
    let mut table = format!(
        "method,fit_s,predict_us_per_sample,mse,{}\n",
        (1..=s.outputs).map(|k| format!("nmse_{k}")).collect::<Vec<_>>().join(",")
    );
    let mut best: Option<(f64, String, Model)> = None;
    for m in methods {
        let name = m.name(rigid);
        let o = evaluate(m, &settings, &fit, val.as_ref(), &test)
            .with_context(|| format!("{name} on {}", a.data.display()))?;
        println!(
            "{name:<16} {:>9.3} {:>13.2} {:>10.3e}  {}",
            o.fit_seconds,
            o.predict_micros,
            o.mse,
            o.nmse.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>().join(" ")
        );
        writeln!(
            table,
            "{name},{:?},{:?},{:?},{}",
            o.fit_seconds,
            o.predict_micros,
            o.mse,
            o.nmse.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(",")
        )?;
        let score = o.nmse.iter().sum::<f64>();
        if best.as_ref().is_none_or(|b| score < b.0) {
            best = Some((score, name.to_string(), o.model));
        }
    }
    let (_, method, model) = best.context("no method given")?;
    let params = parameter_table(&model);
    let file = ModelFile {
        format: FORMAT.into(),
        version: VERSION,
        dof: s.dof,
        outputs: s.outputs,
        method: method.clone(),
        model,
    };
    write_atomic(&a.out, serde_json::to_string(&file)?.as_bytes())?;
    let cmp = a.out.with_extension("comparison.csv");
    write_atomic(&cmp, table.as_bytes())?;
    let mut saved = format!("the comparison to {}", cmp.display());
    if let Some(t) = params {
        let p = a.out.with_extension("parameters.csv");
        write_atomic(&p, t.as_bytes())?;
        saved.push_str(&format!(" and the known layer's parameters to {}", p.display()));
    }
    eprintln!("saved the {method} model to {}, {saved}", a.out.display());
    Ok(())
}

/// `name,value,model` rows of the known layer's parameters (with the URDF's own values).
fn parameter_table(model: &Model) -> Option<String> {
    let Model::Preorganized(m) = model else { return None };
    let layer = m.layer()?;
    let theta = m.parameters()?;
    let (values, nominal) = match m.standard_parameters() {
        Some(phi) => (phi, layer.nominal_standard().map(<[f64]>::to_vec)),
        None => (theta.to_vec(), layer.nominal_weights()),
    };
    let names = layer.parameter_names();
    let mut t = String::from("name,value,model\n");
    for (k, (n, v)) in names.iter().zip(&values).enumerate() {
        let nom = nominal.as_ref().map_or(String::new(), |x| format!("{:?}", x[k]));
        t.push_str(&format!("\"{}\",{v:?},{nom}\n", n.replace('"', "'")));
    }
    Some(t)
}

pub(crate) fn predict(a: PredictArgs) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(&a.model)
        .with_context(|| format!("{}: cannot read", a.model.display()))?;
    let head: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not JSON", a.model.display()))?;
    let (format, version) = (
        head.get("format").and_then(|v| v.as_str()).unwrap_or(""),
        head.get("version").and_then(|v| v.as_u64()).unwrap_or(0),
    );
    if format != FORMAT || version != u64::from(VERSION) {
        bail!(
            "{}: format '{format}' version {version} is not a model this build reads ({FORMAT} \
             version {VERSION})",
            a.model.display()
        );
    }
    let f: ModelFile = serde_json::from_value(head)
        .with_context(|| format!("{}: not a valid model file", a.model.display()))?;
    let opts = ReadOptions {
        columns: column_map(a.columns.as_deref())?,
        dt: a.dt,
        derivative: Derivative::parse(&a.filter)?,
        need_targets: false,
        ..ReadOptions::default()
    };
    let log = read_csv(&a.data, &opts)?;
    if log.samples.dof != f.dof || f.model.dof() != f.dof {
        bail!(
            "{}: the model has {} joints; {} has {}",
            a.model.display(),
            f.dof,
            a.data.display(),
            log.samples.dof
        );
    }
    let pred = f.model.predict(&log.samples.x)?;
    let mut out = String::new();
    writeln!(
        out,
        "{}",
        (1..=f.outputs).map(|k| format!("tau{k}_pred")).collect::<Vec<_>>().join(",")
    )?;
    for r in pred.chunks(f.outputs) {
        writeln!(out, "{}", r.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(","))?;
    }
    match &a.out {
        Some(p) => write_atomic(p, out.as_bytes())?,
        None => {
            use std::io::Write;
            std::io::stdout().lock().write_all(out.as_bytes())?;
        }
    }
    Ok(())
}
