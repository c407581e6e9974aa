//! `neuromotor fit` and `neuromotor predict`: inverse-dynamics models from the user's logs.
//!
//! The work is invdyn's front door ([`neuromotor_invdyn::fit`]): this module turns the options
//! into a [`FitConfig`], prints the comparison as it runs, writes the result set, and — with
//! `--write-urdf` — the identified parameters into a copy of the URDF
//! ([`neuromotor_robot::write_parameters`]).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{bail, Context as _};
use neuromotor_invdyn::compare::{validation_mean, Outcome, Scored};
use neuromotor_invdyn::fit::{companion, fit_methods, FitArm, FitConfig, Fitted, ModelFile, Parts};
use neuromotor_invdyn::log::ReadOptions;
use neuromotor_invdyn::{
    Coulomb, FeatureSpec, GpSpec, LagrangianSpec, LwprSpec, ResidualSpec, Stopping, Terms,
    TrainSpec,
};
use neuromotor_robot::{parse_urdf_with_notes, UrdfOptions};

use super::logs::{read_log, shown};
use crate::args::{FitArgs, PredictArgs};
use crate::output::{write_atomic, write_set};
use crate::values::{FrictionArg, MethodArg, StopArg};

/// The URDF as read once: its text (for the write-back) and the arm loaded from it.
struct Urdf {
    text: String,
    arm: FitArm,
}

fn read_urdf(a: &FitArgs) -> anyhow::Result<Option<Urdf>> {
    let Some(path) = &a.urdf else { return Ok(None) };
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    let file = path.display().to_string();
    let opt = UrdfOptions {
        tip: a.tip.clone(),
        lock: a.lock.clone(),
        drop_branches: a.drop_branches,
        inertia: a.inertia.into(),
    };
    let (chain, notes) = parse_urdf_with_notes(&text, &file, &opt)?;
    for n in &notes {
        eprintln!("{file}: {n}");
    }
    Ok(Some(Urdf { text, arm: FitArm { chain, file } }))
}

/// The options as the library's configuration.
fn config(a: &FitArgs, arm: Option<FitArm>) -> FitConfig {
    let terms = Terms {
        viscous: a.friction.contains(&FrictionArg::Viscous),
        coulomb: if a.friction.contains(&FrictionArg::Coulomb) { a.coulomb } else { Coulomb::Off },
        armature: !a.no_armature,
    };
    let stopping = match a.stop {
        StopArg::GIndex => Stopping::GeneralizationIndex { patience: a.patience },
        StopArg::HeldOut => Stopping::HeldOut { patience: a.patience },
        StopArg::None => Stopping::Iterations,
    };
    FitConfig {
        arm,
        gravity: a.gravity,
        methods: MethodArg::methods(&a.method),
        split: a.split.clone(),
        validation: a.validation,
        folds: a.folds as usize,
        gap: a.gap,
        tying: a.tying.map(Into::into),
        terms,
        prune_zero: a.prune_zero,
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
        lwpr: LwprSpec { seed: a.seed, ..LwprSpec::default() },
        lagrangian: LagrangianSpec { seed: a.seed, ..LagrangianSpec::default() },
        seed: a.seed,
    }
}

/// How the log is read.
fn read_options(a: &FitArgs) -> anyhow::Result<ReadOptions> {
    let group = match (a.split.column(), &a.trajectory) {
        (Some(s), Some(t)) if s != t => bail!(
            "--split trajectory-column:{s} and --trajectory {t} name different trajectory columns"
        ),
        (Some(s), _) => Some(s.to_string()),
        (None, t) => t.clone(),
    };
    Ok(ReadOptions {
        columns: a.columns.clone().unwrap_or_default(),
        dt: a.dt,
        derivative: a.filter,
        qdd_from_q: a.qdd_from_q,
        group,
        time: a.time.clone(),
        need_targets: true,
    })
}

fn print_header(parts: &Parts) {
    let s = &parts.all;
    println!(
        "{} rows: {} train ({} forward-chaining folds, the last fitting {} and validating {}), \
         {} held out; {} joints, {} outputs",
        s.len(),
        parts.train.len(),
        parts.folds.len(),
        parts.fit.len(),
        parts.validation.len(),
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

/// The URDF write-back of `--write-urdf`: the rigid-body method's identified parameters,
/// whatever is saved — the copy and its table of changes.
fn urdf_files(
    a: &FitArgs,
    urdf: &Urdf,
    scored: &[Scored],
) -> anyhow::Result<Vec<(std::path::PathBuf, String)>> {
    let Some(dst) = &a.write_urdf else { return Ok(Vec::new()) };
    let rigid = scored
        .iter()
        .find(|s| s.name == "rigid-body")
        .context("--write-urdf needs the rigid-body method among --method")?;
    let known = rigid.outcome.model.known().context("the rigid-body model has no known layer")?;
    let layer = known.layer().context("the rigid-body model has no known layer")?;
    let phi = known.standard_parameters().context(
        "--write-urdf needs --tying physical or consistent (the weights are then the links' standard parameters)",
    )?;
    let (copy, changes) = neuromotor_robot::write_parameters(
        &urdf.text,
        &urdf.arm.file,
        &urdf.arm.chain,
        &layer.parameter_names(),
        &phi,
    )?;
    let table = neuromotor_robot::parameter_changes_csv(&changes);
    println!("\nidentified parameters written to {} (old → new):", dst.display());
    for line in table.lines().skip(1) {
        println!("  {}", line.replace(',', "  "));
    }
    Ok(vec![(dst.clone(), copy), (companion(dst, "changes.csv"), table)])
}

/// Saves the model of least validation error, the comparison and (for a known layer) its
/// parameters, and the URDF copy, as one set: every file is staged beside its target first,
/// then all are renamed; a parameters file of an earlier run is removed when the new model
/// has no known layer.
fn write_outputs(
    a: &FitArgs,
    read: &ReadOptions,
    urdf: Option<&Urdf>,
    fitted: &Fitted,
) -> anyhow::Result<()> {
    let mut set = fitted.files(&a.out, read)?;
    let (cmp, par) = (companion(&a.out, "comparison.csv"), companion(&a.out, "parameters.csv"));
    let has_params = set.iter().any(|(p, _)| *p == par);
    if let Some(u) = urdf {
        set.extend(urdf_files(a, u, &fitted.scored)?);
    }
    for l in &fitted.choice.losers {
        eprintln!("note: {l} loses to linear regression on validation");
    }
    write_set(&set)?;
    let mut saved = format!("the comparison to {}", cmp.display());
    if has_params {
        saved.push_str(&format!(" and the known layer's parameters to {}", par.display()));
    } else if par.exists() {
        std::fs::remove_file(&par).with_context(|| {
            format!("{}: cannot remove the earlier run's parameters", par.display())
        })?;
    }
    let method = fitted.chosen()?.0;
    let held = fitted.chosen_heldout();
    let why = match a.save {
        Some(_) => "as --save asks".to_string(),
        None => {
            format!("per output, least validation nMSE over {} folds", fitted.parts.folds.len())
        }
    };
    eprintln!(
        "saved the {method} model ({why}; held-out nMSE {}) to {}, {saved}",
        joined(&held),
        a.out.display()
    );
    Ok(())
}

pub(crate) fn run(a: FitArgs) -> anyhow::Result<()> {
    let urdf = read_urdf(&a)?;
    let config = config(&a, urdf.as_ref().map(|u| u.arm.clone()));
    config.settings()?;
    let mut read = read_options(&a)?;
    let arm_joints: Option<Vec<String>> = match &urdf {
        Some(u) => Some(u.arm.chain.joints().iter().map(|j| j.name.clone()).collect()),
        None => (!a.joints.is_empty()).then(|| a.joints.clone()),
    };
    let mut log = read_log(&a.data, &a.topic, arm_joints.as_deref(), &mut read)?;
    let data = shown(&a.data);
    if let Some(r) = &log.roles {
        eprintln!("{}: {r}", data.display());
    }
    if let (Some(u), Some(_)) = (&urdf, &log.joints) {
        let arm: Vec<String> = u.arm.chain.joints().iter().map(|j| j.name.clone()).collect();
        let moved = log
            .in_joint_order(&arm)
            .with_context(|| format!("{} against {}", data.display(), u.arm.file))?;
        if moved {
            eprintln!(
                "{}: the joints taken in {}'s order ({})",
                data.display(),
                u.arm.file,
                arm.join(", ")
            );
        }
    }
    for d in &log.derived {
        eprintln!("derived {d}");
    }
    let parts = Parts::of(&config, &log, &data)?;
    print_header(&parts);
    let scored = fit_methods(&config, &parts, |s| print_row(s.name, &s.outcome))
        .with_context(|| format!("fitting {}", data.display()))?;
    let joints = urdf
        .as_ref()
        .map(|u| u.arm.chain.joints().iter().map(|j| j.name.clone()).collect())
        .or(log.joints.clone());
    let save = match a.save {
        Some(m) => Some(m.method().context("--save names one method, not all")?),
        None => None,
    };
    let fitted = Fitted::new(parts, scored)?.saving(save)?.with_joints(joints);
    write_outputs(&a, &read, urdf.as_ref(), &fitted)
}

pub(crate) fn predict(a: PredictArgs) -> anyhow::Result<()> {
    let f = ModelFile::read(&a.model)?;
    // The reading of the fit, unless the user says otherwise.
    let mut opts = f.read_options().clone();
    if let Some(c) = &a.columns {
        opts.columns = c.clone();
    }
    if a.dt.is_some() {
        opts.dt = a.dt;
    }
    if let Some(d) = a.filter {
        opts.derivative = d;
    }
    let mut log = read_log(
        std::slice::from_ref(&a.data),
        &a.topic,
        f.joints().map(<[String]>::to_vec).as_deref(),
        &mut opts,
    )?;
    let data = a.data.clone();
    for d in &log.derived {
        eprintln!("derived {d}");
    }
    if let (Some(model), Some(_)) = (f.joints(), &log.joints) {
        if log.in_joint_order(model).with_context(|| {
            format!("{} against the model {}", data.display(), a.model.display())
        })? {
            eprintln!(
                "{}: the joints taken in the model's order ({})",
                data.display(),
                model.join(", ")
            );
        }
    }
    if log.samples.dof != f.dof() {
        bail!(
            "{}: the model has {} joints; {} has {}",
            a.model.display(),
            f.dof(),
            data.display(),
            log.samples.dof
        );
    }
    if let Some(w) = f.extrapolation(&log.samples.x) {
        eprintln!("warning: the inputs leave the model's training range: {w}");
    }
    let pred = f.predict(&log.samples.x).with_context(|| a.model.display().to_string())?;
    let mut out = String::new();
    writeln!(
        out,
        "{}",
        (1..=f.outputs()).map(|k| format!("tau{k}_pred")).collect::<Vec<_>>().join(",")
    )?;
    for r in pred.chunks(f.outputs()) {
        writeln!(out, "{}", r.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(","))?;
    }
    write_predictions(a.out.as_deref(), &out)
}

fn write_predictions(out: Option<&Path>, text: &str) -> anyhow::Result<()> {
    match out {
        Some(p) => write_atomic(p, text.as_bytes()),
        None => {
            use std::io::Write;
            std::io::stdout().lock().write_all(text.as_bytes())?;
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    /// The library's default configuration is what `fit` does without options.
    #[test]
    fn fit_without_options_is_the_librarys_default() {
        let cli = crate::args::Cli::parse_from(["neuromotor", "fit", "--data", "x", "--out", "y"]);
        let crate::args::Command::Fit(a) = cli.command else { panic!("not fit") };
        let ours = format!("{:?}", super::config(&a, None));
        let library = format!("{:?}", neuromotor_invdyn::fit::FitConfig::default());
        assert_eq!(ours, library);
    }
}
