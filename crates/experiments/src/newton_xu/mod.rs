//! `newton-xu`: Newton & Xu's on-line feedback-error learning on the SM²-like flexible arm —
//! PD, PID, PID + network (Experiment I) and PID + recurrent network (Experiment II) on a fixed
//! test sequence after stochastic training (Table 2, Fig. 9, learning curves) — and the same on
//! the rigid, fast Tsuji–Ito arm at 1 kHz.

pub mod calibrated;
pub mod faults;
pub mod soak;
pub mod training;
use faults::{FAULT_AT, RUN};

use std::f64::consts::PI;

use neuromotor_control::{
    newton_xu_features, simulate, two_link_features, Architecture, Controller, FeatureEvaluator,
    Fel, FelConfig, JointBox, Pid, PidGains, PolarEndpoints, PolarWorkspace, RandomMoves,
    RunConfig, RunResult, Sequence, Stochastic, Teach, Trajectory,
};
use neuromotor_nn::FilterKind;
use neuromotor_robot::{
    models, FlexibleArm, Integrator, Plant, PlantConfig, RigidArm, SensorConfig,
};
use serde::{Deserialize, Serialize};

use crate::context::{Context, Outcome, Scale};
use crate::report::{Better, Block, Cell, Claim, Figure, Report, Section, Series, Style, Table};
use crate::Result;

/// Registry name.
pub const NAME: &str = "newton-xu";
/// Registry title.
pub const TITLE: &str =
    "Newton & Xu, Table 2 and Fig. 9: on-line feedback-error learning on a flexible 3-DOF arm";

/// Every setting of the SM² runs.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Sm2Setup {
    /// Control period, s.
    pub dt: f64,
    /// Simulated training time, s.
    pub train_time: f64,
    /// PD gains (kp, kd) per joint.
    pub kp: Vec<f64>,
    /// Derivative gains.
    pub kd: Vec<f64>,
    /// Integral gains of the PID.
    pub ki: Vec<f64>,
    /// Moving-sum window, ticks.
    pub window: usize,
    /// Output learning rate.
    pub learning_rate: f64,
    /// Low-pass cut-off of the sensors, Hz.
    pub lowpass_hz: f64,
    /// Test sequence moves.
    pub test_moves: usize,
    /// Scale of each joint's friction (viscous and Coulomb) against the SM² model's.
    #[serde(default = "unit_scales")]
    pub friction_scale: [f64; 3],
    /// A further scale of each joint's Coulomb level alone (1: as `friction_scale` has it).
    #[serde(default = "unit_scales")]
    pub coulomb_scale: [f64; 3],
    /// The networks' own period (s) when they run slower than the control loop (the paper's
    /// dual rate: 0.04 with `dt` 0.025); `None`: every control tick.
    #[serde(default)]
    pub network_period: Option<f64>,
    /// The plant's integrator (RK4 in every run of the report but the loop-tick goal's).
    #[serde(default = "rk4")]
    pub integrator: Integrator,
    /// The plant's largest integration step, s.
    #[serde(default = "one_ms")]
    pub max_step: f64,
}

fn rk4() -> Integrator {
    Integrator::Rk4
}

fn one_ms() -> f64 {
    1e-3
}

fn unit_scales() -> [f64; 3] {
    [1.0; 3]
}

impl Default for Sm2Setup {
    fn default() -> Self {
        Sm2Setup {
            dt: 0.04,
            train_time: 600.0,
            kp: vec![40.0, 40.0, 20.0],
            kd: vec![15.0, 15.0, 6.0],
            ki: vec![40.0, 40.0, 20.0],
            window: 25,
            learning_rate: 0.01,
            lowpass_hz: 4.0,
            test_moves: 12,
            friction_scale: [1.0; 3],
            coulomb_scale: [1.0; 3],
            network_period: None,
            integrator: Integrator::Rk4,
            max_step: 1e-3,
        }
    }
}

fn sm2_plant(s: &Sm2Setup) -> Result<FlexibleArm> {
    let m = models::sm2();
    let mut joints = m.chain.joints().to_vec();
    for ((j, scale), coulomb) in joints.iter_mut().zip(s.friction_scale).zip(s.coulomb_scale) {
        j.friction.viscous *= scale;
        j.friction.coulomb *= scale * coulomb;
    }
    let chain = neuromotor_robot::Chain::new(
        m.chain.name(),
        m.chain.base_name(),
        joints,
        m.chain.links().to_vec(),
    )?;
    let cfg = PlantConfig {
        gravity: m.gravity,
        max_step: s.max_step,
        integrator: s.integrator,
        ..PlantConfig::default()
    };
    Ok(FlexibleArm::new(chain, cfg)?)
}

fn sm2_sensors(s: &Sm2Setup, seed: u64) -> SensorConfig {
    SensorConfig {
        position_noise: 2e-4,
        velocity_noise: 2e-3,
        encoder_resolution: Some(1e-5),
        lowpass_cutoff_hz: Some(s.lowpass_hz),
        seed,
    }
}

/// The critical difference of every SM² joint, rad: a move is kept only if some joint moves
/// more than its own.
pub const SM2_CRITICAL: [f64; 3] = [0.35, 0.35, 0.35];
/// The velocity bound of every SM² joint's moves, rad/s.
pub const SM2_VMAX: [f64; 3] = [0.35, 0.35, 0.45];

/// The SM² training endpoints: the polar workspace, with the given critical differences.
fn sm2_endpoints(critical: &[f64]) -> Result<PolarEndpoints> {
    let m = models::sm2();
    let ws = PolarWorkspace {
        theta: (-PI / 3.0, PI / 3.0),
        phi: (-0.5, 0.5),
        radius: (0.6, 1.25),
        center: [0.0, 0.0, 0.3],
    };
    Ok(PolarEndpoints::new(&m.chain, ws, critical)?)
}

fn sm2_scheme(q0: &[f64], seed: u64) -> Result<Stochastic> {
    Ok(Stochastic::new(sm2_endpoints(&SM2_CRITICAL)?, &SM2_VMAX, 1.5, q0, seed)?)
}

/// The start posture of every SM² run.
pub const SM2_START: [f64; 3] = [0.0, -0.4, 0.9];

fn pid(s: &Sm2Setup, integral: bool) -> Result<Pid> {
    let ki = if integral { s.ki.clone() } else { vec![0.0; 3] };
    Ok(Pid::new(PidGains {
        kp: s.kp.clone(),
        ki,
        kd: s.kd.clone(),
        window: s.window,
        integral_limit: vec![15.0; 3],
        torque_limit: vec![60.0, 60.0, 40.0],
    })?)
}

fn fel(s: &Sm2Setup, arch: Architecture, seed: u64) -> Result<Fel> {
    let cfg = FelConfig {
        architecture: arch,
        hidden: [13, 20],
        init_limit: 0.05,
        learning_rate: s.learning_rate,
        hidden_rate_ratio: 0.2,
        shock: (5.0, 20.0),
        teach: Teach::Pd,
        max_network_torque: vec![100.0; 3],
        torque_limit: vec![60.0, 60.0, 40.0],
        seed,
    };
    let mut f = Fel::new(pid(s, true)?, FeatureEvaluator::new(newton_xu_features(), None)?, cfg)?;
    // Exploratory motion: the scales come from the training scheme's own moves.
    let mut scheme = sm2_scheme(&SM2_START, seed ^ 0x5eed)?;
    let (mut q, mut qd, mut qdd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let mut samples = Vec::new();
    for k in 0..3000 {
        scheme.sample(k as f64 * s.dt, &mut q, &mut qd, &mut qdd);
        samples.push((q, qd, qdd));
    }
    f.calibrate(samples.iter().map(|(a, b, c)| (&a[..], &b[..], &c[..])));
    f.set_network_period(s.network_period)?;
    Ok(f)
}

/// The paper's dual rate beside the single loop: PID at 40 Hz alone, then with the networks
/// at 25 Hz (Experiment I's networks, training and test otherwise as Table 2's).
///
/// # Errors
/// Those of the runs.
pub fn dual_rate(base: &Sm2Setup, seed: u64) -> Result<Vec<ControllerRun>> {
    let mut s = base.clone();
    s.dt = 0.025;
    s.network_period = Some(0.04);
    use rayon::prelude::*;
    let kinds = [("PID, 40 Hz", 1u8), ("PID + NN, PID at 40 Hz, networks at 25 Hz", 2)];
    kinds
        .par_iter()
        .map(|&(label, k)| {
            let mut r = sm2_controller(label, &s, k, seed)?;
            r.trace.clear();
            Ok(r)
        })
        .collect()
}

fn run_on_sm2(
    ctrl: &mut dyn Controller,
    traj: &mut dyn Trajectory,
    s: &Sm2Setup,
    duration: f64,
    log: bool,
    seed: u64,
) -> Result<RunResult> {
    let mut plant = sm2_plant(s)?;
    plant.reset(&SM2_START, &[0.0; 3])?;
    ctrl.reset();
    Ok(simulate(
        &mut plant,
        ctrl,
        traj,
        &RunConfig { dt: s.dt, duration, sensors: sm2_sensors(s, seed), log },
    )?)
}

/// The fixed test sequence.
pub fn sm2_test_sequence(s: &Sm2Setup) -> Result<Sequence> {
    sm2_scheme(&SM2_START, 1)?.test_sequence(&SM2_START, s.test_moves, 424242).map_err(Into::into)
}

/// A trajectory continued from time `offset` of another (training in chunks).
#[derive(Debug)]
struct Offset<'a>(&'a mut Stochastic, f64);

impl Trajectory for Offset<'_> {
    fn dof(&self) -> usize {
        self.0.dof()
    }
    fn sample(&mut self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) -> bool {
        self.0.sample(t + self.1, q, qd, qdd)
    }
}

/// Result of one controller on the SM² arm.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ControllerRun {
    /// Label.
    pub label: String,
    /// Test-sequence MSE per joint, rad².
    pub mse: Vec<f64>,
    /// Test-sequence MSE along training: (simulated training time s, MSE per joint).
    pub learning_curve: Vec<(f64, Vec<f64>)>,
    /// Simulated / wall time of the whole run (training included).
    pub speed_ratio: f64,
    /// Wall seconds.
    pub wall_time: f64,
    /// (t, reference, measured) per joint along the test sequence, every tick.
    pub trace: Vec<(f64, [f64; 3], [f64; 3])>,
    /// Whether the divergence guard tripped.
    pub diverged: bool,
    /// Mean |feedback torque| per joint over each training chunk: (end of the chunk, s of
    /// training; N·m per joint). Newton & Xu's §4.1 measure of how much of the work the
    /// networks take over. Empty for the feedback-only controllers.
    #[serde(default)]
    pub feedback_curve: Vec<(f64, Vec<f64>)>,
}

fn trace_of(r: &RunResult) -> Vec<(f64, [f64; 3], [f64; 3])> {
    (0..r.log.t.len())
        .map(|k| {
            let g = |v: &[f64]| [v[3 * k], v[3 * k + 1], v[3 * k + 2]];
            (r.log.t[k], g(&r.log.q_ref), g(&r.log.q))
        })
        .collect()
}

/// Runs one SM² controller: trains (for the learning ones) with test runs along the way.
// Over 80 lines: one controller's training chunks, the frozen test probe after each, and the
// check that the final test run changed no weight, in the order they happen.
pub fn sm2_controller(label: &str, s: &Sm2Setup, kind: u8, seed: u64) -> Result<ControllerRun> {
    let mut test = sm2_test_sequence(s)?;
    let test_len = test.duration();
    let wall0 = std::time::Instant::now();
    let mut sim_total = 0.0;
    let mut feedback_curve = Vec::new();
    let (mse, curve, r, diverged) = match kind {
        0 | 1 => {
            let mut c = pid(s, kind == 1)?;
            let r = run_on_sm2(&mut c, &mut test, s, test_len, true, seed)?;
            sim_total += r.sim_time;
            (r.mse.clone(), vec![], r, false)
        }
        _ => {
            let arch = if kind == 2 {
                Architecture::Standard
            } else if kind == 3 {
                Architecture::Recurrent(FilterKind::DiffMovingAverage { b: 12, scale: 12.0 })
            } else if kind == 4 {
                Architecture::Recurrent(FilterKind::DiffMovingAverage { b: 12, scale: 1.0 })
            } else {
                Architecture::Recurrent(FilterKind::Delay)
            };
            let mut f = fel(s, arch, seed)?;
            let mut scheme = sm2_scheme(&SM2_START, seed)?;
            // Training continues on one plant; test runs are taken on fresh plants with
            // learning off, every `chunk` seconds.
            let mut plant = sm2_plant(s)?;
            plant.reset(&SM2_START, &[0.0; 3])?;
            let chunks = 10;
            let chunk = s.train_time / chunks as f64;
            let mut curve = Vec::new();
            let mut t0 = 0.0;
            for c in 0..chunks {
                f.freeze(false);
                let r = simulate(
                    &mut plant,
                    &mut f,
                    &mut Offset(&mut scheme, t0),
                    &RunConfig {
                        dt: s.dt,
                        duration: chunk,
                        sensors: sm2_sensors(s, seed + c as u64),
                        log: false,
                    },
                )?;
                sim_total += r.sim_time;
                t0 += chunk;
                feedback_curve.push((t0, r.mean_feedback.clone()));
                f.freeze(true);
                let mut probe = f.clone();
                let mut tseq = sm2_test_sequence(s)?;
                let rt = run_on_sm2(&mut probe, &mut tseq, s, test_len, false, seed)?;
                sim_total += rt.sim_time;
                curve.push((t0, rt.mse.clone()));
            }
            f.freeze(true);
            let before: Vec<Vec<f64>> = f.networks().iter().map(|n| n.params().to_vec()).collect();
            let r = run_on_sm2(&mut f, &mut test, s, test_len, true, seed)?;
            sim_total += r.sim_time;
            // Checked in every build, release included: the report says so.
            if !f.networks().iter().zip(&before).all(|(n, b)| n.params() == &b[..]) {
                return Err(crate::ExperimentError::Invariant {
                    experiment: NAME,
                    message: format!("{label}: the test run with learning off changed a weight"),
                });
            }
            (r.mse.clone(), curve, r, f.status().diverged.is_some())
        }
    };
    let wall = wall0.elapsed().as_secs_f64();
    Ok(ControllerRun {
        label: label.into(),
        mse,
        learning_curve: curve,
        speed_ratio: sim_total / wall.max(1e-9),
        wall_time: wall,
        trace: trace_of(&r),
        diverged,
        feedback_curve,
    })
}

/// The Tsuji–Ito arm at 1 kHz: PD, PID and PID + network, test MSE per joint.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RigidResults {
    /// (label, MSE per joint).
    pub mse: Vec<(String, Vec<f64>)>,
    /// Training time, s.
    pub train_time: f64,
    /// Simulated / wall time of the learning run.
    pub speed_ratio: f64,
}

/// Runs the Tsuji–Ito comparison.
pub fn tsuji_arm(seed: u64, train_time: f64) -> Result<RigidResults> {
    let m = models::tsuji_ito();
    let dt = 1e-3;
    let lim: Vec<(f64, f64)> =
        m.chain.position_limits().iter().map(|&(lo, hi)| (lo * 0.8, hi * 0.8)).collect();
    let vmax = vec![2.0, 2.5];
    let q0 = [0.0, 0.5];
    let sensors = SensorConfig {
        position_noise: 1e-5,
        velocity_noise: 1e-3,
        encoder_resolution: Some(1e-5),
        lowpass_cutoff_hz: Some(100.0),
        seed,
    };
    let plant = || -> Result<RigidArm> {
        let mut p = RigidArm::new(
            m.chain.clone(),
            PlantConfig { gravity: m.gravity, max_step: 1e-3, ..PlantConfig::default() },
        )?;
        p.reset(&q0, &[0.0; 2])?;
        Ok(p)
    };
    let gains = |ki: f64| PidGains {
        kp: vec![60.0, 20.0],
        ki: vec![ki * 60.0, ki * 20.0],
        kd: vec![4.0, 1.5],
        window: 500,
        integral_limit: vec![5.0, 2.0],
        torque_limit: vec![60.0, 20.0],
    };
    let boxed = || JointBox { limits: lim.clone() };
    let test = || RandomMoves::new(boxed(), &vmax, 0.3, &q0, 777)?.sequence(&q0, 15);
    let cfg = |duration: f64| RunConfig { dt, duration, sensors, log: false };
    let mut out = Vec::new();
    for (label, ki) in [("PD", 0.0), ("PID", 2.0)] {
        let mut c = Pid::new(gains(ki))?;
        let mut t = test()?;
        let d = t.duration();
        out.push((label.to_string(), simulate(&mut plant()?, &mut c, &mut t, &cfg(d))?.mse));
    }
    let fcfg = FelConfig {
        architecture: Architecture::Standard,
        hidden: [13, 20],
        init_limit: 0.05,
        learning_rate: 0.002,
        hidden_rate_ratio: 0.2,
        shock: (5.0, 5.0),
        teach: Teach::Pd,
        max_network_torque: vec![100.0, 40.0],
        torque_limit: vec![60.0, 20.0],
        seed,
    };
    let mut f =
        Fel::new(Pid::new(gains(2.0))?, FeatureEvaluator::new(two_link_features(), None)?, fcfg)?;
    let mut explore = RandomMoves::new(boxed(), &vmax, 0.3, &q0, seed ^ 99)?;
    let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    let mut samples = Vec::new();
    for k in 0..20_000 {
        explore.sample(k as f64 * dt, &mut q, &mut qd, &mut qdd);
        samples.push((q, qd, qdd));
    }
    f.calibrate(samples.iter().map(|(a, b, c)| (&a[..], &b[..], &c[..])));
    let mut train = RandomMoves::new(boxed(), &vmax, 0.3, &q0, seed)?;
    let r = simulate(&mut plant()?, &mut f, &mut train, &cfg(train_time))?;
    f.freeze(true);
    let mut t = test()?;
    let d = t.duration();
    out.push(("PID + NN".to_string(), simulate(&mut plant()?, &mut f, &mut t, &cfg(d))?.mse));
    Ok(RigidResults { mse: out, train_time, speed_ratio: r.sim_time / r.wall_time.max(1e-9) })
}

/// The paper's Table 2 (MSE, rad²): PD, PID, PID + NN I, PID + NN II; joints 0–2.
pub const PAPER_TABLE2: [(&str, [f64; 3]); 4] = [
    ("PD", [0.1342, 0.0064, 0.0089]),
    ("PID", [0.0350, 0.0012, 0.0030]),
    ("PID + NN (Experiment I)", [0.0101, 0.0004, 0.0010]),
    ("PID + recurrent NN (Experiment II)", [0.0046, 0.0001, 0.0005]),
];

/// Everything measured.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct NewtonXuResults {
    /// The setup.
    pub setup: Sm2Setup,
    /// PD, PID, Exp. I, Exp. II (literal filter), and the variants.
    pub runs: Vec<ControllerRun>,
    /// The Tsuji–Ito arm at 1 kHz.
    pub rigid: RigidResults,
    /// Wall seconds of the four paper controllers together (training included).
    pub four_controller_wall: f64,
    /// The variant calibrated on the paper's PD row.
    pub calibrated: calibrated::Calibrated,
    /// The paper's dual rate: PID at 40 Hz alone, and with the networks at 25 Hz.
    #[serde(default)]
    pub dual_rate: Vec<ControllerRun>,
    /// Faults injected into the trained Experiment I loop.
    #[serde(default)]
    pub faults: Vec<faults::FaultRun>,
    /// Fig. 6: the training scheme's moves with and without the critical-difference rule.
    #[serde(default)]
    pub endpoints: training::EndpointSpread,
    /// The loop-tick goal's integrator: its accuracy over the test sequence and Experiment I
    /// run on it.
    #[serde(default)]
    pub imex: Option<ImexCheck>,
}

/// The plant on ImexEuler at 20 ms — what the loop-tick goal names — against RK4: how far its
/// trajectory strays from a fine RK4's over the report's own test sequence (PID driving), and
/// Experiment I run on it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ImexCheck {
    /// Largest |q − q_fine| over the test sequence and joints, rad: ImexEuler at 20 ms.
    pub imex_max_rad: f64,
    /// The same for the report's RK4 at 1 ms.
    pub rk4_max_rad: f64,
    /// The fine reference's step, s (RK4).
    pub fine_step: f64,
    /// Experiment I with the plant on ImexEuler at 20 ms.
    pub run: ControllerRun,
}

/// [`ImexCheck`] on the setup `s`.
///
/// # Errors
/// From the plant and the controllers.
pub fn imex_check(s: &Sm2Setup, seed: u64) -> Result<ImexCheck> {
    let fine_step = 1e-4;
    let trace = |integrator, max_step| -> Result<Vec<f64>> {
        let setup = Sm2Setup { integrator, max_step, ..s.clone() };
        let mut c = pid(&setup, true)?;
        let mut test = sm2_test_sequence(&setup)?;
        let len = test.duration();
        Ok(run_on_sm2(&mut c, &mut test, &setup, len, true, seed)?.log.q)
    };
    let fine = trace(Integrator::Rk4, fine_step)?;
    let off = |q: &[f64]| q.iter().zip(&fine).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let imex_max_rad = off(&trace(Integrator::ImexEuler, 0.02)?);
    let rk4_max_rad = off(&trace(Integrator::Rk4, 1e-3)?);
    let setup = Sm2Setup { integrator: Integrator::ImexEuler, max_step: 0.02, ..s.clone() };
    let run =
        sm2_controller("PID + NN (Experiment I), plant on ImexEuler at 20 ms", &setup, 2, seed)?;
    Ok(ImexCheck { imex_max_rad, rk4_max_rad, fine_step, run })
}

/// Runs the experiment.
pub fn run(ctx: &Context<'_>) -> Result<NewtonXuResults> {
    use rayon::prelude::*;
    let mut setup = Sm2Setup::default();
    if ctx.scale == Scale::Smoke {
        // 10 s of training, a two-move test, one round of the calibration search.
        (setup.train_time, setup.test_moves) = (10.0, 2);
    }
    let kinds: Vec<(&str, u8)> = vec![
        ("PD", 0),
        ("PID", 1),
        ("PID + NN (Experiment I)", 2),
        ("PID + recurrent NN, (1 − z⁻¹²)/12 literal (Experiment II)", 4),
        ("PID + recurrent NN, 12 · (1 − z⁻¹²)/12 scaled", 3),
        ("PID + recurrent NN, z⁻¹ (the paper's failed variant)", 5),
    ];
    ctx.progress.stage("newton-xu: SM² controllers and the Tsuji–Ito arm", kinds.len() as u64 + 1);
    let runs: Vec<ControllerRun> = kinds
        .par_iter()
        .map(|&(label, k)| {
            let r = sm2_controller(label, &setup, k, ctx.seed);
            ctx.progress.advance(1);
            r
        })
        .collect::<Result<_>>()?;
    let rigid = tsuji_arm(ctx.seed, ctx.scale.pick(300.0, 5.0))?;
    ctx.progress.advance(1);
    let four_controller_wall = runs.iter().take(4).map(|r| r.wall_time).sum();
    let calibrated = calibrated::calibrate_in(&setup, ctx.seed, ctx.scale.pick(3, 1))?;
    let faults = faults::faults(&setup, ctx.seed, setup.train_time)?;
    let endpoints = training::endpoint_spread(ctx.scale.pick(4000, 400), ctx.seed)?;
    let imex = Some(imex_check(&setup, ctx.seed)?);
    let dual_rate = dual_rate(&setup, ctx.seed)?;
    Ok(NewtonXuResults {
        setup,
        dual_rate,
        runs,
        rigid,
        four_controller_wall,
        calibrated,
        faults,
        endpoints,
        imex,
    })
}

fn total(v: &[f64]) -> f64 {
    v.iter().sum()
}

/// Turns the results into a report.
pub fn report(r: &NewtonXuResults) -> Report {
    let mut sec_fig = vec![Block::Text(
        "Reference (dashed) and arm position per joint along the test sequence.".into(),
    )];
    sec_fig.extend(fig9(r));
    Report {
        name: NAME.into(),
        title: TITLE.into(),
        summary: summary_text(r),
        sections: vec![
            Section {
                heading: "Table 2".into(),
                blocks: vec![
                    Block::Text(setup_text(r)),
                    Block::Table(table2(r)),
                    Block::Table(reductions(r)),
                    Block::Text(findings_text(r)),
                    Block::Text(dual_rate_text(r)),
                    Block::Table(dual_rate_table(r)),
                ],
            },
            Section {
                heading: "Calibrated on the PD row".into(),
                blocks: vec![
                    Block::Text(calibrated_text(r)),
                    Block::Table(calibrated_table(r)),
                    Block::Table(calibrated_spread_table(r)),
                    Block::Text(friction_split_text(&r.calibrated)),
                    Block::Table(friction_split_table(&r.calibrated)),
                ],
            },
            Section {
                heading: "Learning curves".into(),
                blocks: vec![Block::Figure(curves(r)), Block::Table(speed(r))],
            },
            Section {
                heading: "§4.1: the feedback signal as the networks learn".into(),
                blocks: vec![
                    Block::Text(training::feedback_text(r)),
                    Block::Table(training::feedback_table(r)),
                    Block::Figure(training::feedback_figure(r)),
                ],
            },
            Section {
                heading: "Fig. 6: the training moves and the critical difference".into(),
                blocks: training::endpoint_blocks(&r.endpoints),
            },
            Section { heading: "Fig. 9: tracking on the test sequence".into(), blocks: sec_fig },
            Section {
                heading: "The Tsuji–Ito direct-drive arm at 1 kHz".into(),
                blocks: vec![Block::Text(rigid_text(r)), Block::Table(rigid_table(r))],
            },
            Section {
                heading: "Faults in the loop".into(),
                blocks: vec![Block::Text(faults_text(r)), Block::Table(faults_table(r))],
            },
        ],
        claims: claims(r),
        key_figure: Some("learning_curves".into()),
    }
}

/// Newton & Xu's headline claims for the front page, each against our run: the reductions
/// the paper's text quotes (their numbers from its Table 2), PID + NN below PID on the plant
/// calibrated to its PD row, and the feedback's fall as the networks learn.
pub fn claims(r: &NewtonXuResults) -> Vec<Claim> {
    const PAPER: &str = "Newton & Xu, Table 2";
    let cut = |a: usize, b: usize| {
        (reduction(&mse_of(r, a), &mse_of(r, b)), reduction(&paper_of(a), &paper_of(b)))
    };
    let pct = |v: f64| format!("{v:.0} %");
    let mut out = Vec::new();
    // The paper's text quotes its own round figures beside the table's.
    for (a, b, what, text) in [
        (1, 0, "Integral action (PID) cuts PD's test error", 74),
        (2, 1, "Learned feedforward (PID + NN) cuts PID's test error", 85),
        (3, 2, "The recurrent layer (Experiment II) cuts Experiment I's test error", 50),
    ] {
        let (ours, paper) = cut(a, b);
        let c = Claim::stated(
            PAPER,
            format!("{what} by {:.0} % (mean over joints of Table 2)", paper),
            format!("{} (its text: {text} %)", pct(paper)),
            pct(ours),
            ours > 0.0,
            "Table 2",
        )
        .with_numbers(paper, ours, Better::Higher);
        out.push(if ours > 0.0 { c } else { c.because(findings_text(r)) });
    }
    if let (Some(p), Some(n)) = (r.calibrated.runs.get(1), r.calibrated.runs.get(2)) {
        let paper = PAPER_TABLE2[2].1[0] / PAPER_TABLE2[1].1[0];
        let ours = n.mse[0] / p.mse[0];
        let c = Claim::stated(
            PAPER,
            "On the plant as the paper's PD row shows it, PID + NN is below PID on joint 0 \
             (MSE, PID + NN ÷ PID)",
            format!("{paper:.2}×"),
            format!("{ours:.2}×"),
            ours < 1.0,
            "Calibrated on the PD row",
        )
        .with_numbers(paper, ours, Better::Lower);
        out.push(if ours < 1.0 { c } else { c.because(friction_split_text(&r.calibrated)) });
    }
    if let Some(typical) = training::typical_decrease(r) {
        let c = Claim::stated(
            "Newton & Xu, §4.1",
            format!(
                "The feedback's share of the torque falls by {:.0} % as the networks learn",
                training::PAPER_DECREASE
            ),
            pct(training::PAPER_DECREASE),
            format!("{typical:.0} % (median over joints)"),
            typical > 0.0,
            "§4.1: the feedback signal as the networks learn",
        )
        .with_numbers(training::PAPER_DECREASE, typical, Better::Near);
        out.push(if typical > 0.0 { c } else { c.because(training::feedback_text(r)) });
    }
    out
}

/// The report's summary, decided by the runs: PID + NN against PID on the main plant (the
/// total, and any joint it leaves worse), and on the plant calibrated to the paper's PD row.
pub fn summary_text(r: &NewtonXuResults) -> String {
    let (pid, nn) = (mse_of(r, 1), mse_of(r, 2));
    let ratio = total(&pid) / total(&nn);
    let by = if ratio >= 10.0 {
        format!("falls by an order of magnitude or more ({ratio:.0}× lower)")
    } else if ratio > 1.0 {
        format!("falls {ratio:.1}×, less than an order of magnitude")
    } else {
        format!("does not fall ({:.1}× PID's)", 1.0 / ratio)
    };
    let worse = |a: &[f64], b: &[f64]| -> Vec<String> {
        (0..a.len().min(b.len()))
            .filter(|&j| b[j] > a[j])
            .map(|j| format!("joint {j} ({:.1}× PID's)", b[j] / a[j]))
            .collect()
    };
    let main = worse(&pid, &nn);
    let main = if main.is_empty() {
        "on every joint".to_string()
    } else {
        format!("though it is worse on {}", main.join(", "))
    };
    let cal = &r.calibrated.runs;
    let calibrated = match (cal.get(1), cal.get(2)) {
        (Some(p), Some(n)) => {
            let w = worse(&p.mse, &n.mse);
            let ct = total(&p.mse) / total(&n.mse);
            let change = if ct >= 1.0 {
                format!("{ct:.1}× lower")
            } else {
                format!("{:.1}× higher", 1.0 / ct)
            };
            if w.is_empty() {
                format!(
                    " On the plant calibrated to the paper's PD row the total is {change}, better on every joint."
                )
            } else {
                format!(
                    " On the plant calibrated to the paper's PD row the total is {change} and the networks leave {} \
                     worse than PID alone (the paper's PID + NN row is below its PID row on every joint).",
                    w.join(", ")
                )
            }
        }
        _ => String::new(),
    };
    format!(
        "On-line feedback-error learning beside PID on a flexible, high-friction arm: networks learn the feedforward \
         torque from the feedback signal alone. On the SM²-like arm the test MSE (sum over joints) {by} against PID, \
         {main}.{calibrated}"
    )
}

/// What the fault runs show, computed from them.
pub fn faults_text(r: &NewtonXuResults) -> String {
    let f = &r.faults;
    let bad: Vec<&str> = f
        .iter()
        .filter(|x| !x.finite || x.max_torque_share > 1.0 + 1e-12)
        .map(|x| x.fault.as_str())
        .collect();
    let tripped: Vec<&str> =
        f.iter().filter(|x| x.guard_tripped).map(|x| x.fault.as_str()).collect();
    let unrecovered: Vec<&str> =
        f.iter().filter(|x| x.recovery.is_none()).map(|x| x.fault.as_str()).collect();
    let limits = if bad.is_empty() {
        "every torque sent stayed finite (and within its limit, which holds by construction: the \
         controller clamps to it)"
            .to_string()
    } else {
        format!("the torque left its limits or was not finite under: {}", bad.join("; "))
    };
    let guard = if tripped.is_empty() {
        "the divergence guard did not trip (readings that are not finite are replaced by the last finite one, and \
         nothing is learnt from such a tick)"
            .to_string()
    } else {
        format!(
            "the divergence guard tripped under: {} (learning frozen, PID alone from then on)",
            tripped.join("; ")
        )
    };
    let back = if unrecovered.is_empty() {
        "after every fault the arm came back within 0.01 rad of the fault-free run".to_string()
    } else {
        format!(
            "the arm did not come back within 0.01 rad of the fault-free run after: {}",
            unrecovered.join("; ")
        )
    };
    format!(
        "Experiment I trained for {:.0} s, then each fault injected {FAULT_AT:.0} s into a {RUN:.0} s copy of the trained loop and \
         compared tick by tick with the same copy without it (same trajectory and sensor noise). \
         Under {} faults {limits}; \
         {guard}; {back}.",
        r.setup.train_time,
        f.len()
    )
}

fn faults_table(r: &NewtonXuResults) -> Table {
    let opt = |v: Option<f64>| v.map_or(Cell::text("not within the run"), |x| Cell::Num(x, 3));
    Table {
        name: "faults".into(),
        caption: "Faults in the trained Experiment I loop".into(),
        columns: vec![
            "fault".into(),
            "lasts, s".into(),
            "torque finite".into(),
            "largest torque / limit".into(),
            "guard tripped".into(),
            "peak deviation (rad)".into(),
            "back within 0.01 rad after, s".into(),
            "tracking RMS, last 10 s (× fault-free)".into(),
        ],
        rows: r
            .faults
            .iter()
            .map(|x| {
                vec![
                    Cell::text(&x.fault),
                    Cell::Num(x.duration, 3),
                    Cell::text(if x.finite { "yes" } else { "**no**" }),
                    Cell::Num(x.max_torque_share, 3),
                    Cell::text(if x.guard_tripped { "yes" } else { "no" }),
                    Cell::Num(x.peak_deviation, 3),
                    opt(x.recovery),
                    Cell::Num(x.tracking_ratio, 3),
                ]
            })
            .collect(),
    }
}

/// The calibrated variant beside the paper: ours, the paper's, and ours / paper per joint.
/// The calibrated PID + NN row over further seeds: per joint the median, least and largest,
/// beside PID's and the paper's.
fn calibrated_spread_table(r: &NewtonXuResults) -> Table {
    let c = &r.calibrated;
    let pid = c.runs.get(1).map(|x| x.mse.clone()).unwrap_or_default();
    let rows = (0..3)
        .map(|j| {
            let mut v: Vec<f64> = c.spread.iter().filter_map(|m| m.get(j).copied()).collect();
            v.sort_by(f64::total_cmp);
            let at = |i: usize| v.get(i).copied().unwrap_or(f64::NAN);
            let worse = v.iter().filter(|x| pid.get(j).is_some_and(|p| *x > p)).count();
            vec![
                Cell::Int(j as i64),
                Cell::Num(at(v.len() / 2), 3),
                Cell::Num(at(0), 3),
                Cell::Num(at(v.len().saturating_sub(1)), 3),
                Cell::Int(worse as i64),
                Cell::Num(pid.get(j).copied().unwrap_or(f64::NAN), 3),
                Cell::Num(PAPER_TABLE2[2].1[j], 3),
            ]
        })
        .collect();
    Table {
        name: "calibrated_spread".into(),
        caption: format!(
            "Calibrated plant: PID + NN's test MSE (rad²) over {} further seeds (networks, training moves, sensor noise)",
            c.spread.len()
        ),
        columns: ["joint", "median", "least", "largest", "seeds worse than PID", "PID", "paper PID + NN"]
            .map(String::from)
            .to_vec(),
        rows,
    }
}

/// The calibrated plant with one base-joint friction term at a time put back: PD (and its
/// misfit, what the search minimises), PID and PID + NN on joint 0.
fn friction_split_table(c: &calibrated::Calibrated) -> Table {
    let rows = c
        .friction_split
        .iter()
        .map(|k| {
            let mut v: Vec<f64> = k.learning.iter().filter_map(|m| m.first().copied()).collect();
            v.sort_by(f64::total_cmp);
            vec![
                Cell::text(&k.label),
                Cell::Num(k.viscous, 3),
                Cell::Num(k.coulomb, 3),
                Cell::Num(k.pd.first().copied().unwrap_or(f64::NAN), 3),
                Cell::Num(k.pd_misfit, 2),
                Cell::Num(k.pid.first().copied().unwrap_or(f64::NAN), 3),
                Cell::Num(v.get(v.len() / 2).copied().unwrap_or(f64::NAN), 3),
                Cell::Num(k.median_ratio(0), 2),
                Cell::Int(k.worse(0) as i64),
            ]
        })
        .collect();
    Table {
        name: "calibrated_friction".into(),
        caption: format!(
            "Joint 0 on the calibrated plant with one of its friction terms put back to the model's \
             value: test MSE (rad²), PD's misfit to the paper's PD row (what the search minimises), \
             PID + NN's median over {} seeds",
            c.friction_split.first().map_or(0, |k| k.learning.len())
        ),
        columns: [
            "base joint",
            "viscous ×",
            "Coulomb ×",
            "PD j0",
            "PD misfit",
            "PID j0",
            "PID + NN j0, median",
            "÷ PID",
            "seeds worse than PID",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    }
}

/// Why joint 0 learns or not on the calibrated plant, from [`calibrated::Calibrated`]'s
/// friction split: which term, put back to the model's value, lets it learn; what its Coulomb
/// level asks of PD; whether the PD row the search fits tells the terms apart.
pub fn friction_split_text(c: &calibrated::Calibrated) -> String {
    let [calibrated, coulomb_back, viscous_back] = match &c.friction_split[..] {
        [a, b, d] => [a, b, d],
        _ => return String::new(),
    };
    let b = &c.base_joint;
    let describe = |k: &calibrated::FrictionCase| {
        format!(
            "{:.2}× PID's ({} of {} seeds worse)",
            k.median_ratio(0),
            k.worse(0),
            k.learning.len()
        )
    };
    let learns = |k: &calibrated::FrictionCase| k.median_ratio(0) < 1.0;
    let verdict = match (learns(calibrated), learns(coulomb_back), learns(viscous_back)) {
        (false, true, false) => "The Coulomb term is what stops joint 0 learning",
        (false, false, true) => "The viscous term is what stops joint 0 learning",
        (false, true, true) => "Either term put back lets joint 0 learn",
        (false, false, false) => "Neither term put back alone lets joint 0 learn",
        (true, ..) => "Joint 0 learns on the calibrated plant",
    };
    let stick = b.breakaway_error();
    let sticks = if stick > b.largest_move {
        format!(
            "PD alone balances it only at a {stick:.1} rad error, {:.0}× the largest test move on the \
             joint ({:.2} rad): the joint sticks until the integral has wound up, then slips",
            stick / b.largest_move,
            b.largest_move
        )
    } else {
        format!(
            "PD balances it at a {stick:.2} rad error, within the largest test move on the joint ({:.2} rad)",
            b.largest_move
        )
    };
    let (m0, m1, m2) = (calibrated.pd_misfit, coulomb_back.pd_misfit, viscous_back.pd_misfit);
    let tells = if (m0 - m1).abs() < 0.1 && (m0 - m2).abs() < 0.1 {
        "cannot tell the terms apart"
    } else {
        "tells the terms apart"
    };
    format!(
        "Why joint 0 does not follow the paper's PID + NN row here. {verdict}: PID + NN's median \
         joint-0 error is {} as calibrated (viscous and Coulomb ×{:.2}), {} with the Coulomb term \
         at the model's value (viscous kept), {} with the viscous term at the model's value \
         (Coulomb kept); the paper's PID + NN row is {:.2}× its PID row. The calibrated Coulomb \
         level is {:.1} N·m against a PD gain of {:.2} N·m/rad: {sticks}. The PD row the search \
         fits {tells}: its misfit is {m0:.3} as calibrated, {m1:.3} with the Coulomb term at the \
         model's value, {m2:.3} with the viscous term at it (a smaller misfit is a closer match).",
        describe(calibrated),
        calibrated.viscous,
        describe(coulomb_back),
        describe(viscous_back),
        PAPER_TABLE2[2].1[0] / PAPER_TABLE2[1].1[0],
        b.coulomb,
        b.kp,
    )
}

fn calibrated_table(r: &NewtonXuResults) -> Table {
    let c = &r.calibrated;
    let rows = c
        .runs
        .iter()
        .zip(&PAPER_TABLE2)
        .map(|(run, (_, paper))| {
            let mut row = vec![Cell::text(&run.label)];
            row.extend(run.mse.iter().map(|v| Cell::Num(*v, 3)));
            row.extend(paper.iter().map(|v| Cell::Num(*v, 3)));
            row.extend(run.mse.iter().zip(paper).map(|(m, p)| Cell::Num(m / p, 2)));
            row
        })
        .collect();
    Table {
        name: "calibrated".into(),
        caption: format!(
            "Calibrated on the PD row (base-joint friction ×{:.2}, gain scales {:.3}, {:.3}, {:.3}; {} PD runs \
             searched): test MSE per joint (rad²) beside the paper's, and ours / paper",
            c.base_friction, c.gains[0], c.gains[1], c.gains[2], c.evaluations
        ),
        columns: ["controller", "ours j0", "ours j1", "ours j2", "paper j0", "paper j1", "paper j2", "ratio j0", "ratio j1", "ratio j2"]
            .map(String::from)
            .to_vec(),
        rows,
    }
}

/// Where the calibrated model predicts the paper's other rows (within a factor of two) and
/// where not; whether the PD row itself was matched within 15 %.
pub fn calibrated_text(r: &NewtonXuResults) -> String {
    let c = &r.calibrated;
    let within = c.pd_within_15();
    let pd = if within.iter().all(|w| *w) {
        "The search matches the paper's PD row within 15 % on every joint".to_string()
    } else {
        let off: Vec<String> = (0..3)
            .filter(|&j| !within[j])
            .map(|j| {
                format!("joint {j} ({:.2}× the paper's)", c.runs[0].mse[j] / PAPER_TABLE2[0].1[j])
            })
            .collect();
        format!("The search does not match the paper's PD row within 15 % on {}", off.join(", "))
    };
    let mut hits = Vec::new();
    let mut misses = Vec::new();
    for (run, (_, paper)) in c.runs.iter().zip(&PAPER_TABLE2).skip(1) {
        for j in 0..3 {
            let ratio = run.mse[j] / paper[j];
            let cell = format!("{} j{j} ({ratio:.2}×)", run.label);
            if (0.5..=2.0).contains(&ratio) {
                hits.push(cell);
            } else {
                misses.push(cell);
            }
        }
    }
    let list = |v: &[String]| if v.is_empty() { "none".to_string() } else { v.join(", ") };
    // One run's digits of the learning row are one draw: the spread over further seeds.
    let spread = match c.runs.get(1) {
        Some(pid) if !c.spread.is_empty() => {
            let per: Vec<String> = (0..3)
                .map(|j| {
                    let v: Vec<f64> = c.spread.iter().filter_map(|m| m.get(j).copied()).collect();
                    let (lo, hi) =
                        v.iter().fold((f64::INFINITY, 0.0f64), |(l, h), x| (l.min(*x), h.max(*x)));
                    let worse = v.iter().filter(|x| **x > pid.mse[j]).count();
                    format!(
                        "joint {j} {lo:.2e}–{hi:.2e} ({worse} of {} worse than PID's {:.2e})",
                        v.len(),
                        pid.mse[j]
                    )
                })
                .collect();
            format!(
                " Over {} further seeds the PID + NN row spans {}.",
                c.spread.len(),
                per.join("; ")
            )
        }
        _ => String::new(),
    };
    format!(
        "{pd} (base-joint friction ×{:.2}; gain scales {:.3}, {:.3}, {:.3} on joints 0–2). With that plant and \
         those gains unchanged, the \
         other rows are predicted within a factor of two of the paper's for: {}; not for: {}.{spread}",
        c.base_friction,
        c.gains[0],
        c.gains[1],
        c.gains[2],
        list(&hits),
        list(&misses)
    )
}

/// Table 2: ours beside the paper's.
/// The single 25 Hz loop's PID and PID + NN rows beside the dual rate's, with each PID + NN
/// row's reduction of its own PID's total.
fn dual_rate_table(r: &NewtonXuResults) -> Table {
    let single: Vec<&ControllerRun> = r.runs.iter().skip(1).take(2).collect();
    let dual: Vec<&ControllerRun> = r.dual_rate.iter().collect();
    let mut rows = Vec::new();
    for runs in [&single[..], &dual[..]] {
        let pid_total = runs.first().map_or(f64::NAN, |p| total(&p.mse));
        for run in runs {
            let mut row = vec![Cell::text(&run.label)];
            row.extend(run.mse.iter().map(|m| Cell::Num(*m, 3)));
            row.push(Cell::Num(total(&run.mse), 3));
            row.push(Cell::Num(100.0 * (1.0 - total(&run.mse) / pid_total), 3));
            rows.push(row);
        }
    }
    Table {
        name: "dual_rate".into(),
        caption: "The single 25 Hz loop and the paper's dual rate (PID at 40 Hz, networks at 25 Hz): test MSE \
                  per joint (rad²), the total, and the total's reduction from the same loop's PID (%)"
            .into(),
        columns: ["controller", "j0", "j1", "j2", "total", "below PID, %"].map(String::from).to_vec(),
        rows,
    }
}

/// What the dual rate changes, from the runs: each loop's PID + NN reduction of its own PID's
/// total, and the joints it leaves worse.
pub fn dual_rate_text(r: &NewtonXuResults) -> String {
    let (Some(pid1), Some(nn1), Some(pid2), Some(nn2)) =
        (r.runs.get(1), r.runs.get(2), r.dual_rate.first(), r.dual_rate.get(1))
    else {
        return String::new();
    };
    let cut =
        |nn: &ControllerRun, pid: &ControllerRun| 100.0 * (1.0 - total(&nn.mse) / total(&pid.mse));
    let worse = |nn: &ControllerRun, pid: &ControllerRun| -> String {
        let w: Vec<String> =
            (0..3).filter(|&j| nn.mse[j] > pid.mse[j]).map(|j| format!("joint {j}")).collect();
        if w.is_empty() {
            "every joint better".into()
        } else {
            format!("{} worse", w.join(", "))
        }
    };
    let (c1, c2) = (cut(nn1, pid1), cut(nn2, pid2));
    let compare = if (c2 - c1).abs() < 5.0 {
        "about as much as"
    } else if c2 > c1 {
        "more than"
    } else {
        "less than"
    };
    format!(
        "The paper ran its PID at 40 Hz and its networks at 25 Hz; Table 2 here runs both at 25 Hz. At the dual \
         rate PID + NN cuts its PID's total error by {c2:.0} % ({}), {compare} on the single 25 Hz loop ({c1:.0} %, \
         {}); PID alone at 40 Hz has a total of {:.2e} rad² against {:.2e} at 25 Hz.",
        worse(nn2, pid2),
        worse(nn1, pid1),
        total(&pid2.mse),
        total(&pid1.mse),
    )
}

fn table2(r: &NewtonXuResults) -> Table {
    let mut rows = Vec::new();
    for (k, run) in r.runs.iter().enumerate() {
        let paper = PAPER_TABLE2.get(k).filter(|_| k < 4);
        let mut row = vec![Cell::text(&run.label)];
        for j in 0..3 {
            row.push(Cell::Num(run.mse[j], 3));
        }
        for j in 0..3 {
            row.push(paper.map_or(Cell::Empty, |p| Cell::Num(p.1[j], 3)));
        }
        row.push(Cell::text(if run.diverged { "guard tripped" } else { "" }));
        rows.push(row);
    }
    Table {
        name: "table2".into(),
        caption: "Table 2: test-sequence MSE per joint (rad²), learning off, beside the paper's"
            .into(),
        columns: [
            "controller",
            "ours j0",
            "ours j1",
            "ours j2",
            "paper j0",
            "paper j1",
            "paper j2",
            "note",
        ]
        .iter()
        .map(|c| c.to_string())
        .collect(),
        rows,
    }
}

/// The mean over joints of the percentage by which `a` is below `b`.
fn reduction(a: &[f64], b: &[f64]) -> f64 {
    let v: Vec<f64> = a.iter().zip(b).map(|(x, y)| 100.0 * (1.0 - x / y)).collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// Our test MSE per joint of run `k`.
fn mse_of(r: &NewtonXuResults, k: usize) -> Vec<f64> {
    r.runs[k].mse.clone()
}

/// The paper's Table 2 row `k`.
fn paper_of(k: usize) -> Vec<f64> {
    PAPER_TABLE2[k].1.to_vec()
}

/// The reductions the paper's text quotes.
fn reductions(r: &NewtonXuResults) -> Table {
    Table {
        name: "reductions".into(),
        caption: "MSE reductions, mean over the three joints (%)".into(),
        columns: vec![
            "comparison".into(),
            "ours".into(),
            "paper (text)".into(),
            "paper (Table 2)".into(),
        ],
        rows: vec![
            vec![
                Cell::text("PID vs PD"),
                Cell::Num(reduction(&mse_of(r, 1), &mse_of(r, 0)), 3),
                Cell::text("74"),
                Cell::Num(reduction(&paper_of(1), &paper_of(0)), 3),
            ],
            vec![
                Cell::text("NN (I) vs PID"),
                Cell::Num(reduction(&mse_of(r, 2), &mse_of(r, 1)), 3),
                Cell::text("85"),
                Cell::Num(reduction(&paper_of(2), &paper_of(1)), 3),
            ],
            vec![
                Cell::text("NN (I) vs PD"),
                Cell::Num(reduction(&mse_of(r, 2), &mse_of(r, 0)), 3),
                Cell::text("96"),
                Cell::Num(reduction(&paper_of(2), &paper_of(0)), 3),
            ],
            vec![
                Cell::text("Exp. II vs Exp. I"),
                Cell::Num(reduction(&mse_of(r, 3), &mse_of(r, 2)), 3),
                Cell::text("50"),
                Cell::Num(reduction(&paper_of(3), &paper_of(2)), 3),
            ],
        ],
    }
}

/// Fig. 9: reference and measured position per joint on the test sequence.
fn fig9(r: &NewtonXuResults) -> Vec<Block> {
    let mut fig9 = Vec::new();
    for (k, run) in r.runs.iter().take(4).enumerate() {
        for j in 0..3 {
            let reference = run.trace.iter().map(|(t, q, _)| (*t, q[j])).collect();
            let measured = run.trace.iter().map(|(t, _, q)| (*t, q[j])).collect();
            fig9.push(Block::Figure(Figure {
                name: format!("fig9_{k}_joint{j}"),
                caption: format!("Fig. 9: {} — joint {j}, reference vs measured", run.label),
                x_label: "t (s)".into(),
                y_label: "joint angle (rad)".into(),
                series: vec![
                    Series { label: "reference".into(), style: Style::Dashed, points: reference },
                    Series::line("arm", measured),
                ],
                ..Figure::default()
            }));
        }
    }
    fig9
}

/// Test MSE against training time.
fn curves(r: &NewtonXuResults) -> Figure {
    let s = &r.setup;
    Figure {
        name: "learning_curves".into(),
        caption: "Test-sequence MSE (sum over joints) against simulated training time".into(),
        x_label: "training time (s)".into(),
        y_label: "MSE (rad²)".into(),
        log_y: true,
        series: r
            .runs
            .iter()
            .filter(|x| !x.learning_curve.is_empty())
            .map(|x| {
                Series::line(
                    &x.label,
                    x.learning_curve.iter().map(|(t, v)| (*t, total(v))).collect(),
                )
            })
            .chain(std::iter::once(Series {
                label: "PID".into(),
                style: Style::Dashed,
                points: vec![(0.0, total(&mse_of(r, 1))), (s.train_time, total(&mse_of(r, 1)))],
            }))
            .collect(),
        ..Figure::default()
    }
}

/// Simulated / wall time per run.
fn speed(r: &NewtonXuResults) -> Table {
    Table {
        name: "speed".into(),
        caption: "Simulated time / wall time of each run (training and test runs included; \
                  wall time while the other runs, and `reproduce`'s other experiments, share the \
                  cores — `RAYON_NUM_THREADS=1` runs each alone)"
            .into(),
        columns: vec!["controller".into(), "wall (s)".into(), "simulated / wall".into()],
        rows: r
            .runs
            .iter()
            .map(|x| {
                vec![Cell::text(&x.label), Cell::Num(x.wall_time, 3), Cell::Num(x.speed_ratio, 3)]
            })
            .collect(),
    }
}

/// The Tsuji–Ito arm's MSE table.
fn rigid_table(r: &NewtonXuResults) -> Table {
    Table {
        name: "tsuji_arm".into(),
        caption: format!(
            "Tsuji–Ito arm at 1 kHz: test MSE per joint (rad²) after {} s of training",
            r.rigid.train_time
        ),
        columns: vec!["controller".into(), "joint 0".into(), "joint 1".into()],
        rows: r
            .rigid
            .mse
            .iter()
            .map(|(l, v)| vec![Cell::text(l), Cell::Num(v[0], 3), Cell::Num(v[1], 3)])
            .collect(),
    }
}

/// The set-up.
fn setup_text(r: &NewtonXuResults) -> String {
    let s = &r.setup;
    format!(
        "The SM²-like arm (`neuromotor models`: flexible joints and high friction, gravity compensated; its modes and its \
         friction's share of the drive effort are measured by the dynamics experiment) under \
         control at {} Hz; sensors: noise, encoder quantization, a {} Hz low-pass filter. \
         PID gains kp = {:?}, kd = {:?}, ki = {:?} with a {}-tick moving-sum integral. Each \
         network: the five Table 1 inputs \
         scaled to |x| < 1 from an exploratory motion, 13 and 20 tanh units, linear output, \
         initial weights |w| < 0.05, output \
         rate {} (hidden layers 0.2 of it, ×5 for the first 20 s), taught by the PD part of the \
         feedback. Training: {} simulated \
         seconds of the stochastic scheme (polar workspace θ ∈ ±60°, φ ∈ ±0.5 rad, R ∈ [0.6, 1.25] \
         m, critical differences \
         0.35 rad, velocity bounds 0.35/0.35/0.45 rad/s); then the fixed {}-move test sequence \
         with learning off (every \
         run checks that the test changed no weight).",
        1.0 / s.dt, s.lowpass_hz, s.kp, s.kd, s.ki, s.window, s.learning_rate, s.train_time, s.test_moves
    )
}

/// The run of `label`'s prefix.
fn run_named<'a>(r: &'a NewtonXuResults, prefix: &str) -> Option<&'a ControllerRun> {
    r.runs.iter().find(|c| c.label.starts_with(prefix))
}

/// The goal for a control step, × the paper's real time.
pub const SPEED_GOAL: f64 = 10_000.0;

/// What reproduces and what does not; each clause decided by the run.
pub fn findings_text(r: &NewtonXuResults) -> String {
    let (pid, nn, rec) = (
        reduction(&mse_of(r, 1), &mse_of(r, 0)),
        reduction(&mse_of(r, 2), &mse_of(r, 1)),
        -reduction(&mse_of(r, 3), &mse_of(r, 2)),
    );
    let verdict = |ok: bool| if ok { "reproduces" } else { "does not reproduce" };
    let recurrent = if rec <= -25.0 {
        format!(
            "the recurrent copy of Experiment II reproduces the paper's gain: {rec:+.0} % \
            against Experiment I (paper: −50 %)"
        )
    } else {
        format!(
            "the recurrent copy of Experiment II does not: {rec:+.0} % against Experiment I (paper: −50 %), the literal \
             (1 − z⁻¹²)/12 ending near Experiment I"
        )
    };
    let scaled = match run_named(r, "PID + recurrent NN, 12 ·") {
        Some(c) if c.diverged => "; the ×12 scaled copy — whose inputs are twelve times larger — drove its network past the \
             divergence guard at the common learning rate (the guard froze learning and the arm \
             finished on PID alone, as \
             designed)"
            .to_string(),
        Some(c) => format!(
            "; the ×12 scaled copy trained without tripping the divergence guard ({:+.0} % against \
                Experiment I)",
            -reduction(&c.mse, &mse_of(r, 2))
        ),
        None => String::new(),
    };
    let speed = r.runs.get(2).map_or(f64::NAN, |c| c.speed_ratio);
    // The goal names the plant on ImexEuler at 20 ms: its verdict is that run's, beside the
    // report's RK4 plant and the integrator's measured accuracy.
    let (goal_speed, tick) = match &r.imex {
        Some(c) => (
            c.run.speed_ratio,
            format!(
                "{speed:.0}× the paper's real time on the report's RK4 plant (1 ms steps) and {:.0}× with the plant on \
                 ImexEuler at 20 ms, whose trajectory over the test sequence stays within \
                 {:.1e} rad of RK4 at {:.0e} s (the 1 ms RK4: {:.1e} rad)",
                c.run.speed_ratio, c.imex_max_rad, c.fine_step, c.rk4_max_rad
            ),
        ),
        None => (speed, format!("{speed:.0}× the paper's real time")),
    };
    format!(
        "Integral action cuts PD's error by {pid:.0} % (paper 74 %; the direction {}), and the learned feedforward cuts \
         PID's by {nn:.0} % (paper 85 %; {}), after {:.0} simulated seconds of training. Then \
         {recurrent}{scaled}. Absolute \
         MSEs differ from the paper's (our arm is a model and the test moves are our own draw of \
         their scheme); compare the ratios. \
         The four paper controllers take {:.1} s of wall time together, training included (goal < \
         10 s: {}); a control \
         step with three learning networks runs at {tick} (goal \
         {SPEED_GOAL:.0}× with the plant on ImexEuler at 20 ms: {}).",
        verdict(pid > 0.0),
        verdict(nn > 0.0),
        r.setup.train_time,
        r.four_controller_wall,
        if r.four_controller_wall < 10.0 { "met" } else { "not met" },
        if goal_speed >= SPEED_GOAL { "met" } else { "not met" },
    )
}

/// The Tsuji–Ito arm's result.
fn rigid_text(r: &NewtonXuResults) -> String {
    format!(
        "The rigid, fast direct-drive arm at 1 kHz with PD gains (60, 20) / (4, 1.5), random cycloidal moves, 300 s of training: \
         the network lowers PID's test MSE by a factor of {:.0} on joint 0 and {:.0} on joint 1 \
         (simulated/wall time {:.0}).",
        r.rigid.mse[1].1[0] / r.rigid.mse[2].1[0],
        r.rigid.mse[1].1[1] / r.rigid.mse[2].1[1],
        r.rigid.speed_ratio
    )
}

/// Registry entry point.
pub fn outcome(ctx: &Context<'_>) -> Result<Outcome> {
    let r = run(ctx)?;
    Ok(Outcome { report: report(&r), results: serde_json::to_value(&r)?, artifacts: vec![] })
}
