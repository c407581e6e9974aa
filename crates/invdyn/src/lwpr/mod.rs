//! Locally weighted projection regression (LWPR; Vijayakumar, D'Souza & Schaal, *Neural
//! Computation* 17, 2005): the standard on-line learner of inverse dynamics.
//!
//! Each output has its own receptive fields, each a Gaussian window
//! `w = exp(−½ (x − c)ᵀ D (x − c))` over the standardised inputs (`D = MᵀM`, diagonal here)
//! holding a local linear model fitted by incremental partial least squares: projections
//! `s_r = u_rᵀ x_res` on directions learned from the data, a regression `β_r` per
//! projection, the inputs deflated along `p_r` (the paper's Table 3). Everything is a
//! sufficient statistic under forgetting `λ` (rising from `init_lambda` toward
//! `final_lambda`), so one row updates it in `O(fields × projections × inputs)`. A field is
//! added where no field is active above `w_gen` (copying the nearest field's metric when it is
//! trusted); a projection is added when it would cut the field's leave-one-out error below
//! `add_threshold` of the previous; each field's metric follows the gradient of its
//! leave-one-out cost with a smoothness penalty (Table 4, the diagonal case without
//! second-order meta-learning — the paper's and its library's default). The prediction is
//! the activation-weighted mean of the trusted fields' local predictions.
//!
//! As a `fit` method ([`Lwpr::fit`]) it passes over the training rows in a seeded random order,
//! keeping the pass of least validation error; in the loop ([`Lwpr::update_row`]) it learns
//! from each row as it comes, allocation-free once [`Lwpr::reserve`] has made its fields.

mod field;

use rand::seq::SliceRandom;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::error::{config, InvdynError, Result};
use crate::Samples;
use field::Field;

/// Settings of LWPR (the defaults are the library's, in standardised input units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LwprSpec {
    /// A new field's distance metric, per input, times the number of inputs (so that a field
    /// spans a similar share of the data whatever the dimension); 0 chooses on validation.
    pub init_d: f64,
    /// The learning rate of the distance metric.
    pub init_alpha: f64,
    /// The smoothness penalty on the metric (divided by the inputs).
    pub penalty: f64,
    /// A row activating no field above this makes a new field.
    pub w_gen: f64,
    /// Forgetting factor of a new field.
    pub init_lambda: f64,
    /// The forgetting factor it rises toward.
    pub final_lambda: f64,
    /// How fast it rises (`λ ← τ λ + (1 − τ) λ_final`).
    pub tau_lambda: f64,
    /// A projection is added when the leave-one-out error of the last is below this share of
    /// the one before.
    pub add_threshold: f64,
    /// Projections per field at most.
    pub max_projections: usize,
    /// Fields per output at most.
    pub max_fields: usize,
    /// Whether the distance metrics learn.
    pub update_d: bool,
    /// Passes over the training rows of a batch fit (the pass of least validation error kept).
    pub passes: usize,
    /// Seed of the passes' row order.
    pub seed: u64,
}

impl Default for LwprSpec {
    fn default() -> Self {
        LwprSpec {
            init_d: 0.0,
            init_alpha: 0.05,
            penalty: 1e-6,
            w_gen: 0.2,
            init_lambda: 0.999,
            final_lambda: 0.99999,
            tau_lambda: 0.9999,
            add_threshold: 0.5,
            max_projections: 8,
            max_fields: 600,
            update_d: true,
            passes: 4,
            seed: 1,
        }
    }
}

impl LwprSpec {
    fn check(&self) -> Result<()> {
        let ok = |ok: bool, field: &'static str, m: &str| {
            if ok {
                Ok(())
            } else {
                Err(config(field, format!("lwpr: {m}")))
            }
        };
        ok(self.init_d >= 0.0 && self.init_d.is_finite(), "init_d", "must be finite and ≥ 0")?;
        ok(self.init_alpha >= 0.0 && self.init_alpha.is_finite(), "init_alpha", "must be ≥ 0")?;
        ok(self.penalty >= 0.0 && self.penalty.is_finite(), "penalty", "must be ≥ 0")?;
        ok(self.w_gen > 0.0 && self.w_gen < 1.0, "w_gen", "must be in (0, 1)")?;
        for (v, f) in [(self.init_lambda, "init_lambda"), (self.final_lambda, "final_lambda")] {
            ok(v > 0.0 && v < 1.0, f, "must be in (0, 1)")?;
        }
        ok(self.tau_lambda >= 0.0 && self.tau_lambda < 1.0, "tau_lambda", "must be in [0, 1)")?;
        ok(self.add_threshold > 0.0 && self.add_threshold < 1.0, "add_threshold", "in (0, 1)")?;
        ok(self.max_projections >= 1, "max_projections", "must be at least 1")?;
        ok(self.max_fields >= 1, "max_fields", "must be at least 1")?;
        ok(self.passes >= 1, "passes", "must be at least 1")
    }
}

/// The fields of one output.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Output {
    fields: Vec<Field>,
    /// Made fields not yet used, so that adding one allocates nothing ([`Lwpr::reserve`]).
    #[serde(skip)]
    spare: Vec<Field>,
}

/// A fitted LWPR model: per output, its receptive fields.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "LwprFile")]
pub struct Lwpr {
    dof: usize,
    outputs: usize,
    spec: LwprSpec,
    x_mean: Vec<f64>,
    x_scale: Vec<f64>,
    y_mean: Vec<f64>,
    y_scale: Vec<f64>,
    per_output: Vec<Output>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LwprFile {
    dof: usize,
    outputs: usize,
    spec: LwprSpec,
    x_mean: Vec<f64>,
    x_scale: Vec<f64>,
    y_mean: Vec<f64>,
    y_scale: Vec<f64>,
    per_output: Vec<Output>,
}

impl TryFrom<LwprFile> for Lwpr {
    type Error = String;
    fn try_from(f: LwprFile) -> std::result::Result<Self, String> {
        let din = 3 * f.dof;
        if f.dof == 0 || f.outputs == 0 {
            return Err("dof and outputs must be ≥ 1".into());
        }
        f.spec.check().map_err(|e| e.to_string())?;
        for (name, v, len) in [
            ("x_mean", &f.x_mean, din),
            ("x_scale", &f.x_scale, din),
            ("y_mean", &f.y_mean, f.outputs),
            ("y_scale", &f.y_scale, f.outputs),
        ] {
            if v.len() != len || v.iter().any(|x| !x.is_finite()) {
                return Err(format!("{name}: {} values, {len} finite wanted", v.len()));
            }
        }
        if f.x_scale.iter().chain(&f.y_scale).any(|s| *s <= 0.0) {
            return Err("scales must be positive".into());
        }
        if f.per_output.len() != f.outputs {
            return Err(format!(
                "{} outputs of fields for {} outputs",
                f.per_output.len(),
                f.outputs
            ));
        }
        for o in &f.per_output {
            if o.fields.len() > f.spec.max_fields {
                return Err(format!("{} fields, more than max_fields", o.fields.len()));
            }
            for fl in &o.fields {
                fl.validate(din, f.spec.max_projections)?;
            }
        }
        Ok(Lwpr {
            dof: f.dof,
            outputs: f.outputs,
            spec: f.spec,
            x_mean: f.x_mean,
            x_scale: f.x_scale,
            y_mean: f.y_mean,
            y_scale: f.y_scale,
            per_output: f.per_output,
        })
    }
}

/// Buffers of [`Lwpr::predict_row`] and [`Lwpr::update_row`].
#[derive(Debug, Clone)]
pub struct LwprScratch {
    x: Vec<f64>,
    parent: Vec<f64>,
    field: field::Scratch,
}

/// What one pass of a batch fit did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LwprPass {
    /// Fields over all outputs after the pass.
    pub fields: usize,
    /// Mean validation nMSE after the pass (NaN without validation rows).
    pub validation: f64,
}

impl Lwpr {
    /// An empty model of `dof` joints and `outputs` outputs whose inputs and targets are
    /// standardised by `scale` (the rows it will learn from, or rows like them).
    ///
    /// # Errors
    /// A setting out of range, or no rows to standardise by.
    pub fn new(spec: LwprSpec, scale: &Samples) -> Result<Self> {
        spec.check()?;
        if scale.is_empty() {
            return Err(InvdynError::TooFewRows { rows: 0, needed: "rows to scale by".into() });
        }
        let din = 3 * scale.dof;
        let (x_mean, x_scale) = crate::column_moments(&scale.x, din);
        let (y_mean, y_scale) = crate::column_moments(&scale.y, scale.outputs);
        let spec = LwprSpec { init_d: if spec.init_d > 0.0 { spec.init_d } else { 1.0 }, ..spec };
        Ok(Lwpr {
            dof: scale.dof,
            outputs: scale.outputs,
            spec,
            x_mean,
            x_scale,
            y_mean,
            y_scale,
            per_output: (0..scale.outputs)
                .map(|_| Output { fields: Vec::new(), spare: Vec::new() })
                .collect(),
        })
    }

    /// Fits on `train` by passes in a seeded random order, keeping the pass of least mean
    /// validation nMSE (every pass without validation rows); with `init_d` 0, the metric of
    /// 1, 4 or 16 (times the inputs) of least validation error.
    ///
    /// # Errors
    /// Settings out of range, no rows.
    pub fn fit(
        spec: LwprSpec,
        train: &Samples,
        validation: Option<&Samples>,
    ) -> Result<(Self, Vec<LwprPass>)> {
        let grid: Vec<f64> = match (spec.init_d, validation) {
            (d, _) if d > 0.0 => vec![d],
            (_, Some(_)) => vec![4.0, 16.0, 64.0, 256.0],
            (_, None) => vec![4.0],
        };
        let mut best: Option<(f64, Lwpr, Vec<LwprPass>)> = None;
        for d in grid {
            let (m, passes) = Self::fit_metric(LwprSpec { init_d: d, ..spec }, train, validation)?;
            let score = passes.iter().map(|p| p.validation).fold(f64::INFINITY, f64::min);
            let score = if score.is_nan() { 0.0 } else { score };
            if best.as_ref().is_none_or(|(s, ..)| score < *s) {
                best = Some((score, m, passes));
            }
        }
        let (_, m, passes) = best.expect("a metric");
        Ok((m, passes))
    }

    /// One metric's passes.
    fn fit_metric(
        spec: LwprSpec,
        train: &Samples,
        validation: Option<&Samples>,
    ) -> Result<(Self, Vec<LwprPass>)> {
        let mut m = Lwpr::new(spec, train)?;
        let mut order: Vec<usize> = (0..train.len()).collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(spec.seed);
        let mut s = m.scratch();
        let mut passes = Vec::new();
        let mut kept: Option<(f64, Lwpr)> = None;
        for _ in 0..spec.passes {
            order.shuffle(&mut rng);
            for &r in &order {
                m.update_row(train.row(r), train.target(r), &mut s);
            }
            let val = match validation.filter(|v| !v.is_empty()) {
                Some(v) => {
                    let p = m.predict(&v.x)?;
                    let e = crate::nmse(&v.y, &p, v.outputs);
                    e.iter().sum::<f64>() / e.len() as f64
                }
                None => f64::NAN,
            };
            passes.push(LwprPass { fields: m.fields(), validation: val });
            if val.is_nan() || kept.as_ref().is_none_or(|(k, _)| val < *k) {
                kept = Some((if val.is_nan() { 0.0 } else { val }, m.clone()));
            }
        }
        Ok((kept.expect("a pass").1, passes))
    }

    /// Joints of the inputs.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Outputs per row.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// The settings (with the metric chosen).
    pub fn spec(&self) -> &LwprSpec {
        &self.spec
    }

    /// Receptive fields over all outputs.
    pub fn fields(&self) -> usize {
        self.per_output.iter().map(|o| o.fields.len()).sum()
    }

    /// Makes every output's fields up to `max_fields` ahead, so that
    /// [`Lwpr::update_row`] allocates nothing afterwards.
    pub fn reserve(&mut self) {
        let (din, r) = (3 * self.dof, self.spec.max_projections);
        for o in &mut self.per_output {
            let want = self.spec.max_fields.saturating_sub(o.fields.len());
            o.fields.reserve(want);
            while o.spare.len() < want {
                o.spare.push(Field::blank(din, r));
            }
        }
    }

    /// Buffers for single rows.
    pub fn scratch(&self) -> LwprScratch {
        let din = 3 * self.dof;
        LwprScratch {
            x: vec![0.0; din],
            parent: vec![0.0; din],
            field: field::Scratch::new(din, self.spec.max_projections),
        }
    }

    fn standardise(&self, row: &[f64], x: &mut [f64]) {
        for (i, v) in x.iter_mut().enumerate() {
            *v = (row[i] - self.x_mean[i]) / self.x_scale[i];
        }
    }

    /// The prediction of one row `(q, q̇, q̈)` into `out`, allocation-free; the lengths are
    /// the caller's to check.
    pub fn predict_row(&self, row: &[f64], s: &mut LwprScratch, out: &mut [f64]) {
        self.standardise(row, &mut s.x);
        for (o, t) in out.iter_mut().enumerate() {
            let (mut num, mut den) = (0.0, 0.0);
            for f in &self.per_output[o].fields {
                if let Some((w, y)) = f.predict(&s.x, &mut s.field) {
                    num += w * y;
                    den += w;
                }
            }
            let y = if den > 0.0 { num / den } else { 0.0 };
            *t = self.y_mean[o] + self.y_scale[o] * y;
        }
    }

    /// Predictions for every row of `x`.
    ///
    /// # Errors
    /// `x` not a whole number of rows.
    pub fn predict(&self, x: &[f64]) -> Result<Vec<f64>> {
        let din = 3 * self.dof;
        let rows = crate::samples::input_rows(x, self.dof)?;
        let mut out = vec![0.0; rows * self.outputs];
        let mut s = self.scratch();
        for (row, o) in x.chunks_exact(din).zip(out.chunks_exact_mut(self.outputs)) {
            self.predict_row(row, &mut s, o);
        }
        Ok(out)
    }

    /// Learns from one row `(q, q̇, q̈) → y`: every active field updated, a field added where
    /// none is active enough (up to `max_fields`). Allocation-free after [`Lwpr::reserve`]
    /// (a field beyond the reserve is made). Non-finite rows are skipped.
    pub fn update_row(&mut self, row: &[f64], y: &[f64], s: &mut LwprScratch) {
        if row.iter().chain(y).any(|v| !v.is_finite()) {
            return;
        }
        self.standardise(row, &mut s.x);
        let (din, spec) = (3 * self.dof, self.spec);
        for (o, out) in self.per_output.iter_mut().enumerate() {
            let yo = (y[o] - self.y_mean[o]) / self.y_scale[o];
            let mut most: Option<(f64, usize)> = None;
            for (k, f) in out.fields.iter_mut().enumerate() {
                let w = f.update(&spec, &s.x, yo, &mut s.field);
                if most.is_none_or(|(m, _)| w > m) {
                    most = Some((w, k));
                }
            }
            let w_max = most.map_or(0.0, |m| m.0);
            if w_max <= spec.w_gen && out.fields.len() < spec.max_fields {
                let parent = most.filter(|&(w, k)| w > 0.1 * spec.w_gen && out.fields[k].trusted());
                if let Some((_, k)) = parent {
                    s.parent.copy_from_slice(out.fields[k].metric());
                }
                let mut f =
                    out.spare.pop().unwrap_or_else(|| Field::blank(din, spec.max_projections));
                f.start(&spec, &s.x, yo, parent.map(|_| &s.parent[..]));
                out.fields.push(f);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wave(rows: usize, seed: u64) -> Samples {
        use rand::Rng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for _ in 0..rows {
            let r: [f64; 3] = [
                rng.random_range(-2.0..2.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ];
            y.push((2.0 * r[0]).sin() + 0.5 * r[1] * r[0] + 0.3 * r[2]);
            x.extend(r);
        }
        Samples { dof: 1, outputs: 1, x, y }
    }

    #[test]
    fn lwpr_learns_a_nonlinear_function_and_adds_fields_on_line() {
        let (train, val) = (wave(3000, 1), wave(500, 2));
        let spec = LwprSpec { init_d: 64.0, passes: 3, ..LwprSpec::default() };
        let (m, passes) = Lwpr::fit(spec, &train, Some(&val)).unwrap();
        let e = crate::nmse(&val.y, &m.predict(&val.x).unwrap(), 1)[0];
        assert!(e < 0.01, "validation nMSE {e}");
        assert!(passes.len() == 3 && m.fields() > 10, "{passes:?}");
        // Without the metric choice on validation the same seed gives the same model.
        let (again, _) = Lwpr::fit(spec, &train, Some(&val)).unwrap();
        assert_eq!(m.predict(&val.x).unwrap(), again.predict(&val.x).unwrap());
        // A field added on-line where no field is active.
        let mut on = m.clone();
        let before = on.fields();
        let mut s = on.scratch();
        on.update_row(&[9.0, 9.0, 9.0], &[0.0], &mut s);
        assert_eq!(on.fields(), before + 1);
        on.update_row(&[f64::NAN, 0.0, 0.0], &[0.0], &mut s);
        assert_eq!(on.fields(), before + 1, "a non-finite row is skipped");
    }
}
