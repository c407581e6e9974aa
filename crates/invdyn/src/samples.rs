//! Samples `(q, q̇, q̈) → τ`: what every model fits and predicts.

use crate::error::{InvdynError, Result};

/// The number of `(q, q̇, q̈)` rows of `dof` joints in `x`.
///
/// # Errors
/// `x` not a whole number of rows.
pub(crate) fn input_rows(x: &[f64], dof: usize) -> Result<usize> {
    let w = 3 * dof;
    if w == 0 || x.len() % w != 0 {
        return Err(InvdynError::Dimension {
            what: "inputs",
            expected: w,
            got: x.len() % w.max(1),
        });
    }
    Ok(x.len() / w)
}

/// Samples `(q, q̇, q̈) → τ`, row-major, `dof` joints, `outputs` targets.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    /// Joints.
    pub dof: usize,
    /// Targets per sample (the joint torques, or e.g. a force/torque sensor's six values).
    pub outputs: usize,
    /// `rows × 3 dof`: q, then q̇, then q̈.
    pub x: Vec<f64>,
    /// `rows × outputs`.
    pub y: Vec<f64>,
}

impl Samples {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.x.len() / (3 * self.dof).max(1)
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Row `r`'s inputs `(q, q̇, q̈)`.
    pub fn row(&self, r: usize) -> &[f64] {
        &self.x[r * 3 * self.dof..(r + 1) * 3 * self.dof]
    }
    /// Row `r`'s targets.
    pub fn target(&self, r: usize) -> &[f64] {
        &self.y[r * self.outputs..(r + 1) * self.outputs]
    }
    /// `rows` samples of a model's own torques at states drawn uniformly from
    /// `[-bound, bound]` in every coordinate of `(q, q̇, q̈)`: noise-free identification data.
    ///
    /// # Errors
    /// The chain's dynamics failing (it cannot for a valid chain).
    pub fn random_states(
        chain: &neuromotor_robot::Chain,
        gravity: &nalgebra::Vector3<f64>,
        rows: usize,
        bound: f64,
        seed: u64,
    ) -> Result<Samples> {
        use rand::{Rng, SeedableRng};
        let n = chain.dof();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut ws = neuromotor_robot::Workspace::new(chain);
        let (mut x, mut y) = (Vec::with_capacity(rows * 3 * n), Vec::with_capacity(rows * n));
        let mut row = vec![0.0; 3 * n];
        let mut tau = vec![0.0; n];
        for _ in 0..rows {
            row.iter_mut().for_each(|v| *v = rng.random_range(-bound..=bound));
            let (q, rest) = row.split_at(n);
            let (qd, qdd) = rest.split_at(n);
            neuromotor_robot::rnea(chain, &mut ws, q, qd, qdd, gravity, &mut tau)?;
            x.extend_from_slice(&row);
            y.extend_from_slice(&tau);
        }
        Ok(Samples { dof: n, outputs: n, x, y })
    }

    /// The rows listed.
    pub fn select(&self, rows: &[usize]) -> Samples {
        let (a, b) = (3 * self.dof, self.outputs);
        Samples {
            dof: self.dof,
            outputs: self.outputs,
            x: rows.iter().flat_map(|&r| self.x[r * a..(r + 1) * a].iter().copied()).collect(),
            y: rows.iter().flat_map(|&r| self.y[r * b..(r + 1) * b].iter().copied()).collect(),
        }
    }
}
