//! The rigid-body reduction: an arm's regressor stacked with the friction and armature
//! columns, reduced to base parameters; the product units of the free tying; the map from
//! standard to base parameters and its lift back (the least change to the URDF's values).

use nalgebra::{DMatrix, DVector, Vector3};
use neuromotor_robot::{regressor, BaseParameters, Chain, Workspace};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{Coulomb, Extra, LayerSpec, LayerWorkspace, Monomial, Rigid, Terms, Tying, Unit};
use crate::error::Result;

impl Rigid {
    // Over 80 lines: the reduction in its order (augmented regressor on seeded states, base
    // parameters, K, product units), each step on the previous step's matrices.
    pub(super) fn new(chain: &Chain, gravity: Vector3<f64>, spec: &LayerSpec) -> Result<Self> {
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
    #[expect(
        clippy::too_many_arguments,
        reason = "the state (q, q̇, q̈), the terms and three outputs"
    )]
    pub(super) fn augmented(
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
    pub(super) fn base_row(
        &self,
        lw: &mut LayerWorkspace,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        terms: Terms,
    ) {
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
    pub(super) fn coefficients(&self, lw: &mut LayerWorkspace, q: &[f64], _terms: Terms) {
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

    pub(super) fn vv_index(&self, i: usize, m: usize) -> usize {
        self.monomials.iter().position(|x| *x == Monomial::VelVel(i, m)).expect("listed")
    }

    /// The free layer's units: per joint and monomial, an independent subset of the base
    /// columns' coefficient functions, found on seeded random joint angles.
    pub(super) fn find_units(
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
    pub(super) fn fold_to_units(&self, pb: &[f64]) -> Vec<f64> {
        let mut w = Vec::with_capacity(self.units.len());
        for (_, fold) in &self.folds {
            w.extend(fold.from_standard(pb));
        }
        w
    }

    pub(super) fn k_apply(&self, phi: &[f64], psi: &mut [f64]) {
        for (r, p) in psi.iter_mut().enumerate() {
            *p = (0..phi.len()).map(|c| self.k[(r, c)] * phi[c]).sum();
        }
    }

    pub(super) fn k_transpose(&self, g_psi: &[f64], g_phi: &mut [f64]) {
        for (c, g) in g_phi.iter_mut().enumerate() {
            *g = (0..g_psi.len()).map(|r| self.k[(r, c)] * g_psi[r]).sum();
        }
    }

    /// The standard parameters with base parameters `pb` closest (least change) to the
    /// nominal ones: `φ = φ₀ + Kᵀ (K Kᵀ)⁻¹ (π_b − K φ₀)`.
    pub(super) fn lift(&self, pb: &[f64]) -> Vec<f64> {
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

    pub(super) fn links(&self) -> usize {
        self.chain.dof()
    }
}
