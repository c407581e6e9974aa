//! The linear-in-parameters dynamics regressor `τ = Y(q, q̇, q̈) π` and its base-parameter
//! reduction.
//!
//! `π` holds the 10 standard parameters of every link about its own frame origin
//! ([`crate::Link::standard_parameters`]): `m, m cx, m cy, m cz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz`.
//! Some of them (and some combinations) never affect the joint torques of a given chain, so
//! `Y` has dependent columns; [`BaseParameters`] finds a set of independent columns and the
//! combinations (the base parameters) they identify, so that least-squares identification is
//! well posed.

use nalgebra::{DMatrix, Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::chain::Chain;
use crate::error::{Result, RobotError};
use crate::spatial::{Force, Motion};
use crate::workspace::{joint_motion, Workspace};

/// The symmetric basis matrices of `Ixx, Ixy, Ixz, Iyy, Iyz, Izz`.
const INERTIA_BASIS: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

/// Fills `y` (DOF × 10·DOF) with the regressor at `(q, q̇, q̈)`, so that
/// `Y · chain.standard_parameters() = rnea(q, q̇, q̈)`. Allocation-free.
pub fn regressor(
    chain: &Chain,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    gravity: &Vector3<f64>,
    y: &mut DMatrix<f64>,
) -> Result<()> {
    chain.check_len("q", q)?;
    chain.check_len("qd", qd)?;
    chain.check_len("qdd", qdd)?;
    let n = chain.dof();
    if y.nrows() != n || y.ncols() != 10 * n {
        return Err(RobotError::Dimension {
            what: "regressor columns",
            expected: 10 * n,
            got: y.ncols(),
        });
    }
    let base_acc = Motion { ang: Vector3::zeros(), lin: -gravity };
    for i in 0..n {
        let (v_p, a_p) = match chain.parent(i) {
            Some(p) => (ws.vel[p], ws.acc[p]),
            None => (Motion::ZERO, base_acc),
        };
        let x = chain.joint_xform(i, q[i]);
        let s = joint_motion(chain, i);
        let vj = s.scaled(qd[i]);
        let v = x.apply_motion(&v_p).add(&vj);
        let a = x.apply_motion(&a_p).add(&v.cross_motion(&vj)).add(&s.scaled(qdd[i]));
        ws.xf[i] = x;
        ws.vel[i] = v;
        ws.acc[i] = a;
    }
    y.fill(0.0);
    for i in 0..n {
        let (w, vl) = (ws.vel[i].ang, ws.vel[i].lin);
        let (al, aa) = (ws.acc[i].lin, ws.acc[i].ang);
        let mut cols = [Force::ZERO; 10];
        cols[0] = Force { ang: Vector3::zeros(), lin: al + w.cross(&vl) };
        for k in 0..3 {
            let e = Vector3::ith(k, 1.0);
            cols[1 + k] = Force {
                ang: e.cross(&al) + w.cross(&e.cross(&vl)) - vl.cross(&e.cross(&w)),
                lin: -e.cross(&aa) - w.cross(&e.cross(&w)),
            };
        }
        for (k, &(r, c)) in INERTIA_BASIS.iter().enumerate() {
            let mut b = Matrix3::zeros();
            b[(r, c)] = 1.0;
            b[(c, r)] = 1.0;
            cols[4 + k] = Force { ang: b * aa + w.cross(&(b * w)), lin: Vector3::zeros() };
        }
        // Body i's forces act on joint i and on every joint it hangs from.
        let mut j = Some(i);
        while let Some(k) = j {
            let s = joint_motion(chain, k);
            j = chain.parent(k);
            for (c, f) in cols.iter_mut().enumerate() {
                y[(k, 10 * i + c)] = s.dot_force(f);
                if j.is_some() {
                    *f = ws.xf[k].apply_force_inv(f);
                }
            }
        }
    }
    Ok(())
}

/// The base parameters of a chain: which standard-parameter columns of `Y` are independent,
/// and how the others fold into them.
///
/// `π_b = π_I + β π_D`, and `Y π = Y_I π_b` for every state, where `I` are the independent
/// columns and `D` the dependent ones.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseParameters {
    independent: Vec<usize>,
    dependent: Vec<usize>,
    /// `|I| × |D|`.
    beta: DMatrix<f64>,
    names: Vec<String>,
}

impl BaseParameters {
    /// Finds the base parameters numerically: stacks the regressor at random seeded states
    /// (positions within limits, velocities and accelerations in ±2) and keeps each column that
    /// is not (to a relative `1e-8`) a combination of the columns before it.
    pub fn compute(chain: &Chain, gravity: &Vector3<f64>, seed: u64) -> Self {
        let n = chain.dof();
        let p = 10 * n;
        let samples = (4 * p).max(40);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let lim = chain.position_limits();
        let mut ws = Workspace::new(chain);
        let mut y = DMatrix::zeros(n, p);
        let mut w = DMatrix::zeros(samples * n, p);
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for s in 0..samples {
            for i in 0..n {
                let (lo, hi) =
                    (lim[i].0.max(-std::f64::consts::PI), lim[i].1.min(std::f64::consts::PI));
                q[i] = if hi > lo { rng.random_range(lo..hi) } else { lo };
                qd[i] = rng.random_range(-2.0..2.0);
                qdd[i] = rng.random_range(-2.0..2.0);
            }
            regressor(chain, &mut ws, &q, &qd, &qdd, gravity, &mut y).expect("sizes match");
            w.rows_mut(s * n, n).copy_from(&y);
        }
        Self::from_stacked(&w, chain.standard_parameter_names())
    }

    /// From a stacked regressor (rows: samples × joints) and the standard parameters' names.
    pub fn from_stacked(w: &DMatrix<f64>, standard_names: Vec<String>) -> Self {
        let p = w.ncols();
        let scale = (0..p).map(|j| w.column(j).norm()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
        let mut basis: Vec<nalgebra::DVector<f64>> = Vec::new();
        let (mut independent, mut dependent) = (Vec::new(), Vec::new());
        for j in 0..p {
            let col = w.column(j).into_owned();
            let norm = col.norm();
            if norm < 1e-10 * scale {
                dependent.push(j);
                continue;
            }
            let mut r = col.clone();
            for _ in 0..2 {
                for b in &basis {
                    let d = b.dot(&r);
                    r.axpy(-d, b, 1.0);
                }
            }
            let rn = r.norm();
            if rn > 1e-8 * norm {
                basis.push(r / rn);
                independent.push(j);
            } else {
                dependent.push(j);
            }
        }
        let wi = w.select_columns(&independent);
        let wd = w.select_columns(&dependent);
        let mut beta = if dependent.is_empty() {
            DMatrix::zeros(independent.len(), 0)
        } else {
            let svd = wi.clone().svd(true, true);
            svd.solve(&wd, 1e-12)
                .unwrap_or_else(|_| DMatrix::zeros(independent.len(), dependent.len()))
        };
        beta.iter_mut().for_each(|b| {
            if b.abs() < 1e-9 {
                *b = 0.0
            }
        });
        let names = independent
            .iter()
            .enumerate()
            .map(|(r, &i)| {
                let mut s = standard_names[i].clone();
                for (c, &d) in dependent.iter().enumerate() {
                    let b = beta[(r, c)];
                    if b != 0.0 {
                        let coef = if (b - 1.0).abs() < 1e-9 {
                            String::new()
                        } else if (b + 1.0).abs() < 1e-9 {
                            "-".into()
                        } else {
                            format!("{b:.6} ")
                        };
                        s.push_str(&format!(" + {coef}{}", standard_names[d]));
                    }
                }
                s.replace("+ -", "- ")
            })
            .collect();
        BaseParameters { independent, dependent, beta, names }
    }

    /// Number of base parameters.
    pub fn count(&self) -> usize {
        self.independent.len()
    }

    /// Indices (into the standard parameters) of the independent columns.
    pub fn independent(&self) -> &[usize] {
        &self.independent
    }

    /// Indices of the standard parameters that do not appear on their own.
    pub fn dependent(&self) -> &[usize] {
        &self.dependent
    }

    /// Human-readable combinations, e.g. `link2.Izz + 0.0625 link2.m`.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Base parameters of a standard parameter vector: `π_b = π_I + β π_D`.
    pub fn from_standard(&self, pi: &[f64]) -> Vec<f64> {
        (0..self.count())
            .map(|r| {
                self.independent[r..=r].iter().map(|&i| pi[i]).sum::<f64>()
                    + self
                        .dependent
                        .iter()
                        .enumerate()
                        .map(|(c, &d)| self.beta[(r, c)] * pi[d])
                        .sum::<f64>()
            })
            .collect()
    }

    /// The map `K` (count × standard) with `π_b = K π`: 1 at each independent column, `β` at the
    /// dependent ones.
    pub fn matrix(&self) -> DMatrix<f64> {
        let p = self.independent.len() + self.dependent.len();
        let mut k = DMatrix::zeros(self.count(), p);
        for (r, &i) in self.independent.iter().enumerate() {
            k[(r, i)] = 1.0;
            for (c, &d) in self.dependent.iter().enumerate() {
                k[(r, d)] = self.beta[(r, c)];
            }
        }
        k
    }

    /// Copies the independent columns of a full regressor `y` into `out` (rows × count).
    pub fn reduce(&self, y: &DMatrix<f64>, out: &mut DMatrix<f64>) {
        for (c, &i) in self.independent.iter().enumerate() {
            out.column_mut(c).copy_from(&y.column(i));
        }
    }
}
