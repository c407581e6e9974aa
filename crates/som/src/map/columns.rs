//! The weights by component ("structure of arrays"): column `k` holds component `k` of every
//! neuron, padded with NaN to a multiple of [`LANES`]. The winner search then runs across
//! neurons eight at a time — the distances of neighbouring neurons in one vector, the running
//! minimum and its index per lane — where the row-major weights allow one neuron at a time.
//!
//! The search is exact and equal to [`Som::winner`]'s plain loop: each distance is the same
//! sum in the same order (`((0 + e₀²) + e₁²) + …`), no multiply-add is fused, and ties go to
//! the lower index (each lane keeps its first minimum; the lanes are merged by value, then
//! index). A padded neuron's distance is NaN and never wins. The kernel is compiled twice —
//! for AVX2, chosen at run time, and for the baseline target — with the same results.

use super::window::{SquareWindow, WINDOW_MAX};
use super::Som;
use crate::schedule::TrainSchedule;

/// Lanes of the search (two AVX2 vectors; sixteen measured no faster).
const LANES: usize = 8;

/// The weights of a map by component, for the vectorised winner search.
#[derive(Debug, Clone)]
pub(crate) struct Columns {
    dim: usize,
    /// Neurons, padded to a multiple of [`LANES`].
    padded: usize,
    n: usize,
    data: Vec<f64>,
    avx2: bool,
}

impl Columns {
    /// The columns of `som`'s weights.
    pub(crate) fn of(som: &Som) -> Columns {
        let (n, dim) = (som.len(), som.dim);
        let padded = n.div_ceil(LANES) * LANES;
        let mut c = Columns { dim, padded, n, data: vec![f64::NAN; dim * padded], avx2: avx2() };
        c.refresh(som);
        c
    }

    /// Copies every weight of `som` (a map of the same size).
    pub(crate) fn refresh(&mut self, som: &Som) {
        debug_assert!(som.len() == self.n && som.dim == self.dim);
        for (i, w) in som.weights.chunks_exact(self.dim).enumerate() {
            self.set(i, w);
        }
    }

    /// Writes the columns back into `som`'s weights.
    pub(crate) fn store(&self, som: &mut Som) {
        for (i, w) in som.weights.chunks_exact_mut(self.dim).enumerate() {
            for (k, v) in w.iter_mut().enumerate() {
                *v = self.data[k * self.padded + i];
            }
        }
    }

    /// On-line training as [`Som::train`]'s loop of winner and update, on the columns: the
    /// square lattice's update across the neurons of each window row, component by component.
    /// `som` gives the lattice and the general update (run on its weights, written back and
    /// read again, when the square path does not apply); its weights are stale until
    /// [`Columns::store`].
    pub(crate) fn train(
        &mut self,
        som: &mut Som,
        data: &[f64],
        trials: usize,
        sched: &TrainSchedule,
        pick: &mut impl FnMut(usize) -> usize,
    ) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: AVX2 was detected when the columns were built.
            unsafe { self.train_avx2(som, data, trials, sched, pick) };
            return;
        }
        self.train_body(som, data, trials, sched, pick)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn train_avx2(
        &mut self,
        som: &mut Som,
        data: &[f64],
        trials: usize,
        sched: &TrainSchedule,
        pick: &mut impl FnMut(usize) -> usize,
    ) {
        self.train_body(som, data, trials, sched, pick)
    }

    #[inline(always)]
    fn train_body(
        &mut self,
        som: &mut Som,
        data: &[f64],
        trials: usize,
        sched: &TrainSchedule,
        pick: &mut impl FnMut(usize) -> usize,
    ) {
        let d = self.dim;
        let nb = &sched.neighbourhood;
        let cols = som.lattice.dims().last().copied().unwrap_or(1);
        let mut win = SquareWindow::new();
        for t in 0..trials {
            let r = pick(t);
            let x = &data[r * d..(r + 1) * d];
            let nan = x.iter().any(|v| v.is_nan());
            let c = if nan {
                self.store(som);
                som.winner(x)
            } else {
                self.scan(x)
            };
            let gain = sched.gain.value(t, trials);
            let size = nb.size.value(t, trials);
            let radius = nb.radius(size);
            match som.square_window(x, c, nb.shape, size, radius, &mut win) {
                true => self.pull_window(&win, cols, x, gain),
                false => {
                    self.store(som);
                    som.update_general(x, c, gain, nb, size);
                    self.refresh(som);
                }
            }
        }
    }

    /// `wᵢ += g · (x − wᵢ)` over the window, `g = gain · fr · fc` as the row-major update
    /// forms it, skipping `g = 0` as it does; each run of adjacent columns four neurons at a
    /// time, all components of those four together (one loop a run: its exit is the one
    /// branch the processor mispredicts).
    #[inline(always)]
    fn pull_window(&mut self, win: &SquareWindow, cols: usize, x: &[f64], gain: f64) {
        match self.dim {
            2 => self.pull_window_fixed::<2>(win, cols, x, gain),
            3 => self.pull_window_fixed::<3>(win, cols, x, gain),
            4 => self.pull_window_fixed::<4>(win, cols, x, gain),
            _ => self.pull_window_dyn(win, cols, x, gain),
        }
    }

    #[inline(always)]
    fn pull_window_fixed<const D: usize>(
        &mut self,
        win: &SquareWindow,
        cols: usize,
        x: &[f64],
        gain: f64,
    ) {
        let x: [f64; D] = std::array::from_fn(|k| x[k]);
        let p = self.padded;
        let data = &mut self.data[..D * p];
        let mut g = [0.0; WINDOW_MAX];
        // The factors are positive or zero and rounding is monotone, so a row has a zero
        // factor exactly when its smallest product is zero.
        let fc_min = win.fc[..win.nc].iter().copied().fold(f64::INFINITY, f64::min);
        for a in 0..win.nr {
            let ga = gain * win.fr[a];
            for b in 0..win.nc {
                g[b] = ga * win.fc[b];
            }
            // Factors of exactly zero (a zero gain, an underflow) leave their neurons
            // untouched, as the row-major update skips them.
            let skip = ga * fc_min == 0.0;
            let row = win.ri[a] * cols;
            let mut b = 0;
            while b < win.nc {
                let mut e = b + 1;
                while e < win.nc && win.ci[e] == win.ci[e - 1] + 1 {
                    e += 1;
                }
                let base = row + win.ci[b];
                let len = e - b;
                let gs = &g[b..e];
                let mut j = 0;
                if !skip {
                    while j + 4 <= len {
                        let gj: &[f64; 4] = gs[j..j + 4].try_into().expect("four");
                        for (k, &xk) in x.iter().enumerate() {
                            let at = k * p + base + j;
                            let w: &mut [f64; 4] =
                                (&mut data[at..at + 4]).try_into().expect("four");
                            for l in 0..4 {
                                w[l] += gj[l] * (xk - w[l]);
                            }
                        }
                        j += 4;
                    }
                }
                while j < len {
                    if gs[j] != 0.0 {
                        for (k, &xk) in x.iter().enumerate() {
                            let w = &mut data[k * p + base + j];
                            *w += gs[j] * (xk - *w);
                        }
                    }
                    j += 1;
                }
                b = e;
            }
        }
    }

    fn pull_window_dyn(&mut self, win: &SquareWindow, cols: usize, x: &[f64], gain: f64) {
        for a in 0..win.nr {
            let ga = gain * win.fr[a];
            let row = win.ri[a] * cols;
            for b in 0..win.nc {
                let g = ga * win.fc[b];
                if g == 0.0 {
                    continue;
                }
                let i = row + win.ci[b];
                for (k, &xk) in x.iter().enumerate() {
                    let w = &mut self.data[k * self.padded + i];
                    *w += g * (xk - *w);
                }
            }
        }
    }

    /// Neuron `i`'s weights.
    #[inline]
    pub(crate) fn set(&mut self, i: usize, w: &[f64]) {
        for (k, &v) in w.iter().enumerate() {
            self.data[k * self.padded + i] = v;
        }
    }

    /// The winner for `x` (every component matching, none NaN): [`Som::winner_full`]'s answer.
    pub(crate) fn winner(&self, x: &[f64]) -> usize {
        debug_assert_eq!(x.len(), self.dim);
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: AVX2 was detected when the columns were built.
            return unsafe { self.winner_avx2(x) };
        }
        self.scan(x)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn winner_avx2(&self, x: &[f64]) -> usize {
        self.scan(x)
    }

    #[inline(always)]
    fn scan(&self, x: &[f64]) -> usize {
        match self.dim {
            2 => self.scan_fixed::<2>(x),
            3 => self.scan_fixed::<3>(x),
            4 => self.scan_fixed::<4>(x),
            _ => self.scan_dyn(x),
        }
    }

    #[inline(always)]
    fn scan_fixed<const D: usize>(&self, x: &[f64]) -> usize {
        let x: [f64; D] = std::array::from_fn(|k| x[k]);
        let cols: [&[f64]; D] =
            std::array::from_fn(|k| &self.data[k * self.padded..(k + 1) * self.padded]);
        let mut best = [f64::INFINITY; LANES];
        let mut at = [0.0; LANES];
        let mut jv = LANE_INDEX;
        for j in (0..self.padded).step_by(LANES) {
            // `0 + e₀²` is `e₀²` (a square is never −0), so the sum starts from it.
            let c0: &[f64; LANES] = cols[0][j..j + LANES].try_into().expect("padded");
            let mut s: [f64; LANES] = std::array::from_fn(|l| (c0[l] - x[0]) * (c0[l] - x[0]));
            for k in 1..D {
                let c: &[f64; LANES] = cols[k][j..j + LANES].try_into().expect("padded");
                for l in 0..LANES {
                    let e = c[l] - x[k];
                    s[l] += e * e;
                }
            }
            keep_lower(&mut best, &mut at, &s, &jv);
            jv = jv.map(|v| v + LANES as f64);
        }
        merge(&best, &at)
    }

    fn scan_dyn(&self, x: &[f64]) -> usize {
        let mut best = [f64::INFINITY; LANES];
        let mut at = [0.0; LANES];
        let mut jv = LANE_INDEX;
        for j in (0..self.padded).step_by(LANES) {
            let mut s = [0.0; LANES];
            for (k, &xk) in x.iter().enumerate() {
                let c = &self.data[k * self.padded + j..k * self.padded + j + LANES];
                for l in 0..LANES {
                    let e = c[l] - xk;
                    s[l] += e * e;
                }
            }
            keep_lower(&mut best, &mut at, &s, &jv);
            jv = jv.map(|v| v + LANES as f64);
        }
        merge(&best, &at)
    }
}

/// Each lane keeps the smaller of its minimum and `s` (the first on a tie), branch-free. The
/// indices are kept as f64 (exact below 2⁵³) so that the selection is one vector blend per
/// four lanes, as the values' is; as integers the compiler picked lane by lane.
#[inline(always)]
fn keep_lower(best: &mut [f64; LANES], at: &mut [f64; LANES], s: &[f64; LANES], j: &[f64; LANES]) {
    for l in 0..LANES {
        let lower = s[l] < best[l];
        best[l] = if lower { s[l] } else { best[l] };
        at[l] = if lower { j[l] } else { at[l] };
    }
}

/// The lanes' minima merged: the smallest value, the lowest index among equals (0 when no
/// distance was below infinity, as the plain loop answers).
#[inline(always)]
fn merge(best: &[f64; LANES], at: &[f64; LANES]) -> usize {
    let (mut v, mut i) = (f64::INFINITY, 0.0);
    for l in 0..LANES {
        if best[l] < v || (best[l] == v && best[l] < f64::INFINITY && at[l] < i) {
            v = best[l];
            i = at[l];
        }
    }
    i as usize
}

/// Lane indices `0 … LANES − 1` as f64.
const LANE_INDEX: [f64; LANES] = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];

fn avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::Lattice;
    use crate::map::Init;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn training_on_the_columns_is_the_step_loop_bit_for_bit() {
        use crate::lattice::LatticeKind;
        use crate::map::Order;
        use crate::schedule::{Neighbourhood, Schedule, Shape};
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let lattices = [
            Lattice::grid(12, 9).unwrap(),
            Lattice::new(&[10, 10], LatticeKind::Square, true).unwrap(),
            Lattice::new(&[6, 7], LatticeKind::Hexagonal, false).unwrap(),
            Lattice::new(&[4, 4, 3], LatticeKind::Square, false).unwrap(),
        ];
        for (li, lattice) in lattices.into_iter().enumerate() {
            for (shape, to) in
                [(Shape::Gaussian, 0.0), (Shape::Bubble, 0.4), (Shape::Triangle, 0.5)]
            {
                for dim in [2, 4, 5] {
                    let mut data: Vec<f64> =
                        (0..300 * dim).map(|_| rng.random_range(-1.0..1.0)).collect();
                    // A NaN component now and then (the general path, and back).
                    data[17 * dim + 1] = f64::NAN;
                    data[211 * dim] = f64::NAN;
                    let som = Som::new(
                        lattice.clone(),
                        dim,
                        &Init::Random { low: -1.0, high: 1.0 },
                        None,
                        3,
                    )
                    .unwrap();
                    let sched = TrainSchedule {
                        gain: Schedule::Linear { from: 0.5, to: 0.01 },
                        // Down to zero: the Gaussian's size-0 end runs the general update.
                        neighbourhood: Neighbourhood {
                            shape,
                            size: Schedule::Linear { from: 4.0, to },
                        },
                    };
                    let (mut a, mut b) = (som.clone(), som);
                    a.train(&data, 900, &sched, Order::Random(5)).unwrap();
                    let mut pick = Order::Random(5).picker(300);
                    for t in 0..900 {
                        let r = pick(t);
                        b.step(&data[r * dim..(r + 1) * dim], t, 900, &sched);
                    }
                    let bits = |s: &Som| s.weights.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&a), bits(&b), "lattice {li}, {shape:?}, dim {dim}");
                }
            }
        }
    }

    #[test]
    fn the_column_search_is_the_plain_search() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for (rows, cols, dim) in [(9, 7, 2), (20, 20, 4), (5, 3, 3), (4, 4, 6), (1, 1, 4)] {
            let som = Som::new(
                Lattice::grid(rows, cols).unwrap(),
                dim,
                &Init::Random { low: -1.0, high: 1.0 },
                None,
                rows as u64,
            )
            .unwrap();
            let mut c = Columns::of(&som);
            for t in 0..2000 {
                // Some inputs equal to a neuron (a zero distance), some far outside.
                let x: Vec<f64> = if t % 7 == 0 {
                    som.weight(t % som.len()).to_vec()
                } else {
                    (0..dim).map(|_| rng.random_range(-3.0..3.0)).collect()
                };
                let plain = som.winner(&x);
                assert_eq!(c.winner(&x), plain, "{rows}×{cols}×{dim} input {t}");
                c.avx2 = false;
                assert_eq!(c.winner(&x), plain, "baseline, {rows}×{cols}×{dim} input {t}");
                c.avx2 = avx2();
            }
        }
        // Ties: every neuron equal, so the first wins.
        let som = Som::new(Lattice::grid(5, 5).unwrap(), 2, &Init::Given(vec![0.5; 50]), None, 0)
            .unwrap();
        assert_eq!(Columns::of(&som).winner(&[0.1, 0.2]), 0);
        assert_eq!(som.winner(&[0.1, 0.2]), 0);
    }
}
