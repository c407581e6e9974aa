//! Path planning on a motion map (Saxon & Mukerjee, Sayers Fig. 5.2): obstacles disable
//! neurons, a wavefront from the goal neuron scores the rest, and the path follows rising
//! scores from the start neuron. The result is turned into a timed joint trajectory and checked
//! against the true arm geometry. What we add to the paper's description: docs/papers.md,
//! "Saxon & Mukerjee's planner".

use std::collections::{BinaryHeap, VecDeque};

use neuromotor_robot::{joint_positions, nalgebra::Vector3, Chain, PlanarTwoLinkIk, Workspace};
use serde::{Deserialize, Serialize};

use crate::error::{PlanError, Result, SomError};
use crate::lattice::Connectivity;
use crate::map::Som;
use crate::motion::CARTESIAN;

/// An obstacle in the arm's plane.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Obstacle {
    /// A disc.
    Circle {
        /// Centre (x, y).
        center: [f64; 2],
        /// Radius (> 0).
        radius: f64,
    },
    /// An axis-aligned rectangle.
    Box {
        /// Lower-left corner.
        min: [f64; 2],
        /// Upper-right corner.
        max: [f64; 2],
    },
}

type P2 = [f64; 2];

fn sub(a: P2, b: P2) -> P2 {
    [a[0] - b[0], a[1] - b[1]]
}
fn dot(a: P2, b: P2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
fn norm(a: P2) -> f64 {
    dot(a, a).sqrt()
}

fn point_segment(p: P2, a: P2, b: P2) -> f64 {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    let t = if l2 > 0.0 { (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
    norm(sub(p, [a[0] + t * ab[0], a[1] + t * ab[1]]))
}

fn segments_intersect(a: P2, b: P2, c: P2, d: P2) -> bool {
    let cross = |o: P2, p: P2, q: P2| (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0]);
    let (d1, d2, d3, d4) = (cross(c, d, a), cross(c, d, b), cross(a, b, c), cross(a, b, d));
    ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
}

impl Obstacle {
    /// Whether the shape is valid: finite values, a positive radius, `min < max`.
    pub fn is_valid(&self) -> bool {
        match *self {
            Obstacle::Circle { center, radius } => {
                center.iter().all(|v| v.is_finite()) && radius > 0.0 && radius.is_finite()
            }
            Obstacle::Box { min, max } => {
                min.iter().chain(&max).all(|v| v.is_finite()) && min[0] < max[0] && min[1] < max[1]
            }
        }
    }

    /// Whether the point lies inside (or on) the obstacle.
    pub fn contains(&self, p: P2) -> bool {
        match *self {
            Obstacle::Circle { center, radius } => norm(sub(p, center)) <= radius,
            Obstacle::Box { min, max } => {
                p[0] >= min[0] && p[0] <= max[0] && p[1] >= min[1] && p[1] <= max[1]
            }
        }
    }

    /// Clearance between the segment `a–b` and the obstacle: positive outside, ≤ 0 when they
    /// touch or overlap.
    pub fn clearance(&self, a: P2, b: P2) -> f64 {
        match *self {
            Obstacle::Circle { center, radius } => point_segment(center, a, b) - radius,
            Obstacle::Box { min, max } => {
                if self.contains(a) || self.contains(b) {
                    return 0.0;
                }
                let c = [[min[0], min[1]], [max[0], min[1]], [max[0], max[1]], [min[0], max[1]]];
                let mut best = f64::INFINITY;
                for k in 0..4 {
                    let (p, q) = (c[k], c[(k + 1) % 4]);
                    if segments_intersect(a, b, p, q) {
                        return 0.0;
                    }
                    best = best
                        .min(point_segment(p, a, b))
                        .min(point_segment(a, p, q))
                        .min(point_segment(b, p, q));
                }
                best
            }
        }
    }

    /// The outline as a closed polyline (a circle with `segments` sides), for drawing.
    pub fn outline(&self, segments: usize) -> Vec<(f64, f64)> {
        match *self {
            Obstacle::Circle { center, radius } => (0..=segments.max(3))
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / segments.max(3) as f64;
                    (center[0] + radius * a.cos(), center[1] + radius * a.sin())
                })
                .collect(),
            Obstacle::Box { min, max } => vec![
                (min[0], min[1]),
                (max[0], min[1]),
                (max[0], max[1]),
                (min[0], max[1]),
                (min[0], min[1]),
            ],
        }
    }

    /// Points covering the obstacle (boundary and interior) at about `spacing` apart.
    pub fn sample_points(&self, spacing: f64) -> Vec<P2> {
        let mut out = Vec::new();
        let (lo, hi) = match *self {
            Obstacle::Circle { center, radius } => {
                ([center[0] - radius, center[1] - radius], [center[0] + radius, center[1] + radius])
            }
            Obstacle::Box { min, max } => (min, max),
        };
        let nx = (((hi[0] - lo[0]) / spacing).ceil() as usize).max(1);
        let ny = (((hi[1] - lo[1]) / spacing).ceil() as usize).max(1);
        for i in 0..=nx {
            for j in 0..=ny {
                let p = [
                    lo[0] + (hi[0] - lo[0]) * i as f64 / nx as f64,
                    lo[1] + (hi[1] - lo[1]) * j as f64 / ny as f64,
                ];
                if self.contains(p) {
                    out.push(p);
                }
            }
        }
        if let Obstacle::Circle { center, radius } = *self {
            let m = ((std::f64::consts::TAU * radius / spacing).ceil() as usize).max(8);
            for k in 0..m {
                let a = std::f64::consts::TAU * k as f64 / m as f64;
                out.push([center[0] + radius * a.cos(), center[1] + radius * a.sin()]);
            }
        }
        out.push(match *self {
            Obstacle::Circle { center, .. } => center,
            Obstacle::Box { min, max } => [(min[0] + max[0]) / 2.0, (min[1] + max[1]) / 2.0],
        });
        out
    }
}

/// The arm's geometry: joint positions in the plane, for collision checks.
#[derive(Debug, Clone)]
pub struct ArmGeometry {
    chain: Chain,
    ws: Workspace,
    pts: Vec<Vector3<f64>>,
}

impl ArmGeometry {
    /// For any chain moving in the x–y plane (the check uses the projected segments).
    pub fn new(chain: &Chain) -> Self {
        ArmGeometry {
            ws: Workspace::new(chain),
            pts: vec![Vector3::zeros(); chain.dof() + 1],
            chain: chain.clone(),
        }
    }

    /// Joint origins and the tip at configuration `q` (the arm drawn as segments).
    pub fn points(&mut self, q: &[f64]) -> Vec<P2> {
        joint_positions(&self.chain, &mut self.ws, q, &mut self.pts).expect("dof matches");
        self.pts.iter().map(|p| [p.x, p.y]).collect()
    }

    /// Smallest clearance between any arm segment and any obstacle (∞ without obstacles).
    pub fn clearance(&mut self, q: &[f64], obstacles: &[Obstacle]) -> f64 {
        joint_positions(&self.chain, &mut self.ws, q, &mut self.pts).expect("dof matches");
        let mut prev = [0.0, 0.0];
        let mut best = f64::INFINITY;
        for p in &self.pts {
            let cur = [p.x, p.y];
            if norm(sub(cur, prev)) > 0.0 {
                for o in obstacles {
                    best = best.min(o.clearance(prev, cur));
                }
            }
            prev = cur;
        }
        best
    }
}

/// How the path through the lattice is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Search {
    /// Sayers' Fig. 5.2: scores fall with lattice distance from the goal; follow rising scores.
    Wavefront,
    /// Dijkstra over the lattice with joint-space edge lengths.
    ShortestPath,
}

/// Planner settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanConfig {
    /// Lattice adjacency for the search.
    pub connectivity: Connectivity,
    /// Search method.
    pub search: Search,
    /// A neuron whose posture leaves less than this clearance (m) is disabled.
    pub margin: f64,
    /// Moving-average window over interior waypoints (1: none); kept only if still clear.
    pub smoothing: usize,
    /// Largest joint speed of the timed trajectory, rad/s.
    pub speed: f64,
    /// Joint-space step of the exact collision check, rad.
    pub check_step: f64,
}

impl Default for PlanConfig {
    fn default() -> Self {
        PlanConfig {
            connectivity: Connectivity::Eight,
            search: Search::Wavefront,
            margin: 0.02,
            smoothing: 3,
            speed: 1.0,
            check_step: 0.002,
        }
    }
}

/// A planned path.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Plan {
    /// Neurons visited, start to goal.
    pub neurons: Vec<usize>,
    /// Joint-space waypoints (the start posture, the neurons' postures, the goal posture).
    pub waypoints: Vec<[f64; 2]>,
    /// Time of each waypoint, s (each segment at the speed limit of its faster joint).
    pub times: Vec<f64>,
    /// Joint-space path length, rad.
    pub length: f64,
    /// Smallest clearance along the path by the exact check, m.
    pub min_clearance: f64,
    /// Whether no arm segment touches an obstacle anywhere along the path.
    pub collision_free: bool,
    /// Whether the smoothed path was kept.
    pub smoothed: bool,
    /// Neurons disabled by the obstacles.
    pub disabled: Vec<bool>,
    /// The goal posture (IK solution nearest the goal neuron).
    pub goal_posture: [f64; 2],
}

/// Joint-space length of a polyline.
pub fn path_length(w: &[[f64; 2]]) -> f64 {
    w.windows(2).map(|p| norm(sub(p[1], p[0]))).sum()
}

/// Smallest clearance along a joint-space polyline, checked every `step` rad.
pub fn path_clearance(
    arm: &mut ArmGeometry,
    w: &[[f64; 2]],
    obstacles: &[Obstacle],
    step: f64,
) -> f64 {
    let mut best = f64::INFINITY;
    for seg in w.windows(2) {
        let n = ((norm(sub(seg[1], seg[0])) / step).ceil() as usize).max(1);
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let q =
                [seg[0][0] + t * (seg[1][0] - seg[0][0]), seg[0][1] + t * (seg[1][1] - seg[0][1])];
            best = best.min(arm.clearance(&q, obstacles));
        }
    }
    best
}

/// Plans a path for the 2-link `chain` from joint configuration `from` to the end-effector
/// point `to`, around `obstacles`, on the motion map `map` (components θ1, θ2, x, y).
///
/// # Errors
/// [`SomError::Plan`] when the start posture touches an obstacle, the goal is out of reach or
/// inside an obstacle, every posture reaching it collides, or the obstacles cut the map so that
/// no path joins start and goal.
pub fn plan(
    map: &Som,
    chain: &Chain,
    from: [f64; 2],
    to: [f64; 2],
    obstacles: &[Obstacle],
    cfg: &PlanConfig,
) -> Result<Plan> {
    let mut arm = ArmGeometry::new(chain);
    let lim = chain.position_limits();
    let free_sols = check_problem(map, chain, &mut arm, (from, to), obstacles)?;
    let enabled = enabled_neurons(map, &mut arm, obstacles, cfg);
    let n = map.len();
    // Edges of the lattice are usable only if the straight joint-space move between the two
    // neurons' postures is clear: what the path follows is then clear by construction.
    let posture = |i: usize| [map.weight(i)[0], map.weight(i)[1]];
    let mut edge_ok = |a: [f64; 2], b: [f64; 2]| {
        path_clearance(&mut arm, &[a, b], obstacles, cfg.check_step) > 0.0
    };
    // The start neuron: the nearest enabled posture (the map's joint-space lookup) that the arm
    // can move to in a straight line.
    let mut by_joint: Vec<usize> = (0..n).filter(|&i| enabled[i]).collect();
    if by_joint.is_empty() {
        return Err(PlanError::AllDisabled.into());
    }
    by_joint.sort_by(|&a, &b| norm(sub(posture(a), from)).total_cmp(&norm(sub(posture(b), from))));
    let start = *by_joint
        .iter()
        .take(64)
        .find(|&&i| edge_ok(from, posture(i)))
        .ok_or_else(|| SomError::from(PlanError::StartCutOff))?;
    // Goal neurons in order of their Cartesian distance to the goal (the map's Cartesian
    // lookup first), each tried until one joins the start.
    let mut by_cart: Vec<usize> = (0..n).filter(|&i| enabled[i]).collect();
    let cart = |i: usize| [map.weight(i)[2], map.weight(i)[3]];
    by_cart.sort_by(|&a, &b| norm(sub(cart(a), to)).total_cmp(&norm(sub(cart(b), to))));
    let mut found = None;
    for &goal in by_cart.iter().take(16) {
        let gw = posture(goal);
        let Some(goal_posture) = free_sols
            .iter()
            .copied()
            .filter(|g| edge_ok(gw, *g))
            .min_by(|a, b| norm(sub(*a, gw)).total_cmp(&norm(sub(*b, gw))))
        else {
            continue;
        };
        let path = match cfg.search {
            Search::Wavefront => {
                wavefront(map, &enabled, start, goal, cfg.connectivity, &mut edge_ok)
            }
            Search::ShortestPath => {
                dijkstra(map, &enabled, start, goal, cfg.connectivity, &mut edge_ok)
            }
        };
        if let Ok(p) = path {
            found = Some((p, goal_posture));
            break;
        }
    }
    let (neurons, goal_posture) = found.ok_or_else(|| SomError::from(PlanError::Separated))?;
    let mut raw = vec![from];
    raw.extend(neurons.iter().map(|&i| [map.weight(i)[0], map.weight(i)[1]]));
    raw.push(goal_posture);
    let (waypoints, min_clearance, smoothed) = waypoints(&mut arm, &lim, raw, obstacles, cfg);
    let times = timestamps(&waypoints, cfg.speed);
    Ok(Plan {
        length: path_length(&waypoints),
        neurons,
        times,
        min_clearance,
        collision_free: min_clearance > 0.0,
        smoothed,
        disabled: enabled.iter().map(|e| !e).collect(),
        goal_posture,
        waypoints,
    })
}

/// When each waypoint is reached, every joint moving at most at `speed` (rad/s).
fn timestamps(waypoints: &[[f64; 2]], speed: f64) -> Vec<f64> {
    let mut times = vec![0.0];
    for w in waypoints.windows(2) {
        let dt = (w[1][0] - w[0][0]).abs().max((w[1][1] - w[0][1]).abs()) / speed.max(1e-9);
        times.push(times.last().expect("non-empty") + dt);
    }
    times
}

/// The problem's checks that need no map search; the goal postures clear of the obstacles.
fn check_problem(
    map: &Som,
    chain: &Chain,
    arm: &mut ArmGeometry,
    (from, to): ([f64; 2], [f64; 2]),
    obstacles: &[Obstacle],
) -> Result<Vec<[f64; 2]>> {
    if map.dim() != 4 {
        return Err(PlanError::NotAMotionMap(map.dim()).into());
    }
    chain.require_serial("planning on a motion map")?;
    if chain.dof() != 2 {
        return Err(
            PlanError::NotTwoLink { chain: chain.name().to_string(), dof: chain.dof() }.into()
        );
    }
    if let Some(index) = obstacles.iter().position(|o| !o.is_valid()) {
        return Err(PlanError::InvalidObstacle { index }.into());
    }
    if !(from.iter().chain(&to).all(|v| v.is_finite())) {
        return Err(PlanError::NonFinite.into());
    }
    let lim = chain.position_limits();
    if (0..2).any(|i| from[i] < lim[i].0 - 1e-9 || from[i] > lim[i].1 + 1e-9) {
        return Err(PlanError::StartOutsideLimits(from).into());
    }
    let c0 = arm.clearance(&from, obstacles);
    if c0 <= 0.0 {
        return Err(PlanError::StartInObstacle(from).into());
    }
    if let Some(k) = obstacles.iter().position(|o| o.contains(to)) {
        return Err(PlanError::GoalInObstacle { goal: to, index: k }.into());
    }
    let ik = PlanarTwoLinkIk::from_chain(chain)?;
    let sols: Vec<[f64; 2]> = ik.solve_plane(to[0], to[1]).as_slice().to_vec();
    if sols.is_empty() {
        return Err(PlanError::Unreachable(to).into());
    }
    let free_sols: Vec<[f64; 2]> =
        sols.iter().copied().filter(|q| arm.clearance(q, obstacles) > 0.0).collect();
    if free_sols.is_empty() {
        return Err(PlanError::GoalBlocked(to).into());
    }
    Ok(free_sols)
}

/// Which neurons stay enabled: not the winners of obstacle points (looked up with the
/// Cartesian components), nor those whose own posture comes within the margin of an obstacle.
fn enabled_neurons(
    map: &Som,
    arm: &mut ArmGeometry,
    obstacles: &[Obstacle],
    cfg: &PlanConfig,
) -> Vec<bool> {
    let n = map.len();
    let mut enabled = vec![true; n];
    let spacing = cartesian_spacing(map, cfg.connectivity) / 2.0;
    for o in obstacles {
        for p in o.sample_points(spacing) {
            let c = map.winner_masked(&[f64::NAN, f64::NAN, p[0], p[1]], &CARTESIAN);
            enabled[c] = false;
        }
    }
    for i in 0..n {
        let w = map.weight(i);
        if enabled[i] && arm.clearance(&[w[0], w[1]], obstacles) < cfg.margin {
            enabled[i] = false;
        }
    }
    enabled
}

/// The waypoints from the start through the neurons' postures to the goal posture, clamped to
/// the limits and smoothed where smoothing keeps them clear; their smallest clearance, and
/// whether they were smoothed.
fn waypoints(
    arm: &mut ArmGeometry,
    lim: &[(f64, f64)],
    raw: Vec<[f64; 2]>,
    obstacles: &[Obstacle],
    cfg: &PlanConfig,
) -> (Vec<[f64; 2]>, f64, bool) {
    let clamp = |q: [f64; 2]| [q[0].clamp(lim[0].0, lim[0].1), q[1].clamp(lim[1].0, lim[1].1)];
    let raw: Vec<[f64; 2]> = raw.into_iter().map(clamp).collect();
    let raw_clear = path_clearance(arm, &raw, obstacles, cfg.check_step);
    if cfg.smoothing > 1 && raw.len() > 2 {
        let s = smooth(&raw, cfg.smoothing);
        let sc = path_clearance(arm, &s, obstacles, cfg.check_step);
        if sc > 0.0 || sc >= raw_clear {
            (s, sc, true)
        } else {
            (raw, raw_clear, false)
        }
    } else {
        (raw, raw_clear, false)
    }
}

/// Mean Cartesian distance between neighbouring neurons: the map's resolution.
fn cartesian_spacing(map: &Som, conn: Connectivity) -> f64 {
    let mut nb = Vec::new();
    let (mut s, mut k) = (0.0, 0usize);
    for i in 0..map.len() {
        map.lattice().neighbours(i, conn, &mut nb);
        for &j in &nb {
            let (a, b) = (map.weight(i), map.weight(j));
            s += ((a[2] - b[2]).powi(2) + (a[3] - b[3]).powi(2)).sqrt();
            k += 1;
        }
    }
    if k == 0 {
        0.05
    } else {
        (s / k as f64).max(1e-3)
    }
}

fn smooth(w: &[[f64; 2]], window: usize) -> Vec<[f64; 2]> {
    let half = window / 2;
    let mut out = w.to_vec();
    for i in 1..w.len() - 1 {
        let lo = i.saturating_sub(half);
        let hi = (i + half).min(w.len() - 1);
        let m = (hi - lo + 1) as f64;
        out[i] = [
            w[lo..=hi].iter().map(|p| p[0]).sum::<f64>() / m,
            w[lo..=hi].iter().map(|p| p[1]).sum::<f64>() / m,
        ];
    }
    out
}

/// Lattice distance (steps) from the goal to every enabled neuron, around disabled ones
/// (`usize::MAX` where unreachable): the wavefront. The score of a neuron is `1 − d / d_max`.
pub fn wavefront_distances(
    map: &Som,
    enabled: &[bool],
    goal: usize,
    conn: Connectivity,
    edge_ok: &mut dyn FnMut([f64; 2], [f64; 2]) -> bool,
) -> Vec<usize> {
    let mut dist = vec![usize::MAX; map.len()];
    let mut q = VecDeque::new();
    dist[goal] = 0;
    q.push_back(goal);
    let mut nb = Vec::new();
    let posture = |i: usize| [map.weight(i)[0], map.weight(i)[1]];
    while let Some(i) = q.pop_front() {
        map.lattice().neighbours(i, conn, &mut nb);
        for &j in &nb {
            if enabled[j] && dist[j] == usize::MAX && edge_ok(posture(i), posture(j)) {
                dist[j] = dist[i] + 1;
                q.push_back(j);
            }
        }
    }
    dist
}

fn wavefront(
    map: &Som,
    enabled: &[bool],
    start: usize,
    goal: usize,
    conn: Connectivity,
    edge_ok: &mut dyn FnMut([f64; 2], [f64; 2]) -> bool,
) -> Result<Vec<usize>> {
    let dist = wavefront_distances(map, enabled, goal, conn, edge_ok);
    if dist[start] == usize::MAX {
        return Err(PlanError::Separated.into());
    }
    let mut path = vec![start];
    let mut cur = start;
    let mut nb = Vec::new();
    while cur != goal {
        map.lattice().neighbours(cur, conn, &mut nb);
        let w = map.weight(cur);
        // Rising score = falling distance; among equals, the nearest posture.
        let next = nb
            .iter()
            .copied()
            .filter(|&j| dist[j] == dist[cur] - 1 && dist[j] != usize::MAX)
            .filter(|&j| edge_ok([w[0], w[1]], [map.weight(j)[0], map.weight(j)[1]]))
            .min_by(|&a, &b| {
                let da = (dist[a], posture_distance(w, map.weight(a)));
                let db = (dist[b], posture_distance(w, map.weight(b)));
                da.0.cmp(&db.0).then(da.1.total_cmp(&db.1))
            })
            .expect("a neighbour one step closer exists");
        path.push(next);
        cur = next;
    }
    Ok(path)
}

fn posture_distance(a: &[f64], b: &[f64]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

#[derive(Debug, PartialEq)]
struct Item(f64, usize);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

fn dijkstra(
    map: &Som,
    enabled: &[bool],
    start: usize,
    goal: usize,
    conn: Connectivity,
    edge_ok: &mut dyn FnMut([f64; 2], [f64; 2]) -> bool,
) -> Result<Vec<usize>> {
    let n = map.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut prev = vec![usize::MAX; n];
    let mut heap = BinaryHeap::new();
    dist[start] = 0.0;
    heap.push(Item(0.0, start));
    let mut nb = Vec::new();
    while let Some(Item(d, i)) = heap.pop() {
        if d > dist[i] {
            continue;
        }
        if i == goal {
            break;
        }
        map.lattice().neighbours(i, conn, &mut nb);
        for &j in &nb {
            if !enabled[j] {
                continue;
            }
            let nd = d + posture_distance(map.weight(i), map.weight(j));
            if nd < dist[j]
                && !edge_ok(
                    [map.weight(i)[0], map.weight(i)[1]],
                    [map.weight(j)[0], map.weight(j)[1]],
                )
            {
                continue;
            }
            if nd < dist[j] {
                dist[j] = nd;
                prev[j] = i;
                heap.push(Item(nd, j));
            }
        }
    }
    if !dist[goal].is_finite() {
        return Err(PlanError::Separated.into());
    }
    let mut path = vec![goal];
    while *path.last().expect("non-empty") != start {
        path.push(prev[*path.last().expect("non-empty")]);
    }
    path.reverse();
    Ok(path)
}

/// The shortest collision-free joint-space path from `from` to any posture reaching `to`, by
/// Dijkstra over an `n × n` grid of the joint limits (8-connected; a cell is free when the
/// arm's clearance is positive): the reference the lattice plans are measured against.
pub fn grid_optimum(
    chain: &Chain,
    from: [f64; 2],
    to: [f64; 2],
    obstacles: &[Obstacle],
    n: usize,
) -> Option<f64> {
    let lim = chain.position_limits();
    let mut arm = ArmGeometry::new(chain);
    let q = |i: usize, j: usize| {
        [
            lim[0].0 + (lim[0].1 - lim[0].0) * i as f64 / (n - 1) as f64,
            lim[1].0 + (lim[1].1 - lim[1].0) * j as f64 / (n - 1) as f64,
        ]
    };
    let free: Vec<bool> =
        (0..n * n).map(|k| arm.clearance(&q(k / n, k % n), obstacles) > 0.0).collect();
    let ik = PlanarTwoLinkIk::from_chain(chain).ok()?;
    let goals: Vec<[f64; 2]> = ik
        .solve_plane(to[0], to[1])
        .as_slice()
        .iter()
        .copied()
        .filter(|g| arm.clearance(g, obstacles) > 0.0)
        .collect();
    if goals.is_empty() {
        return None;
    }
    let cell = |p: [f64; 2]| {
        let i = (((p[0] - lim[0].0) / (lim[0].1 - lim[0].0)) * (n - 1) as f64)
            .round()
            .clamp(0.0, (n - 1) as f64) as usize;
        let j = (((p[1] - lim[1].0) / (lim[1].1 - lim[1].0)) * (n - 1) as f64)
            .round()
            .clamp(0.0, (n - 1) as f64) as usize;
        i * n + j
    };
    let s = cell(from);
    let goal_cells: Vec<(usize, [f64; 2])> = goals.iter().map(|&g| (cell(g), g)).collect();
    let mut dist = vec![f64::INFINITY; n * n];
    let mut heap = BinaryHeap::new();
    dist[s] = norm(sub(q(s / n, s % n), from));
    heap.push(Item(dist[s], s));
    while let Some(Item(d, k)) = heap.pop() {
        if d > dist[k] {
            continue;
        }
        let (i, j) = (k / n, k % n);
        for di in -1i64..=1 {
            for dj in -1i64..=1 {
                if di == 0 && dj == 0 {
                    continue;
                }
                let (a, b) = (i as i64 + di, j as i64 + dj);
                if a < 0 || b < 0 || a >= n as i64 || b >= n as i64 {
                    continue;
                }
                let m = a as usize * n + b as usize;
                if !free[m] {
                    continue;
                }
                let nd = d + norm(sub(q(a as usize, b as usize), q(i, j)));
                if nd < dist[m] {
                    dist[m] = nd;
                    heap.push(Item(nd, m));
                }
            }
        }
    }
    goal_cells
        .iter()
        .map(|&(c, g)| dist[c] + norm(sub(g, q(c / n, c % n))))
        .filter(|d| d.is_finite())
        .min_by(|a, b| a.total_cmp(b))
}
