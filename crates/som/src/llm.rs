//! Local linear maps (Ritter, Martinetz & Schulten 1989): a Kohonen map whose every neuron `r`
//! carries, beside its input weights `w_r`, an output `θ_r` and a matrix `A_r`, so that the
//! map's output for an input `u` is the winner's first-order expansion `θ_s + A_s (u − w_s)`
//! (or a neighbourhood-weighted blend of the neighbours' expansions, [`Blend`]).
//!
//! Two ways to learn:
//! - [`LocalLinearMap::learn`], supervised pairs `(u, y)`: `w` by Kohonen's rule, and for the
//!   winner's neighbours the residual `e_r = y − θ_r − A_r (u − w_r)` drives
//!   `θ_r += ε_θ h_θ e_r` and `A_r += ε_A h_A e_r (u − w_r)ᵀ / ‖u − w_r‖²`. A linear function
//!   `y = M u + b` is a fixed point (`θ_r = M w_r + b`, `A_r = M`) and is learned exactly.
//! - The visuomotor rule ([`LocalLinearMap::widrow_hoff`] and [`LocalLinearMap::adapt`]): from
//!   a movement's observed `Δθ` and `Δu`, `A* = A_s + (Δθ − A_s Δu) Δuᵀ / ‖Δu‖²` (one
//!   Widrow–Hoff step, the error of `A_s` along `Δu` removed), and a posture target `θ*_r` per
//!   neighbour; then `θ_r += ε_θ h_θ (θ*_r − θ_r)`, `A_r += ε_A h_A (A* − A_r)`.
//!
//! Each of `w`, `θ` and `A` has its own gain and neighbourhood schedule ([`LlmSchedule`]).
//! Generic: any input and output sizes, any lattice (3-D included). Allocation-free after
//! construction for up to 16 inputs and outputs.

use serde::{Deserialize, Serialize};

use crate::error::{config, InvalidMap, Result, SomError};
use crate::lattice::Lattice;
use crate::map::Som;
use crate::schedule::{Neighbourhood, Shape, TrainSchedule, WeightCache};

/// How the map's output for an input is formed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Blend {
    /// The winner's expansion `θ_s + A_s (u − w_s)` (Ritter, Martinetz & Schulten).
    Winner,
    /// `Σ g_r (θ_r + A_r (u − w_r)) / Σ g_r` over the winner's lattice neighbours, with
    /// `g_r = exp(−d(s, r)² / 2σ²)` (lattice distance, cut at ⌈3σ⌉ steps).
    Neighbours {
        /// σ in lattice units.
        sigma: f64,
    },
}

/// Gains and neighbourhoods of the three parts of a local linear map.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LlmSchedule {
    /// The input weights `w` (Kohonen's rule).
    pub input: TrainSchedule,
    /// The outputs `θ`.
    pub output: TrainSchedule,
    /// The matrices `A`.
    pub jacobian: TrainSchedule,
}

impl LlmSchedule {
    /// Checks the three schedules.
    pub fn validate(&self) -> Result<()> {
        self.input.validate()?;
        self.output.validate()?;
        self.jacobian.validate()
    }
}

/// A local linear map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LocalLinearMap {
    map: Som,
    outputs: usize,
    /// `θ`, neuron-major (`len × outputs`).
    theta: Vec<f64>,
    /// `A`, neuron-major, each `outputs × inputs` row-major.
    a: Vec<f64>,
}

impl LocalLinearMap {
    /// A map over `map`'s inputs with `outputs` outputs, every `θ_r` and `A_r` zero.
    ///
    /// # Errors
    /// `outputs` is zero.
    pub fn new(map: Som, outputs: usize) -> Result<Self> {
        if outputs == 0 {
            return Err(config("outputs", "a local linear map needs at least one output"));
        }
        let n = map.len();
        let d = map.dim();
        Ok(LocalLinearMap {
            map,
            outputs,
            theta: vec![0.0; n * outputs],
            a: vec![0.0; n * outputs * d],
        })
    }

    /// The Kohonen map of the inputs.
    pub fn map(&self) -> &Som {
        &self.map
    }

    /// The Kohonen map, mutable (to pre-order the inputs, say).
    pub fn map_mut(&mut self) -> &mut Som {
        &mut self.map
    }

    /// The lattice.
    pub fn lattice(&self) -> &Lattice {
        self.map.lattice()
    }

    /// Input size.
    pub fn inputs(&self) -> usize {
        self.map.dim()
    }

    /// Output size.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// Neurons.
    pub fn len(&self) -> usize {
        self.map.len()
    }

    /// Always false.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Neuron `r`'s output `θ_r`.
    pub fn theta(&self, r: usize) -> &[f64] {
        &self.theta[r * self.outputs..(r + 1) * self.outputs]
    }

    /// Neuron `r`'s matrix `A_r` (`outputs × inputs`, row-major).
    pub fn jacobian(&self, r: usize) -> &[f64] {
        let m = self.outputs * self.inputs();
        &self.a[r * m..(r + 1) * m]
    }

    /// Sets neuron `r`'s `θ_r` and `A_r`.
    ///
    /// # Errors
    /// Wrong lengths or values that are not finite.
    pub fn set(&mut self, r: usize, theta: &[f64], a: &[f64]) -> Result<()> {
        let m = self.outputs * self.inputs();
        if theta.len() != self.outputs {
            return Err(SomError::Dimension {
                what: "theta",
                expected: self.outputs,
                got: theta.len(),
            });
        }
        if a.len() != m {
            return Err(SomError::Dimension { what: "jacobian", expected: m, got: a.len() });
        }
        if r >= self.len() {
            return Err(config("neuron", format!("{r} is not below {}", self.len())));
        }
        if theta.iter().chain(a).any(|v| !v.is_finite()) {
            return Err(config("theta/jacobian", "values must be finite"));
        }
        self.theta[r * self.outputs..(r + 1) * self.outputs].copy_from_slice(theta);
        self.a[r * m..(r + 1) * m].copy_from_slice(a);
        Ok(())
    }

    /// The winner for input `u`.
    pub fn winner(&self, u: &[f64]) -> usize {
        self.map.winner(u)
    }

    /// Neuron `r`'s expansion at `u`: `out = θ_r + A_r (u − w_r)`.
    pub fn expand(&self, r: usize, u: &[f64], out: &mut [f64]) {
        let (d, w, a) = (self.inputs(), self.map.weight(r), self.jacobian(r));
        for (k, o) in out.iter_mut().enumerate().take(self.outputs) {
            let row = &a[k * d..(k + 1) * d];
            let mut s = self.theta[r * self.outputs + k];
            for j in 0..d {
                s += row[j] * (u[j] - w[j]);
            }
            *o = s;
        }
    }

    /// `out = A_r du` (a corrective move from an observed error).
    pub fn apply(&self, r: usize, du: &[f64], out: &mut [f64]) {
        let (d, a) = (self.inputs(), self.jacobian(r));
        for (k, o) in out.iter_mut().enumerate().take(self.outputs) {
            *o = a[k * d..(k + 1) * d].iter().zip(du).map(|(x, y)| x * y).sum();
        }
    }

    /// The map's output for `u` into `out` (length [`outputs`](Self::outputs)); returns the
    /// winner.
    pub fn output(&self, u: &[f64], blend: Blend, out: &mut [f64]) -> usize {
        let s = self.winner(u);
        match blend {
            Blend::Winner => self.expand(s, u, out),
            Blend::Neighbours { sigma } => {
                out[..self.outputs].fill(0.0);
                let lat = self.map.lattice();
                let radius = (3.0 * sigma.max(0.0)).ceil() as usize;
                let mut total = 0.0;
                // A fixed-size scratch keeps this allocation-free for outputs up to 16.
                let mut tmp = [0.0; 16];
                let chunk = self.outputs.min(16);
                lat.window(s, radius, |r| {
                    let dist = lat.distance(s, r);
                    let g = if sigma <= 0.0 {
                        (r == s) as u8 as f64
                    } else {
                        (-dist * dist / (2.0 * sigma * sigma)).exp()
                    };
                    if g <= 0.0 {
                        return;
                    }
                    total += g;
                    if self.outputs <= 16 {
                        self.expand(r, u, &mut tmp[..chunk]);
                        for (o, t) in out.iter_mut().zip(&tmp[..chunk]) {
                            *o += g * t;
                        }
                    } else {
                        let d = self.inputs();
                        let (w, a) = (self.map.weight(r), self.jacobian(r));
                        for (k, o) in out.iter_mut().enumerate().take(self.outputs) {
                            let mut v = self.theta[r * self.outputs + k];
                            for j in 0..d {
                                v += a[k * d + j] * (u[j] - w[j]);
                            }
                            *o += g * v;
                        }
                    }
                });
                for o in out.iter_mut().take(self.outputs) {
                    *o /= total;
                }
            }
        }
        s
    }

    /// The matrix for a blend (`out`, `outputs × inputs`): the winner's `A_s` for
    /// [`Blend::Winner`], the neighbourhood-weighted mean of the neighbours' `A_r` (the weights
    /// of [`LocalLinearMap::output`]) for [`Blend::Neighbours`].
    pub fn blended_jacobian(&self, s: usize, blend: Blend, out: &mut [f64]) {
        let m = self.outputs * self.inputs();
        match blend {
            Blend::Winner => out[..m].copy_from_slice(self.jacobian(s)),
            Blend::Neighbours { sigma } => {
                out[..m].fill(0.0);
                let lat = self.map.lattice();
                let mut total = 0.0;
                lat.window(s, (3.0 * sigma.max(0.0)).ceil() as usize, |r| {
                    let d = lat.distance(s, r);
                    let g = if sigma <= 0.0 {
                        (r == s) as u8 as f64
                    } else {
                        (-d * d / (2.0 * sigma * sigma)).exp()
                    };
                    if g > 0.0 {
                        total += g;
                        for (o, a) in out[..m].iter_mut().zip(self.jacobian(r)) {
                            *o += g * a;
                        }
                    }
                });
                for o in &mut out[..m] {
                    *o /= total;
                }
            }
        }
    }

    /// One supervised step on the pair `(u, y)` at trial `t` of `total` (module docs); returns
    /// the winner.
    pub fn learn(
        &mut self,
        u: &[f64],
        y: &[f64],
        t: usize,
        total: usize,
        sched: &LlmSchedule,
    ) -> usize {
        let s = self.winner(u);
        let (d, m) = (self.inputs(), self.outputs);
        let (go, so) =
            (sched.output.gain.value(t, total), sched.output.neighbourhood.size.value(t, total));
        let (ga, sa) = (
            sched.jacobian.gain.value(t, total),
            sched.jacobian.neighbourhood.size.value(t, total),
        );
        let radius =
            sched.output.neighbourhood.reach(so).max(sched.jacobian.neighbourhood.reach(sa));
        let lat = self.map.lattice();
        let (cs, mut co, mut ca) = (lat.coords(s), WeightCache::new(), WeightCache::new());
        lat.window_at(s, radius, |r, cr| {
            let ho = go * co.weight_at(&sched.output.neighbourhood, lat, (s, cs), (r, cr), so);
            let ha = ga * ca.weight_at(&sched.jacobian.neighbourhood, lat, (s, cs), (r, cr), sa);
            if ho <= 0.0 && ha <= 0.0 {
                return;
            }
            let w = self.map.weight(r);
            let dn: f64 = (0..d).map(|j| (u[j] - w[j]).powi(2)).sum();
            let base = r * m * d;
            for k in 0..m {
                let mut pred = self.theta[r * m + k];
                for j in 0..d {
                    pred += self.a[base + k * d + j] * (u[j] - w[j]);
                }
                let e = y[k] - pred;
                self.theta[r * m + k] += ho * e;
                if dn > 1e-300 {
                    for j in 0..d {
                        self.a[base + k * d + j] += ha * e * (u[j] - w[j]) / dn;
                    }
                }
            }
        });
        let gi = sched.input.gain.value(t, total);
        let si = sched.input.neighbourhood.size.value(t, total);
        self.shift_centres(u, s, gi, &sched.input.neighbourhood, si);
        s
    }

    /// Kohonen's rule for the input weights around winner `s`, with each moved centre's output
    /// carried along its own matrix (`θ_r += A_r Δw_r`), so that moving where a neuron's
    /// expansion is taken does not change the expansion: a learned linear function stays a
    /// fixed point while the inputs keep ordering.
    pub fn shift_centres(&mut self, u: &[f64], s: usize, gain: f64, nb: &Neighbourhood, size: f64) {
        let (d, m) = (self.inputs(), self.outputs);
        let (theta, a) = (&mut self.theta, &self.a);
        self.map.update_each(u, s, gain, nb, size, |r, dw| {
            let base = r * m * d;
            for k in 0..m {
                let row = &a[base + k * d..base + (k + 1) * d];
                theta[r * m + k] += row.iter().zip(dw).map(|(x, y)| x * y).sum::<f64>();
            }
        });
    }

    /// The Widrow–Hoff estimate `A* = A_r + (Δθ − A_r Δu) Δuᵀ / ‖Δu‖²` from one movement, into
    /// `out` (`outputs × inputs`). Returns false (and leaves `out = A_r`) when `‖Δu‖` is too
    /// small to learn from (below `1e-12`).
    pub fn widrow_hoff(&self, r: usize, dtheta: &[f64], du: &[f64], out: &mut [f64]) -> bool {
        let (d, m) = (self.inputs(), self.outputs);
        out[..m * d].copy_from_slice(self.jacobian(r));
        widrow_hoff_step(&mut out[..m * d], m, dtheta, du)
    }

    /// The visuomotor update around winner `s` at trial `t` of `total`: for each neuron `r` of
    /// the output and Jacobian neighbourhoods, `θ_r += ε_θ h_θ (θ*_r − θ_r)` with `θ*_r` from
    /// `target(w_r, θ*_r)`, and, when `a_star` is given, `A_r += ε_A h_A (A* − A_r)`; then,
    /// when `u` is given, `w` by Kohonen's rule towards `u` ([`shift_centres`](Self::shift_centres)). `scale` multiplies every gain (a
    /// weight for updates spread over an outer lattice, say; 1 otherwise).
    #[expect(
        clippy::too_many_arguments,
        reason = "the neuron, the target and Jacobian, both gains and neighbourhoods, and the input: the learning rule's terms"
    )]
    pub fn adapt(
        &mut self,
        s: usize,
        t: usize,
        total: usize,
        sched: &LlmSchedule,
        scale: f64,
        u: Option<&[f64]>,
        mut target: impl FnMut(&[f64], &mut [f64]),
        a_star: Option<&[f64]>,
    ) {
        let (d, m) = (self.inputs(), self.outputs);
        let (go, so) = (
            scale * sched.output.gain.value(t, total),
            sched.output.neighbourhood.size.value(t, total),
        );
        let (ga, sa) = (
            scale * sched.jacobian.gain.value(t, total),
            sched.jacobian.neighbourhood.size.value(t, total),
        );
        let radius =
            sched.output.neighbourhood.reach(so).max(sched.jacobian.neighbourhood.reach(sa));
        let lat = self.map.lattice();
        let mut goal = [0.0; 16];
        let (cs, mut co, mut ca) = (lat.coords(s), WeightCache::new(), WeightCache::new());
        lat.window_at(s, radius, |r, cr| {
            let ho = go * co.weight_at(&sched.output.neighbourhood, lat, (s, cs), (r, cr), so);
            let ha = ga * ca.weight_at(&sched.jacobian.neighbourhood, lat, (s, cs), (r, cr), sa);
            if ho > 0.0 {
                if m <= 16 {
                    target(self.map.weight(r), &mut goal[..m]);
                    for k in 0..m {
                        self.theta[r * m + k] += ho * (goal[k] - self.theta[r * m + k]);
                    }
                } else {
                    let mut big = vec![0.0; m];
                    target(self.map.weight(r), &mut big);
                    for k in 0..m {
                        self.theta[r * m + k] += ho * (big[k] - self.theta[r * m + k]);
                    }
                }
            }
            if let (Some(astar), true) = (a_star, ha > 0.0) {
                let base = r * m * d;
                for (x, &y) in self.a[base..base + m * d].iter_mut().zip(astar) {
                    *x += ha * (y - *x);
                }
            }
        });
        if let Some(u) = u {
            let gi = scale * sched.input.gain.value(t, total);
            let si = sched.input.neighbourhood.size.value(t, total);
            self.shift_centres(u, s, gi, &sched.input.neighbourhood, si);
        }
    }

    /// Re-checks what deserialisation cannot: the inner map, the sizes, finite values.
    ///
    /// # Errors
    /// The message names the field.
    pub fn validate(&self) -> std::result::Result<(), InvalidMap> {
        self.map.validate()?;
        let (n, d, m) = (self.len(), self.inputs(), self.outputs);
        if m == 0 {
            return Err(InvalidMap::new("outputs", "must be at least 1"));
        }
        if self.theta.len() != n * m {
            return Err(InvalidMap::new(
                "theta",
                format!("{} values; {n} neurons × {m} outputs need {}", self.theta.len(), n * m),
            ));
        }
        if self.a.len() != n * m * d {
            return Err(InvalidMap::new(
                "a",
                format!("{} values; {n} neurons × {m} × {d} need {}", self.a.len(), n * m * d),
            ));
        }
        if let Some(i) = self.theta.iter().position(|v| !v.is_finite()) {
            return Err(InvalidMap::new(format!("theta[{i}]"), "not finite"));
        }
        if let Some(i) = self.a.iter().position(|v| !v.is_finite()) {
            return Err(InvalidMap::new(format!("a[{i}]"), "not finite"));
        }
        Ok(())
    }
}

/// One Widrow–Hoff step on the `m × d` row-major matrix `a` (`d = du.len()`):
/// `a += (dθ − a du) duᵀ / ‖du‖²`, after which `a du = dθ` exactly and directions orthogonal to
/// `du` are untouched. Returns false (and changes nothing) when `‖du‖ < 1e-12`.
pub fn widrow_hoff_step(a: &mut [f64], m: usize, dtheta: &[f64], du: &[f64]) -> bool {
    let d = du.len();
    let dn: f64 = du.iter().map(|v| v * v).sum();
    if !(dn >= 1e-24) || !dn.is_finite() {
        return false;
    }
    for k in 0..m {
        let row = &mut a[k * d..(k + 1) * d];
        let e = dtheta[k] - row.iter().zip(du).map(|(x, y)| x * y).sum::<f64>();
        for j in 0..d {
            row[j] += e * du[j] / dn;
        }
    }
    true
}

/// A Gaussian neighbourhood of fixed σ (a convenience for schedules).
pub fn gaussian(sigma: f64) -> Neighbourhood {
    Neighbourhood { shape: Shape::Gaussian, size: crate::Schedule::Constant(sigma) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Init;

    #[test]
    fn widrow_hoff_makes_the_matrix_exact_along_the_movement() {
        let som = Som::new(
            Lattice::grid(2, 2).unwrap(),
            3,
            &Init::Random { low: 0.0, high: 1.0 },
            None,
            1,
        )
        .unwrap();
        let mut llm = LocalLinearMap::new(som, 2).unwrap();
        llm.set(0, &[0.0, 0.0], &[1.0, 2.0, 3.0, -1.0, 0.5, 0.0]).unwrap();
        let du = [0.1, -0.2, 0.3];
        let dtheta = [0.4, -0.7];
        let mut a = [0.0; 6];
        assert!(llm.widrow_hoff(0, &dtheta, &du, &mut a));
        for k in 0..2 {
            let p: f64 = (0..3).map(|j| a[k * 3 + j] * du[j]).sum();
            assert!((p - dtheta[k]).abs() < 1e-14, "{p} vs {}", dtheta[k]);
        }
        // Directions orthogonal to Δu are untouched.
        let ortho = [0.3, 0.0, -0.1];
        for k in 0..2 {
            let before: f64 = (0..3).map(|j| llm.jacobian(0)[k * 3 + j] * ortho[j]).sum();
            let after: f64 = (0..3).map(|j| a[k * 3 + j] * ortho[j]).sum();
            assert!((before - after).abs() < 1e-14);
        }
        assert!(!llm.widrow_hoff(0, &dtheta, &[0.0; 3], &mut a));
    }

    #[test]
    fn the_blend_of_a_linear_map_is_the_map() {
        let som = Som::new(
            Lattice::grid(4, 4).unwrap(),
            2,
            &Init::Random { low: 0.0, high: 1.0 },
            None,
            3,
        )
        .unwrap();
        let mut llm = LocalLinearMap::new(som, 1).unwrap();
        for r in 0..llm.len() {
            let w = llm.map().weight(r).to_vec();
            llm.set(r, &[2.0 * w[0] - w[1] + 0.5], &[2.0, -1.0]).unwrap();
        }
        let mut out = [0.0];
        for blend in [Blend::Winner, Blend::Neighbours { sigma: 1.0 }] {
            llm.output(&[0.3, 0.8], blend, &mut out);
            assert!((out[0] - (0.6 - 0.8 + 0.5)).abs() < 1e-12, "{blend:?}: {}", out[0]);
        }
    }
}
