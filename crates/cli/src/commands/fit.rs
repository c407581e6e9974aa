//! `neuromotor fit` and `neuromotor predict`: inverse-dynamics models from the user's logs.

use std::fmt::Write as _;

use anyhow::{bail, Context as _};
use neuromotor_invdyn::compare::{evaluate, Method, Outcome, Settings};
use neuromotor_invdyn::log::{read_csv, validation_rows, ReadOptions, Split};
use neuromotor_invdyn::{
    Coulomb, FeatureSpec, LayerSource, LayerSpec, Model, ResidualSpec, Samples, Stopping, Terms,
    TrainSpec, Tying,
};
use neuromotor_robot::{Chain, UrdfOptions};
use serde::{Deserialize, Serialize};

use crate::args::{FitArgs, PredictArgs};
use crate::output::write_atomic;
use crate::values::{FrictionArg, MethodArg, StopArg};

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

/// What `fit` will do, validated: how to read the log, how to split it, the methods and
/// their settings.
struct FitPlan {
    read: ReadOptions,
    split: Split,
    chain: Option<Chain>,
    methods: Vec<Method>,
    settings: Settings,
}

/// The log, split: the rows that fit, validate (early stopping, hyper-parameters) and score.
struct Parts {
    all: Samples,
    fit: Samples,
    validation: Option<Samples>,
    test: Samples,
}

/// One method's outcome, named.
struct Scored {
    name: &'static str,
    outcome: Outcome,
}

fn plan(a: &FitArgs) -> anyhow::Result<FitPlan> {
    let terms = Terms {
        viscous: a.friction.contains(&FrictionArg::Viscous),
        coulomb: if a.friction.contains(&FrictionArg::Coulomb) { a.coulomb } else { Coulomb::Off },
        armature: !a.no_armature,
    };
    let chain = match &a.urdf {
        Some(path) => {
            let opt = UrdfOptions {
                tip: a.tip.clone(),
                lock: a.lock.clone(),
                drop_branches: a.drop_branches,
            };
            Some(super::load_arm(path, &opt)?)
        }
        None => None,
    };
    let tying: Tying = match a.tying {
        Some(t) => t.into(),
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
    let stopping = match a.stop {
        StopArg::GIndex => Stopping::GeneralizationIndex { patience: a.patience },
        StopArg::HeldOut => Stopping::HeldOut { patience: a.patience },
        StopArg::None => Stopping::Iterations,
    };
    let settings = Settings {
        layer,
        terms,
        residual: ResidualSpec { hidden: a.hidden.clone(), activation: a.activation.into() },
        train: TrainSpec {
            optimizer: a.optimizer.kind(a.lr),
            iterations: a.iterations,
            stopping,
            train_known: !a.freeze_known,
            seed: a.seed,
        },
        features: FeatureSpec {
            features: a.features,
            length_scale: a.length_scale.value(),
            ridge: a.ridge,
            seed: a.seed,
        },
    };
    let read = ReadOptions {
        columns: a.columns.clone().unwrap_or_default(),
        dt: a.dt,
        derivative: a.filter,
        qdd_from_q: a.qdd_from_q,
        group: a.split.column().map(str::to_string),
        need_targets: true,
    };
    let methods = MethodArg::methods(&a.method);
    Ok(FitPlan { read, split: a.split.clone(), chain, methods, settings })
}

/// Reads the log, checks it against the arm, and splits it.
fn load(a: &FitArgs, plan: &FitPlan) -> anyhow::Result<Parts> {
    let log = read_csv(&a.data, &plan.read)?;
    for d in &log.derived {
        eprintln!("derived {d}");
    }
    let s = &log.samples;
    if let Some(c) = &plan.chain {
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
    let (train_rows, test_rows) = plan.split.rows(&log)?;
    let (fit_rows, val_rows) = validation_rows(&train_rows, log.groups.as_deref(), a.validation);
    Ok(Parts {
        fit: s.select(&fit_rows),
        validation: (!val_rows.is_empty()).then(|| s.select(&val_rows)),
        test: s.select(&test_rows),
        all: log.samples,
    })
}

/// Fits and scores every method of the plan.
fn fit_all(a: &FitArgs, plan: &FitPlan, parts: &Parts) -> anyhow::Result<Vec<Scored>> {
    let rigid = plan.chain.is_some();
    plan.methods
        .iter()
        .map(|&m| {
            let name = m.name(rigid);
            let outcome =
                evaluate(m, &plan.settings, &parts.fit, parts.validation.as_ref(), &parts.test)
                    .with_context(|| format!("{name} on {}", a.data.display()))?;
            print_row(name, &outcome);
            Ok(Scored { name, outcome })
        })
        .collect()
}

fn print_header(parts: &Parts) {
    let s = &parts.all;
    println!(
        "{} rows: {} fit, {} validation, {} held out; {} joints, {} outputs",
        s.len(),
        parts.fit.len(),
        parts.validation.as_ref().map_or(0, |v| v.len()),
        parts.test.len(),
        s.dof,
        s.outputs
    );
    println!(
        "{:<16} {:>9} {:>13} {:>10}  nMSE per output (held out)",
        "method", "fit (s)", "predict (µs)", "MSE"
    );
}

fn print_row(name: &str, o: &Outcome) {
    println!(
        "{name:<16} {:>9.3} {:>13.2} {:>10.3e}  {}",
        o.fit_seconds,
        o.predict_micros,
        o.mse,
        o.nmse.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>().join(" ")
    );
}

/// The comparison as CSV, one row per method.
fn comparison_csv(outputs: usize, scored: &[Scored]) -> anyhow::Result<String> {
    let mut table = format!(
        "method,fit_s,predict_us_per_sample,mse,{}\n",
        (1..=outputs).map(|k| format!("nmse_{k}")).collect::<Vec<_>>().join(",")
    );
    for Scored { name, outcome: o } in scored {
        writeln!(
            table,
            "{name},{:?},{:?},{:?},{}",
            o.fit_seconds,
            o.predict_micros,
            o.mse,
            o.nmse.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(",")
        )?;
    }
    Ok(table)
}

/// Saves the model with the lowest summed nMSE, the comparison and the known layer's
/// parameters, each atomically.
fn write_outputs(a: &FitArgs, parts: &Parts, scored: Vec<Scored>) -> anyhow::Result<()> {
    let table = comparison_csv(parts.all.outputs, &scored)?;
    let best = scored
        .into_iter()
        .map(|s| (s.outcome.nmse.iter().sum::<f64>(), s))
        .reduce(|b, c| if c.0 < b.0 { c } else { b })
        .map(|(_, s)| s)
        .context("no method given")?;
    let (method, model) = (best.name.to_string(), best.outcome.model);
    let params = parameter_table(&model);
    let file = ModelFile {
        format: FORMAT.into(),
        version: VERSION,
        dof: parts.all.dof,
        outputs: parts.all.outputs,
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

pub(crate) fn run(a: FitArgs) -> anyhow::Result<()> {
    let plan = plan(&a)?;
    let parts = load(&a, &plan)?;
    print_header(&parts);
    let scored = fit_all(&a, &plan, &parts)?;
    write_outputs(&a, &parts, scored)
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
        columns: a.columns.clone().unwrap_or_default(),
        dt: a.dt,
        derivative: a.filter,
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
