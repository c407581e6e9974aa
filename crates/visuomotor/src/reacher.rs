//! The reaching controller: a [`Hierarchy`] of local linear maps (outer 3-D map over the
//! target's image positions → positioning joints and their image Jacobian; per outer neuron
//! an inner 2-D map over the target's image angles → wrist joints and their Jacobian), a
//! forward map from posture to the gripper's image position (Sayers' "imagine" network), how
//! they learn from the arm's own movements, and how a reach is made.
//!
//! A trial (Ritter, Martinetz & Schulten's rule, in the hierarchy of Martinez & Schulten):
//! the target is seen (`u`: 4 image coordinates, `a`: 2 image angles); the outer winner `s`
//! and its inner winner `t` give the coarse move — positioning joints `θ_s + A_s (u − w_s)`
//! plus the inner neuron's offset to them, wrist joints `φ_t + B_t (a − w_t)`. (The offset is
//! ours: the jaws' centre sits 0.15 m beyond the wrist axes, so where the positioning joints
//! must go depends on the orientation by up to ~0.1 m; each inner neuron learns that part.)
//! Then corrective moves alternate — positioning joints by `A* (u − v)`, wrist joints by
//! `B* (a − b)` with `v`, `b` the gripper's image position and angles, plus exploration noise
//! — each observed movement refining `A*` or `B*` by one Widrow–Hoff step. After the trial,
//! the outer neighbours learn `θ*_r = θ_last + A* (w_r − v_last)` and `A*`, the inner maps of
//! the outer neighbours (weighted by the outer neighbourhood) learn the wrist's likewise and
//! the offset, and the forward map learns every observed (posture, image) pair. A reach
//! (no learning) makes the coarse move, then corrective moves of both joint groups at once
//! ([`ReachOptions::together`]). The learner sees only image measurements and its own joint
//! commands.

use std::path::Path;

use nalgebra::Vector3;
use neuromotor_robot::Workspace;
use neuromotor_som::{
    widrow_hoff_step, Blend, Hierarchy, Init, Lattice, LatticeKind, LlmSchedule, LocalLinearMap,
    Neighbourhood, Order, Schedule, Shape, Som, TrainSchedule,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::camera::wrap_line;
use crate::error::{config, Result, VisuomotorError};
use crate::mat_vec;
use crate::scene::{Cylinder, GripperView, Scene, View, JOINTS, POSITIONING, WRIST};

/// Format tag of a reacher file.
pub const REACHER_FORMAT: &str = "neuromotor-reacher";
/// Version of the reacher file format.
pub const REACHER_VERSION: u32 = 1;

/// Sizes and learning settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReacherConfig {
    /// Outer 3-D lattice (over the target's 4 image coordinates).
    pub outer: [usize; 3],
    /// Inner 2-D lattice per outer neuron (over the target's 2 image angles).
    pub inner: [usize; 2],
    /// Forward map's 3-D lattice (over the 5 joints).
    pub forward: [usize; 3],
    /// Corrective moves per training trial (alternating positioning and wrist). The default,
    /// 8, was chosen over 4 on the `learning_curve` example's own targets (seed 99), not on
    /// the report's: at two trials per outer neuron it halved the error after 6 test moves.
    pub corrections: usize,
    /// Exploration noise added to corrective training moves, rad (σ at the first trial,
    /// falling exponentially to a twentieth of it at the last).
    pub explore: f64,
    /// Target views (no movement) that order the input maps before the first trial.
    pub views: usize,
    /// Seed of the maps' starting weights and of the ordering.
    pub seed: u64,
}

impl Default for ReacherConfig {
    fn default() -> Self {
        ReacherConfig {
            outer: [6, 6, 4],
            inner: [4, 4],
            forward: [5, 5, 5],
            corrections: 8,
            explore: 0.05,
            views: 20_000,
            seed: 1,
        }
    }
}

impl ReacherConfig {
    /// Checks the settings.
    ///
    /// # Errors
    /// An empty lattice axis, a non-finite or negative exploration.
    pub fn validate(&self) -> Result<()> {
        for (name, dims) in
            [("outer", &self.outer[..]), ("inner", &self.inner[..]), ("forward", &self.forward[..])]
        {
            if dims.contains(&0) || dims.iter().product::<usize>() > 1_000_000 {
                return Err(config(
                    name,
                    format!("{dims:?}: every axis needs 1 or more neurons, at most 10⁶ in all"),
                ));
            }
        }
        if !(self.explore >= 0.0) || !self.explore.is_finite() {
            return Err(config("explore", format!("{} is not a finite value ≥ 0", self.explore)));
        }
        Ok(())
    }
}

/// How a reach is made.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReachOptions {
    /// Corrective moves at most.
    pub moves: usize,
    /// Stop once the gripper's image position is within this many pixels of the target's in
    /// every coordinate and its angles within `tolerance_deg` (0: always make every move).
    pub tolerance_px: f64,
    /// Angle tolerance, degrees.
    pub tolerance_deg: f64,
    /// How the coarse move and the corrective moves' Jacobians are formed.
    pub blend: Blend,
    /// Imagined positioning corrections through the forward map before each real one (0: none).
    pub imagine: usize,
    /// When a camera loses the gripper behind the target, go on with the gripper's image
    /// position predicted by the forward map (moved on from the last clear view, or its own
    /// prediction before any), making only positioning moves until the view clears; otherwise
    /// stop.
    pub recover: bool,
    /// Correct positioning and wrist joints in the same move (training alternates them, so
    /// that each observed movement teaches one Jacobian cleanly; a reach need not).
    pub together: bool,
    /// Make every move through tucked postures: the arm folded at the elbow by this many
    /// radians (shoulder −t, elbow +2t, wrist pitch −t, for an elbow bent the other way the
    /// opposite, so the hand keeps its pitch), moved while folded, then unfolded, so that
    /// the hand leaves and arrives along its own axis; 0: straight joint-space moves. This
    /// uses what the arm is (a yaw–pitch–pitch–pitch chain), not a model of it.
    pub tuck: f64,
}

impl Default for ReachOptions {
    fn default() -> Self {
        ReachOptions {
            moves: 6,
            tolerance_px: 0.0,
            tolerance_deg: 0.0,
            blend: Blend::Winner,
            imagine: 0,
            recover: true,
            together: true,
            tuck: 0.4,
        }
    }
}

/// What one reach did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReachRecord {
    /// True position error after the coarse move and after each corrective move, m.
    pub position: Vec<f64>,
    /// True orientation error likewise, degrees.
    pub orientation: Vec<f64>,
    /// Movements made (the coarse move included).
    pub movements: usize,
    /// Views in which a camera lost the gripper behind the target.
    pub hidden: usize,
    /// Of those, views filled in by the forward map.
    pub recovered: usize,
    /// Whether the arm's path touched the cylinder.
    pub collided: bool,
    /// The first move whose path touched it (0: the coarse move from home).
    pub touched_at: Option<usize>,
    /// Whether the final posture itself touches it.
    pub final_touches: bool,
    /// The final posture, rad.
    pub posture: [f64; JOINTS],
}

/// One training trial's counts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct TrialStats {
    /// Movements made.
    pub movements: usize,
    /// Whether a view of the gripper was lost (the trial then learns from what it saw).
    pub hidden: bool,
}

/// The learned reaching controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reacher {
    config: ReacherConfig,
    hierarchy: Hierarchy,
    forward: LocalLinearMap,
    trials: usize,
    /// Movements made in training (coarse and corrective).
    #[serde(default)]
    movements: usize,
}

fn gauss(gain: Schedule, size: Schedule) -> TrainSchedule {
    TrainSchedule { gain, neighbourhood: Neighbourhood { shape: Shape::Gaussian, size } }
}

fn exp(from: f64, to: f64) -> Schedule {
    Schedule::Exponential { from, to }
}

/// The schedules of the maps (over the trials of one `train` call).
struct Schedules {
    outer: LlmSchedule,
    inner: LlmSchedule,
    /// How far the inner maps' learning spreads over the outer lattice.
    spread: Neighbourhood,
    forward: LlmSchedule,
}

fn schedules() -> Schedules {
    let outer = LlmSchedule {
        input: gauss(exp(0.02, 0.005), exp(1.0, 0.3)),
        output: gauss(exp(0.9, 0.3), exp(1.5, 0.4)),
        jacobian: gauss(exp(0.9, 0.3), exp(1.5, 0.6)),
    };
    let inner = LlmSchedule {
        input: gauss(exp(0.02, 0.005), exp(0.8, 0.3)),
        output: gauss(exp(0.9, 0.3), exp(1.2, 0.4)),
        jacobian: gauss(exp(0.9, 0.3), exp(1.2, 0.6)),
    };
    let spread = Neighbourhood { shape: Shape::Gaussian, size: exp(1.2, 0.5) };
    let forward = LlmSchedule {
        input: gauss(exp(0.05, 0.01), exp(1.5, 0.5)),
        output: gauss(exp(0.5, 0.2), exp(1.0, 0.5)),
        jacobian: gauss(exp(0.5, 0.2), exp(1.0, 0.5)),
    };
    Schedules { outer, inner, spread, forward }
}

/// Orders an input map from views alone: gain 0.5 → 0.01 and a Gaussian neighbourhood from
/// `start` to 0.5, exponentially, over `trials` random draws of `data`.
fn order(map: &mut Som, data: &[f64], trials: usize, start: f64, seed: u64) -> Result<()> {
    let sched = TrainSchedule {
        gain: exp(0.5, 0.01),
        neighbourhood: Neighbourhood { shape: Shape::Gaussian, size: exp(start, 0.5) },
    };
    map.train(data, trials, &sched, Order::Random(seed))?;
    Ok(())
}

/// `q` folded at the elbow by `t` (the hand's pitch kept), within the limits.
fn tuck(scene: &Scene, q: &[f64; JOINTS], t: f64) -> [f64; JOINTS] {
    let sgn = if q[2] >= 0.0 { 1.0 } else { -1.0 };
    let mut f = *q;
    f[1] -= sgn * t;
    f[2] += 2.0 * sgn * t;
    f[3] -= sgn * t;
    scene.clamp(&mut f);
    f
}

/// The coarse posture: the outer level's positioning joints plus the inner level's offset to
/// them, and the inner level's wrist joints.
fn coarse_posture(base: &[f64; POSITIONING], inner: &[f64; JOINTS]) -> [f64; JOINTS] {
    let mut q = [0.0; JOINTS];
    for i in 0..POSITIONING {
        q[i] = base[i] + inner[i];
    }
    q[POSITIONING..].copy_from_slice(&inner[POSITIONING..]);
    q
}

/// Whether the path from `from` to `to` touches the cylinder: straight, or through the tucked
/// postures of both ends when `tuck` > 0.
fn approach_collides(
    scene: &Scene,
    ws: &mut Workspace,
    from: &[f64; JOINTS],
    to: &[f64; JOINTS],
    cyl: &Cylinder,
    tuck_by: f64,
) -> bool {
    if tuck_by > 0.0 {
        let (a, b) = (tuck(scene, from, tuck_by), tuck(scene, to, tuck_by));
        scene.path_collides(ws, from, &a, cyl)
            || scene.path_collides(ws, &a, &b, cyl)
            || scene.path_collides(ws, &b, to, cyl)
    } else {
        scene.path_collides(ws, from, to, cyl)
    }
}

impl ReachRecord {
    /// Records the position and orientation errors after a move.
    fn record(&mut self, (position, orientation): (f64, f64)) {
        self.position.push(position);
        self.orientation.push(orientation);
    }
}

/// A training trial's coarse move and the Jacobians its corrective moves refine.
struct TrialMove {
    /// The target's image positions and axis angles.
    u: [f64; 4],
    a: [f64; 2],
    /// The outer winner.
    s: usize,
    /// The outer map's expansion at `u` (the positioning base).
    base: [f64; POSITIONING],
    /// The coarse posture.
    q: [f64; JOINTS],
    /// The positioning Jacobian (image → joints) and the wrist's, learnt during the trial.
    a_star: [f64; POSITIONING * 4],
    b_star: [f64; WRIST * 2],
}

impl TrialMove {
    /// The coarse move from the winners' expansions, and their Jacobians.
    fn coarse(h: &Hierarchy, view: View, scene: &Scene) -> Self {
        let (u, a) = (view.pos, view.angle);
        let s = h.outer().winner(&u);
        let ti = h.inner(s).winner(&a);
        let (mut base, mut inner) = ([0.0; POSITIONING], [0.0; JOINTS]);
        h.outer().expand(s, &u, &mut base);
        h.inner(s).expand(ti, &a, &mut inner);
        let mut q = coarse_posture(&base, &inner);
        scene.clamp(&mut q);
        let mut a_star = [0.0; POSITIONING * 4];
        a_star.copy_from_slice(h.outer().jacobian(s));
        let mut b_star = [0.0; WRIST * 2];
        b_star.copy_from_slice(&h.inner(s).jacobian(ti)[POSITIONING * 2..]);
        TrialMove { u, a, s, base, q, a_star, b_star }
    }

    /// Corrective move `k` from `q0` seen as `v0`: positioning on even moves, the wrist on
    /// odd ones, each with exploration noise of `sigma`.
    fn explore(
        &self,
        k: usize,
        q0: &[f64; JOINTS],
        v0: &View,
        sigma: f64,
        scene: &Scene,
        rng: &mut ChaCha8Rng,
    ) -> [f64; JOINTS] {
        let mut q1 = *q0;
        let mut step = [0.0; 3];
        if k % 2 == 0 {
            let du: [f64; 4] = std::array::from_fn(|i| self.u[i] - v0.pos[i]);
            mat_vec(&self.a_star, POSITIONING, &du, &mut step);
            for i in 0..POSITIONING {
                let n: f64 = StandardNormal.sample(rng);
                q1[i] += step[i] + sigma * n;
            }
        } else {
            let db = angle_diff(&self.a, &v0.angle);
            mat_vec(&self.b_star, WRIST, &db, &mut step);
            for i in 0..WRIST {
                let n: f64 = StandardNormal.sample(rng);
                q1[POSITIONING + i] += step[i] + sigma * n;
            }
        }
        scene.clamp(&mut q1);
        q1
    }

    /// The Widrow–Hoff step of move `k`'s Jacobian from the posture and image changes.
    fn learn_jacobian(
        &mut self,
        k: usize,
        (q0, v0): (&[f64; JOINTS], &View),
        (q1, v1): (&[f64; JOINTS], &View),
    ) {
        if k % 2 == 0 {
            let dq: [f64; POSITIONING] = std::array::from_fn(|i| q1[i] - q0[i]);
            let dv: [f64; 4] = std::array::from_fn(|i| v1.pos[i] - v0.pos[i]);
            widrow_hoff_step(&mut self.a_star, POSITIONING, &dq, &dv);
        } else {
            let dq: [f64; WRIST] =
                std::array::from_fn(|i| q1[POSITIONING + i] - q0[POSITIONING + i]);
            let db = angle_diff(&v1.angle, &v0.angle);
            widrow_hoff_step(&mut self.b_star, WRIST, &dq, &db);
        }
    }
}

fn angle_diff(a: &[f64; 2], b: &[f64; 2]) -> [f64; 2] {
    [wrap_line(a[0] - b[0]), wrap_line(a[1] - b[1])]
}

impl Reacher {
    /// A reacher that has not moved yet: its input maps ordered from `config.views` views of
    /// random targets (looking costs no movement), every posture the scene's home posture,
    /// every Jacobian zero.
    ///
    /// # Errors
    /// An invalid configuration.
    // Over 80 lines: the maps are built in the order their sizes depend on
    // (the views order the input maps before the outer and inner maps take their postures).
    pub fn new(scene: &Scene, config: ReacherConfig) -> Result<Reacher> {
        config.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let mut views: Vec<View> = Vec::with_capacity(config.views);
        while views.len() < config.views {
            let c = scene.random_target(&mut rng);
            if let Some(v) = scene.see_target(&c, &mut rng) {
                views.push(v);
            }
        }
        let pos: Vec<f64> = views.iter().flat_map(|v| v.pos).collect();
        let outer_lat = Lattice::new(&config.outer, LatticeKind::Square, false)?;
        let mut outer = Som::new(outer_lat, 4, &Init::Pca, Some(&pos), config.seed)?;
        if !pos.is_empty() {
            let start = (outer.len() as f64).cbrt().max(2.0) / 2.0;
            order(&mut outer, &pos, config.views.max(1) * 2, start, config.seed ^ 0x5eed)?;
        }
        let mut outer = LocalLinearMap::new(outer, POSITIONING)?;
        let inner_lat = Lattice::new(&config.inner, LatticeKind::Square, false)?;
        let angles: Vec<f64> = views.iter().flat_map(|v| v.angle).collect();
        let inner_template =
            Som::new(inner_lat, 2, &Init::Random { low: -0.1, high: 0.1 }, None, config.seed)?;
        let home = scene.home;
        for r in 0..outer.len() {
            outer.set(r, &home[..POSITIONING], &[0.0; POSITIONING * 4])?;
        }
        let mut inners = Vec::with_capacity(outer.len());
        // Each inner map is ordered on the angles of the targets its outer neuron or an
        // outer neighbour wins.
        let winners: Vec<usize> = views.iter().map(|v| outer.winner(&v.pos)).collect();
        for s in 0..outer.len() {
            let mut data = Vec::new();
            for (k, &w) in winners.iter().enumerate() {
                if outer.lattice().steps(w, s) <= 1 {
                    data.extend_from_slice(&angles[2 * k..2 * k + 2]);
                }
            }
            let mut map = inner_template.clone();
            if !data.is_empty() {
                map = Som::new(map.lattice().clone(), 2, &Init::Pca, Some(&data), config.seed)?;
                let start = (map.len() as f64).sqrt().max(2.0) / 2.0;
                let trials = (data.len() / 2 * 10).max(2000);
                order(&mut map, &data, trials, start, config.seed + s as u64)?;
            }
            let mut llm = LocalLinearMap::new(map, JOINTS)?;
            let mut start = [0.0; JOINTS];
            start[POSITIONING..].copy_from_slice(&home[POSITIONING..]);
            for r in 0..llm.len() {
                llm.set(r, &start, &[0.0; JOINTS * 2])?;
            }
            inners.push(llm);
        }
        let hierarchy = Hierarchy::from_parts(outer, inners)
            .map_err(|m| crate::error::config("hierarchy", m.to_string()))?;
        // The forward map's centres spread over the joint limits (its inputs are postures).
        let flat = Lattice::new(&config.forward, LatticeKind::Square, false)?;
        let lims: Vec<(f64, f64)> = scene
            .arm
            .chain
            .joints()
            .iter()
            .map(|j| j.limits.map_or((-3.0, 3.0), |l| (l.lower, l.upper)))
            .collect();
        let fwd_init: Vec<f64> = (0..flat.len())
            .flat_map(|i| {
                let c = flat.coords(i);
                let lims = &lims;
                let dims = config.forward;
                (0..JOINTS).map(move |k| {
                    let (lo, hi) = lims[k];
                    if k < 3 {
                        lo + (hi - lo) * (c[k] as f64 + 0.5) / dims[k] as f64
                    } else {
                        0.5 * (lo + hi)
                    }
                })
            })
            .collect();
        let forward =
            LocalLinearMap::new(Som::new(flat, JOINTS, &Init::Given(fwd_init), None, 0)?, 4)?;
        Ok(Reacher { config, hierarchy, forward, trials: 0, movements: 0 })
    }

    /// The configuration.
    pub fn config(&self) -> &ReacherConfig {
        &self.config
    }

    /// The maps.
    pub fn hierarchy(&self) -> &Hierarchy {
        &self.hierarchy
    }

    /// The forward map (posture → gripper image position).
    pub fn forward(&self) -> &LocalLinearMap {
        &self.forward
    }

    /// Trials learned from so far.
    pub fn trials(&self) -> usize {
        self.trials
    }

    /// Movements made in training so far (each trial's coarse move and corrective moves).
    pub fn movements(&self) -> usize {
        self.movements
    }

    /// Trains for `trials` trials (schedules over this call's trials), seeded; `each(t, r)` is
    /// called after every trial (for learning curves). Returns the counts per trial.
    pub fn train(
        &mut self,
        scene: &Scene,
        trials: usize,
        seed: u64,
        mut each: impl FnMut(usize, &Reacher),
    ) -> Vec<TrialStats> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut ws = Workspace::new(&scene.arm.chain);
        let mut stats = Vec::with_capacity(trials);
        let sched = schedules();
        for t in 0..trials {
            let st = self.trial(scene, &mut ws, &mut rng, &sched, t, trials);
            self.trials += 1;
            self.movements += st.movements;
            stats.push(st);
            each(t + 1, self);
        }
        stats
    }

    /// One training trial: a target seen, the coarse move from the maps, corrective moves
    /// that each teach a Jacobian, then the maps adapted towards what the last move saw.
    fn trial(
        &mut self,
        scene: &Scene,
        ws: &mut Workspace,
        rng: &mut ChaCha8Rng,
        sched: &Schedules,
        t: usize,
        total: usize,
    ) -> TrialStats {
        let (cyl, view) = loop {
            let c = scene.random_target(rng);
            if let Some(v) = scene.see_target(&c, rng) {
                break (c, v);
            }
        };
        let mut tr = TrialMove::coarse(&self.hierarchy, view, scene);
        let frac = if total > 1 { t as f64 / (total - 1) as f64 } else { 0.0 };
        let sigma = self.config.explore * (1.0f64 / 20.0).powf(frac);
        let mut stats = TrialStats { movements: 1, hidden: false };
        let mut seen = match scene.see_gripper(ws, &tr.q, Some(&cyl), rng) {
            GripperView::Seen(v) => Some((tr.q, v)),
            GripperView::Hidden(_) => None,
        };
        // The forward map learns every observed (posture, image) pair (it is not read during
        // the trial, so learning each at once equals learning them after it).
        if let Some((q0, v0)) = seen {
            self.forward.learn(&q0, &v0.pos, t, total, &sched.forward);
        }
        for k in 0..self.config.corrections {
            let Some((q0, v0)) = seen else { break };
            let q1 = tr.explore(k, &q0, &v0, sigma, scene, rng);
            stats.movements += 1;
            match scene.see_gripper(ws, &q1, Some(&cyl), rng) {
                GripperView::Seen(v1) => {
                    tr.learn_jacobian(k, (&q0, &v0), (&q1, &v1));
                    self.forward.learn(&q1, &v1.pos, t, total, &sched.forward);
                    seen = Some((q1, v1));
                }
                GripperView::Hidden(_) => {
                    stats.hidden = true;
                    break;
                }
            }
        }
        let Some((ql, vl)) = seen else {
            stats.hidden = true;
            return stats;
        };
        self.adapt_outer(&tr, (&ql, &vl), t, total, &sched.outer);
        self.adapt_inner(&tr, (&ql, &vl), t, total, sched);
        stats
    }

    /// The outer map's neuron towards the posture the last move reached, corrected by its
    /// Jacobian for the remaining image error, and its Jacobian towards the trial's.
    fn adapt_outer(
        &mut self,
        tr: &TrialMove,
        (ql, vl): (&[f64; JOINTS], &View),
        t: usize,
        total: usize,
        sched: &LlmSchedule,
    ) {
        self.hierarchy.outer_mut().adapt(
            tr.s,
            t,
            total,
            sched,
            1.0,
            Some(&tr.u),
            |w, out| {
                let dw: [f64; 4] = std::array::from_fn(|i| w[i] - vl.pos[i]);
                mat_vec(&tr.a_star, POSITIONING, &dw, out);
                for i in 0..POSITIONING {
                    out[i] += ql[i];
                }
            },
            Some(&tr.a_star),
        );
    }

    /// The inner maps of the outer neurons the learning spreads to: each winner towards the
    /// reached posture's remainder over the coarse base and the wrist's correction.
    fn adapt_inner(
        &mut self,
        tr: &TrialMove,
        (ql, vl): (&[f64; JOINTS], &View),
        t: usize,
        total: usize,
        sched: &Schedules,
    ) {
        let mut spread_to = Vec::new();
        let size = sched.spread.size.value(t, total);
        self.hierarchy.spread(tr.s, &sched.spread, size, |r, g| spread_to.push((r, g)));
        for (r, g) in spread_to {
            let inner = self.hierarchy.inner_mut(r);
            let winner = inner.winner(&tr.a);
            let mut a_full = [0.0; JOINTS * 2];
            a_full.copy_from_slice(inner.jacobian(winner));
            a_full[POSITIONING * 2..].copy_from_slice(&tr.b_star);
            inner.adapt(
                winner,
                t,
                total,
                &sched.inner,
                g,
                Some(&tr.a),
                |w, out| {
                    for i in 0..POSITIONING {
                        out[i] = ql[i] - tr.base[i];
                    }
                    let dw = angle_diff(&[w[0], w[1]], &vl.angle);
                    mat_vec(&tr.b_star, WRIST, &dw, &mut out[POSITIONING..]);
                    for i in 0..WRIST {
                        out[POSITIONING + i] += ql[POSITIONING + i];
                    }
                },
                Some(&a_full),
            );
        }
    }

    /// The forward map's prediction of the gripper's image position at `q`.
    pub fn imagine(&self, q: &[f64; JOINTS]) -> [f64; 4] {
        let mut out = [0.0; 4];
        self.forward.output(q, Blend::Winner, &mut out);
        out
    }

    /// Reaches for `cyl` from the scene's home posture (no learning): the coarse move from
    /// the maps, then corrective moves from the image errors until the options' tolerance or
    /// move count.
    // Over 80 lines: each corrective move reads the view, the tolerance test,
    // the choice of correction and the path check in an order the record depends on; its
    // steps that stand alone (the recovered view, the position correction, the approach
    // check) are functions of their own.
    pub fn reach(
        &self,
        scene: &Scene,
        ws: &mut Workspace,
        cyl: &Cylinder,
        opts: &ReachOptions,
        rng: &mut impl Rng,
    ) -> Option<ReachRecord> {
        let view = scene.see_target(cyl, rng)?;
        let (u, a) = (view.pos, view.angle);
        let h = &self.hierarchy;
        let (mut base, mut inner) = ([0.0; POSITIONING], [0.0; JOINTS]);
        let s = h.outer().output(&u, opts.blend, &mut base);
        h.inner(s).output(&a, opts.blend, &mut inner);
        let mut q = coarse_posture(&base, &inner);
        scene.clamp(&mut q);
        let mut rec = ReachRecord {
            position: Vec::new(),
            orientation: Vec::new(),
            movements: 1,
            hidden: 0,
            recovered: 0,
            collided: false,
            touched_at: None,
            final_touches: false,
            posture: q,
        };
        if approach_collides(scene, ws, &scene.home, &q, cyl, opts.tuck) {
            rec.collided = true;
            rec.touched_at = Some(0);
        }
        rec.record(scene.errors(ws, &q, cyl));
        // The Jacobians of the corrective moves, blended as the coarse move is.
        let mut a_s = [0.0; POSITIONING * 4];
        h.outer().blended_jacobian(s, opts.blend, &mut a_s);
        let mut inner_a = [0.0; JOINTS * 2];
        h.inner(s).blended_jacobian(h.inner(s).winner(&a), opts.blend, &mut inner_a);
        let mut b_s = [0.0; WRIST * 2];
        b_s.copy_from_slice(&inner_a[POSITIONING * 2..]);
        let mut last_clear: Option<([f64; JOINTS], View)> = None;
        for k in 0..opts.moves {
            // What the cameras say now (or, when hidden, what the forward map says).
            let (v, clear) = match scene.see_gripper(ws, &q, Some(cyl), rng) {
                GripperView::Seen(v) => {
                    last_clear = Some((q, v));
                    (v, true)
                }
                GripperView::Hidden(_) => {
                    rec.hidden += 1;
                    if !opts.recover {
                        break;
                    }
                    rec.recovered += 1;
                    (self.recovered_view(&q, last_clear, a), false)
                }
            };
            let du: [f64; 4] = std::array::from_fn(|i| u[i] - v.pos[i]);
            let db = angle_diff(&a, &v.angle);
            if opts.tolerance_px > 0.0
                && clear
                && du.iter().all(|e| e.abs() <= opts.tolerance_px)
                && db.iter().all(|e| e.abs().to_degrees() <= opts.tolerance_deg)
            {
                break;
            }
            let prev = q;
            // Positioning and wrist corrections in one move, or alternating (the wrist only on
            // a clear view: its angles cannot be predicted).
            let (position, wrist) = match (opts.together, clear) {
                (_, false) => (true, false),
                (true, true) => (true, true),
                (false, true) => (k % 2 == 0, k % 2 == 1),
            };
            if position {
                self.correct_position(&mut q, &a_s, &u, &v, opts.imagine);
            }
            if wrist {
                let mut step = [0.0; 2];
                mat_vec(&b_s, WRIST, &db, &mut step);
                for i in 0..WRIST {
                    q[POSITIONING + i] += step[i];
                }
            }
            scene.clamp(&mut q);
            if approach_collides(scene, ws, &prev, &q, cyl, opts.tuck) && !rec.collided {
                rec.collided = true;
                rec.touched_at = Some(k + 1);
            }
            rec.movements += 1;
            rec.record(scene.errors(ws, &q, cyl));
        }
        rec.posture = q;
        rec.final_touches = scene.collides(ws, &q, cyl);
        Some(rec)
    }

    /// The gripper's view when the cameras lose it: the last clear view moved on by the
    /// forward map's change since, or (no clear view yet) the forward map's own prediction.
    fn recovered_view(
        &self,
        q: &[f64; JOINTS],
        last_clear: Option<([f64; JOINTS], View)>,
        a: [f64; 2],
    ) -> View {
        let now = self.imagine(q);
        match last_clear {
            Some((qc, vc)) => {
                let then = self.imagine(&qc);
                let mut v = vc;
                for i in 0..4 {
                    v.pos[i] += now[i] - then[i];
                }
                v
            }
            None => View { pos: now, angle: a },
        }
    }

    /// The positioning correction `A_s (u − v)`, then `imagine` more from the forward map's
    /// local Jacobian at the posture before the move standing in for the cameras
    /// (`v̂(q) = v + F (q − q_now)`).
    fn correct_position(
        &self,
        q: &mut [f64; JOINTS],
        a_s: &[f64; POSITIONING * 4],
        u: &[f64; 4],
        v: &View,
        imagine: usize,
    ) {
        let prev = *q;
        let du: [f64; 4] = std::array::from_fn(|i| u[i] - v.pos[i]);
        let mut step = [0.0; 3];
        mat_vec(a_s, POSITIONING, &du, &mut step);
        for i in 0..POSITIONING {
            q[i] += step[i];
        }
        let f = self.forward.jacobian(self.forward.winner(&prev));
        for _ in 0..imagine {
            let dq: [f64; JOINTS] = std::array::from_fn(|i| q[i] - prev[i]);
            let dv: [f64; 4] = std::array::from_fn(|i| {
                u[i] - (v.pos[i] + (0..JOINTS).map(|j| f[i * JOINTS + j] * dq[j]).sum::<f64>())
            });
            mat_vec(a_s, POSITIONING, &dv, &mut step);
            for i in 0..POSITIONING {
                q[i] += step[i];
            }
        }
    }

    /// The reacher as JSON (versioned).
    ///
    /// # Errors
    /// A value that is not finite.
    pub fn to_json(&self) -> Result<String> {
        self.hierarchy.validate().map_err(|m| config("hierarchy", m.to_string()))?;
        self.forward.validate().map_err(|m| config("forward", m.to_string()))?;
        let v = serde_json::json!({ "format": REACHER_FORMAT, "version": REACHER_VERSION, "reacher": self });
        serde_json::to_string(&v).map_err(|e| config("reacher", e.to_string()))
    }

    /// Parses [`Reacher::to_json`]'s output, checking format, version and every size;
    /// `file` names the source in errors.
    ///
    /// # Errors
    /// Not a reacher file, a newer version, or inconsistent contents (the message names the
    /// field).
    pub fn from_json(text: &str, file: &str) -> Result<Reacher> {
        let parse = |message: String| VisuomotorError::Parse { file: file.into(), message };
        let mut v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| parse(e.to_string()))?;
        match v.get("format").and_then(|f| f.as_str()) {
            Some(REACHER_FORMAT) => {}
            Some(other) => {
                return Err(parse(format!("this is not a reacher file (its format is '{other}')")))
            }
            None => return Err(parse("missing field `format`".into())),
        }
        match v.get("version").and_then(|v| v.as_u64()) {
            Some(found) if found > REACHER_VERSION as u64 => {
                return Err(VisuomotorError::Version {
                    file: file.into(),
                    found: found as u32,
                    supported: REACHER_VERSION,
                })
            }
            Some(_) => {}
            None => return Err(parse("missing field `version`".into())),
        }
        let body =
            v.get_mut("reacher").ok_or_else(|| parse("missing field `reacher`".into()))?.take();
        let r: Reacher =
            serde_json::from_value(body).map_err(|e| parse(format!("reacher: {e}")))?;
        r.config.validate().map_err(|e| parse(format!("reacher.config: {e}")))?;
        r.hierarchy.validate().map_err(|m| parse(format!("reacher.hierarchy.{m}")))?;
        r.forward.validate().map_err(|m| parse(format!("reacher.forward.{m}")))?;
        let (o, i, f) = (r.hierarchy.outer(), r.hierarchy.inner(0), &r.forward);
        let sizes = [
            (
                "outer",
                o.inputs(),
                o.outputs(),
                4,
                POSITIONING,
                o.lattice().dims() == r.config.outer,
            ),
            ("inner", i.inputs(), i.outputs(), 2, JOINTS, i.lattice().dims() == r.config.inner),
            ("forward", f.inputs(), f.outputs(), JOINTS, 4, f.lattice().dims() == r.config.forward),
        ];
        for (name, din, dout, ein, eout, dims_ok) in sizes {
            if din != ein || dout != eout || !dims_ok {
                return Err(parse(format!(
                    "reacher.hierarchy.{name}: {din} inputs → {dout} outputs on its lattice; this scene needs {ein} → {eout} on config.{name}"
                )));
            }
        }
        Ok(r)
    }

    /// Saves atomically ([`neuromotor_robot::write_atomic`]).
    ///
    /// # Errors
    /// I/O, or values that are not finite.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let text = self.to_json()?;
        neuromotor_robot::write_atomic(path, text.as_bytes())
            .map_err(|e| VisuomotorError::Io { path: path.to_path_buf(), cause: e.into() })
    }

    /// Loads a file written by [`Reacher::save`].
    ///
    /// # Errors
    /// I/O or [`Reacher::from_json`]'s.
    pub fn load(path: impl AsRef<Path>) -> Result<Reacher> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| VisuomotorError::Io { path: path.to_path_buf(), cause: e })?;
        Reacher::from_json(&text, &path.display().to_string())
    }
}

/// The mean of each column over records (records shorter than the longest carry their last
/// value on, as a reach that stopped early stays where it stopped).
pub fn mean_curve(rows: &[Vec<f64>]) -> Vec<f64> {
    let n = rows.iter().map(Vec::len).max().unwrap_or(0);
    (0..n)
        .map(|k| {
            let vals: Vec<f64> =
                rows.iter().filter_map(|r| r.get(k).or(r.last()).copied()).collect();
            vals.iter().sum::<f64>() / vals.len().max(1) as f64
        })
        .collect()
}

/// The centre of the scene's workspace box (for the floor).
pub fn workspace_centre(scene: &Scene) -> Vector3<f64> {
    let [lo, hi] = scene.workspace;
    Vector3::from_fn(|k, _| 0.5 * (lo[k] + hi[k]))
}
