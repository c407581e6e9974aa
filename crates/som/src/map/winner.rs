//! Winner search: the neuron whose weights respond best to an input, with a tight path for
//! full, finite inputs of 2–4 components and a masked one.

use super::{Response, Som};

impl Som {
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

    /// The winner for `x` among `candidates` (default mask; the first candidate wins ties), as
    /// the coarse-to-fine lookup searches only a subsection. `candidates` must not be empty.
    pub fn winner_in(&self, x: &[f64], candidates: &[usize]) -> usize {
        let mut best = candidates[0];
        let mut bv = f64::INFINITY;
        for &i in candidates {
            let v = self.response_of(i, x, &self.matching);
            if v < bv {
                bv = v;
                best = i;
            }
        }
        best
    }

    /// The squared distance (or minus the dot product) of neuron `i` to `x`, default mask.
    pub fn cost(&self, i: usize, x: &[f64]) -> f64 {
        self.response_of(i, x, &self.matching)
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
    pub(super) fn winner_full(&self, x: &[f64]) -> usize {
        match self.dim {
            2 => self.winner_fixed::<2>(x),
            3 => self.winner_fixed::<3>(x),
            4 => self.winner_fixed::<4>(x),
            _ => self.winner_dyn(x),
        }
    }

    #[inline]
    pub(super) fn winner_fixed<const D: usize>(&self, x: &[f64]) -> usize {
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
    pub(super) fn winner_dyn(&self, x: &[f64]) -> usize {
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
    pub(super) fn response_of(&self, i: usize, x: &[f64], mask: &[bool]) -> f64 {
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

    pub(super) fn best(
        &self,
        x: &[f64],
        mask: &[bool],
        enabled: Option<&[bool]>,
    ) -> Option<(usize, f64)> {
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
}
