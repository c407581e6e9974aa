//! Forward kinematics, geometric Jacobians, and inverse kinematics (closed form for the planar
//! 2-link and the yaw–pitch–pitch 3-DOF arms, damped least squares for any chain).

use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::chain::Chain;
use crate::error::{IkShape, Result, RobotError};
use crate::spatial::Xform;
use crate::workspace::{update_world, Workspace};

fn ik_shape(chain: &Chain, shape: IkShape) -> RobotError {
    RobotError::IkShape { chain: chain.name().to_string(), shape }
}

fn to_iso(x: &Xform) -> Isometry3<f64> {
    let r = nalgebra::Rotation3::from_matrix_unchecked(x.rot);
    Isometry3::from_parts(Translation3::from(x.pos), UnitQuaternion::from_rotation_matrix(&r))
}

/// World poses of every link frame at `q`, into `poses` (length = DOF).
pub fn forward_kinematics(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    poses: &mut [Isometry3<f64>],
) -> Result<()> {
    chain.check_len("q", q)?;
    if poses.len() != chain.dof() {
        return Err(RobotError::Dimension {
            what: "poses",
            expected: chain.dof(),
            got: poses.len(),
        });
    }
    update_world(chain, ws, q);
    for (p, w) in poses.iter_mut().zip(&ws.world) {
        *p = to_iso(w);
    }
    Ok(())
}

/// World pose of the tool frame ([`Chain::tool`]) at `q`.
pub fn tool_pose(chain: &Chain, ws: &mut Workspace, q: &[f64]) -> Result<Isometry3<f64>> {
    chain.check_len("q", q)?;
    update_world(chain, ws, q);
    Ok(to_iso(&ws.world[chain.tool_link()]) * chain.tool())
}

/// World position of the tool point at `q` (allocation-free).
pub fn tool_position(chain: &Chain, ws: &mut Workspace, q: &[f64]) -> Result<Vector3<f64>> {
    chain.check_len("q", q)?;
    update_world(chain, ws, q);
    let w = &ws.world[chain.tool_link()];
    Ok(w.pos + w.rot * chain.tool().translation.vector)
}

/// The world pose at `q` of the frame called `name`: a moving link, a fixed frame (a link a
/// fixed or locked joint lumped, a TCP), or the base.
///
/// # Errors
/// A wrong length, or [`RobotError::UnknownFrame`].
pub fn frame_pose(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    name: &str,
) -> Result<Isometry3<f64>> {
    chain.check_len("q", q)?;
    let (link, pose) = frame_of(chain, name)?;
    update_world(chain, ws, q);
    Ok(link.map_or(pose, |l| to_iso(&ws.world[l]) * pose))
}

/// The geometric Jacobian (6 × DOF, linear rows first, world frame) of the origin of frame
/// `name` at `q`; only the joints the frame hangs from have non-zero columns.
///
/// # Errors
/// Wrong lengths, or [`RobotError::UnknownFrame`].
pub fn frame_jacobian(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    name: &str,
    jac: &mut DMatrix<f64>,
) -> Result<()> {
    let (link, pose) = frame_of(chain, name)?;
    match link {
        Some(l) => jacobian(chain, ws, q, l, &pose.translation.vector, jac),
        None => {
            chain.check_len("q", q)?;
            if jac.nrows() != 6 || jac.ncols() != chain.dof() {
                return Err(RobotError::Dimension {
                    what: "jacobian columns (6 rows)",
                    expected: chain.dof(),
                    got: jac.ncols(),
                });
            }
            jac.fill(0.0);
            Ok(())
        }
    }
}

fn frame_of(chain: &Chain, name: &str) -> Result<(Option<usize>, Isometry3<f64>)> {
    chain.frame(name).ok_or_else(|| RobotError::UnknownFrame {
        chain: chain.name().to_string(),
        name: name.to_string(),
    })
}

/// World positions of every joint origin followed by the tool point, into `points`
/// (length DOF + 1): the arm drawn as segments.
pub fn joint_positions(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    points: &mut [Vector3<f64>],
) -> Result<()> {
    chain.check_len("q", q)?;
    if points.len() != chain.dof() + 1 {
        return Err(RobotError::Dimension {
            what: "points",
            expected: chain.dof() + 1,
            got: points.len(),
        });
    }
    update_world(chain, ws, q);
    for i in 0..chain.dof() {
        points[i] = ws.world[i].pos;
    }
    let w = &ws.world[chain.dof() - 1];
    points[chain.dof()] = w.pos + w.rot * chain.tool().translation.vector;
    Ok(())
}

/// Geometric Jacobian of a point fixed in link `link` (`point` in that link's frame), in world
/// coordinates: rows 0–2 linear velocity, rows 3–5 angular velocity; `jac` is 6 × DOF, the
/// columns of joints after `link` are zero.
pub fn jacobian(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    link: usize,
    point: &Vector3<f64>,
    jac: &mut DMatrix<f64>,
) -> Result<()> {
    chain.check_len("q", q)?;
    let n = chain.dof();
    if link >= n {
        return Err(RobotError::Dimension { what: "link index", expected: n, got: link });
    }
    if jac.nrows() != 6 || jac.ncols() != n {
        return Err(RobotError::Dimension {
            what: "jacobian columns (6 rows)",
            expected: n,
            got: jac.ncols(),
        });
    }
    update_world(chain, ws, q);
    let w = &ws.world[link];
    let p = w.pos + w.rot * point;
    jac.fill(0.0);
    // Only the joints the link hangs from move it.
    let mut next = Some(link);
    while let Some(j) = next {
        next = chain.parent(j);
        let wj = &ws.world[j];
        let joint = &chain.joints()[j];
        let z = wj.rot * joint.axis;
        if joint.kind.is_rotational() {
            let lin = z.cross(&(p - wj.pos));
            for r in 0..3 {
                jac[(r, j)] = lin[r];
                jac[(r + 3, j)] = z[r];
            }
        } else {
            for r in 0..3 {
                jac[(r, j)] = z[r];
            }
        }
    }
    Ok(())
}

/// Jacobian of the tool point (see [`jacobian`]).
pub fn tool_jacobian(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    jac: &mut DMatrix<f64>,
) -> Result<()> {
    let p = chain.tool().translation.vector;
    jacobian(chain, ws, q, chain.tool_link(), &p, jac)
}

/// Up to four inverse-kinematics solutions of an `N`-joint arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solutions<const N: usize> {
    sols: [[f64; N]; 4],
    len: usize,
}

impl<const N: usize> Solutions<N> {
    fn new() -> Self {
        Solutions { sols: [[0.0; N]; 4], len: 0 }
    }
    fn push(&mut self, s: [f64; N]) {
        if self.len < 4 {
            self.sols[self.len] = s;
            self.len += 1;
        }
    }
    /// The solutions found.
    pub fn as_slice(&self) -> &[[f64; N]] {
        &self.sols[..self.len]
    }
    /// `true` when the target is unreachable (or every solution breaks a limit).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The solution chosen by `rule`.
    pub fn choose(&self, rule: IkChoice<'_>) -> Option<[f64; N]> {
        match rule {
            IkChoice::First => self.as_slice().first().copied(),
            IkChoice::Closest(q) => self
                .as_slice()
                .iter()
                .min_by(|a, b| {
                    let da: f64 = a.iter().zip(q).map(|(x, y)| (x - y).powi(2)).sum();
                    let db: f64 = b.iter().zip(q).map(|(x, y)| (x - y).powi(2)).sum();
                    da.total_cmp(&db)
                })
                .copied(),
        }
    }
}

/// How to pick one of several inverse-kinematics solutions.
#[derive(Debug, Clone, Copy)]
pub enum IkChoice<'a> {
    /// The first one found (elbow "up" = positive elbow angle first; front shoulder first).
    First,
    /// The one closest (Euclidean in joint space) to the given configuration.
    Closest(&'a [f64]),
}

fn wrap(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut x = (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI;
    if x <= -std::f64::consts::PI {
        x += two_pi;
    }
    x
}

/// Shifts a rotational joint angle by multiples of 2π into its limits, if possible.
fn fit_limits(a: f64, (lo, hi): (f64, f64)) -> Option<f64> {
    let tau = std::f64::consts::TAU;
    let eps = 1e-9;
    for k in [0.0, 1.0, -1.0, 2.0, -2.0] {
        let x = a + k * tau;
        if x >= lo - eps && x <= hi + eps {
            return Some(x.clamp(lo, hi));
        }
    }
    None
}

/// Closed-form IK of a planar arm of two rotational joints with parallel axes, derived from the
/// chain's geometry at q = 0 (link lengths and zero-angle offsets).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarTwoLinkIk {
    origin: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    /// Length of the first link, m.
    pub l1: f64,
    /// Length from the second joint to the tool point, m.
    pub l2: f64,
    phi1: f64,
    phi2: f64,
    limits: [(f64, f64); 2],
}

impl PlanarTwoLinkIk {
    /// From a 2-DOF chain whose joints are rotational with parallel axes.
    pub fn from_chain(chain: &Chain) -> Result<Self> {
        chain.require_serial("the planar 2-link inverse kinematics")?;
        if chain.dof() != 2 || !chain.joints().iter().all(|j| j.kind.is_rotational()) {
            return Err(ik_shape(chain, IkShape::NotRotational(2)));
        }
        let mut ws = Workspace::new(chain);
        let mut pts = [Vector3::zeros(); 3];
        joint_positions(chain, &mut ws, &[0.0, 0.0], &mut pts)?;
        let a0 = ws.world[0].rot * chain.joints()[0].axis;
        let a1 = ws.world[1].rot * chain.joints()[1].axis;
        Self::from_points(chain, &pts, a0, a1, [0, 1])
    }

    fn from_points(
        chain: &Chain,
        pts: &[Vector3<f64>],
        a0: Vector3<f64>,
        a1: Vector3<f64>,
        idx: [usize; 2],
    ) -> Result<Self> {
        if a0.cross(&a1).norm() > 1e-9 {
            return Err(ik_shape(chain, IkShape::AxesNotParallel));
        }
        if a0.dot(&a1) < 0.0 {
            return Err(ik_shape(chain, IkShape::AxesOpposed));
        }
        let axis = a0;
        let mut e1 = if axis.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
        e1 = (e1 - axis * axis.dot(&e1)).normalize();
        let e2 = axis.cross(&e1);
        let proj = |v: Vector3<f64>| (v.dot(&e1), v.dot(&e2));
        let (x1, y1) = proj(pts[idx[1]] - pts[idx[0]]);
        let (x2, y2) = proj(pts[idx[1] + 1] - pts[idx[1]]);
        let l1 = x1.hypot(y1);
        let l2 = x2.hypot(y2);
        if l1 < 1e-9 || l2 < 1e-9 {
            return Err(ik_shape(chain, IkShape::ZeroLength));
        }
        let phi1 = y1.atan2(x1);
        let phi2 = y2.atan2(x2) - phi1;
        let lim = chain.position_limits();
        Ok(PlanarTwoLinkIk {
            origin: pts[idx[0]],
            e1,
            e2,
            l1,
            l2,
            phi1,
            phi2,
            limits: [lim[idx[0]], lim[idx[1]]],
        })
    }

    /// Solutions reaching the world point `target` (projected onto the plane of motion), within
    /// the joint limits. Elbow-positive first.
    pub fn solve(&self, target: &Vector3<f64>) -> Solutions<2> {
        let d = target - self.origin;
        self.solve_plane(d.dot(&self.e1), d.dot(&self.e2))
    }

    /// Solutions for a point given in the plane's own coordinates (for an arm moving in the
    /// world x–y plane about +z, these are world x, y relative to the first joint).
    pub fn solve_plane(&self, px: f64, py: f64) -> Solutions<2> {
        let mut out = Solutions::new();
        let (l1, l2) = (self.l1, self.l2);
        let r2 = px * px + py * py;
        let c = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if !(c.is_finite()) || c.abs() > 1.0 + 1e-12 {
            return out;
        }
        let c = c.clamp(-1.0, 1.0);
        let b = c.acos();
        // One elbow solution when straight or folded, two otherwise; no allocation.
        let single = b.abs() < 1e-12 || (b - std::f64::consts::PI).abs() < 1e-12;
        let betas = [b, -b];
        for &beta in &betas[..if single { 1 } else { 2 }] {
            let t1 = py.atan2(px) - (l2 * beta.sin()).atan2(l1 + l2 * beta.cos());
            let q1 = wrap(t1 - self.phi1);
            let q2 = wrap(beta - self.phi2);
            if let (Some(q1), Some(q2)) =
                (fit_limits(q1, self.limits[0]), fit_limits(q2, self.limits[1]))
            {
                out.push([q1, q2]);
            }
        }
        out
    }
}

/// Closed-form IK of a yaw–pitch–pitch arm (joint 0 about one axis, joints 1 and 2 about
/// parallel axes perpendicular to it, the arm lying in a plane through joint 0's axis): up to
/// four solutions (front/back shoulder × elbow sign).
#[derive(Debug, Clone, PartialEq)]
pub struct YawPitchPitchIk {
    o0: Vector3<f64>,
    a0: Vector3<f64>,
    rho: Vector3<f64>,
    planar: PlanarTwoLinkIk,
    yaw_limits: (f64, f64),
}

impl YawPitchPitchIk {
    /// From a 3-DOF rotational chain of that shape.
    pub fn from_chain(chain: &Chain) -> Result<Self> {
        chain.require_serial("the yaw–pitch–pitch inverse kinematics")?;
        if chain.dof() != 3 || !chain.joints().iter().all(|j| j.kind.is_rotational()) {
            return Err(ik_shape(chain, IkShape::NotRotational(3)));
        }
        let mut ws = Workspace::new(chain);
        let mut pts = [Vector3::zeros(); 4];
        joint_positions(chain, &mut ws, &[0.0; 3], &mut pts)?;
        let a: Vec<Vector3<f64>> =
            (0..3).map(|i| ws.world[i].rot * chain.joints()[i].axis).collect();
        if a[0].dot(&a[1]).abs() > 1e-9 {
            return Err(ik_shape(chain, IkShape::NotPerpendicular));
        }
        let o0 = pts[0];
        let h = pts[3] - o0;
        let mut rho = h - a[0] * a[0].dot(&h);
        if rho.norm() < 1e-9 {
            rho = a[1].cross(&a[0]);
        }
        let rho = rho.normalize();
        let normal = a[0].cross(&rho);
        for p in &pts[1..] {
            if (p - o0).dot(&normal).abs() > 1e-9 {
                return Err(ik_shape(chain, IkShape::NotPlanar));
            }
        }
        let planar = PlanarTwoLinkIk::from_points(chain, &pts, a[1], a[2], [1, 2])?;
        Ok(YawPitchPitchIk { o0, a0: a[0], rho, planar, yaw_limits: chain.position_limits()[0] })
    }

    /// Solutions reaching the world point `target`, within the joint limits.
    pub fn solve(&self, target: &Vector3<f64>) -> Solutions<3> {
        let mut out = Solutions::new();
        let p = target - self.o0;
        let axial = p.dot(&self.a0);
        let ph = p - self.a0 * axial;
        let side = self.a0.cross(&self.rho);
        let psi_t = ph.dot(&side).atan2(ph.dot(&self.rho));
        let r = ph.norm();
        for (psi, rho_t) in [(psi_t, r), (psi_t + std::f64::consts::PI, -r)] {
            let Some(yaw) = fit_limits(wrap(psi), self.yaw_limits) else { continue };
            let pt = self.o0 + self.rho * rho_t + self.a0 * axial;
            for s in self.planar.solve(&pt).as_slice() {
                out.push([yaw, s[0], s[1]]);
            }
        }
        out
    }
}

/// Options of damped-least-squares IK.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DlsOptions {
    /// Damping λ (m); larger is more robust near singularities, slower.
    pub damping: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// Stop when the position error (m) and orientation error (rad) fall below this.
    pub tolerance: f64,
    /// Match the orientation as well as the position of the tool.
    pub orientation: bool,
}

impl Default for DlsOptions {
    fn default() -> Self {
        DlsOptions { damping: 0.05, max_iterations: 500, tolerance: 1e-9, orientation: false }
    }
}

/// Result of [`dls_ik`].
#[derive(Debug, Clone, PartialEq)]
pub struct DlsResult {
    /// The joint positions reached (within limits).
    pub q: Vec<f64>,
    /// Final error norm.
    pub error: f64,
    /// Iterations used.
    pub iterations: usize,
    /// Whether the tolerance was met.
    pub converged: bool,
}

/// Damped-least-squares IK for any chain: `Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e`, joint limits enforced by
/// clamping. Allocates (not for the control loop).
pub fn dls_ik(
    chain: &Chain,
    target: &Isometry3<f64>,
    q0: &[f64],
    opt: &DlsOptions,
) -> Result<DlsResult> {
    chain.check_len("q0", q0)?;
    let n = chain.dof();
    let mut ws = Workspace::new(chain);
    let mut q = q0.to_vec();
    let lim = chain.position_limits();
    let rows = if opt.orientation { 6 } else { 3 };
    let mut jac = DMatrix::zeros(6, n);
    let mut err = f64::INFINITY;
    for it in 0..opt.max_iterations {
        let pose = tool_pose(chain, &mut ws, &q)?;
        let ep = target.translation.vector - pose.translation.vector;
        let eo = (target.rotation * pose.rotation.inverse()).scaled_axis();
        let mut e = DVector::zeros(rows);
        e.rows_mut(0, 3).copy_from(&ep);
        if opt.orientation {
            e.rows_mut(3, 3).copy_from(&eo);
        }
        err = e.norm();
        if err < opt.tolerance {
            return Ok(DlsResult { q, error: err, iterations: it, converged: true });
        }
        tool_jacobian(chain, &mut ws, &q, &mut jac)?;
        let j = jac.rows(0, rows).into_owned();
        let a = &j * j.transpose() + DMatrix::identity(rows, rows) * opt.damping * opt.damping;
        let Some(ch) = a.cholesky() else { break };
        let dq = j.transpose() * ch.solve(&e);
        for i in 0..n {
            q[i] = (q[i] + dq[i]).clamp(lim[i].0, lim[i].1);
        }
    }
    Ok(DlsResult { q, error: err, iterations: opt.max_iterations, converged: err < opt.tolerance })
}
