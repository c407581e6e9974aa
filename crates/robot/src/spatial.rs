//! Spatial (6-D) algebra in the split 3 + 3 form, Featherstone's conventions.
//!
//! Motion vectors are `(ω, v)`: angular velocity and the linear velocity of the point at the
//! frame origin. Force vectors are `(n, f)`: moment about the frame origin and force. A
//! [`Xform`] from frame *p* to frame *c* is stored as the rotation `rot = ᵖR_c` (columns: c's
//! axes in p) and the position `pos` of c's origin in p coordinates.

use nalgebra::{Matrix3, Vector3};
#[cfg(test)]
use nalgebra::{Matrix6, Vector6};

/// A spatial motion vector `(ω, v)`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Motion {
    pub(crate) ang: Vector3<f64>,
    pub(crate) lin: Vector3<f64>,
}

/// A spatial force vector `(n, f)`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Force {
    pub(crate) ang: Vector3<f64>,
    pub(crate) lin: Vector3<f64>,
}

impl Motion {
    pub(crate) const ZERO: Motion =
        Motion { ang: Vector3::new(0.0, 0.0, 0.0), lin: Vector3::new(0.0, 0.0, 0.0) };

    #[inline]
    pub(crate) fn scaled(&self, s: f64) -> Motion {
        Motion { ang: self.ang * s, lin: self.lin * s }
    }

    #[inline]
    pub(crate) fn add(&self, o: &Motion) -> Motion {
        Motion { ang: self.ang + o.ang, lin: self.lin + o.lin }
    }

    /// Motion cross product `self × m`.
    #[inline]
    pub(crate) fn cross_motion(&self, m: &Motion) -> Motion {
        Motion { ang: self.ang.cross(&m.ang), lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang) }
    }

    /// Force cross product `self ×* f`.
    #[inline]
    pub(crate) fn cross_force(&self, f: &Force) -> Force {
        Force { ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin), lin: self.ang.cross(&f.lin) }
    }

    #[inline]
    pub(crate) fn dot_force(&self, f: &Force) -> f64 {
        self.ang.dot(&f.ang) + self.lin.dot(&f.lin)
    }

    #[cfg(test)]
    pub(crate) fn to_vec6(self) -> Vector6<f64> {
        Vector6::new(self.ang.x, self.ang.y, self.ang.z, self.lin.x, self.lin.y, self.lin.z)
    }
}

impl Force {
    pub(crate) const ZERO: Force =
        Force { ang: Vector3::new(0.0, 0.0, 0.0), lin: Vector3::new(0.0, 0.0, 0.0) };

    #[inline]
    pub(crate) fn add(&self, o: &Force) -> Force {
        Force { ang: self.ang + o.ang, lin: self.lin + o.lin }
    }

    #[cfg(test)]
    pub(crate) fn to_vec6(self) -> Vector6<f64> {
        Vector6::new(self.ang.x, self.ang.y, self.ang.z, self.lin.x, self.lin.y, self.lin.z)
    }
}

/// A coordinate transform from a parent frame to a child frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Xform {
    /// `ᵖR_c`.
    pub(crate) rot: Matrix3<f64>,
    /// Child origin in parent coordinates.
    pub(crate) pos: Vector3<f64>,
}

impl Default for Xform {
    fn default() -> Self {
        Xform { rot: Matrix3::identity(), pos: Vector3::zeros() }
    }
}

impl Xform {
    /// Parent-coordinates motion to child coordinates.
    #[inline]
    pub(crate) fn apply_motion(&self, m: &Motion) -> Motion {
        Motion {
            ang: self.rot.tr_mul(&m.ang),
            lin: self.rot.tr_mul(&(m.lin + m.ang.cross(&self.pos))),
        }
    }

    /// Child-coordinates force to parent coordinates (`Xᵀ f`).
    #[inline]
    pub(crate) fn apply_force_inv(&self, f: &Force) -> Force {
        let fl = self.rot * f.lin;
        Force { ang: self.rot * f.ang + self.pos.cross(&fl), lin: fl }
    }

    /// The 6×6 motion transform matrix (angular rows first).
    #[cfg(test)]
    pub(crate) fn motion_matrix(&self) -> Matrix6<f64> {
        let e = self.rot.transpose();
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&e);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&e);
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-e * skew(&self.pos)));
        x
    }

    /// Composition: `self` (a → b) then `next` (b → c) gives a → c.
    #[inline]
    pub(crate) fn then(&self, next: &Xform) -> Xform {
        Xform { rot: self.rot * next.rot, pos: self.pos + self.rot * next.pos }
    }
}

/// The skew-symmetric matrix `[v]×`.
#[inline]
pub(crate) fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// A rigid-body spatial inertia about a frame origin: mass, first moment `h = m c`,
/// rotational inertia about the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RigidInertia {
    pub(crate) mass: f64,
    pub(crate) h: Vector3<f64>,
    pub(crate) inertia: Matrix3<f64>,
}

impl RigidInertia {
    pub(crate) const ZERO: RigidInertia = RigidInertia {
        mass: 0.0,
        h: Vector3::new(0.0, 0.0, 0.0),
        inertia: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// From mass, centre of mass and the inertia about the centre of mass.
    pub(crate) fn from_com(mass: f64, com: &Vector3<f64>, inertia_com: &Matrix3<f64>) -> Self {
        let c = skew(com);
        RigidInertia { mass, h: com * mass, inertia: inertia_com - c * c * mass }
    }

    /// `I m`.
    #[inline]
    pub(crate) fn mul_motion(&self, m: &Motion) -> Force {
        Force {
            ang: self.inertia * m.ang + self.h.cross(&m.lin),
            lin: m.lin * self.mass - self.h.cross(&m.ang),
        }
    }

    #[inline]
    pub(crate) fn add(&self, o: &RigidInertia) -> RigidInertia {
        RigidInertia {
            mass: self.mass + o.mass,
            h: self.h + o.h,
            inertia: self.inertia + o.inertia,
        }
    }

    /// This inertia (in child coordinates) expressed in the parent frame of `x` (`Xᵀ I X`).
    ///
    /// Uses `[a]×[b]× = b aᵀ − (a·b) 1`, so the shift costs a few outer products.
    pub(crate) fn in_parent(&self, x: &Xform) -> RigidInertia {
        let r = &x.rot;
        let p = &x.pos;
        let hr = r * self.h;
        let ri = r * self.inertia;
        let m = self.mass;
        let diag = 2.0 * hr.dot(p) + m * p.dot(p);
        // Only the upper triangle of R I Rᵀ − (p hᵀ + h pᵀ) − m p pᵀ + diag·1: it is symmetric.
        let e = |a: usize, b: usize| {
            ri.row(a).dot(&r.row(b)) - p[a] * hr[b] - hr[a] * p[b] - m * p[a] * p[b]
                + if a == b { diag } else { 0.0 }
        };
        let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
        RigidInertia {
            mass: m,
            h: hr + p * m,
            inertia: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
        }
    }

    /// The 6×6 matrix (angular rows first).
    #[cfg(test)]
    pub(crate) fn matrix(&self) -> Matrix6<f64> {
        let sh = skew(&self.h);
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.inertia);
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&sh);
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-sh));
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&(Matrix3::identity() * self.mass));
        m
    }
}

/// An articulated-body inertia: a symmetric 6×6 `[[a, b], [bᵀ, c]]` acting on `(ω, v)`,
/// kept as three 3×3 blocks so that transforms cost a third of the dense form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ArtInertia {
    pub(crate) a: Matrix3<f64>,
    pub(crate) b: Matrix3<f64>,
    pub(crate) c: Matrix3<f64>,
}

impl ArtInertia {
    pub(crate) fn from_rigid(r: &RigidInertia) -> Self {
        ArtInertia { a: r.inertia, b: skew(&r.h), c: Matrix3::identity() * r.mass }
    }

    #[inline]
    pub(crate) fn mul_motion(&self, m: &Motion) -> Force {
        Force { ang: self.a * m.ang + self.b * m.lin, lin: self.b.tr_mul(&m.ang) + self.c * m.lin }
    }

    /// `self − u uᵀ / d`.
    #[inline]
    pub(crate) fn sub_outer(&self, u: &Force, d: f64) -> Self {
        let inv = 1.0 / d;
        ArtInertia {
            a: self.a - u.ang * (u.ang.transpose() * inv),
            b: self.b - u.ang * (u.lin.transpose() * inv),
            c: self.c - u.lin * (u.lin.transpose() * inv),
        }
    }

    #[inline]
    pub(crate) fn add_assign(&mut self, o: &ArtInertia) {
        self.a += o.a;
        self.b += o.b;
        self.c += o.c;
    }

    /// `Xᵀ I X`: this inertia (child coordinates) in the parent frame of `x`.
    pub(crate) fn in_parent(&self, x: &Xform) -> Self {
        let r = &x.rot;
        let a = r * self.a * r.transpose();
        let b = r * self.b * r.transpose();
        let c = r * self.c * r.transpose();
        let p = skew(&x.pos);
        let pc = p * c;
        let bp = b * p;
        ArtInertia { a: a - bp.transpose() - bp - pc * p, b: b + pc, c }
    }

    #[cfg(test)]
    pub(crate) fn matrix(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.a);
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&self.b);
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&self.b.transpose());
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.c);
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    fn sample_x() -> Xform {
        let rot =
            Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.3, -1.0, 0.4)), 0.7);
        Xform { rot: *rot.matrix(), pos: Vector3::new(0.2, -0.5, 1.1) }
    }

    #[test]
    fn inertia_transform_matches_matrix_form() {
        let x = sample_x();
        let i = RigidInertia::from_com(
            2.5,
            &Vector3::new(0.1, 0.2, -0.3),
            &Matrix3::new(0.3, 0.01, 0.02, 0.01, 0.2, 0.03, 0.02, 0.03, 0.25),
        );
        let xm = x.motion_matrix();
        let expected = xm.transpose() * i.matrix() * xm;
        let got = i.in_parent(&x).matrix();
        assert!((expected - got).norm() < 1e-12, "{expected} vs {got}");
    }

    #[test]
    fn articulated_inertia_transform_matches_matrix_form() {
        let x = sample_x();
        let r = RigidInertia::from_com(
            1.5,
            &Vector3::new(0.1, -0.2, 0.3),
            &Matrix3::new(0.2, 0.01, 0.0, 0.01, 0.3, 0.02, 0.0, 0.02, 0.25),
        );
        let u = Force { ang: Vector3::new(0.1, 0.2, -0.3), lin: Vector3::new(0.5, -0.1, 0.2) };
        let ia = ArtInertia::from_rigid(&r).sub_outer(&u, 2.0);
        let m = r.matrix() - u.to_vec6() * u.to_vec6().transpose() / 2.0;
        assert!((ia.matrix() - m).norm() < 1e-14);
        let xm = x.motion_matrix();
        assert!((ia.in_parent(&x).matrix() - xm.transpose() * m * xm).norm() < 1e-12);
        let v = Motion { ang: Vector3::new(0.3, 0.1, -0.2), lin: Vector3::new(1.0, 0.0, 2.0) };
        assert!((ia.mul_motion(&v).to_vec6() - m * v.to_vec6()).norm() < 1e-14);
    }

    #[test]
    fn force_transform_is_transpose_of_motion_transform() {
        let x = sample_x();
        let f = Force { ang: Vector3::new(1.0, 2.0, 3.0), lin: Vector3::new(-1.0, 0.5, 2.0) };
        let expected = x.motion_matrix().transpose() * f.to_vec6();
        assert!((expected - x.apply_force_inv(&f).to_vec6()).norm() < 1e-12);
        let m = Motion { ang: Vector3::new(0.3, -0.2, 0.1), lin: Vector3::new(1.0, 2.0, -3.0) };
        assert!((x.motion_matrix() * m.to_vec6() - x.apply_motion(&m).to_vec6()).norm() < 1e-12);
    }
}
