//! Gain and neighbourhood schedules, and neighbourhood functions.

use serde::{Deserialize, Serialize};

use crate::error::{config, Result};

/// A value that changes over `total` trials (or epochs), evaluated at trial `t` (0-based).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Schedule {
    /// The same value throughout.
    Constant(f64),
    /// `(from_trial, value)` pairs in increasing order: each value holds from its trial on
    /// (Sayers' Fig. 3.4: `[(0, 0.1), (20000, 0.01)]`).
    Stepped(Vec<(usize, f64)>),
    /// Linear from `from` (at t = 0) to `to` (at the last trial).
    Linear {
        /// Start value.
        from: f64,
        /// End value.
        to: f64,
    },
    /// Exponential from `from` to `to`: `from · (to/from)^(t / (total − 1))`.
    Exponential {
        /// Start value (> 0).
        from: f64,
        /// End value (> 0).
        to: f64,
    },
    /// Inverse time `from / (1 + t / (total / 2))` (MiniSom's "asymptotic decay").
    InverseTime {
        /// Start value.
        from: f64,
    },
    /// A user function of `(t, total)` (not serialisable).
    #[serde(skip)]
    Custom(fn(usize, usize) -> f64),
}

impl Schedule {
    /// The value at trial `t` of `total`.
    #[inline]
    pub fn value(&self, t: usize, total: usize) -> f64 {
        let frac = if total > 1 { t as f64 / (total - 1) as f64 } else { 0.0 };
        match self {
            Schedule::Constant(v) => *v,
            Schedule::Stepped(steps) => steps
                .iter()
                .take_while(|(from, _)| *from <= t)
                .last()
                .map_or(steps.first().map_or(0.0, |s| s.1), |s| s.1),
            Schedule::Linear { from, to } => from + (to - from) * frac,
            Schedule::Exponential { from, to } => from * (to / from).powf(frac),
            Schedule::InverseTime { from } => from / (1.0 + t as f64 / (total as f64 / 2.0)),
            Schedule::Custom(f) => f(t, total),
        }
    }

    /// Checks the schedule's constants; `field` names it in errors.
    pub fn validate(&self, field: &str) -> Result<()> {
        let finite = |v: f64| v.is_finite();
        let ok = match self {
            Schedule::Constant(v) => finite(*v),
            Schedule::Stepped(s) => {
                !s.is_empty()
                    && s.iter().all(|(_, v)| finite(*v))
                    && s.windows(2).all(|w| w[0].0 < w[1].0)
            }
            Schedule::Linear { from, to } => finite(*from) && finite(*to),
            Schedule::Exponential { from, to } => {
                *from > 0.0 && *to > 0.0 && finite(*from) && finite(*to)
            }
            Schedule::InverseTime { from } => finite(*from),
            Schedule::Custom(_) => true,
        };
        if ok {
            Ok(())
        } else {
            Err(config(field, format!("{self:?} is not a valid schedule (finite values; exponential needs positive ends; steps in increasing order)")))
        }
    }
}

/// The shape of the neighbourhood around the winner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// Every neuron within `size` steps (square: Chebyshev; hexagonal: hex steps) gets the
    /// full gain: the paper's 7 × 7 square is `size = 3`. `size` is rounded.
    Bubble,
    /// Gain scaled by `exp(−d² / (2 size²))` with `d` the Euclidean lattice distance, cut
    /// beyond ⌈4 size⌉ steps (square: Chebyshev; factor < 3.4e-4 there).
    Gaussian,
    /// Gain scaled by `max(0, 1 − d / size)`.
    Triangle,
}

/// A neighbourhood: its shape and how its size (half-width, σ or radius) changes.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Neighbourhood {
    /// Shape.
    pub shape: Shape,
    /// Size over training.
    pub size: Schedule,
}

impl Neighbourhood {
    /// The paper's square: from `(2 from + 1)²` to `(2 to + 1)²` linearly (7 × 7 → 3 × 3 is
    /// `square(3, 1)`).
    pub fn square(from: usize, to: usize) -> Self {
        Neighbourhood {
            shape: Shape::Bubble,
            size: Schedule::Linear { from: from as f64, to: to as f64 },
        }
    }

    /// A fixed square of half-width `h`.
    pub fn fixed_square(h: usize) -> Self {
        Neighbourhood { shape: Shape::Bubble, size: Schedule::Constant(h as f64) }
    }

    /// Window radius (in integer steps) and the weight function for size `s`.
    #[inline]
    pub(crate) fn radius(&self, s: f64) -> usize {
        match self.shape {
            Shape::Bubble => s.round().max(0.0) as usize,
            Shape::Gaussian => (4.0 * s).ceil().max(0.0) as usize,
            Shape::Triangle => s.ceil().max(0.0) as usize,
        }
    }

    /// Checks the size schedule.
    pub fn validate(&self, field: &str) -> Result<()> {
        self.size.validate(&format!("{field}.size"))
    }

    /// The neighbourhood function `h(c, i)` at size `size` on `lattice` (1 at the winner, 0
    /// outside the window), as [`Som::update`](crate::Som::update) weighs its updates.
    pub fn weight(&self, lattice: &crate::Lattice, c: usize, i: usize, size: f64) -> f64 {
        self.weight_at(lattice, (c, lattice.coords(c)), (i, lattice.coords(i)), size)
    }

    /// [`Neighbourhood::weight`] with both neurons' integer coordinates known (as
    /// [`Lattice::window_at`](crate::Lattice::window_at) gives them).
    pub fn weight_at(
        &self,
        lattice: &crate::Lattice,
        (c, cc): (usize, [usize; 3]),
        (i, ci): (usize, [usize; 3]),
        size: f64,
    ) -> f64 {
        let radius = self.radius(size);
        match self.shape {
            Shape::Bubble => (lattice.steps_at(cc, ci) <= radius) as u8 as f64,
            Shape::Gaussian if size <= 0.0 => (i == c) as u8 as f64,
            Shape::Gaussian if lattice.steps_at(cc, ci) > radius => 0.0,
            Shape::Gaussian => {
                let d = lattice.distance_at(cc, ci);
                (-d * d / (2.0 * size * size)).exp()
            }
            Shape::Triangle if size <= 0.0 => (i == c) as u8 as f64,
            Shape::Triangle => (1.0 - lattice.distance_at(cc, ci) / size).max(0.0),
        }
    }

    /// Calls `f(i, coordinates, h(c, i))` for each neuron of the window around `c` at size
    /// `size` (zeros included), each weight as [`Neighbourhood::weight_at`] gives it, through
    /// a [`WeightCache`]. Allocation-free.
    pub fn each_weight(
        &self,
        lattice: &crate::Lattice,
        c: usize,
        size: f64,
        mut f: impl FnMut(usize, [usize; 3], f64),
    ) {
        let cc = lattice.coords(c);
        let mut cache = WeightCache::new();
        lattice.window_at(c, self.radius(size), |i, ci| {
            f(i, ci, cache.weight_at(self, lattice, (c, cc), (i, ci), size));
        });
    }

    /// The window radius, in lattice steps, outside which the weight is 0 at size `size`.
    pub fn reach(&self, size: f64) -> usize {
        self.radius(size)
    }
}

/// [`Neighbourhood::weight_at`] for many neurons around one winner at one size. On a square
/// lattice a Gaussian depends only on the squared distance, an exact integer: each value's
/// exponential is computed once (the same numbers, a fraction of the exponentials). Make a
/// new one for another winner or size.
#[derive(Debug, Clone)]
pub struct WeightCache {
    /// `exp(−s / 2σ²)` by squared distance `s` (NaN: not yet computed).
    by_squared: [f64; WeightCache::CACHED],
    /// The neighbourhood's radius at the size (once known).
    radius: Option<usize>,
}

impl Default for WeightCache {
    fn default() -> Self {
        WeightCache::new()
    }
}

impl WeightCache {
    /// Squared distances remembered (larger ones are computed each time).
    const CACHED: usize = 512;

    /// Empty.
    pub fn new() -> Self {
        WeightCache { by_squared: [f64::NAN; WeightCache::CACHED], radius: None }
    }

    /// `nb.weight_at(lattice, (c, cc), (i, ci), size)`, the same number; every call to one
    /// cache must pass the same `nb`, `lattice`, winner and `size`.
    pub fn weight_at(
        &mut self,
        nb: &Neighbourhood,
        lattice: &crate::Lattice,
        (c, cc): (usize, [usize; 3]),
        (i, ci): (usize, [usize; 3]),
        size: f64,
    ) -> f64 {
        if nb.shape != Shape::Gaussian || size <= 0.0 {
            return nb.weight_at(lattice, (c, cc), (i, ci), size);
        }
        let radius = *self.radius.get_or_insert_with(|| nb.radius(size));
        if lattice.steps_at(cc, ci) > radius {
            return 0.0;
        }
        let Some(s) = lattice.squared_steps_at(cc, ci) else {
            return nb.weight_at(lattice, (c, cc), (i, ci), size);
        };
        let gauss = || {
            // As `weight_at`: the distance is √s to the bit.
            let d = (s as f64).sqrt();
            (-d * d / (2.0 * size * size)).exp()
        };
        match self.by_squared.get_mut(s) {
            Some(v) if v.is_nan() => {
                *v = gauss();
                *v
            }
            Some(v) => *v,
            None => gauss(),
        }
    }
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
