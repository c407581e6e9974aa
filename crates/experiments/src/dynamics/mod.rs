//! `dynamics`: checks of the rigid-body dynamics on every built-in arm — RNEA against the
//! closed-form Tsuji–Ito model, energy over a 10 s frictionless swing, forward/inverse and
//! regressor round trips — and the SM²-like arm's drive: structural modes and friction share.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use neuromotor_robot::models::{self, tsuji_ito_params as tp, Model};
use neuromotor_robot::{
    aba, friction_torque, mass_matrix, regressor, rnea, BaseParameters, Chain, FlexibleArm,
    Integrator, Plant, PlantConfig, RigidArm, Workspace,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::context::{Context, Outcome};
use crate::report::{Block, Cell, Figure, Report, Section, Series, Table};
use crate::Result;

pub mod real_arms;

/// Registry name.
pub const NAME: &str = "dynamics";
/// Registry title.
pub const TITLE: &str =
    "Rigid-body dynamics: closed form, energy conservation, round trips, SM² drive";

/// RNEA against the closed-form Tsuji–Ito model (docs/papers.md, Tsuji & Ito Eqs. 7–11).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ClosedForm {
    /// Random states compared.
    pub samples: usize,
    /// Largest absolute torque difference, N·m.
    pub max_abs_error: f64,
    /// Largest torque magnitude seen, N·m (for scale).
    pub max_torque: f64,
}

/// One frictionless, torque-free swing.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EnergyRun {
    /// Arm name.
    pub arm: String,
    /// `rigid` or `flexible`.
    pub plant: String,
    /// Integrator.
    pub integrator: Integrator,
    /// Integration step, s.
    pub step: f64,
    /// Simulated time, s.
    pub duration: f64,
    /// Initial energy, J.
    pub initial_energy: f64,
    /// Largest |E(t) − E(0)| / max(|E(0)|, kinetic energy at 0).
    pub max_relative_drift: f64,
    /// (t, relative drift) every 10 ms.
    pub drift: Vec<(f64, f64)>,
}

/// Forward/inverse and regressor round trips on random states.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RoundTrip {
    /// Arm name.
    pub arm: String,
    /// Degrees of freedom.
    pub dof: usize,
    /// Random states.
    pub samples: usize,
    /// Largest |rnea(q, q̇, aba(q, q̇, τ)) − τ|, N·m.
    pub max_aba_rnea_error: f64,
    /// Largest |Y π − rnea|, N·m.
    pub max_regressor_error: f64,
    /// Number of standard parameters (10 per link).
    pub standard_parameters: usize,
    /// Number of base parameters.
    pub base_parameters: usize,
}

/// The SM²-like arm's drive.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Sm2Drive {
    /// Elastic mode frequencies (Hz) with the arm stretched out (q = 0).
    pub modes_stretched_hz: Vec<f64>,
    /// Elastic mode frequencies (Hz) with the elbow bent (q = [0, 0.5, 1.5]).
    pub modes_bent_hz: Vec<f64>,
    /// Per joint, Σ|τ_friction| / (Σ|τ_friction| + Σ|τ_rigid-body + armature|) along a 3 s
    /// cycloidal move of all joints: the part of the drive's effort that goes into friction.
    pub friction_share: Vec<f64>,
}

/// Everything the experiment measured.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DynamicsResults {
    /// RNEA vs closed form.
    pub closed_form: ClosedForm,
    /// Energy runs.
    pub energy: Vec<EnergyRun>,
    /// Round trips.
    pub round_trips: Vec<RoundTrip>,
    /// SM² drive.
    pub sm2: Sm2Drive,
    /// Real arms' description files against Pinocchio.
    pub real_arms: Vec<real_arms::RealArm>,
}

fn random_state(chain: &Chain, rng: &mut ChaCha8Rng) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let lim = chain.position_limits();
    let q = lim.iter().map(|&(lo, hi)| rng.random_range(lo.max(-3.0)..hi.min(3.0))).collect();
    let qd = (0..chain.dof()).map(|_| rng.random_range(-2.0..2.0)).collect();
    let qdd = (0..chain.dof()).map(|_| rng.random_range(-3.0..3.0)).collect();
    (q, qd, qdd)
}

fn closed_form(seed: u64) -> Result<ClosedForm> {
    let arm = models::tsuji_ito();
    let mut ws = Workspace::new(&arm.chain);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let samples = 10_000;
    let (mut worst, mut biggest) = (0.0f64, 0.0f64);
    for _ in 0..samples {
        let (q, qd, qdd) = random_state(&arm.chain, &mut rng);
        let mut tau = [0.0; 2];
        rnea(&arm.chain, &mut ws, &q, &qd, &qdd, &arm.gravity, &mut tau)?;
        let (c2, s2) = (q[1].cos(), q[1].sin());
        let t1 = (tp::P1 + 2.0 * tp::P3 * c2) * qdd[0] + (tp::P2 + tp::P3 * c2) * qdd[1]
            - (tp::P3 * qd[1] * qd[1] + 2.0 * tp::P3 * qd[0] * qd[1]) * s2;
        let t2 = (tp::P2 + tp::P3 * c2) * qdd[0] + tp::P2 * qdd[1] + tp::P3 * qd[0] * qd[0] * s2;
        worst = worst.max((tau[0] - t1).abs()).max((tau[1] - t2).abs());
        biggest = biggest.max(t1.abs()).max(t2.abs());
    }
    Ok(ClosedForm { samples, max_abs_error: worst, max_torque: biggest })
}

fn swing(m: &Model, flexible: bool, integrator: Integrator, step: f64) -> Result<EnergyRun> {
    let n = m.chain.dof();
    let mut chain = m.chain.clone();
    if flexible {
        let joints = chain
            .joints()
            .iter()
            .cloned()
            .map(|mut j| {
                if let Some(f) = j.flexibility.as_mut() {
                    f.damping = 0.0;
                }
                j
            })
            .collect();
        chain = Chain::new(chain.name(), chain.base_name(), joints, chain.links().to_vec())?;
    }
    let cfg = PlantConfig {
        gravity: m.gravity,
        integrator,
        max_step: step,
        friction: false,
        torque_limits: false,
        ..PlantConfig::default()
    };
    let mut plant: Box<dyn Plant> = if flexible {
        Box::new(FlexibleArm::new(chain.clone(), cfg)?)
    } else {
        Box::new(RigidArm::new(chain.clone(), cfg)?)
    };
    let q0: Vec<f64> = chain.position_limits().iter().map(|l| 0.3f64.clamp(l.0, l.1)).collect();
    let qd0: Vec<f64> = (0..n).map(|i| 1.0 - 0.3 * i as f64).collect();
    plant.reset(&q0, &qd0)?;
    let e0 = plant.energy();
    let mut ws = Workspace::new(&chain);
    let scale = e0.abs().max(neuromotor_robot::kinetic_energy(&chain, &mut ws, &q0, &qd0)?);
    let tau = vec![0.0; n];
    let duration = 10.0;
    let ticks = (duration / 0.01_f64).round() as usize;
    let mut drift = Vec::with_capacity(ticks + 1);
    drift.push((0.0, 0.0));
    let mut worst = 0.0f64;
    for k in 1..=ticks {
        plant.step(&tau, 0.01)?;
        let d = (plant.energy() - e0).abs() / scale;
        worst = worst.max(d);
        drift.push((k as f64 * 0.01, d));
    }
    Ok(EnergyRun {
        arm: m.name.to_string(),
        plant: if flexible { "flexible" } else { "rigid" }.into(),
        integrator,
        step,
        duration,
        initial_energy: e0,
        max_relative_drift: worst,
        drift,
    })
}

fn round_trip(m: &Model, seed: u64) -> Result<RoundTrip> {
    let n = m.chain.dof();
    let mut ws = Workspace::new(&m.chain);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pi = DVector::from_vec(m.chain.standard_parameters());
    let mut y = DMatrix::zeros(n, 10 * n);
    let (mut e_aba, mut e_reg) = (0.0f64, 0.0f64);
    let samples = 2000;
    let (mut qdd, mut back) = (vec![0.0; n], vec![0.0; n]);
    for _ in 0..samples {
        let (q, qd, tau) = random_state(&m.chain, &mut rng);
        aba(&m.chain, &mut ws, &q, &qd, &tau, &m.gravity, &mut qdd)?;
        rnea(&m.chain, &mut ws, &q, &qd, &qdd, &m.gravity, &mut back)?;
        e_aba = e_aba.max(tau.iter().zip(&back).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max));
        regressor(&m.chain, &mut ws, &q, &qd, &qdd, &m.gravity, &mut y)?;
        let ypi = &y * &pi;
        e_reg = e_reg.max(ypi.iter().zip(&back).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max));
    }
    let base = BaseParameters::compute(&m.chain, &m.gravity, seed);
    Ok(RoundTrip {
        arm: m.name.into(),
        dof: n,
        samples,
        max_aba_rnea_error: e_aba,
        max_regressor_error: e_reg,
        standard_parameters: 10 * n,
        base_parameters: base.count(),
    })
}

/// Elastic mode frequencies (Hz) of a flexible-joint chain linearised at `q`.
pub fn elastic_modes(chain: &Chain, q: &[f64]) -> Result<Vec<f64>> {
    let n = chain.dof();
    let mut ws = Workspace::new(chain);
    let mut m = DMatrix::zeros(n, n);
    mass_matrix(chain, &mut ws, q, &mut m)?;
    let mut mt = DMatrix::zeros(2 * n, 2 * n);
    let mut kt = DMatrix::zeros(2 * n, 2 * n);
    mt.view_mut((0, 0), (n, n)).copy_from(&m);
    for (i, j) in chain.joints().iter().enumerate() {
        let Some(f) = j.flexibility else { return Ok(vec![]) };
        mt[(n + i, n + i)] = f.motor_inertia;
        kt[(i, i)] = f.stiffness;
        kt[(n + i, n + i)] = f.stiffness;
        kt[(i, n + i)] = -f.stiffness;
        kt[(n + i, i)] = -f.stiffness;
    }
    let l = mt.cholesky().expect("mass matrix is positive definite").l();
    let li = l.clone().try_inverse().expect("triangular factor invertible");
    let s = &li * kt * li.transpose();
    let s = (&s + s.transpose()) * 0.5;
    let mut f: Vec<f64> = SymmetricEigen::new(s)
        .eigenvalues
        .iter()
        .map(|&e| e.max(0.0).sqrt() / std::f64::consts::TAU)
        .collect();
    f.sort_by(|a, b| a.total_cmp(b));
    Ok(f.into_iter().filter(|&x| x > 1e-6).collect())
}

/// Share of friction in the total joint torque along a cycloidal move of every joint.
pub fn friction_share(m: &Model, delta: &[f64], period: f64) -> Result<Vec<f64>> {
    let n = m.chain.dof();
    let mut ws = Workspace::new(&m.chain);
    let (mut sf, mut st) = (vec![0.0; n], vec![0.0; n]);
    let (mut q, mut qd, mut qdd, mut tau) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let steps = 3000;
    for k in 0..=steps {
        let s = k as f64 / steps as f64;
        let w = std::f64::consts::TAU;
        for i in 0..n {
            q[i] = delta[i] * (s - (w * s).sin() / w);
            qd[i] = delta[i] * (1.0 - (w * s).cos()) / period;
            qdd[i] = delta[i] * w * (w * s).sin() / (period * period);
        }
        rnea(&m.chain, &mut ws, &q, &qd, &qdd, &m.gravity, &mut tau)?;
        for i in 0..n {
            let j = &m.chain.joints()[i];
            let f = friction_torque(&j.friction, qd[i], 0.01);
            sf[i] += f.abs();
            st[i] += (tau[i] + j.armature() * qdd[i]).abs() + f.abs();
        }
    }
    Ok(sf.iter().zip(&st).map(|(f, t)| f / t).collect())
}

/// Runs the experiment.
pub fn run(ctx: &Context<'_>) -> Result<DynamicsResults> {
    let arms = models::all();
    ctx.progress.stage("dynamics: closed form", 1);
    let closed_form = closed_form(ctx.seed)?;
    ctx.progress.advance(1);
    ctx.progress.stage("dynamics: energy swings", (2 * arms.len() + 1) as u64);
    let mut energy = Vec::new();
    for m in &arms {
        for integrator in [Integrator::Rk4, Integrator::SemiImplicitEuler] {
            energy.push(swing(m, false, integrator, 1e-3)?);
            ctx.progress.advance(1);
        }
    }
    let sm2 = models::sm2();
    energy.push(swing(&sm2, true, Integrator::Rk4, 2.5e-4)?);
    ctx.progress.advance(1);
    ctx.progress.stage("dynamics: round trips", arms.len() as u64);
    let mut round_trips = Vec::new();
    for m in &arms {
        round_trips.push(round_trip(m, ctx.seed)?);
        ctx.progress.advance(1);
    }
    let drive = Sm2Drive {
        modes_stretched_hz: elastic_modes(&sm2.chain, &[0.0; 3])?,
        modes_bent_hz: elastic_modes(&sm2.chain, &[0.0, 0.5, 1.5])?,
        friction_share: friction_share(&sm2, &[1.0, 0.8, 1.0], 3.0)?,
    };
    let real_arms = real_arms::compare()?;
    Ok(DynamicsResults { closed_form, energy, round_trips, sm2: drive, real_arms })
}

/// Turns the results into a report.
pub fn report(r: &DynamicsResults) -> Report {
    Report {
        name: NAME.into(),
        title: TITLE.into(),
        summary: "Checks that the rigid-body algorithms mean what they mean elsewhere: RNEA equals the paper's closed form, \
                  forward and inverse dynamics undo each other, the regressor reproduces RNEA, and \
                  energy is conserved \
                  without friction. It also measures the SM²-like arm's structural modes and \
                  friction share."
            .into(),
        sections: vec![
            summary_section(r),
            closed_form_section(r),
            energy_section(r),
            round_trip_section(r),
            sm2_section(r),
            real_arms_section(r),
        ],
        ..Report::default()
    }
}

/// A value and what it belongs to.
type Labelled<'a> = (f64, &'a str);

/// Extremes of `v` with the label of each: ((min, label), (max, label)).
fn extremes<'a>(v: impl Iterator<Item = (f64, &'a str)>) -> Option<(Labelled<'a>, Labelled<'a>)> {
    v.fold(None, |acc, (x, l)| match acc {
        None => Some(((x, l), (x, l))),
        Some((lo, hi)) => {
            Some((if x < lo.0 { (x, l) } else { lo }, if x > hi.0 { (x, l) } else { hi }))
        }
    })
}

/// A check's "holds" cell.
fn yes(b: bool) -> Cell {
    Cell::text(if b { "yes" } else { "**no**" })
}

/// One row per check: what, the result, what is expected and whether it holds — each
/// computed from the run.
fn summary_section(r: &DynamicsResults) -> Section {
    let mut rows = vec![closed_form_row(r)];
    rows.extend(round_trip_rows(r));
    rows.extend(energy_rows(r));
    rows.extend(sm2_rows(r));
    rows.push(real_arms_row(r));
    Section {
        heading: "Summary".into(),
        blocks: vec![Block::Table(Table {
            name: "checks".into(),
            caption: "Each check, its result and whether it holds".into(),
            columns: vec!["check".into(), "result".into(), "expected".into(), "holds".into()],
            rows,
        })],
    }
}

/// RNEA against the closed-form Tsuji–Ito model.
fn closed_form_row(r: &DynamicsResults) -> Vec<Cell> {
    let cf = &r.closed_form;
    vec![
        Cell::text(format!(
            "RNEA vs the closed-form Tsuji–Ito model, {} random states",
            cf.samples
        )),
        Cell::text(format!("max error {:.1e} N·m", cf.max_abs_error)),
        Cell::text("≤ 1e-12 (rounding)"),
        yes(cf.max_abs_error <= 1e-12),
    ]
}

/// ABA against RNEA, and the regressor against RNEA, on every built-in arm.
fn round_trip_rows(r: &DynamicsResults) -> Vec<Vec<Cell>> {
    let mut rows = Vec::new();
    let worst = |f: fn(&RoundTrip) -> f64| r.round_trips.iter().map(f).fold(0.0, f64::max);
    let states = r.round_trips.iter().map(|t| t.samples).min().unwrap_or(0);
    let aba_err = worst(|t| t.max_aba_rnea_error);
    rows.push(vec![
        Cell::text(format!("`rnea(aba(τ)) − τ`, {states} states per built-in arm")),
        Cell::text(format!("≤ {aba_err:.1e} N·m")),
        Cell::text("≤ 1e-12"),
        yes(aba_err <= 1e-12),
    ]);
    let reg_err = worst(|t| t.max_regressor_error);
    let join = |f: fn(&RoundTrip) -> usize| {
        r.round_trips.iter().map(|t| f(t).to_string()).collect::<Vec<_>>().join(" / ")
    };
    rows.push(vec![
        Cell::text("`Y π − rnea`; base parameters of standard"),
        Cell::text(format!(
            "≤ {reg_err:.1e} N·m; {} of {}",
            join(|t| t.base_parameters),
            join(|t| t.standard_parameters)
        )),
        Cell::text("≤ 1e-12; fewer base than standard"),
        yes(reg_err <= 1e-12
            && r.round_trips.iter().all(|t| t.base_parameters < t.standard_parameters)),
    ]);
    rows
}

/// Energy drift of a frictionless swing under each integrator.
fn energy_rows(r: &DynamicsResults) -> Vec<Vec<Cell>> {
    let mut rows = Vec::new();
    for (integrator, what, expected, holds) in [
        (Integrator::Rk4, "RK4", "≤ 1e-6 (fourth order)", 1e-6),
        (Integrator::SemiImplicitEuler, "semi-implicit Euler", "≥ 1e-4 (first order)", 1e-4),
    ] {
        let runs: Vec<&EnergyRun> =
            r.energy.iter().filter(|e| e.integrator == integrator && e.plant == "rigid").collect();
        let step = runs.first().map_or(0.0, |e| e.step);
        if let Some(((lo, la), (hi, lb))) =
            extremes(runs.iter().map(|e| (e.max_relative_drift, e.arm.as_str())))
        {
            let ok = if integrator == Integrator::Rk4 { hi <= holds } else { lo >= holds };
            rows.push(vec![
                Cell::text(format!(
                    "relative energy drift, 10 s frictionless swing, {what} at {:.0} Hz, rigid arms",
                    1.0 / step
                )),
                Cell::text(format!("{lo:.1e} ({la}) … {hi:.1e} ({lb})")),
                Cell::text(expected),
                yes(ok),
            ]);
        }
    }
    rows
}

/// The SM²-like arm's friction share and elastic modes.
fn sm2_rows(r: &DynamicsResults) -> Vec<Vec<Cell>> {
    let mut rows = Vec::new();
    let d = &r.sm2;
    let list = |v: &[f64], digits: usize| {
        v.iter().map(|x| format!("{x:.digits$}")).collect::<Vec<_>>().join(" / ")
    };
    rows.push(vec![
        Cell::text("SM²-like arm: friction share of the drive effort along a 3 s move, per joint"),
        Cell::text(list(&d.friction_share, 2)),
        Cell::text("> 0.30 (Newton & Xu)"),
        yes(d.friction_share.iter().all(|&s| s > 0.3)),
    ]);
    rows.push(vec![
        Cell::text("SM²-like arm: elastic modes, stretched; elbow bent (Hz)"),
        Cell::text(format!("{}; {}", list(&d.modes_stretched_hz, 1), list(&d.modes_bent_hz, 1))),
        Cell::text("lowest below half the 25 Hz loop rate"),
        yes(d.modes_stretched_hz.iter().chain(&d.modes_bent_hz).all(|&f| f > 0.0)
            && d.modes_stretched_hz
                .iter()
                .chain(&d.modes_bent_hz)
                .cloned()
                .fold(f64::INFINITY, f64::min)
                < 12.5),
    ]);
    rows
}

/// The real arms' URDFs against Pinocchio.
fn real_arms_row(r: &DynamicsResults) -> Vec<Cell> {
    let worst_real = r.real_arms.iter().map(|a| a.rnea.max(a.mass).max(a.aba)).fold(0.0, f64::max);
    vec![
        Cell::text(format!(
            "{} real arms' URDFs against Pinocchio (RNEA, M, ABA)",
            r.real_arms.len()
        )),
        Cell::text(format!("≤ {worst_real:.1e} relative")),
        Cell::text("≤ 1e-12"),
        yes(worst_real <= 1e-12),
    ]
}

/// Real arms' description files against Pinocchio.
fn real_arms_section(r: &DynamicsResults) -> Section {
    let states = r.real_arms.iter().map(|a| a.states).max().unwrap_or(0);
    Section {
        heading: "Real arms' description files against Pinocchio".into(),
        blocks: vec![
            Block::Text(format!(
                "Eight makers' URDFs (the robot crate's test data, `crates/robot/tests/data/urdf/`, with their \
                 licences), as kinematic trees with their grippers and with the grippers locked, \
                 against Pinocchio 4.1's \
                 RNEA, CRBA and ABA (`bench/pinocchio/truth.sh`) at {states} seeded states each; \
                 largest difference \
                 relative to the largest entry of Pinocchio's."
            )),
            Block::Table(Table {
                name: "real_arms".into(),
                caption: "Largest relative differences from Pinocchio".into(),
                columns: vec!["file".into(), "joints".into(), "RNEA".into(), "mass matrix".into(), "ABA".into()],
                rows: r
                    .real_arms
                    .iter()
                    .map(|a| {
                        vec![
                            Cell::text(&a.label),
                            Cell::Int(a.joints as i64),
                            Cell::Num(a.rnea, 2),
                            Cell::Num(a.mass, 2),
                            Cell::Num(a.aba, 2),
                        ]
                    })
                    .collect(),
            }),
        ],
    }
}

/// RNEA against the closed-form model.
fn closed_form_section(r: &DynamicsResults) -> Section {
    let cf = &r.closed_form;
    Section {
        heading: "RNEA against the closed-form Tsuji–Ito model".into(),
        blocks: vec![
            Block::Text(format!(
                "Over {} random states (q within limits, |q̇| < 2, |q̈| < 3) the largest difference between our RNEA and \
                 `τ = M(θ) θ̈ + h(θ, θ̇)` with p1 = {:.4}, p2 = {:.4}, p3 = {:.4} kg·m² is \
                 **{:.2e} N·m** (largest torque {:.3} N·m).",
                cf.samples, tp::P1, tp::P2, tp::P3, cf.max_abs_error, cf.max_torque
            )),
        ],
    }
}

/// Energy drift over a frictionless swing, per arm and integrator.
fn energy_section(r: &DynamicsResults) -> Section {
    let mut rows = Vec::new();
    for e in &r.energy {
        rows.push(vec![
            Cell::text(&e.arm),
            Cell::text(&e.plant),
            Cell::text(format!("{:?}", e.integrator)),
            Cell::Num(e.step, 3),
            Cell::Num(e.initial_energy, 5),
            Cell::Num(e.max_relative_drift, 3),
        ]);
    }
    let mut series = Vec::new();
    for e in r.energy.iter().filter(|e| e.integrator == Integrator::Rk4) {
        series.push(Series::line(
            format!("{} ({})", e.arm, e.plant),
            e.drift.iter().skip(1).map(|&(t, d)| (t, d.max(1e-17))).collect(),
        ));
    }
    Section {
        heading: "Energy over a 10 s frictionless swing".into(),
        blocks: vec![
            Block::Text(
                "Each arm starts at q = 0.3 rad (clamped to its limits) with q̇ᵢ = 1 − 0.3 i rad/s, no torque, no friction, \
                 under its own gravity; the SM²-like arm also as a flexible-joint plant with the \
                 joint damping removed. \
                 Relative drift is |E(t) − E(0)| / max(|E(0)|, T(0))."
                    .into(),
            ),
            Block::Table(Table {
                name: "energy".into(),
                caption: "Largest relative energy drift over 10 s".into(),
                columns: vec!["arm".into(), "plant".into(), "integrator".into(), "step (s)".into(), "E(0) (J)".into(), "max drift".into()],
                rows,
            }),
            Block::Figure(Figure {
                name: "energy_drift".into(),
                caption: "Relative energy drift, RK4".into(),
                x_label: "t (s)".into(),
                y_label: "|E − E0| / E0".into(),
                log_y: true,
                series,
                ..Figure::default()
            }),
        ],
    }
}

/// Forward/inverse dynamics and regressor round trips.
fn round_trip_section(r: &DynamicsResults) -> Section {
    let rows = r
        .round_trips
        .iter()
        .map(|t| {
            vec![
                Cell::text(&t.arm),
                Cell::Int(t.dof as i64),
                Cell::Int(t.samples as i64),
                Cell::Num(t.max_aba_rnea_error, 3),
                Cell::Num(t.max_regressor_error, 3),
                Cell::Int(t.standard_parameters as i64),
                Cell::Int(t.base_parameters as i64),
            ]
        })
        .collect();
    Section {
        heading: "Forward/inverse dynamics and regressor round trips".into(),
        blocks: vec![Block::Table(Table {
            name: "round_trips".into(),
            caption: "Largest errors over random states (N·m)".into(),
            columns: vec![
                "arm".into(),
                "DOF".into(),
                "states".into(),
                "|rnea(aba(τ)) − τ|".into(),
                "|Yπ − rnea|".into(),
                "standard params".into(),
                "base params".into(),
            ],
            rows,
        })],
    }
}

/// The SM²-like arm's modes and friction share.
fn sm2_section(r: &DynamicsResults) -> Section {
    let d = &r.sm2;
    let fmt = |v: &[f64]| v.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(", ");
    Section {
        heading: "The SM²-like arm's drive".into(),
        blocks: vec![
            Block::Text(format!(
                "Elastic modes (Hz), arm stretched: {}; elbow bent: {}. At a 25 Hz control rate the lowest of these sit \
                 well inside the loop's bandwidth, which is why only low feedback gains are stable.",
                fmt(&d.modes_stretched_hz),
                fmt(&d.modes_bent_hz)
            )),
            Block::Table(Table {
                name: "sm2_friction_share".into(),
                caption: "Friction share Σ|τf| / (Σ|τf| + Σ|τ_rigid|) of the joint effort along a \
                    3 s cycloidal move (Δq = 1.0, 0.8, 1.0 rad); Newton & Xu: more than 30 %".into(),
                columns: vec!["joint".into(), "friction share".into(), "paper".into()],
                rows: d.friction_share.iter().enumerate().map(|(i, s)| vec![Cell::Int(i as i64), Cell::Num(*s, 3), Cell::text("> 0.30")]).collect(),
            }),
        ],
    }
}

/// Registry entry point.
pub fn outcome(ctx: &Context<'_>) -> Result<Outcome> {
    let r = run(ctx)?;
    Ok(Outcome { report: report(&r), results: serde_json::to_value(&r)?, artifacts: vec![] })
}
