//! The generic set-up of a feedback-error learner on any arm: what `neuromotor serve --urdf`,
//! `neuromotor learn` and the Python package give an arm that comes with no controller of its
//! own (the SM² of Newton & Xu keeps the paper's gains).

use nalgebra::{DMatrix, Vector3};
use neuromotor_robot::{mass_matrix, Chain, PlantConfig, Workspace};

use crate::controller::PidGains;
use crate::error::{config, Result};
use crate::inputs::{regressor_features, Feature};

/// The closed-loop bandwidth of [`ArmSetup::for_chain`]'s gains: 2 Hz, rad/s.
pub const BANDWIDTH: f64 = 2.0 * std::f64::consts::PI * 2.0;

/// Postures of the motion box at which [`ArmSetup::for_chain`] reads the inertia: home and a
/// Halton sequence.
pub const INERTIA_SAMPLES: usize = 64;

/// The Halton sequence's bases, one per joint (beyond 24 joints they repeat).
const PRIMES: [u64; 24] =
    [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53, 59, 61, 67, 71, 73, 79, 83, 89];

/// The `k`-th term of the van der Corput sequence in `base`, in [0, 1).
fn van_der_corput(mut k: usize, base: u64) -> f64 {
    let (mut x, mut f) = (0.0, 1.0 / base as f64);
    while k > 0 {
        x += f * (k as u64 % base) as f64;
        k /= base as usize;
        f /= base as f64;
    }
    x
}

/// The torque limit of a joint whose model states no effort, N·m.
pub const DEFAULT_EFFORT: f64 = 100.0;

/// An arm made ready for feedback-error learning.
#[derive(Debug, Clone)]
pub struct ArmSetup {
    /// The arm, with each joint's armature raised to what explicit 1 ms integration needs
    /// under its own friction (see [`ArmSetup::for_chain`]).
    pub chain: Chain,
    /// Start posture: the middle of each joint's range (0 where the range holds it).
    pub home: Vec<f64>,
    /// PID gains from each joint's largest inertia over the motion box.
    pub gains: PidGains,
    /// Each joint's network inputs: the arm's regressor columns that act on it.
    pub features: Vec<Vec<Feature>>,
}

impl ArmSetup {
    /// The set-up of any arm under `gravity`: every joint given at least the reflected rotor
    /// inertia (armature) `2 ms × (b + F_c / ε)` that keeps a plant's explicit 1 ms
    /// integration stable under its own friction (b viscous, F_c Coulomb, ε the plant's
    /// default friction smoothing) — a light gripper joint with URDF friction would otherwise
    /// need microsecond steps; home at the middle of each joint's range (0 where the range
    /// holds it); PD gains from each joint's largest joint-space inertia (armature
    /// included) over home and [`INERTIA_SAMPLES`]` − 1` postures of a Halton sequence over
    /// the [`motion_box`], `kp = max Mᵢᵢ ω²`, `kd = 2 max Mᵢᵢ ω` — at home alone a joint can
    /// carry a fraction of what it drives once the arm unfolds (the shipped Kinova's first
    /// joint: `M₀₀` 0.003 kg m² at home, a fifth of its coupling `M₀₁`), and gains sized
    /// there lose the joint as soon as the arm leaves home
    /// (critically damped, ω = [`BANDWIDTH`]) and `ki = kp` on a one-second moving sum (25
    /// ticks at 25 Hz), each limited by the joint's effort ([`DEFAULT_EFFORT`] where it has
    /// none), the integral to a quarter of it; the networks' inputs from the arm's regressor.
    ///
    /// # Errors
    /// A chain with no joints; the mass matrix at home fails (a degenerate model).
    pub fn for_chain(chain: Chain, gravity: &Vector3<f64>) -> Result<ArmSetup> {
        let mut chain = chain;
        let n = chain.dof();
        if n == 0 {
            return Err(config("arm", "the arm has no joints"));
        }
        let smoothing = PlantConfig::default().friction_smoothing;
        for i in 0..n {
            let j = &chain.joints()[i];
            let need = 2e-3 * (j.friction.viscous + j.friction.coulomb / smoothing);
            if j.armature() < need {
                let mut j = j.clone();
                j.rotor_inertia = need / (j.gear_ratio * j.gear_ratio);
                chain.set_joint(i, j)?;
            }
        }
        let home: Vec<f64> = chain
            .position_limits()
            .iter()
            .map(|&(lo, hi)| if lo <= 0.0 && 0.0 <= hi { 0.0 } else { 0.5 * (lo + hi) })
            .collect();
        let mut ws = Workspace::new(&chain);
        let mut m = DMatrix::zeros(n, n);
        let mut peak = DMatrix::zeros(n, n);
        for q in postures(&chain, &home) {
            mass_matrix(&chain, &mut ws, &q, &mut m)?;
            for i in 0..n {
                peak[(i, i)] = f64::max(peak[(i, i)], m[(i, i)]);
            }
        }
        let mut m = peak;
        // The inertia each motor drives: the links' and its own armature (the rigid-body mass
        // matrix leaves the armature out; the plants add it).
        for (i, j) in chain.joints().iter().enumerate() {
            m[(i, i)] += j.armature();
        }
        let w = BANDWIDTH;
        let effort: Vec<f64> = chain
            .joints()
            .iter()
            .map(|j| match j.limits {
                Some(l) if l.effort.is_finite() && l.effort > 0.0 => l.effort,
                _ => DEFAULT_EFFORT,
            })
            .collect();
        let kp: Vec<f64> = (0..n).map(|i| m[(i, i)].max(1e-3) * w * w).collect();
        let gains = PidGains {
            kd: (0..n).map(|i| 2.0 * m[(i, i)].max(1e-3) * w).collect(),
            ki: kp.clone(),
            kp,
            window: 25,
            integral_limit: effort.iter().map(|e| 0.25 * e).collect(),
            torque_limit: effort,
        };
        Ok(ArmSetup { features: regressor_features(&chain, gravity), chain, home, gains })
    }
}

/// Home and [`INERTIA_SAMPLES`]` − 1` postures of a Halton sequence over the motion box.
fn postures(chain: &Chain, home: &[f64]) -> Vec<Vec<f64>> {
    let bx = motion_box(chain, home);
    (0..INERTIA_SAMPLES)
        .map(|k| {
            if k == 0 {
                return home.to_vec();
            }
            bx.iter()
                .enumerate()
                .map(|(i, &(lo, hi))| lo + (hi - lo) * van_der_corput(k, PRIMES[i % PRIMES.len()]))
                .collect()
        })
        .collect()
}

/// The middle half of each joint's range around `home` (a range wider than a turn counted as
/// one turn), clipped to the range: where [`ArmSetup`]'s exploratory and training moves go.
pub fn motion_box(chain: &Chain, home: &[f64]) -> Vec<(f64, f64)> {
    chain
        .position_limits()
        .iter()
        .zip(home)
        .map(|(&(lo, hi), &h)| {
            let half = 0.25 * (hi - lo).min(2.0 * std::f64::consts::PI);
            ((h - half).max(lo), (h + half).min(hi))
        })
        .collect()
}

/// `fraction` of each joint's velocity limit, or `fraction` rad/s where it has none.
pub fn velocity_bounds(chain: &Chain, fraction: f64) -> Vec<f64> {
    chain
        .joints()
        .iter()
        .map(|j| match j.limits {
            Some(l) if l.velocity.is_finite() && l.velocity > 0.0 => fraction * l.velocity,
            _ => fraction,
        })
        .collect()
}
