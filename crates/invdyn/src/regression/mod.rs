//! Regularised linear least squares, the regularisation chosen on validation rows: what the
//! linear baseline, the known layers and the random features all solve.
//!
//! The design's columns are scaled to unit root-mean-square, then one thin SVD
//! `Â = U S Vᵀ` gives every candidate at once: ridge `w = V diag(s/(s²+λ)) Uᵀ b` over a grid of
//! λ, and truncated SVD (singular values below `τ s_max` dropped) over a grid of τ. Each
//! output takes the candidate with the least validation error (ties to the stronger
//! regularisation); without validation rows, the ridge λ of least generalised
//! cross-validation error (Golub, Heath & Wahba 1979).

mod linear;

use faer::{Mat, MatRef};
use serde::{Deserialize, Serialize};

pub use linear::{Baseline, Linear};

use crate::error::{InvdynError, Result};

/// How one output's weights were regularised.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Regularization {
    /// Ridge: `λ` on the unit-RMS columns.
    Ridge {
        /// λ (0 is plain least squares).
        lambda: f64,
    },
    /// Truncated SVD: singular values below `threshold × s_max` dropped.
    Truncated {
        /// Relative threshold.
        threshold: f64,
        /// Singular values kept.
        rank: usize,
    },
}

impl std::fmt::Display for Regularization {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Regularization::Ridge { lambda } => write!(f, "ridge {lambda:.0e}"),
            Regularization::Truncated { rank, .. } => write!(f, "tsvd rank {rank}"),
        }
    }
}

/// Ridge λ candidates, strongest first: 10², 10^1.5, …, 10⁻¹².
fn ridge_grid() -> Vec<f64> {
    (0..=28).map(|k| 10f64.powf(2.0 - 0.5 * k as f64)).collect()
}

/// Truncation thresholds, strongest first: 10⁻¹ … 10⁻¹⁰.
fn truncation_grid() -> Vec<f64> {
    (1..=10).map(|k| 10f64.powi(-k)).collect()
}

/// How the regularisation is chosen.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Select<'a> {
    /// The candidate of least squared error on these rows (design, targets).
    Validation(MatRef<'a, f64>, MatRef<'a, f64>),
    /// Ridge by generalised cross-validation on the fitting rows.
    Gcv,
    /// Given, one per output (a refit with choices made before).
    Fixed(&'a [Regularization]),
}

/// A solved regression.
#[derive(Debug, Clone)]
pub(crate) struct Solved {
    /// `columns × outputs`, in the design's own units.
    pub(crate) weights: Mat<f64>,
    /// Per output.
    pub(crate) choices: Vec<Regularization>,
    /// `s_max / s_min` of the unit-RMS design (∞ when a column is never excited).
    pub(crate) condition: f64,
}

/// The unit-RMS design's thin SVD and what the selection reads of it.
struct Decomposition {
    /// Each column's RMS (1 for a column that is zero or not finite).
    scale: Vec<f64>,
    /// `V` of the SVD, `columns × rank`.
    v: Mat<f64>,
    /// The singular values.
    s: Vec<f64>,
    /// The largest singular value.
    smax: f64,
    /// `Uᵀ b`, `rank × outputs`.
    utb: Mat<f64>,
    /// `s_max / s_min` (∞ when a column is never excited).
    condition: f64,
}

impl Decomposition {
    /// Scales `a`'s columns to unit RMS, checks every value finite, and decomposes.
    fn new(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<Self> {
        let (rows, cols) = (a.nrows(), a.ncols());
        let scale: Vec<f64> = (0..cols)
            .map(|k| {
                let s = (a.col(k).iter().map(|v| v * v).sum::<f64>() / rows as f64).sqrt();
                if s > 0.0 && s.is_finite() {
                    s
                } else {
                    1.0
                }
            })
            .collect();
        let dead = (0..cols).any(|k| a.col(k).iter().all(|v| *v == 0.0));
        let an = Mat::from_fn(rows, cols, |r, c| a[(r, c)] / scale[c]);
        if an.col_iter().any(|c| c.iter().any(|v| !v.is_finite()))
            || b.col_iter().any(|c| c.iter().any(|v| !v.is_finite()))
        {
            return Err(InvdynError::Numerical {
                what: "regression",
                message: "a design or target value is not finite".into(),
            });
        }
        let svd = an.thin_svd().map_err(|e| InvdynError::Numerical {
            what: "regression",
            message: format!("the SVD did not converge ({e:?})"),
        })?;
        let s: Vec<f64> = svd.S().column_vector().iter().copied().collect();
        let smax = s.iter().copied().fold(0.0, f64::max);
        let smin = s.iter().copied().fold(f64::INFINITY, f64::min);
        let condition = if dead || smin <= 0.0 { f64::INFINITY } else { smax / smin };
        let utb = svd.U().transpose() * b;
        Ok(Decomposition { scale, v: svd.V().to_owned(), s, smax, utb, condition })
    }

    /// The candidates: every ridge of the grid, every truncation threshold (with its rank).
    fn candidates(&self) -> Vec<Regularization> {
        ridge_grid()
            .into_iter()
            .map(|lambda| Regularization::Ridge { lambda })
            .chain(truncation_grid().into_iter().map(|threshold| Regularization::Truncated {
                threshold,
                rank: self.s.iter().filter(|&&x| x >= threshold * self.smax).count(),
            }))
            .collect()
    }

    /// The filter factor of singular value `i` under `reg` (`rows` scale the ridge).
    fn filter(&self, reg: Regularization, i: usize, rows: usize) -> f64 {
        let si = self.s[i];
        match reg {
            Regularization::Ridge { lambda } => {
                let d = si * si + lambda * rows as f64;
                if d > 0.0 {
                    si / d
                } else {
                    0.0
                }
            }
            Regularization::Truncated { threshold, .. } => {
                if si >= threshold * self.smax && si > 0.0 {
                    1.0 / si
                } else {
                    0.0
                }
            }
        }
    }

    /// Output `o`'s coefficients in the SVD's basis under `reg`.
    fn coefficients(&self, reg: Regularization, o: usize, rows: usize) -> Vec<f64> {
        (0..self.s.len()).map(|i| self.filter(reg, i, rows) * self.utb[(i, o)]).collect()
    }

    /// Per output, the candidate of least squared error on the validation rows.
    fn by_validation(
        &self,
        va: MatRef<'_, f64>,
        vb: MatRef<'_, f64>,
        rows: usize,
    ) -> Vec<Regularization> {
        let candidates = self.candidates();
        let avn = Mat::from_fn(va.nrows(), self.scale.len(), |r, c| va[(r, c)] / self.scale[c]);
        let p = &avn * &self.v;
        (0..self.utb.ncols())
            .map(|o| {
                let mut best = (f64::INFINITY, candidates[0]);
                for &reg in &candidates {
                    let g = self.coefficients(reg, o, rows);
                    let mut err = 0.0;
                    for r in 0..va.nrows() {
                        let pred: f64 = (0..self.s.len()).map(|i| p[(r, i)] * g[i]).sum();
                        err += (pred - vb[(r, o)]).powi(2);
                    }
                    if err < best.0 {
                        best = (err, reg);
                    }
                }
                best.1
            })
            .collect()
    }

    /// Per output, the ridge of least generalised cross-validation score on the fitting rows.
    fn by_gcv(&self, b: MatRef<'_, f64>, rows: usize) -> Vec<Regularization> {
        let candidates = self.candidates();
        let s = &self.s;
        (0..b.ncols())
            .map(|o| {
                let btb: f64 = b.col(o).iter().map(|x| x * x).sum();
                let proj: f64 = (0..s.len()).map(|i| self.utb[(i, o)].powi(2)).sum();
                let mut best = (f64::INFINITY, candidates[0]);
                for &reg in candidates.iter().filter(|c| matches!(c, Regularization::Ridge { .. }))
                {
                    let Regularization::Ridge { lambda } = reg else { continue };
                    let l = lambda * rows as f64;
                    let mut rss = (btb - proj).max(0.0);
                    let mut df = 0.0;
                    for i in 0..s.len() {
                        let d = s[i] * s[i] + l;
                        let shrink = if d > 0.0 { l / d } else { 1.0 };
                        rss += (shrink * self.utb[(i, o)]).powi(2);
                        df += if d > 0.0 { s[i] * s[i] / d } else { 0.0 };
                    }
                    let gcv = rows as f64 * rss / (rows as f64 - df).max(1e-9).powi(2);
                    if gcv < best.0 {
                        best = (gcv, reg);
                    }
                }
                best.1
            })
            .collect()
    }

    /// The weights in the design's own units, each output regularised by its choice.
    fn weights(&self, choices: &[Regularization], rows: usize) -> Mat<f64> {
        let cols = self.scale.len();
        let mut weights = Mat::zeros(cols, choices.len());
        for (o, &reg) in choices.iter().enumerate() {
            let g = self.coefficients(reg, o, rows);
            for c in 0..cols {
                let w: f64 = (0..self.s.len()).map(|i| self.v[(c, i)] * g[i]).sum();
                weights[(c, o)] = w / self.scale[c];
            }
        }
        weights
    }
}

/// Solves `a w ≈ b` for every column of `b`, regularised as `select` says: the design scaled
/// to unit-RMS columns and decomposed once, each output's regularisation chosen on it, then
/// the weights.
///
/// # Errors
/// Mismatched sizes, no rows, non-finite values, or an SVD that does not converge.
pub(crate) fn solve(a: MatRef<'_, f64>, b: MatRef<'_, f64>, select: Select<'_>) -> Result<Solved> {
    let _clean = crate::simd::CleanUpperOnDrop;
    let (rows, cols, outs) = (a.nrows(), a.ncols(), b.ncols());
    if rows == 0 || cols == 0 || b.nrows() != rows {
        return Err(InvdynError::TooFewRows {
            rows,
            needed: format!("a design of {rows} × {cols} for {} target rows", b.nrows()),
        });
    }
    let d = Decomposition::new(a, b)?;
    let choices: Vec<Regularization> = match select {
        Select::Fixed(c) => {
            if c.len() != outs {
                return Err(InvdynError::Mismatch {
                    what: "regularisation",
                    message: format!("{} choices for {outs} outputs", c.len()),
                });
            }
            c.to_vec()
        }
        Select::Validation(va, vb) => d.by_validation(va, vb, rows),
        Select::Gcv => d.by_gcv(b, rows),
    };
    Ok(Solved { weights: d.weights(&choices, rows), choices, condition: d.condition })
}

/// A row-major block (`rows × width`) as a matrix.
pub(crate) fn matrix(v: &[f64], width: usize) -> Mat<f64> {
    let rows = v.len() / width.max(1);
    Mat::from_fn(rows, width, |r, c| v[r * width + c])
}

#[cfg(test)]
mod tests {
    use super::{solve, Regularization, Select};
    use faer::Mat;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Few rows, many nearly collinear columns, noisy targets: least squares overfits.
    fn problem(rows: usize, seed: u64) -> (Mat<f64>, Mat<f64>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let a = Mat::from_fn(rows, 30, |r, c| {
            ((r as f64 * 0.1 + 0.01 * c as f64) * (1.0 + c as f64 * 0.05)).sin()
        });
        let b = Mat::from_fn(rows, 2, |r, o| {
            a[(r, 0)] * (1.0 + o as f64) - a[(r, 3)] + 0.3 * rng.random_range(-1.0..1.0)
        });
        (a, b)
    }

    fn error(a: &Mat<f64>, b: &Mat<f64>, w: &Mat<f64>, o: usize) -> f64 {
        (0..a.nrows())
            .map(|r| {
                ((0..a.ncols()).map(|c| a[(r, c)] * w[(c, o)]).sum::<f64>() - b[(r, o)]).powi(2)
            })
            .sum()
    }

    #[test]
    fn the_choice_is_the_candidate_of_least_validation_error() {
        let (a, b) = problem(40, 1);
        let (va, vb) = problem(60, 2);
        let chosen =
            solve(a.as_ref(), b.as_ref(), Select::Validation(va.as_ref(), vb.as_ref())).unwrap();
        let mut candidates: Vec<Regularization> = super::ridge_grid()
            .into_iter()
            .map(|lambda| Regularization::Ridge { lambda })
            .collect();
        candidates.extend(
            super::truncation_grid()
                .into_iter()
                .map(|threshold| Regularization::Truncated { threshold, rank: 0 }),
        );
        for o in 0..2 {
            let best = error(&va, &vb, &chosen.weights, o);
            for c in &candidates {
                let w = solve(a.as_ref(), b.as_ref(), Select::Fixed(&[*c, *c])).unwrap().weights;
                assert!(
                    best <= error(&va, &vb, &w, o) * (1.0 + 1e-9),
                    "{c:?} beats {:?}",
                    chosen.choices[o]
                );
            }
        }
        // Here least squares overfits: the choice regularises.
        let ls = solve(
            a.as_ref(),
            b.as_ref(),
            Select::Fixed(&[Regularization::Ridge { lambda: 0.0 }; 2]),
        )
        .unwrap();
        assert!(error(&va, &vb, &chosen.weights, 0) < 0.5 * error(&va, &vb, &ls.weights, 0));
        assert!(chosen.condition > 1e3, "{}", chosen.condition);
    }

    #[test]
    fn generalised_cross_validation_takes_its_minimum_and_plain_data_get_least_squares() {
        let (a, b) = problem(40, 1);
        let g = solve(a.as_ref(), b.as_ref(), Select::Gcv).unwrap();
        // The choice minimises n·RSS/(n − df)² over the ridge grid, RSS from the residuals
        // and df the hat matrix's trace (columns scaled to unit RMS, as the solver does).
        let n = a.nrows() as f64;
        let scale: Vec<f64> = (0..a.ncols())
            .map(|c| ((0..a.nrows()).map(|r| a[(r, c)].powi(2)).sum::<f64>() / n).sqrt())
            .collect();
        let an = nalgebra::DMatrix::from_fn(a.nrows(), a.ncols(), |r, c| a[(r, c)] / scale[c]);
        let gram = an.transpose() * &an;
        for o in 0..2 {
            let gcv = |lambda: f64| {
                let w = solve(
                    a.as_ref(),
                    b.as_ref(),
                    Select::Fixed(&[Regularization::Ridge { lambda }; 2]),
                )
                .unwrap()
                .weights;
                let mut reg = gram.clone();
                for k in 0..reg.nrows() {
                    reg[(k, k)] += lambda * n;
                }
                let hat = &an * reg.try_inverse().unwrap() * an.transpose();
                n * error(&a, &b, &w, o) / (n - hat.trace()).powi(2)
            };
            let Regularization::Ridge { lambda } = g.choices[o] else { panic!("{:?}", g.choices) };
            let best = super::ridge_grid().into_iter().map(gcv).fold(f64::INFINITY, f64::min);
            assert!(gcv(lambda) <= best * (1.0 + 1e-6), "output {o}: {} vs {best}", gcv(lambda));
        }
        // Noise-free, well-conditioned: the weights are exact.
        let a = Mat::from_fn(50, 3, |r, c| {
            ((r * (c + 1)) as f64 * 0.37).sin() + if c == 0 { 1.0 } else { 0.0 }
        });
        let b = Mat::from_fn(50, 1, |r, _| 2.0 * a[(r, 0)] - 0.5 * a[(r, 1)] + 0.25 * a[(r, 2)]);
        let s = solve(a.as_ref(), b.as_ref(), Select::Validation(a.as_ref(), b.as_ref())).unwrap();
        for (k, want) in [2.0, -0.5, 0.25].iter().enumerate() {
            assert!((s.weights[(k, 0)] - want).abs() < 1e-6, "{k}: {}", s.weights[(k, 0)]);
        }
    }
}
