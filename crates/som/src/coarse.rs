//! The coarse-to-fine lookup (Sayers §4.2.3): a small map selects an overlapping subsection
//! of a large one and only that subsection is searched, so a query costs the small map plus
//! one subsection instead of the whole large map; and the large map can be trained piecewise
//! through the same subsections (only the selected subsection is read and written), as a small
//! processor array would evaluate a large network.
//!
//! Two ways to make the subsections:
//! - [`CoarseToFine::proportional`]: coarse neuron `c` owns the block of the fine lattice at
//!   the same relative place, widened by `overlap` steps on every side. This needs the two
//!   maps to be aligned, as they are when the fine map starts from [`CoarseToFine::interpolate`]
//!   of the coarse one and is trained piecewise.
//! - [`CoarseToFine::from_data`]: coarse neuron `c` owns the fine winners of the samples it
//!   wins, widened by `margin` lattice steps; this works for any two maps of the same data.

use crate::error::{config, Result, SomError};
use crate::lattice::{Lattice, LatticeKind};
use crate::map::{Order, Som};
use crate::schedule::{TrainSchedule, WeightCache};

/// A coarse map and, per coarse neuron, the fine neurons it selects.
#[derive(Debug, Clone)]
pub struct CoarseToFine {
    coarse: Som,
    sections: Vec<Vec<usize>>,
    fine_len: usize,
}

fn square_dims(l: &Lattice, what: &str) -> Result<()> {
    if l.kind() != LatticeKind::Square || l.is_toroidal() {
        return Err(config(what, "proportional subsections need a square, non-toroidal lattice"));
    }
    Ok(())
}

impl CoarseToFine {
    /// Subsections at the same relative place in the fine lattice, `overlap` steps wider on
    /// every side.
    ///
    /// # Errors
    /// The lattices differ in their number of axes, are not square and non-toroidal, or the
    /// coarse one is larger than the fine one on some axis.
    pub fn proportional(coarse: Som, fine: &Lattice, overlap: usize) -> Result<Self> {
        let (cl, fl) = (coarse.lattice().clone(), fine);
        square_dims(&cl, "coarse")?;
        square_dims(fl, "fine")?;
        if cl.dims().len() != fl.dims().len() {
            return Err(config(
                "fine",
                "the coarse and fine lattices need the same number of axes",
            ));
        }
        if cl.dims().iter().zip(fl.dims()).any(|(c, f)| c > f) {
            return Err(config(
                "coarse",
                "the coarse lattice must not be larger than the fine one",
            ));
        }
        let sections = (0..cl.len())
            .map(|c| {
                let cc = cl.coords(c);
                let mut ranges = [(0usize, 1usize); 3];
                for (a, (&k, &f)) in cl.dims().iter().zip(fl.dims()).enumerate() {
                    let lo = (cc[a] * f) / k;
                    let hi = ((cc[a] + 1) * f).div_ceil(k);
                    ranges[a] = (lo.saturating_sub(overlap), (hi + overlap).min(f));
                }
                let mut s = Vec::new();
                for i0 in ranges[0].0..ranges[0].1 {
                    for i1 in ranges[1].0..ranges[1].1 {
                        for i2 in ranges[2].0..ranges[2].1 {
                            s.push(fl.index([i0, i1, i2]));
                        }
                    }
                }
                s
            })
            .collect();
        Ok(CoarseToFine { coarse, sections, fine_len: fl.len() })
    }

    /// Subsections from data: coarse neuron `c` selects the full-search fine winners of the
    /// samples `c` wins, each widened to its lattice window of `margin` steps. A coarse neuron
    /// that wins no sample takes the subsection of the nearest (in weights) one that does.
    ///
    /// # Errors
    /// The maps' input sizes differ, or `data` is empty or not a multiple of the input size.
    pub fn from_data(coarse: Som, fine: &Som, data: &[f64], margin: usize) -> Result<Self> {
        let d = coarse.dim();
        if fine.dim() != d {
            return Err(SomError::Dimension {
                what: "fine map inputs",
                expected: d,
                got: fine.dim(),
            });
        }
        if data.is_empty() || data.len() % d != 0 {
            return Err(SomError::Dimension {
                what: "data (multiple of dim)",
                expected: d,
                got: data.len(),
            });
        }
        let mut owned = vec![vec![false; fine.len()]; coarse.len()];
        for x in data.chunks_exact(d) {
            let (c, f) = (coarse.winner(x), fine.winner(x));
            fine.lattice().window(f, margin, |i| owned[c][i] = true);
        }
        let mut sections: Vec<Vec<usize>> = owned
            .iter()
            .map(|o| o.iter().enumerate().filter(|(_, &b)| b).map(|(i, _)| i).collect())
            .collect();
        let filled: Vec<usize> = (0..coarse.len()).filter(|&c| !sections[c].is_empty()).collect();
        for c in 0..coarse.len() {
            if sections[c].is_empty() {
                let w = coarse.weight(c);
                let near = filled
                    .iter()
                    .copied()
                    .min_by(|&a, &b| coarse.cost(a, w).total_cmp(&coarse.cost(b, w)));
                sections[c] =
                    near.map_or_else(|| (0..fine.len()).collect(), |n| sections[n].clone());
            }
        }
        Ok(CoarseToFine { coarse, sections, fine_len: fine.len() })
    }

    /// The coarse map.
    pub fn coarse(&self) -> &Som {
        &self.coarse
    }

    /// Coarse neuron `c`'s subsection of the fine lattice.
    pub fn section(&self, c: usize) -> &[usize] {
        &self.sections[c]
    }

    /// The fine winner for `x`, searching only the subsection the coarse winner selects.
    pub fn winner(&self, fine: &Som, x: &[f64]) -> usize {
        fine.winner_in(x, &self.sections[self.coarse.winner(x)])
    }

    /// Neurons evaluated for `x`: the coarse map plus the selected subsection.
    pub fn cost(&self, x: &[f64]) -> usize {
        self.coarse.len() + self.sections[self.coarse.winner(x)].len()
    }

    /// The fine map's starting weights: the coarse map's weights interpolated multilinearly
    /// onto the fine lattice (neuron centres at the same relative places).
    ///
    /// # Errors
    /// As [`CoarseToFine::proportional`].
    pub fn interpolate(coarse: &Som, fine: &Lattice) -> Result<Vec<f64>> {
        let cl = coarse.lattice();
        square_dims(cl, "coarse")?;
        square_dims(fine, "fine")?;
        if cl.dims().len() != fine.dims().len() {
            return Err(config(
                "fine",
                "the coarse and fine lattices need the same number of axes",
            ));
        }
        let d = coarse.dim();
        let axes = cl.dims().len();
        let mut out = vec![0.0; fine.len() * d];
        for i in 0..fine.len() {
            let fc = fine.coords(i);
            // Per axis: the two coarse coordinates and the weight of the upper one.
            let mut lohi = [(0usize, 0usize, 0.0f64); 3];
            for a in 0..axes {
                let (k, f) = (cl.dims()[a], fine.dims()[a]);
                let pos =
                    ((fc[a] as f64 + 0.5) * k as f64 / f as f64 - 0.5).clamp(0.0, (k - 1) as f64);
                let lo = pos.floor() as usize;
                let hi = (lo + 1).min(k - 1);
                lohi[a] = (lo, hi, pos - lo as f64);
            }
            for corner in 0..(1usize << axes) {
                let mut c = [0usize; 3];
                let mut g = 1.0;
                for a in 0..axes {
                    let (lo, hi, t) = lohi[a];
                    if corner >> a & 1 == 1 {
                        c[a] = hi;
                        g *= t;
                    } else {
                        c[a] = lo;
                        g *= 1.0 - t;
                    }
                }
                if g == 0.0 {
                    continue;
                }
                let w = coarse.weight(cl.index(c));
                for k in 0..d {
                    out[i * d + k] += g * w[k];
                }
            }
        }
        Ok(out)
    }

    /// Trains `fine` piecewise: each trial finds the coarse winner, searches only its
    /// subsection for the fine winner, and updates only the subsection's neurons (the
    /// neighbourhood function of `sched` around the fine winner, cut at the subsection).
    ///
    /// # Errors
    /// The schedule is invalid, the fine map's size differs from the subsections', or `data` is
    /// not a multiple of the input size.
    pub fn train_piecewise(
        &self,
        fine: &mut Som,
        data: &[f64],
        trials: usize,
        sched: &TrainSchedule,
        order: Order,
    ) -> Result<()> {
        sched.validate()?;
        if fine.len() != self.fine_len {
            return Err(SomError::Dimension {
                what: "fine map neurons",
                expected: self.fine_len,
                got: fine.len(),
            });
        }
        let d = fine.dim();
        if data.is_empty() || data.len() % d != 0 || d != self.coarse.dim() {
            return Err(SomError::Dimension {
                what: "data (multiple of dim)",
                expected: d,
                got: data.len(),
            });
        }
        let mut pick = order.picker(data.len() / d);
        let lat = fine.lattice().clone();
        for t in 0..trials {
            let r = pick(t);
            let x = &data[r * d..(r + 1) * d];
            let section = &self.sections[self.coarse.winner(x)];
            let win = fine.winner_in(x, section);
            let gain = sched.gain.value(t, trials);
            let size = sched.neighbourhood.size.value(t, trials);
            let (cw, mut cache) = (lat.coords(win), WeightCache::new());
            for &i in section {
                let h = cache.weight_at(
                    &sched.neighbourhood,
                    &lat,
                    (win, cw),
                    (i, lat.coords(i)),
                    size,
                );
                if h > 0.0 {
                    fine.pull(i, x, gain * h);
                }
            }
        }
        Ok(())
    }
}
