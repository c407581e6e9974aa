//! Feedback-error learning on any arm, on our plant or on MuJoCo's (`neuromotor learn`, and the
//! `mujoco` experiment when built with the `mujoco` feature): the arm given the generic set-up
//! of [`ArmSetup::for_chain`], tested under PID alone along a held-out sequence of random
//! moves, trained on-line along other random moves, and tested again with its networks frozen.

use std::path::Path;

use nalgebra::Vector3;
use neuromotor_control::{
    motion_box, simulate, velocity_bounds, ArmSetup, Controller, FeatureEvaluator, Feedforward,
    Fel, FelConfig, JointBox, ModelFeedforward, Pid, RandomMoves, RunConfig,
};
use neuromotor_invdyn::fit::ModelFile;

/// How a feedforward model adapts on-line (re-exported for [`WithModel`]).
pub use neuromotor_control::Adaptation;
use neuromotor_robot::{
    models, Chain, FlexibleArm, InertiaPolicy, Plant, PlantConfig, RigidArm, RobotError,
    SensorConfig, UrdfOptions,
};
use serde::{Deserialize, Serialize};

use crate::Result;

/// Which simulator stands in for the arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantKind {
    /// Our plants: rigid, or flexible where the model has joint flexibility; RK4 at 1 ms.
    Ours,
    /// MuJoCo 3.17 (the `mujoco` feature): the same model compiled from URDF, RK4 at 1 ms,
    /// rigid; Coulomb friction as MuJoCo's dry-friction constraint.
    Mujoco,
}

impl PlantKind {
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            PlantKind::Ours => "ours",
            PlantKind::Mujoco => "mujoco",
        }
    }

    /// Whether this build can simulate it.
    pub fn available(self) -> bool {
        match self {
            PlantKind::Ours => true,
            PlantKind::Mujoco => cfg!(feature = "mujoco"),
        }
    }
}

/// An arm to learn on: its model under gravity, from a built-in model or a URDF.
#[derive(Debug, Clone)]
pub struct LearnArm {
    /// A short name (the built-in model's or the URDF robot's).
    pub name: String,
    /// The model.
    pub chain: Chain,
    /// Gravity of its world, m/s².
    pub gravity: Vector3<f64>,
}

impl LearnArm {
    /// A built-in model under its own gravity (zero for the planar and gravity-compensated
    /// ones).
    ///
    /// # Errors
    /// An unknown name.
    pub fn builtin(name: &str) -> Result<LearnArm> {
        let m = models::by_name(name)?;
        Ok(LearnArm { name: name.to_string(), chain: m.chain, gravity: m.gravity })
    }

    /// A URDF under −9.81 m/s² along z.
    ///
    /// # Errors
    /// The file cannot be read or is not a usable URDF (the message names the file and line).
    pub fn from_urdf(path: &Path) -> Result<LearnArm> {
        Ok(LearnArm::from_urdf_with(path, InertiaPolicy::Refuse)?.0)
    }

    /// [`LearnArm::from_urdf`] with a policy for inertias no real body has, and what the
    /// loader did that the file does not say.
    ///
    /// # Errors
    /// As [`LearnArm::from_urdf`].
    pub fn from_urdf_with(
        path: &Path,
        inertia: InertiaPolicy,
    ) -> Result<(LearnArm, Vec<neuromotor_robot::UrdfNote>)> {
        LearnArm::from_urdf_options(path, &UrdfOptions { inertia, ..UrdfOptions::default() })
    }

    /// [`LearnArm::from_urdf`] with the loader's every option: joints locked (a gripper's
    /// fingers held, what they carry lumped into the hand), a tip, the inertia policy.
    ///
    /// # Errors
    /// As [`LearnArm::from_urdf`]; a lock of a joint the file does not move or outside its
    /// limits (named).
    pub fn from_urdf_options(
        path: &Path,
        opt: &UrdfOptions,
    ) -> Result<(LearnArm, Vec<neuromotor_robot::UrdfNote>)> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| RobotError::Io { path: path.to_path_buf(), cause: e })?;
        let (chain, notes) = neuromotor_robot::parse_urdf_with_notes(&text, &file, opt)?;
        let arm = LearnArm {
            name: chain.name().to_string(),
            chain,
            gravity: Vector3::new(0.0, 0.0, -9.81),
        };
        Ok((arm, notes))
    }
}

/// Settings of a learning run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LearnConfig {
    /// The simulator.
    pub plant: PlantKind,
    /// Simulated seconds of on-line training.
    pub train_seconds: f64,
    /// Moves in the held-out test sequence.
    pub test_moves: usize,
    /// Control rate, Hz.
    pub rate_hz: f64,
    /// The networks' learning rate.
    pub learning_rate: f64,
    /// Seed of the training moves, the networks and the sensors (the test moves have their own).
    pub seed: u64,
}

impl Default for LearnConfig {
    /// 300 s of training at 250 Hz, learning rate 0.01, a 15-move test, our plant, seed 1.
    /// The rate and learning rate were chosen on the training runs' own error (seven-dof and
    /// reach5, seed 5; rates 25, 100, 250 Hz × learning rates 0.01, 0.003, 0.001), never on
    /// the test moves: at Newton & Xu's 25 Hz the generic 2 Hz gains cannot hold a 5- or
    /// 7-joint arm under gravity.
    fn default() -> Self {
        LearnConfig {
            plant: PlantKind::Ours,
            train_seconds: 300.0,
            test_moves: 15,
            rate_hz: 250.0,
            learning_rate: 0.01,
            seed: 1,
        }
    }
}

/// The seed of the held-out test moves: never that of the training moves.
pub const TEST_SEED: u64 = 0x7e57;

/// What a learning run measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearnResult {
    /// The arm's name.
    pub arm: String,
    /// Joints.
    pub dof: usize,
    /// The settings.
    pub config: LearnConfig,
    /// RMS tracking error per joint along the test moves under PID alone, rad.
    pub pid_rms: Vec<f64>,
    /// The same under PID + the trained (frozen) networks, rad.
    pub fel_rms: Vec<f64>,
    /// RMS tracking error per joint over the training run (learning on), rad.
    pub train_rms: Vec<f64>,
    /// `100 × (1 − Σ MSE(PID + NN) / Σ MSE(PID))` on the test moves.
    pub improvement_percent: f64,
    /// The networks' share of the torque on the test moves, `Σ|τ_net| / Σ(|τ_net| + |u|)`.
    pub network_share: f64,
    /// When (s of training) and on which joint the divergence guard switched the networks
    /// off, if it did: they then add nothing to the test.
    pub diverged: Option<(f64, usize)>,
    /// Simulated seconds of the test sequence.
    pub test_seconds: f64,
    /// Wall-clock seconds of the whole run.
    pub wall_seconds: f64,
    /// With a fitted model as feedforward: its method, and the RMS tracking error per joint
    /// along the test moves under the model + PID before any on-line learning, rad (the
    /// networks then learn what the model leaves, and `fel_rms` is model + PID + networks).
    #[serde(default)]
    pub feedforward: Option<(String, Vec<f64>)>,
}

fn rms(mse: &[f64]) -> Vec<f64> {
    mse.iter().map(|m| m.sqrt()).collect()
}

/// The plant of `kind` for `setup`'s arm under `gravity`, at rest at home.
///
/// # Errors
/// MuJoCo asked of a build without the `mujoco` feature; the plants' own refusals.
pub fn plant_of(
    kind: PlantKind,
    setup: &ArmSetup,
    gravity: &Vector3<f64>,
) -> Result<Box<dyn Plant>> {
    let n = setup.chain.dof();
    let mut p: Box<dyn Plant> = match kind {
        PlantKind::Ours => {
            let cfg = PlantConfig { gravity: *gravity, max_step: 1e-3, ..PlantConfig::default() };
            if setup.chain.joints().iter().any(|j| j.flexibility.is_some()) {
                Box::new(FlexibleArm::new(setup.chain.clone(), cfg)?)
            } else {
                Box::new(RigidArm::new(setup.chain.clone(), cfg)?)
            }
        }
        PlantKind::Mujoco => mujoco_plant(setup, gravity)?,
    };
    p.reset(&setup.home, &vec![0.0; n])?;
    Ok(p)
}

/// MuJoCo's compilation of the arm as we export it (so it sees exactly our masses, inertias
/// and friction, and no mesh files), armature set from our chain.
#[cfg(feature = "mujoco")]
fn mujoco_plant(setup: &ArmSetup, gravity: &Vector3<f64>) -> Result<Box<dyn Plant>> {
    let urdf = neuromotor_robot::to_urdf(&setup.chain);
    let g = [gravity.x, gravity.y, gravity.z];
    Ok(Box::new(neuromotor_robot::MujocoArm::with_gravity(&urdf, setup.chain.clone(), 1e-3, g)?))
}

#[cfg(not(feature = "mujoco"))]
fn mujoco_plant(_: &ArmSetup, _: &Vector3<f64>) -> Result<Box<dyn Plant>> {
    Err(RobotError::InvalidConfig {
        field: "plant",
        message: "this build has no MuJoCo: build with `--features mujoco` after \
                  `eval \"$(scripts/mujoco-setup.sh)\"`"
            .into(),
    }
    .into())
}

/// Runs the test–train–test protocol on `arm`.
///
/// # Errors
/// A settings value out of range, the plant refused (e.g. MuJoCo not built in), a diverging
/// plant or learner (named by the lower layers).
pub fn learn(arm: &LearnArm, cfg: &LearnConfig) -> Result<LearnResult> {
    learn_with(arm, cfg, None)
}

/// A fitted model as feedforward, and how it learns on-line.
#[derive(Debug, Clone, Copy)]
pub struct WithModel<'a> {
    /// The model file of `neuromotor fit`.
    pub file: &'a ModelFile,
    /// `None`: the networks learn what the model leaves (feedback-error learning on top);
    /// `Some`: the model itself adapts on-line under the PID, and no network learns.
    pub adapt: Option<Adaptation>,
}

// Over 80 lines: the protocol's runs in their order (PID test, model test, training, frozen
// test), each a few lines sharing the set-up.
/// [`learn`] with a fitted model as feedforward under the PID and the networks
/// (`τ = f̂(q_r, q̇_r, q̈_r) + τ_net + u`), its joints matched to the arm's by name; or, with
/// [`WithModel::adapt`], the model adapting on-line under the PID in the networks' place.
///
/// # Errors
/// As [`learn`], a model whose joints are not the arm's (named), and adaptation asked of a
/// model that does not learn on-line.
pub fn learn_with(
    arm: &LearnArm,
    cfg: &LearnConfig,
    feedforward: Option<WithModel<'_>>,
) -> Result<LearnResult> {
    check_config(cfg)?;
    let wall = std::time::Instant::now();
    let mut setup = ArmSetup::for_chain(arm.chain.clone(), &arm.gravity)?;
    let n = setup.chain.dof();
    let dt = 1.0 / cfg.rate_hz;
    // The integral's moving sum over one second at any rate.
    setup.gains.window = (cfg.rate_hz.round() as usize).max(1);
    let limits = motion_box(&setup.chain, &setup.home);
    let vmax = velocity_bounds(&setup.chain, 0.6);
    let moves = |seed: u64| {
        RandomMoves::new(JointBox { limits: limits.clone() }, &vmax, 0.5, &setup.home, seed)
    };
    let sensors = SensorConfig {
        position_noise: 1e-5,
        velocity_noise: 1e-3,
        encoder_resolution: Some(1e-5),
        lowpass_cutoff_hz: None,
        seed: cfg.seed,
    };
    let run = |duration: f64, log: bool| RunConfig { dt, duration, sensors, log };
    let test = || moves(TEST_SEED).and_then(|m| m.sequence(&setup.home, cfg.test_moves));

    let mut t = test()?;
    let d = t.duration();
    let mut pid = Pid::new(setup.gains.clone())?;
    let mut plant = plant_of(cfg.plant, &setup, &arm.gravity)?;
    let before = simulate(&mut *plant, &mut pid, &mut t, &run(d, false))?;

    let names: Vec<String> = setup.chain.joints().iter().map(|j| j.name.clone()).collect();
    let model = feedforward.map(|f| ModelFeedforward::new(f.file, &names)).transpose()?;
    let adapt = feedforward.and_then(|f| f.adapt);
    // The model under the PID alone, before any learning.
    let model_rms = match &model {
        Some(m) => {
            let mut c = Feedforward::with_pid(m.clone(), Pid::new(setup.gains.clone())?)?;
            let mut plant = plant_of(cfg.plant, &setup, &arm.gravity)?;
            let r = simulate(&mut *plant, &mut c, &mut test()?, &run(d, false))?;
            Some((m.method().to_string(), rms(&r.mse)))
        }
        None => None,
    };

    let fcfg = FelConfig::newton_xu(setup.gains.torque_limit.clone(), cfg.learning_rate, cfg.seed);
    let eval = FeatureEvaluator::new(setup.features.clone(), Some((&setup.chain, arm.gravity)))?;
    let mut fel = Fel::new(Pid::new(setup.gains.clone())?, eval, fcfg)?;
    // The inputs' scales from exploratory moves of their own seed.
    fel.calibrate_along(&mut moves(cfg.seed ^ 0x5eed)?, dt, 3000);
    let mut learner = match (model, adapt) {
        (Some(m), Some(a)) => Learner::Model(Box::new(
            Feedforward::with_pid(m, Pid::new(setup.gains.clone())?)?.adapting(a)?,
        )),
        (Some(m), None) => Learner::Model(Box::new(Feedforward::with_fel(m, fel)?)),
        (None, _) => Learner::Fel(Box::new(fel)),
    };
    let mut train = moves(cfg.seed)?;
    let trained = simulate(
        &mut *plant_of(cfg.plant, &setup, &arm.gravity)?,
        learner.controller(),
        &mut train,
        &run(cfg.train_seconds, false),
    )?;
    let diverged = learner.freeze();
    let mut t = test()?;
    let after = simulate(
        &mut *plant_of(cfg.plant, &setup, &arm.gravity)?,
        learner.controller(),
        &mut t,
        &run(d, true),
    )?;
    let net: f64 = after.log.network.iter().map(|v| v.abs()).sum();
    let fb: f64 = after.log.feedback.iter().map(|v| v.abs()).sum();
    let total = |m: &[f64]| m.iter().sum::<f64>();
    Ok(LearnResult {
        arm: arm.name.clone(),
        dof: n,
        config: *cfg,
        pid_rms: rms(&before.mse),
        fel_rms: rms(&after.mse),
        train_rms: rms(&trained.mse),
        improvement_percent: 100.0 * (1.0 - total(&after.mse) / total(&before.mse).max(1e-300)),
        network_share: net / (net + fb).max(1e-300),
        diverged,
        test_seconds: d,
        wall_seconds: wall.elapsed().as_secs_f64(),
        feedforward: model_rms,
    })
}

/// What learns on-line: the networks alone, or on top of a fitted model.
enum Learner {
    Fel(Box<Fel>),
    Model(Box<Feedforward>),
}

impl Learner {
    fn controller(&mut self) -> &mut dyn Controller {
        match self {
            Learner::Fel(f) => &mut **f,
            Learner::Model(f) => &mut **f,
        }
    }

    /// Freezes the learning; whether (when, on which joint) the divergence guard tripped.
    fn freeze(&mut self) -> Option<(f64, usize)> {
        match self {
            Learner::Fel(f) => {
                f.freeze(true);
                f.status().diverged
            }
            Learner::Model(f) => {
                f.freeze(true);
                f.fel().and_then(|f| f.status().diverged)
            }
        }
    }
}

/// Every setting of `cfg` in range.
fn check_config(cfg: &LearnConfig) -> Result<()> {
    let check = |ok: bool, field: &'static str, message: &str| -> Result<()> {
        if ok {
            Ok(())
        } else {
            Err(RobotError::InvalidConfig { field, message: message.into() }.into())
        }
    };
    check(
        cfg.train_seconds >= 0.0 && cfg.train_seconds.is_finite(),
        "train_seconds",
        "must be finite and ≥ 0",
    )?;
    check(cfg.test_moves > 0, "test_moves", "must be at least 1")?;
    check(cfg.rate_hz > 0.0 && cfg.rate_hz <= 1000.0, "rate_hz", "must be in (0, 1000] Hz")?;
    check(
        cfg.learning_rate >= 0.0 && cfg.learning_rate.is_finite(),
        "learning_rate",
        "must be finite and ≥ 0",
    )
}
