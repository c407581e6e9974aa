//! Deriving q̇ and q̈ from samples at a fixed step: central differences or Savitzky–Golay.

use nalgebra::{DMatrix, DVector};

use super::syntax;
use crate::error::{InvdynError, Result};

/// A filter that derives a time derivative from samples at a fixed step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Derivative {
    /// Central differences (one-sided at the ends of a trajectory); applied twice for q̈
    /// from q.
    Central,
    /// Savitzky–Golay: a least-squares polynomial of `order` over `window` (odd) samples,
    /// differentiated at each sample (the window shifts inward at the ends).
    SavitzkyGolay {
        /// Samples per window (odd, > order).
        window: usize,
        /// Polynomial order (≥ 2 for q̈ from q).
        order: usize,
    },
}

impl std::str::FromStr for Derivative {
    type Err = InvdynError;

    /// Parses `central` or `savgol:WINDOW:ORDER` (`savgol:WINDOW` has order 3).
    ///
    /// # Errors
    /// Anything else, an even window, or an order the window cannot hold.
    fn from_str(s: &str) -> Result<Self> {
        let bad = || {
            syntax(
                "--filter",
                format!("'{s}' is not 'central' or 'savgol:WINDOW[:ORDER]' (odd WINDOW > ORDER)"),
            )
        };
        if s == "central" {
            return Ok(Derivative::Central);
        }
        let rest = s.strip_prefix("savgol:").ok_or_else(bad)?;
        let mut it = rest.split(':');
        let window: usize = it.next().and_then(|v| v.parse().ok()).ok_or_else(bad)?;
        let order: usize = match it.next() {
            Some(v) => v.parse().map_err(|_| bad())?,
            None => 3,
        };
        if it.next().is_some() || window % 2 == 0 || window <= order || order < 1 {
            return Err(bad());
        }
        Ok(Derivative::SavitzkyGolay { window, order })
    }
}

impl Derivative {
    /// Checks that the filter can take the `k`-th derivative of a trajectory of `rows`
    /// samples: the Savitzky–Golay window must fit in it and its order reach `k`.
    ///
    /// # Errors
    /// A window longer than the trajectory, or an order below `k`, naming both.
    pub fn check(self, rows: usize, k: usize, trajectory: &str) -> Result<()> {
        if let Derivative::SavitzkyGolay { window, order } = self {
            if rows < window {
                return Err(syntax(
                    "--filter",
                    format!(
                        "the Savitzky–Golay window of {window} samples is longer than {trajectory} \
                         ({rows} samples); use a shorter window or central differences"
                    ),
                ));
            }
            if order < k {
                return Err(syntax(
                    "--filter",
                    format!(
                        "a Savitzky–Golay polynomial of order {order} has no derivative of order \
                         {k} (needed for {}); use order ≥ {k}",
                        if k == 2 { "qdd from q" } else { "qd from q" }
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The `k`-th derivative (1 or 2) of `v` sampled at the times `t` (increasing, not
    /// evenly spaced: a robot's stamps), into `out`. Central differences are the three-point
    /// formula of an uneven grid (exact for a parabola; on an even grid the same as
    /// [`Derivative::apply`]'s); Savitzky–Golay fits its polynomial to each window's own
    /// times.
    pub(super) fn apply_at(self, v: &[f64], t: &[f64], k: usize, out: &mut [f64]) {
        let n = v.len();
        match self {
            Derivative::Central => {
                if k == 2 {
                    let mut d1 = vec![0.0; n];
                    self.apply_at(v, t, 1, &mut d1);
                    self.apply_at(&d1, t, 1, out);
                    return;
                }
                if n < 2 {
                    out.fill(0.0);
                    return;
                }
                for i in 0..n {
                    out[i] = if i == 0 {
                        (v[1] - v[0]) / (t[1] - t[0])
                    } else if i == n - 1 {
                        (v[i] - v[i - 1]) / (t[i] - t[i - 1])
                    } else {
                        let (h1, h2) = (t[i] - t[i - 1], t[i + 1] - t[i]);
                        (-h2 / (h1 * (h1 + h2))) * v[i - 1]
                            + ((h2 - h1) / (h1 * h2)) * v[i]
                            + (h1 / (h2 * (h1 + h2))) * v[i + 1]
                    };
                }
            }
            Derivative::SavitzkyGolay { window, order } => {
                if n < window || order < k {
                    Derivative::Central.apply_at(v, t, k, out);
                    return;
                }
                let half = window / 2;
                for i in 0..n {
                    let start = i.saturating_sub(half).min(n - window);
                    // The window's times about sample i, scaled by its span (conditioning).
                    let scale = (t[start + window - 1] - t[start]) / (window - 1) as f64;
                    let vm = DMatrix::from_fn(window, order + 1, |r, c| {
                        ((t[start + r] - t[i]) / scale).powi(c as i32)
                    });
                    let seg = DVector::from_column_slice(&v[start..start + window]);
                    let c = (vm.transpose() * &vm)
                        .lu()
                        .solve(&(vm.transpose() * seg))
                        .unwrap_or_else(|| DVector::zeros(order + 1));
                    // At the sample itself (offset 0): only the k-th coefficient remains.
                    let fall: f64 = (1..=k).map(|x| x as f64).product();
                    out[i] = c[k] * fall / scale.powi(k as i32);
                }
            }
        }
    }

    /// The `k`-th derivative (1 or 2) of `v` sampled at step `dt`, into `out`.
    pub(super) fn apply(self, v: &[f64], dt: f64, k: usize, out: &mut [f64]) {
        let n = v.len();
        match self {
            Derivative::Central => {
                if k == 2 {
                    let mut d1 = vec![0.0; n];
                    self.apply(v, dt, 1, &mut d1);
                    self.apply(&d1, dt, 1, out);
                    return;
                }
                for i in 0..n {
                    let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                    out[i] = if b > a { (v[b] - v[a]) / ((b - a) as f64 * dt) } else { 0.0 };
                }
            }
            Derivative::SavitzkyGolay { window, order } => {
                if n < window || order < k {
                    // The caller checks the window against every trajectory first.
                    Derivative::Central.apply(v, dt, k, out);
                    return;
                }
                let half = window / 2;
                // Least-squares polynomial over the window: coefficients c = pinv(V) v; the
                // k-th derivative at offset t is Σ_j c_j j!/(j−k)! t^(j−k) / dt^k.
                let vm = DMatrix::from_fn(window, order + 1, |r, c| {
                    (r as f64 - half as f64).powi(c as i32)
                });
                let pinv = (vm.transpose() * &vm)
                    .try_inverse()
                    .map(|inv| inv * vm.transpose())
                    .expect("a Vandermonde matrix of distinct points has full rank");
                for i in 0..n {
                    let start = i.saturating_sub(half).min(n - window);
                    let t = i as f64 - (start + half) as f64;
                    let seg = DVector::from_column_slice(&v[start..start + window]);
                    let c = &pinv * seg;
                    let mut d = 0.0;
                    for j in k..=order {
                        let fall: f64 = ((j - k + 1)..=j).map(|x| x as f64).product();
                        d += c[j] * fall * t.powi((j - k) as i32);
                    }
                    out[i] = d / dt.powi(k as i32);
                }
            }
        }
    }
}
