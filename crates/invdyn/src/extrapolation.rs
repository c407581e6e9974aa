//! Where a model's inputs leave what it was trained on: per input, outside the training
//! range; jointly, farther (in Mahalanobis distance) from the training mean than any
//! training row. A model says nothing reliable there, and a user should know.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::error::{InvdynError, Result};
use crate::Samples;

/// The inputs a model was trained on, summarised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingRange {
    dof: usize,
    min: Vec<f64>,
    max: Vec<f64>,
    mean: Vec<f64>,
    /// The inverse of the (standardised, slightly regularised) covariance, row-major.
    precision: Vec<f64>,
    scale: Vec<f64>,
    /// The largest squared Mahalanobis distance of a training row.
    threshold: f64,
}

/// How many rows leave the training range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Extrapolation {
    /// Rows checked.
    pub rows: usize,
    /// Rows with at least one input outside its training range.
    pub outside_range: usize,
    /// Per input (`q1…, qd1…, qdd1…`), rows outside its training range.
    pub per_input: Vec<usize>,
    /// Rows farther from the training mean than every training row.
    pub beyond_distance: usize,
}

/// The name of input `k` of a `dof`-joint model: `q1…`, `qd1…`, `qdd1…`.
pub fn input_name(k: usize, dof: usize) -> String {
    let role = ["q", "qd", "qdd"][k / dof];
    format!("{role}{}", k % dof + 1)
}

impl Extrapolation {
    /// Whether any row leaves the training range.
    pub fn any(&self) -> bool {
        self.outside_range > 0 || self.beyond_distance > 0
    }

    /// Share of rows outside the per-input range.
    pub fn outside_share(&self) -> f64 {
        self.outside_range as f64 / self.rows.max(1) as f64
    }

    /// Share of rows beyond the training distance.
    pub fn beyond_share(&self) -> f64 {
        self.beyond_distance as f64 / self.rows.max(1) as f64
    }

    /// One sentence for people: the shares, and the inputs most often outside (`dof` joints).
    pub fn describe(&self, dof: usize) -> String {
        let mut worst: Vec<(usize, usize)> =
            self.per_input.iter().copied().enumerate().filter(|(_, n)| *n > 0).collect();
        worst.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        let names: Vec<String> = worst
            .iter()
            .take(4)
            .map(|(k, n)| {
                format!(
                    "{} {:.0} %",
                    input_name(*k, dof),
                    100.0 * *n as f64 / self.rows.max(1) as f64
                )
            })
            .collect();
        format!(
            "{:.1} % of {} rows outside the training range of an input{}; {:.1} % farther from \
             the training mean than any training row",
            100.0 * self.outside_share(),
            self.rows,
            if names.is_empty() { String::new() } else { format!(" ({})", names.join(", ")) },
            100.0 * self.beyond_share()
        )
    }
}

impl TrainingRange {
    /// The range of `data`'s inputs.
    ///
    /// # Errors
    /// No rows.
    pub fn of(data: &Samples) -> Result<Self> {
        let w = 3 * data.dof;
        let rows = data.len();
        if rows == 0 {
            return Err(InvdynError::TooFewRows { rows: 0, needed: "rows for a range".into() });
        }
        let (mean, scale) = crate::column_moments(&data.x, w);
        let mut min = vec![f64::INFINITY; w];
        let mut max = vec![f64::NEG_INFINITY; w];
        for r in 0..rows {
            for (k, v) in data.row(r).iter().enumerate() {
                min[k] = min[k].min(*v);
                max[k] = max[k].max(*v);
            }
        }
        let z = DMatrix::from_fn(rows, w, |r, c| (data.x[r * w + c] - mean[c]) / scale[c]);
        let mut cov = z.transpose() * &z / rows as f64;
        for k in 0..w {
            cov[(k, k)] += 1e-6;
        }
        let precision = cov.try_inverse().ok_or_else(|| InvdynError::Numerical {
            what: "training range",
            message: "the inputs' covariance cannot be inverted".into(),
        })?;
        let mut range = TrainingRange {
            dof: data.dof,
            min,
            max,
            mean,
            precision: precision.as_slice().to_vec(),
            scale,
            threshold: 0.0,
        };
        let mut buf = vec![0.0; w];
        range.threshold =
            (0..rows).map(|r| range.distance2(data.row(r), &mut buf)).fold(0.0, f64::max);
        Ok(range)
    }

    /// Checks the range's own sizes (a model file's).
    ///
    /// # Errors
    /// Sizes that do not agree with `dof`, or non-finite values.
    pub fn validate(&self) -> Result<()> {
        let w = 3 * self.dof;
        let ok = self.dof > 0
            && [self.min.len(), self.max.len(), self.mean.len(), self.scale.len()]
                .iter()
                .all(|&n| n == w)
            && self.precision.len() == w * w
            && self.threshold.is_finite()
            && self
                .min
                .iter()
                .chain(&self.max)
                .chain(&self.mean)
                .chain(&self.precision)
                .all(|v| v.is_finite())
            && self.scale.iter().all(|v| *v > 0.0 && v.is_finite());
        if ok {
            Ok(())
        } else {
            Err(InvdynError::InvalidModel {
                kind: "training range",
                message: format!("sizes or values do not fit {} joints", self.dof),
            })
        }
    }

    /// Joints of the inputs.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// `zᵀ P z` of the standardised row `z`, in `buf` (no allocation per row).
    fn distance2(&self, x: &[f64], buf: &mut [f64]) -> f64 {
        let w = 3 * self.dof;
        for c in 0..w {
            buf[c] = (x[c] - self.mean[c]) / self.scale[c];
        }
        (0..w)
            .map(|r| buf[r] * (0..w).map(|c| self.precision[r * w + c] * buf[c]).sum::<f64>())
            .sum()
    }

    /// How many rows of `x` (`rows × 3 dof`) leave the range.
    pub fn check(&self, x: &[f64]) -> Extrapolation {
        let w = 3 * self.dof;
        let rows = x.len() / w;
        let mut e =
            Extrapolation { rows, outside_range: 0, per_input: vec![0; w], beyond_distance: 0 };
        let mut buf = vec![0.0; w];
        for r in 0..rows {
            let row = &x[r * w..(r + 1) * w];
            let mut out = false;
            for k in 0..w {
                if row[k] < self.min[k] || row[k] > self.max[k] {
                    e.per_input[k] += 1;
                    out = true;
                }
            }
            e.outside_range += usize::from(out);
            e.beyond_distance += usize::from(self.distance2(row, &mut buf) > self.threshold);
        }
        e
    }
}
