//! Sparse direct solvers over faer with the symbolic analysis done once.
//!
//! [`SparseLu`] (partial pivoting, COLAMD ordering, supernodal when it pays)
//! and [`SparseCholesky`] (AMD ordering) analyse the pattern at construction
//! and keep the numeric factors and all scratch memory between
//! factorizations: a refactorization with new values on the same pattern
//! allocates nothing once the first one has sized the buffers.
//!
//! [`SparseLu`] can also keep its factors in single precision
//! ([`FactorPrecision::Single`], [`SparseLu::with_precision`]): the values are
//! rounded to `f32` before the numeric factorization and each solve rounds the
//! right-hand side, runs the triangular solves in `f32` and returns `f64`. The
//! result is the solution of a matrix perturbed by about `1e-7` relative: not a
//! direct solver any more, but a preconditioner (or the factors of a modified
//! Newton iteration) whose triangular solves stream half the bytes. Measured on the
//! 33 813-unknown flow-like benchmark system (`examples/lu_precision_study.rs`):
//! solve 15 ms against 34 ms, factorization 0.30 s against 0.40 s, relative
//! residual of the solution 1.8e-7 against 3.6e-16.

use crate::error::{FemError, Result};
use crate::sparse::SparsityPattern;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
};
use faer::sparse::linalg::lu::{
    factorize_symbolic_lu, LuRef, LuSymbolicParams, NumericLu, SymbolicLu,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use std::sync::Arc;

fn par() -> Par {
    let n = rayon::current_num_threads();
    if n > 1 {
        Par::rayon(n)
    } else {
        Par::Seq
    }
}

fn symbolic_ref(p: &SparsityPattern) -> SymbolicSparseColMatRef<'_, usize> {
    // SAFETY: SparsityPattern guarantees sorted, unique, in-range row indices and
    // consistent column pointers (checked at construction).
    unsafe { SymbolicSparseColMatRef::new_unchecked(p.n(), p.n(), p.col_ptr(), None, p.row_idx()) }
}

fn check_values(pattern: &SparsityPattern, values: &[f64]) -> Result<()> {
    if values.len() != pattern.nnz() {
        return Err(FemError::InvalidInput(format!(
            "{} matrix values given for a pattern of {} entries",
            values.len(),
            pattern.nnz()
        )));
    }
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(FemError::LinearSolver(format!(
            "matrix entry {k} is not finite ({})",
            values[k]
        )));
    }
    Ok(())
}

fn check_solve(factorized: bool, n: usize, rhs: &[f64]) -> Result<()> {
    if !factorized {
        return Err(FemError::LinearSolver(
            "solve called before a successful factorization".into(),
        ));
    }
    if rhs.len() != n {
        return Err(FemError::InvalidInput(format!(
            "right-hand side of length {} for a system of {n} unknowns",
            rhs.len()
        )));
    }
    Ok(())
}

/// Floating-point precision in which [`SparseLu`] stores its factors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FactorPrecision {
    /// `f64` factors: a direct solver.
    #[default]
    Double,
    /// `f32` factors: solves accurate to about `1e-7` relative, for preconditioning
    /// and modified Newton (see the module documentation).
    Single,
}

/// Numeric factors in the chosen precision, with the `f32` copies of the values and
/// the right-hand side (kept, so nothing is allocated per call).
enum LuFactors {
    Double(NumericLu<usize, f64>),
    Single {
        numeric: NumericLu<usize, f32>,
        values: Vec<f32>,
        rhs: Vec<f32>,
    },
}

/// Sparse LU with partial pivoting; symbolic analysis once, numeric refactorization reused.
pub struct SparseLu {
    pattern: Arc<SparsityPattern>,
    symbolic: SymbolicLu<usize>,
    factors: LuFactors,
    factor_mem: MemBuffer,
    solve_mem: MemBuffer,
    factorized: bool,
    /// Factorize and solve on the calling thread only (see [`SparseLu::set_sequential`]).
    sequential: bool,
}

impl SparseLu {
    /// Analyses `pattern` (fill-reducing ordering and symbolic structure); `f64` factors.
    pub fn new(pattern: Arc<SparsityPattern>) -> Result<Self> {
        Self::with_precision(pattern, FactorPrecision::Double)
    }

    /// As [`SparseLu::new`], with the factors kept in `precision`.
    pub fn with_precision(
        pattern: Arc<SparsityPattern>,
        precision: FactorPrecision,
    ) -> Result<Self> {
        let symbolic = factorize_symbolic_lu(symbolic_ref(&pattern), LuSymbolicParams::default())
            .map_err(|e| FemError::LinearSolver(format!("symbolic LU failed: {e:?}")))?;
        let p = par();
        let (freq, sreq, factors) = match precision {
            FactorPrecision::Double => (
                symbolic.factorize_numeric_lu_scratch::<f64>(p, Default::default()),
                symbolic.solve_in_place_scratch::<f64>(1, p),
                LuFactors::Double(NumericLu::new()),
            ),
            FactorPrecision::Single => (
                symbolic.factorize_numeric_lu_scratch::<f32>(p, Default::default()),
                symbolic.solve_in_place_scratch::<f32>(1, p),
                LuFactors::Single {
                    numeric: NumericLu::new(),
                    values: vec![0.0; pattern.nnz()],
                    rhs: vec![0.0; pattern.n()],
                },
            ),
        };
        let alloc = |r: StackReq| {
            MemBuffer::try_new(r).map_err(|_| FemError::LinearSolver("out of memory".into()))
        };
        Ok(SparseLu {
            factor_mem: alloc(freq)?,
            solve_mem: alloc(sreq)?,
            pattern,
            symbolic,
            factors,
            factorized: false,
            sequential: false,
        })
    }

    /// Runs factorizations and solves on the calling thread (`true`) instead of the
    /// Rayon pool (the default): for several solvers working side by side, e.g. the
    /// two subdomains of [`crate::split_lu::SplitLu`].
    pub fn set_sequential(&mut self, sequential: bool) {
        self.sequential = sequential;
    }

    fn par(&self) -> Par {
        if self.sequential {
            Par::Seq
        } else {
            par()
        }
    }

    /// The precision of the factors.
    pub fn precision(&self) -> FactorPrecision {
        match self.factors {
            LuFactors::Double(_) => FactorPrecision::Double,
            LuFactors::Single { .. } => FactorPrecision::Single,
        }
    }

    /// The pattern this solver was analysed for.
    pub fn pattern(&self) -> &Arc<SparsityPattern> {
        &self.pattern
    }

    /// Numeric factorization of the matrix with `values` on the analysed pattern.
    pub fn factorize(&mut self, values: &[f64]) -> Result<()> {
        check_values(&self.pattern, values)?;
        self.factorized = false;
        let p = self.par();
        let sym = symbolic_ref(&self.pattern);
        let stack = MemStack::new(&mut self.factor_mem);
        let failed = |e| {
            FemError::LinearSolver(format!("LU factorization failed (singular matrix?): {e:?}"))
        };
        match &mut self.factors {
            LuFactors::Double(numeric) => {
                let a = SparseColMatRef::new(sym, values);
                self.symbolic
                    .factorize_numeric_lu(numeric, a, p, stack, Default::default())
                    .map_err(failed)?;
            }
            LuFactors::Single {
                numeric,
                values: v32,
                ..
            } => {
                for (k, (d, &v)) in v32.iter_mut().zip(values).enumerate() {
                    *d = v as f32;
                    if !d.is_finite() {
                        return Err(FemError::LinearSolver(format!(
                            "matrix entry {k} ({v:e}) is outside the single-precision range \
                             of the factors; use double precision"
                        )));
                    }
                }
                let a = SparseColMatRef::new(sym, v32.as_slice());
                self.symbolic
                    .factorize_numeric_lu(numeric, a, p, stack, Default::default())
                    .map_err(failed)?;
            }
        }
        self.factorized = true;
        Ok(())
    }

    /// Solves `A x = b` in place with the current factors.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<()> {
        self.solve_impl(rhs, 1, false)
    }

    /// Solves `A^T x = b` in place with the current factors.
    pub fn solve_transpose_in_place(&mut self, rhs: &mut [f64]) -> Result<()> {
        self.solve_impl(rhs, 1, true)
    }

    /// Solves `A X = B` in place for `ncols` right-hand sides stored column after
    /// column in `rhs` (length `n * ncols`). With more than one column the scratch is
    /// allocated on each call (meant for block solves at setup time, not inner loops).
    pub fn solve_columns_in_place(&mut self, rhs: &mut [f64], ncols: usize) -> Result<()> {
        self.solve_impl(rhs, ncols, false)
    }

    fn solve_impl(&mut self, rhs: &mut [f64], ncols: usize, transpose: bool) -> Result<()> {
        let n = self.pattern.n();
        if rhs.len() != n * ncols {
            return Err(FemError::InvalidInput(format!(
                "right-hand side of length {} for {ncols} column(s) of {n} unknowns",
                rhs.len()
            )));
        }
        if ncols == 0 {
            return Ok(());
        }
        check_solve(self.factorized, n, &rhs[..n])?;
        let p = self.par();
        // One column: the scratch kept since construction; several: a new one.
        let mut block_mem = None;
        if ncols > 1 {
            let req = match &self.factors {
                LuFactors::Double(_) => self.symbolic.solve_in_place_scratch::<f64>(ncols, p),
                LuFactors::Single { .. } => self.symbolic.solve_in_place_scratch::<f32>(ncols, p),
            };
            block_mem = Some(
                MemBuffer::try_new(req)
                    .map_err(|_| FemError::LinearSolver("out of memory".into()))?,
            );
        }
        let stack = MemStack::new(block_mem.as_mut().unwrap_or(&mut self.solve_mem));
        let symbolic = &self.symbolic;
        match &mut self.factors {
            LuFactors::Double(numeric) => {
                let b = MatMut::from_column_major_slice_mut(rhs, n, ncols);
                lu_solve(symbolic, numeric, b, transpose, p, stack);
            }
            LuFactors::Single {
                numeric, rhs: b32, ..
            } => {
                b32.resize(n * ncols, 0.0);
                for (d, &v) in b32.iter_mut().zip(rhs.iter()) {
                    *d = v as f32;
                }
                if let Some(k) = b32.iter().position(|v| !v.is_finite()) {
                    return Err(FemError::LinearSolver(format!(
                        "right-hand side component {k} ({:e}) is outside the single-precision \
                         range of the factors",
                        rhs[k]
                    )));
                }
                let b = MatMut::from_column_major_slice_mut(b32.as_mut_slice(), n, ncols);
                lu_solve(symbolic, numeric, b, transpose, p, stack);
                for (d, &v) in rhs.iter_mut().zip(b32.iter()) {
                    *d = v as f64;
                }
            }
        }
        if let Some(k) = rhs.iter().position(|v| !v.is_finite()) {
            return Err(FemError::LinearSolver(format!(
                "solution component {k} is not finite: the matrix is singular or nearly so"
            )));
        }
        Ok(())
    }
}

/// `X <- A^{-1} X` (or `A^{-T} X`) with faer's factors in either precision.
fn lu_solve<T: faer::traits::ComplexField>(
    symbolic: &SymbolicLu<usize>,
    numeric: &NumericLu<usize, T>,
    b: MatMut<'_, T>,
    transpose: bool,
    par: Par,
    stack: &mut MemStack,
) {
    let lu = LuRef::new_unchecked(symbolic, numeric);
    if transpose {
        lu.solve_transpose_in_place_with_conj(Conj::No, b, par, stack);
    } else {
        lu.solve_in_place_with_conj(Conj::No, b, par, stack);
    }
}

/// Sparse Cholesky `A = L L^T` of a symmetric positive-definite matrix (full pattern
/// stored, lower triangle read).
pub struct SparseCholesky {
    pattern: Arc<SparsityPattern>,
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    factor_mem: MemBuffer,
    solve_mem: MemBuffer,
    factorized: bool,
}

impl SparseCholesky {
    /// Analyses `pattern` (AMD ordering, elimination tree, supernodes).
    pub fn new(pattern: Arc<SparsityPattern>) -> Result<Self> {
        let symbolic = factorize_symbolic_cholesky(
            symbolic_ref(&pattern),
            Side::Lower,
            Default::default(),
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| FemError::LinearSolver(format!("symbolic Cholesky failed: {e:?}")))?;
        let p = par();
        let freq = symbolic.factorize_numeric_llt_scratch::<f64>(p, Default::default());
        let sreq = symbolic.solve_in_place_scratch::<f64>(1, p);
        let alloc = |r: StackReq| {
            MemBuffer::try_new(r).map_err(|_| FemError::LinearSolver("out of memory".into()))
        };
        Ok(SparseCholesky {
            l_values: vec![0.0; symbolic.len_val()],
            factor_mem: alloc(freq)?,
            solve_mem: alloc(sreq)?,
            pattern,
            symbolic,
            factorized: false,
        })
    }

    /// Numeric factorization; fails if the matrix is not positive definite.
    pub fn factorize(&mut self, values: &[f64]) -> Result<()> {
        check_values(&self.pattern, values)?;
        self.factorized = false;
        let a = SparseColMatRef::new(symbolic_ref(&self.pattern), values);
        let stack = MemStack::new(&mut self.factor_mem);
        self.symbolic
            .factorize_numeric_llt(
                &mut self.l_values,
                a,
                Side::Lower,
                Default::default(),
                par(),
                stack,
                Default::default(),
            )
            .map_err(|e| {
                FemError::LinearSolver(format!(
                    "Cholesky factorization failed (matrix not positive definite?): {e:?}"
                ))
            })?;
        self.factorized = true;
        Ok(())
    }

    /// Solves `A x = b` in place.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<()> {
        let n = self.pattern.n();
        check_solve(self.factorized, n, rhs)?;
        let llt = LltRef::new(&self.symbolic, &self.l_values);
        let b = MatMut::from_column_major_slice_mut(rhs, n, 1);
        let stack = MemStack::new(&mut self.solve_mem);
        llt.solve_in_place_with_conj(Conj::No, b, par(), stack);
        Ok(())
    }
}

/// Either factorization behind one interface (what time integrators and Newton use).
pub enum LinearSolver {
    Lu(Box<SparseLu>),
    Cholesky(Box<SparseCholesky>),
}

/// Which direct solver to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverKind {
    /// LU with partial pivoting (any nonsingular matrix).
    Lu,
    /// Cholesky (symmetric positive definite only).
    Cholesky,
}

impl LinearSolver {
    /// Analyses `pattern` for the given kind.
    pub fn new(kind: SolverKind, pattern: Arc<SparsityPattern>) -> Result<Self> {
        Ok(match kind {
            SolverKind::Lu => LinearSolver::Lu(Box::new(SparseLu::new(pattern)?)),
            SolverKind::Cholesky => LinearSolver::Cholesky(Box::new(SparseCholesky::new(pattern)?)),
        })
    }
    /// Numeric factorization.
    pub fn factorize(&mut self, values: &[f64]) -> Result<()> {
        match self {
            LinearSolver::Lu(s) => s.factorize(values),
            LinearSolver::Cholesky(s) => s.factorize(values),
        }
    }
    /// Solve with the current factors.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<()> {
        match self {
            LinearSolver::Lu(s) => s.solve_in_place(rhs),
            LinearSolver::Cholesky(s) => s.solve_in_place(rhs),
        }
    }
}
