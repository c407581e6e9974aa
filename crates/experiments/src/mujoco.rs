//! MuJoCo as a plant (feature `mujoco`): the same arms compiled by MuJoCo 3.17 and by us —
//! `mj_rne` against our RNEA — and feedback-error learning ([`crate::learn`]) run on both
//! plants from the same seeds.

use neuromotor_control::ArmSetup;
use neuromotor_robot::{rnea, to_urdf, MujocoArm, Workspace};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::context::{Context, Outcome};
use crate::learn::{learn, LearnArm, LearnConfig, LearnResult, PlantKind};
use crate::report::{Block, Cell, Report, Section, Table};
use crate::Result;

/// Registry name.
pub const NAME: &str = "mujoco";
/// One-line description.
pub const TITLE: &str =
    "MuJoCo as a plant: the same URDF in MuJoCo 3.17 and ours; feedback-error learning on both";

/// The arms compared: rigid ones (MuJoCo has no model of our flexible joints, so the SM² is
/// left out).
pub const ARMS: [&str; 3] = ["seven-dof", "reach5", "tsuji-ito"];

/// One arm's dynamics cross-check.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RneCheck {
    /// The arm.
    pub arm: String,
    /// States compared.
    pub states: usize,
    /// Largest `|τ_ours − τ_mj| / (1 + |τ_mj|)` over states and joints (armature included on
    /// both sides).
    pub max_relative: f64,
}

/// Everything measured.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MujocoResults {
    /// `mj_rne` against our RNEA.
    pub rne: Vec<RneCheck>,
    /// Each arm on each plant, in [`ARMS`] order, ours then MuJoCo.
    pub runs: Vec<LearnResult>,
}

fn rne_check(name: &str) -> Result<RneCheck> {
    let arm = LearnArm::builtin(name)?;
    let setup = ArmSetup::for_chain(arm.chain, &arm.gravity)?;
    let chain = setup.chain;
    let g = arm.gravity;
    let mut mj = MujocoArm::with_gravity(&to_urdf(&chain), chain.clone(), 1e-3, [g.x, g.y, g.z])?;
    let n = chain.dof();
    let mut ws = Workspace::new(&chain);
    let states = 50;
    let mut worst: f64 = 0.0;
    for k in 0..states {
        let s = |o: f64| (0..n).map(|i| (0.37 * (k * n + i) as f64 + o).sin()).collect::<Vec<_>>();
        let (q, qd, qdd) = (s(0.0), s(1.0), s(2.0));
        let (mut ours, mut theirs) = (vec![0.0; n], vec![0.0; n]);
        rnea(&chain, &mut ws, &q, &qd, &qdd, &g, &mut ours)?;
        mj.rne(&q, &qd, &qdd, &mut theirs)?;
        for (a, b) in ours.iter().zip(&theirs) {
            worst = worst.max((a - b).abs() / (1.0 + b.abs()));
        }
    }
    Ok(RneCheck { arm: name.into(), states, max_relative: worst })
}

/// Runs the cross-check and the learning runs (in parallel; each run is seeded, so the
/// numbers do not depend on the thread count).
///
/// # Errors
/// MuJoCo refuses a model; a run fails.
pub fn run(ctx: &Context<'_>) -> Result<MujocoResults> {
    let rne = ARMS.iter().map(|a| rne_check(a)).collect::<Result<Vec<_>>>()?;
    let cells: Vec<(&str, PlantKind)> =
        ARMS.iter().flat_map(|a| [(*a, PlantKind::Ours), (*a, PlantKind::Mujoco)]).collect();
    ctx.progress.stage("feedback-error learning on both plants", cells.len() as u64);
    let runs = cells
        .par_iter()
        .map(|&(a, plant)| {
            let cfg = LearnConfig {
                plant,
                seed: ctx.seed,
                train_seconds: ctx.scale.pick(300.0, 10.0),
                ..LearnConfig::default()
            };
            let r = learn(&LearnArm::builtin(a)?, &cfg);
            ctx.progress.advance(1);
            r
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(MujocoResults { rne, runs })
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// The report: the cross-check, the learning table and what they show (computed).
pub fn report(r: &MujocoResults) -> Report {
    let text = summary_text(r);
    Report {
        name: NAME.into(),
        title: TITLE.into(),
        summary: text.clone(),
        sections: vec![Section {
            heading: "MuJoCo and our plant".into(),
            blocks: vec![
                Block::Text(text),
                Block::Table(rne_table(r)),
                Block::Table(learning_table(r)),
            ],
        }],
        ..Report::default()
    }
}

/// MuJoCo's inverse dynamics against our RNEA.
fn rne_table(r: &MujocoResults) -> Table {
    Table {
        name: "rne".into(),
        caption: "MuJoCo's inverse dynamics (mj_rne) against our RNEA on the same exported URDF, \
            armature included"
            .into(),
        columns: vec!["arm".into(), "states".into(), "max relative difference".into()],
        rows: r
            .rne
            .iter()
            .map(|c| {
                vec![
                    Cell::Text(c.arm.clone()),
                    Cell::Int(c.states as i64),
                    Cell::Num(c.max_relative, 2),
                ]
            })
            .collect(),
    }
}

/// Feedback-error learning on both plants.
fn learning_table(r: &MujocoResults) -> Table {
    Table {
        name: "learning".into(),
        caption: "Feedback-error learning on both plants: RMS tracking error on held-out random \
            moves (mean over joints, mrad), PID alone and PID + the trained networks"
            .into(),
        columns: vec![
            "arm".into(),
            "plant".into(),
            "PID, mrad".into(),
            "PID + NN, mrad".into(),
            "improvement (total MSE), %".into(),
            "network share of the torque".into(),
            "guard tripped".into(),
        ],
        rows: r
            .runs
            .iter()
            .map(|x| {
                vec![
                    Cell::Text(x.arm.clone()),
                    Cell::Text(x.config.plant.name().into()),
                    Cell::Num(1e3 * mean(&x.pid_rms), 3),
                    Cell::Num(1e3 * mean(&x.fel_rms), 3),
                    Cell::Num(x.improvement_percent, 3),
                    Cell::Num(x.network_share, 2),
                    Cell::Text(match x.diverged {
                        Some((t, j)) => format!("at {t:.1} s, joint {j}"),
                        None => "no".into(),
                    }),
                ]
            })
            .collect(),
    }
}

/// What the two tables show, computed from them.
fn summary_text(r: &MujocoResults) -> String {
    let worst = r.rne.iter().map(|c| c.max_relative).fold(0.0, f64::max);
    let pairs: Vec<(&LearnResult, &LearnResult)> =
        r.runs.chunks(2).filter(|c| c.len() == 2).map(|c| (&c[0], &c[1])).collect();
    let both: Vec<&str> = pairs
        .iter()
        .filter(|(a, b)| a.improvement_percent > 0.0 && b.improvement_percent > 0.0)
        .map(|(a, _)| a.arm.as_str())
        .collect();
    let neither: Vec<&str> = pairs
        .iter()
        .filter(|(a, b)| a.improvement_percent <= 0.0 && b.improvement_percent <= 0.0)
        .map(|(a, _)| a.arm.as_str())
        .collect();
    let gap = pairs
        .iter()
        .map(|(a, b)| (a.improvement_percent - b.improvement_percent).abs())
        .fold(0.0, f64::max);
    let pid_gap = pairs
        .iter()
        .map(|(a, b)| (mean(&a.pid_rms) / mean(&b.pid_rms).max(1e-300) - 1.0).abs())
        .fold(0.0, f64::max);
    let list = |v: &[&str]| if v.is_empty() { "none".to_string() } else { v.join(", ") };
    let cfg = r.runs.first().map(|x| x.config).unwrap_or_default();
    format!(
        "The same model, exported by us as URDF, compiled by MuJoCo 3.17 and read by our parser: \
            MuJoCo's `mj_rne` equals our RNEA to a relative {worst:.1e} at worst (table `rne`). \
            Each arm then gets the generic feedback-error-learning set-up (`neuromotor learn`: PID \
            gains from the inertia at home, per-joint 13-20 tanh networks on the arm's regressor \
            inputs) and runs the same protocol on both plants from the same seed: PID alone along \
            {} held-out random moves, {:.0} s of on-line training along other moves at {:.0} Hz, \
            the same test with the networks frozen (table `learning`). The two plants differ in \
            Coulomb friction (a smoothed sign function in ours, MuJoCo's dry-friction constraint) \
            and MuJoCo enforces the joint limits; under PID alone their errors differ by {:.1} % \
            at most, and the improvement from learning by {:.1} points at most. The networks \
            improve tracking on both plants for: {}; on neither for: {}.",
        cfg.test_moves,
        cfg.train_seconds,
        cfg.rate_hz,
        100.0 * pid_gap,
        gap,
        list(&both),
        list(&neither),
    )
}

/// Runs the experiment and builds its outcome.
///
/// # Errors
/// As [`run`].
pub fn outcome(ctx: &Context<'_>) -> Result<Outcome> {
    let r = run(ctx)?;
    Ok(Outcome { report: report(&r), results: serde_json::to_value(&r)?, artifacts: vec![] })
}
