//! Spatial (6-D) algebra in the split 3 + 3 form, Featherstone's conventions.
//!
//! Motion vectors are `(ω, v)`: angular velocity and the linear velocity of the point at the
//! frame origin. Force vectors are `(n, f)`: moment about the frame origin and force. A
//! [`Xform`] from frame *p* to frame *c* is stored as the rotation `rot = ᵖR_c` (columns: c's
//! axes in p) and the position `pos` of c's origin in p coordinates.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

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

    #[inline]
    pub(crate) fn to_vec6(self) -> Vector6<f64> {
        Vector6::new(self.ang.x, self.ang.y, self.ang.z, self.lin.x, self.lin.y, self.lin.z)
    }

    #[inline]
    pub(crate) fn from_vec6(v: &Vector6<f64>) -> Motion {
        Motion { ang: Vector3::new(v[0], v[1], v[2]), lin: Vector3::new(v[3], v[4], v[5]) }
    }
}

impl Force {
    pub(crate) const ZERO: Force =
        Force { ang: Vector3::new(0.0, 0.0, 0.0), lin: Vector3::new(0.0, 0.0, 0.0) };

    #[inline]
    pub(crate) fn add(&self, o: &Force) -> Force {
        Force { ang: self.ang + o.ang, lin: self.lin + o.lin }
    }

    #[inline]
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
        let rt = self.rot.transpose();
        Motion { ang: rt * m.ang, lin: rt * (m.lin + m.ang.cross(&self.pos)) }
    }

    /// Child-coordinates force to parent coordinates (`Xᵀ f`).
    #[inline]
    pub(crate) fn apply_force_inv(&self, f: &Force) -> Force {
        let fl = self.rot * f.lin;
        Force { ang: self.rot * f.ang + self.pos.cross(&fl), lin: fl }
    }

    /// The 6×6 motion transform matrix (angular rows first).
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
    pub(crate) fn in_parent(&self, x: &Xform) -> RigidInertia {
        let r = &x.rot;
        let hr = r * self.h;
        let ir = r * self.inertia * r.transpose();
        let sp = skew(&x.pos);
        let sh = skew(&hr);
        RigidInertia {
            mass: self.mass,
            h: hr + x.pos * self.mass,
            inertia: ir - (sh * sp + sp * sh) - sp * sp * self.mass,
        }
    }

    /// The 6×6 matrix (angular rows first).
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
    fn force_transform_is_transpose_of_motion_transform() {
        let x = sample_x();
        let f = Force { ang: Vector3::new(1.0, 2.0, 3.0), lin: Vector3::new(-1.0, 0.5, 2.0) };
        let expected = x.motion_matrix().transpose() * f.to_vec6();
        assert!((expected - x.apply_force_inv(&f).to_vec6()).norm() < 1e-12);
        let m = Motion { ang: Vector3::new(0.3, -0.2, 0.1), lin: Vector3::new(1.0, 2.0, -3.0) };
        assert!((x.motion_matrix() * m.to_vec6() - x.apply_motion(&m).to_vec6()).norm() < 1e-12);
    }
}
