//! Reference trajectories: cycloidal point-to-point moves (Newton & Xu's EQ 2–4), sequences of
//! them, and the stochastic training scheme of their Section 3.3.

use std::f64::consts::TAU;

use neuromotor_robot::{nalgebra::Vector3, Chain, IkChoice, YawPitchPitchIk};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{config, ControlError, Result};

/// A source of reference motion sampled at a control tick.
pub trait Trajectory: Send + std::fmt::Debug {
    /// Degrees of freedom.
    fn dof(&self) -> usize;
    /// Writes the reference at time `t` (s, from the start); false once the trajectory ended
    /// (the outputs then hold the final rest state).
    fn sample(&mut self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) -> bool;
}

/// One cycloidal move `θ = θ0 + Δθ (s − sin(2πs)/2π)`, `s = t / T`.
#[derive(Debug, Clone, PartialEq)]
pub struct Cycloid {
    /// Start.
    pub q0: Vec<f64>,
    /// Displacement.
    pub dq: Vec<f64>,
    /// Period T, s.
    pub period: f64,
}

impl Cycloid {
    /// A move from `q0` to `q1` whose period is set by the slowest joint at its velocity bound
    /// (a cycloid peaks at `2 Δθ / T`).
    pub fn between(q0: &[f64], q1: &[f64], vmax: &[f64]) -> Result<Self> {
        if q0.len() != q1.len() || vmax.len() != q0.len() {
            return Err(ControlError::Dimension {
                what: "cycloid endpoints / velocity bounds",
                expected: q0.len(),
                got: q1.len().min(vmax.len()),
            });
        }
        if vmax.iter().any(|v| !(*v > 0.0)) {
            return Err(config("vmax", "velocity bounds must be positive"));
        }
        let dq: Vec<f64> = q1.iter().zip(q0).map(|(a, b)| a - b).collect();
        let period =
            dq.iter().zip(vmax).map(|(d, v)| 2.0 * d.abs() / v).fold(0.0, f64::max).max(1e-3);
        Ok(Cycloid { q0: q0.to_vec(), dq, period })
    }

    /// Reference at `t ∈ [0, T]` (clamped).
    #[inline]
    pub fn at(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let s = (t / self.period).clamp(0.0, 1.0);
        let p = s - (TAU * s).sin() / TAU;
        let pd = (1.0 - (TAU * s).cos()) / self.period;
        let pdd = TAU * (TAU * s).sin() / (self.period * self.period);
        for j in 0..self.q0.len() {
            q[j] = self.q0[j] + self.dq[j] * p;
            qd[j] = self.dq[j] * pd;
            qdd[j] = self.dq[j] * pdd;
        }
    }
}

/// Moves one after another, each followed by a rest of `dwell` seconds.
#[derive(Debug, Clone)]
pub struct Sequence {
    moves: Vec<Cycloid>,
    dwell: f64,
    starts: Vec<f64>,
}

impl Sequence {
    /// From moves (each starting where the previous ends).
    pub fn new(moves: Vec<Cycloid>, dwell: f64) -> Self {
        let mut starts = Vec::with_capacity(moves.len());
        let mut t = 0.0;
        for m in &moves {
            starts.push(t);
            t += m.period + dwell;
        }
        Sequence { moves, dwell, starts }
    }

    /// Total duration, s.
    pub fn duration(&self) -> f64 {
        self.moves.iter().map(|m| m.period + self.dwell).sum()
    }

    /// The moves.
    pub fn moves(&self) -> &[Cycloid] {
        &self.moves
    }
}

impl Trajectory for Sequence {
    fn dof(&self) -> usize {
        self.moves.first().map_or(0, |m| m.q0.len())
    }
    fn sample(&mut self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) -> bool {
        if self.moves.is_empty() {
            return false;
        }
        let k = self.starts.partition_point(|&s| s <= t).saturating_sub(1);
        let m = &self.moves[k];
        m.at(t - self.starts[k], q, qd, qdd);
        t < self.duration()
    }
}

/// Limits of the polar workspace (Newton & Xu's Fig. 5): azimuth θ, elevation φ, reach R,
/// about the shoulder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolarWorkspace {
    /// Azimuth range, rad.
    pub theta: (f64, f64),
    /// Elevation range, rad.
    pub phi: (f64, f64),
    /// Reach range, m.
    pub radius: (f64, f64),
    /// Centre (the shoulder), base coordinates.
    pub center: [f64; 3],
}

/// Where random moves go: candidate endpoints drawn from a posture, one draw at a time.
pub trait Endpoints: Send + std::fmt::Debug {
    /// Joints.
    fn dof(&self) -> usize;
    /// A candidate endpoint from `from`, or `None` to reject this draw.
    fn draw(&self, rng: &mut ChaCha8Rng, from: &[f64]) -> Option<Vec<f64>>;
}

/// Uniform endpoints in a box of joint positions.
#[derive(Debug, Clone, PartialEq)]
pub struct JointBox {
    /// `(low, high)` per joint, rad.
    pub limits: Vec<(f64, f64)>,
}

impl Endpoints for JointBox {
    fn dof(&self) -> usize {
        self.limits.len()
    }
    fn draw(&self, rng: &mut ChaCha8Rng, _from: &[f64]) -> Option<Vec<f64>> {
        Some(self.limits.iter().map(|&(lo, hi)| rng.random_range(lo..hi)).collect())
    }
}

/// Newton & Xu's endpoints (their Section 3.3, `docs/papers.md`): random points of a polar
/// workspace, mapped to joints by inverse kinematics (the solution nearest the present
/// posture), accepted only when some joint moves more than its critical difference.
#[derive(Debug, Clone)]
pub struct PolarEndpoints {
    ik: YawPitchPitchIk,
    ws: PolarWorkspace,
    critical: Vec<f64>,
}

impl PolarEndpoints {
    /// For a yaw–pitch–pitch arm.
    ///
    /// # Errors
    /// The chain is not yaw–pitch–pitch.
    pub fn new(chain: &Chain, ws: PolarWorkspace, critical: &[f64]) -> Result<Self> {
        Ok(PolarEndpoints {
            ik: YawPitchPitchIk::from_chain(chain)?,
            ws,
            critical: critical.to_vec(),
        })
    }
}

impl Endpoints for PolarEndpoints {
    fn dof(&self) -> usize {
        self.critical.len()
    }
    fn draw(&self, rng: &mut ChaCha8Rng, q: &[f64]) -> Option<Vec<f64>> {
        let th = rng.random_range(self.ws.theta.0..=self.ws.theta.1);
        let ph = rng.random_range(self.ws.phi.0..=self.ws.phi.1);
        let r = rng.random_range(self.ws.radius.0..=self.ws.radius.1);
        let c = self.ws.center;
        let p = Vector3::new(
            c[0] + r * ph.cos() * th.cos(),
            c[1] + r * ph.cos() * th.sin(),
            c[2] + r * ph.sin(),
        );
        let q1 = self.ik.solve(&p).choose(IkChoice::Closest(q))?;
        q1.iter()
            .zip(q)
            .zip(&self.critical)
            .any(|((a, b), c)| (a - b).abs() > *c)
            .then(|| q1.to_vec())
    }
}

/// Draws before [`Moves::next_move`] gives up.
pub const MAX_DRAWS: usize = 10_000;

/// Cycloidal moves between random endpoints, each followed by a dwell: the training
/// trajectories of the experiments. Seeded; the same seed gives the same moves.
#[derive(Debug, Clone)]
pub struct Moves<E> {
    endpoints: E,
    vmax: Vec<f64>,
    dwell: f64,
    rng: ChaCha8Rng,
    current: Cycloid,
    start: f64,
}

/// Newton & Xu's stochastic training scheme: moves between [`PolarEndpoints`].
pub type Stochastic = Moves<PolarEndpoints>;

/// Moves between uniform endpoints in a box of joint positions.
pub type RandomMoves = Moves<JointBox>;

impl<E: Endpoints> Moves<E> {
    /// Moves from `q0` between endpoints of `endpoints`, each at the joints' velocity bounds
    /// `vmax` (rad/s) and followed by `dwell` seconds at rest.
    ///
    /// # Errors
    /// Sizes that do not match, or no endpoint accepted in [`MAX_DRAWS`] draws.
    pub fn new(endpoints: E, vmax: &[f64], dwell: f64, q0: &[f64], seed: u64) -> Result<Self> {
        let current = Cycloid { q0: q0.to_vec(), dq: vec![0.0; q0.len()], period: 1e-3 };
        let mut s = Moves {
            endpoints,
            vmax: vmax.to_vec(),
            dwell,
            rng: ChaCha8Rng::seed_from_u64(seed),
            current,
            start: 0.0,
        };
        s.current = s.next_move(q0)?;
        Ok(s)
    }

    /// The next accepted move from `q`.
    ///
    /// # Errors
    /// No endpoint accepted in [`MAX_DRAWS`] draws.
    pub fn next_move(&mut self, q: &[f64]) -> Result<Cycloid> {
        for _ in 0..MAX_DRAWS {
            if let Some(q1) = self.endpoints.draw(&mut self.rng, q) {
                return Cycloid::between(q, &q1, &self.vmax);
            }
        }
        Err(ControlError::NoEndpoint { draws: MAX_DRAWS })
    }

    /// A fixed sequence of the next `moves` moves from `q0`.
    ///
    /// # Errors
    /// As [`Moves::next_move`].
    pub fn sequence(mut self, q0: &[f64], moves: usize) -> Result<Sequence> {
        let mut q = q0.to_vec();
        let mut v = Vec::with_capacity(moves);
        for _ in 0..moves {
            let m = self.next_move(&q)?;
            q = m.q0.iter().zip(&m.dq).map(|(a, b)| a + b).collect();
            v.push(m);
        }
        Ok(Sequence::new(v, self.dwell))
    }

    /// A fixed test sequence of `moves` moves from `q0`: the same scheme with its own seed.
    ///
    /// # Errors
    /// As [`Moves::next_move`].
    pub fn test_sequence(mut self, q0: &[f64], moves: usize, seed: u64) -> Result<Sequence> {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.sequence(q0, moves)
    }
}

impl<E: Endpoints> Trajectory for Moves<E> {
    fn dof(&self) -> usize {
        self.endpoints.dof()
    }
    fn sample(&mut self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) -> bool {
        if t - self.start > self.current.period + self.dwell {
            let end: Vec<f64> =
                self.current.q0.iter().zip(&self.current.dq).map(|(a, b)| a + b).collect();
            // Should no endpoint be found, the arm stays at the last one.
            if let Ok(m) = self.next_move(&end) {
                self.current = m;
                self.start = t;
            }
        }
        self.current.at(t - self.start, q, qd, qdd);
        true
    }
}
