//! What a feedback-error-learning network sees: input features computed from the reference
//! motion (the preprocessed inputs of Newton & Xu's Table 1, the Tsuji–Ito products, or terms
//! of any arm's base regressor), evaluated each control tick without allocating
//! (docs/papers.md, Newton & Xu Table 1).

use nalgebra::{DMatrix, Vector3};
use neuromotor_robot::{regressor, BaseParameters, Chain, Workspace};

use crate::error::{ControlError, Result};

/// One input of a joint's network, evaluated on the reference `(q, q̇, q̈)`.
#[derive(Debug, Clone, Copy)]
pub enum Feature {
    /// `q̈_j`.
    Acc(usize),
    /// `q̇_j`.
    Vel(usize),
    /// `sgn(q̇_j)` (0 at rest).
    SignVel(usize),
    /// A named term of the state.
    Term {
        /// Label.
        name: &'static str,
        /// The term.
        f: fn(&[f64], &[f64], &[f64]) -> f64,
    },
    /// Entry `(row, col)` of the base regressor `Y_b(q, q̇, q̈)` of the evaluator's chain.
    Regressor(usize, usize),
}

impl Feature {
    /// A readable label.
    pub fn label(&self) -> String {
        match self {
            Feature::Acc(j) => format!("qdd{j}"),
            Feature::Vel(j) => format!("qd{j}"),
            Feature::SignVel(j) => format!("sgn(qd{j})"),
            Feature::Term { name, .. } => name.to_string(),
            Feature::Regressor(r, c) => format!("Y[{r},{c}]"),
        }
    }
}

/// Newton & Xu's Table 1: for each of the three joints, q̈, q̇, sgn q̇ of the joint and two
/// coupling terms of a lumped-mass rigid model.
pub fn newton_xu_features() -> Vec<Vec<Feature>> {
    use Feature::*;
    vec![
        vec![
            Acc(0),
            Vel(0),
            SignVel(0),
            Term { name: "sin²(q1)·qdd0", f: |q, _, a| q[1].sin().powi(2) * a[0] },
            Term {
                name: "sin(q1+q2)·(qd1+qd2)²",
                f: |q, v, _| (q[1] + q[2]).sin() * (v[1] + v[2]).powi(2),
            },
        ],
        vec![
            Acc(1),
            Vel(1),
            SignVel(1),
            Term { name: "sin(q2)·qd2²", f: |q, v, _| q[2].sin() * v[2] * v[2] },
            Term {
                name: "sin(q1+q2)·cos(q1)·qd0²",
                f: |q, v, _| (q[1] + q[2]).sin() * q[1].cos() * v[0] * v[0],
            },
        ],
        vec![
            Acc(2),
            Vel(2),
            SignVel(2),
            Term { name: "cos(q2)·qdd1", f: |q, _, a| q[2].cos() * a[1] },
            Term {
                name: "sin(q1)·cos(q1+q2)·qd0²",
                f: |q, v, _| q[1].sin() * (q[1] + q[2]).cos() * v[0] * v[0],
            },
        ],
    ]
}

/// For a horizontal 2-link arm (Tsuji–Ito): q̈, q̇, sgn q̇ of the joint and the coupling products
/// of its equation of motion (cos q2·q̈1, cos q2·q̈2, sin q2·q̇1², sin q2·q̇2², sin q2·q̇1 q̇2).
pub fn two_link_features() -> Vec<Vec<Feature>> {
    use Feature::*;
    let coupling = [
        Term { name: "cos(q1)·qdd0", f: |q, _, a| q[1].cos() * a[0] },
        Term { name: "cos(q1)·qdd1", f: |q, _, a| q[1].cos() * a[1] },
        Term { name: "sin(q1)·qd0²", f: |q, v, _| q[1].sin() * v[0] * v[0] },
        Term { name: "sin(q1)·qd1²", f: |q, v, _| q[1].sin() * v[1] * v[1] },
        Term { name: "sin(q1)·qd0·qd1", f: |q, v, _| q[1].sin() * v[0] * v[1] },
    ];
    (0..2)
        .map(|j| {
            let mut f = vec![Acc(j), Vel(j), SignVel(j), Acc(1 - j)];
            f.extend(coupling);
            f
        })
        .collect()
}

/// Features derived from any arm's model: for joint `j`, its q̈, q̇, sgn q̇ and every non-zero
/// column of row `j` of the base regressor.
pub fn regressor_features(chain: &Chain, gravity: &Vector3<f64>) -> Vec<Vec<Feature>> {
    let base = BaseParameters::compute(chain, gravity, 7);
    let n = chain.dof();
    let mut ws = Workspace::new(chain);
    let mut y = DMatrix::zeros(n, 10 * n);
    let mut used = vec![vec![false; base.count()]; n];
    // A column belongs to joint j's features if it is ever non-zero in row j.
    let lim = chain.position_limits();
    for s in 0..20 {
        let t = s as f64 * 0.37;
        let q: Vec<f64> = (0..n)
            .map(|i| (lim[i].0.max(-3.0) + lim[i].1.min(3.0)) / 2.0 + 0.7 * (t + i as f64).sin())
            .collect();
        let qd: Vec<f64> = (0..n).map(|i| (1.3 * t + 2.0 * i as f64).cos()).collect();
        let qdd: Vec<f64> = (0..n).map(|i| (0.7 * t - i as f64).sin()).collect();
        regressor(chain, &mut ws, &q, &qd, &qdd, gravity, &mut y).expect("sizes match");
        for (c, &col) in base.independent().iter().enumerate() {
            for j in 0..n {
                if y[(j, col)].abs() > 1e-12 {
                    used[j][c] = true;
                }
            }
        }
    }
    (0..n)
        .map(|j| {
            let mut f = vec![Feature::Acc(j), Feature::Vel(j), Feature::SignVel(j)];
            f.extend((0..base.count()).filter(|&c| used[j][c]).map(|c| Feature::Regressor(j, c)));
            f
        })
        .collect()
}

/// The arm model and buffers behind regressor features: chain, workspace, base parameters,
/// full and reduced regressor, gravity.
type RegressorModel = (Chain, Workspace, BaseParameters, DMatrix<f64>, DMatrix<f64>, Vector3<f64>);

/// Evaluates feature lists, holding the regressor buffers when a list needs them.
#[derive(Debug, Clone)]
pub struct FeatureEvaluator {
    features: Vec<Vec<Feature>>,
    model: Option<RegressorModel>,
}

impl FeatureEvaluator {
    /// For `features` (one list per joint); `chain` is needed for regressor features.
    pub fn new(features: Vec<Vec<Feature>>, chain: Option<(&Chain, Vector3<f64>)>) -> Result<Self> {
        let needs = features.iter().flatten().any(|f| matches!(f, Feature::Regressor(..)));
        let model = match (needs, chain) {
            (false, _) => None,
            (true, Some((c, g))) => {
                let n = c.dof();
                let base = BaseParameters::compute(c, &g, 7);
                let yb = DMatrix::zeros(n, base.count());
                Some((c.clone(), Workspace::new(c), base, DMatrix::zeros(n, 10 * n), yb, g))
            }
            (true, None) => {
                return Err(ControlError::Config {
                    field: "features".into(),
                    message: "regressor features need the arm's chain".into(),
                })
            }
        };
        Ok(FeatureEvaluator { features, model })
    }

    /// The feature lists.
    pub fn features(&self) -> &[Vec<Feature>] {
        &self.features
    }

    /// Prepares for evaluation at `(q, q̇, q̈)` (computes the regressor once if needed).
    pub fn prepare(&mut self, q: &[f64], qd: &[f64], qdd: &[f64]) {
        if let Some((chain, ws, base, y, yb, g)) = self.model.as_mut() {
            regressor(chain, ws, q, qd, qdd, g, y).expect("sizes match");
            base.reduce(y, yb);
        }
    }

    /// Feature `k` of joint `j` (after [`FeatureEvaluator::prepare`]).
    #[inline]
    pub fn value(&self, j: usize, k: usize, q: &[f64], qd: &[f64], qdd: &[f64]) -> f64 {
        match self.features[j][k] {
            Feature::Acc(i) => qdd[i],
            Feature::Vel(i) => qd[i],
            Feature::SignVel(i) => {
                if qd[i] > 1e-9 {
                    1.0
                } else if qd[i] < -1e-9 {
                    -1.0
                } else {
                    0.0
                }
            }
            Feature::Term { f, .. } => f(q, qd, qdd),
            Feature::Regressor(r, c) => self.model.as_ref().map_or(0.0, |m| m.4[(r, c)]),
        }
    }
}
