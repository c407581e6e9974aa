//! The motion map of a planar 2-link arm (Saxon & Mukerjee, reproduced by Sayers): a 2-D map
//! over the 4-D input (θ1, θ2, x, y) of random joint configurations and the end-effector
//! positions they reach (docs/papers.md, "The motion map").

use neuromotor_robot::{tool_position, Chain, Workspace};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{config, Result};
use crate::{ComponentInit, Init, Lattice, Neighbourhood, Schedule, Som, TrainSchedule};

/// Matching mask of the joint components.
pub const JOINTS: [bool; 4] = [true, true, false, false];
/// Matching mask of the Cartesian components.
pub const CARTESIAN: [bool; 4] = [false, false, true, true];
/// Component labels.
pub const LABELS: [&str; 4] = ["theta1", "theta2", "x", "y"];

/// Samples motion-map inputs of a planar 2-joint chain.
#[derive(Debug, Clone)]
pub struct MotionSampler {
    chain: Chain,
    ws: Workspace,
    limits: [(f64, f64); 2],
}

impl MotionSampler {
    /// For a 2-joint chain moving in the x–y plane, joints within their limits.
    pub fn new(chain: &Chain) -> Result<Self> {
        chain.require_serial("a motion map")?;
        if chain.dof() != 2 {
            return Err(config(
                "chain",
                format!(
                    "a motion map needs a 2-joint planar arm; '{}' has {} joints",
                    chain.name(),
                    chain.dof()
                ),
            ));
        }
        let lim = chain.position_limits();
        for (i, l) in lim.iter().enumerate() {
            if l.0.is_finite() && l.0 == l.1 {
                return Err(config(
                    format!("chain.joints[{i}].limits"),
                    format!(
                        "joint {i} cannot move (lower = upper = {}); a motion map needs range",
                        l.0
                    ),
                ));
            }
            if !(l.0.is_finite() && l.1.is_finite()) {
                return Err(config(
                    format!("chain.joints[{i}].limits"),
                    "a motion map needs finite joint limits",
                ));
            }
        }
        Ok(MotionSampler {
            ws: Workspace::new(chain),
            chain: chain.clone(),
            limits: [lim[0], lim[1]],
        })
    }

    /// The joint limits.
    pub fn limits(&self) -> [(f64, f64); 2] {
        self.limits
    }

    /// The chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The input vector `(θ1, θ2, x, y)` of configuration `q`.
    pub fn input(&mut self, q: [f64; 2]) -> [f64; 4] {
        let p = tool_position(&self.chain, &mut self.ws, &q).expect("2 joints");
        [q[0], q[1], p.x, p.y]
    }

    /// A uniformly random configuration within the limits.
    pub fn random_posture(&self, rng: &mut impl Rng) -> [f64; 2] {
        [
            rng.random_range(self.limits[0].0..self.limits[0].1),
            rng.random_range(self.limits[1].0..self.limits[1].1),
        ]
    }

    /// A random input vector.
    pub fn sample(&mut self, rng: &mut impl Rng) -> [f64; 4] {
        let q = self.random_posture(rng);
        self.input(q)
    }
}

/// The schedule of Sayers' Fig. 5.3: gain 0.5 → 0.001 exponential, neighbourhood 7 × 7 → 3 × 3
/// linear.
pub fn schedule() -> TrainSchedule {
    TrainSchedule {
        gain: Schedule::Exponential { from: 0.5, to: 0.001 },
        neighbourhood: Neighbourhood::square(3, 1),
    }
}

/// How a motion map starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// Every weight uniform in ±0.05 (Fig. 5.3).
    Random,
    /// Prior knowledge (Fig. 5.4): the joint weights on an even grid over the joint limits,
    /// frozen for the first half of the trials while the Cartesian weights learn.
    Prior,
}

/// Trains a `rows × cols` motion map over `trials` random postures of the sampler's arm with
/// [`schedule`]; `observe(done, &map)` sees the map before the first trial (`done` = 0) and
/// after each one. Seeded: the same seed gives the same map.
///
/// # Errors
/// A lattice of zero size.
pub fn train(
    sampler: &mut MotionSampler,
    (rows, cols): (usize, usize),
    trials: usize,
    start: Start,
    seed: u64,
    observe: impl FnMut(usize, &Som),
) -> Result<Som> {
    train_on(sampler, Lattice::grid(rows, cols)?, trials, start, seed, observe)
}

/// [`train`] on any 2-D lattice: a toroidal sheet (Saxon & Mukerjee's suggestion for a joint
/// space they call a torus) or a hexagonal one (Sayers' §5.2, for smoother paths). The prior
/// start lays the joint weights on the lattice's integer coordinates.
///
/// # Errors
/// A lattice that is not 2-D.
pub fn train_on(
    sampler: &mut MotionSampler,
    lattice: Lattice,
    trials: usize,
    start: Start,
    seed: u64,
    mut observe: impl FnMut(usize, &Som),
) -> Result<Som> {
    if lattice.dims().len() != 2 {
        return Err(crate::error::config("lattice.dims", "a motion map is 2-D"));
    }
    let lim = sampler.limits();
    let prior = start == Start::Prior;
    let init = if prior {
        Init::PerComponent(vec![
            ComponentInit::Grid { axis: 0, low: lim[0].0, high: lim[0].1 },
            ComponentInit::Grid { axis: 1, low: lim[1].0, high: lim[1].1 },
            ComponentInit::Random { low: -0.05, high: 0.05 },
            ComponentInit::Random { low: -0.05, high: 0.05 },
        ])
    } else {
        Init::Random { low: -0.05, high: 0.05 }
    };
    let mut som = Som::new(lattice, 4, &init, None, seed)?.with_labels(&LABELS);
    if prior {
        som.set_learning(&CARTESIAN)?;
    }
    let sched = schedule();
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(17));
    observe(0, &som);
    for t in 0..trials {
        if prior && t == trials / 2 {
            som.set_learning(&[true; 4])?;
        }
        let x = sampler.sample(&mut rng);
        som.step(&x, t, trials, &sched);
        observe(t + 1, &som);
    }
    Ok(som)
}
