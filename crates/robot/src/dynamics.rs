//! Rigid-body dynamics: RNEA, CRBA, bias forces, ABA, energy. Allocation-free given a
//! [`Workspace`].
//!
//! These are the rigid-body terms only, so that `rnea` means what it means in every other
//! library: `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)`. Friction, joint flexibility and rotor inertia
//! are added by the plants ([`crate::plant`]) and by [`crate::friction_torque`].

use nalgebra::{DMatrix, Vector3};

use crate::chain::Chain;
use crate::error::Result;
use crate::spatial::{ArtInertia, Force, Motion};
use crate::workspace::{joint_motion, update_world, Workspace};

/// Checks the lengths of a state triple and of the output.
fn check(
    chain: &Chain,
    ws: &Workspace,
    a: &[f64],
    b: &[f64],
    c: &[f64],
    out: &[f64],
) -> Result<()> {
    chain.check_len("q", a)?;
    chain.check_len("qd", b)?;
    chain.check_len("qdd / tau", c)?;
    chain.check_len("output", out)?;
    check_workspace(chain, ws)
}

/// The workspace was sized for this chain.
fn check_workspace(chain: &Chain, ws: &Workspace) -> Result<()> {
    if ws.dof != chain.dof() {
        return Err(crate::RobotError::Dimension {
            what: "workspace",
            expected: chain.dof(),
            got: ws.dof,
        });
    }
    Ok(())
}

/// Recursive Newton–Euler inverse dynamics: `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)`.
///
/// `gravity` is the gravitational acceleration in base coordinates (e.g. `[0, 0, -9.81]`).
///
/// # Errors
/// A [`crate::RobotError::Dimension`] if a slice does not have the chain's DOF.
pub fn rnea(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    gravity: &Vector3<f64>,
    tau: &mut [f64],
) -> Result<()> {
    check(chain, ws, q, qd, qdd, tau)?;
    match chain.fast() {
        // The chain specialised at load time (serial, rotational joints): same torques.
        Some(plan) if ws.fast.len() == plan.scratch_len() => {
            plan.rnea(&mut ws.fast, q, qd, qdd, gravity, tau)
        }
        _ => rnea_unchecked(chain, ws, q, Some(qd), Some(qdd), gravity, tau),
    }
    Ok(())
}

/// [`rnea`] of many states in one call: row `r` of `q`, `qd`, `qdd` (each `N × n`, row-major,
/// `n` the chain's DOF) gives row `r` of `tau`.
///
/// A chain with generated code ([`crate::codegen`]; every built-in arm) runs its four-lane
/// RNEA, four rows a call; a chain specialised at load time (serial, rotational joints)
/// otherwise evaluates four rows at once in its kernel, one per SIMD lane (AVX2 + FMA when the
/// processor has them, chosen at run time); every row equals, bit for bit, what [`rnea`] gives
/// for it alone. Other chains run [`rnea`] row by row. Allocation-free; `N = 0` is allowed.
///
/// ```
/// use neuromotor_robot::{models, rnea, rnea_batch, Workspace};
/// let arm = models::by_name("seven-dof").unwrap();
/// let mut ws = Workspace::new(&arm.chain);
/// let rows = 5;
/// let q: Vec<f64> = (0..rows * 7).map(|i| (i as f64 * 0.37).sin()).collect();
/// let (qd, qdd) = (vec![0.5; rows * 7], vec![-1.0; rows * 7]);
/// let mut tau = vec![0.0; rows * 7];
/// rnea_batch(&arm.chain, &mut ws, &q, &qd, &qdd, &arm.gravity, &mut tau).unwrap();
/// let mut one = [0.0; 7];
/// rnea(&arm.chain, &mut ws, &q[14..21], &qd[14..21], &qdd[14..21], &arm.gravity, &mut one)
///     .unwrap();
/// assert_eq!(&tau[14..21], &one);
/// ```
///
/// # Errors
/// A [`crate::RobotError::Dimension`] if a slice's length is not a multiple of the DOF, the
/// four lengths differ, or the workspace is another chain's.
pub fn rnea_batch(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    gravity: &Vector3<f64>,
    tau: &mut [f64],
) -> Result<()> {
    check_workspace(chain, ws)?;
    let n = chain.dof();
    if n == 0 || q.len() % n != 0 {
        return Err(crate::RobotError::Dimension {
            what: "q (rows × dof)",
            expected: n * q.len().div_ceil(n.max(1)),
            got: q.len(),
        });
    }
    for (what, len) in [("qd (rows × dof)", qd.len()), ("qdd (rows × dof)", qdd.len())]
        .into_iter()
        .chain([("tau (rows × dof)", tau.len())])
    {
        if len != q.len() {
            return Err(crate::RobotError::Dimension { what, expected: q.len(), got: len });
        }
    }
    match chain.fast() {
        Some(plan) if ws.fast4.len() == plan.batch_scratch_len() => {
            plan.rnea_batch(&mut ws.fast4, q, qd, qdd, gravity, tau)
        }
        _ => {
            for r in 0..q.len() / n {
                let s = r * n..(r + 1) * n;
                rnea(
                    chain,
                    ws,
                    &q[s.clone()],
                    &qd[s.clone()],
                    &qdd[s.clone()],
                    gravity,
                    &mut tau[s],
                )?;
            }
        }
    }
    Ok(())
}

/// The general RNEA (any tree, any joint type), whatever specialisation the chain has: what
/// the specialised path is tested against.
///
/// # Errors
/// As [`rnea`].
pub fn rnea_general(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    gravity: &Vector3<f64>,
    tau: &mut [f64],
) -> Result<()> {
    check(chain, ws, q, qd, qdd, tau)?;
    rnea_unchecked(chain, ws, q, Some(qd), Some(qdd), gravity, tau);
    Ok(())
}

/// RNEA without length checks; `qdd = None` means zero acceleration.
pub(crate) fn rnea_unchecked(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    gravity: &Vector3<f64>,
    tau: &mut [f64],
) {
    let n = chain.dof();
    let base_acc = Motion { ang: Vector3::zeros(), lin: -gravity };
    // On a serial chain the parent's velocity and acceleration are the previous iteration's,
    // carried in registers (reading them back from the workspace cost 15–25 % on 7 DOF).
    let serial = chain.is_serial();
    let (mut v_p, mut a_p) = (Motion::ZERO, base_acc);
    for i in 0..n {
        if !serial {
            (v_p, a_p) = match chain.parent(i) {
                Some(p) => (ws.vel[p], ws.acc[p]),
                None => (Motion::ZERO, base_acc),
            };
        }
        let x = chain.joint_xform(i, q[i]);
        let s = joint_motion(chain, i);
        let vj = s.scaled(qd.map_or(0.0, |qd| qd[i]));
        let v = x.apply_motion(&v_p).add(&vj);
        let mut a = x.apply_motion(&a_p).add(&v.cross_motion(&vj));
        if let Some(qdd) = qdd {
            a = a.add(&s.scaled(qdd[i]));
        }
        let inertia = chain.rigid_inertia(i);
        let f = inertia.mul_motion(&a).add(&v.cross_force(&inertia.mul_motion(&v)));
        ws.xf[i] = x;
        ws.vel[i] = v;
        ws.acc[i] = a;
        ws.force[i] = f;
        (v_p, a_p) = (v, a);
    }
    for i in (0..n).rev() {
        let s = joint_motion(chain, i);
        tau[i] = s.dot_force(&ws.force[i]);
        if let Some(p) = chain.parent(i) {
            let fp = ws.xf[i].apply_force_inv(&ws.force[i]);
            ws.force[p] = ws.force[p].add(&fp);
        }
    }
}

/// Gravity torques `g(q)`.
pub fn gravity_torque(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    gravity: &Vector3<f64>,
    tau: &mut [f64],
) -> Result<()> {
    check(chain, ws, q, q, q, tau)?;
    rnea_unchecked(chain, ws, q, None, None, gravity, tau);
    Ok(())
}

/// Bias forces ("non-linear effects") `C(q, q̇) q̇ + g(q)`.
pub fn bias_forces(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    gravity: &Vector3<f64>,
    tau: &mut [f64],
) -> Result<()> {
    check(chain, ws, q, qd, qd, tau)?;
    rnea_unchecked(chain, ws, q, Some(qd), None, gravity, tau);
    Ok(())
}

/// The lengths of the mass-matrix functions: `q`, the workspace and an `n × n` output.
fn check_mass(chain: &Chain, ws: &Workspace, q: &[f64], m: &DMatrix<f64>) -> Result<()> {
    chain.check_len("q", q)?;
    check_workspace(chain, ws)?;
    let n = chain.dof();
    if m.nrows() != n || m.ncols() != n {
        return Err(crate::RobotError::Dimension {
            what: "mass matrix rows",
            expected: n,
            got: m.nrows(),
        });
    }
    Ok(())
}

/// Composite-rigid-body algorithm: the joint-space mass matrix `M(q)` into `m` (n × n,
/// symmetric, both triangles filled).
pub fn mass_matrix(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    m: &mut DMatrix<f64>,
) -> Result<()> {
    check_mass(chain, ws, q, m)?;
    let n = chain.dof();
    match chain.fast() {
        // The chain specialised at load time: the same matrix to rounding.
        Some(plan) if ws.fast_crba.len() == n => plan.crba(&mut ws.fast_crba, q, m.as_mut_slice()),
        _ => mass_matrix_unchecked(chain, ws, q, m),
    }
    Ok(())
}

/// The general CRBA (any tree, any joint type), whatever specialisation the chain has: what
/// the specialised path is tested against.
///
/// # Errors
/// As [`mass_matrix`].
pub fn mass_matrix_general(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    m: &mut DMatrix<f64>,
) -> Result<()> {
    check_mass(chain, ws, q, m)?;
    mass_matrix_unchecked(chain, ws, q, m);
    Ok(())
}

pub(crate) fn mass_matrix_unchecked(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    m: &mut DMatrix<f64>,
) {
    // Featherstone's CRBA in link coordinates. (A world-frame variant, as in Pinocchio, measured
    // no faster on 7 DOF and slower on 2–3 DOF.)
    let n = chain.dof();
    for i in 0..n {
        ws.xf[i] = chain.joint_xform(i, q[i]);
        ws.composite[i] = *chain.rigid_inertia(i);
    }
    // Column-major storage: entry (r, c) at r + c n. Both triangles are filled. On a tree
    // only the entries of a joint and its ancestors are non-zero (the branch sparsity): the
    // inner loop walks the ancestors only.
    let data = m.as_mut_slice();
    if !chain.is_serial() {
        data.fill(0.0);
    }
    for i in (0..n).rev() {
        if let Some(p) = chain.parent(i) {
            let c = ws.composite[i].in_parent(&ws.xf[i]);
            ws.composite[p] = ws.composite[p].add(&c);
        }
        let si = joint_motion(chain, i);
        let mut f = ws.composite[i].mul_motion(&si);
        data[i + i * n] = si.dot_force(&f);
        let mut k = i;
        while let Some(j) = chain.parent(k) {
            f = ws.xf[k].apply_force_inv(&f);
            let v = joint_motion(chain, j).dot_force(&f);
            data[i + j * n] = v;
            data[j + i * n] = v;
            k = j;
        }
    }
}

/// Articulated-body algorithm: forward dynamics `q̈ = M⁻¹ (τ − C q̇ − g)`.
pub fn aba(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    gravity: &Vector3<f64>,
    qdd: &mut [f64],
) -> Result<()> {
    check(chain, ws, q, qd, tau, qdd)?;
    aba_unchecked(chain, ws, q, qd, tau, gravity, None, qdd);
    Ok(())
}

/// ABA with an optional per-joint armature (reflected rotor inertia) added to the joint's
/// own inertia.
#[expect(clippy::too_many_arguments, reason = "the public `aba`'s arguments plus the armature")]
pub(crate) fn aba_unchecked(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    gravity: &Vector3<f64>,
    armature: Option<&[f64]>,
    qdd: &mut [f64],
) {
    if let Some(plan) = chain.fast() {
        if ws.fast_aba.len() == chain.dof() {
            plan.aba(&mut ws.fast_aba, q, qd, tau, gravity, armature, qdd);
            return;
        }
    }
    aba_general_unchecked(chain, ws, q, qd, tau, gravity, armature, qdd)
}

/// The general ABA (any tree, any joint type).
#[expect(clippy::too_many_arguments, reason = "the public `aba`'s arguments plus the armature")]
pub(crate) fn aba_general_unchecked(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    gravity: &Vector3<f64>,
    armature: Option<&[f64]>,
    qdd: &mut [f64],
) {
    let n = chain.dof();
    for i in 0..n {
        let v_p = chain.parent(i).map_or(Motion::ZERO, |p| ws.vel[p]);
        let x = chain.joint_xform(i, q[i]);
        let s = joint_motion(chain, i);
        let vj = s.scaled(qd[i]);
        let v = x.apply_motion(&v_p).add(&vj);
        ws.xf[i] = x;
        ws.vel[i] = v;
        ws.c[i] = v.cross_motion(&vj);
        let inertia = chain.rigid_inertia(i);
        ws.art[i] = ArtInertia::from_rigid(inertia);
        ws.bias[i] = v.cross_force(&inertia.mul_motion(&v));
    }
    for i in (0..n).rev() {
        let s = joint_motion(chain, i);
        let u_vec = ws.art[i].mul_motion(&s);
        let d = s.dot_force(&u_vec) + armature.map_or(0.0, |a| a[i]);
        let u = tau[i] - s.dot_force(&ws.bias[i]);
        ws.u_vec[i] = u_vec;
        ws.d[i] = d;
        ws.u[i] = u;
        if let Some(p) = chain.parent(i) {
            let ia = ws.art[i].sub_outer(&u_vec, d);
            let ic = ia.mul_motion(&ws.c[i]);
            let k = u / d;
            let pa = Force {
                ang: ws.bias[i].ang + ic.ang + u_vec.ang * k,
                lin: ws.bias[i].lin + ic.lin + u_vec.lin * k,
            };
            let x = ws.xf[i];
            let ip = ia.in_parent(&x);
            ws.art[p].add_assign(&ip);
            let fp = x.apply_force_inv(&pa);
            ws.bias[p] = ws.bias[p].add(&fp);
        }
    }
    let base_acc = Motion { ang: Vector3::zeros(), lin: -gravity };
    for i in 0..n {
        let a_p = chain.parent(i).map_or(base_acc, |p| ws.acc[p]);
        let s = joint_motion(chain, i);
        let a = ws.xf[i].apply_motion(&a_p).add(&ws.c[i]);
        qdd[i] = (ws.u[i] - a.dot_force(&ws.u_vec[i])) / ws.d[i];
        ws.acc[i] = a.add(&s.scaled(qdd[i]));
    }
}

/// The general ABA, whatever specialisation the chain has: what the specialised path is
/// tested against.
///
/// # Errors
/// As [`aba`].
pub fn aba_general(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    gravity: &Vector3<f64>,
    qdd: &mut [f64],
) -> Result<()> {
    check(chain, ws, q, qd, tau, qdd)?;
    aba_general_unchecked(chain, ws, q, qd, tau, gravity, None, qdd);
    Ok(())
}

/// Kinetic energy `½ q̇ᵀ M(q) q̇` of the rigid bodies (J).
pub fn kinetic_energy(chain: &Chain, ws: &mut Workspace, q: &[f64], qd: &[f64]) -> Result<f64> {
    chain.check_len("q", q)?;
    chain.check_len("qd", qd)?;
    check_workspace(chain, ws)?;
    let mut e = 0.0;
    for i in 0..chain.dof() {
        let v_p = chain.parent(i).map_or(Motion::ZERO, |p| ws.vel[p]);
        let x = chain.joint_xform(i, q[i]);
        let v = x.apply_motion(&v_p).add(&joint_motion(chain, i).scaled(qd[i]));
        e += 0.5 * v.dot_force(&chain.rigid_inertia(i).mul_motion(&v));
        ws.vel[i] = v;
    }
    Ok(e)
}

/// Gravitational potential energy `−Σ mᵢ g·cᵢ` (J), zero with every centre of mass at the
/// base origin's height.
pub fn potential_energy(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    gravity: &Vector3<f64>,
) -> Result<f64> {
    chain.check_len("q", q)?;
    check_workspace(chain, ws)?;
    update_world(chain, ws, q);
    let mut e = 0.0;
    for i in 0..chain.dof() {
        let w = &ws.world[i];
        let l = &chain.links()[i];
        let c = w.pos + w.rot * l.com;
        e -= l.mass * gravity.dot(&c);
    }
    Ok(e)
}
