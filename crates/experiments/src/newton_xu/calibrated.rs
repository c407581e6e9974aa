//! Newton–Xu calibrated on the PD row: does the model predict the other rows?
//!
//! Our PD tracking error is far below the paper's on joint 0 and about equal across joints,
//! where the paper's joint 0 is some twenty times worse than the others: the plant and gains
//! are not the paper's. The free parameters here: the base joint's friction, a scale
//! `f ∈ [1, 16]` of its viscous and Coulomb terms (the SM² is a high-friction arm, and its
//! base carries the most), and the per-joint loop gains, a scale `g_j ∈ [1/64, 2]` of joint
//! j's kp, kd and ki together (the controller's zeros stay put; an unknown drive, amplifier or
//! reflected-inertia gain acts as such a scale). A coordinate search — three rounds over the
//! four parameters, each trying its whole grid (`2^(k/2)` steps) and keeping the best —
//! minimises `Σ_j ln²(PD_j / paper_j)` on the fixed test sequence; then PID, PID + NN and
//! Experiment II run on that plant and those gains unchanged.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{sm2_controller, ControllerRun, Sm2Setup, PAPER_TABLE2};
use crate::Result;

/// Gain scales tried for each joint: 2, √2, 1, …, 1/64.
fn candidates() -> Vec<f64> {
    (-2..=12).map(|k| 2f64.powf(-0.5 * k as f64)).collect()
}

/// Base-joint friction scales tried: 1, √2, …, 16.
fn friction_candidates() -> Vec<f64> {
    (0..=8).map(|k| 2f64.powf(0.5 * k as f64)).collect()
}

/// The setup with joint j's gains scaled by `p[j]` and the base joint's friction by `p[3]`.
pub fn scaled(s: &Sm2Setup, p: &[f64; 4]) -> Sm2Setup {
    let mut c = s.clone();
    for j in 0..3 {
        c.kp[j] *= p[j];
        c.kd[j] *= p[j];
        c.ki[j] *= p[j];
    }
    c.friction_scale[0] *= p[3];
    c
}

fn misfit(mse: &[f64]) -> f64 {
    mse.iter().zip(&PAPER_TABLE2[0].1).map(|(m, p)| (m / p).ln().powi(2)).sum()
}

/// The calibrated variant's results.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Calibrated {
    /// Gain scale per joint.
    pub gains: [f64; 3],
    /// Scale of the base joint's friction.
    pub base_friction: f64,
    /// PD runs evaluated by the search.
    pub evaluations: usize,
    /// PD, PID, PID + NN (Experiment I), Experiment II (literal) on the calibrated setup
    /// (traces left out).
    pub runs: Vec<ControllerRun>,
    /// PID + NN's test MSE per joint on the calibrated setup for each of [`SPREAD_SEEDS`]
    /// further seeds (networks, training moves and sensor noise): the row's spread, which one
    /// run's digits do not show.
    #[serde(default)]
    pub spread: Vec<Vec<f64>>,
    /// Why joint 0 learns or not: the calibrated plant with one of the base joint's two
    /// friction terms put back to the model's value, each over the same seeds as `spread`.
    #[serde(default)]
    pub friction_split: Vec<FrictionCase>,
    /// The base joint on the calibrated plant: its Coulomb level (N·m), its PD gain (N·m/rad),
    /// and the largest distance a test move covers on it (rad).
    #[serde(default)]
    pub base_joint: BaseJoint,
}

/// One variant of the calibrated plant's base-joint friction.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FrictionCase {
    /// What changed.
    pub label: String,
    /// Scales of the base joint's viscous and Coulomb terms against the SM² model's.
    pub viscous: f64,
    /// See `viscous`.
    pub coulomb: f64,
    /// The PD row's test MSE per joint and its misfit to the paper's (the search's measure).
    pub pd: Vec<f64>,
    /// See `pd`.
    pub pd_misfit: f64,
    /// PID's test MSE per joint.
    pub pid: Vec<f64>,
    /// PID + NN's test MSE per joint, one entry per seed.
    pub learning: Vec<Vec<f64>>,
}

impl FrictionCase {
    /// Joint `j`'s median PID + NN error over the seeds, divided by PID's.
    pub fn median_ratio(&self, j: usize) -> f64 {
        let mut v: Vec<f64> = self.learning.iter().filter_map(|m| m.get(j).copied()).collect();
        v.sort_by(f64::total_cmp);
        match (v.get(v.len() / 2), self.pid.get(j)) {
            (Some(m), Some(p)) => m / p,
            _ => f64::NAN,
        }
    }

    /// How many seeds leave joint `j` worse than PID.
    pub fn worse(&self, j: usize) -> usize {
        self.learning
            .iter()
            .filter(|m| m.get(j).zip(self.pid.get(j)).is_some_and(|(a, b)| a > b))
            .count()
    }
}

/// The calibrated base joint's friction against its feedback (see [`Calibrated::base_joint`]).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct BaseJoint {
    /// Coulomb level, N·m.
    pub coulomb: f64,
    /// Proportional gain, N·m/rad.
    pub kp: f64,
    /// The largest distance one test move covers on the joint, rad.
    pub largest_move: f64,
}

impl BaseJoint {
    /// The position error at which PD alone balances the Coulomb level, rad.
    pub fn breakaway_error(&self) -> f64 {
        self.coulomb / self.kp
    }
}

/// Further seeds of the calibrated PID + NN row.
pub const SPREAD_SEEDS: u64 = 5;

impl Calibrated {
    /// Per joint, whether the PD row is within 15 % of the paper's.
    pub fn pd_within_15(&self) -> Vec<bool> {
        self.runs[0]
            .mse
            .iter()
            .zip(&PAPER_TABLE2[0].1)
            .map(|(m, p)| (m / p - 1.0).abs() <= 0.15)
            .collect()
    }
}

/// Searches the gains on the PD row, then runs the four paper controllers on them.
///
/// # Errors
/// Those of the runs.
pub fn calibrate(base: &Sm2Setup, seed: u64) -> Result<Calibrated> {
    calibrate_in(base, seed, 3)
}

/// [`calibrate`] with `rounds` rounds of the coordinate search (3 for the report).
///
/// # Errors
/// Those of the runs.
pub fn calibrate_in(base: &Sm2Setup, seed: u64, rounds: usize) -> Result<Calibrated> {
    let mut p = [1.0; 4];
    let pd = |p: &[f64; 4]| -> Result<Vec<f64>> {
        Ok(sm2_controller("PD", &scaled(base, p), 0, seed)?.mse)
    };
    let mut best = misfit(&pd(&p)?);
    let mut evaluations = 1;
    for _round in 0..rounds {
        for k in [3, 0, 1, 2] {
            let grid = if k == 3 { friction_candidates() } else { candidates() };
            let tried: Vec<(f64, f64)> = grid
                .par_iter()
                .map(|&c| {
                    let mut h = p;
                    h[k] = c;
                    pd(&h).map(|m| (misfit(&m), c))
                })
                .collect::<Result<_>>()?;
            evaluations += tried.len();
            // The first of the least (the candidates' order is fixed).
            if let Some(&(m, c)) = tried.iter().min_by(|a, b| a.0.total_cmp(&b.0)) {
                if m < best {
                    best = m;
                    p[k] = c;
                }
            }
        }
    }
    let g = p;
    let setup = scaled(base, &g);
    let kinds = [
        ("PD", 0u8),
        ("PID", 1),
        ("PID + NN (Experiment I)", 2),
        ("PID + recurrent NN, (1 − z⁻¹²)/12 literal (Experiment II)", 4),
    ];
    let runs = kinds
        .par_iter()
        .map(|&(label, k)| {
            let mut r = sm2_controller(label, &setup, k, seed)?;
            r.trace.clear();
            Ok(r)
        })
        .collect::<Result<Vec<_>>>()?;
    let spread = (1..=SPREAD_SEEDS)
        .into_par_iter()
        .map(|k| Ok(sm2_controller("PID + NN", &setup, 2, seed + k)?.mse))
        .collect::<Result<Vec<_>>>()?;
    let friction_split = friction_split(base, &setup, g[3], &runs, &spread, seed)?;
    let base_joint = base_joint(&setup)?;
    Ok(Calibrated {
        gains: [g[0], g[1], g[2]],
        base_friction: g[3],
        evaluations,
        runs,
        spread,
        friction_split,
        base_joint,
    })
}

/// The calibrated plant (`setup`, base-joint friction ×`f`) as it is (its `runs` and `spread`
/// already measured), then with each of the base joint's two friction terms put back to the
/// model's value: PD, PID and PID + NN over the spread's seeds.
fn friction_split(
    base: &Sm2Setup,
    setup: &Sm2Setup,
    f: f64,
    runs: &[ControllerRun],
    spread: &[Vec<f64>],
    seed: u64,
) -> Result<Vec<FrictionCase>> {
    let mut friction_split = vec![FrictionCase {
        label: "as calibrated".into(),
        viscous: f,
        coulomb: f,
        pd: runs[0].mse.clone(),
        pd_misfit: misfit(&runs[0].mse),
        pid: runs[1].mse.clone(),
        learning: spread.to_vec(),
    }];
    for (label, (viscous, coulomb)) in
        [("Coulomb at the model's value", (f, 1.0)), ("viscous at the model's value", (1.0, f))]
    {
        let mut s = setup.clone();
        s.friction_scale[0] = base.friction_scale[0] * viscous;
        s.coulomb_scale[0] = base.coulomb_scale[0] * coulomb / viscous;
        let pd = sm2_controller("PD", &s, 0, seed)?.mse;
        let pid = sm2_controller("PID", &s, 1, seed)?.mse;
        let learning = (1..=SPREAD_SEEDS)
            .into_par_iter()
            .map(|k| Ok(sm2_controller("PID + NN", &s, 2, seed + k)?.mse))
            .collect::<Result<Vec<_>>>()?;
        friction_split.push(FrictionCase {
            label: label.into(),
            viscous,
            coulomb,
            pd_misfit: misfit(&pd),
            pd,
            pid,
            learning,
        });
    }
    Ok(friction_split)
}

/// The base joint's Coulomb level and gain on `setup`, and the largest distance a test move
/// covers on it.
fn base_joint(setup: &Sm2Setup) -> Result<BaseJoint> {
    use neuromotor_control::Trajectory as _;
    let m = neuromotor_robot::models::sm2();
    let coulomb =
        m.chain.joints()[0].friction.coulomb * setup.friction_scale[0] * setup.coulomb_scale[0];
    let mut seq = super::sm2_test_sequence(setup)?;
    let (mut q, mut qd, mut qdd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    // A move's distance: between two instants at rest (the reference's velocity zero).
    let (mut largest, mut from, mut t) = (0.0f64, None::<f64>, 0.0);
    let mut moving = false;
    while t <= seq.duration() {
        seq.sample(t, &mut q, &mut qd, &mut qdd);
        let at_rest = qd[0].abs() < 1e-9;
        match (moving, at_rest) {
            (false, true) => from = Some(q[0]),
            (true, true) => {
                if let Some(a) = from {
                    largest = largest.max((q[0] - a).abs());
                }
                from = Some(q[0]);
            }
            _ => {}
        }
        moving = !at_rest;
        t += setup.dt / 4.0;
    }
    Ok(BaseJoint { coulomb, kp: setup.kp[0], largest_move: largest })
}
