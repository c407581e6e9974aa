//! The self-organizing map: weights on a lattice, the winner search, the Kohonen update, on-line
//! and batch training, initialisation, masks, save and load.

use serde::{Deserialize, Serialize};

use crate::error::{Result, SomError};
use crate::lattice::Lattice;
use init::normalise;

mod batch;
mod columns;
mod file;
mod init;
mod update;
mod window;
mod winner;

pub use file::{MAP_FORMAT, MAP_VERSION};
pub use init::{ComponentInit, Init};
pub use update::Order;

/// How a neuron responds to an input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Response {
    /// `‖x − wᵢ‖²`, the winner the smallest (Kohonen's later form).
    Euclidean,
    /// `wᵢ · x` on normalised vectors, the winner the largest; weights are renormalised after
    /// each update (Kohonen's early form).
    DotProduct,
}

/// A Kohonen self-organizing map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Som {
    lattice: Lattice,
    dim: usize,
    weights: Vec<f64>,
    response: Response,
    matching: Vec<bool>,
    learning: Vec<bool>,
    labels: Vec<String>,
}

impl Som {
    /// Uses the dot-product response (renormalising weights).
    pub fn with_response(mut self, r: Response) -> Self {
        self.response = r;
        if r == Response::DotProduct {
            for i in 0..self.lattice.len() {
                normalise(&mut self.weights[i * self.dim..(i + 1) * self.dim]);
            }
        }
        self
    }

    /// Names the input components (for reports and files).
    pub fn with_labels(mut self, labels: &[&str]) -> Self {
        self.labels = labels.iter().map(|s| s.to_string()).collect();
        self
    }

    /// The lattice.
    pub fn lattice(&self) -> &Lattice {
        &self.lattice
    }

    /// Input dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of neurons.
    pub fn len(&self) -> usize {
        self.lattice.len()
    }

    /// Always false.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// All weights, neuron-major.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Neuron `i`'s weights.
    pub fn weight(&self, i: usize) -> &[f64] {
        &self.weights[i * self.dim..(i + 1) * self.dim]
    }

    /// Component labels (may be empty).
    pub fn labels(&self) -> &[String] {
        &self.labels
    }

    /// Which components take part in the default winner search.
    pub fn set_matching(&mut self, mask: &[bool]) -> Result<()> {
        self.check_mask(mask)?;
        self.matching.copy_from_slice(mask);
        Ok(())
    }

    /// Which components learn (the others are frozen).
    pub fn set_learning(&mut self, mask: &[bool]) -> Result<()> {
        self.check_mask(mask)?;
        self.learning.copy_from_slice(mask);
        Ok(())
    }

    /// The learning mask.
    pub fn learning(&self) -> &[bool] {
        &self.learning
    }

    fn check_mask(&self, mask: &[bool]) -> Result<()> {
        if mask.len() != self.dim {
            return Err(SomError::Dimension {
                what: "component mask",
                expected: self.dim,
                got: mask.len(),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::batch::smooth_square;
    use super::*;
    use crate::lattice::LatticeKind;
    use crate::schedule::{Neighbourhood, Schedule, Shape};

    #[test]
    fn the_square_fast_path_equals_the_general_update() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for case in 0..200 {
            let (rows, cols) = (rng.random_range(1..12), rng.random_range(1..12));
            let toroidal = rng.random_bool(0.5);
            let lat = Lattice::new(&[rows, cols], LatticeKind::Square, toroidal).unwrap();
            let som = Som::new(lat, 3, &Init::Random { low: -1.0, high: 1.0 }, None, case).unwrap();
            let shape = if rng.random_bool(0.5) { Shape::Gaussian } else { Shape::Bubble };
            let size = rng.random_range(0.3..4.0);
            let nb = Neighbourhood { shape, size: Schedule::Constant(size) };
            let radius = nb.radius(size);
            let c = rng.random_range(0..som.len());
            let x = [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ];
            let (mut a, mut b) = (som.clone(), som.clone());
            assert!(a.update_square(&x, c, 0.3, shape, size, radius));
            b.update_general(&x, c, 0.3, &nb, size);
            for (u, v) in a.weights().iter().zip(b.weights()) {
                assert!((u - v).abs() < 1e-14, "case {case}: {u} vs {v} ({rows}×{cols}, toroidal {toroidal}, {shape:?} {size})");
            }
        }
    }

    #[test]
    fn separable_batch_smoothing_equals_the_general_sum() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for case in 0..40 {
            let (rows, cols) = (rng.random_range(1..10), rng.random_range(1..10));
            let tor = rng.random_bool(0.5);
            let lat = Lattice::new(&[rows, cols], LatticeKind::Square, tor).unwrap();
            let d = 2;
            let v: Vec<f64> = (0..rows * cols * d).map(|_| rng.random_range(0.0..1.0)).collect();
            let size = rng.random_range(0.3..3.0);
            let nb = Neighbourhood { shape: Shape::Gaussian, size: Schedule::Constant(size) };
            let radius = nb.radius(size);
            let f = |o: usize| (-((o * o) as f64) / (2.0 * size * size)).exp();
            let mut out = vec![0.0; v.len()];
            smooth_square(rows, cols, tor, radius, &f, &v, d, &mut out);
            for i in 0..lat.len() {
                let mut e = [0.0; 2];
                lat.window(i, radius, |c| {
                    let dist = lat.distance(c, i);
                    let h = if lat.steps(c, i) > radius {
                        0.0
                    } else {
                        (-dist * dist / (2.0 * size * size)).exp()
                    };
                    for k in 0..d {
                        e[k] += h * v[c * d + k];
                    }
                });
                for k in 0..d {
                    assert!((out[i * d + k] - e[k]).abs() < 1e-12, "case {case} neuron {i}");
                }
            }
        }
    }

    #[test]
    fn batch_winners_equal_the_plain_search() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let data: Vec<f64> = (0..3000).map(|_| rng.random_range(-1.0..1.0)).collect();
        let som = Som::new(
            Lattice::grid(9, 7).unwrap(),
            3,
            &Init::Random { low: -1.0, high: 1.0 },
            None,
            2,
        )
        .unwrap();
        let mut fast = vec![0; 1000];
        som.batch_winners(&data, som.batch_columns().as_ref(), &mut fast);
        let plain: Vec<usize> = (0..1000).map(|r| som.winner(&data[3 * r..3 * r + 3])).collect();
        assert_eq!(fast, plain);
    }
}
