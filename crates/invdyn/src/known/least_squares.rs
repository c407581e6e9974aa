//! The least-squares start: the known weights that fit the data, or an error naming the
//! parameters the data cannot identify.

use nalgebra::{DMatrix, DVector};

use super::{Inner, KnownLayer, Tying};
use crate::error::{InvdynError, Result};
use crate::regression::{solve, Regularization, Select};
use crate::Samples;

impl KnownLayer {
    /// Data of this layer's joints and outputs.
    fn check_data(&self, data: &Samples) -> Result<()> {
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
        Ok(())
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
        self.check_data(data)?;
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

/// One regression of a layer's weights: a design, its targets, and where each solution
/// lands among the weights ψ (`[column][target]`).
struct Problem {
    a: faer::Mat<f64>,
    b: faer::Mat<f64>,
    slots: Vec<Vec<usize>>,
}

/// The known weights fitted by regularised least squares.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RegularizedFit {
    /// The trainable parameters θ.
    pub theta: Vec<f64>,
    /// The regularisation per regression (per output for free weights; one when tied).
    pub choices: Vec<Regularization>,
    /// The largest condition number of the unit-RMS designs.
    pub condition: f64,
}

impl KnownLayer {
    /// The regressions whose solutions are ψ: one for the generic layer (all outputs share
    /// its design), one per output for the free rigid-body units, one stacked for the tied
    /// weights.
    fn problems(&self, data: &Samples) -> Result<Vec<Problem>> {
        self.check_data(data)?;
        let rows = data.len();
        let (w, nout, dl) = (self.width(), self.outputs(), self.design_len());
        let mut lw = self.workspace();
        let mut designs = vec![0.0; rows * dl];
        for r in 0..rows {
            self.design(&mut lw, data.row(r), &mut designs[r * dl..(r + 1) * dl]);
        }
        let y = |r: usize, o: usize| data.y[r * nout + o];
        Ok(match &self.inner {
            Inner::Generic { names, .. } => {
                let g = names.len();
                vec![Problem {
                    a: faer::Mat::from_fn(rows, g, |r, c| designs[r * dl + c]),
                    b: faer::Mat::from_fn(rows, nout, &y),
                    slots: (0..g).map(|c| (0..nout).map(|o| o * g + c).collect()).collect(),
                }]
            }
            _ if self.per_unit() => (0..nout)
                .filter_map(|o| {
                    let units: Vec<usize> = (0..w).filter(|&u| self.unit_output(u) == o).collect();
                    (!units.is_empty()).then(|| Problem {
                        a: faer::Mat::from_fn(rows, units.len(), |r, c| designs[r * dl + units[c]]),
                        b: faer::Mat::from_fn(rows, 1, |r, _| y(r, o)),
                        slots: units.iter().map(|&u| vec![u]).collect(),
                    })
                })
                .collect(),
            _ => vec![Problem {
                a: faer::Mat::from_fn(rows * nout, w, |i, k| {
                    designs[(i / nout) * dl + (i % nout) * w + k]
                }),
                b: faer::Mat::from_fn(rows * nout, 1, |i, _| y(i / nout, i % nout)),
                slots: (0..w).map(|k| vec![k]).collect(),
            }],
        })
    }

    /// Regularised least squares: ridge or truncated SVD per regression, chosen on
    /// `validation` (generalised cross-validation without it), or `fixed` (a refit with
    /// choices made before). The physical tyings lift the base weights as
    /// [`KnownLayer::least_squares`] does.
    ///
    /// # Errors
    /// Data of the wrong width, no rows, non-finite values, or `fixed` of the wrong length.
    pub fn regularized(
        &self,
        data: &Samples,
        validation: Option<&Samples>,
        fixed: Option<&[Regularization]>,
    ) -> Result<RegularizedFit> {
        let problems = self.problems(data)?;
        let val = match validation.filter(|v| !v.is_empty()) {
            Some(v) if fixed.is_none() => Some(self.problems(v)?),
            _ => None,
        };
        if let Some(f) = fixed {
            let want: usize = problems.iter().map(|p| p.b.ncols()).sum();
            if f.len() != want {
                return Err(InvdynError::Mismatch {
                    what: "regularisation",
                    message: format!("{} choices for {want} regressions", f.len()),
                });
            }
        }
        let mut psi = vec![0.0; self.width()];
        let (mut choices, mut condition) = (Vec::new(), 0.0f64);
        let mut used = 0;
        for (i, p) in problems.iter().enumerate() {
            let select = match (fixed, &val) {
                (Some(f), _) => Select::Fixed(&f[used..used + p.b.ncols()]),
                (None, Some(v)) => Select::Validation(v[i].a.as_ref(), v[i].b.as_ref()),
                (None, None) => Select::Gcv,
            };
            used += p.b.ncols();
            let solved = solve(p.a.as_ref(), p.b.as_ref(), select)?;
            for (c, slots) in p.slots.iter().enumerate() {
                for (t, &u) in slots.iter().enumerate() {
                    psi[u] = solved.weights[(c, t)];
                }
            }
            condition = condition.max(solved.condition);
            choices.extend(solved.choices);
        }
        let theta = match (&self.inner, self.spec.tying) {
            (Inner::Rigid(r), Tying::Physical) => r.lift(&psi),
            (Inner::Rigid(r), Tying::Consistent) => r.standard_to_consistent(&r.lift(&psi)),
            _ => psi,
        };
        Ok(RegularizedFit { theta, choices, condition })
    }
}
