//! Physical consistency: each link's 4×4 pseudo-inertia `J = L Lᵀ` (Wensing et al.), so that
//! masses stay positive and inertias positive definite under the consistent tying.

use nalgebra::{Matrix3, Matrix4};

use super::Rigid;

impl Rigid {
    /// θ of the consistent tying from standard parameters, projecting onto the consistent set.
    pub(super) fn standard_to_consistent(&self, phi: &[f64]) -> Vec<f64> {
        let mut theta = Vec::with_capacity(phi.len());
        for l in 0..self.links() {
            let j = pseudo_inertia(&phi[10 * l..10 * l + 10]);
            let scale = j.trace().abs().max(1e-12);
            let eig = j.symmetric_eigen();
            let clipped = eig.eigenvalues.map(|v| v.max(1e-6 * scale));
            let jp =
                eig.eigenvectors * Matrix4::from_diagonal(&clipped) * eig.eigenvectors.transpose();
            let jp = (jp + jp.transpose()) * 0.5;
            let chol = jp
                .cholesky()
                .map(|c| c.l())
                .unwrap_or_else(|| Matrix4::from_diagonal(&clipped.map(f64::sqrt)));
            for (r, c) in LOWER {
                theta.push(chol[(r, c)]);
            }
        }
        for &v in &phi[10 * self.links()..] {
            theta.push(v.max(1e-8).sqrt());
        }
        theta
    }

    pub(super) fn consistent_to_standard(&self, theta: &[f64]) -> Vec<f64> {
        let mut phi = Vec::with_capacity(theta.len());
        for l in 0..self.links() {
            let lm = lower_of(&theta[10 * l..10 * l + 10]);
            phi.extend(standard_of_pseudo(&(lm * lm.transpose())));
        }
        phi.extend(theta[10 * self.links()..].iter().map(|s| s * s));
        phi
    }

    pub(super) fn consistent_vjp(&self, theta: &[f64], g_phi: &[f64], g_theta: &mut [f64]) {
        for l in 0..self.links() {
            let lm = lower_of(&theta[10 * l..10 * l + 10]);
            let gj = pseudo_gradient(&g_phi[10 * l..10 * l + 10]);
            let gl = (gj + gj.transpose()) * lm;
            for (k, (r, c)) in LOWER.iter().enumerate() {
                g_theta[10 * l + k] = gl[(*r, *c)];
            }
        }
        let off = 10 * self.links();
        for k in off..theta.len() {
            g_theta[k] = 2.0 * theta[k] * g_phi[k];
        }
    }
}

/// The ten lower-triangular entries of a 4×4 factor.
const LOWER: [(usize, usize); 10] =
    [(0, 0), (1, 0), (1, 1), (2, 0), (2, 1), (2, 2), (3, 0), (3, 1), (3, 2), (3, 3)];

fn lower_of(t: &[f64]) -> Matrix4<f64> {
    let mut l = Matrix4::zeros();
    for (k, (r, c)) in LOWER.iter().enumerate() {
        l[(*r, *c)] = t[k];
    }
    l
}

/// The pseudo-inertia `J = [[Σ, h], [hᵀ, m]]`, `Σ = ½ tr(I) 1 − I`, of standard parameters
/// `m, hx, hy, hz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz` (inertia about the link origin).
pub fn pseudo_inertia(p: &[f64]) -> Matrix4<f64> {
    let i = Matrix3::new(p[4], p[5], p[6], p[5], p[7], p[8], p[6], p[8], p[9]);
    let s = Matrix3::identity() * (0.5 * i.trace()) - i;
    let mut j = Matrix4::zeros();
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&s);
    for k in 0..3 {
        j[(k, 3)] = p[1 + k];
        j[(3, k)] = p[1 + k];
    }
    j[(3, 3)] = p[0];
    j
}

/// Standard parameters of a (symmetric) pseudo-inertia: `I = tr(Σ) 1 − Σ`.
fn standard_of_pseudo(j: &Matrix4<f64>) -> [f64; 10] {
    let s = j.fixed_view::<3, 3>(0, 0);
    let tr = s.trace();
    [
        j[(3, 3)],
        j[(0, 3)],
        j[(1, 3)],
        j[(2, 3)],
        tr - s[(0, 0)],
        -s[(0, 1)],
        -s[(0, 2)],
        tr - s[(1, 1)],
        -s[(1, 2)],
        tr - s[(2, 2)],
    ]
}

/// `∂E/∂J` (entries of the upper triangle as read by [`standard_of_pseudo`]) of `∂E/∂φ`.
fn pseudo_gradient(g: &[f64]) -> Matrix4<f64> {
    let mut gj = Matrix4::zeros();
    gj[(3, 3)] = g[0];
    for k in 0..3 {
        gj[(k, 3)] = g[1 + k];
    }
    // Ixx = Σyy + Σzz, Iyy = Σxx + Σzz, Izz = Σxx + Σyy.
    gj[(0, 0)] = g[7] + g[9];
    gj[(1, 1)] = g[4] + g[9];
    gj[(2, 2)] = g[4] + g[7];
    gj[(0, 1)] = -g[5];
    gj[(0, 2)] = -g[6];
    gj[(1, 2)] = -g[8];
    gj
}

/// Whether standard parameters of a link are physically consistent: a positive mass and a
/// positive semi-definite pseudo-inertia (to `tol` relative to its trace).
pub fn is_physically_consistent(p: &[f64], tol: f64) -> bool {
    let j = pseudo_inertia(p);
    let scale = j.trace().abs().max(1e-300);
    p[0] > 0.0 && j.symmetric_eigen().eigenvalues.iter().all(|&v| v >= -tol * scale)
}
