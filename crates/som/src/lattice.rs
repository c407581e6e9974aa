//! Lattices of neurons: 1-, 2- or 3-D, square or hexagonal (2-D), optionally toroidal, with
//! distances that are right for each (hexagonal neighbours at distance 1).

use serde::{Deserialize, Serialize};

use crate::error::{config, Result};

/// Square (rectangular) or hexagonal arrangement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LatticeKind {
    /// Neurons on integer coordinates.
    Square,
    /// 2-D only: odd rows shifted by half a spacing, rows √3/2 apart, so all six neighbours are
    /// at distance 1.
    Hexagonal,
}

/// Which neurons count as adjacent (for topographic error, U-matrix, path planning).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Connectivity {
    /// Axis neighbours only (4 in 2-D, 2 in 1-D, 6 in 3-D); on a hexagonal lattice, the six.
    Four,
    /// All neurons at Chebyshev distance 1 (8 in 2-D, 26 in 3-D); on a hexagonal lattice, the six.
    Eight,
}

/// A lattice of neurons.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Lattice {
    dims: Vec<usize>,
    kind: LatticeKind,
    toroidal: bool,
}

impl Lattice {
    /// A lattice with the given extents (1 to 3 axes, row-major: the last axis varies fastest).
    ///
    /// # Errors
    /// Zero or more than three axes, an empty axis, a hexagonal lattice that is not 2-D, or a
    /// toroidal hexagonal lattice with an odd number of rows (it would not close).
    pub fn new(dims: &[usize], kind: LatticeKind, toroidal: bool) -> Result<Self> {
        if dims.is_empty() || dims.len() > 3 {
            return Err(config("lattice.dims", format!("1 to 3 axes, got {}", dims.len())));
        }
        if dims.contains(&0) {
            return Err(config("lattice.dims", "every axis needs at least one neuron"));
        }
        if kind == LatticeKind::Hexagonal && dims.len() != 2 {
            return Err(config("lattice.kind", "a hexagonal lattice is 2-D"));
        }
        if kind == LatticeKind::Hexagonal && toroidal && dims[0] % 2 == 1 {
            return Err(config(
                "lattice.dims",
                "a toroidal hexagonal lattice needs an even number of rows",
            ));
        }
        Ok(Lattice { dims: dims.to_vec(), kind, toroidal })
    }

    /// A `rows × cols` square lattice.
    pub fn grid(rows: usize, cols: usize) -> Result<Self> {
        Self::new(&[rows, cols], LatticeKind::Square, false)
    }

    /// Extents.
    pub fn dims(&self) -> &[usize] {
        &self.dims
    }

    /// Kind.
    pub fn kind(&self) -> LatticeKind {
        self.kind
    }

    /// Whether opposite edges are joined.
    pub fn is_toroidal(&self) -> bool {
        self.toroidal
    }

    /// Number of neurons.
    pub fn len(&self) -> usize {
        self.dims.iter().product()
    }

    /// Always false (a lattice has at least one neuron).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Integer coordinates of neuron `i` (unused axes 0).
    pub fn coords(&self, mut i: usize) -> [usize; 3] {
        let mut c = [0; 3];
        for a in (0..self.dims.len()).rev() {
            c[a] = i % self.dims[a];
            i /= self.dims[a];
        }
        c
    }

    /// The neuron at integer coordinates `c`.
    pub fn index(&self, c: [usize; 3]) -> usize {
        let mut i = 0;
        for a in 0..self.dims.len() {
            i = i * self.dims[a] + c[a];
        }
        i
    }

    /// Position in the plane (or space) of neuron `i`, used for Euclidean lattice distances.
    pub fn position(&self, i: usize) -> [f64; 3] {
        self.position_at(self.coords(i))
    }

    /// [`Lattice::position`] from integer coordinates.
    fn position_at(&self, c: [usize; 3]) -> [f64; 3] {
        match self.kind {
            LatticeKind::Square => [c[0] as f64, c[1] as f64, c[2] as f64],
            LatticeKind::Hexagonal => {
                let (r, col) = (c[0] as f64, c[1] as f64);
                [r * 3f64.sqrt() / 2.0, col + if c[0] % 2 == 1 { 0.5 } else { 0.0 }, 0.0]
            }
        }
    }

    /// Euclidean distance between two neurons in the lattice (through the wrap when toroidal).
    pub fn distance(&self, i: usize, j: usize) -> f64 {
        self.distance_at(self.coords(i), self.coords(j))
    }

    /// [`Lattice::distance`] between neurons given by their integer coordinates (what
    /// [`Lattice::window_at`] hands out: no division per neuron).
    pub fn distance_at(&self, i: [usize; 3], j: [usize; 3]) -> f64 {
        let (a, b) = (self.position_at(i), self.position_at(j));
        let period = self.periods();
        let mut s = 0.0;
        for k in 0..3 {
            let mut d = (a[k] - b[k]).abs();
            if self.toroidal && period[k] > 0.0 {
                d = d.min(period[k] - d);
            }
            s += d * d;
        }
        s.sqrt()
    }

    fn periods(&self) -> [f64; 3] {
        let mut p = [0.0; 3];
        match self.kind {
            LatticeKind::Square => {
                for a in 0..self.dims.len() {
                    p[a] = self.dims[a] as f64;
                }
            }
            LatticeKind::Hexagonal => {
                p[0] = self.dims[0] as f64 * 3f64.sqrt() / 2.0;
                p[1] = self.dims[1] as f64;
            }
        }
        p
    }

    /// Step distance: Chebyshev on a square lattice (the "square neighbourhood" of half-width
    /// h is every neuron with step distance ≤ h), hex steps on a hexagonal one.
    pub fn steps(&self, i: usize, j: usize) -> usize {
        self.steps_at(self.coords(i), self.coords(j))
    }

    /// [`Lattice::steps`] between neurons given by their integer coordinates.
    pub fn steps_at(&self, a: [usize; 3], b: [usize; 3]) -> usize {
        match self.kind {
            LatticeKind::Square => {
                (0..self.dims.len()).map(|k| self.axis_delta(k, a[k], b[k])).max().unwrap_or(0)
            }
            LatticeKind::Hexagonal => {
                if self.toroidal {
                    // Smallest hex distance over the wrapped images.
                    let (rows, cols) = (self.dims[0] as i64, self.dims[1] as i64);
                    let mut best = usize::MAX;
                    for dr in [-rows, 0, rows] {
                        for dc in [-cols, 0, cols] {
                            best = best.min(hex_distance(
                                a[0] as i64,
                                a[1] as i64,
                                b[0] as i64 + dr,
                                b[1] as i64 + dc,
                            ));
                        }
                    }
                    best
                } else {
                    hex_distance(a[0] as i64, a[1] as i64, b[0] as i64, b[1] as i64)
                }
            }
        }
    }

    /// The squared Euclidean distance between two neurons of a square lattice, an exact
    /// integer (`distance_at` is its square root); `None` on a hexagonal lattice.
    pub(crate) fn squared_steps_at(&self, a: [usize; 3], b: [usize; 3]) -> Option<usize> {
        if self.kind != LatticeKind::Square {
            return None;
        }
        Some((0..self.dims.len()).map(|k| self.axis_delta(k, a[k], b[k]).pow(2)).sum())
    }

    fn axis_delta(&self, axis: usize, a: usize, b: usize) -> usize {
        let d = a.abs_diff(b);
        if self.toroidal {
            d.min(self.dims[axis] - d)
        } else {
            d
        }
    }

    /// Whether two distinct neurons are adjacent under `conn`.
    pub fn adjacent(&self, i: usize, j: usize, conn: Connectivity) -> bool {
        if i == j {
            return false;
        }
        match (self.kind, conn) {
            (LatticeKind::Hexagonal, _) => self.steps(i, j) == 1,
            (LatticeKind::Square, Connectivity::Eight) => self.steps(i, j) == 1,
            (LatticeKind::Square, Connectivity::Four) => {
                let (a, b) = (self.coords(i), self.coords(j));
                let total: usize =
                    (0..self.dims.len()).map(|k| self.axis_delta(k, a[k], b[k])).sum();
                total == 1
            }
        }
    }

    /// The neighbours of `i` under `conn`, into `out` (cleared first).
    pub fn neighbours(&self, i: usize, conn: Connectivity, out: &mut Vec<usize>) {
        out.clear();
        self.window(i, 1, |j| {
            if self.adjacent(i, j, conn) {
                out.push(j);
            }
        });
    }

    /// Calls `f` for every neuron whose integer coordinates lie within `radius` (+1 column on a
    /// hexagonal lattice, for the row shift) of neuron `c`'s, each once, wrapping when toroidal.
    /// This is how updates touch only a neighbourhood.
    pub fn window(&self, c: usize, radius: usize, mut f: impl FnMut(usize)) {
        self.window_at(c, radius, |i, _| f(i));
    }

    /// [`Lattice::window`], handing `f` each neuron's integer coordinates too (for
    /// [`Lattice::steps_at`] and [`Lattice::distance_at`]).
    pub fn window_at(&self, c: usize, radius: usize, mut f: impl FnMut(usize, [usize; 3])) {
        let cc = self.coords(c);
        let extra = if self.kind == LatticeKind::Hexagonal { 1 } else { 0 };
        let mut ranges = [(0usize, 0usize, false); 3];
        for a in 0..3 {
            if a >= self.dims.len() {
                ranges[a] = (0, 0, false);
                continue;
            }
            let r = radius + if a == 1 { extra } else { 0 };
            let n = self.dims[a];
            if self.toroidal && 2 * r + 1 < n {
                ranges[a] = ((cc[a] + n - r % n) % n, 2 * r + 1, true);
            } else if self.toroidal {
                ranges[a] = (0, n, false);
            } else {
                let lo = cc[a].saturating_sub(r);
                let hi = (cc[a] + r).min(n - 1);
                ranges[a] = (lo, hi - lo + 1, false);
            }
        }
        let dims = [self.dims[0], *self.dims.get(1).unwrap_or(&1), *self.dims.get(2).unwrap_or(&1)];
        // Start and offset are each below the extent: one conditional subtraction wraps.
        let wrap = |x: usize, n: usize| if x >= n { x - n } else { x };
        for i0 in 0..ranges[0].1.max(1) {
            let x0 = wrap(ranges[0].0 + i0, dims[0]);
            for i1 in 0..ranges[1].1.max(1) {
                let x1 = wrap(ranges[1].0 + i1, dims[1]);
                for i2 in 0..ranges[2].1.max(1) {
                    let x2 = wrap(ranges[2].0 + i2, dims[2]);
                    f((x0 * dims[1] + x1) * dims[2] + x2, [x0, x1, x2]);
                }
            }
        }
    }
}

/// Hex distance between offset coordinates (odd rows shifted right).
fn hex_distance(r1: i64, c1: i64, r2: i64, c2: i64) -> usize {
    let to_cube = |r: i64, c: i64| {
        let x = c - (r - (r & 1)) / 2;
        let z = r;
        (x, -x - z, z)
    };
    let (a, b) = (to_cube(r1, c1), to_cube(r2, c2));
    (((a.0 - b.0).abs() + (a.1 - b.1).abs() + (a.2 - b.2).abs()) / 2) as usize
}
