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
//! armature are squares).

use nalgebra::{DMatrix, DVector, Matrix3, Matrix4, Vector3};
use neuromotor_robot::{regressor, BaseParameters, Chain, Workspace};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{config, InvdynError, Result};
use crate::Samples;

/// The shape of the Coulomb friction column.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Coulomb {
    /// No Coulomb column.
    Off,
    /// `sgn q̇` (0 at rest).
    Sign,
    /// `tanh(q̇/ε)`, the smooth form the plants use.
    Tanh {
        /// ε, rad/s (> 0).
        smoothing: f64,
    },
}

impl Coulomb {
    /// The column's value at joint velocity `v`.
    pub fn eval(self, v: f64) -> f64 {
        match self {
            Coulomb::Off => 0.0,
            Coulomb::Sign => {
                if v > 0.0 {
                    1.0
                } else if v < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            Coulomb::Tanh { smoothing } => (v / smoothing).tanh(),
        }
    }
}

/// Per-joint columns beside the rigid-body terms.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Terms {
    /// A viscous friction column `q̇ᵢ`.
    pub viscous: bool,
    /// A Coulomb friction column.
    pub coulomb: Coulomb,
    /// An armature (reflected rotor inertia) column `q̈ᵢ` (rigid-body source only).
    pub armature: bool,
}

impl Terms {
    /// The rigid-body terms alone.
    pub const NONE: Terms = Terms { viscous: false, coulomb: Coulomb::Off, armature: false };
}

impl Default for Terms {
    /// Viscous, smooth Coulomb (ε = 0.01 rad/s) and armature columns.
    fn default() -> Self {
        Terms { viscous: true, coulomb: Coulomb::Tanh { smoothing: 0.01 }, armature: true }
    }
}

/// How the output weights are tied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Tying {
    /// One weight per product unit and output (the paper's Fig. 4; the generic layer).
    Free,
    /// Shared by all joints: the weights are the base parameters.
    Base,
    /// Shared: the weights are the standard parameters of every link (`m, m c, I` about the
    /// link origin) and the per-joint terms; directions the data cannot identify stay at the
    /// model's nominal values.
    Physical,
    /// As [`Tying::Physical`], kept physically consistent: positive mass, a positive
    /// semi-definite pseudo-inertia per link (so positive-definite inertias satisfying the
    /// triangle inequality), non-negative friction and armature.
    Consistent,
}

impl Tying {
    /// The lower-case name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Tying::Free => "free",
            Tying::Base => "base",
            Tying::Physical => "physical",
            Tying::Consistent => "consistent",
        }
    }
}

/// Where the known functions come from.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LayerSource {
    /// An arm's rigid-body model; the outputs are its joint torques.
    RigidBody {
        /// The arm.
        chain: Box<Chain>,
        /// Gravity in base coordinates, m/s².
        gravity: [f64; 3],
    },
    /// For an unknown chain of revolute joints: `q̈ᵢ`; `sin/cos(q_k)·q̈ᵢ`; `sin/cos(q_k)·q̇ᵢq̇ₘ`;
    /// `sin/cos` of each joint angle and of the cumulative sums (gravity-like terms); plus the
    /// friction terms. Any number of outputs (joint torques, a force/torque sensor's six values).
    Generic {
        /// Joints.
        dof: usize,
        /// Targets per sample.
        outputs: usize,
    },
}

/// Everything that defines a layer; what a model file stores.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayerSpec {
    /// The known functions' source.
    pub source: LayerSource,
    /// Per-joint friction and armature columns.
    pub terms: Terms,
    /// How the output weights are tied.
    pub tying: Tying,
    /// Seed of the random states used to find the independent columns and units.
    pub seed: u64,
    /// Keep only the parameters the arm's model has: a standard parameter that is zero in
    /// the model (a centre of mass on the link axis, a product of inertia, absent friction)
    /// is taken as structurally zero, as a hand-built layer assumes.
    #[serde(default)]
    pub prune_zero: bool,
}

/// One motion monomial of the product units.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Monomial {
    Acc(usize),
    VelVel(usize, usize),
    Gravity,
    Vel(usize),
    Coul(usize),
}

impl Monomial {
    fn all(n: usize) -> Vec<Monomial> {
        let mut v: Vec<Monomial> = (0..n).map(Monomial::Acc).collect();
        for i in 0..n {
            for m in i..n {
                v.push(Monomial::VelVel(i, m));
            }
        }
        v.push(Monomial::Gravity);
        v.extend((0..n).map(Monomial::Vel));
        v.extend((0..n).map(Monomial::Coul));
        v
    }

    fn value(self, qd: &[f64], qdd: &[f64], coulomb: Coulomb) -> f64 {
        match self {
            Monomial::Acc(i) => qdd[i],
            Monomial::VelVel(i, m) => qd[i] * qd[m],
            Monomial::Gravity => 1.0,
            Monomial::Vel(i) => qd[i],
            Monomial::Coul(i) => coulomb.eval(qd[i]),
        }
    }

    fn name(self) -> String {
        match self {
            Monomial::Acc(i) => format!("qdd{}", i + 1),
            Monomial::VelVel(i, m) if i == m => format!("qd{}²", i + 1),
            Monomial::VelVel(i, m) => format!("qd{}·qd{}", i + 1, m + 1),
            Monomial::Gravity => "g".into(),
            Monomial::Vel(i) => format!("qd{}", i + 1),
            Monomial::Coul(i) => format!("coulomb(qd{})", i + 1),
        }
    }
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
    Generic { dof: usize, outputs: usize, names: Vec<String> },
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
            LayerSource::Generic { dof, outputs } => {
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
                Inner::Generic {
                    dof: *dof,
                    outputs: *outputs,
                    names: generic_names(*dof, &spec.terms),
                }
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
            Inner::Generic { names, outputs, .. } => {
                let g = names.len();
                generic_terms(q, qd, qdd, &self.spec.terms, &mut out[..g]);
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

    /// Least-squares start: the θ that minimises `Σ ‖τ − D ψ(θ)‖²` over `data`. For the
    /// physical tyings, the base parameters are fitted and lifted with the smallest change
    /// to the model's nominal parameters; the consistent tying then projects every link onto
    /// the physically consistent set (its pseudo-inertia's eigenvalues clipped at a small
    /// positive floor, friction and armature at zero).
    ///
    /// # Errors
    /// Data of the wrong width, too few rows, or a design that does not excite every weight
    /// (naming the weights that cannot be identified).
    pub fn least_squares(&self, data: &Samples) -> Result<Vec<f64>> {
        if data.dof != self.dof() || data.outputs != self.outputs() {
            return Err(InvdynError::Mismatch {
                what: "data",
                message: format!(
                    "the layer is for {} joints and {} outputs; the data have {} joints and {} \
                     outputs",
                    self.dof(),
                    self.outputs(),
                    data.dof,
                    data.outputs
                ),
            });
        }
        let rows = data.len();
        let (w, nout, dl) = (self.width(), self.outputs(), self.design_len());
        let names = self.names();
        let mut lw = self.workspace();
        let mut d = vec![0.0; dl];
        let psi = if self.per_unit() {
            let groups: Vec<Vec<usize>> =
                (0..nout).map(|o| (0..w).filter(|&u| self.unit_output(u) == o).collect()).collect();
            let mut mats: Vec<DMatrix<f64>> =
                groups.iter().map(|g| DMatrix::zeros(rows, g.len())).collect();
            for r in 0..rows {
                self.design(&mut lw, data.row(r), &mut d);
                for (o, g) in groups.iter().enumerate() {
                    for (c, &u) in g.iter().enumerate() {
                        mats[o][(r, c)] = d[u];
                    }
                }
            }
            let mut psi = vec![0.0; w];
            for (o, g) in groups.iter().enumerate() {
                if g.is_empty() {
                    continue;
                }
                if rows < g.len() {
                    return Err(InvdynError::TooFewRows {
                        rows,
                        needed: format!("{} weights of output {}", g.len(), o + 1),
                    });
                }
                let b = DVector::from_iterator(rows, (0..rows).map(|r| data.y[r * nout + o]));
                let gn: Vec<String> = g.iter().map(|&u| names[u].clone()).collect();
                let sol = solve_least_squares(std::mem::take(&mut mats[o]), b, &gn)?;
                for (c, &u) in g.iter().enumerate() {
                    psi[u] = sol[c];
                }
            }
            psi
        } else {
            if rows * nout < w {
                return Err(InvdynError::TooFewRows {
                    rows,
                    needed: format!("{} equations for {w} parameters", rows * nout),
                });
            }
            let mut a = DMatrix::zeros(rows * nout, w);
            let mut b = DVector::zeros(rows * nout);
            for r in 0..rows {
                self.design(&mut lw, data.row(r), &mut d);
                for o in 0..nout {
                    for k in 0..w {
                        a[(r * nout + o, k)] = d[o * w + k];
                    }
                    b[r * nout + o] = data.y[r * nout + o];
                }
            }
            solve_least_squares(a, b, &names)?
        };
        Ok(match (&self.inner, self.spec.tying) {
            (Inner::Rigid(r), Tying::Physical) => r.lift(&psi),
            (Inner::Rigid(r), Tying::Consistent) => r.standard_to_consistent(&r.lift(&psi)),
            _ => psi,
        })
    }
}

impl Rigid {
    fn new(chain: &Chain, gravity: Vector3<f64>, spec: &LayerSpec) -> Result<Self> {
        let n = chain.dof();
        let terms = spec.terms;
        let mut extras = Vec::new();
        for i in 0..n {
            if terms.armature {
                extras.push(Extra::Armature(i));
            }
            if terms.viscous {
                extras.push(Extra::Viscous(i));
            }
            if terms.coulomb != Coulomb::Off {
                extras.push(Extra::Coulomb(i));
            }
        }
        let mut standard_names = chain.standard_parameter_names();
        let mut nominal = chain.standard_parameters();
        for e in &extras {
            let (i, what, v) = match *e {
                Extra::Armature(i) => (i, "armature", chain.joints()[i].armature()),
                Extra::Viscous(i) => (i, "viscous", chain.joints()[i].friction.viscous),
                Extra::Coulomb(i) => (i, "coulomb", chain.joints()[i].friction.coulomb),
            };
            standard_names.push(format!("{}.{what}", chain.joints()[i].name));
            nominal.push(v);
        }
        let p = nominal.len();
        let monomials = Monomial::all(n);
        let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
        let lim = chain.position_limits();
        let mut random_q = |rng: &mut ChaCha8Rng| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    let (lo, hi) = (lim[i].0.max(-3.0), lim[i].1.min(3.0));
                    if hi > lo {
                        rng.random_range(lo..hi)
                    } else {
                        lo
                    }
                })
                .collect()
        };
        // Base parameters of the augmented regressor.
        let samples = (4 * p).max(40);
        let mut rig = Rigid {
            chain: chain.clone(),
            gravity,
            extras,
            standard_names: standard_names.clone(),
            nominal,
            base: BaseParameters::from_stacked(&DMatrix::zeros(1, 0), vec![]),
            k: DMatrix::zeros(0, 0),
            monomials,
            units: vec![],
            folds: vec![],
        };
        let mut ws = Workspace::new(chain);
        let mut y = DMatrix::zeros(n, 10 * n);
        let mut aug = DMatrix::zeros(n, p);
        let mut stacked = DMatrix::zeros(samples * n, p);
        for s in 0..samples {
            let q = random_q(&mut rng);
            let qd: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
            let qdd: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
            rig.augmented(&mut ws, &mut y, &q, &qd, &qdd, &gravity, terms, &mut aug);
            stacked.rows_mut(s * n, n).copy_from(&aug);
        }
        if spec.prune_zero {
            // A zero column is dependent with no share in any base parameter: pruned.
            let top = rig.nominal.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            for (c, v) in rig.nominal.iter().enumerate() {
                if v.abs() <= 1e-15 * top {
                    stacked.column_mut(c).fill(0.0);
                }
            }
        }
        rig.base = BaseParameters::from_stacked(&stacked, standard_names);
        rig.k = rig.base.matrix();
        if spec.tying == Tying::Free {
            rig.find_units(&mut rng, &mut random_q, terms);
        }
        Ok(rig)
    }

    /// The augmented regressor `[Y | armature | viscous | Coulomb]` at one state.
    #[allow(clippy::too_many_arguments)]
    fn augmented(
        &self,
        ws: &mut Workspace,
        y: &mut DMatrix<f64>,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        gravity: &Vector3<f64>,
        terms: Terms,
        out: &mut DMatrix<f64>,
    ) {
        let n = self.chain.dof();
        regressor(&self.chain, ws, q, qd, qdd, gravity, y).expect("sizes match the chain");
        out.columns_mut(0, 10 * n).copy_from(y);
        out.columns_mut(10 * n, self.extras.len()).fill(0.0);
        for (c, e) in self.extras.iter().enumerate() {
            let (i, v) = match *e {
                Extra::Armature(i) => (i, qdd[i]),
                Extra::Viscous(i) => (i, qd[i]),
                Extra::Coulomb(i) => (i, terms.coulomb.eval(qd[i])),
            };
            out[(i, 10 * n + c)] = v;
        }
    }

    /// The base regressor row block at one state into `lw.coef[0]`.
    fn base_row(&self, lw: &mut LayerWorkspace, q: &[f64], qd: &[f64], qdd: &[f64], terms: Terms) {
        let n = self.chain.dof();
        let ws = lw.ws.as_mut().expect("rigid workspace");
        regressor(&self.chain, ws, q, qd, qdd, &self.gravity, &mut lw.y).expect("sizes match");
        let out = &mut lw.coef[0];
        for (c, &i) in self.base.independent().iter().enumerate() {
            if i < 10 * n {
                out.column_mut(c).copy_from(&lw.y.column(i));
            } else {
                out.column_mut(c).fill(0.0);
                let (j, v) = match self.extras[i - 10 * n] {
                    Extra::Armature(j) => (j, qdd[j]),
                    Extra::Viscous(j) => (j, qd[j]),
                    Extra::Coulomb(j) => (j, terms.coulomb.eval(qd[j])),
                };
                out[(j, c)] = v;
            }
        }
    }

    /// Every base column's coefficient function of each monomial at `q`, into `lw.coef`.
    fn coefficients(&self, lw: &mut LayerWorkspace, q: &[f64], _terms: Terms) {
        let n = self.chain.dof();
        let zero = Vector3::zeros();
        let LayerWorkspace { ws, y, coef, zeros, unit } = lw;
        let ws = ws.as_mut().expect("rigid workspace");
        let ind = self.base.independent();
        let mut rigid = |qd: &[f64], qdd: &[f64], g: &Vector3<f64>, out: &mut DMatrix<f64>| {
            regressor(&self.chain, ws, q, qd, qdd, g, y).expect("sizes match");
            for (c, &i) in ind.iter().enumerate() {
                if i < 10 * n {
                    out.column_mut(c).copy_from(&y.column(i));
                } else {
                    out.column_mut(c).fill(0.0);
                }
            }
        };
        for (mi, m) in self.monomials.iter().enumerate() {
            match *m {
                Monomial::Acc(i) => {
                    unit[i] = 1.0;
                    rigid(zeros, unit, &zero, &mut coef[mi]);
                    unit[i] = 0.0;
                }
                Monomial::Gravity => rigid(zeros, zeros, &self.gravity, &mut coef[mi]),
                Monomial::VelVel(i, m) if i == m => {
                    unit[i] = 1.0;
                    rigid(unit, zeros, &zero, &mut coef[mi]);
                    unit[i] = 0.0;
                }
                Monomial::VelVel(..) | Monomial::Vel(_) | Monomial::Coul(_) => coef[mi].fill(0.0),
            }
        }
        // Mixed velocity products: Y(e_i + e_m) − Y(e_i) − Y(e_m).
        for mi in 0..self.monomials.len() {
            if let Monomial::VelVel(i, m) = self.monomials[mi] {
                if i != m {
                    unit[i] = 1.0;
                    unit[m] = 1.0;
                    let mut tmp = std::mem::replace(&mut coef[mi], DMatrix::zeros(0, 0));
                    rigid(unit, zeros, &zero, &mut tmp);
                    unit[i] = 0.0;
                    unit[m] = 0.0;
                    let (ii, mm) = (self.vv_index(i, i), self.vv_index(m, m));
                    tmp -= &coef[ii];
                    tmp -= &coef[mm];
                    coef[mi] = tmp;
                }
            }
        }
        // The per-joint terms: constant coefficients.
        for (c, &i) in ind.iter().enumerate() {
            if i >= 10 * n {
                let (j, mono) = match self.extras[i - 10 * n] {
                    Extra::Armature(j) => (j, Monomial::Acc(j)),
                    Extra::Viscous(j) => (j, Monomial::Vel(j)),
                    Extra::Coulomb(j) => (j, Monomial::Coul(j)),
                };
                let mi = self.monomials.iter().position(|x| *x == mono).expect("listed");
                coef[mi][(j, c)] = 1.0;
            }
        }
    }

    fn vv_index(&self, i: usize, m: usize) -> usize {
        self.monomials.iter().position(|x| *x == Monomial::VelVel(i, m)).expect("listed")
    }

    /// The free layer's units: per joint and monomial, an independent subset of the base
    /// columns' coefficient functions, found on seeded random joint angles.
    fn find_units(
        &mut self,
        rng: &mut ChaCha8Rng,
        random_q: &mut dyn FnMut(&mut ChaCha8Rng) -> Vec<f64>,
        terms: Terms,
    ) {
        let n = self.chain.dof();
        let c = self.base.count();
        let samples = (4 * c).max(60);
        let nm = self.monomials.len();
        let mut stacks = vec![DMatrix::zeros(samples, c); n * nm];
        let layer_ws = LayerWorkspace {
            ws: Some(Workspace::new(&self.chain)),
            y: DMatrix::zeros(n, 10 * n),
            coef: vec![DMatrix::zeros(n, c); nm],
            zeros: vec![0.0; n],
            unit: vec![0.0; n],
        };
        let mut lw = layer_ws;
        for s in 0..samples {
            let q = random_q(rng);
            self.coefficients(&mut lw, &q, terms);
            for j in 0..n {
                for mi in 0..nm {
                    for k in 0..c {
                        stacks[j * nm + mi][(s, k)] = lw.coef[mi][(j, k)];
                    }
                }
            }
        }
        let names: Vec<String> = (0..c).map(|k| k.to_string()).collect();
        for j in 0..n {
            for mi in 0..nm {
                let m = &stacks[j * nm + mi];
                if m.iter().all(|v| v.abs() < 1e-14) {
                    continue;
                }
                let fold = BaseParameters::from_stacked(m, names.clone());
                if fold.count() == 0 {
                    continue;
                }
                for &k in fold.independent() {
                    self.units.push(Unit { joint: j, monomial: mi, column: k });
                }
                self.folds.push(((j, mi), fold));
            }
        }
    }

    /// Free-layer weights of base parameters `pb`: each unit's weight is its column's
    /// parameter plus the parameters of the columns whose coefficient functions fold into it.
    fn fold_to_units(&self, pb: &[f64]) -> Vec<f64> {
        let mut w = Vec::with_capacity(self.units.len());
        for (_, fold) in &self.folds {
            w.extend(fold.from_standard(pb));
        }
        w
    }

    fn k_apply(&self, phi: &[f64], psi: &mut [f64]) {
        for (r, p) in psi.iter_mut().enumerate() {
            *p = (0..phi.len()).map(|c| self.k[(r, c)] * phi[c]).sum();
        }
    }

    fn k_transpose(&self, g_psi: &[f64], g_phi: &mut [f64]) {
        for (c, g) in g_phi.iter_mut().enumerate() {
            *g = (0..g_psi.len()).map(|r| self.k[(r, c)] * g_psi[r]).sum();
        }
    }

    /// The standard parameters with base parameters `pb` closest (least change) to the
    /// nominal ones: `φ = φ₀ + Kᵀ (K Kᵀ)⁻¹ (π_b − K φ₀)`.
    fn lift(&self, pb: &[f64]) -> Vec<f64> {
        let phi0 = DVector::from_column_slice(&self.nominal);
        let r = DVector::from_column_slice(pb) - &self.k * &phi0;
        let kkt = &self.k * self.k.transpose();
        let sol = kkt
            .clone()
            .cholesky()
            .map(|c| c.solve(&r))
            .unwrap_or_else(|| kkt.svd(true, true).solve(&r, 1e-12).expect("computed"));
        (phi0 + self.k.transpose() * sol).iter().copied().collect()
    }

    fn links(&self) -> usize {
        self.chain.dof()
    }

    /// θ of the consistent tying from standard parameters, projecting onto the consistent set.
    fn standard_to_consistent(&self, phi: &[f64]) -> Vec<f64> {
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

    fn consistent_to_standard(&self, theta: &[f64]) -> Vec<f64> {
        let mut phi = Vec::with_capacity(theta.len());
        for l in 0..self.links() {
            let lm = lower_of(&theta[10 * l..10 * l + 10]);
            phi.extend(standard_of_pseudo(&(lm * lm.transpose())));
        }
        phi.extend(theta[10 * self.links()..].iter().map(|s| s * s));
        phi
    }

    fn consistent_vjp(&self, theta: &[f64], g_phi: &[f64], g_theta: &mut [f64]) {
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

fn generic_names(n: usize, terms: &Terms) -> Vec<String> {
    let mut v: Vec<String> = (1..=n).map(|i| format!("qdd{i}")).collect();
    for k in 1..=n {
        for i in 1..=n {
            v.push(format!("sin(q{k})·qdd{i}"));
            v.push(format!("cos(q{k})·qdd{i}"));
        }
    }
    for k in 1..=n {
        for i in 1..=n {
            for m in i..=n {
                v.push(format!("sin(q{k})·qd{i}·qd{m}"));
                v.push(format!("cos(q{k})·qd{i}·qd{m}"));
            }
        }
    }
    for k in 1..=n {
        v.push(format!("sin(q{k})"));
        v.push(format!("cos(q{k})"));
        if k > 1 {
            v.push(format!("sin(q1+…+q{k})"));
            v.push(format!("cos(q1+…+q{k})"));
        }
    }
    v.push("1".into());
    for i in 1..=n {
        if terms.viscous {
            v.push(format!("qd{i}"));
        }
        if terms.coulomb != Coulomb::Off {
            v.push(format!("coulomb(qd{i})"));
        }
    }
    v
}

fn generic_terms(q: &[f64], qd: &[f64], qdd: &[f64], terms: &Terms, f: &mut [f64]) {
    let n = q.len();
    let mut k = 0;
    let mut push = |v: f64| {
        f[k] = v;
        k += 1;
    };
    qdd.iter().for_each(|&a| push(a));
    for &qk in q {
        let (s, c) = qk.sin_cos();
        for &a in qdd {
            push(s * a);
            push(c * a);
        }
    }
    for &qk in q {
        let (s, c) = qk.sin_cos();
        for i in 0..n {
            for m in i..n {
                push(s * qd[i] * qd[m]);
                push(c * qd[i] * qd[m]);
            }
        }
    }
    let mut cum = 0.0;
    for (k, &qk) in q.iter().enumerate() {
        cum += qk;
        let (s, c) = qk.sin_cos();
        push(s);
        push(c);
        if k > 0 {
            let (s, c) = cum.sin_cos();
            push(s);
            push(c);
        }
    }
    push(1.0);
    for &v in qd {
        if terms.viscous {
            push(v);
        }
        if terms.coulomb != Coulomb::Off {
            push(terms.coulomb.eval(v));
        }
    }
}

/// Least squares with column scaling; a rank-deficient design is an error naming, for each
/// null direction, the parameter that dominates it.
pub(crate) fn solve_least_squares(
    a: DMatrix<f64>,
    b: DVector<f64>,
    names: &[String],
) -> Result<Vec<f64>> {
    let w = a.ncols();
    let scale: Vec<f64> = (0..w).map(|k| a.column(k).norm()).collect();
    let zero: Vec<String> = (0..w).filter(|&k| scale[k] == 0.0).map(|k| names[k].clone()).collect();
    if !zero.is_empty() {
        return Err(InvdynError::NotIdentifiable { parameters: zero, never_excited: true });
    }
    let mut an = a;
    for k in 0..w {
        an.column_mut(k).scale_mut(1.0 / scale[k]);
    }
    let svd = an.svd(true, true);
    let smax = svd.singular_values.max();
    let tol = 1e-9 * smax.max(1e-300);
    if svd.singular_values.iter().any(|&s| s < tol) {
        let vt = svd.v_t.as_ref().expect("computed");
        let mut bad: Vec<String> = Vec::new();
        for (i, &s) in svd.singular_values.iter().enumerate() {
            if s < tol {
                let v = vt.row(i);
                let k = (0..w).max_by(|&x, &y| v[x].abs().total_cmp(&v[y].abs())).unwrap_or(0);
                bad.push(names.get(k).cloned().unwrap_or_else(|| format!("column {k}")));
            }
        }
        bad.sort();
        bad.dedup();
        return Err(InvdynError::NotIdentifiable { parameters: bad, never_excited: false });
    }
    let sol = svd
        .solve(&b, 0.0)
        .map_err(|e| InvdynError::Numerical { what: "least squares", message: e.to_string() })?;
    Ok((0..w).map(|k| sol[k] / scale[k]).collect())
}
