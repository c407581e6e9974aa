//! The self-organizing map: weights on a lattice, the winner search, the Kohonen update, on-line
//! and batch training, initialisation, masks, save and load.

use std::path::Path;

use nalgebra::{DMatrix, SymmetricEigen};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{config, Result, SomError};
use crate::lattice::Lattice;
use crate::schedule::{Neighbourhood, Schedule, Shape};

/// Version of the map file format.
pub const MAP_VERSION: u32 = 1;
/// Format tag of a map file.
pub const MAP_FORMAT: &str = "neuromotor-som";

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

/// Gain and neighbourhood schedules of on-line training.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainSchedule {
    /// Gain a(t).
    pub gain: Schedule,
    /// Neighbourhood and its size over time.
    pub neighbourhood: Neighbourhood,
}

impl TrainSchedule {
    /// Checks both schedules.
    pub fn validate(&self) -> Result<()> {
        self.gain.validate("gain")?;
        self.neighbourhood.validate("neighbourhood")
    }
}

/// The order in which training samples are presented.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Order {
    /// Sample `t mod n` at trial `t` (MiniSom's `random_order=False`).
    Cyclic,
    /// A uniformly random sample each trial, seeded.
    Random(u64),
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

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MapFile {
    format: String,
    version: u32,
    map: Som,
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

    /// The winner for `x` with the default matching mask. NaN components are skipped.
    #[inline]
    pub fn winner(&self, x: &[f64]) -> usize {
        if self.response == Response::Euclidean
            && self.matching.iter().all(|&m| m)
            && x.iter().all(|v| !v.is_nan())
        {
            return self.winner_full(x);
        }
        self.best(x, &self.matching, None).map_or(0, |b| b.0)
    }

    /// The winner for `x` matching only the components where `mask` is true.
    pub fn winner_masked(&self, x: &[f64], mask: &[bool]) -> usize {
        self.best(x, mask, None).map_or(0, |b| b.0)
    }

    /// The winner among the neurons where `enabled` is true (None when none is).
    pub fn winner_among(&self, x: &[f64], mask: &[bool], enabled: &[bool]) -> Option<usize> {
        self.best(x, mask, Some(enabled)).map(|b| b.0)
    }

    /// The best and second-best neurons for `x` (default mask).
    pub fn best_two(&self, x: &[f64]) -> (usize, usize) {
        let (mut b, mut bv, mut s, mut sv) = (0, f64::INFINITY, 0, f64::INFINITY);
        for i in 0..self.len() {
            let v = self.response_of(i, x, &self.matching);
            if v < bv {
                s = b;
                sv = bv;
                b = i;
                bv = v;
            } else if v < sv {
                s = i;
                sv = v;
            }
        }
        (b, s)
    }

    /// Tight loop: every component, no NaN; fixed-size loops for small dimensions.
    #[inline]
    fn winner_full(&self, x: &[f64]) -> usize {
        match self.dim {
            2 => self.winner_fixed::<2>(x),
            3 => self.winner_fixed::<3>(x),
            4 => self.winner_fixed::<4>(x),
            _ => self.winner_dyn(x),
        }
    }

    #[inline]
    fn winner_fixed<const D: usize>(&self, x: &[f64]) -> usize {
        let x: &[f64; D] = x.try_into().expect("dim checked");
        let mut best = 0;
        let mut bv = f64::INFINITY;
        for (i, w) in self.weights.chunks_exact(D).enumerate() {
            let w: &[f64; D] = w.try_into().expect("chunks of D");
            let mut s = 0.0;
            for k in 0..D {
                let e = w[k] - x[k];
                s += e * e;
            }
            if s < bv {
                bv = s;
                best = i;
            }
        }
        best
    }

    #[inline]
    fn winner_dyn(&self, x: &[f64]) -> usize {
        let d = self.dim;
        let mut best = 0;
        let mut bv = f64::INFINITY;
        for (i, w) in self.weights.chunks_exact(d).enumerate() {
            let mut s = 0.0;
            for (a, b) in w.iter().zip(x) {
                let e = a - b;
                s += e * e;
            }
            if s < bv {
                bv = s;
                best = i;
            }
        }
        best
    }

    /// Response as a cost (smaller is better): squared distance, or minus the dot product.
    #[inline]
    fn response_of(&self, i: usize, x: &[f64], mask: &[bool]) -> f64 {
        let w = self.weight(i);
        let mut s = 0.0;
        for k in 0..self.dim {
            if mask[k] && !x[k].is_nan() {
                s += match self.response {
                    Response::Euclidean => (w[k] - x[k]) * (w[k] - x[k]),
                    Response::DotProduct => -w[k] * x[k],
                };
            }
        }
        s
    }

    fn best(&self, x: &[f64], mask: &[bool], enabled: Option<&[bool]>) -> Option<(usize, f64)> {
        let mut out: Option<(usize, f64)> = None;
        for i in 0..self.len() {
            if enabled.is_some_and(|e| !e[i]) {
                continue;
            }
            let v = self.response_of(i, x, mask);
            if out.is_none_or(|(_, bv)| v < bv) {
                out = Some((i, v));
            }
        }
        out
    }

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
        self.update_general(x, c, gain, neighbourhood.shape, size, radius);
    }

    /// The update for any lattice, mask and response.
    fn update_general(
        &mut self,
        x: &[f64],
        c: usize,
        gain: f64,
        shape: Shape,
        size: f64,
        radius: usize,
    ) {
        let (lat, w, d, learn) = (&self.lattice, &mut self.weights, self.dim, &self.learning);
        let dot = self.response == Response::DotProduct;
        lat.window(c, radius, |i| {
            let h = match shape {
                Shape::Bubble => (lat.steps(c, i) <= radius) as u8 as f64,
                Shape::Gaussian => {
                    if size <= 0.0 {
                        (i == c) as u8 as f64
                    } else {
                        if lat.steps(c, i) > radius {
                            0.0
                        } else {
                            let dist = lat.distance(c, i);
                            (-dist * dist / (2.0 * size * size)).exp()
                        }
                    }
                }
                Shape::Triangle => {
                    if size <= 0.0 {
                        (i == c) as u8 as f64
                    } else {
                        (1.0 - lat.distance(c, i) / size).max(0.0)
                    }
                }
            };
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
    fn update_square(
        &mut self,
        x: &[f64],
        c: usize,
        gain: f64,
        shape: Shape,
        size: f64,
        radius: usize,
    ) -> bool {
        const MAX: usize = 65;
        let dims = self.lattice.dims();
        if dims.len() != 2
            || self.lattice.kind() != crate::lattice::LatticeKind::Square
            || self.response != Response::Euclidean
            || shape == Shape::Triangle
            || (shape == Shape::Gaussian && size <= 0.0)
            || 2 * radius + 1 > MAX
            || !self.learning.iter().all(|&l| l)
            || x.iter().any(|v| v.is_nan())
        {
            return false;
        }
        let (rows, cols) = (dims[0], dims[1]);
        let toroidal = self.lattice.is_toroidal();
        let (r0, c0) = (c / cols, c % cols);
        let (mut ri, mut ro, mut ci, mut co) =
            ([0usize; MAX], [0usize; MAX], [0usize; MAX], [0usize; MAX]);
        let nr = axis_window(rows, r0, radius, toroidal, &mut ri, &mut ro);
        let nc = axis_window(cols, c0, radius, toroidal, &mut ci, &mut co);
        let mut fr = [0.0f64; MAX];
        let mut fc = [0.0f64; MAX];
        let inv = if shape == Shape::Gaussian { 1.0 / (2.0 * size * size) } else { 0.0 };
        for k in 0..nr {
            fr[k] = if shape == Shape::Gaussian {
                (-((ro[k] * ro[k]) as f64) * inv).exp()
            } else {
                (ro[k] <= radius) as u8 as f64
            };
        }
        for k in 0..nc {
            fc[k] = if shape == Shape::Gaussian {
                (-((co[k] * co[k]) as f64) * inv).exp()
            } else {
                (co[k] <= radius) as u8 as f64
            };
        }
        let d = self.dim;
        for a in 0..nr {
            let row = ri[a] * cols;
            for b in 0..nc {
                let g = gain * fr[a] * fc[b];
                if g == 0.0 {
                    continue;
                }
                let i = row + ci[b];
                let wi = &mut self.weights[i * d..(i + 1) * d];
                for (wk, &xk) in wi.iter_mut().zip(x) {
                    *wk += g * (xk - *wk);
                }
            }
        }
        true
    }

    /// Winners of every row of `data` for batch training: exact, pruned by the triangle
    /// inequality on weight norms (`‖x − w‖ ≥ |‖x‖ − ‖w‖|`), starting from each sample's
    /// previous winner; ties go to the lower index, as in the plain search.
    fn batch_winners(&self, data: &[f64], prev: &[usize]) -> Vec<usize> {
        let d = self.dim;
        let rows = data.len() / d;
        if self.response != Response::Euclidean || !self.matching.iter().all(|&m| m) {
            return (0..rows)
                .into_par_iter()
                .with_min_len(256)
                .map(|r| self.winner(&data[r * d..(r + 1) * d]))
                .collect();
        }
        let mut norms: Vec<(f64, usize)> = (0..self.len())
            .map(|i| (self.weight(i).iter().map(|v| v * v).sum::<f64>().sqrt(), i))
            .collect();
        norms.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let dist = |x: &[f64], i: usize| -> f64 {
            let mut s = 0.0;
            for (a, b) in self.weight(i).iter().zip(x) {
                let e = a - b;
                s += e * e;
            }
            s
        };
        (0..rows)
            .into_par_iter()
            .with_min_len(256)
            .map(|r| {
                let x = &data[r * d..(r + 1) * d];
                if x.iter().any(|v| v.is_nan()) {
                    return self.winner(x);
                }
                let xn = x.iter().map(|v| v * v).sum::<f64>().sqrt();
                let mut best_i = prev[r];
                let mut best = dist(x, best_i);
                let slack = |b: f64| b * (1.0 + 1e-12) + 1e-300;
                let start = norms.partition_point(|&(nv, _)| nv < xn);
                let consider = |i: usize, best: &mut f64, best_i: &mut usize| {
                    let v = dist(x, i);
                    if v < *best || (v == *best && i < *best_i) {
                        *best = v;
                        *best_i = i;
                    }
                };
                let mut up = start;
                while up < norms.len() {
                    let (nv, i) = norms[up];
                    if (nv - xn) * (nv - xn) > slack(best) {
                        break;
                    }
                    consider(i, &mut best, &mut best_i);
                    up += 1;
                }
                let mut down = start;
                while down > 0 {
                    let (nv, i) = norms[down - 1];
                    if (nv - xn) * (nv - xn) > slack(best) {
                        break;
                    }
                    consider(i, &mut best, &mut best_i);
                    down -= 1;
                }
                best_i
            })
            .collect()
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
    /// [`Som::winner`] and [`Som::update`].
    pub fn train(
        &mut self,
        data: &[f64],
        trials: usize,
        sched: &TrainSchedule,
        order: Order,
    ) -> Result<()> {
        sched.validate()?;
        let rows = self.check_data(data)?;
        let mut rng = match order {
            Order::Random(seed) => Some(ChaCha8Rng::seed_from_u64(seed)),
            Order::Cyclic => None,
        };
        for t in 0..trials {
            let r = match rng.as_mut() {
                Some(g) => g.random_range(0..rows),
                None => t % rows,
            };
            let x = &data[r * self.dim..(r + 1) * self.dim];
            self.step(x, t, trials, sched);
        }
        Ok(())
    }

    fn check_data(&self, data: &[f64]) -> Result<usize> {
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

    /// Batch training (Kohonen's batch map): each epoch assigns every sample to its winner (in
    /// parallel, deterministically) and sets each weight to the neighbourhood-weighted mean of
    /// the samples; the neighbourhood size follows `neighbourhood.size` over the epochs.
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
        for e in 0..epochs {
            let size = neighbourhood.size.value(e, epochs);
            winners = self.batch_winners(data, &winners);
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
                    lat.window(i, radius, |c| {
                        let h = match shape {
                            Shape::Bubble => (lat.steps(c, i) <= radius) as u8 as f64,
                            Shape::Gaussian if size > 0.0 => {
                                if lat.steps(c, i) > radius {
                                    0.0
                                } else {
                                    let dist = lat.distance(c, i);
                                    (-dist * dist / (2.0 * size * size)).exp()
                                }
                            }
                            Shape::Triangle if size > 0.0 => {
                                (1.0 - lat.distance(c, i) / size).max(0.0)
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

    /// The map as JSON.
    pub fn to_json(&self) -> Result<String> {
        if let Some(i) = self.weights.iter().position(|w| !w.is_finite()) {
            return Err(config(format!("weights[{i}]"), "is not finite; refusing to save"));
        }
        let f = MapFile { format: MAP_FORMAT.into(), version: MAP_VERSION, map: self.clone() };
        serde_json::to_string(&f)
            .map_err(|e| SomError::Parse { file: "<map>".into(), message: e.to_string() })
    }

    /// Parses [`Som::to_json`]'s output; `file` names the source in errors.
    pub fn from_json(text: &str, file: &str) -> Result<Som> {
        let parse =
            |e: serde_json::Error| SomError::Parse { file: file.into(), message: e.to_string() };
        let v: serde_json::Value = serde_json::from_str(text).map_err(parse)?;
        match v.get("version").and_then(|v| v.as_u64()) {
            Some(found) if found > MAP_VERSION as u64 => {
                return Err(SomError::Version {
                    file: file.into(),
                    found: found as u32,
                    supported: MAP_VERSION,
                })
            }
            Some(_) => {}
            None => {
                return Err(SomError::Parse {
                    file: file.into(),
                    message: "missing field `version`".into(),
                })
            }
        }
        let f: MapFile = serde_json::from_str(text).map_err(parse)?;
        if f.format != MAP_FORMAT {
            return Err(SomError::Parse {
                file: file.into(),
                message: format!("field `format` is '{}', not '{MAP_FORMAT}'", f.format),
            });
        }
        let m = f.map;
        let n = m.lattice.len();
        // Re-validate what serde cannot: the lattice and the sizes.
        Lattice::new(m.lattice.dims(), m.lattice.kind(), m.lattice.is_toroidal()).map_err(|e| {
            SomError::Parse { file: file.into(), message: format!("map.lattice: {e}") }
        })?;
        if m.weights.len() != n * m.dim || m.matching.len() != m.dim || m.learning.len() != m.dim {
            return Err(SomError::Parse {
                file: file.into(),
                message: format!(
                    "map.weights has {} values; {} neurons × {} components need {}",
                    m.weights.len(),
                    n,
                    m.dim,
                    n * m.dim
                ),
            });
        }
        if let Some(i) = m.weights.iter().position(|w| !w.is_finite()) {
            return Err(SomError::Parse {
                file: file.into(),
                message: format!("map.weights[{i}] is not finite"),
            });
        }
        Ok(m)
    }

    /// Saves atomically (temporary file, then rename).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let text = self.to_json()?;
        let io = |cause| SomError::Io { path: path.to_path_buf(), cause };
        let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let tmp = dir.join(format!(
            ".{}.tmp{}",
            path.file_name().and_then(|n| n.to_str()).unwrap_or("map"),
            std::process::id()
        ));
        std::fs::write(&tmp, text).map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// Loads a map saved by [`Som::save`].
    pub fn load(path: impl AsRef<Path>) -> Result<Som> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|cause| SomError::Io { path: path.to_path_buf(), cause })?;
        Som::from_json(&text, &path.display().to_string())
    }
}

/// Window positions along one lattice axis of `n`, centred at `at`, as `Lattice::window`
/// visits them: indices into `idx`, step offsets from `at` into `off`; returns the count.
fn axis_window(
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

/// Separable neighbourhood smoothing on a 2-D square lattice: `out_i = Σ_c h(c, i) v_c` with
/// `h = f(dr) f(dc)`, as two one-dimensional passes.
fn smooth_square(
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

fn check_range(field: &str, low: f64, high: f64) -> Result<()> {
    if !(low.is_finite() && high.is_finite() && low <= high) {
        return Err(config(field, format!("needs finite low ≤ high, got [{low}, {high}]")));
    }
    Ok(())
}

fn normalise(w: &mut [f64]) {
    let n = w.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n > 0.0 {
        w.iter_mut().for_each(|x| *x /= n);
    }
}

fn pca_init(lattice: &Lattice, dim: usize, data: &[f64], weights: &mut [f64]) -> Result<()> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::LatticeKind;
    use rand::{Rng, SeedableRng};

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
            let radius = Neighbourhood { shape, size: Schedule::Constant(size) }.radius(size);
            let c = rng.random_range(0..som.len());
            let x = [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ];
            let (mut a, mut b) = (som.clone(), som.clone());
            assert!(a.update_square(&x, c, 0.3, shape, size, radius));
            b.update_general(&x, c, 0.3, shape, size, radius);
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
    fn pruned_batch_winners_equal_the_plain_search() {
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
        let prev: Vec<usize> = (0..1000).map(|i| (i * 7) % som.len()).collect();
        let fast = som.batch_winners(&data, &prev);
        let plain: Vec<usize> = (0..1000).map(|r| som.winner(&data[3 * r..3 * r + 3])).collect();
        assert_eq!(fast, plain);
    }
}
