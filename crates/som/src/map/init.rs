//! How a map starts: random, per component (grids, constants), or on the data's principal
//! plane.

use nalgebra::{DMatrix, SymmetricEigen};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{Response, Som};
use crate::error::{config, Result, SomError};
use crate::lattice::Lattice;

/// How one weight component is initialised.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ComponentInit {
    /// Uniform in `[low, high)`.
    Random {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// An even grid along lattice axis `axis`, from `low` (first neuron) to `high` (last).
    Grid {
        /// Lattice axis.
        axis: usize,
        /// Value at coordinate 0.
        low: f64,
        /// Value at the last coordinate.
        high: f64,
    },
    /// One value everywhere.
    Constant(f64),
}

/// How the weights are initialised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Init {
    /// Every component uniform in `[low, high)` (Sayers: "small random values").
    Random {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// Random rows of the data.
    Samples,
    /// A grid spanning ±2σ along the data's leading principal components (one per lattice axis).
    Pca,
    /// One rule per component (a prior-knowledge start: joint weights on an even grid).
    PerComponent(Vec<ComponentInit>),
    /// Exactly these weights (neurons × dim, row-major).
    Given(Vec<f64>),
}

impl Som {
    /// A map of `dim`-dimensional weights on `lattice`, initialised by `init` (with `data`,
    /// row-major `n × dim`, for [`Init::Samples`] and [`Init::Pca`]) from `seed`.
    pub fn new(
        lattice: Lattice,
        dim: usize,
        init: &Init,
        data: Option<&[f64]>,
        seed: u64,
    ) -> Result<Som> {
        if dim == 0 {
            return Err(config("dim", "a map needs at least one input component"));
        }
        let n = lattice.len();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut weights = vec![0.0; n * dim];
        let need_data = |what: &str| -> Result<&[f64]> {
            let d =
                data.ok_or_else(|| config("init", format!("{what} initialisation needs data")))?;
            if d.is_empty() || d.len() % dim != 0 {
                return Err(SomError::Dimension {
                    what: "init data (multiple of dim)",
                    expected: dim,
                    got: d.len(),
                });
            }
            Ok(d)
        };
        match init {
            Init::Random { low, high } => {
                check_range("init", *low, *high)?;
                for w in &mut weights {
                    *w = if high > low { rng.random_range(*low..*high) } else { *low };
                }
            }
            Init::Samples => {
                let d = need_data("sample")?;
                let rows = d.len() / dim;
                for i in 0..n {
                    let r = rng.random_range(0..rows);
                    weights[i * dim..(i + 1) * dim].copy_from_slice(&d[r * dim..(r + 1) * dim]);
                }
            }
            Init::Pca => {
                let d = need_data("PCA")?;
                pca_init(&lattice, dim, d, &mut weights)?;
            }
            Init::PerComponent(rules) => {
                per_component(&lattice, dim, rules, &mut rng, &mut weights)?
            }
            Init::Given(w) => {
                if w.len() != n * dim {
                    return Err(SomError::Dimension {
                        what: "init.given weights",
                        expected: n * dim,
                        got: w.len(),
                    });
                }
                weights.copy_from_slice(w);
            }
        }
        if let Some(i) = weights.iter().position(|w| !w.is_finite()) {
            return Err(config("init", format!("weight {i} is not finite")));
        }
        Ok(Som {
            lattice,
            dim,
            weights,
            response: Response::Euclidean,
            matching: vec![true; dim],
            learning: vec![true; dim],
            labels: vec![],
        })
    }
}

/// [`Init::PerComponent`]: each component by its own rule.
fn per_component(
    lattice: &Lattice,
    dim: usize,
    rules: &[ComponentInit],
    rng: &mut ChaCha8Rng,
    weights: &mut [f64],
) -> Result<()> {
    let n = lattice.len();
    if rules.len() != dim {
        return Err(SomError::Dimension {
            what: "init.per_component rules",
            expected: dim,
            got: rules.len(),
        });
    }
    for (k, rule) in rules.iter().enumerate() {
        for i in 0..n {
            weights[i * dim + k] = match *rule {
                ComponentInit::Random { low, high } => {
                    check_range(&format!("init.per_component[{k}]"), low, high)?;
                    if high > low {
                        rng.random_range(low..high)
                    } else {
                        low
                    }
                }
                ComponentInit::Grid { axis, low, high } => {
                    let ext = *lattice.dims().get(axis).ok_or_else(|| {
                        config(
                            format!("init.per_component[{k}].axis"),
                            format!("lattice has {} axes", lattice.dims().len()),
                        )
                    })?;
                    let c = lattice.coords(i)[axis];
                    if ext > 1 {
                        low + (high - low) * c as f64 / (ext - 1) as f64
                    } else {
                        0.5 * (low + high)
                    }
                }
                ComponentInit::Constant(v) => v,
            };
        }
    }
    Ok(())
}

pub(super) fn check_range(field: &str, low: f64, high: f64) -> Result<()> {
    if !(low.is_finite() && high.is_finite() && low <= high) {
        return Err(config(field, format!("needs finite low ≤ high, got [{low}, {high}]")));
    }
    Ok(())
}

pub(super) fn normalise(w: &mut [f64]) {
    let n = w.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n > 0.0 {
        w.iter_mut().for_each(|x| *x /= n);
    }
}

pub(super) fn pca_init(
    lattice: &Lattice,
    dim: usize,
    data: &[f64],
    weights: &mut [f64],
) -> Result<()> {
    let rows = data.len() / dim;
    if rows < 2 {
        return Err(config("init", "PCA initialisation needs at least two samples"));
    }
    let mut mean = vec![0.0; dim];
    for r in 0..rows {
        for k in 0..dim {
            mean[k] += data[r * dim + k] / rows as f64;
        }
    }
    let mut cov: DMatrix<f64> = DMatrix::zeros(dim, dim);
    for r in 0..rows {
        for a in 0..dim {
            for b in 0..dim {
                cov[(a, b)] += (data[r * dim + a] - mean[a]) * (data[r * dim + b] - mean[b])
                    / (rows - 1) as f64;
            }
        }
    }
    let eig = SymmetricEigen::new(cov);
    let mut order: Vec<usize> = (0..dim).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    for i in 0..lattice.len() {
        let c = lattice.coords(i);
        for k in 0..dim {
            weights[i * dim + k] = mean[k];
        }
        for (axis, &ext) in lattice.dims().iter().enumerate() {
            let Some(&pc) = order.get(axis) else { break };
            let s = 2.0 * eig.eigenvalues[pc].max(0.0).sqrt();
            let f = if ext > 1 { -1.0 + 2.0 * c[axis] as f64 / (ext - 1) as f64 } else { 0.0 };
            for k in 0..dim {
                weights[i * dim + k] += f * s * eig.eigenvectors[(k, pc)];
            }
        }
    }
    Ok(())
}
