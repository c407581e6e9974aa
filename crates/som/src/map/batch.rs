//! Batch training: every sample's winner (the exact search over the weights by component),
//! then the weights as neighbourhood-weighted means, smoothed separably.

use rayon::prelude::*;

use super::columns::Columns;
use super::update::axis_window;
use super::{Response, Som};
use crate::error::{config, Result, SomError};
use crate::schedule::{Neighbourhood, Shape};

impl Som {
    pub(super) fn check_data(&self, data: &[f64]) -> Result<usize> {
        if data.is_empty() || data.len() % self.dim != 0 {
            return Err(SomError::Dimension {
                what: "data (a multiple of dim)",
                expected: self.dim,
                got: data.len(),
            });
        }
        if let Some(i) = data.iter().position(|v| v.is_infinite()) {
            return Err(config(
                "data",
                format!("row {}, component {} is infinite", i / self.dim, i % self.dim),
            ));
        }
        Ok(data.len() / self.dim)
    }

    /// The weights by component for the batch winner search, where it applies (Euclidean
    /// response, every component matching).
    pub(super) fn batch_columns(&self) -> Option<Columns> {
        (self.response == Response::Euclidean && self.matching.iter().all(|&m| m))
            .then(|| Columns::of(self))
    }

    /// Winners of every row of `data` into `out`, in parallel over rows: exact, the plain
    /// search's answers (ties to the lower index), searched in `cols` (this map's weights by
    /// component, [`Som::batch_columns`]) when given.
    pub(super) fn batch_winners(&self, data: &[f64], cols: Option<&Columns>, out: &mut [usize]) {
        let d = self.dim;
        out.par_iter_mut().with_min_len(256).enumerate().for_each(|(r, w)| {
            let x = &data[r * d..(r + 1) * d];
            *w = match cols {
                Some(c) if !x.iter().any(|v| v.is_nan()) => c.winner(x),
                _ => self.winner(x),
            };
        });
    }

    /// Batch training (Kohonen's batch map): each epoch assigns every sample to its winner (in
    /// parallel, deterministically) and sets each weight to the neighbourhood-weighted mean of
    /// the samples; the neighbourhood size follows `neighbourhood.size` over the epochs.
    // Over 80 lines: one epoch's winners, per-neuron sums, separable smoothing and update share
    // the epoch's buffers.
    pub fn train_batch(
        &mut self,
        data: &[f64],
        epochs: usize,
        neighbourhood: &Neighbourhood,
    ) -> Result<()> {
        neighbourhood.validate("neighbourhood")?;
        let rows = self.check_data(data)?;
        let (n, d) = (self.len(), self.dim);
        let mut sums = vec![0.0; n * d];
        let mut counts = vec![0.0; n * d];
        let mut winners = vec![0usize; rows];
        let mut cols = self.batch_columns();
        for e in 0..epochs {
            let size = neighbourhood.size.value(e, epochs);
            if let Some(c) = cols.as_mut() {
                c.refresh(self);
            }
            self.batch_winners(data, cols.as_ref(), &mut winners);
            sums.iter_mut().for_each(|s| *s = 0.0);
            counts.iter_mut().for_each(|s| *s = 0.0);
            for (r, &c) in winners.iter().enumerate() {
                for k in 0..d {
                    let v = data[r * d + k];
                    if !v.is_nan() {
                        sums[c * d + k] += v;
                        counts[c * d + k] += 1.0;
                    }
                }
            }
            let radius = neighbourhood.radius(size);
            let shape = neighbourhood.shape;
            let dims = self.lattice.dims().to_vec();
            if dims.len() == 2
                && self.lattice.kind() == crate::lattice::LatticeKind::Square
                && (shape == Shape::Bubble || (shape == Shape::Gaussian && size > 0.0))
            {
                let inv = if shape == Shape::Gaussian { 1.0 / (2.0 * size * size) } else { 0.0 };
                let f = |o: usize| {
                    if shape == Shape::Gaussian {
                        (-((o * o) as f64) * inv).exp()
                    } else {
                        1.0
                    }
                };
                let mut num = vec![0.0; n * d];
                let mut den = vec![0.0; n * d];
                let tor = self.lattice.is_toroidal();
                smooth_square(dims[0], dims[1], tor, radius, &f, &sums, d, &mut num);
                smooth_square(dims[0], dims[1], tor, radius, &f, &counts, d, &mut den);
                for i in 0..n {
                    for k in 0..d {
                        if self.learning[k] && den[i * d + k] > 0.0 {
                            self.weights[i * d + k] = num[i * d + k] / den[i * d + k];
                        }
                    }
                }
                continue;
            }
            let lat = &self.lattice;
            let new: Vec<Option<Vec<f64>>> = (0..n)
                .into_par_iter()
                .with_min_len(64)
                .map(|i| {
                    let mut num = vec![0.0; d];
                    let mut den = vec![0.0; d];
                    let ci = lat.coords(i);
                    lat.window_at(i, radius, |c, cc| {
                        let h = match shape {
                            Shape::Bubble => (lat.steps_at(cc, ci) <= radius) as u8 as f64,
                            Shape::Gaussian if size > 0.0 => {
                                if lat.steps_at(cc, ci) > radius {
                                    0.0
                                } else {
                                    let dist = lat.distance_at(cc, ci);
                                    (-dist * dist / (2.0 * size * size)).exp()
                                }
                            }
                            Shape::Triangle if size > 0.0 => {
                                (1.0 - lat.distance_at(cc, ci) / size).max(0.0)
                            }
                            _ => (c == i) as u8 as f64,
                        };
                        if h > 0.0 {
                            for k in 0..d {
                                num[k] += h * sums[c * d + k];
                                den[k] += h * counts[c * d + k];
                            }
                        }
                    });
                    den.iter().any(|&x| x > 0.0).then(|| {
                        (0..d)
                            .map(|k| if den[k] > 0.0 { num[k] / den[k] } else { f64::NAN })
                            .collect()
                    })
                })
                .collect();
            for (i, w) in new.into_iter().enumerate() {
                if let Some(w) = w {
                    for k in 0..d {
                        if self.learning[k] && !w[k].is_nan() {
                            self.weights[i * d + k] = w[k];
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// Separable neighbourhood smoothing on a 2-D square lattice: `out_i = Σ_c h(c, i) v_c` with
/// `h = f(dr) f(dc)`, as two one-dimensional passes.
#[expect(clippy::too_many_arguments, reason = "the lattice's shape, the kernel, and the buffers")]
pub(super) fn smooth_square(
    rows: usize,
    cols: usize,
    toroidal: bool,
    radius: usize,
    f: &dyn Fn(usize) -> f64,
    v: &[f64],
    d: usize,
    out: &mut [f64],
) {
    let m = 2 * radius + 1;
    let (mut idx, mut off) =
        (vec![0usize; m.max(rows).max(cols)], vec![0usize; m.max(rows).max(cols)]);
    let mut tmp = vec![0.0; v.len()];
    for c in 0..cols {
        let k = axis_window(cols, c, radius, toroidal, &mut idx, &mut off);
        for r in 0..rows {
            let o = &mut tmp[(r * cols + c) * d..(r * cols + c + 1) * d];
            for j in 0..k {
                let w = f(off[j]);
                let src = &v[(r * cols + idx[j]) * d..(r * cols + idx[j] + 1) * d];
                for q in 0..d {
                    o[q] += w * src[q];
                }
            }
        }
    }
    out.iter_mut().for_each(|x| *x = 0.0);
    for r in 0..rows {
        let k = axis_window(rows, r, radius, toroidal, &mut idx, &mut off);
        for c in 0..cols {
            let o = &mut out[(r * cols + c) * d..(r * cols + c + 1) * d];
            for j in 0..k {
                let w = f(off[j]);
                let src = &tmp[(idx[j] * cols + c) * d..(idx[j] * cols + c + 1) * d];
                for q in 0..d {
                    o[q] += w * src[q];
                }
            }
        }
    }
}
