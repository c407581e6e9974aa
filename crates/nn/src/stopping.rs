//! Early stopping: the one rule every training loop of the workspace uses, and Tsuji & Ito's
//! generalization index (Eq. 18, `docs/papers.md`) as a score for it.

/// Eq. 18 of Tsuji & Ito: `G = (N/2) Σ_j log(2π (1/N) Σ_i e_ij²) + N L / 2`, from the
/// per-output sums of squared errors `sse` (one per output, `L` of them) over `n` samples.
///
/// On the data the gradient comes from it only falls as training goes on; as a stopping score
/// it is computed on data the gradient does not see (the paper's "modified cross-validation").
///
/// ```
/// let g = neuromotor_nn::generalization_index(&[0.5, 0.5], 10);
/// assert!((g - (10.0 * (std::f64::consts::TAU * 0.05).ln() + 10.0)).abs() < 1e-12);
/// ```
pub fn generalization_index(sse: &[f64], n: usize) -> f64 {
    let nf = n as f64;
    (nf / 2.0) * sse.iter().map(|v| (std::f64::consts::TAU * v / nf).ln()).sum::<f64>()
        + nf * sse.len() as f64 / 2.0
}

/// What [`EarlyStopping::observe`] makes of a score.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// A new minimum: keep these weights.
    Improved,
    /// No new minimum; go on.
    Continue,
    /// `patience` scores in a row without a new minimum, and this one neither: stop.
    Stop,
}

/// Keeps the minimum of a validation score and says when to stop: after a new minimum,
/// `patience` further non-improving scores are tolerated and the next one stops. A NaN score
/// never improves (so a run without validation data never stops early).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EarlyStopping {
    patience: usize,
    best: f64,
    best_iteration: Option<usize>,
    since: usize,
}

impl EarlyStopping {
    /// A rule with this patience (`usize::MAX`: never stop, only track the minimum).
    pub fn new(patience: usize) -> Self {
        EarlyStopping { patience, best: f64::INFINITY, best_iteration: None, since: 0 }
    }

    /// Records the score of iteration `iteration`.
    pub fn observe(&mut self, iteration: usize, score: f64) -> Verdict {
        if score < self.best {
            self.best = score;
            self.best_iteration = Some(iteration);
            self.since = 0;
            Verdict::Improved
        } else {
            self.since += 1;
            if self.since > self.patience {
                Verdict::Stop
            } else {
                Verdict::Continue
            }
        }
    }

    /// The lowest score so far (infinite before any).
    pub fn best(&self) -> f64 {
        self.best
    }

    /// The iteration of the lowest score, if any score improved.
    pub fn best_iteration(&self) -> Option<usize> {
        self.best_iteration
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stops_after_patience_non_improving_scores() {
        let mut s = EarlyStopping::new(2);
        assert_eq!(s.observe(0, 3.0), Verdict::Improved);
        assert_eq!(s.observe(1, 2.0), Verdict::Improved);
        assert_eq!(s.observe(2, 2.5), Verdict::Continue);
        assert_eq!(s.observe(3, 2.0), Verdict::Continue);
        assert_eq!(s.observe(4, 9.0), Verdict::Stop);
        assert_eq!(s.best_iteration(), Some(1));
        assert_eq!(s.best(), 2.0);
    }

    #[test]
    fn a_nan_score_never_improves() {
        let mut s = EarlyStopping::new(usize::MAX);
        assert_eq!(s.observe(0, f64::NAN), Verdict::Continue);
        assert_eq!(s.best_iteration(), None);
    }
}
