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
    Ok(Calibrated { gains: [g[0], g[1], g[2]], base_friction: g[3], evaluations, runs, spread })
}
