//! The data of Tsuji & Ito's direct-drive arm and the units of their Fig. 4, shared by the
//! experiments that use them (`tsuji-arm`, `inverse-dynamics`); not an experiment itself.

use neuromotor_control::{JointBox, RandomMoves, Trajectory};
use neuromotor_robot::models::{self, tsuji_ito_params as tp};
use neuromotor_robot::{friction_torque, rnea, Workspace};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// Sampling period of the data (the paper's 125 ms).
pub const SAMPLE_PERIOD: f64 = 0.125;
/// Samples per set.
pub const SET_SIZE: usize = 100;
/// Measurement noise standard deviations: q (rad), q̇ (rad/s), q̈ (rad/s²), τ (N·m).
pub const NOISE: [f64; 4] = [0.002, 0.02, 0.1, 0.02];

/// One data set: rows of `q1, q2, qd1, qd2, qdd1, qdd2` and `tau1, tau2`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ArmData {
    /// Inputs, `SET_SIZE × 6`.
    pub inputs: Vec<f64>,
    /// Measured torques, `SET_SIZE × 2`.
    pub targets: Vec<f64>,
}

/// Samples `SET_SIZE` points every 125 ms along random cycloidal moves of the Tsuji–Ito arm;
/// torques are the rigid-body model plus the arm's friction (the unmodelled term), then noise
/// is added to everything.
pub fn arm_data(seed: u64) -> ArmData {
    arm_data_with(seed, true, true)
}

/// [`arm_data`] with the noise and the unmodelled friction switchable (both off: exactly the
/// rigid-body model of the preorganized layer).
pub fn arm_data_with(seed: u64, noisy: bool, friction: bool) -> ArmData {
    let m = models::tsuji_ito();
    let lim: Vec<(f64, f64)> =
        m.chain.position_limits().iter().map(|&(lo, hi)| (0.8 * lo, 0.8 * hi)).collect();
    let mut traj = RandomMoves::new(JointBox { limits: lim }, &[2.0, 2.5], 0.0, &[0.0, 0.5], seed)
        .expect("a box of joint positions always gives an endpoint");
    let mut ws = Workspace::new(&m.chain);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xabcdef);
    let noise: Vec<Normal<f64>> =
        NOISE.iter().map(|&s| Normal::new(0.0, s).expect("positive")).collect();
    let (mut q, mut qd, mut qdd, mut tau) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
    let mut inputs = Vec::with_capacity(SET_SIZE * 6);
    let mut targets = Vec::with_capacity(SET_SIZE * 2);
    for k in 0..SET_SIZE {
        traj.sample(k as f64 * SAMPLE_PERIOD + 0.05, &mut q, &mut qd, &mut qdd);
        rnea(&m.chain, &mut ws, &q, &qd, &qdd, &m.gravity, &mut tau).expect("2 joints");
        if friction {
            for j in 0..2 {
                tau[j] += friction_torque(&m.chain.joints()[j].friction, qd[j], 0.01);
            }
        }
        let k = if noisy { 1.0 } else { 0.0 };
        for (v, n) in [(q[0], 0), (q[1], 0), (qd[0], 1), (qd[1], 1), (qdd[0], 2), (qdd[1], 2)] {
            inputs.push(v + k * noise[n].sample(&mut rng));
        }
        for t in tau {
            targets.push(t + k * noise[3].sample(&mut rng));
        }
    }
    ArmData { inputs, targets }
}

/// Names of the seven preorganized units.
pub const UNITS: [&str; 7] =
    ["θ̈1", "θ̈2", "cos θ2·θ̈1", "cos θ2·θ̈2", "sin θ2·θ̇1²", "sin θ2·θ̇2²", "sin θ2·θ̇1θ̇2"];
/// The output weights (τ1 row, then τ2 row, over [`UNITS`]) that equal the true parameters;
/// `None` marks the four fixed at zero.
pub fn true_weights() -> [[Option<f64>; 7]; 2] {
    let (p1, p2, p3) = (tp::P1, tp::P2, tp::P3);
    [
        [Some(p1), Some(p2), Some(2.0 * p3), Some(p3), None, Some(-p3), Some(-2.0 * p3)],
        [Some(p2), Some(p2), Some(p3), None, Some(p3), None, None],
    ]
}

/// The seven units of [`UNITS`] at `x = (q1, q2, q̇1, q̇2, q̈1, q̈2)`.
pub fn unit_values(x: &[f64]) -> [f64; 7] {
    let (c2, s2) = (x[1].cos(), x[1].sin());
    [x[4], x[5], c2 * x[4], c2 * x[5], s2 * x[2] * x[2], s2 * x[3] * x[3], s2 * x[2] * x[3]]
}
