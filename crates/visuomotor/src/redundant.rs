//! Redundant postures (Sayers §4.2.2): for a redundant arm one target position has many
//! postures, yet Martinez & Schulten's map, like the redundant-arm system Sayers cites, keeps
//! one per neuron. Here every neuron of the outer map keeps `K` postures (slots), each with
//! its own image Jacobian, learned from trials that start in `K` different postures (so each
//! slot's corrective moves stay near its own family of postures), and a reach chooses the
//! slot by a stated criterion: the least joint travel from where the arm is.
//!
//! The task is positioning only: the 7-DOF arm (the Franka Panda's kinematics) brings its
//! flange to a small ball seen by the scene's two cameras (4 image coordinates).

use nalgebra::Vector3;
use neuromotor_robot::models::{self, Model};
use neuromotor_robot::{tool_position, Workspace};
use neuromotor_som::{
    widrow_hoff_step, Init, Lattice, LatticeKind, LocalLinearMap, Neighbourhood, Order, Schedule,
    Shape, Som, TrainSchedule,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::camera::Camera;
use crate::error::Result;
use crate::mat_vec;
use crate::scene::{Scene, Sensor};

/// Joints of the 7-DOF arm.
pub const DOF: usize = 7;

/// How a reach picks one of a neuron's postures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Choice {
    /// Always slot `k`.
    Slot(usize),
    /// The slot whose coarse posture is nearest (Euclidean, rad) to the current posture.
    LeastTravel,
}

/// The 7-DOF positioning scene: the arm, the two cameras, a box of ball positions.
#[derive(Debug, Clone)]
pub struct RedundantScene {
    /// The arm.
    pub arm: Model,
    /// Cameras (those of [`Scene::standard`]).
    pub cameras: [Camera; 2],
    /// Box of ball centres, m.
    pub workspace: [[f64; 3]; 2],
    /// The postures trials of each slot start from.
    pub homes: Vec<[f64; DOF]>,
}

impl RedundantScene {
    /// The standard scene: balls in x ∈ [0.35, 0.6], y ∈ [−0.25, 0.25], z ∈ [0.25, 0.55] m;
    /// two starting postures that differ in where the elbow is (upper-arm roll ±0.5 rad).
    pub fn standard() -> RedundantScene {
        RedundantScene {
            arm: models::seven_dof(),
            cameras: Scene::standard(Sensor::IDEAL).cameras,
            workspace: [[0.35, -0.25, 0.25], [0.6, 0.25, 0.55]],
            homes: vec![
                [0.0, -0.3, 0.5, -2.2, 0.0, 2.0, 0.8],
                [0.0, -0.3, -0.5, -2.2, 0.0, 2.0, 0.8],
            ],
        }
    }

    /// A random ball position.
    pub fn random_target(&self, rng: &mut impl Rng) -> Vector3<f64> {
        let [lo, hi] = self.workspace;
        Vector3::from_fn(|k, _| rng.random_range(lo[k]..hi[k]))
    }

    /// The two cameras' image coordinates of a point; `None` outside an image.
    pub fn see(&self, p: &Vector3<f64>) -> Option<[f64; 4]> {
        let (a, b) = (self.cameras[0].project(p)?, self.cameras[1].project(p)?);
        Some([a[0], a[1], b[0], b[1]])
    }

    /// The flange's position at `q`.
    pub fn flange(&self, ws: &mut Workspace, q: &[f64; DOF]) -> Vector3<f64> {
        tool_position(&self.arm.chain, ws, q).expect("seven joints")
    }

    fn clamp(&self, q: &mut [f64; DOF]) {
        for (v, j) in q.iter_mut().zip(self.arm.chain.joints()) {
            if let Some(l) = j.limits {
                *v = v.clamp(l.lower, l.upper);
            }
        }
    }
}

/// An outer map whose neurons keep several postures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MultiPosture {
    slots: Vec<LocalLinearMap>,
    trials: usize,
}

/// One reach of the redundant arm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RedundantReach {
    /// Slot used.
    pub slot: usize,
    /// Position error after the coarse move, m.
    pub coarse: f64,
    /// Position error at the end, m.
    pub error: f64,
    /// Joint travel of the reach (coarse move and corrections), rad.
    pub travel: f64,
}

fn gauss(from_gain: f64, to_gain: f64, from: f64, to: f64) -> TrainSchedule {
    TrainSchedule {
        gain: Schedule::Exponential { from: from_gain, to: to_gain },
        neighbourhood: Neighbourhood {
            shape: Shape::Gaussian,
            size: Schedule::Exponential { from, to },
        },
    }
}

impl MultiPosture {
    /// A map of `dims` over the ball's image coordinates, ordered from `views` views of random
    /// balls, one slot per home posture (each starting at it, Jacobians zero).
    ///
    /// # Errors
    /// An invalid lattice.
    pub fn new(
        scene: &RedundantScene,
        dims: [usize; 3],
        views: usize,
        seed: u64,
    ) -> Result<MultiPosture> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut data = Vec::with_capacity(4 * views);
        while data.len() < 4 * views {
            if let Some(v) = scene.see(&scene.random_target(&mut rng)) {
                data.extend_from_slice(&v);
            }
        }
        let mut som = Som::new(
            Lattice::new(&dims, LatticeKind::Square, false)?,
            4,
            &Init::Pca,
            Some(&data),
            seed,
        )?;
        let n = som.len() as f64;
        som.train(
            &data,
            2 * views.max(1),
            &gauss(0.5, 0.01, n.cbrt().max(2.0) / 2.0, 0.5),
            Order::Random(seed + 1),
        )?;
        let slots = scene
            .homes
            .iter()
            .map(|home| {
                let mut llm = LocalLinearMap::new(som.clone(), DOF)?;
                for r in 0..llm.len() {
                    llm.set(r, home, &[0.0; DOF * 4])?;
                }
                Ok(llm)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(MultiPosture { slots, trials: 0 })
    }

    /// Slots per neuron.
    pub fn slots(&self) -> usize {
        self.slots.len()
    }

    /// Mean joint-space distance (rad) between slot 0's and slot 1's postures over the
    /// neurons: how different the kept postures are.
    pub fn slot_distance(&self) -> f64 {
        if self.slots.len() < 2 {
            return 0.0;
        }
        let n = self.slots[0].len();
        (0..n)
            .map(|r| {
                self.slots[0]
                    .theta(r)
                    .iter()
                    .zip(self.slots[1].theta(r))
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .sum::<f64>()
            / n as f64
    }

    /// Trains `trials` trials, slot `t mod K` for trial `t`, `corrections` corrective moves each
    /// with exploration noise `explore` rad (falling to a twentieth). Each slot's posture
    /// targets are drawn a share `anchor` of the way towards its home posture, so that the
    /// free directions of the redundant arm do not drift (the exploration would otherwise
    /// random-walk every slot's postures along them); the position this costs the coarse move
    /// is what the corrective moves take back.
    pub fn train(
        &mut self,
        scene: &RedundantScene,
        trials: usize,
        corrections: usize,
        explore: f64,
        anchor: f64,
        seed: u64,
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut ws = Workspace::new(&scene.arm.chain);
        let sched = neuromotor_som::LlmSchedule {
            input: gauss(0.0, 0.0, 0.5, 0.5),
            output: gauss(0.9, 0.3, 1.5, 0.4),
            jacobian: gauss(0.9, 0.3, 1.5, 0.6),
        };
        let k = self.slots.len();
        for t in 0..trials {
            let slot = t % k;
            let u = loop {
                if let Some(u) = scene.see(&scene.random_target(&mut rng)) {
                    break u;
                }
            };
            let map = &self.slots[slot];
            let s = map.winner(&u);
            let mut q = [0.0; DOF];
            map.expand(s, &u, &mut q);
            scene.clamp(&mut q);
            let mut a_star = map.jacobian(s).to_vec();
            let frac = if trials > 1 { t as f64 / (trials - 1) as f64 } else { 0.0 };
            let sigma = explore * (1.0f64 / 20.0).powf(frac);
            let Some(mut v) = scene.see(&scene.flange(&mut ws, &q)) else { continue };
            for _ in 0..corrections {
                let du: [f64; 4] = std::array::from_fn(|i| u[i] - v[i]);
                let mut step = [0.0; DOF];
                mat_vec(&a_star, DOF, &du, &mut step);
                let mut q1 = q;
                for i in 0..DOF {
                    let n: f64 = StandardNormal.sample(&mut rng);
                    q1[i] += step[i] + sigma * n;
                }
                scene.clamp(&mut q1);
                let Some(v1) = scene.see(&scene.flange(&mut ws, &q1)) else { break };
                let dq: [f64; DOF] = std::array::from_fn(|i| q1[i] - q[i]);
                let dv: [f64; 4] = std::array::from_fn(|i| v1[i] - v[i]);
                widrow_hoff_step(&mut a_star, DOF, &dq, &dv);
                q = q1;
                v = v1;
            }
            let (ql, vl) = (q, v);
            let home = scene.homes[slot];
            let a_fixed = a_star.clone();
            self.slots[slot].adapt(
                s,
                t,
                trials,
                &sched,
                1.0,
                None,
                |w, out| {
                    let dw: [f64; 4] = std::array::from_fn(|i| w[i] - vl[i]);
                    mat_vec(&a_fixed, DOF, &dw, out);
                    for i in 0..DOF {
                        out[i] += ql[i] + anchor * (home[i] - ql[i]);
                    }
                },
                Some(&a_star),
            );
            self.trials += 1;
        }
    }

    /// Reaches for ball `p` from posture `from` with `moves` corrective moves, the slot picked
    /// by `choice`.
    pub fn reach(
        &self,
        scene: &RedundantScene,
        ws: &mut Workspace,
        p: &Vector3<f64>,
        from: &[f64; DOF],
        moves: usize,
        choice: Choice,
    ) -> Option<(RedundantReach, [f64; DOF])> {
        let u = scene.see(p)?;
        let coarse = |k: usize| {
            let map = &self.slots[k];
            let s = map.winner(&u);
            let mut q = [0.0; DOF];
            map.expand(s, &u, &mut q);
            scene.clamp(&mut q);
            (q, s)
        };
        let dist = |a: &[f64; DOF], b: &[f64; DOF]| {
            a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt()
        };
        let slot = match choice {
            Choice::Slot(k) => k.min(self.slots.len() - 1),
            Choice::LeastTravel => (0..self.slots.len())
                .min_by(|&a, &b| dist(&coarse(a).0, from).total_cmp(&dist(&coarse(b).0, from)))
                .unwrap_or(0),
        };
        let (mut q, s) = coarse(slot);
        let mut travel = dist(&q, from);
        let coarse_err = (scene.flange(ws, &q) - p).norm();
        let a = self.slots[slot].jacobian(s);
        for _ in 0..moves {
            let Some(v) = scene.see(&scene.flange(ws, &q)) else { break };
            let du: [f64; 4] = std::array::from_fn(|i| u[i] - v[i]);
            let mut step = [0.0; DOF];
            mat_vec(a, DOF, &du, &mut step);
            let prev = q;
            for i in 0..DOF {
                q[i] += step[i];
            }
            scene.clamp(&mut q);
            travel += dist(&q, &prev);
        }
        let error = (scene.flange(ws, &q) - p).norm();
        Some((RedundantReach { slot, coarse: coarse_err, error, travel }, q))
    }
}
