//! The known-function (preorganized) layer, derived from an arm's rigid-body model or, for an
//! unknown revolute chain, from a generic set of terms.
//!
//! For a URDF arm the layer is built from the dynamics regressor `τ = Y(q, q̇, q̈) π`, extended
//! per joint by armature (`q̈ᵢ`), viscous (`q̇ᵢ`) and Coulomb (`sgn q̇ᵢ` or `tanh(q̇ᵢ/ε)`) columns,
//! and reduced to the base parameters. Every entry of `Y` is a sum of *product units*: a function
//! of the joint angles times one motion monomial (`q̈ᵢ`, `q̇ᵢq̇ₘ`, 1 for gravity, `q̇ᵢ`, the Coulomb
//! term). With [`Tying::Free`] those product units, made linearly independent per joint, are
//! the layer's units, each with its own output weight — for the Tsuji–Ito arm exactly the seven
//! units and ten weights of the paper's Fig. 4. The other tyings share the weights across
//! joints so that they are the base parameters ([`Tying::Base`]), the standard per-link
//! parameters ([`Tying::Physical`]), or standard parameters that stay physically consistent by
//! construction ([`Tying::Consistent`]: each link's 4×4 pseudo-inertia is `L Lᵀ`, friction and
//! armature are squares). The paper's layer and how we generalise it: docs/papers.md,
//! Tsuji & Ito Fig. 4.

use nalgebra::{DMatrix, Vector3};
use neuromotor_robot::{BaseParameters, Chain, Workspace};
use serde::{Deserialize, Serialize};

use crate::error::{config, InvdynError, Result};

mod consistency;
mod generic;
mod least_squares;
mod monomial;
mod rigid;
mod spec;

pub use consistency::{is_physically_consistent, pseudo_inertia};
use generic::Generic;
pub use least_squares::RegularizedFit;
pub use spec::{Coulomb, GenericBasis, LayerSource, LayerSpec, Terms, Tying};

/// One motion monomial of the product units.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Monomial {
    Acc(usize),
    VelVel(usize, usize),
    Gravity,
    Vel(usize),
    Coul(usize),
}

/// An extra (non-rigid-body) standard column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Extra {
    Armature(usize),
    Viscous(usize),
    Coulomb(usize),
}

/// A product unit of the free layer: output (joint) `joint`, monomial, base column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Unit {
    joint: usize,
    monomial: usize,
    column: usize,
}

#[derive(Debug, Clone)]
struct Rigid {
    chain: Chain,
    gravity: Vector3<f64>,
    extras: Vec<Extra>,
    /// Names of the augmented standard parameters (10 per link, then the extras).
    standard_names: Vec<String>,
    /// The model's own (nominal) augmented standard parameters.
    nominal: Vec<f64>,
    base: BaseParameters,
    /// `π_b = K φ`.
    k: DMatrix<f64>,
    monomials: Vec<Monomial>,
    /// Free tying: the units, and per (joint, monomial) with units how every base column's
    /// coefficient function folds into the chosen ones.
    units: Vec<Unit>,
    folds: Vec<((usize, usize), BaseParameters)>,
}

#[derive(Debug, Clone)]
enum Inner {
    Rigid(Box<Rigid>),
    Generic { dof: usize, outputs: usize, names: Vec<String>, terms: Generic },
}

/// The known-function layer: builds, per sample, the design that multiplies the output
/// weights.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "LayerSpec", into = "LayerSpec")]
pub struct KnownLayer {
    spec: LayerSpec,
    inner: Inner,
}

impl From<KnownLayer> for LayerSpec {
    fn from(l: KnownLayer) -> Self {
        l.spec
    }
}

impl TryFrom<LayerSpec> for KnownLayer {
    type Error = InvdynError;
    fn try_from(spec: LayerSpec) -> Result<Self> {
        KnownLayer::new(spec)
    }
}

/// Scratch buffers for evaluating a layer, sized once.
#[derive(Debug, Clone)]
pub struct LayerWorkspace {
    ws: Option<Workspace>,
    y: DMatrix<f64>,
    /// Per monomial: the coefficients of every base column, `n × c`.
    coef: Vec<DMatrix<f64>>,
    zeros: Vec<f64>,
    unit: Vec<f64>,
}

impl KnownLayer {
    /// Builds the layer: the base parameters (numerically, from seeded random states within
    /// the joint limits) and, for [`Tying::Free`], the independent product units per joint.
    ///
    /// # Errors
    /// An empty chain, prismatic joints in a generic layer, a bad Coulomb smoothing, or a
    /// tying other than `free` without an arm model.
    pub fn new(spec: LayerSpec) -> Result<Self> {
        if let Coulomb::Tanh { smoothing } = spec.terms.coulomb {
            if !(smoothing > 0.0 && smoothing.is_finite()) {
                return Err(config("coulomb.smoothing", format!("must be > 0, got {smoothing}")));
            }
        }
        let inner = match &spec.source {
            LayerSource::Generic { dof, outputs, basis } => {
                if *dof == 0 || *outputs == 0 {
                    return Err(config("dof", "a generic layer needs ≥ 1 joint and ≥ 1 output"));
                }
                if spec.tying != Tying::Free {
                    return Err(config(
                        "tying",
                        format!(
                            "'{}' ties weights to an arm's parameters and needs its model \
                             (a URDF); the generic layer is 'free'",
                            spec.tying.name()
                        ),
                    ));
                }
                let terms = Generic::new(*dof, *basis, &spec.terms);
                Inner::Generic { dof: *dof, outputs: *outputs, names: terms.names(), terms }
            }
            LayerSource::RigidBody { chain, gravity } => {
                if chain.dof() == 0 {
                    return Err(config("urdf", "the arm has no moving joints"));
                }
                Inner::Rigid(Box::new(Rigid::new(chain, Vector3::from(*gravity), &spec)?))
            }
        };
        Ok(KnownLayer { spec, inner })
    }

    /// The spec it was built from.
    pub fn spec(&self) -> &LayerSpec {
        &self.spec
    }

    /// Joints of the inputs.
    pub fn dof(&self) -> usize {
        match &self.inner {
            Inner::Rigid(r) => r.chain.dof(),
            Inner::Generic { dof, .. } => *dof,
        }
    }

    /// Targets per sample.
    pub fn outputs(&self) -> usize {
        match &self.inner {
            Inner::Rigid(r) => r.chain.dof(),
            Inner::Generic { outputs, .. } => *outputs,
        }
    }

    /// Whether the design is per unit (each weight feeds one output) rather than shared.
    fn per_unit(&self) -> bool {
        self.spec.tying == Tying::Free
    }

    /// Number of design weights ψ: units (free) or base parameters (tied).
    pub fn width(&self) -> usize {
        match &self.inner {
            Inner::Rigid(r) if self.per_unit() => r.units.len(),
            Inner::Rigid(r) => r.base.count(),
            Inner::Generic { outputs, names, .. } => outputs * names.len(),
        }
    }

    /// For a per-unit design, the output each weight feeds.
    fn unit_output(&self, u: usize) -> usize {
        match &self.inner {
            Inner::Rigid(r) => r.units[u].joint,
            Inner::Generic { names, .. } => u / names.len(),
        }
    }

    /// Names of the design weights: `tauJ:MONOMIAL:BASE-COLUMN` for free rigid-body units,
    /// `tauJ:TERM` for the generic layer, the base-parameter combinations when tied.
    pub fn names(&self) -> Vec<String> {
        match &self.inner {
            Inner::Rigid(r) if self.per_unit() => r
                .units
                .iter()
                .map(|u| {
                    format!(
                        "tau{}:{}:{}",
                        u.joint + 1,
                        r.monomials[u.monomial].name(),
                        r.base.names()[u.column]
                    )
                })
                .collect(),
            Inner::Rigid(r) => r.base.names().to_vec(),
            Inner::Generic { outputs, names, .. } => (0..*outputs)
                .flat_map(|o| names.iter().map(move |n| format!("tau{}:{n}", o + 1)))
                .collect(),
        }
    }

    /// The arm's base parameters (rigid-body source).
    pub fn base_parameters(&self) -> Option<&BaseParameters> {
        match &self.inner {
            Inner::Rigid(r) => Some(&r.base),
            Inner::Generic { .. } => None,
        }
    }

    /// Names of the trainable parameters θ: the design weights, or (physical tyings) the
    /// standard parameters `linkname.m`, `linkname.mcx`, …, `jointname.armature|viscous|coulomb`.
    pub fn parameter_names(&self) -> Vec<String> {
        match (&self.inner, self.spec.tying) {
            (Inner::Rigid(r), Tying::Physical | Tying::Consistent) => r.standard_names.clone(),
            _ => self.names(),
        }
    }

    /// Number of trainable parameters θ.
    pub fn n_params(&self) -> usize {
        match (&self.inner, self.spec.tying) {
            (Inner::Rigid(r), Tying::Physical | Tying::Consistent) => r.nominal.len(),
            _ => self.width(),
        }
    }

    /// The standard (physical) parameters of the arm model itself, with its joints' armature
    /// and friction (rigid-body source).
    pub fn nominal_standard(&self) -> Option<&[f64]> {
        match &self.inner {
            Inner::Rigid(r) => Some(&r.nominal),
            Inner::Generic { .. } => None,
        }
    }

    /// The design weights ψ the arm model itself implies: with the free tying, each unit's
    /// weight as a combination of the base parameters (Fig. 8's "true" weights).
    pub fn nominal_weights(&self) -> Option<Vec<f64>> {
        let Inner::Rigid(r) = &self.inner else { return None };
        let pb = r.base.from_standard(&r.nominal);
        Some(if self.per_unit() { r.fold_to_units(&pb) } else { pb })
    }

    /// The design weights ψ of standard parameters `phi` (rigid-body source).
    pub fn weights_of_standard(&self, phi: &[f64]) -> Option<Vec<f64>> {
        let Inner::Rigid(r) = &self.inner else { return None };
        let pb = r.base.from_standard(phi);
        Some(if self.per_unit() { r.fold_to_units(&pb) } else { pb })
    }

    /// Scratch buffers.
    pub fn workspace(&self) -> LayerWorkspace {
        match &self.inner {
            Inner::Rigid(r) => {
                let n = r.chain.dof();
                LayerWorkspace {
                    ws: Some(Workspace::new(&r.chain)),
                    y: DMatrix::zeros(n, 10 * n),
                    coef: vec![DMatrix::zeros(n, r.base.count()); r.monomials.len()],
                    zeros: vec![0.0; n],
                    unit: vec![0.0; n],
                }
            }
            Inner::Generic { dof, .. } => LayerWorkspace {
                ws: None,
                y: DMatrix::zeros(0, 0),
                coef: vec![],
                zeros: vec![0.0; *dof],
                unit: vec![0.0; *dof],
            },
        }
    }

    /// The design of one sample `x = (q, q̇, q̈)` into `out`: per-unit values (`width`) for the
    /// free tying, else the `outputs × width` row-major block with `τ = D ψ`.
    pub fn design(&self, lw: &mut LayerWorkspace, x: &[f64], out: &mut [f64]) {
        let n = self.dof();
        let (q, rest) = x.split_at(n);
        let (qd, qdd) = rest.split_at(n);
        match &self.inner {
            Inner::Generic { names, outputs, terms, .. } => {
                let g = names.len();
                terms.eval(q, qd, qdd, self.spec.terms.coulomb, &mut out[..g]);
                for o in 1..*outputs {
                    out.copy_within(0..g, o * g);
                }
            }
            Inner::Rigid(r) if self.per_unit() => {
                r.coefficients(lw, q, self.spec.terms);
                for (u, unit) in r.units.iter().enumerate() {
                    let m = r.monomials[unit.monomial];
                    out[u] = lw.coef[unit.monomial][(unit.joint, unit.column)]
                        * m.value(qd, qdd, self.spec.terms.coulomb);
                }
            }
            Inner::Rigid(r) => {
                let c = r.base.count();
                r.base_row(lw, q, qd, qdd, self.spec.terms);
                for j in 0..n {
                    for k in 0..c {
                        out[j * c + k] = lw.coef[0][(j, k)];
                    }
                }
            }
        }
    }

    /// Length of one sample's design.
    pub fn design_len(&self) -> usize {
        if self.per_unit() {
            self.width()
        } else {
            self.outputs() * self.width()
        }
    }

    /// `τ = D ψ` for one sample's design.
    pub fn apply(&self, design: &[f64], psi: &[f64], tau: &mut [f64]) {
        tau.iter_mut().for_each(|t| *t = 0.0);
        if self.per_unit() {
            for (u, (&d, &w)) in design.iter().zip(psi).enumerate() {
                tau[self.unit_output(u)] += d * w;
            }
        } else {
            let w = self.width();
            for (o, t) in tau.iter_mut().enumerate() {
                *t = design[o * w..(o + 1) * w].iter().zip(psi).map(|(a, b)| a * b).sum();
            }
        }
    }

    /// `τ = D e_c`: what design weight `c` alone contributes to each output (O(outputs)).
    pub(crate) fn column_response(&self, design: &[f64], c: usize, tau: &mut [f64]) {
        tau.iter_mut().for_each(|t| *t = 0.0);
        if self.per_unit() {
            tau[self.unit_output(c)] = design[c];
        } else {
            let w = self.width();
            for (o, t) in tau.iter_mut().enumerate() {
                *t = design[o * w + c];
            }
        }
    }

    /// `g += Dᵀ dτ` for one sample's design.
    pub fn add_gradient(&self, design: &[f64], dtau: &[f64], g: &mut [f64]) {
        if self.per_unit() {
            for (u, (&d, gu)) in design.iter().zip(g.iter_mut()).enumerate() {
                *gu += d * dtau[self.unit_output(u)];
            }
        } else {
            let w = self.width();
            for (o, &dt) in dtau.iter().enumerate() {
                for (gk, &d) in g.iter_mut().zip(&design[o * w..(o + 1) * w]) {
                    *gk += d * dt;
                }
            }
        }
    }

    /// The design weights ψ of trainable parameters θ.
    pub fn weights(&self, theta: &[f64], psi: &mut [f64]) {
        match (&self.inner, self.spec.tying) {
            (Inner::Rigid(r), Tying::Physical) => r.k_apply(theta, psi),
            (Inner::Rigid(r), Tying::Consistent) => {
                let phi = r.consistent_to_standard(theta);
                r.k_apply(&phi, psi);
            }
            _ => psi.copy_from_slice(theta),
        }
    }

    /// `gθ = (∂ψ/∂θ)ᵀ gψ`.
    pub fn weights_vjp(&self, theta: &[f64], g_psi: &[f64], g_theta: &mut [f64]) {
        match (&self.inner, self.spec.tying) {
            (Inner::Rigid(r), Tying::Physical) => r.k_transpose(g_psi, g_theta),
            (Inner::Rigid(r), Tying::Consistent) => {
                let mut g_phi = vec![0.0; r.nominal.len()];
                r.k_transpose(g_psi, &mut g_phi);
                r.consistent_vjp(theta, &g_phi, g_theta);
            }
            _ => g_theta.copy_from_slice(g_psi),
        }
    }

    /// The standard parameters of θ (physical tyings).
    pub fn standard_of(&self, theta: &[f64]) -> Option<Vec<f64>> {
        match (&self.inner, self.spec.tying) {
            (Inner::Rigid(_), Tying::Physical) => Some(theta.to_vec()),
            (Inner::Rigid(r), Tying::Consistent) => Some(r.consistent_to_standard(theta)),
            _ => None,
        }
    }
}
