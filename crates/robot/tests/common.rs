use nalgebra::DMatrix;
use neuromotor_robot::{models, Chain};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub(crate) fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A random state within limits (±π where unlimited).
pub(crate) fn random_state(chain: &Chain, rng: &mut ChaCha8Rng) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let lim = chain.position_limits();
    let q = lim.iter().map(|&(lo, hi)| rng.random_range(lo.max(-3.0)..hi.min(3.0))).collect();
    let qd = (0..chain.dof()).map(|_| rng.random_range(-2.0..2.0)).collect();
    let qdd = (0..chain.dof()).map(|_| rng.random_range(-3.0..3.0)).collect();
    (q, qd, qdd)
}

pub(crate) fn all_models() -> Vec<models::Model> {
    models::all()
}

pub(crate) fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[allow(dead_code, reason = "used by some test binaries only (an expect would fail in the others)")]
pub(crate) fn mat(n: usize) -> DMatrix<f64> {
    DMatrix::zeros(n, n)
}
