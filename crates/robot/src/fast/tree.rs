//! The specialised kernels on a tree — an arm with a gripper's fingers, a humanoid's limbs —
//! and on chains with prismatic joints: the same z-axis frames and classified origins as the
//! serial kernels, each body reading its parent's motion (not the previous body's, carried in
//! registers) and adding its force and inertia into its parent's (not passing them down the
//! line). A subtree is one run of the joint order (`k..end[k]`, what depth-first order gives;
//! [`RneaPlan::compile`] refuses any other), so the CRBA carries a body's columns as one
//! slice.
//!
//! A prismatic joint slides its body along its z axis: the rotation to its parent is the
//! origin's alone, the offset `pos + O e_z d`, the motion subspace `(0, e_z)` — so `τ = f_z`,
//! `M_kc = F_c.f_z`, and its "sine" slot holds the displacement `d` ([`RneaPlan::angles`]).
//!
//! Every kernel here is generic over [`Lane`] (or [`Field`]), so that [`crate::codegen`]
//! traces it as it traces the serial ones: generated code for a tree is the same straight-line
//! code.

use super::{add, cross, m3_add, splat3, AbaState, Body, RneaPlan, M3};
use crate::lanes::{Field, Lane, F4};

impl Body {
    /// The body's own inertia as a [`Composite`] (a leaf's subtree).
    #[inline(always)]
    fn own_inertia<L: Lane>(&self) -> Composite<L> {
        let i = self.i.map(L::splat);
        Composite {
            mass: L::splat(self.mass),
            h: splat3(&self.h),
            i: [[i[0], i[3], i[4]], [i[3], i[1], i[5]], [i[4], i[5], i[2]]],
        }
    }

    /// Parent frame → this body's: `Rᵀ x`, `R = O Rz(q)` (`O` on a prismatic joint).
    #[inline(always)]
    fn down<L: Lane>(&self, s: L, c: L, x: &[L; 3]) -> [L; 3] {
        let o = self.origin.tr_mul(x);
        if self.prismatic {
            o
        } else {
            [c * o[0] + s * o[1], c * o[1] - s * o[0], o[2]]
        }
    }

    /// This body's frame → its parent's: `R x`.
    #[inline(always)]
    fn up<L: Lane>(&self, s: L, c: L, x: &[L; 3]) -> [L; 3] {
        let r = if self.prismatic { *x } else { [c * x[0] - s * x[1], s * x[0] + c * x[1], x[2]] };
        self.origin.mul(&r)
    }

    /// The body's origin in its parent's frame: the joint's offset, plus `O e_z d` on a
    /// prismatic joint (`s` its displacement).
    #[inline(always)]
    fn offset<L: Lane>(&self, s: L) -> [L; 3] {
        let pos = splat3(&self.pos);
        if self.prismatic {
            let z = L::splat(0.0);
            add(&pos, &self.origin.mul(&[z, z, s]))
        } else {
            pos
        }
    }

    /// `(w, v)` moved from the parent's frame into this body's (`w × p` first).
    #[inline(always)]
    fn motion_down<L: Lane>(&self, s: L, c: L, w: &[L; 3], v: &[L; 3]) -> ([L; 3], [L; 3]) {
        let p = self.offset(s);
        (self.down(s, c, w), self.down(s, c, &add(v, &cross(w, &p))))
    }

    /// A force `(n, f)` in this body's frame moved into its parent's.
    #[inline(always)]
    fn force_up<L: Lane>(&self, s: L, c: L, n: &[L; 3], f: &[L; 3]) -> ([L; 3], [L; 3]) {
        let fl = self.up(s, c, f);
        (add(&self.up(s, c, n), &cross(&self.offset(s), &fl)), fl)
    }
}

/// A subtree's rigid-body inertia in its root body's frame (the CRBA's composite): mass,
/// first moment, rotational inertia about the frame's origin.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Composite<L = f64> {
    mass: L,
    h: [L; 3],
    i: M3<L>,
}

impl<L: Lane> Composite<L> {
    /// `self += o`.
    #[inline(always)]
    fn add(&mut self, o: &Composite<L>) {
        self.mass += o.mass;
        for a in 0..3 {
            self.h[a] += o.h[a];
        }
        self.i = m3_add(&self.i, &o.i);
    }
}

impl Body {
    /// A subtree's inertia `c` in this body's frame, in its parent's: rotated, then shifted by
    /// the offset `p` (`I − (p hᵀ + h pᵀ + m p pᵀ) + (2 h·p + m p·p) 1`, `h + m p`).
    #[inline(always)]
    fn composite_up<L: Lane>(&self, s: L, co: L, c: &Composite<L>) -> Composite<L> {
        let (b, z, mass) = (self, L::splat(0.0), c.mass);
        let i_r = if b.prismatic {
            b.origin.similar_sym(&c.i)
        } else {
            b.origin.similar_sym(&super::rz_similar_sym(&c.i, s, co))
        };
        let h_r = b.up(s, co, &c.h);
        let p = b.offset(s);
        let d = L::splat(2.0) * (h_r[0] * p[0] + h_r[1] * p[1] + h_r[2] * p[2])
            + mass * (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        let mut shifted = i_r;
        for a in 0..3 {
            for k in a..3 {
                let t = p[a] * h_r[k] + h_r[a] * p[k] + mass * p[a] * p[k];
                shifted[a][k] = i_r[a][k] - t + if a == k { d } else { z };
                shifted[k][a] = shifted[a][k];
            }
        }
        Composite {
            mass,
            h: [h_r[0] + mass * p[0], h_r[1] + mass * p[1], h_r[2] + mass * p[2]],
            i: shifted,
        }
    }

    /// Column `F = I_c S` of this body's joint from its subtree's inertia `c`, and the entry
    /// of a column that `S` reads (`(I e_z, −h × e_z)` and the moment's z for a revolute
    /// joint; `(h × e_z, m e_z)` and the force's z for a prismatic one).
    #[inline(always)]
    fn column<L: Lane>(&self, c: &Composite<L>) -> ([L; 6], usize) {
        let (z, h, i) = (L::splat(0.0), c.h, c.i);
        if self.prismatic {
            ([h[1], -h[0], z, z, z, c.mass], 5)
        } else {
            ([i[0][2], i[1][2], i[2][2], -h[1], h[0], z], 2)
        }
    }
}

impl RneaPlan {
    /// The RNEA on a tree (one state or four): `forces` holds six numbers a body, then each
    /// body's velocity and acceleration (twelve), sized by [`RneaPlan::forces_len`].
    #[inline(always)]
    pub(crate) fn kernel_tree<L: Lane>(
        &self,
        forces: &mut [L],
        sc: &[L],
        qd: &[L],
        qdd: &[L],
        gravity: [L; 3],
        tau: &mut [L],
    ) {
        let n = self.bodies.len();
        let (forces, motion) = forces.split_at_mut(6 * n);
        let z = L::splat(0.0);
        let base = [z, z, z, z, z, z, z, z, z, -gravity[0], -gravity[1], -gravity[2]];
        for (k, b) in self.bodies.iter().enumerate() {
            let m: [L; 12] = match b.parent {
                Some(p) => std::array::from_fn(|j| motion[12 * p + j]),
                None => base,
            };
            let (s, c) = (sc[2 * k], sc[2 * k + 1]);
            let (wp, vp, dwp, dvp) =
                ([m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]], [m[9], m[10], m[11]]);
            let (mut w, mut v) = b.motion_down(s, c, &wp, &vp);
            let (mut dw, mut dv) = b.motion_down(s, c, &dwp, &dvp);
            let (qdk, qddk) = (qd[k], qdd[k]);
            // a += v × (S q̇) + S q̈, with v before adding the joint's own rate.
            if b.prismatic {
                dv[0] += qdk * w[1];
                dv[1] -= qdk * w[0];
                dv[2] += qddk;
                v[2] += qdk;
            } else {
                dw[0] += qdk * w[1];
                dw[1] -= qdk * w[0];
                dw[2] += qddk;
                dv[0] += qdk * v[1];
                dv[1] -= qdk * v[0];
                w[2] += qdk;
            }
            let (na, nl) = b.force(&w, &v, &dw, &dv);
            forces[6 * k..6 * k + 3].copy_from_slice(&na);
            forces[6 * k + 3..6 * k + 6].copy_from_slice(&nl);
            for (j, x) in [w, v, dw, dv].iter().enumerate() {
                motion[12 * k + 3 * j..12 * k + 3 * j + 3].copy_from_slice(x);
            }
        }
        // Backward: τ_k = S · f; the parent gets Xᵀ f.
        for k in (0..n).rev() {
            let b = &self.bodies[k];
            let fa = [forces[6 * k], forces[6 * k + 1], forces[6 * k + 2]];
            let fl = [forces[6 * k + 3], forces[6 * k + 4], forces[6 * k + 5]];
            tau[k] = if b.prismatic { fl[2] } else { fa[2] };
            if let Some(p) = b.parent {
                let (pa, pl) = b.force_up(sc[2 * k], sc[2 * k + 1], &fa, &fl);
                for j in 0..3 {
                    forces[6 * p + j] += pa[j];
                    forces[6 * p + 3 + j] += pl[j];
                }
            }
        }
    }

    /// The mass matrix of a tree by composite rigid bodies, column-major `n × n`, both
    /// triangles (the entries of two joints on different branches zero); `cols` and `comp`
    /// hold one entry a joint. Body `k`'s column `F_k = I_c S` joins its subtree's columns,
    /// row `k` is read off them, then they and the subtree's inertia move to the parent.
    pub(crate) fn crba_tree<L: Lane>(
        &self,
        sc: &[L],
        cols: &mut [[L; 6]],
        comp: &mut [Composite<L>],
        m: &mut [L],
    ) {
        let n = self.bodies.len();
        let z = L::splat(0.0);
        m.fill(z);
        for (c, b) in comp.iter_mut().zip(&self.bodies) {
            *c = b.own_inertia();
        }
        for k in (0..n).rev() {
            let b = &self.bodies[k];
            // F = I_c S; M_kc = S · F_c.
            let (col, row) = b.column(&comp[k]);
            cols[k] = col;
            for c in k..self.end[k] {
                m[c + k * n] = cols[c][row];
                m[k + c * n] = cols[c][row];
            }
            let Some(p) = b.parent else { continue };
            let (s, co) = (sc[2 * k], sc[2 * k + 1]);
            for col in &mut cols[k..self.end[k]] {
                let (fa, fl) =
                    b.force_up(s, co, &[col[0], col[1], col[2]], &[col[3], col[4], col[5]]);
                *col = [fa[0], fa[1], fa[2], fl[0], fl[1], fl[2]];
            }
            let up = b.composite_up(s, co, &comp[k]);
            comp[p].add(&up);
        }
    }

    /// The articulated-body algorithm on a tree, each joint's sine and cosine (a prismatic
    /// joint's displacement) already in `st`: velocities out from the base, articulated
    /// inertias in from the leaves (each into its parent's), accelerations out again.
    pub(crate) fn aba_tree<L: Field>(
        &self,
        st: &mut [AbaState<L>],
        qd: &[L],
        tau: &[L],
        gravity: &[L; 3],
        armature: Option<&[L]>,
        qdd: &mut [L],
    ) {
        let z = L::splat(0.0);
        for (k, b) in self.bodies.iter().enumerate() {
            let (wp, vp) = b.parent.map_or(([z; 3], [z; 3]), |p| (st[p].w, st[p].v));
            let e = &mut st[k];
            let (mut w, mut v) = b.motion_down(e.s, e.co, &wp, &vp);
            let qdk = qd[k];
            if b.prismatic {
                e.cw = [z; 3];
                e.cv = [qdk * w[1], -qdk * w[0], z];
                v[2] += qdk;
            } else {
                e.cw = [qdk * w[1], -qdk * w[0], z];
                e.cv = [qdk * v[1], -qdk * v[0], z];
                w[2] += qdk;
            }
            e.rigid_start(b, &w, &v);
            (e.w, e.v) = (w, v);
        }
        for k in (0..self.bodies.len()).rev() {
            let b = &self.bodies[k];
            let (head, tail) = st.split_at_mut(k);
            let e = &mut tail[0];
            let arm = armature.map_or(z, |a| a[k]);
            if b.prismatic {
                e.joint_terms_prismatic(tau[k], arm);
            } else {
                e.joint_terms(tau[k], arm);
            }
            if let Some(p) = b.parent {
                let (ia, fa, fl) = e.projected();
                b.add_into_parent(e.s, e.co, &b.offset(e.s), &ia, &fa, &fl, &mut head[p]);
            }
        }
        for (k, b) in self.bodies.iter().enumerate() {
            let (awp, avp) = b
                .parent
                .map_or(([z; 3], [-gravity[0], -gravity[1], -gravity[2]]), |p| (st[p].w, st[p].v));
            let e = &mut st[k];
            let (aw, av) = b.motion_down(e.s, e.co, &awp, &avp);
            let (mut aw, mut av) = (add(&aw, &e.cw), add(&av, &e.cv));
            let dot = e.ua[0] * aw[0]
                + e.ua[1] * aw[1]
                + e.ua[2] * aw[2]
                + e.ul[0] * av[0]
                + e.ul[1] * av[1]
                + e.ul[2] * av[2];
            let a = (e.u - dot) / e.d;
            qdd[k] = a;
            if b.prismatic {
                av[2] += a;
            } else {
                aw[2] += a;
            }
            (e.w, e.v) = (aw, av);
        }
    }
}

/// `TAKE[r]`: 1 in the lanes below `r`, 0 from `r` on; `KEEP[r]` the other way round (a
/// group's lanes past a subtree's end keep their columns, which belong to other subtrees).
const TAKE: [F4; 4] = [
    F4([1.0, 1.0, 1.0, 1.0]),
    F4([1.0, 0.0, 0.0, 0.0]),
    F4([1.0, 1.0, 0.0, 0.0]),
    F4([1.0, 1.0, 1.0, 0.0]),
];
const KEEP: [F4; 4] = [
    F4([0.0, 0.0, 0.0, 0.0]),
    F4([0.0, 1.0, 1.0, 1.0]),
    F4([0.0, 0.0, 1.0, 1.0]),
    F4([0.0, 0.0, 0.0, 1.0]),
];

impl RneaPlan {
    /// [`RneaPlan::crba_tree`] with the subtree's columns carried four to a lane group, as the
    /// serial CRBA carries them (the sines and cosines already in `st`): the hot path. A
    /// group's lanes below the subtree's first column hold zeros (columns not yet joined) and
    /// move harmlessly; those past its last are kept as they were. The same operations per
    /// column as [`RneaPlan::crba_tree`] (but for the blend's exact products by 1 and 0).
    #[inline(always)]
    pub(crate) fn crba_tree_lanes(&self, st: &mut super::CrbaScratch, m: &mut [f64]) {
        let n = self.bodies.len();
        let super::CrbaScratch { sc, cols, composite, .. } = st;
        for g in cols.iter_mut() {
            *g = [F4::default(); 6];
        }
        m.fill(0.0);
        for (c, b) in composite.iter_mut().zip(&self.bodies) {
            *c = b.own_inertia();
        }
        for k in (0..n).rev() {
            let b = &self.bodies[k];
            let (col, row) = b.column(&composite[k]);
            let (g, hot) = (k / 4, super::ONE_HOT[k % 4]);
            for (x, v) in cols[g].iter_mut().zip(col) {
                *x += hot * F4::splat(v);
            }
            let end = self.end[k];
            for c in k..end {
                let z = cols[c / 4][row].0[c % 4];
                m[c + k * n] = z;
                m[k + c * n] = z;
            }
            let Some(p) = b.parent else { continue };
            let (s, co) = (sc[2 * k], sc[2 * k + 1]);
            let (s4, c4) = (F4::splat(s), F4::splat(co));
            let last = (end - 1) / 4;
            for (gi, grp) in cols.iter_mut().enumerate().take(last + 1).skip(g) {
                let (fa, fl) =
                    b.force_up(s4, c4, &[grp[0], grp[1], grp[2]], &[grp[3], grp[4], grp[5]]);
                let new = [fa[0], fa[1], fa[2], fl[0], fl[1], fl[2]];
                if gi == last && end % 4 != 0 {
                    let (take, keep) = (TAKE[end % 4], KEEP[end % 4]);
                    for (x, v) in grp.iter_mut().zip(new) {
                        *x = v * take + *x * keep;
                    }
                } else {
                    *grp = new;
                }
            }
            let up = b.composite_up(s, co, &composite[k]);
            composite[p].add(&up);
        }
    }
}
