//! The likelihood's dense algebra in buffers kept from one evaluation to the next.
//!
//! An L-BFGS fit evaluates the likelihood a few hundred times on the same rows: each time a
//! Gram matrix, its Cholesky factor and the inverse, three `n × n` matrices and faer's `n × n`
//! scratch. Allocated afresh each time (what `Mat::llt` and `Llt::inverse` do), every page of
//! them is a page fault, and on one thread those faults took a quarter of a fit's time
//! (measured: `fit --method gp` on 700 rows, 1.4 s of system time in 5.7 s). [`Factor`] runs
//! faer's same routines (`cholesky_in_place`, `llt::solve`, `llt::inverse`, with the same
//! parallelism and parameters) in buffers it keeps: the same numbers, without the faults.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt;
use faer::{get_global_parallelism, Conj, Mat, MatMut, MatRef};

use crate::error::{InvdynError, Result};

/// Buffers for the factor and inverse of one `n × n` kernel matrix at a time.
pub(crate) struct Factor {
    l: Mat<f64>,
    inv: Mat<f64>,
    mem: MemBuffer,
    diag: Vec<f64>,
}

impl Factor {
    /// Sized for `n × n` matrices.
    pub(crate) fn new(n: usize) -> Factor {
        let par = get_global_parallelism();
        let req = llt::factor::cholesky_in_place_scratch::<f64>(n, par, Default::default())
            .or(llt::inverse::inverse_scratch::<f64>(n, par));
        Factor {
            l: Mat::zeros(n, n),
            inv: Mat::zeros(n, n),
            mem: MemBuffer::new(req),
            diag: vec![],
        }
    }

    /// The lower Cholesky factor of `a`, with diagonal jitter (1e-10 … 1e-4 of the mean
    /// diagonal) while it is not positive definite — [`super::cholesky_with_jitter`]'s steps
    /// and numbers, `a` left as it was.
    pub(crate) fn factor(&mut self, a: MatRef<'_, f64>) -> Result<()> {
        let n = a.nrows();
        assert!(a.ncols() == n && self.l.nrows() == n, "sized for this matrix");
        let par = get_global_parallelism();
        self.diag.clear();
        self.diag.extend((0..n).map(|i| a[(i, i)]));
        let mean_diag = self.diag.iter().sum::<f64>() / n.max(1) as f64;
        let mut added = 0.0;
        for k in 0..=6 {
            // As `Llt::new`: a zeroed matrix, the lower triangle copied in, factored in place,
            // the upper triangle zeroed.
            self.l.fill(0.0);
            self.l.copy_from_triangular_lower(a);
            for (i, d) in self.diag.iter().enumerate() {
                self.l[(i, i)] = *d;
            }
            let stack = MemStack::new(&mut self.mem);
            let done = llt::factor::cholesky_in_place(
                self.l.as_mut(),
                Default::default(),
                par,
                stack,
                Default::default(),
            );
            if done.is_ok() {
                zero_upper(self.l.as_mut());
                return Ok(());
            }
            let jitter = mean_diag.abs().max(1e-300) * 10f64.powi(-10 + k);
            for d in &mut self.diag {
                *d += jitter - added;
            }
            added = jitter;
        }
        Err(InvdynError::Numerical {
            what: "Gaussian process",
            message: "the kernel matrix is not positive definite, even with jitter".into(),
        })
    }

    /// The factor of the last [`Factor::factor`].
    pub(crate) fn l(&self) -> MatRef<'_, f64> {
        self.l.as_ref()
    }

    /// `rhs ← K⁻¹ rhs` (`Llt::solve`'s steps).
    pub(crate) fn solve_in_place(&mut self, rhs: MatMut<'_, f64>) {
        let stack = MemStack::new(&mut self.mem);
        llt::solve::solve_in_place_with_conj(
            self.l.as_ref(),
            Conj::No,
            rhs,
            get_global_parallelism(),
            stack,
        );
    }

    /// `K⁻¹`, symmetric (`Llt::inverse`'s steps).
    pub(crate) fn inverse(&mut self) -> &Mat<f64> {
        self.inv.fill(0.0);
        let stack = MemStack::new(&mut self.mem);
        llt::inverse::inverse(self.inv.as_mut(), self.l.as_ref(), get_global_parallelism(), stack);
        let n = self.inv.nrows();
        for j in 0..n {
            for i in 0..j {
                self.inv[(i, j)] = self.inv[(j, i)];
            }
        }
        &self.inv
    }
}

fn zero_upper(mut l: MatMut<'_, f64>) {
    for j in 1..l.ncols() {
        for i in 0..j {
            l[(i, j)] = 0.0;
        }
    }
}
