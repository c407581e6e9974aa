//! `neuromotor fit` and `neuromotor predict`: inverse-dynamics models from the user's logs.
//!
//! `fit` reads the log, splits it (held-out part; validation part of the training rows),
//! fits every method with every choice made on validation (`compare`), saves the model of
//! least validation error, and writes the comparison. The held-out rows are only scored.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _};
use neuromotor_invdyn::compare::{evaluate, Method, Outcome, Settings};
use neuromotor_invdyn::log::{read_csv, validation_rows, ReadOptions, Split};
use neuromotor_invdyn::{
    Coulomb, Extrapolation, FeatureSpec, GpSpec, LayerSource, LayerSpec, Model, ResidualSpec,
    Samples, Stopping, Terms, TrainSpec, TrainingRange, Tying,
};
use neuromotor_robot::{Chain, UrdfOptions};
use serde::{Deserialize, Serialize};

use crate::args::{FitArgs, PredictArgs};
use crate::output::write_atomic;
use crate::values::{FrictionArg, MethodArg, StopArg};

const FORMAT: &str = "neuromotor-inverse-dynamics";
const VERSION: u32 = 3;

/// What a model file holds: the model, and everything `predict` needs to read a log as
/// `fit` read its own.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    format: String,
    version: u32,
    dof: usize,
    outputs: usize,
    method: String,
    /// How the log was read: column names, derivative filter, dt, trajectory column.
    read: ReadOptions,
    /// The training inputs' range, for extrapolation warnings.
    range: TrainingRange,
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
    /// Where the held-out inputs leave the training inputs.
    extrapolation: Extrapolation,
    range: TrainingRange,
}

/// One method's outcome, named.
struct Scored {
    name: &'static str,
    outcome: Outcome,
}

fn layer_spec(
    a: &FitArgs,
    chain: Option<&Chain>,
    terms: Terms,
) -> anyhow::Result<Option<LayerSpec>> {
    let tying: Tying = match a.tying {
        Some(t) => t.into(),
        None if chain.is_some() => Tying::Base,
        None => Tying::Free,
    };
    if chain.is_none() && tying != Tying::Free {
        bail!("--tying {} ties weights to an arm's parameters and needs --urdf", tying.name());
    }
    Ok(chain.map(|c| LayerSpec {
        source: LayerSource::RigidBody { chain: Box::new(c.clone()), gravity: a.gravity },
        terms,
        tying,
        seed: a.seed,
        prune_zero: a.prune_zero,
    }))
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
    let layer = layer_spec(a, chain.as_ref(), terms)?;
    let stopping = match a.stop {
        StopArg::GIndex => Stopping::GeneralizationIndex { patience: a.patience },
        StopArg::HeldOut => Stopping::HeldOut { patience: a.patience },
        StopArg::None => Stopping::Iterations,
    };
    let settings = Settings {
        layer,
        terms,
        generic_basis: a.basis.basis(),
        residual: ResidualSpec { hidden: a.hidden.clone(), activation: a.activation.into() },
        train: TrainSpec {
            optimizer: a.optimizer.kind(a.lr),
            iterations: a.iterations,
            stopping,
            train_known: a.train_known,
            seed: a.seed,
        },
        features: FeatureSpec {
            features: a.features,
            length_scale: a.length_scale.value(),
            ridge: a.ridge,
            seed: a.seed,
        },
        gp: GpSpec {
            max_exact: a.gp_exact,
            inducing: a.gp_inducing,
            optimize_rows: a.gp_optimize_rows,
            iterations: a.gp_iterations,
            seed: a.seed,
        },
    };
    let group = match (a.split.column(), &a.trajectory) {
        (Some(s), Some(t)) if s != t => bail!(
            "--split trajectory-column:{s} and --trajectory {t} name different trajectory columns"
        ),
        (Some(s), _) => Some(s.to_string()),
        (None, t) => t.clone(),
    };
    let read = ReadOptions {
        columns: a.columns.clone().unwrap_or_default(),
        dt: a.dt,
        derivative: a.filter,
        qdd_from_q: a.qdd_from_q,
        group,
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
    if val_rows.is_empty() {
        bail!(
            "{}: the training part ({} rows) leaves no validation rows; every choice of fit is \
             made on them (more rows, or a larger --validation)",
            a.data.display(),
            train_rows.len()
        );
    }
    let train = s.select(&train_rows);
    let test = s.select(&test_rows);
    let range = TrainingRange::of(&train)?;
    Ok(Parts {
        fit: s.select(&fit_rows),
        validation: Some(s.select(&val_rows)),
        extrapolation: range.check(&test.x),
        test,
        range,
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
    if parts.extrapolation.any() {
        println!(
            "warning: held-out inputs leave the training range: {}",
            parts.extrapolation.describe(s.dof)
        );
    }
    println!(
        "{:<16} {:>9} {:>13} {:>10} {:>10}  nMSE per output (validation | held out)",
        "method", "fit (s)", "predict (µs)", "val nMSE", "held nMSE"
    );
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn validation_mean(o: &Outcome) -> f64 {
    o.validation.as_deref().map_or(f64::INFINITY, mean)
}

fn joined(v: &[f64]) -> String {
    v.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>().join(" ")
}

fn print_row(name: &str, o: &Outcome) {
    println!(
        "{name:<16} {:>9.3} {:>13.2} {:>10.4} {:>10.4}  {} | {}   [{}]",
        o.fit_seconds,
        o.predict_micros,
        validation_mean(o),
        mean(&o.nmse),
        o.validation.as_deref().map_or("-".into(), joined),
        joined(&o.nmse),
        o.choices
    );
}

/// The method of least mean validation nMSE (the first of equals), and the names of the
/// methods that lose to linear regression on validation.
fn choose(scored: &[Scored]) -> anyhow::Result<(usize, Vec<&'static str>)> {
    let best = (0..scored.len())
        .min_by(|&a, &b| {
            validation_mean(&scored[a].outcome).total_cmp(&validation_mean(&scored[b].outcome))
        })
        .context("no method given")?;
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
    Ok((best, losers))
}

/// The comparison as CSV, one row per method.
fn comparison_csv(
    parts: &Parts,
    scored: &[Scored],
    best: usize,
    losers: &[&str],
) -> anyhow::Result<String> {
    let outputs = parts.all.outputs;
    let per = |p: &str| (1..=outputs).map(|k| format!("{p}_{k}")).collect::<Vec<_>>().join(",");
    let mut table = format!(
        "method,saved,loses_to_linear_on_validation,fit_s,predict_us_per_sample,mse,{},{},\
         heldout_outside_range_share,heldout_beyond_distance_share,choices\n",
        per("validation_nmse"),
        per("nmse")
    );
    let e = &parts.extrapolation;
    for (i, Scored { name, outcome: o }) in scored.iter().enumerate() {
        let val = match &o.validation {
            Some(v) => v.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(","),
            None => vec![""; outputs].join(","),
        };
        writeln!(
            table,
            "{name},{},{},{:?},{:?},{:?},{val},{},{:?},{:?},\"{}\"",
            i == best,
            losers.contains(name),
            o.fit_seconds,
            o.predict_micros,
            o.mse,
            o.nmse.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(","),
            e.outside_share(),
            e.beyond_share(),
            o.choices.replace('"', "'")
        )?;
    }
    Ok(table)
}

/// The files of one result set.
fn result_paths(out: &Path) -> (PathBuf, PathBuf) {
    (out.with_extension("comparison.csv"), out.with_extension("parameters.csv"))
}

/// Saves the model of least validation error, the comparison and (for a known layer) its
/// parameters, as one set: every file is written to a temporary beside its target first,
/// then all are renamed; a parameters file of an earlier run is removed when the new model
/// has no known layer.
fn write_outputs(
    a: &FitArgs,
    plan: &FitPlan,
    parts: &Parts,
    scored: Vec<Scored>,
) -> anyhow::Result<()> {
    let (best, losers) = choose(&scored)?;
    // The URDF write-back: the rigid-body method's identified parameters, whatever is saved.
    let mut urdf_set = Vec::new();
    if let (Some(dst), Some(src), Some(chain)) = (&a.write_urdf, &a.urdf, &plan.chain) {
        let rigid = scored
            .iter()
            .find(|s| s.name == "rigid-body")
            .context("--write-urdf needs the rigid-body method among --method")?;
        let known =
            rigid.outcome.model.known().context("the rigid-body model has no known layer")?;
        let layer = known.layer().context("the rigid-body model has no known layer")?;
        let phi = known.standard_parameters().context(
            "--write-urdf needs --tying physical or consistent (the weights are then the links' standard parameters)",
        )?;
        let text = std::fs::read_to_string(src)
            .with_context(|| format!("{}: cannot read", src.display()))?;
        let (copy, changes) = super::urdf_write::write_back(
            &text,
            &src.display().to_string(),
            chain,
            &layer.parameter_names(),
            &phi,
        )?;
        let table = super::urdf_write::table(&changes);
        println!("\nidentified parameters written to {} (old → new):", dst.display());
        for line in table.lines().skip(1) {
            println!("  {}", line.replace(',', "  "));
        }
        urdf_set.push((dst.clone(), copy));
        urdf_set.push((dst.with_extension("changes.csv"), table));
    }
    for l in &losers {
        eprintln!("note: {l} loses to linear regression on validation");
    }
    let table = comparison_csv(parts, &scored, best, &losers)?;
    let chosen = scored.into_iter().nth(best).expect("index of a method");
    let (method, model) = (chosen.name.to_string(), chosen.outcome.model);
    let params = parameter_table(&model);
    let file = ModelFile {
        format: FORMAT.into(),
        version: VERSION,
        dof: parts.all.dof,
        outputs: parts.all.outputs,
        method: method.clone(),
        read: ReadOptions { need_targets: false, ..plan.read.clone() },
        range: parts.range.clone(),
        model,
    };
    let (cmp, par) = result_paths(&a.out);
    let mut set = vec![(a.out.clone(), serde_json::to_string(&file)?), (cmp.clone(), table)];
    let has_params = params.is_some();
    if let Some(t) = params {
        set.push((par.clone(), t));
    }
    set.extend(urdf_set);
    crate::output::write_set(&set)?;
    let mut saved = format!("the comparison to {}", cmp.display());
    if has_params {
        saved.push_str(&format!(" and the known layer's parameters to {}", par.display()));
    } else if par.exists() {
        std::fs::remove_file(&par).with_context(|| {
            format!("{}: cannot remove the earlier run's parameters", par.display())
        })?;
    }
    eprintln!("saved the {method} model (least validation nMSE) to {}, {saved}", a.out.display());
    Ok(())
}

pub(crate) fn run(a: FitArgs) -> anyhow::Result<()> {
    let plan = plan(&a)?;
    let parts = load(&a, &plan)?;
    print_header(&parts);
    let scored = fit_all(&a, &plan, &parts)?;
    write_outputs(&a, &plan, &parts, scored)
}

/// `name,value,model` rows of the known layer's parameters (with the URDF's own values).
fn parameter_table(model: &Model) -> Option<String> {
    let m = model.known()?;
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

/// Reads and checks a model file: its kind, version and every size field.
/// A model file as the library's [`crate::FittedModel`] holds it.
#[derive(Debug)]
pub(crate) struct ModelFileHandle(ModelFile);

impl ModelFileHandle {
    pub(crate) fn read(path: &Path) -> anyhow::Result<Self> {
        read_model(path).map(ModelFileHandle)
    }
    pub(crate) fn dof(&self) -> usize {
        self.0.dof
    }
    pub(crate) fn outputs(&self) -> usize {
        self.0.outputs
    }
    pub(crate) fn method(&self) -> &str {
        &self.0.method
    }
    pub(crate) fn predict(&self, x: &[f64]) -> anyhow::Result<Vec<f64>> {
        let row = 3 * self.0.dof;
        if x.len() % row != 0 {
            bail!(
                "inputs: {} values is not a whole number of rows of {row} (q, q̇, q̈ of {} joints)",
                x.len(),
                self.0.dof
            );
        }
        let pred = self.0.model.predict(x)?;
        if pred.len() != x.len() / row * self.0.outputs || pred.iter().any(|v| !v.is_finite()) {
            bail!("the model gave a non-finite or misshapen prediction");
        }
        Ok(pred)
    }
    pub(crate) fn extrapolation(&self, x: &[f64]) -> Option<String> {
        let e = self.0.range.check(x);
        e.any().then(|| e.describe(self.0.dof))
    }
}

fn read_model(path: &Path) -> anyhow::Result<ModelFile> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    model_of(&text, path)
}

/// [`read_model`] of text already read; `path` names it in errors.
pub(crate) fn parse_model(text: &str, path: &Path) -> anyhow::Result<()> {
    model_of(text, path).map(|_| ())
}

fn model_of(text: &str, path: &Path) -> anyhow::Result<ModelFile> {
    let head: serde_json::Value =
        serde_json::from_str(text).with_context(|| format!("{}: not JSON", path.display()))?;
    let (format, version) = (
        head.get("format").and_then(|v| v.as_str()).unwrap_or(""),
        head.get("version").and_then(|v| v.as_u64()).unwrap_or(0),
    );
    if format != FORMAT {
        bail!(
            "{}: this is not a model file of `neuromotor fit` (its format is '{format}')",
            path.display()
        );
    }
    if version != u64::from(VERSION) {
        bail!(
            "{}: model file version {version}; this build reads version {VERSION} (fit the log again)",
            path.display()
        );
    }
    let f: ModelFile = serde_json::from_value(head)
        .with_context(|| format!("{}: not a valid model file", path.display()))?;
    let bad = |what: String| anyhow::anyhow!("{}: {what}", path.display());
    if f.dof == 0 || f.outputs == 0 {
        return Err(bad(format!("dof {} and outputs {} must both be ≥ 1", f.dof, f.outputs)));
    }
    if f.model.dof() != f.dof || f.model.outputs() != f.outputs {
        return Err(bad(format!(
            "the file says {} joints and {} outputs, its model has {} and {}",
            f.dof,
            f.outputs,
            f.model.dof(),
            f.model.outputs()
        )));
    }
    f.range.validate().map_err(|e| bad(e.to_string()))?;
    if f.range.dof() != f.dof {
        return Err(bad(format!(
            "the training range is for {} joints, not {}",
            f.range.dof(),
            f.dof
        )));
    }
    Ok(f)
}

pub(crate) fn predict(a: PredictArgs) -> anyhow::Result<()> {
    let f = read_model(&a.model)?;
    // The reading of the fit, unless the user says otherwise.
    let mut opts = ReadOptions { need_targets: false, ..f.read.clone() };
    if let Some(c) = &a.columns {
        opts.columns = c.clone();
    }
    if a.dt.is_some() {
        opts.dt = a.dt;
    }
    if let Some(d) = a.filter {
        opts.derivative = d;
    }
    let log = read_csv(&a.data, &opts)?;
    for d in &log.derived {
        eprintln!("derived {d}");
    }
    if log.samples.dof != f.dof {
        bail!(
            "{}: the model has {} joints; {} has {}",
            a.model.display(),
            f.dof,
            a.data.display(),
            log.samples.dof
        );
    }
    let e = f.range.check(&log.samples.x);
    if e.any() {
        eprintln!("warning: the inputs leave the model's training range: {}", e.describe(f.dof));
    }
    let pred = f.model.predict(&log.samples.x)?;
    if pred.len() != log.samples.len() * f.outputs || pred.iter().any(|v| !v.is_finite()) {
        bail!("{}: the model gave a non-finite or misshapen prediction", a.model.display());
    }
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

/// `model` in a model file as `fit` writes it (default reading, a training range over
/// smooth made-up inputs): the seeds of the model-file fuzz target and its tests.
pub(crate) fn model_file_text(model: Model) -> Option<String> {
    let (dof, outputs) = (model.dof(), model.outputs());
    let x: Vec<f64> = (0..20 * 3 * dof).map(|i| (i as f64 * 0.37).sin()).collect();
    let range = TrainingRange::of(&Samples { dof, outputs, x, y: vec![0.0; 20 * outputs] }).ok()?;
    let f = ModelFile {
        format: FORMAT.into(),
        version: VERSION,
        dof,
        outputs,
        method: "seed".into(),
        read: ReadOptions::default(),
        range,
        model,
    };
    serde_json::to_string(&f).ok()
}

#[cfg(test)]
mod tests {
    //! `read_model` under arbitrary bytes and mutated real model files (the CLI's side of the
    //! fuzzing; the library's parsers are fuzzed through `neuromotor-fuzzkit`).
    use proptest::prelude::*;

    use super::read_model;

    /// A model file of each kind `neuromotor-fuzzkit` writes a seed model of.
    fn files() -> Vec<String> {
        let seeds = neuromotor_fuzzkit::seeds();
        let models = &seeds.iter().find(|(t, _)| t.name == "model").unwrap().1;
        let f: Vec<String> = models
            .iter()
            .filter_map(|m| super::model_file_text(serde_json::from_slice(m).unwrap()))
            .collect();
        assert!(f.len() >= 6, "a model file of every kind");
        f
    }

    #[test]
    fn real_model_files_read_back() {
        let dir = tempfile::tempdir().unwrap();
        for (k, text) in files().iter().enumerate() {
            let p = dir.path().join(format!("{k}.json"));
            std::fs::write(&p, text).unwrap();
            read_model(&p).unwrap();
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

        #[test]
        fn mutated_model_files_are_errors_or_models(
            pick in any::<prop::sample::Index>(),
            edits in proptest::collection::vec((0.0..1.0f64, any::<u8>()), 1..8),
            junk in proptest::collection::vec(any::<u8>(), 0..256),
        ) {
            let dir = tempfile::tempdir().unwrap();
            let all = files();
            let mut bytes = pick.get(&all).clone().into_bytes();
            for (at, b) in edits {
                let i = ((at * bytes.len() as f64) as usize).min(bytes.len() - 1);
                bytes[i] = b;
            }
            for (k, input) in [bytes, junk].iter().enumerate() {
                let p = dir.path().join(format!("{k}.json"));
                std::fs::write(&p, input).unwrap();
                let _ = read_model(&p);
            }
        }
    }
}
