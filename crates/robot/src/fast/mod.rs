//! Dynamics specialised at load time: the RNEA, CRBA and ABA of a serial chain of rotational
//! joints re-expressed so that every joint turns about its own frame's z axis, with the fixed
//! part of each joint transform classified once (a signed permutation — what URDF's
//! right-angle `rpy` gives — or a general rotation), all on plain `[f64; 3]` arithmetic.
//!
//! With the axis on z, the motion subspace is `e_z`: `S q̇` adds to one component, the
//! velocity-product `v × S q̇` is two multiplies per half, `τ = f.n_z`, `M_ij = F.n_z`, and
//! the joint rotation is a plane rotation of two components. A permutation origin costs a
//! gather and a sign. The RNEA kernel is generic over [`Lane`]: one state in `f64`, or four
//! states side by side in [`F4`] for the batched call (bit-identical per row). Trees (a
//! gripper's fingers on an arm) and prismatic joints run the same frames through the kernels
//! of [`tree`], each body reading its parent's motion and adding its force into its
//! parent's; the general [`crate::rnea`], [`crate::mass_matrix_general`] and ABA serve
//! anything else (joints in an order whose subtrees are not contiguous); all agree to
//! rounding (tested to 1e-12 relative).

mod tree;

pub(crate) use tree::Composite;

use crate::codegen::code::{Generated, MAX_DOF};
use crate::lanes::{Field, Lane, F4};
use crate::spatial::{RigidInertia, Xform};
use nalgebra::{Matrix3, Vector3};

type V3 = [f64; 3];

#[inline(always)]
fn cross<L: Lane>(a: &[L; 3], b: &[L; 3]) -> [L; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

#[inline(always)]
fn add<L: Lane>(a: &[L; 3], b: &[L; 3]) -> [L; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// A constant vector in every lane.
#[inline(always)]
fn splat3<L: Lane>(x: &V3) -> [L; 3] {
    [L::splat(x[0]), L::splat(x[1]), L::splat(x[2])]
}

/// The fixed rotation of a joint's origin (parent frame ← joint frame with the axis on z).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Origin {
    /// `R e_k = sign_k e_{perm_k}`: columns are signed unit vectors. `inv` and `inv_sign` are
    /// the same map read by rows (`R x = (inv_sign_i x_{inv_i})_i`), so that both products
    /// are gathers: scattered stores into a vector that is read back whole stall the
    /// processor's store forwarding (measured: a fifth of the CRBA's time).
    ///
    /// The permutations are held as indices into [`PERMS`] so that each product runs with
    /// its indices constant (a gather in registers, not through memory).
    Perm {
        /// `PERMS[perm]`: where each column's unit vector lies.
        perm: u8,
        /// ±1 per column (applied by [`Lane::flip`]).
        sign: [f64; 3],
        /// `PERMS[inv]`: the inverse permutation.
        inv: u8,
        inv_sign: [f64; 3],
        sim: [[f64; 3]; 3],
    },
    /// A general rotation, row-major.
    General([[f64; 3]; 3]),
}

/// The six permutations of three axes.
const PERMS: [[usize; 3]; 6] = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];

/// Evaluates `$body` with `$p` the constant permutation `PERMS[$k]`.
macro_rules! with_perm {
    ($k:expr, $p:ident => $body:expr) => {
        match $k {
            0 => {
                const $p: [usize; 3] = PERMS[0];
                $body
            }
            1 => {
                const $p: [usize; 3] = PERMS[1];
                $body
            }
            2 => {
                const $p: [usize; 3] = PERMS[2];
                $body
            }
            3 => {
                const $p: [usize; 3] = PERMS[3];
                $body
            }
            4 => {
                const $p: [usize; 3] = PERMS[4];
                $body
            }
            _ => {
                const $p: [usize; 3] = PERMS[5];
                $body
            }
        }
    };
}

impl Origin {
    /// `Rᵀ x` (parent → joint frame).
    #[inline(always)]
    fn tr_mul<L: Lane>(&self, x: &[L; 3]) -> [L; 3] {
        let k = L::splat;
        match self {
            Origin::Perm { perm, sign, .. } => with_perm!(*perm, P => [
                x[P[0]].flip(sign[0]),
                x[P[1]].flip(sign[1]),
                x[P[2]].flip(sign[2]),
            ]),
            Origin::General(r) => [
                k(r[0][0]) * x[0] + k(r[1][0]) * x[1] + k(r[2][0]) * x[2],
                k(r[0][1]) * x[0] + k(r[1][1]) * x[1] + k(r[2][1]) * x[2],
                k(r[0][2]) * x[0] + k(r[1][2]) * x[1] + k(r[2][2]) * x[2],
            ],
        }
    }

    /// `R x` (joint → parent frame).
    #[inline(always)]
    fn mul<L: Lane>(&self, x: &[L; 3]) -> [L; 3] {
        let k = L::splat;
        match self {
            Origin::Perm { inv, inv_sign, .. } => with_perm!(*inv, P => [
                x[P[0]].flip(inv_sign[0]),
                x[P[1]].flip(inv_sign[1]),
                x[P[2]].flip(inv_sign[2]),
            ]),
            Origin::General(r) => [
                k(r[0][0]) * x[0] + k(r[0][1]) * x[1] + k(r[0][2]) * x[2],
                k(r[1][0]) * x[0] + k(r[1][1]) * x[1] + k(r[1][2]) * x[2],
                k(r[2][0]) * x[0] + k(r[2][1]) * x[1] + k(r[2][2]) * x[2],
            ],
        }
    }
}

/// One body of the specialised chain, in its z-axis frame.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Body {
    origin: Origin,
    /// Joint origin in the parent's (z-axis) frame.
    pos: V3,
    mass: f64,
    /// First moment `m c`.
    h: V3,
    /// Rotational inertia about the frame origin: xx, yy, zz, xy, xz, yz.
    i: [f64; 6],
    /// The parent body, `None` at the base.
    parent: Option<usize>,
    /// A prismatic joint: it slides along its z axis (its "sine" slot holds the displacement).
    prismatic: bool,
}

impl Body {
    /// The force `f = I a + v ×* (I v)` that moves the body at velocity `(w, v)` and
    /// acceleration `(dw, dv)`, in its frame: moment, then linear part.
    #[inline(always)]
    fn force<L: Lane>(&self, w: &[L; 3], v: &[L; 3], dw: &[L; 3], dv: &[L; 3]) -> ([L; 3], [L; 3]) {
        let i = self.i.map(L::splat);
        let (h, mass) = (splat3(&self.h), L::splat(self.mass));
        let imul = |ang: &[L; 3], lin: &[L; 3]| -> ([L; 3], [L; 3]) {
            let hl = cross(&h, lin);
            let hw = cross(&h, ang);
            (
                [
                    i[0] * ang[0] + i[3] * ang[1] + i[4] * ang[2] + hl[0],
                    i[3] * ang[0] + i[1] * ang[1] + i[5] * ang[2] + hl[1],
                    i[4] * ang[0] + i[5] * ang[1] + i[2] * ang[2] + hl[2],
                ],
                [mass * lin[0] - hw[0], mass * lin[1] - hw[1], mass * lin[2] - hw[2]],
            )
        };
        let (fa, fl) = imul(dw, dv);
        let (ga, gl) = imul(w, v);
        let na = add(&add(&fa, &cross(w, &ga)), &cross(v, &gl));
        let nl = add(&fl, &cross(w, &gl));
        (na, nl)
    }
}

/// A serial chain of rotational joints, specialised for inverse dynamics (module docs).
#[derive(Debug, Clone)]
pub(crate) struct RneaPlan {
    bodies: Vec<Body>,
    /// A tree or a chain with a prismatic joint: the kernels of [`tree`] run.
    tree: bool,
    /// One past the last body of each body's subtree (the subtree of `k` is `k..end[k]`).
    end: Vec<usize>,
    /// Straight-line code generated from these bodies ([`crate::codegen`]), when there is some.
    generated: Option<&'static Generated>,
}

impl PartialEq for RneaPlan {
    /// The same bodies (generated code for them changes no number).
    fn eq(&self, o: &RneaPlan) -> bool {
        self.bodies == o.bodies
    }
}

/// Whether two lists of numbers are equal to the bit.
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// A rotation taking `e_z` to the unit vector `a`.
fn to_axis(a: &Vector3<f64>) -> Matrix3<f64> {
    let z = Vector3::z();
    if (a - z).norm() < 1e-15 {
        return Matrix3::identity();
    }
    if (a + z).norm() < 1e-15 {
        return Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
    }
    // Columns x', y', a: an orthonormal frame whose third axis is `a`.
    let helper = if a.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let x = helper.cross(a).normalize();
    let y = a.cross(&x);
    Matrix3::from_columns(&[x, y, *a])
}

/// Rounds entries within 1e-15 of 0 or ±1 (what cos(π/2) leaves) and recognises a signed
/// permutation.
fn classify(r: &Matrix3<f64>) -> Origin {
    let mut perm = [0usize; 3];
    let mut sign = [0.0; 3];
    let mut is_perm = true;
    for k in 0..3 {
        let col = r.column(k);
        let mut hits = 0;
        for row in 0..3 {
            let v = col[row];
            if (v.abs() - 1.0).abs() < 1e-15 {
                perm[k] = row;
                sign[k] = v.signum();
                hits += 1;
            } else if v.abs() > 1e-15 {
                is_perm = false;
            }
        }
        is_perm &= hits == 1;
    }
    if is_perm && perm[0] != perm[1] && perm[1] != perm[2] && perm[0] != perm[2] {
        let (mut inv, mut inv_sign) = ([0; 3], [0.0; 3]);
        for k in 0..3 {
            inv[perm[k]] = k;
            inv_sign[perm[k]] = sign[k];
        }
        let sim = inv_sign.map(|a| inv_sign.map(|b| a * b));
        let kind = |p: [usize; 3]| PERMS.iter().position(|&q| q == p).expect("a permutation") as u8;
        Origin::Perm { perm: kind(perm), sign, inv: kind(inv), inv_sign, sim }
    } else {
        let mut m = [[0.0; 3]; 3];
        for a in 0..3 {
            for b in 0..3 {
                m[a][b] = r[(a, b)];
            }
        }
        Origin::General(m)
    }
}

/// One past each body's last descendant, or `None` unless every parent precedes its children
/// and each subtree is one run of the joint order (what depth-first order gives).
fn subtree_ends(joints: &[JointData<'_>]) -> Option<Vec<usize>> {
    let n = joints.len();
    let mut end: Vec<usize> = (1..=n).collect();
    let mut size = vec![1usize; n];
    for k in (0..n).rev() {
        if let Some(p) = joints[k].parent {
            if p >= k {
                return None;
            }
            end[p] = end[p].max(end[k]);
            size[p] += size[k];
        }
    }
    (0..n).all(|k| end[k] - k == size[k]).then_some(end)
}

/// What the plan needs of one joint and its body (the chain builds these; this module does
/// not know the chain).
#[derive(Debug, Clone, Copy)]
pub(crate) struct JointData<'a> {
    /// Revolute or continuous.
    pub(crate) rotational: bool,
    /// The unit axis in the joint frame.
    pub(crate) axis: Vector3<f64>,
    /// Parent link → joint frame at q = 0.
    pub(crate) origin: &'a Xform,
    /// The body's spatial inertia in its own frame.
    pub(crate) inertia: &'a RigidInertia,
    /// The parent joint, `None` at the base.
    pub(crate) parent: Option<usize>,
}

impl RneaPlan {
    /// The plan of a chain or tree, or `None` when a subtree's joints are not contiguous in
    /// the joint order (every parent before its children, each subtree one run).
    pub(crate) fn compile(joints: &[JointData<'_>]) -> Option<RneaPlan> {
        let n = joints.len();
        let end = subtree_ends(joints)?;
        let serial = joints.iter().enumerate().all(|(i, j)| j.parent == i.checked_sub(1));
        let tree = !serial || joints.iter().any(|j| !j.rotational);
        // A_i: joint i's frame → its z-axis frame rotation (the frame with S = e_z).
        let a: Vec<Matrix3<f64>> = joints.iter().map(|j| to_axis(&j.axis)).collect();
        let mut bodies = Vec::with_capacity(n);
        for i in 0..n {
            let o = joints[i].origin;
            // In the parent's z-axis frame: parent A_{λ(i)}ᵀ applies to the origin.
            let pa = joints[i].parent.map_or(Matrix3::identity(), |p| a[p]);
            let rot = pa.transpose() * o.rot * a[i];
            let pos = pa.transpose() * o.pos;
            let ri = joints[i].inertia;
            let h = a[i].transpose() * ri.h;
            let inertia = a[i].transpose() * ri.inertia * a[i];
            bodies.push(Body {
                origin: classify(&rot),
                pos: [pos.x, pos.y, pos.z],
                mass: ri.mass,
                h: [h.x, h.y, h.z],
                i: [
                    inertia[(0, 0)],
                    inertia[(1, 1)],
                    inertia[(2, 2)],
                    inertia[(0, 1)],
                    inertia[(0, 2)],
                    inertia[(1, 2)],
                ],
                parent: joints[i].parent,
                prismatic: !joints[i].rotational,
            });
        }
        let mut plan = RneaPlan { bodies, tree, end, generated: None };
        let c = plan.constants();
        plan.generated = crate::generated::BUILT_IN.iter().copied().find(|g| same_bits(&c, g.plan));
        Some(plan)
    }

    /// Uses `g` for this plan's RNEA, CRBA and ABA; false (and nothing changed) unless `g` was
    /// generated from these bodies.
    pub(crate) fn attach(&mut self, g: &'static Generated) -> bool {
        let ok = self.matches(g) && self.bodies.len() <= MAX_DOF;
        if ok {
            self.generated = Some(g);
        }
        ok
    }

    /// Drops the generated code: the kernels run.
    pub(crate) fn detach(&mut self) {
        self.generated = None;
    }

    /// Whether `g` was generated from these bodies' constants (to the bit).
    pub(crate) fn matches(&self, g: &Generated) -> bool {
        same_bits(&self.constants(), g.plan)
    }

    /// The generated code this plan runs, if any.
    pub(crate) fn generated(&self) -> Option<&'static Generated> {
        self.generated
    }

    /// Every constant of the bodies, in order (what generated code is checked against).
    pub(crate) fn constants(&self) -> Vec<f64> {
        let mut c = Vec::new();
        for b in &self.bodies {
            match b.origin {
                Origin::Perm { perm, sign, inv, inv_sign, .. } => {
                    c.extend([0.0, f64::from(perm), f64::from(inv)]);
                    c.extend(sign);
                    c.extend(inv_sign);
                }
                Origin::General(r) => {
                    c.push(1.0);
                    c.extend(r.iter().flatten());
                }
            }
            c.extend(b.pos);
            c.push(b.mass);
            c.extend(b.h);
            c.extend(b.i);
        }
        // A tree's shape (a serial chain of revolute joints has none, so that its constants
        // are what they were before trees were specialised).
        if self.tree {
            for b in &self.bodies {
                c.push(b.parent.map_or(-1.0, |p| p as f64));
                c.push(f64::from(u8::from(b.prismatic)));
            }
        }
        c
    }

    /// Whether the kernels of [`tree`] run (a tree, or a prismatic joint).
    pub(crate) fn is_tree(&self) -> bool {
        self.tree
    }

    /// The sines and cosines of `q` into `sc` (interleaved), a prismatic joint's pair holding
    /// its displacement and 1.
    #[inline(always)]
    pub(crate) fn angles(&self, q: &[f64], sc: &mut [f64]) {
        crate::sincos::sincos_into(q, sc);
        if self.tree {
            for (k, b) in self.bodies.iter().enumerate() {
                if b.prismatic {
                    (sc[2 * k], sc[2 * k + 1]) = (q[k], 1.0);
                }
            }
        }
    }

    /// `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)`; `scratch` holds 6 numbers and a sine–cosine pair per
    /// joint (sized by [`RneaPlan::scratch_len`]). Lengths are the caller's to check.
    pub(crate) fn rnea(
        &self,
        scratch: &mut [f64],
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        gravity: &Vector3<f64>,
        tau: &mut [f64],
    ) {
        let n = self.bodies.len();
        let (sc, forces) = scratch.split_at_mut(2 * n);
        self.angles(q, sc);
        let g = [gravity.x, gravity.y, gravity.z];
        match self.generated {
            Some(gen) => (gen.rnea)(sc, qd, qdd, &g, tau),
            None if self.tree => self.kernel_tree(forces, sc, qd, qdd, g, tau),
            None => self.kernel(forces, sc, qd, qdd, g, tau),
        }
    }

    /// The scratch length [`RneaPlan::rnea`] needs.
    pub(crate) fn scratch_len(&self) -> usize {
        2 * self.bodies.len() + self.forces_len()
    }

    /// The length of the RNEA kernels' `forces`: six numbers a body, and on a tree twelve
    /// more (each body's velocity and acceleration, read by its children).
    pub(crate) fn forces_len(&self) -> usize {
        if self.tree {
            18 * self.bodies.len()
        } else {
            6 * self.bodies.len()
        }
    }

    /// [`RneaPlan::rnea`] of many states: row `r` of `q`, `qd`, `qdd` (each `rows × n`,
    /// row-major) gives row `r` of `tau`, four rows at a time across SIMD lanes: through the
    /// generated four-lane RNEA when the plan has generated code, else the kernel (AVX2 + FMA
    /// when the processor has them, chosen at run time). Each row equals, bit for bit, what
    /// [`RneaPlan::rnea`] gives for it alone. `scratch` is sized by
    /// [`RneaPlan::batch_scratch_len`]; lengths are the caller's to check.
    pub(crate) fn rnea_batch(
        &self,
        scratch: &mut [F4],
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        gravity: &Vector3<f64>,
        tau: &mut [f64],
    ) {
        if let Some(gen) = self.generated {
            return self.rnea_batch_generated(gen, scratch, q, qd, qdd, gravity, tau);
        }
        #[cfg(target_arch = "x86_64")]
        if crate::lanes::avx2() {
            // SAFETY: AVX2 and FMA were detected.
            return unsafe { self.rnea_batch_avx2(scratch, q, qd, qdd, gravity, tau) };
        }
        self.rnea_batch_lanes(scratch, q, qd, qdd, gravity, tau);
    }

    /// [`RneaPlan::rnea_batch`] on generated code: four rows a call of its four-lane RNEA
    /// (the last group repeating its last row in the unused lanes), each lane the numbers of
    /// the single call.
    #[expect(
        clippy::too_many_arguments,
        reason = "the batched call's arguments (states, gravity, outputs) plus the generated code and its scratch"
    )]
    fn rnea_batch_generated(
        &self,
        gen: &Generated,
        scratch: &mut [F4],
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        gravity: &Vector3<f64>,
        tau: &mut [f64],
    ) {
        let (n, g) = (self.bodies.len(), [gravity.x, gravity.y, gravity.z]);
        let mut x = Groups::new(n, scratch);
        for r0 in (0..q.len() / n).step_by(4) {
            let m = x.gather(r0, q, qd, qdd);
            self.prismatic_lanes(&mut x);
            (gen.rnea4)(lanes(x.sc), lanes(x.qd), lanes(x.qdd), &g, lanes_mut(x.tau));
            x.scatter(r0, m, tau);
        }
    }

    /// The length of [`RneaPlan::rnea_batch`]'s scratch.
    pub(crate) fn batch_scratch_len(&self) -> usize {
        6 * self.bodies.len() + self.forces_len()
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn rnea_batch_avx2(
        &self,
        scratch: &mut [F4],
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        gravity: &Vector3<f64>,
        tau: &mut [f64],
    ) {
        self.rnea_batch_lanes(scratch, q, qd, qdd, gravity, tau);
    }

    /// The batched pass, built for whichever target its caller is compiled for.
    #[inline(always)]
    fn rnea_batch_lanes(
        &self,
        scratch: &mut [F4],
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        gravity: &Vector3<f64>,
        tau: &mut [f64],
    ) {
        let n = self.bodies.len();
        if n == 0 {
            return;
        }
        let (forces, rest) = scratch.split_at_mut(self.forces_len());
        let g = splat3(&[gravity.x, gravity.y, gravity.z]);
        let mut x = Groups::new(n, rest);
        for r0 in (0..q.len() / n).step_by(4) {
            let m = x.gather(r0, q, qd, qdd);
            self.prismatic_lanes(&mut x);
            if self.tree {
                self.kernel_tree(forces, x.sc, x.qd, x.qdd, g, x.tau);
            } else {
                self.kernel(forces, x.sc, x.qd, x.qdd, g, x.tau);
            }
            x.scatter(r0, m, tau);
        }
    }

    /// The passes of the RNEA on one state or four: `sc` the sines and cosines (interleaved),
    /// `forces` six numbers a body.
    #[inline(always)]
    pub(crate) fn kernel<L: Lane>(
        &self,
        forces: &mut [L],
        sc: &[L],
        qd: &[L],
        qdd: &[L],
        gravity: [L; 3],
        tau: &mut [L],
    ) {
        let n = self.bodies.len();
        let z = L::splat(0.0);
        let (mut w, mut v) = ([z; 3], [z; 3]);
        let (mut dw, mut dv) = ([z; 3], [-gravity[0], -gravity[1], -gravity[2]]);
        for (k, b) in self.bodies.iter().enumerate() {
            let (s, c) = (sc[2 * k], sc[2 * k + 1]);
            // Parent → joint frame (origin), then the plane rotation Rz(q)ᵀ.
            let rz_t = |x: [L; 3]| [c * x[0] + s * x[1], c * x[1] - s * x[0], x[2]];
            let pos = splat3(&b.pos);
            let w_o = b.origin.tr_mul(&w);
            let v_o = b.origin.tr_mul(&add(&v, &cross(&w, &pos)));
            let dw_o = b.origin.tr_mul(&dw);
            let dv_o = b.origin.tr_mul(&add(&dv, &cross(&dw, &pos)));
            let (qdk, qddk) = (qd[k], qdd[k]);
            w = rz_t(w_o);
            v = rz_t(v_o);
            dw = rz_t(dw_o);
            dv = rz_t(dv_o);
            // a += v × (e_z q̇) + e_z q̈, with v before adding the joint's own rate.
            dw[0] += qdk * w[1];
            dw[1] -= qdk * w[0];
            dw[2] += qddk;
            dv[0] += qdk * v[1];
            dv[1] -= qdk * v[0];
            w[2] += qdk;
            let (na, nl) = b.force(&w, &v, &dw, &dv);
            forces[6 * k..6 * k + 3].copy_from_slice(&na);
            forces[6 * k + 3..6 * k + 6].copy_from_slice(&nl);
        }
        // Backward: τ_k = n_z; the parent gets Xᵀ f.
        let (mut ca, mut cl) = ([z; 3], [z; 3]);
        for k in (0..n).rev() {
            let b = &self.bodies[k];
            let fa = add(&[forces[6 * k], forces[6 * k + 1], forces[6 * k + 2]], &ca);
            let fl = add(&[forces[6 * k + 3], forces[6 * k + 4], forces[6 * k + 5]], &cl);
            tau[k] = fa[2];
            let (s, c) = (sc[2 * k], sc[2 * k + 1]);
            let rz = |x: [L; 3]| [c * x[0] - s * x[1], s * x[0] + c * x[1], x[2]];
            let pl = b.origin.mul(&rz(fl));
            let pa = b.origin.mul(&rz(fa));
            ca = add(&pa, &cross(&splat3(&b.pos), &pl));
            cl = pl;
        }
    }
}

type M3<L = f64> = [[L; 3]; 3];

#[inline(always)]
fn m3_add<L: Lane>(a: &M3<L>, b: &M3<L>) -> M3<L> {
    let mut o = *a;
    for i in 0..3 {
        for j in 0..3 {
            o[i][j] = a[i][j] + b[i][j];
        }
    }
    o
}

#[inline(always)]
fn m3_mul<L: Lane>(a: &M3<L>, b: &M3<L>) -> M3<L> {
    let mut o = *a;
    for i in 0..3 {
        for j in 0..3 {
            o[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    o
}

#[inline(always)]
fn m3_vec<L: Lane>(a: &M3<L>, x: &[L; 3]) -> [L; 3] {
    [
        a[0][0] * x[0] + a[0][1] * x[1] + a[0][2] * x[2],
        a[1][0] * x[0] + a[1][1] * x[1] + a[1][2] * x[2],
        a[2][0] * x[0] + a[2][1] * x[1] + a[2][2] * x[2],
    ]
}

#[inline(always)]
fn m3_tr_vec<L: Lane>(a: &M3<L>, x: &[L; 3]) -> [L; 3] {
    [
        a[0][0] * x[0] + a[1][0] * x[1] + a[2][0] * x[2],
        a[0][1] * x[0] + a[1][1] * x[1] + a[2][1] * x[2],
        a[0][2] * x[0] + a[1][2] * x[1] + a[2][2] * x[2],
    ]
}

#[inline(always)]
fn transpose<L: Lane>(a: &M3<L>) -> M3<L> {
    [[a[0][0], a[1][0], a[2][0]], [a[0][1], a[1][1], a[2][1]], [a[0][2], a[1][2], a[2][2]]]
}

#[inline(always)]
fn skew3<L: Lane>(p: &[L; 3]) -> M3<L> {
    let z = L::splat(0.0);
    [[z, -p[2], p[1]], [p[2], z, -p[0]], [-p[1], p[0], z]]
}

/// `[p]ₓ M`: [`m3_mul`]`(&skew3(p), m)` without its products by zero — the same sums in the
/// same order, so the same numbers (but for the sign of an exact zero).
#[inline(always)]
fn skew_mul<L: Lane>(p: &[L; 3], m: &M3<L>) -> M3<L> {
    let mut o = *m;
    for j in 0..3 {
        o[0][j] = -(p[2] * m[1][j]) + p[1] * m[2][j];
        o[1][j] = p[2] * m[0][j] - p[0] * m[2][j];
        o[2][j] = -(p[1] * m[0][j]) + p[0] * m[1][j];
    }
    o
}

/// `M [p]ₓ`: [`m3_mul`]`(m, &skew3(p))` without its products by zero (as [`skew_mul`]).
#[inline(always)]
fn mul_skew<L: Lane>(m: &M3<L>, p: &[L; 3]) -> M3<L> {
    let mut o = *m;
    for i in 0..3 {
        o[i][0] = m[i][1] * p[2] - m[i][2] * p[1];
        o[i][1] = -(m[i][0] * p[2]) + m[i][2] * p[0];
        o[i][2] = m[i][0] * p[1] - m[i][1] * p[0];
    }
    o
}

/// `Rz(q) M Rz(q)ᵀ`.
#[inline(always)]
fn rz_similar<L: Lane>(m: &M3<L>, s: L, c: L) -> M3<L> {
    let mut t = *m;
    for j in 0..3 {
        t[0][j] = c * m[0][j] - s * m[1][j];
        t[1][j] = s * m[0][j] + c * m[1][j];
        t[2][j] = m[2][j];
    }
    let mut o = t;
    for i in 0..3 {
        o[i][0] = c * t[i][0] - s * t[i][1];
        o[i][1] = s * t[i][0] + c * t[i][1];
        o[i][2] = t[i][2];
    }
    o
}

/// `Rz(q) M Rz(q)ᵀ` for a symmetric `M` (the upper triangle computed, mirrored).
#[inline(always)]
fn rz_similar_sym<L: Lane>(m: &M3<L>, s: L, c: L) -> M3<L> {
    let (cc, ss, cs) = (c * c, s * s, c * s);
    let two = L::splat(2.0);
    let m00 = cc * m[0][0] - two * cs * m[0][1] + ss * m[1][1];
    let m11 = ss * m[0][0] + two * cs * m[0][1] + cc * m[1][1];
    let m01 = cs * (m[0][0] - m[1][1]) + (cc - ss) * m[0][1];
    let m02 = c * m[0][2] - s * m[1][2];
    let m12 = s * m[0][2] + c * m[1][2];
    [[m00, m01, m02], [m01, m11, m12], [m02, m12, m[2][2]]]
}

impl Origin {
    /// `R M Rᵀ`.
    #[inline(always)]
    fn similar<L: Lane>(&self, m: &M3<L>) -> M3<L> {
        match self {
            Origin::Perm { inv, sim, .. } => with_perm!(*inv, P => {
                let mut o = *m;
                for a in 0..3 {
                    for b in 0..3 {
                        o[a][b] = L::splat(sim[a][b]) * m[P[a]][P[b]];
                    }
                }
                o
            }),
            Origin::General(r) => {
                let r = r.map(|row| row.map(L::splat));
                m3_mul(&m3_mul(&r, m), &transpose(&r))
            }
        }
    }

    /// `R M Rᵀ` of a symmetric `M`: on a general rotation the upper triangle of `(R M) Rᵀ`
    /// computed and mirrored (18 products for the second factor, not 27).
    #[inline(always)]
    fn similar_sym<L: Lane>(&self, m: &M3<L>) -> M3<L> {
        match self {
            Origin::Perm { .. } => self.similar(m),
            Origin::General(r) => {
                let r = r.map(|row| row.map(L::splat));
                let t = m3_mul(&r, m);
                let mut o = t;
                for i in 0..3 {
                    for j in i..3 {
                        o[i][j] = t[i][0] * r[j][0] + t[i][1] * r[j][1] + t[i][2] * r[j][2];
                        o[j][i] = o[i][j];
                    }
                }
                o
            }
        }
    }
}

/// The lane groups of the batched calls: the sines and cosines, then `q`, `q̇`, `q̈` and `τ`
/// of four rows, `n` groups each (`6 n` in all).
struct Groups<'a> {
    sc: &'a mut [F4],
    q: &'a mut [F4],
    qd: &'a mut [F4],
    qdd: &'a mut [F4],
    tau: &'a mut [F4],
}

impl<'a> Groups<'a> {
    #[inline(always)]
    fn new(n: usize, scratch: &'a mut [F4]) -> Groups<'a> {
        let (sc, rest) = scratch.split_at_mut(2 * n);
        let (q, rest) = rest.split_at_mut(n);
        let (qd, rest) = rest.split_at_mut(n);
        let (qdd, rest) = rest.split_at_mut(n);
        Groups { sc, q, qd, qdd, tau: &mut rest[..n] }
    }

    /// Rows `r0 .. r0 + 4` of `q`, `qd`, `qdd` (each `rows × n`) into the lanes — the last
    /// group repeating its last row in the unused lanes (finite, discarded) — and their sines
    /// and cosines; returns how many rows are real.
    #[inline(always)]
    fn gather(&mut self, r0: usize, q: &[f64], qd: &[f64], qdd: &[f64]) -> usize {
        let n = self.q.len();
        let m = (q.len() / n - r0).min(4);
        for k in 0..n {
            for l in 0..4 {
                let at = (r0 + l.min(m - 1)) * n + k;
                self.q[k].0[l] = q[at];
                self.qd[k].0[l] = qd[at];
                self.qdd[k].0[l] = qdd[at];
            }
        }
        crate::sincos::sincos_lanes(self.q, self.sc);
        m
    }

    /// The first `m` lanes of `τ` back to rows `r0 ..`.
    #[inline(always)]
    fn scatter(&self, r0: usize, m: usize, tau: &mut [f64]) {
        let n = self.tau.len();
        for k in 0..n {
            for l in 0..m {
                tau[(r0 + l) * n + k] = self.tau[k].0[l];
            }
        }
    }
}

impl RneaPlan {
    /// A prismatic joint's lanes of `sc`: the displacements and ones (as [`RneaPlan::angles`]).
    #[inline(always)]
    fn prismatic_lanes(&self, x: &mut Groups<'_>) {
        if self.tree {
            for (k, b) in self.bodies.iter().enumerate() {
                if b.prismatic {
                    (x.sc[2 * k], x.sc[2 * k + 1]) = (x.q[k], F4::splat(1.0));
                }
            }
        }
    }
}

/// Lane groups as the four-number arrays generated code takes.
fn lanes(x: &[F4]) -> &[[f64; 4]] {
    // SAFETY: `F4` is `repr(C)` around one `[f64; 4]` (size 32, alignment 32 ≥ 8).
    unsafe { std::slice::from_raw_parts(x.as_ptr().cast::<[f64; 4]>(), x.len()) }
}

/// [`lanes`], writable.
fn lanes_mut(x: &mut [F4]) -> &mut [[f64; 4]] {
    // SAFETY: as in `lanes`.
    unsafe { std::slice::from_raw_parts_mut(x.as_mut_ptr().cast::<[f64; 4]>(), x.len()) }
}

/// Scratch of the specialised CRBA: the joints' sines and cosines, and the columns
/// `F_c = I_c e_z` carried towards the base, four columns to a lane group (column `c` in
/// group `c / 4`, lane `c % 4`; six numbers: moment, then linear part).
#[derive(Debug, Clone, Default)]
pub(crate) struct CrbaScratch {
    sc: Vec<f64>,
    cols: Vec<[F4; 6]>,
    /// A tree's subtrees' inertias ([`tree`]).
    composite: Vec<tree::Composite>,
}

impl CrbaScratch {
    /// Sized for `n` joints.
    pub(crate) fn new(n: usize) -> CrbaScratch {
        CrbaScratch {
            sc: vec![0.0; 2 * n],
            cols: vec![[F4::default(); 6]; n.div_ceil(4)],
            composite: vec![tree::Composite::default(); n],
        }
    }

    /// The joints it was sized for.
    pub(crate) fn len(&self) -> usize {
        self.sc.len() / 2
    }
}

/// `ONE_HOT[l]`: 1 in lane `l`, 0 elsewhere (a column joins its group by one add, in registers).
const ONE_HOT: [F4; 4] = [
    F4([1.0, 0.0, 0.0, 0.0]),
    F4([0.0, 1.0, 0.0, 0.0]),
    F4([0.0, 0.0, 1.0, 0.0]),
    F4([0.0, 0.0, 0.0, 1.0]),
];

impl RneaPlan {
    /// The joint-space mass matrix by composite rigid bodies in the z-axis frames. Going from
    /// the tip to the base, body `k`'s subtree inertia is complete when `k` is reached: its
    /// column `F_k = I_c e_z` joins the columns already carried to frame `k`, row `k` is read
    /// off them all (`M_kc = M_ck = F_c.n_z`), then every carried column and the subtree's
    /// inertia (a plane rotation and the origin's similarity of a symmetric 3 × 3, then the
    /// parallel-axis shift) move to the parent's frame together — independent transforms by
    /// one matrix, not one column's chain of them. `m` is column-major `n × n`, both
    /// triangles written; `st` has one entry per joint.
    pub(crate) fn crba(&self, st: &mut CrbaScratch, q: &[f64], m: &mut [f64]) {
        if let Some(gen) = self.generated {
            self.angles(q, &mut st.sc);
            return (gen.crba)(&st.sc, m);
        }
        if self.tree {
            self.angles(q, &mut st.sc);
            #[cfg(target_arch = "x86_64")]
            if crate::lanes::avx2() {
                // SAFETY: AVX2 and FMA were detected.
                return unsafe { self.crba_tree_avx2(st, m) };
            }
            return self.crba_tree_lanes(st, m);
        }
        #[cfg(target_arch = "x86_64")]
        if crate::lanes::avx2() {
            // SAFETY: AVX2 and FMA were detected.
            return unsafe { self.crba_avx2(st, q, m) };
        }
        self.crba_impl(st, q, m);
    }

    /// [`RneaPlan::crba`] built with AVX2 (three-operand instructions, wider moves); the same
    /// operations in the same order, so the same numbers.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn crba_avx2(&self, st: &mut CrbaScratch, q: &[f64], m: &mut [f64]) {
        self.crba_impl(st, q, m);
    }

    /// [`RneaPlan::crba_tree_lanes`] built with AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn crba_tree_avx2(&self, st: &mut CrbaScratch, m: &mut [f64]) {
        self.crba_tree_lanes(st, m);
    }

    #[inline(always)]
    fn crba_impl(&self, st: &mut CrbaScratch, q: &[f64], m: &mut [f64]) {
        let n = self.bodies.len();
        let CrbaScratch { sc, cols, .. } = st;
        crate::sincos::sincos_into(q, sc);
        for g in cols.iter_mut() {
            *g = [F4::default(); 6];
        }
        // The child's subtree inertia in this body's frame, carried in registers (read back
        // from memory after scattered updates, it stalled store forwarding).
        let (mut c_mass, mut c_h, mut c_i) = (0.0, [0.0; 3], [[0.0; 3]; 3]);
        for k in (0..n).rev() {
            let b = &self.bodies[k];
            let bi = &b.i;
            let own = [[bi[0], bi[3], bi[4]], [bi[3], bi[1], bi[5]], [bi[4], bi[5], bi[2]]];
            let mass = b.mass + c_mass;
            let h = add(&b.h, &c_h);
            let i = m3_add(&own, &c_i);
            // Column k: F = I_c e_z = (I[:, 2], −h × e_z), into its lane (which held zeros).
            let (g, hot) = (k / 4, ONE_HOT[k % 4]);
            let new = [i[0][2], i[1][2], i[2][2], -h[1], h[0], 0.0];
            for (x, v) in cols[g].iter_mut().zip(new) {
                *x += hot * F4::splat(v);
            }
            // Column k of M from the diagonal down, and row k from the diagonal right (the
            // symmetric entries: no pass to mirror them afterwards).
            for c in k..n {
                let z = cols[c / 4][2].0[c % 4];
                m[c + k * n] = z;
                m[k + c * n] = z;
            }
            if k == 0 {
                continue;
            }
            // Body k's frame → its parent's: R = O Rz(q), then the origin's offset — every
            // carried column at once.
            let (s, co) = (sc[2 * k], sc[2 * k + 1]);
            let (s4, c4) = (F4::splat(s), F4::splat(co));
            let rz4 = |x: [F4; 3]| [c4 * x[0] - s4 * x[1], s4 * x[0] + c4 * x[1], x[2]];
            let pos = splat3(&b.pos);
            for grp in &mut cols[g..] {
                let fl = b.origin.mul(&rz4([grp[3], grp[4], grp[5]]));
                let fa = add(&b.origin.mul(&rz4([grp[0], grp[1], grp[2]])), &cross(&pos, &fl));
                *grp = [fa[0], fa[1], fa[2], fl[0], fl[1], fl[2]];
            }
            // The subtree's inertia into the parent's frame.
            let rz = |x: &V3| [co * x[0] - s * x[1], s * x[0] + co * x[1], x[2]];
            let i_r = b.origin.similar_sym(&rz_similar_sym(&i, s, co));
            let h_r = b.origin.mul(&rz(&h));
            let p = b.pos;
            // I − [h]ₓ[p]ₓ − [p]ₓ[h + m p]ₓ = I − (p hᵀ + h pᵀ + m p pᵀ) + (2 h·p + m p·p) 1.
            let d = 2.0 * (h_r[0] * p[0] + h_r[1] * p[1] + h_r[2] * p[2])
                + mass * (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
            for a in 0..3 {
                for c in a..3 {
                    let t = p[a] * h_r[c] + h_r[a] * p[c] + mass * p[a] * p[c];
                    c_i[a][c] = i_r[a][c] - t + if a == c { d } else { 0.0 };
                    c_i[c][a] = c_i[a][c];
                }
            }
            c_mass = mass;
            c_h = [h_r[0] + mass * p[0], h_r[1] + mass * p[1], h_r[2] + mass * p[2]];
        }
    }
}

impl RneaPlan {
    /// [`RneaPlan::crba`] one column at a time, generic so that [`crate::codegen`] can trace
    /// it: each column goes through the operations its lane goes through there (tested
    /// equal), the lanes' scratch replaced by a vector (not for the hot path).
    pub(crate) fn crba_columns<L: Lane>(&self, sc: &[L], m: &mut [L]) {
        let n = self.bodies.len();
        let z = L::splat(0.0);
        let mut cols = vec![[z; 6]; n];
        let (mut c_mass, mut c_h, mut c_i) = (z, [z; 3], [[z; 3]; 3]);
        for k in (0..n).rev() {
            let b = &self.bodies[k];
            let bi = b.i.map(L::splat);
            let own = [[bi[0], bi[3], bi[4]], [bi[3], bi[1], bi[5]], [bi[4], bi[5], bi[2]]];
            let mass = L::splat(b.mass) + c_mass;
            let h = add(&splat3(&b.h), &c_h);
            let i = m3_add(&own, &c_i);
            // The lane held zeros; the column joins it by one product and one sum.
            cols[k] = [i[0][2], i[1][2], i[2][2], -h[1], h[0], z].map(|v| z + L::splat(1.0) * v);
            for c in k..n {
                m[c + k * n] = cols[c][2];
                m[k + c * n] = cols[c][2];
            }
            if k == 0 {
                continue;
            }
            let (s, co) = (sc[2 * k], sc[2 * k + 1]);
            let rz = |x: [L; 3]| [co * x[0] - s * x[1], s * x[0] + co * x[1], x[2]];
            let pos = splat3(&b.pos);
            for col in &mut cols[k..] {
                let fl = b.origin.mul(&rz([col[3], col[4], col[5]]));
                let fa = add(&b.origin.mul(&rz([col[0], col[1], col[2]])), &cross(&pos, &fl));
                *col = [fa[0], fa[1], fa[2], fl[0], fl[1], fl[2]];
            }
            let i_r = b.origin.similar_sym(&rz_similar_sym(&i, s, co));
            let h_r = b.origin.mul(&rz(h));
            let p = pos;
            let d = L::splat(2.0) * (h_r[0] * p[0] + h_r[1] * p[1] + h_r[2] * p[2])
                + mass * (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
            for a in 0..3 {
                for c in a..3 {
                    let t = p[a] * h_r[c] + h_r[a] * p[c] + mass * p[a] * p[c];
                    c_i[a][c] = i_r[a][c] - t + if a == c { d } else { z };
                    c_i[c][a] = c_i[a][c];
                }
            }
            c_mass = mass;
            c_h = [h_r[0] + mass * p[0], h_r[1] + mass * p[1], h_r[2] + mass * p[2]];
        }
    }
}

/// An articulated-body inertia `[[a, b], [bᵀ, c]]` on `(ω, v)`.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Art<L = f64> {
    a: M3<L>,
    b: M3<L>,
    c: M3<L>,
}

/// Per-joint scratch of the specialised ABA.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct AbaState<L = f64> {
    s: L,
    co: L,
    /// Velocity-product acceleration `v × S q̇`.
    cw: [L; 3],
    cv: [L; 3],
    art: Art<L>,
    /// Bias force.
    pa: [L; 3],
    pl: [L; 3],
    /// `U = I_A S`, `D`, `u`.
    ua: [L; 3],
    ul: [L; 3],
    d: L,
    u: L,
    /// On a tree, the body's angular and linear velocity (first pass), then acceleration
    /// (last pass), read by its children.
    w: [L; 3],
    v: [L; 3],
}

impl<L: Copy> AbaState<L> {
    /// Sets joint `k`'s sine and cosine (the traced and generated kernels take them as given).
    pub(crate) fn set_angle(&mut self, s: L, co: L) {
        (self.s, self.co) = (s, co);
    }
}

impl<L: Field> AbaState<L> {
    /// The first pass's start for body `b` moving at `(w, v)`: its rigid-body inertia as the
    /// articulated one, and its bias force `p = v ×* (I v)`.
    #[inline(always)]
    fn rigid_start(&mut self, b: &Body, w: &[L; 3], v: &[L; 3]) {
        let z = L::splat(0.0);
        let i = b.i.map(L::splat);
        let ibar = [[i[0], i[3], i[4]], [i[3], i[1], i[5]], [i[4], i[5], i[2]]];
        let (h, mass) = (splat3(&b.h), L::splat(b.mass));
        self.art = Art { a: ibar, b: skew3(&h), c: [[mass, z, z], [z, mass, z], [z, z, mass]] };
        let ga = add(&m3_vec(&ibar, w), &cross(&h, v));
        let hw = cross(&h, w);
        let gl = [mass * v[0] - hw[0], mass * v[1] - hw[1], mass * v[2] - hw[2]];
        self.pa = add(&cross(w, &ga), &cross(v, &gl));
        self.pl = cross(w, &gl);
    }

    /// [`AbaState::joint_terms`] for a prismatic joint, `S = (0, e_z)`: `U` the third columns
    /// of `b` and `c`, `D = U_z(linear) + armature`, `u = τ − p_z(linear)`.
    #[inline(always)]
    fn joint_terms_prismatic(&mut self, tau: L, armature: L) {
        let ua = [self.art.b[0][2], self.art.b[1][2], self.art.b[2][2]];
        let ul = [self.art.c[0][2], self.art.c[1][2], self.art.c[2][2]];
        let d = ul[2] + armature;
        let u = tau - self.pl[2];
        (self.ua, self.ul, self.d, self.u) = (ua, ul, d, u);
    }

    /// The joint's `U = I_A e_z` (the third column of `[[a, b], [bᵀ, c]]`), `D = U_z +
    /// armature` and `u = τ − p_z`.
    #[inline(always)]
    fn joint_terms(&mut self, tau: L, armature: L) {
        let ua = [self.art.a[0][2], self.art.a[1][2], self.art.a[2][2]];
        let ul = [self.art.b[2][0], self.art.b[2][1], self.art.b[2][2]];
        let d = ua[2] + armature;
        let u = tau - self.pa[2];
        (self.ua, self.ul, self.d, self.u) = (ua, ul, d, u);
    }
}

impl RneaPlan {
    /// Articulated-body forward dynamics on the specialised chain: `q̈ = M⁻¹ (τ − C q̇ − g)`,
    /// `armature` added to each joint's own inertia. `st` has one entry per joint.
    #[expect(
        clippy::too_many_arguments,
        reason = "the public `aba`'s arguments plus the specialised state and the armature"
    )]
    pub(crate) fn aba(
        &self,
        st: &mut [AbaState],
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        gravity: &Vector3<f64>,
        armature: Option<&[f64]>,
        qdd: &mut [f64],
    ) {
        let n = self.bodies.len();
        if let Some(gen) = self.generated {
            // At most MAX_DOF joints (checked when the code was attached).
            let mut sc = [0.0; 2 * MAX_DOF];
            const NO_ARMATURE: [f64; MAX_DOF] = [0.0; MAX_DOF];
            let sc = &mut sc[..2 * n];
            self.angles(q, sc);
            let arm = armature.unwrap_or(&NO_ARMATURE[..n]);
            return (gen.aba)(sc, qd, tau, &[gravity.x, gravity.y, gravity.z], arm, qdd);
        }
        let mut sc = [0.0; 16];
        for k0 in (0..n).step_by(8) {
            let m = (n - k0).min(8);
            crate::sincos::sincos_into(&q[k0..k0 + m], &mut sc[..2 * m]);
            for l in 0..m {
                st[k0 + l].set_angle(sc[2 * l], sc[2 * l + 1]);
            }
        }
        if self.tree {
            for (k, b) in self.bodies.iter().enumerate() {
                if b.prismatic {
                    st[k].set_angle(q[k], 1.0);
                }
            }
        }
        self.aba_kernel(st, qd, tau, &[gravity.x, gravity.y, gravity.z], armature, qdd);
    }

    /// The passes of the ABA, each joint's sine and cosine already in `st`: generic so that
    /// [`crate::codegen`] can trace it. Three passes — velocities and bias forces out from the
    /// base, articulated inertias in from the tip, accelerations out again — each its own
    /// function, inlined, in the same order of operations (so the traced code is the same).
    #[inline(always)]
    pub(crate) fn aba_kernel<L: Field>(
        &self,
        st: &mut [AbaState<L>],
        qd: &[L],
        tau: &[L],
        gravity: &[L; 3],
        armature: Option<&[L]>,
        qdd: &mut [L],
    ) {
        if self.tree {
            return self.aba_tree(st, qd, tau, gravity, armature, qdd);
        }
        self.aba_velocities(st, qd);
        for k in (0..self.bodies.len()).rev() {
            let (head, tail) = st.split_at_mut(k);
            let e = &mut tail[0];
            let d = armature.map_or(L::splat(0.0), |a| a[k]);
            e.joint_terms(tau[k], d);
            if let Some(parent) = head.last_mut() {
                self.aba_into_parent(&self.bodies[k], e, parent);
            }
        }
        self.aba_accelerations(st, gravity, qdd);
    }

    /// The first pass: each body's velocity, its velocity-product accelerations, its
    /// rigid-body inertia as the articulated one's start, and its bias force `v ×* (I v)`.
    #[inline(always)]
    fn aba_velocities<L: Field>(&self, st: &mut [AbaState<L>], qd: &[L]) {
        let z = L::splat(0.0);
        let (mut w, mut v) = ([z; 3], [z; 3]);
        for (k, b) in self.bodies.iter().enumerate() {
            let (s, c) = (st[k].s, st[k].co);
            let rz_t = |x: [L; 3]| [c * x[0] + s * x[1], c * x[1] - s * x[0], x[2]];
            let pos = splat3(&b.pos);
            let w_o = b.origin.tr_mul(&w);
            let v_o = b.origin.tr_mul(&add(&v, &cross(&w, &pos)));
            w = rz_t(w_o);
            v = rz_t(v_o);
            let qdk = qd[k];
            let e = &mut st[k];
            e.cw = [qdk * w[1], -qdk * w[0], z];
            e.cv = [qdk * v[1], -qdk * v[0], z];
            w[2] += qdk;
            e.rigid_start(b, &w, &v);
        }
    }

    /// Body `b`'s articulated inertia with its joint projected out, and its bias force, added
    /// into its parent's (in the parent's frame: `R = O Rz(q)`, then the shift by the origin).
    #[inline(always)]
    fn aba_into_parent<L: Field>(&self, b: &Body, e: &AbaState<L>, pe: &mut AbaState<L>) {
        let (ia, fa, fl) = e.projected();
        b.add_into_parent(e.s, e.co, &splat3(&b.pos), &ia, &fa, &fl, pe);
    }
}

impl<L: Field> AbaState<L> {
    /// The body's articulated inertia with its joint projected out, `I_A − U Uᵀ / D`, and the
    /// force it passes to its parent, `p + I_a c + U u / D` (moment, linear part).
    #[inline(always)]
    fn projected(&self) -> (Art<L>, [L; 3], [L; 3]) {
        let e = self;
        let (ua, ul, u) = (e.ua, e.ul, e.u);
        let inv = L::splat(1.0) / e.d;
        let mut ia = e.art;
        let (uai, uli) =
            ([ua[0] * inv, ua[1] * inv, ua[2] * inv], [ul[0] * inv, ul[1] * inv, ul[2] * inv]);
        for r in 0..3 {
            for col in 0..3 {
                ia.b[r][col] -= uai[r] * ul[col];
            }
            for col in r..3 {
                ia.a[r][col] -= uai[r] * ua[col];
                ia.c[r][col] -= uli[r] * ul[col];
                ia.a[col][r] = ia.a[r][col];
                ia.c[col][r] = ia.c[r][col];
            }
        }
        // pa = p + Ia c + U u / D.
        let icw = add(&m3_vec(&ia.a, &e.cw), &m3_vec(&ia.b, &e.cv));
        let icl = add(&m3_tr_vec(&ia.b, &e.cw), &m3_vec(&ia.c, &e.cv));
        let kq = u * inv;
        let fa = [
            e.pa[0] + icw[0] + ua[0] * kq,
            e.pa[1] + icw[1] + ua[1] * kq,
            e.pa[2] + icw[2] + ua[2] * kq,
        ];
        let fl = [
            e.pl[0] + icl[0] + ul[0] * kq,
            e.pl[1] + icl[1] + ul[1] * kq,
            e.pl[2] + icl[2] + ul[2] * kq,
        ];
        (ia, fa, fl)
    }
}

impl Body {
    /// Adds a projected articulated inertia `ia` and force `(fa, fl)` of this body into its
    /// parent's state `pe`, in the parent's frame: `R = O Rz(q)` (`O` alone on a prismatic
    /// joint, `s, c` then unused), then the shift by `pos`, the body's origin in the parent's
    /// frame.
    #[expect(
        clippy::too_many_arguments,
        reason = "the joint's angle, the offset, the inertia and force it passes on, the parent"
    )]
    #[inline(always)]
    fn add_into_parent<L: Field>(
        &self,
        s: L,
        c: L,
        pos: &[L; 3],
        ia: &Art<L>,
        fa: &[L; 3],
        fl: &[L; 3],
        pe: &mut AbaState<L>,
    ) {
        let (b, pos) = (self, *pos);
        let (ra, rb, rc) = if b.prismatic {
            (b.origin.similar_sym(&ia.a), b.origin.similar(&ia.b), b.origin.similar_sym(&ia.c))
        } else {
            (
                b.origin.similar_sym(&rz_similar_sym(&ia.a, s, c)),
                b.origin.similar(&rz_similar(&ia.b, s, c)),
                b.origin.similar_sym(&rz_similar_sym(&ia.c, s, c)),
            )
        };
        let pc = skew_mul(&pos, &rc);
        let bp = mul_skew(&rb, &pos);
        let pcp = mul_skew(&pc, &pos);
        let bpt = transpose(&bp);
        let mut na = ra;
        for r in 0..3 {
            for col in 0..3 {
                na[r][col] -= bpt[r][col] + bp[r][col] + pcp[r][col];
            }
        }
        let parent = &mut pe.art;
        parent.a = m3_add(&parent.a, &na);
        parent.b = m3_add(&parent.b, &m3_add(&rb, &pc));
        parent.c = m3_add(&parent.c, &rc);
        let rz = |x: &[L; 3]| {
            if b.prismatic {
                *x
            } else {
                [c * x[0] - s * x[1], s * x[0] + c * x[1], x[2]]
            }
        };
        let pl = b.origin.mul(&rz(fl));
        let pa = add(&b.origin.mul(&rz(fa)), &cross(&pos, &pl));
        pe.pa = add(&pe.pa, &pa);
        pe.pl = add(&pe.pl, &pl);
    }
}

impl RneaPlan {
    /// The last pass: each joint's acceleration from its parent's, out from the base (gravity
    /// as the base's acceleration).
    #[inline(always)]
    fn aba_accelerations<L: Field>(&self, st: &[AbaState<L>], gravity: &[L; 3], qdd: &mut [L]) {
        let z = L::splat(0.0);
        let (mut aw, mut av) = ([z; 3], [-gravity[0], -gravity[1], -gravity[2]]);
        for (k, b) in self.bodies.iter().enumerate() {
            let e = &st[k];
            let (s, c) = (e.s, e.co);
            let rz_t = |x: [L; 3]| [c * x[0] + s * x[1], c * x[1] - s * x[0], x[2]];
            let aw_o = b.origin.tr_mul(&aw);
            let av_o = b.origin.tr_mul(&add(&av, &cross(&aw, &splat3(&b.pos))));
            aw = add(&rz_t(aw_o), &e.cw);
            av = add(&rz_t(av_o), &e.cv);
            let dot = e.ua[0] * aw[0]
                + e.ua[1] * aw[1]
                + e.ua[2] * aw[2]
                + e.ul[0] * av[0]
                + e.ul[1] * av[1]
                + e.ul[2] * av[2];
            let a = (e.u - dot) / e.d;
            qdd[k] = a;
            aw[2] += a;
        }
    }
}
