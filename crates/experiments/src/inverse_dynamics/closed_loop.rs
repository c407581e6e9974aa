//! The closed loop: fitted inverse-dynamics models as feedforward on the built-in 7-joint arm
//! (Tsuji & Ito learn the model for this), beside PD alone and computed torque with the exact
//! model, on held-out random moves.

use std::time::Instant;

use neuromotor_control::{
    motion_box, simulate, velocity_bounds, Adaptation, ArmSetup, ComputedTorque, Controller,
    Feedforward, JointBox, ModelFeedforward, Pid, PidGains, RandomMoves, RunConfig, Sequence,
    Trajectory, BANDWIDTH,
};
use neuromotor_invdyn::compare::{evaluate, Method, Settings};
use neuromotor_invdyn::fit::ModelFile;
use neuromotor_invdyn::log::ReadOptions;
use neuromotor_invdyn::{LayerSource, LayerSpec, Samples, Terms, TrainingRange, Tying};
use neuromotor_robot::{models, PlantConfig, RigidArm, SensorConfig};
use serde::{Deserialize, Serialize};

use crate::context::Context;
use crate::Result;

/// One controller on the held-out moves.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LoopRun {
    /// What drove the arm.
    pub controller: String,
    /// The fitted model's method, for a feedforward.
    pub method: Option<String>,
    /// RMS tracking error over the held-out moves, all joints, rad.
    pub rms: f64,
    /// RMS tracking error per joint, rad.
    pub per_joint: Vec<f64>,
    /// The model's held-out nMSE (mean over joints) on reference rows of the held-out moves.
    pub model_nmse: Option<f64>,
    /// The model's prediction time per tick, µs.
    pub predict_micros: Option<f64>,
    /// Fitting time, s.
    pub fit_seconds: Option<f64>,
}

/// The closed-loop part of the experiment.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ClosedLoop {
    /// Rows of the training log (reference states of the training moves, 100 Hz).
    pub rows: usize,
    /// Simulated seconds of the held-out moves.
    pub test_seconds: f64,
    /// Control rate, Hz.
    pub rate_hz: f64,
    /// PD, computed torque, then each model as feedforward over the PD.
    pub runs: Vec<LoopRun>,
}

/// The built-in 7-joint arm's set-up, its frictionless plant (so that its inverse dynamics is
/// the rigid-body model plus armature, which computed torque has exactly) and the moves.
struct Bench {
    setup: ArmSetup,
    gravity: nalgebra::Vector3<f64>,
    limits: Vec<(f64, f64)>,
    vmax: Vec<f64>,
}

impl Bench {
    fn new() -> Result<Bench> {
        let arm = models::seven_dof();
        let setup = ArmSetup::for_chain(arm.chain.clone(), &arm.gravity)?;
        let limits = motion_box(&setup.chain, &setup.home);
        let vmax = velocity_bounds(&setup.chain, 0.6);
        Ok(Bench { setup, gravity: arm.gravity, limits, vmax })
    }

    fn moves(&self, seed: u64, count: usize) -> Result<Sequence> {
        let m = RandomMoves::new(
            JointBox { limits: self.limits.clone() },
            &self.vmax,
            0.2,
            &self.setup.home,
            seed,
        )?;
        Ok(m.sequence(&self.setup.home, count)?)
    }

    fn plant(&self) -> Result<RigidArm> {
        let cfg = PlantConfig { gravity: self.gravity, friction: false, ..PlantConfig::default() };
        let mut p = RigidArm::new(self.setup.chain.clone(), cfg)?;
        let n = self.setup.chain.dof();
        neuromotor_robot::Plant::reset(&mut p, &self.setup.home, &vec![0.0; n])?;
        Ok(p)
    }

    /// The reference states of `moves` every `every` s and the torques the plant needs there.
    fn log(&self, mut moves: Sequence, every: f64) -> Result<Samples> {
        let chain = &self.setup.chain;
        let n = chain.dof();
        let mut ws = neuromotor_robot::Workspace::new(chain);
        let (mut q, mut qd, mut qdd, mut tau) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut s = Samples { dof: n, outputs: n, x: vec![], y: vec![] };
        let steps = (moves.duration() / every).floor() as usize;
        for k in 0..steps {
            moves.sample(k as f64 * every, &mut q, &mut qd, &mut qdd);
            neuromotor_robot::rnea(chain, &mut ws, &q, &qd, &qdd, &self.gravity, &mut tau)?;
            for j in 0..n {
                tau[j] += chain.joints()[j].armature() * qdd[j];
            }
            s.x.extend_from_slice(&q);
            s.x.extend_from_slice(&qd);
            s.x.extend_from_slice(&qdd);
            s.y.extend_from_slice(&tau);
        }
        Ok(s)
    }

    fn pd(&self) -> Result<Pid> {
        let g = &self.setup.gains;
        let n = g.kp.len();
        Ok(Pid::new(PidGains { ki: vec![0.0; n], ..g.clone() })?)
    }
}

/// The training log's sampling period, s (50 Hz).
const LOG_PERIOD: f64 = 0.02;

/// Training moves' seed and the held-out moves' (a seed of their own).
const TRAIN_SEED: u64 = 0x7d0f;
const TEST_SEED: u64 = 0x7e57;

fn rms_of(mse: &[f64]) -> (f64, Vec<f64>) {
    (mse.iter().sum::<f64>().sqrt(), mse.iter().map(|m| m.sqrt()).collect())
}

// Over 80 lines: the fits, then each controller's run in the table's order, sharing the bench.
/// Fits a GP, a preorganized model and LWPR (with `settings`, every choice on validation rows
/// of the training moves) on the reference states of random training moves, then drives the
/// arm along held-out moves with each as feedforward over the PD, beside PD alone, computed
/// torque with the exact model, and LWPR adapting on-line (after one pass of the training
/// moves).
///
/// # Errors
/// A fit or a run failed.
pub fn closed_loop(ctx: &Context<'_>, settings: &Settings) -> Result<ClosedLoop> {
    let b = Bench::new()?;
    let n = b.setup.chain.dof();
    let names: Vec<String> = b.setup.chain.joints().iter().map(|j| j.name.clone()).collect();
    let (train_moves, test_moves) = ctx.scale.pick((30, 6), (6, 2));
    let rate_hz = 1000.0;
    let log = b.log(b.moves(TRAIN_SEED, train_moves)?, LOG_PERIOD)?;
    let test_rows = b.log(b.moves(TEST_SEED, test_moves)?, LOG_PERIOD)?;
    let cut = log.len() * 8 / 10;
    let pick = |a: usize, z: usize| log.select(&(a..z).collect::<Vec<_>>());
    let (fit, val) = (pick(0, cut), pick(cut, log.len()));
    let test_duration = b.moves(TEST_SEED, test_moves)?.duration();
    let cfg = RunConfig {
        dt: 1.0 / rate_hz,
        duration: test_duration,
        sensors: SensorConfig::default(),
        log: false,
    };
    let run = |c: &mut dyn Controller| -> Result<(f64, Vec<f64>)> {
        let mut p = b.plant()?;
        let r = simulate(&mut p, c, &mut b.moves(TEST_SEED, test_moves)?, &cfg)?;
        Ok(rms_of(&r.mse))
    };
    let mut runs = Vec::new();
    let plain = |controller: &str, (rms, per_joint): (f64, Vec<f64>)| LoopRun {
        controller: controller.into(),
        method: None,
        rms,
        per_joint,
        model_nmse: None,
        predict_micros: None,
        fit_seconds: None,
    };
    runs.push(plain("PD alone", run(&mut b.pd()?)?));
    // Computed torque at the PD's closed-loop poles (kp/M_ii = ω², kd/M_ii = 2ω).
    let w = BANDWIDTH;
    let mut ct =
        ComputedTorque::new(b.setup.chain.clone(), b.gravity, &vec![w * w; n], &vec![2.0 * w; n])?;
    runs.push(plain("computed torque, exact model", run(&mut ct)?));
    let range = TrainingRange::of(&fit)?;
    // The preorganized network with the arm's own rigid-body layer (its URDF known, base
    // tying, armature columns, no friction columns: the plant has none), beside the generic
    // one.
    let rigid = Settings {
        layer: Some(LayerSpec {
            source: LayerSource::RigidBody {
                chain: Box::new(b.setup.chain.clone()),
                gravity: b.gravity.into(),
            },
            terms: Terms { armature: true, ..Terms::NONE },
            tying: Tying::Base,
            seed: settings.train.seed,
            prune_zero: false,
        }),
        ..settings.clone()
    };
    let fits = [
        (Method::Gp, settings, false),
        (Method::Preorganized, settings, false),
        (Method::Preorganized, &rigid, true),
        (Method::Lwpr, settings, false),
    ];
    for (method, settings, urdf) in fits {
        let o = evaluate(method, settings, &fit, Some(&val), &test_rows)?;
        ctx.progress.advance(1);
        let label =
            if urdf { "preorganized, the arm's rigid-body layer" } else { method.name(false) };
        let file =
            ModelFile::new(method.name(urdf), o.model, &ReadOptions::default(), range.clone())?
                .with_joints(Some(names.clone()))?;
        let mut model = ModelFeedforward::new(&file, &names)?;
        let micros = predict_micros(&mut model, &test_rows)?;
        let mut ff = Feedforward::with_pid(model.clone(), b.pd()?)?;
        let (rms, per_joint) = run(&mut ff)?;
        let nmse = o.nmse.iter().sum::<f64>() / n as f64;
        runs.push(LoopRun {
            controller: format!("{label} feedforward + PD"),
            method: Some(label.into()),
            rms,
            per_joint,
            model_nmse: Some(nmse),
            predict_micros: Some(micros),
            fit_seconds: Some(o.fit_seconds),
        });
        if method == Method::Lwpr {
            // On-line: the model adapts while the arm repeats the held-out moves; the second
            // pass is measured (learning on). These moves are then no longer held out from the
            // learner, which is what on-line learning is for.
            let mut ad = Feedforward::with_pid(model, b.pd()?)?
                .adapting(Adaptation { every: 2, forgetting: 1.0 })?;
            run(&mut ad)?;
            let (rms, per_joint) = run(&mut ad)?;
            runs.push(LoopRun {
                controller: "lwpr feedforward + PD, adapting on-line: the moves' second pass"
                    .into(),
                method: Some("lwpr".into()),
                rms,
                per_joint,
                model_nmse: None,
                predict_micros: None,
                fit_seconds: None,
            });
        }
    }
    Ok(ClosedLoop { rows: log.len(), test_seconds: test_duration, rate_hz, runs })
}

/// The model's mean time to predict one tick's torque over `rows`, µs.
fn predict_micros(model: &mut ModelFeedforward, rows: &Samples) -> Result<f64> {
    let n = rows.dof;
    let mut tau = vec![0.0; n];
    let t = Instant::now();
    for r in 0..rows.len() {
        let x = rows.row(r);
        model.torque(&x[..n], &x[n..2 * n], &x[2 * n..], &mut tau)?;
    }
    Ok(t.elapsed().as_secs_f64() * 1e6 / rows.len().max(1) as f64)
}
