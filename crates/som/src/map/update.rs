//! On-line training: Kohonen's update of the winner's neighbourhood (a separable fast path
//! for Gaussian and square neighbourhoods on square lattices), a step, a training loop
//! (docs/papers.md, "Kohonen's rule and schedules").

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::columns::Columns;
use super::init::normalise;
use super::window::{SquareWindow, WINDOW_MAX};
use super::{Response, Som};
use crate::error::Result;
use crate::schedule::{Neighbourhood, Shape, TrainSchedule};

/// The order in which training samples are presented.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Order {
    /// Sample `t mod n` at trial `t` (MiniSom's `random_order=False`).
    Cyclic,
    /// A uniformly random sample each trial, seeded.
    Random(u64),
}

impl Order {
    /// The sample index of each trial `t` over `rows` samples, in this order.
    pub(crate) fn picker(self, rows: usize) -> impl FnMut(usize) -> usize {
        let mut rng = match self {
            Order::Random(seed) => Some(ChaCha8Rng::seed_from_u64(seed)),
            Order::Cyclic => None,
        };
        move |t| match rng.as_mut() {
            Some(g) => g.random_range(0..rows),
            None => t % rows,
        }
    }
}

impl Som {
    /// The Kohonen update around winner `c`: `wᵢ += gain · h(c, i) · (x − wᵢ)` for the neurons of
    /// the neighbourhood of size `size`, on the learning components; NaN components skipped.
    /// Touches only the neighbourhood's window. Allocation-free.
    pub fn update(
        &mut self,
        x: &[f64],
        c: usize,
        gain: f64,
        neighbourhood: &Neighbourhood,
        size: f64,
    ) {
        let radius = neighbourhood.radius(size);
        if self.update_square(x, c, gain, neighbourhood.shape, size, radius) {
            return;
        }
        self.update_general(x, c, gain, neighbourhood, size);
    }

    /// The update for any lattice, mask and response.
    pub(super) fn update_general(
        &mut self,
        x: &[f64],
        c: usize,
        gain: f64,
        nb: &Neighbourhood,
        size: f64,
    ) {
        let (lat, w, d, learn) = (&self.lattice, &mut self.weights, self.dim, &self.learning);
        let dot = self.response == Response::DotProduct;
        nb.each_weight(lat, c, size, |i, _, h| {
            if h > 0.0 {
                let g = gain * h;
                let wi = &mut w[i * d..(i + 1) * d];
                for k in 0..d {
                    if learn[k] && !x[k].is_nan() {
                        wi[k] += g * (x[k] - wi[k]);
                    }
                }
                if dot {
                    normalise(wi);
                }
            }
        });
    }

    /// The common case, fast: a 2-D square lattice, Euclidean response, every component learning,
    /// no NaN. The Gaussian is separable on a square lattice, `exp(−(dr² + dc²)/2σ²) =
    /// exp(−dr²/2σ²) · exp(−dc²/2σ²)`, so a window of (2r + 1)² neurons needs 2(2r + 1)
    /// exponentials. Same result as the general path; returns false when it does not apply.
    pub(super) fn update_square(
        &mut self,
        x: &[f64],
        c: usize,
        gain: f64,
        shape: Shape,
        size: f64,
        radius: usize,
    ) -> bool {
        let mut win = SquareWindow::new();
        if !self.square_window(x, c, shape, size, radius, &mut win) {
            return false;
        }
        let (d, cols) = (self.dim, self.lattice.dims()[1]);
        for a in 0..win.nr {
            let row = win.ri[a] * cols;
            for b in 0..win.nc {
                let g = gain * win.fr[a] * win.fc[b];
                if g == 0.0 {
                    continue;
                }
                let i = row + win.ci[b];
                let wi = &mut self.weights[i * d..(i + 1) * d];
                for (wk, &xk) in wi.iter_mut().zip(x) {
                    *wk += g * (xk - *wk);
                }
            }
        }
        true
    }

    /// The window of [`Som::update_square`] around winner `c` into `w`; false (and `w`
    /// untouched) where that path does not apply.
    pub(super) fn square_window(
        &self,
        x: &[f64],
        c: usize,
        shape: Shape,
        size: f64,
        radius: usize,
        w: &mut SquareWindow,
    ) -> bool {
        let dims = self.lattice.dims();
        if dims.len() != 2
            || self.lattice.kind() != crate::lattice::LatticeKind::Square
            || self.response != Response::Euclidean
            || shape == Shape::Triangle
            || (shape == Shape::Gaussian && size <= 0.0)
            || 2 * radius + 1 > WINDOW_MAX
            || !self.learning.iter().all(|&l| l)
            || x.iter().any(|v| v.is_nan())
        {
            return false;
        }
        let (rows, cols) = (dims[0], dims[1]);
        let toroidal = self.lattice.is_toroidal();
        let (r0, c0) = (c / cols, c % cols);
        let (mut ro, mut co) = ([0usize; WINDOW_MAX], [0usize; WINDOW_MAX]);
        w.nr = axis_window(rows, r0, radius, toroidal, &mut w.ri, &mut ro);
        w.nc = axis_window(cols, c0, radius, toroidal, &mut w.ci, &mut co);
        // The factor of each offset 0 ..= radius once (rows and columns share them).
        let inv = if shape == Shape::Gaussian { 1.0 / (2.0 * size * size) } else { 0.0 };
        let mut f = [0.0f64; WINDOW_MAX];
        for (o, fo) in f.iter_mut().enumerate().take(radius + 1) {
            *fo = if shape == Shape::Gaussian {
                (-((o * o) as f64) * inv).exp()
            } else {
                (o <= radius) as u8 as f64
            };
        }
        for k in 0..w.nr {
            w.fr[k] = f[ro[k]];
        }
        for k in 0..w.nc {
            w.fc[k] = f[co[k]];
        }
        true
    }

    /// Moves neuron `i`'s learning components a share `g` of the way to `x` (NaN components
    /// skipped; renormalised under the dot-product response): one neuron of an update.
    pub fn pull(&mut self, i: usize, x: &[f64], g: f64) {
        let d = self.dim;
        let wi = &mut self.weights[i * d..(i + 1) * d];
        for k in 0..d {
            if self.learning[k] && !x[k].is_nan() {
                wi[k] += g * (x[k] - wi[k]);
            }
        }
        if self.response == Response::DotProduct {
            normalise(wi);
        }
    }

    /// Kohonen's update around `c` as [`Som::pull`] on each neuron of the neighbourhood
    /// window (weight `gain · h(c, i)`), calling `moved(i, Δwᵢ)` after each neuron that moved,
    /// for maps of at most 16 components (larger maps are updated without the calls). This is
    /// how a map that carries values per neuron (a local linear map) follows its centres
    /// without copying the lattice. Allocation-free.
    pub fn update_each(
        &mut self,
        x: &[f64],
        c: usize,
        gain: f64,
        nb: &Neighbourhood,
        size: f64,
        mut moved: impl FnMut(usize, &[f64]),
    ) {
        let (lat, w, d, learn) = (&self.lattice, &mut self.weights, self.dim, &self.learning);
        let dot = self.response == Response::DotProduct;
        let mut dw = [0.0; 16];
        nb.each_weight(lat, c, size, |i, _, h| {
            let g = gain * h;
            if g <= 0.0 {
                return;
            }
            let wi = &mut w[i * d..(i + 1) * d];
            let track = d <= 16;
            if track {
                dw[..d].copy_from_slice(wi);
            }
            for k in 0..d {
                if learn[k] && !x[k].is_nan() {
                    wi[k] += g * (x[k] - wi[k]);
                }
            }
            if dot {
                normalise(wi);
            }
            if track {
                for (v, n) in dw[..d].iter_mut().zip(wi.iter()) {
                    *v = n - *v;
                }
                moved(i, &dw[..d]);
            }
        });
    }

    /// One trial of on-line training at trial `t` of `total`: winner, then update. Returns the
    /// winner.
    #[inline]
    pub fn step(&mut self, x: &[f64], t: usize, total: usize, sched: &TrainSchedule) -> usize {
        let c = self.winner(x);
        let gain = sched.gain.value(t, total);
        let size = sched.neighbourhood.size.value(t, total);
        self.update(x, c, gain, &sched.neighbourhood, size);
        c
    }

    /// On-line training on `data` (row-major `n × dim`) for `trials` trials: a loop over
    /// [`Som::winner`] and [`Som::update`] (on a 2-D square lattice run on the weights by
    /// component, with the same results).
    pub fn train(
        &mut self,
        data: &[f64],
        trials: usize,
        sched: &TrainSchedule,
        order: Order,
    ) -> Result<()> {
        sched.validate()?;
        let rows = self.check_data(data)?;
        let mut pick = order.picker(rows);
        // The common case — a 2-D square lattice, Euclidean response, every component
        // matching and learning, a separable shape — runs on the weights by component (the
        // winner search and the update both across neurons a vector at a time), written back
        // at the end: the same numbers. (Elsewhere the update is the general one, which the
        // columns would have to follow by a copy each trial.)
        let dims = self.lattice.dims();
        if dims.len() == 2
            && self.lattice.kind() == crate::lattice::LatticeKind::Square
            && sched.neighbourhood.shape != Shape::Triangle
            && self.response == Response::Euclidean
            && self.matching.iter().all(|&m| m)
            && self.learning.iter().all(|&l| l)
        {
            let mut cols = Columns::of(self);
            cols.train(self, data, trials, sched, &mut pick);
            cols.store(self);
            return Ok(());
        }
        for t in 0..trials {
            let r = pick(t);
            let x = &data[r * self.dim..(r + 1) * self.dim];
            self.step(x, t, trials, sched);
        }
        Ok(())
    }
}

/// Window positions along one lattice axis of `n`, centred at `at`, as `Lattice::window`
/// visits them: indices into `idx`, step offsets from `at` into `off`; returns the count.
pub(super) fn axis_window(
    n: usize,
    at: usize,
    radius: usize,
    toroidal: bool,
    idx: &mut [usize],
    off: &mut [usize],
) -> usize {
    let mut k = 0;
    if toroidal && 2 * radius + 1 < n {
        for j in 0..2 * radius + 1 {
            idx[k] = (at + n - radius % n + j) % n;
            off[k] = j.abs_diff(radius);
            k += 1;
        }
    } else {
        let (lo, hi) = if toroidal {
            (0, n - 1)
        } else {
            (at.saturating_sub(radius), (at + radius).min(n - 1))
        };
        for i in lo..=hi {
            let dlt = i.abs_diff(at);
            idx[k] = i;
            off[k] = if toroidal { dlt.min(n - dlt) } else { dlt };
            k += 1;
        }
    }
    k
}
