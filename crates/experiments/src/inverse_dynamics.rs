//! `inverse-dynamics`: the preorganized layer generalised — built automatically from the
//! Tsuji–Ito arm's model and compared with the paper's hand-built one; the weight tyings and
//! joint training on our simulation of the paper's arm; and the methods on data nobody here
//! generated (the DeLaN characters, shipped in `data/`, and the iCub arm, read from
//! `../shared/data` when present).

use std::path::Path;

use nalgebra::DMatrix;
use neuromotor_invdyn::compare::{evaluate_folds, Fold, Method, Settings};
use neuromotor_invdyn::log::{forward_folds, read_csv, ReadOptions, Split};
use neuromotor_invdyn::{
    is_physically_consistent, Coulomb, FeatureSpec, GpSpec, KnownLayer, LagrangianSpec,
    LayerSource, LayerSpec, LwprSpec, OptimizerKind, Preorganized, ResidualSpec, Samples, Stopping,
    Terms, TrainSpec, TrainingRange, Tying,
};
use neuromotor_nn::Activation;
use neuromotor_robot::models;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::context::{Context, Outcome, Scale};
use crate::report::{Block, Cell, Report, Section, Table};
use crate::tsuji_ito::{arm_data, true_weights, unit_values, ArmData, UNITS};
use crate::{ExperimentError, Result};

mod closed_loop;
pub use closed_loop::{closed_loop, ClosedLoop, LoopRun};

/// Registry name.
pub const NAME: &str = "inverse-dynamics";
/// Registry title.
pub const TITLE: &str =
    "Preorganized layers from any arm's model; tyings, joint training; DeLaN and iCub data";

/// DeLaN's published torque MSE on the character data.
pub const DELAN_MSE: f64 = 4.327e-4;
/// The iCub reference range of nMSE (incremental sparse-spectrum GP, predict then update).
pub const ICUB_REFERENCE: (f64, f64) = (0.020, 0.034);

/// One unit of the automatic layer for the Tsuji–Ito arm.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AutoUnit {
    /// Output (1 or 2).
    pub joint: usize,
    /// The layer's own name (`tauJ:MONOMIAL:BASE-COLUMN`).
    pub name: String,
    /// The hand-built unit it equals up to a constant factor, if any.
    pub hand_built: Option<String>,
    /// That factor `c` (unit = c × hand-built unit).
    pub factor: f64,
    /// Its weight implied by the arm's model, in the paper's units (× factor).
    pub model_weight: f64,
    /// Least squares on the paper's noisy training set, in the paper's units.
    pub fitted_weight: f64,
    /// The paper's p1, p2, p3 combination for the hand-built unit.
    pub paper_weight: Option<f64>,
}

/// Rank of (automatic units, hand-built units, both), per joint.
pub type SpanRanks = Vec<(usize, usize, usize)>;
/// What [`automatic_layer`] returns: units, span ranks, unit count without pruning.
pub type AutomaticLayer = (Vec<AutoUnit>, SpanRanks, usize);
/// Rows (fit, validation, held out) and the methods' results on one data set.
pub type DataSetRuns = ((usize, usize, usize), Vec<DataRun>);

/// One method on our simulation of the paper's arm.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TyingRun {
    /// What was fitted.
    pub label: String,
    /// Trainable parameters of the known layer.
    pub parameters: usize,
    /// Mean normalized error (Eq. 12) over the nine held-out sets.
    pub held_out_error: f64,
    /// Whether every link's identified parameters are physically consistent (physical tyings).
    pub consistent: Option<bool>,
}

/// One method on one data set.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DataRun {
    /// Method name.
    pub method: String,
    /// Validation nMSE per output: the mean over the forward-chaining folds (each fold's
    /// model fitted on the rows before its block).
    pub validation: Option<Vec<f64>>,
    /// Each fold's validation nMSE per output, earliest fold first.
    #[serde(default)]
    pub folds: Vec<Vec<f64>>,
    /// What was chosen on validation.
    pub choices: String,
    /// Held-out MSE (all outputs).
    pub mse: f64,
    /// Held-out nMSE per output.
    pub nmse: Vec<f64>,
    /// Fitting time, s.
    pub fit_seconds: f64,
    /// Prediction time per held-out row, µs.
    pub predict_micros: f64,
}

/// A part of the experiment that reads a data set the project does not ship. Serialised as
/// `{"Ok": …}` or `{"Err": "why"}`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Availability<T> {
    /// It ran.
    #[serde(rename = "Ok")]
    Ran(T),
    /// The data were not found or not readable: why (for the report).
    #[serde(rename = "Err")]
    Skipped(String),
}

/// Everything the experiment measured.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct InverseDynamicsResults {
    /// The automatic layer's units.
    pub units: Vec<AutoUnit>,
    /// Rank of (automatic units, hand-built units, both) per joint on random states.
    pub span_ranks: SpanRanks,
    /// Units of the layer without the on-axis assumption.
    pub unpruned_units: usize,
    /// Tyings and joint training on our simulation of the paper's arm.
    pub tyings: Vec<TyingRun>,
    /// DeLaN characters: rows (train, validation, held out) and the methods.
    pub delan: Option<DataSetRuns>,
    /// iCub: the methods (offline, then on-line), or why not run.
    pub icub: Availability<Vec<DataRun>>,
    /// A simulated 7-joint arm whose held-out block reaches postures the training part did
    /// not: rows, the held-out rows' extrapolation, and the methods.
    pub seven_dof: SevenDofRuns,
    /// Fitted models as feedforward on the 7-joint arm, beside PD and computed torque.
    pub closed_loop: ClosedLoop,
}

/// The simulated 7-joint arm's runs.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SevenDofRuns {
    /// Rows (fit, validation, held out).
    pub rows: (usize, usize, usize),
    /// Share of held-out rows outside the training range of an input.
    pub outside_share: f64,
    /// Share of held-out rows farther from the training mean than any training row.
    pub beyond_share: f64,
    /// The methods (generic layer; the rigid-body rows use the arm's model).
    pub runs: Vec<DataRun>,
}

fn samples_of(sets: &[&ArmData]) -> Samples {
    let mut s = Samples { dof: 2, outputs: 2, x: vec![], y: vec![] };
    for d in sets {
        s.x.extend_from_slice(&d.inputs);
        s.y.extend_from_slice(&d.targets);
    }
    s
}

fn tsuji_layer(terms: Terms, tying: Tying, prune_zero: bool) -> Result<KnownLayer> {
    let arm = models::tsuji_ito();
    Ok(KnownLayer::new(LayerSpec {
        source: LayerSource::RigidBody {
            chain: Box::new(arm.chain.clone()),
            gravity: [arm.gravity.x, arm.gravity.y, arm.gravity.z],
        },
        terms,
        tying,
        seed: 1,
        prune_zero,
    })?)
}

/// Eq. 12, `Σ‖t − y‖² / Σ‖t‖²`.
fn normalized_error(y: &[f64], pred: &[f64]) -> f64 {
    let num: f64 = y.iter().zip(pred).map(|(a, b)| (a - b).powi(2)).sum();
    num / y.iter().map(|v| v * v).sum::<f64>()
}

/// The hand-built unit a design column equals: its values at `states` against those of the
/// seven units of Fig. 4, by least squares; `Some((index, factor))` when one unit explains it.
fn match_unit(values: &[f64], states: &[[f64; 6]]) -> Option<(usize, f64)> {
    let unit = |k: usize, x: &[f64; 6]| unit_values(x)[k];
    let norm: f64 = values.iter().map(|v| v * v).sum::<f64>().sqrt();
    (0..7).find_map(|k| {
        let u: Vec<f64> = states.iter().map(|x| unit(k, x)).collect();
        let uu: f64 = u.iter().map(|v| v * v).sum();
        let c = values.iter().zip(&u).map(|(a, b)| a * b).sum::<f64>() / uu;
        let r: f64 = values.iter().zip(&u).map(|(a, b)| (a - c * b).powi(2)).sum::<f64>().sqrt();
        (r < 1e-9 * norm).then_some((k, c))
    })
}

fn rank(m: &DMatrix<f64>) -> usize {
    let sv = m.clone().svd(false, false).singular_values;
    let max = sv.max();
    sv.iter().filter(|&&s| s > 1e-9 * max).count()
}

/// The automatic layer of the Tsuji–Ito arm beside the hand-built one: its units, the span
/// check's ranks per joint, and the unit count without the on-axis assumption.
pub fn automatic_layer(teach: &ArmData) -> Result<AutomaticLayer> {
    let layer = tsuji_layer(Terms::NONE, Tying::Free, true)?;
    let names = layer.names();
    // Random states to identify each unit's function.
    let mut states = Vec::new();
    for k in 0..60 {
        let t = k as f64;
        states.push([
            (1.7 * t).sin() * 2.0,
            (0.9 * t + 0.3).cos() * 2.5,
            (2.3 * t).sin() * 2.0,
            (1.1 * t + 1.0).cos() * 2.0,
            (0.7 * t + 2.0).sin() * 3.0,
            (1.9 * t).cos() * 3.0,
        ]);
    }
    let mut lw = layer.workspace();
    let mut d = vec![0.0; layer.design_len()];
    let mut cols = vec![vec![0.0; states.len()]; layer.width()];
    for (r, x) in states.iter().enumerate() {
        layer.design(&mut lw, x, &mut d);
        for (u, col) in cols.iter_mut().enumerate() {
            col[r] = d[u];
        }
    }
    let model = layer.nominal_weights().expect("rigid body");
    let fitted = layer.least_squares(&samples_of(&[teach]))?;
    let tw = true_weights();
    let units = names
        .iter()
        .enumerate()
        .map(|(u, name)| {
            let joint = if name.starts_with("tau1:") { 1 } else { 2 };
            let m = match_unit(&cols[u], &states);
            let factor = m.map_or(1.0, |(_, c)| c);
            AutoUnit {
                joint,
                name: name.clone(),
                hand_built: m.map(|(k, _)| UNITS[k].to_string()),
                factor,
                model_weight: model[u] * factor,
                fitted_weight: fitted[u] * factor,
                paper_weight: m.and_then(|(k, _)| tw[joint - 1][k]),
            }
        })
        .collect();
    // The span check on the random states.
    let mut ranks = Vec::new();
    for j in 0..2 {
        let us: Vec<usize> =
            (0..names.len()).filter(|&u| names[u].starts_with(&format!("tau{}:", j + 1))).collect();
        let hand: Vec<usize> = (0..7).filter(|&k| tw[j][k].is_some()).collect();
        let n = states.len();
        let mut both = DMatrix::zeros(n, us.len() + hand.len());
        for (r, x) in states.iter().enumerate() {
            for (c, &u) in us.iter().enumerate() {
                both[(r, c)] = cols[u][r];
            }
            for (c, &k) in hand.iter().enumerate() {
                both[(r, us.len() + c)] = unit_values(x)[k];
            }
        }
        let a = both.columns(0, us.len()).into_owned();
        let h = both.columns(us.len(), hand.len()).into_owned();
        ranks.push((rank(&a), rank(&h), rank(&both)));
    }
    let unpruned = tsuji_layer(Terms::NONE, Tying::Free, false)?.width();
    Ok((units, ranks, unpruned))
}

/// The rows of the tyings table.
const TYINGS: usize = 10;

/// The tyings and joint training on the tsuji-arm experiment's data.
// Over 80 lines: a table of fits; each row's settings and its fit read together.
pub fn tyings(ctx: &Context<'_>) -> Result<Vec<TyingRun>> {
    let s = ctx.seed;
    // The tsuji-arm experiment's sets: one to teach, one to validate, nine held out.
    let teach = arm_data(s * 1000 + 1);
    let val = arm_data(s * 1000 + 2);
    let held: Vec<ArmData> = (0..9).map(|k| arm_data(s * 1000 + 10 + k)).collect();
    let (train, validation) = (samples_of(&[&teach]), samples_of(&[&val]));
    let friction = Terms { coulomb: Coulomb::Tanh { smoothing: 0.01 }, ..Terms::default() };
    let spec = TrainSpec {
        optimizer: OptimizerKind::Adam { lr: 3e-3 },
        iterations: ctx.scale.pick(2000, 30),
        stopping: Stopping::GeneralizationIndex { patience: 300 },
        train_known: true,
        seed: s,
    };
    let residual = ResidualSpec { hidden: vec![7, 7], activation: Activation::Sigmoid };
    let lm = TrainSpec {
        optimizer: OptimizerKind::LevenbergMarquardt { lambda: 1e-3 },
        iterations: ctx.scale.pick(200, 5),
        stopping: Stopping::GeneralizationIndex { patience: 30 },
        ..spec.clone()
    };
    let dbd = TrainSpec { optimizer: OptimizerKind::DELTA_BAR_DELTA, ..spec.clone() };
    let cases: [(&str, Option<KnownLayer>, bool, &TrainSpec); TYINGS] = [
        (
            "free (Fig. 4 units), rigid body only",
            Some(tsuji_layer(Terms::NONE, Tying::Free, true)?),
            false,
            &spec,
        ),
        (
            "base, rigid body only",
            Some(tsuji_layer(Terms::NONE, Tying::Base, false)?),
            false,
            &spec,
        ),
        (
            "base + friction and armature columns",
            Some(tsuji_layer(friction, Tying::Base, false)?),
            false,
            &spec,
        ),
        (
            "physical + friction and armature",
            Some(tsuji_layer(friction, Tying::Physical, false)?),
            false,
            &spec,
        ),
        (
            "consistent + friction and armature",
            Some(tsuji_layer(friction, Tying::Consistent, false)?),
            false,
            &spec,
        ),
        (
            "preorganized: free units + 7×2 sigmoid residual, G(k) stop",
            Some(tsuji_layer(Terms::NONE, Tying::Free, true)?),
            true,
            &spec,
        ),
        (
            "preorganized: base + 7×2 sigmoid residual, G(k) stop",
            Some(tsuji_layer(Terms::NONE, Tying::Base, false)?),
            true,
            &spec,
        ),
        (
            "preorganized: base + 7×2 sigmoid residual, delta-bar-delta, G(k) stop",
            Some(tsuji_layer(Terms::NONE, Tying::Base, false)?),
            true,
            &dbd,
        ),
        (
            "preorganized: consistent + friction + 7×2 residual, Levenberg–Marquardt, G(k) stop",
            Some(tsuji_layer(friction, Tying::Consistent, false)?),
            true,
            &lm,
        ),
        ("sigmoid network alone (7×2), G(k) stop", None, true, &spec),
    ];
    // The fits are independent and seeded: in parallel, in order.
    cases
        .into_par_iter()
        .map(|(label, layer, net, spec)| {
            let parameters = layer.as_ref().map_or(0, |l| l.n_params());
            let m = Preorganized::fit(
                layer,
                net.then_some(&residual),
                &train,
                Some(&validation),
                spec,
            )?;
            let mut e = 0.0;
            for h in &held {
                let p = m.predict(&h.inputs)?;
                e += normalized_error(&h.targets, &p) / held.len() as f64;
            }
            let consistent = m.standard_parameters().map(|phi| {
                (0..2).all(|l| is_physically_consistent(&phi[10 * l..10 * l + 10], 1e-9))
            });
            ctx.progress.advance(1);
            Ok(TyingRun { label: label.into(), parameters, held_out_error: e, consistent })
        })
        .collect()
}

/// The settings of `neuromotor fit` with its defaults (so that the command gives the report's
/// numbers).
pub fn settings(seed: u64, features: usize) -> Settings {
    Settings {
        layer: None,
        terms: Terms { coulomb: Coulomb::Tanh { smoothing: 0.01 }, ..Terms::default() },
        generic_basis: None,
        residual: ResidualSpec { hidden: vec![32, 32], activation: Activation::Tanh },
        train: TrainSpec {
            optimizer: OptimizerKind::Adam { lr: 3e-3 },
            iterations: 3000,
            stopping: Stopping::HeldOut { patience: 500 },
            train_known: false,
            seed,
        },
        features: FeatureSpec { features, length_scale: 0.0, ridge: 1e-3, seed },
        gp: GpSpec { seed, ..GpSpec::default() },
        lwpr: LwprSpec { seed, ..LwprSpec::default() },
        lagrangian: LagrangianSpec { seed, ..LagrangianSpec::default() },
    }
}

/// `s` cut short at [`Scale::Smoke`]: 30 network iterations, 5 L-BFGS iterations of the GPs
/// on at most 100 rows, 50 random features.
fn scaled(mut s: Settings, scale: Scale) -> Settings {
    if scale == Scale::Smoke {
        s.train.iterations = 30;
        s.gp.iterations = 5;
        s.gp.optimize_rows = s.gp.optimize_rows.min(100);
        s.features.features = 50;
    }
    s
}

/// Every method of `fit --method all` (the baselines first).
pub const FIT_METHODS: [Method; 9] = Method::FIT_ALL;

/// `fit`'s defaults for the forward-chaining folds: the last 30 % of the training rows (or
/// trajectories) in 3 blocks, a gap of 1 % of the training rows between a fold's fitting rows
/// and its block (none between whole trajectories).
pub const FOLDS: (f64, usize, f64) = (0.3, 3, 0.01);

/// Training rows, their trajectories if any, and the held-out rows.
type Parts<'a> = (&'a Samples, Option<&'a [String]>, &'a Samples);

fn run_methods(
    methods: &[Method],
    settings: &Settings,
    parts: Parts<'_>,
    ctx: &Context<'_>,
) -> Result<Vec<DataRun>> {
    let (train, groups, test) = parts;
    let rows: Vec<usize> = (0..train.len()).collect();
    let gap = if groups.is_some() { 0 } else { (FOLDS.2 * train.len() as f64).round() as usize };
    let split = forward_folds(&rows, groups, FOLDS.0, FOLDS.1, gap);
    let samples: Vec<(Samples, Samples)> =
        split.iter().map(|(f, v)| (train.select(f), train.select(v))).collect();
    let folds: Vec<Fold<'_>> =
        samples.iter().map(|(fit, validation)| Fold { fit, validation }).collect();
    let rigid = settings.layer.is_some();
    // Each method's fit is seeded and its own: in parallel, in order.
    methods
        .par_iter()
        .with_max_len(1)
        .map(|&m| {
            let o = evaluate_folds(m, settings, &folds, train, test)?;
            ctx.progress.advance(1);
            Ok(DataRun {
                method: m.name(rigid).into(),
                validation: o.validation,
                folds: o.folds,
                choices: o.choices,
                mse: o.mse,
                nmse: o.nmse,
                fit_seconds: o.fit_seconds,
                predict_micros: o.predict_micros,
            })
        })
        .collect()
}

/// Rows of `train` in the folds' validation blocks.
fn validation_share(train: &Samples, groups: Option<&[String]>) -> usize {
    let rows: Vec<usize> = (0..train.len()).collect();
    forward_folds(&rows, groups, FOLDS.0, FOLDS.1, 0).iter().map(|(_, v)| v.len()).sum()
}

/// The file name of the project's copy of the DeLaN character data (in `data/`).
pub const DELAN_FILE: &str = "delan-character-2link.csv";

/// The folder of the iCub logs in a data folder.
pub const ICUB_DIR: &str = "icub-arm-dynamics";

/// The methods on the DeLaN characters (`None` when no data folder of the context holds the
/// project's copy).
pub fn delan(ctx: &Context<'_>, methods: &[Method]) -> Result<Option<DataSetRuns>> {
    let Some(path) = ctx.find_data(DELAN_FILE) else {
        return Ok(None);
    };
    let opts = ReadOptions { group: Some("trajectory".into()), ..ReadOptions::default() };
    let log = read_csv(&path, &opts)?;
    let split = Split::Trajectories { column: "trajectory".into(), held_out: 0.3 };
    let (train, test) = split.rows(&log)?;
    let s = &log.samples;
    let (tr, t) = (s.select(&train), s.select(&test));
    let groups: Option<Vec<String>> =
        log.groups.as_ref().map(|g| train.iter().map(|&r| g[r].clone()).collect());
    let runs = run_methods(
        methods,
        &scaled(settings(ctx.seed, 500), ctx.scale),
        (&tr, groups.as_deref(), &t),
        ctx,
    )?;
    let val = validation_share(&tr, groups.as_deref());
    Ok(Some(((tr.len() - val, val, t.len()), runs)))
}

/// Reads the iCub files (whitespace-separated, degrees) into samples (radians).
///
/// # Errors
/// A missing file, or a line that is not 18 finite numbers (naming file and line).
pub fn read_icub(path: &Path) -> Result<Samples> {
    let bad = |line: usize, message: String| ExperimentError::Data {
        file: path.to_path_buf(),
        line,
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(0, e.to_string()))?;
    let mut s = Samples { dof: 4, outputs: 6, x: vec![], y: vec![] };
    for (i, line) in text.lines().enumerate() {
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|c| c.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| bad(i + 1, e.to_string()))?;
        if v.is_empty() {
            continue;
        }
        if v.len() != 18 || v.iter().any(|x| !x.is_finite()) {
            return Err(bad(i + 1, "expected 18 finite numbers".into()));
        }
        s.x.extend(v[..12].iter().map(|d| d.to_radians()));
        s.y.extend_from_slice(&v[12..]);
    }
    Ok(s)
}

fn icub(ctx: &Context<'_>) -> Result<Availability<Vec<DataRun>>> {
    let Some(dir) = ctx.find_data(ICUB_DIR) else {
        return Ok(Availability::Skipped(format!(
            "no {ICUB_DIR}/ in the data folders {:?}",
            ctx.data_dirs
        )));
    };
    let (train, test) =
        match (read_icub(&dir.join("icubdyn_train.dat")), read_icub(&dir.join("icubdyn_test.dat")))
        {
            (Ok(a), Ok(b)) => (a, b),
            (Err(e), _) | (_, Err(e)) => return Ok(Availability::Skipped(e.to_string())),
        };
    let mut methods = FIT_METHODS.to_vec();
    methods.push(Method::FeaturesOnline);
    Ok(Availability::Ran(run_methods(
        &methods,
        &scaled(settings(ctx.seed, 1000), ctx.scale),
        (&train, None, &test),
        ctx,
    )?))
}

/// A log of the built-in 7-joint arm: 3,000 rows at 100 Hz of sums of sines about posture
/// offsets that drift through the log (so the last rows reach postures the first did not),
/// torques from its rigid-body model plus viscous and Coulomb friction and 1 % noise.
pub fn seven_dof_log(seed: u64) -> Result<Samples> {
    seven_dof_log_of(seed, 3000, 3000)
}

/// A log like [`seven_dof_log`] of `rows` rows whose drift spans all of them (44,000 rows is
/// SARCOS's training size).
///
/// # Errors
/// None in practice (the arm's dynamics).
pub fn seven_dof_log_rows(seed: u64, rows: usize) -> Result<Samples> {
    seven_dof_log_of(seed, rows, rows.max(1))
}

/// The first `rows` rows of a log whose drift spans `span` rows.
fn seven_dof_log_of(seed: u64, rows: usize, span: usize) -> Result<Samples> {
    use rand::{Rng, SeedableRng};
    use rand_distr::{Distribution, Normal};
    let arm = models::seven_dof();
    let chain = &arm.chain;
    let n = chain.dof();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let waves: Vec<[(f64, f64, f64); 3]> = (0..n)
        .map(|_| {
            [0; 3].map(|_| {
                (
                    rng.random_range(0.05..0.25),
                    rng.random_range(0.2..1.2),
                    rng.random_range(0.0..6.3),
                )
            })
        })
        .collect();
    let drift: Vec<(f64, f64)> =
        (0..n).map(|_| (rng.random_range(-0.6..-0.2), rng.random_range(0.2..0.6))).collect();
    let (viscous, coulomb): (Vec<f64>, Vec<f64>) =
        (0..n).map(|_| (rng.random_range(0.5..2.0), rng.random_range(0.5..2.0))).unzip();
    let mut ws = neuromotor_robot::Workspace::new(chain);
    let (dt, total) = (0.01, span as f64 * 0.01);
    let mut s = Samples { dof: n, outputs: n, x: vec![], y: vec![] };
    let mut tau = vec![0.0; n];
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for r in 0..rows {
        let t = r as f64 * dt;
        for j in 0..n {
            let (a, b) = drift[j];
            q[j] = a + (b - a) * t / total;
            qd[j] = (b - a) / total;
            qdd[j] = 0.0;
            for &(amp, w, ph) in &waves[j] {
                let om = std::f64::consts::TAU * w;
                q[j] += amp * (om * t + ph).sin();
                qd[j] += amp * om * (om * t + ph).cos();
                qdd[j] -= amp * om * om * (om * t + ph).sin();
            }
        }
        neuromotor_robot::rnea(chain, &mut ws, &q, &qd, &qdd, &arm.gravity, &mut tau)?;
        for j in 0..n {
            tau[j] += viscous[j] * qd[j] + coulomb[j] * (qd[j] / 0.01).tanh();
        }
        s.x.extend_from_slice(&q);
        s.x.extend_from_slice(&qd);
        s.x.extend_from_slice(&qdd);
        s.y.extend_from_slice(&tau);
    }
    let (_, sd) = neuromotor_invdyn::column_moments(&s.y, n);
    for (i, y) in s.y.iter_mut().enumerate() {
        *y += Normal::new(0.0, 0.01 * sd[i % n]).expect("positive").sample(&mut rng);
    }
    Ok(s)
}

fn seven_dof(ctx: &Context<'_>) -> Result<SevenDofRuns> {
    let log = seven_dof_log_of(ctx.seed * 7 + 3, ctx.scale.pick(3000, 200), 3000)?;
    let rows: Vec<usize> = (0..log.len()).collect();
    let cut = log.len() * 7 / 10;
    let (tr, t) = (log.select(&rows[..cut]), log.select(&rows[cut..]));
    let e = TrainingRange::of(&log.select(&rows[..cut]))?.check(&t.x);
    let base = scaled(settings(ctx.seed, 500), ctx.scale);
    let mut runs = run_methods(&FIT_METHODS, &base, (&tr, None, &t), ctx)?;
    let arm = models::seven_dof();
    let rigid = Settings {
        layer: Some(LayerSpec {
            source: LayerSource::RigidBody {
                chain: Box::new(arm.chain.clone()),
                gravity: arm.gravity.into(),
            },
            terms: Terms { coulomb: Coulomb::Tanh { smoothing: 0.01 }, ..Terms::default() },
            tying: Tying::Base,
            seed: ctx.seed,
            prune_zero: false,
        }),
        ..base
    };
    runs.extend(run_methods(&[Method::Known, Method::KnownGp], &rigid, (&tr, None, &t), ctx)?);
    let val = validation_share(&tr, None);
    Ok(SevenDofRuns {
        rows: (tr.len() - val, val, t.len()),
        outside_share: e.outside_share(),
        beyond_share: e.beyond_share(),
        runs,
    })
}

/// Runs every part.
pub fn run(ctx: &Context<'_>) -> Result<InverseDynamicsResults> {
    let teach = arm_data(ctx.seed * 1000 + 1);
    let (units, span_ranks, unpruned_units) = automatic_layer(&teach)?;
    // One bar over every fit of the four parts, which run side by side.
    let fits = TYINGS
        + ctx.find_data(DELAN_FILE).map_or(0, |_| FIT_METHODS.len())
        + ctx.find_data(ICUB_DIR).map_or(0, |_| FIT_METHODS.len() + 1)
        + FIT_METHODS.len()
        + 2
        + 4;
    ctx.progress.stage("inverse-dynamics: fits", fits as u64);
    let loop_settings = scaled(settings(ctx.seed, 500), ctx.scale);
    let (((tyings, delan), (icub, seven_dof)), closed) = rayon::join(
        || {
            rayon::join(
                || rayon::join(|| tyings(ctx), || delan(ctx, &FIT_METHODS)),
                || rayon::join(|| icub(ctx), || seven_dof(ctx)),
            )
        },
        || closed_loop(ctx, &loop_settings),
    );
    Ok(InverseDynamicsResults {
        units,
        span_ranks,
        unpruned_units,
        tyings: tyings?,
        delan: delan?,
        icub: icub?,
        seven_dof: seven_dof?,
        closed_loop: closed?,
    })
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn data_table(name: &str, caption: &str, runs: &[DataRun], outputs: usize) -> Table {
    let mut columns: Vec<String> = [
        "method",
        "validation nMSE",
        "held-out nMSE",
        "held-out MSE",
        "fit (s)",
        "predict (µs/row)",
    ]
    .map(String::from)
    .to_vec();
    columns.extend((1..=outputs).map(|k| format!("nMSE {k}")));
    columns.push("folds' validation nMSE".into());
    columns.push("chosen on validation".into());
    Table {
        name: name.into(),
        caption: caption.into(),
        columns,
        rows: runs
            .iter()
            .map(|r| {
                let mut row = vec![
                    Cell::text(&r.method),
                    r.validation.as_deref().map_or(Cell::Empty, |v| Cell::Num(mean(v), 3)),
                    Cell::Num(mean(&r.nmse), 3),
                    Cell::Num(r.mse, 3),
                    Cell::Num(r.fit_seconds, 3),
                    Cell::Num(r.predict_micros, 3),
                ];
                row.extend(r.nmse.iter().map(|v| Cell::Num(*v, 3)));
                let folds: Vec<String> =
                    r.folds.iter().map(|f| format!("{:.3}", mean(f))).collect();
                row.push(Cell::text(folds.join(" / ")));
                row.push(Cell::text(&r.choices));
                row
            })
            .collect(),
    }
}

/// What `fit` saves from `runs`: per output, the offline method of least validation nMSE
/// (the folds' mean; the first of equals), and that method's held-out nMSE there.
#[derive(Debug, Clone)]
pub struct Saved<'a> {
    /// Per output, the method chosen.
    pub methods: Vec<&'a DataRun>,
    /// Per output, the chosen method's held-out nMSE.
    pub heldout: Vec<f64>,
}

impl Saved<'_> {
    /// The model's name as `fit` says it: one method, or `per-output (a: 1, 3; b: 2)`.
    pub fn name(&self) -> String {
        let mut used: Vec<&str> = Vec::new();
        for m in &self.methods {
            if !used.contains(&m.method.as_str()) {
                used.push(&m.method);
            }
        }
        if let [one] = used[..] {
            return one.to_string();
        }
        let parts: Vec<String> = used
            .iter()
            .map(|u| {
                let outs: Vec<String> = (0..self.methods.len())
                    .filter(|&o| self.methods[o].method == *u)
                    .map(|o| (o + 1).to_string())
                    .collect();
                format!("{u}: {}", outs.join(", "))
            })
            .collect();
        format!("per-output ({})", parts.join("; "))
    }
}

/// The model `fit` would save (see [`Saved`]); `None` without validated offline methods.
pub fn saved(runs: &[DataRun]) -> Option<Saved<'_>> {
    let offline: Vec<&DataRun> =
        runs.iter().filter(|r| r.method != "features-online" && r.validation.is_some()).collect();
    let outputs = offline.first()?.nmse.len();
    let val = |r: &DataRun, o: usize| r.validation.as_ref().map_or(f64::INFINITY, |v| v[o]);
    let methods: Vec<&DataRun> = (0..outputs)
        .map(|o| {
            *offline
                .iter()
                .min_by(|a, b| val(a, o).total_cmp(&val(b, o)))
                .expect("at least one method")
        })
        .collect();
    let heldout = methods.iter().enumerate().map(|(o, m)| m.nmse[o]).collect();
    Some(Saved { methods, heldout })
}

fn find<'a>(runs: &'a [DataRun], method: &str) -> Option<&'a DataRun> {
    runs.iter().find(|r| r.method == method)
}

/// The sentence on the saved model against linear regression, output by output.
fn against_linear(runs: &[DataRun]) -> String {
    let (Some(s), Some(l)) = (saved(runs), find(runs, "linear")) else { return String::new() };
    let below = s.heldout.iter().zip(&l.nmse).filter(|(a, b)| a < b).count();
    format!(
        "The model `fit` saves (per output, least validation error over {} folds) is {}: \
         held-out nMSE {} against linear regression's {}, below linear on {below} of {} \
         outputs.",
        s.methods.first().map_or(0, |m| m.folds.len()),
        s.name(),
        crate::report::format_sig(mean(&s.heldout), 3),
        crate::report::format_sig(mean(&l.nmse), 3),
        s.heldout.len()
    )
}

/// Per output: the method chosen on validation beside the best on the held-out rows (only
/// scored: it shows whether the choice was right), so that a wrong choice is visible.
fn choice_table(name: &str, caption: &str, runs: &[DataRun]) -> Option<Table> {
    let s = saved(runs)?;
    let offline: Vec<&DataRun> = runs.iter().filter(|r| r.method != "features-online").collect();
    let rows = (0..s.heldout.len())
        .map(|o| {
            let best = offline
                .iter()
                .min_by(|a, b| a.nmse[o].total_cmp(&b.nmse[o]))
                .expect("the chosen method is among them");
            let chosen = s.methods[o];
            vec![
                Cell::text((o + 1).to_string()),
                Cell::text(&chosen.method),
                chosen.validation.as_ref().map_or(Cell::Empty, |v| Cell::Num(v[o], 3)),
                Cell::text(
                    chosen
                        .folds
                        .iter()
                        .map(|f| format!("{:.3e}", f[o]))
                        .collect::<Vec<_>>()
                        .join(" / "),
                ),
                Cell::Num(s.heldout[o], 3),
                Cell::text(&best.method),
                Cell::Num(best.nmse[o], 3),
                Cell::Num(s.heldout[o] / best.nmse[o].max(1e-300), 3),
            ]
        })
        .collect();
    Some(Table {
        name: name.into(),
        caption: caption.into(),
        columns: [
            "output",
            "chosen on validation",
            "its validation nMSE (folds' mean)",
            "its folds",
            "its held-out nMSE",
            "best on held-out rows",
            "best held-out nMSE",
            "chosen ÷ best",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    })
}

/// The sentence on the choice against the held-out best.
fn choice_text(runs: &[DataRun]) -> String {
    let Some(s) = saved(runs) else { return String::new() };
    let offline: Vec<&DataRun> = runs.iter().filter(|r| r.method != "features-online").collect();
    let right =
        (0..s.heldout.len()).filter(|&o| offline.iter().all(|r| r.nmse[o] >= s.heldout[o])).count();
    let best_single = offline
        .iter()
        .min_by(|a, b| mean(&a.nmse).total_cmp(&mean(&b.nmse)))
        .map_or((String::new(), f64::NAN), |r| (r.method.clone(), mean(&r.nmse)));
    format!(
        "The choice on validation took the held-out best on {right} of {} outputs; its held-out \
         mean nMSE {} against the best single method's on the held-out rows ({}, {}).",
        s.heldout.len(),
        crate::report::format_sig(mean(&s.heldout), 3),
        best_single.0,
        crate::report::format_sig(best_single.1, 3)
    )
}

/// The report's summary, naming each data set for what it is and which ran.
pub fn summary_text(r: &InverseDynamicsResults) -> String {
    let mut sets = Vec::new();
    if r.delan.is_some() {
        sets.push(
            "DeLaN's character trajectories (simulated by DeLaN's authors, not by us)".to_string(),
        );
    }
    match &r.icub {
        Availability::Ran(_) => sets.push("the iCub arm's recorded log (a real robot)".to_string()),
        Availability::Skipped(why) => sets.push(format!("not the iCub log ({why})")),
    }
    sets.push(
        "a 7-joint arm we simulate, whose held-out block reaches postures training did not".into(),
    );
    format!(
        "The preorganized layer is derived from the arm's dynamics regressor: for the Tsuji–Ito arm it is exactly the \
         paper's Fig. 4 layer, with weights that are the paper's p1, p2, p3 combinations. Tying the weights to the base, \
         standard or physically consistent parameters, adding friction columns, and training jointly with a residual \
         network are compared on our simulation of the paper's arm; then the methods run on {}; and fitted models drive \
         the 7-joint arm as feedforward.",
        sets.join("; ")
    )
}

/// The report.
pub fn report(r: &InverseDynamicsResults) -> Report {
    Report {
        name: NAME.into(),
        title: TITLE.into(),
        summary: summary_text(r),
        sections: vec![
            Section {
                heading: "The automatic layer of the Tsuji–Ito arm".into(),
                blocks: vec![Block::Table(units_table(r)), Block::Text(span_text(r))],
            },
            Section {
                heading: "Tyings and joint training".into(),
                blocks: vec![Block::Table(tyings_table(r))],
            },
            Section { heading: "Other data sets".into(), blocks: real_data_blocks(r) },
            Section {
                heading: "Fitted models driving the arm".into(),
                blocks: closed_loop_blocks(&r.closed_loop),
            },
        ],
        ..Report::default()
    }
}

/// The automatic layer's units beside the hand-built ones of Fig. 4.
fn units_table(r: &InverseDynamicsResults) -> Table {
    Table {
        name: "automatic_layer".into(),
        caption: "The layer built from the Tsuji–Ito arm's model (free tying, only the parameters \
                  the model has), unit by unit beside the paper's hand-built unit; weights in \
                  the paper's units (our unit = factor × theirs)"
            .into(),
        columns: [
            "output",
            "automatic unit",
            "hand-built unit",
            "factor",
            "weight from the model",
            "least squares (noisy, friction)",
            "paper's p-combination",
        ]
        .map(String::from)
        .to_vec(),
        rows: r
            .units
            .iter()
            .map(|u| {
                vec![
                    Cell::text(format!("τ{}", u.joint)),
                    Cell::text(&u.name),
                    u.hand_built.as_ref().map_or(Cell::Empty, Cell::text),
                    Cell::Num(u.factor, 4),
                    Cell::Num(u.model_weight, 4),
                    Cell::Num(u.fitted_weight, 4),
                    u.paper_weight.map_or(Cell::Empty, |v| Cell::Num(v, 4)),
                ]
            })
            .collect(),
    }
}

/// The spans of the automatic and hand-built units.
fn span_text(r: &InverseDynamicsResults) -> String {
    format!(
        "Span check on 60 random states: ranks (automatic units, hand-built units, both) = \
         {:?} for τ1 and {:?} for τ2 — equal ranks mean the same function space. Without the \
         on-axis assumption (a centre of mass anywhere in the plane, i.e. `--prune-zero` off) the \
         layer has {} units: sin q2 joins cos q2 in each product, a superset of the paper's.",
        r.span_ranks[0], r.span_ranks[1], r.unpruned_units
    )
}

/// The tyings and joint training on our simulation of the paper's arm.
fn tyings_table(r: &InverseDynamicsResults) -> Table {
    Table {
        name: "tyings".into(),
        caption: "On the tsuji-arm experiment's data (one noisy training set of 100 samples with \
                  the arm's friction, one validation set, nine held-out sets): mean normalized \
                  error (Eq. 12) over the held-out sets. Joint training: Adam (rate 0.003) \
                  unless named, at most 2,000 iterations (Levenberg–Marquardt 200)"
            .into(),
        columns: ["fit", "known-layer parameters", "held-out E", "physically consistent"]
            .map(String::from)
            .to_vec(),
        rows: r
            .tyings
            .iter()
            .map(|t| {
                vec![
                    Cell::text(&t.label),
                    Cell::Int(t.parameters as i64),
                    Cell::Num(t.held_out_error, 3),
                    t.consistent.map_or(Cell::Empty, |c| Cell::text(if c { "yes" } else { "no" })),
                ]
            })
            .collect(),
    }
}

/// The closed loop's goals: a fitted feedforward within this factor of computed torque's
/// tracking error, and this many times below PD alone's.
pub const LOOP_GOAL: (f64, f64) = (1.5, 5.0);

/// The closed loop's table and its computed text.
fn closed_loop_blocks(c: &ClosedLoop) -> Vec<Block> {
    let find = |name: &str| c.runs.iter().find(|r| r.controller == name).map(|r| r.rms);
    let (Some(pd), Some(ct)) = (find("PD alone"), find("computed torque, exact model")) else {
        return vec![];
    };
    let mut rows = Vec::new();
    let n = c.runs.first().map_or(0, |r| r.per_joint.len());
    let mut columns: Vec<String> = [
        "controller",
        "RMS error (rad)",
        "× computed torque",
        "PD ÷ it",
        "model held-out nMSE",
        "predict (µs/tick)",
        "fit (s)",
    ]
    .map(String::from)
    .to_vec();
    columns.extend((1..=n).map(|j| format!("joint {j} (rad)")));
    for r in &c.runs {
        let mut row = vec![
            Cell::text(&r.controller),
            Cell::Num(r.rms, 3),
            Cell::Num(r.rms / ct, 3),
            Cell::Num(pd / r.rms, 3),
            r.model_nmse.map_or(Cell::Empty, |v| Cell::Num(v, 3)),
            r.predict_micros.map_or(Cell::Empty, |v| Cell::Num(v, 3)),
            r.fit_seconds.map_or(Cell::Empty, |v| Cell::Num(v, 3)),
        ];
        row.extend(r.per_joint.iter().map(|v| Cell::Num(*v, 3)));
        rows.push(row);
    }
    let models: Vec<&LoopRun> = c.runs.iter().filter(|r| r.model_nmse.is_some()).collect();
    let verdicts: Vec<String> = models
        .iter()
        .map(|r| {
            let (a, b) = (r.rms / ct, pd / r.rms);
            let met = a <= LOOP_GOAL.0 && b >= LOOP_GOAL.1;
            format!(
                "{} {:.2}× computed torque's error and {:.1}× below PD's ({}; prediction {:.1} \
                 µs a tick)",
                r.method.as_deref().unwrap_or("?"),
                a,
                b,
                if met { "goal met" } else { "goal not met" },
                r.predict_micros.unwrap_or(f64::NAN)
            )
        })
        .collect();
    let text = format!(
        "The built-in 7-joint arm on its frictionless plant (its inverse dynamics is then the \
         rigid-body model plus armature, which computed torque has exactly), at {:.0} Hz. Each \
         model is fitted with `fit`'s settings on {} reference rows (50 Hz) of random training \
         moves, every choice on one validation block (their last 20 %, not `fit`'s folds), and \
         drives the arm as τ = f̂(q_r, q̇_r, q̈_r) + PD along {:.1} s of held-out moves of \
         another seed (the controller of `learn --feedforward`; `serve --feedforward` adds the \
         same model torque). PD alone tracks to {pd:.2e} rad RMS, computed \
         torque at the same closed-loop poles to {ct:.2e}. The goal is within {}× computed \
         torque and at least {}× below PD: {}.",
        c.rate_hz,
        c.rows,
        c.test_seconds,
        LOOP_GOAL.0,
        LOOP_GOAL.1,
        verdicts.join("; ")
    );
    vec![
        Block::Text(text),
        Block::Table(Table {
            name: "closed_loop".into(),
            caption: "Fitted models as feedforward on the 7-joint arm, held-out moves".into(),
            columns,
            rows,
        }),
    ]
}

/// The methods on logs nobody here generated (DeLaN, iCub), and the simulated 7-joint arm.
fn real_data_blocks(r: &InverseDynamicsResults) -> Vec<Block> {
    let mut real = vec![Block::Text(protocol_text())];
    real.extend(delan_blocks(r));
    real.extend(icub_blocks(r));
    real.extend(seven_dof_blocks(r));
    real
}

/// How every method of the data tables is fitted and timed.
fn protocol_text() -> String {
    "Every method is fitted as `neuromotor fit` fits it, forward in time: the last 30 % of \
         the training rows (or trajectories) form 3 consecutive validation blocks, each \
         validating models fitted on every row before it less a gap of 1 % of the training \
         rows (none between whole trajectories); hyper-parameters, early stops and \
         regularisation are chosen on each fold, the validation error is the folds' mean, and \
         the closed-form methods are solved again on every training row with the last fold's \
         choices. The saved model takes each output from the method of least validation error \
         on it. Held-out rows are only scored. The methods of a table are fitted side by \
         side (each seeded, its numbers independent of the threads), so `fit (s)` and `predict \
         (µs/row)` are timed while the others share the cores; `RAYON_NUM_THREADS=1 neuromotor \
         reproduce inverse-dynamics` times each alone."
        .into()
}

/// The DeLaN characters: the text and the table, or why they were skipped.
fn delan_blocks(r: &InverseDynamicsResults) -> Vec<Block> {
    let mut real = Vec::new();
    match &r.delan {
        Some(((f, v, t), runs)) => {
            let best = runs.iter().map(|x| x.mse).fold(f64::INFINITY, f64::min);
            let generic_mlp: Vec<String> = ["known-functions", "mlp", "gp"]
                .iter()
                .filter_map(|m| find(runs, m))
                .map(|x| {
                    format!(
                        "{} {:.2e} ({} DeLaN's)",
                        x.method,
                        x.mse,
                        if x.mse <= DELAN_MSE { "meets" } else { "above" }
                    )
                })
                .collect();
            real.push(Block::Text(format!(
                "DeLaN characters (`data/delan-character-2link.csv`, MIT, from the Deep \
                 Lagrangian Networks repository): whole characters held out — {f} rows fit, {v} \
                 validate, {t} held out. DeLaN's published torque MSE is {DELAN_MSE:.3e}; our \
                 best here is {best:.3e}; without a URDF: {}. {}",
                generic_mlp.join(", "),
                against_linear(runs)
            )));
            real.push(Block::Table(data_table(
                "delan",
                "DeLaN characters, held-out characters",
                runs,
                2,
            )));
            real.push(Block::Text(choice_text(runs)));
            real.extend(
                choice_table("delan_choice", "DeLaN: the choice per output", runs)
                    .map(Block::Table),
            );
        }
        None => real.push(Block::Text("DeLaN data not found in data/; skipped.".into())),
    }
    real
}

/// The iCub arm: the text and the table, or why they were skipped.
fn icub_blocks(r: &InverseDynamicsResults) -> Vec<Block> {
    let mut real = Vec::new();
    match &r.icub {
        Availability::Ran(runs) => {
            let offline = saved(runs);
            let online = find(runs, "features-online");
            let worst = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
            real.push(Block::Text(format!(
                "iCub arm (`../shared/data/icub-arm-dynamics`, read in place, not copied): 4 \
                 joints, 6 force/torque outputs; trained on the 2,000-row training file (its \
                 last 30 % validate in 3 forward folds), scored on the 5,000-row test file — offline, nothing is \
                 learned from test rows. The reference, incremental sparse-spectrum GP \
                 predicting then updating over the test stream, reaches nMSE {:.3}–{:.3}; \
                 `features-online` (1,000 random Fourier features, recursive least squares) \
                 follows that on-line protocol. Offline, the saved model ({}) reaches at worst \
                 {:.3} on an output (goal ≤ 0.03: {}); on-line, features-online at worst {:.4} \
                 (goal ≤ 0.012: {}).",
                ICUB_REFERENCE.0,
                ICUB_REFERENCE.1,
                offline.as_ref().map_or("none".to_string(), Saved::name),
                offline.as_ref().map_or(f64::NAN, |x| worst(&x.heldout)),
                if offline.as_ref().is_some_and(|x| worst(&x.heldout) <= 0.03) {
                    "met"
                } else {
                    "not met"
                },
                online.map_or(f64::NAN, |x| worst(&x.nmse)),
                if online.is_some_and(|x| worst(&x.nmse) <= 0.012) { "met" } else { "not met" },
            )));
            real.push(Block::Table(data_table("icub", "iCub arm, test file", runs, 6)));
            real.push(Block::Text(choice_text(runs)));
            real.extend(
                choice_table("icub_choice", "iCub: the choice per output", runs).map(Block::Table),
            );
        }
        Availability::Skipped(e) => {
            real.push(Block::Text(format!("iCub data not available ({e}); skipped.")))
        }
    }
    real
}

/// The simulated 7-joint arm whose held-out block leaves the training range.
fn seven_dof_blocks(r: &InverseDynamicsResults) -> Vec<Block> {
    let mut real = Vec::new();
    let sd = &r.seven_dof;
    real.push(Block::Text(format!(
        "Simulated 7-joint arm (the built-in `seven-dof`, `seven_dof_log`): 3,000 rows whose \
         posture offsets drift through the log, so the held-out block (last 30 %) leaves the \
         training range — {:.0} % of its rows are outside the training range of an input and \
         {:.0} % farther from the training mean than any training row; {} fit, {} validate, {} \
         held out. The rigid-body rows use the arm's model (base tying, friction columns). {}",
        100.0 * sd.outside_share,
        100.0 * sd.beyond_share,
        sd.rows.0,
        sd.rows.1,
        sd.rows.2,
        against_linear(&sd.runs[..sd.runs.len().saturating_sub(2)])
    )));
    real.push(Block::Table(data_table(
        "seven_dof",
        "Simulated 7-joint arm, held-out block outside the training range",
        &sd.runs,
        7,
    )));
    real.push(Block::Text(choice_text(&sd.runs)));
    real.extend(
        choice_table("seven_dof_choice", "7-joint arm: the choice per output", &sd.runs)
            .map(Block::Table),
    );
    real
}

/// Registry entry point.
pub fn outcome(ctx: &Context<'_>) -> Result<Outcome> {
    let r = run(ctx)?;
    Ok(Outcome { report: report(&r), results: serde_json::to_value(&r)?, artifacts: vec![] })
}
