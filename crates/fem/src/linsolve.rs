//! Sparse direct solvers over faer with the symbolic analysis done once.
//!
//! [`SparseLu`] (partial pivoting, COLAMD ordering, supernodal when it pays)
//! and [`SparseCholesky`] (AMD ordering) analyse the pattern at construction
//! and keep the numeric factors and all scratch memory between
//! factorizations: a refactorization with new values on the same pattern
//! allocates nothing once the first one has sized the buffers.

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

/// Sparse LU with partial pivoting; symbolic analysis once, numeric refactorization reused.
pub struct SparseLu {
    pattern: Arc<SparsityPattern>,
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    factor_mem: MemBuffer,
    solve_mem: MemBuffer,
    factorized: bool,
}

impl SparseLu {
    /// Analyses `pattern` (fill-reducing ordering and symbolic structure).
    pub fn new(pattern: Arc<SparsityPattern>) -> Result<Self> {
        let symbolic = factorize_symbolic_lu(symbolic_ref(&pattern), LuSymbolicParams::default())
            .map_err(|e| FemError::LinearSolver(format!("symbolic LU failed: {e:?}")))?;
        let p = par();
        let freq = symbolic.factorize_numeric_lu_scratch::<f64>(p, Default::default());
        let sreq = symbolic.solve_in_place_scratch::<f64>(1, p);
        let alloc = |r: StackReq| {
            MemBuffer::try_new(r).map_err(|_| FemError::LinearSolver("out of memory".into()))
        };
        Ok(SparseLu {
            factor_mem: alloc(freq)?,
            solve_mem: alloc(sreq)?,
            pattern,
            symbolic,
            numeric: NumericLu::new(),
            factorized: false,
        })
    }

    /// The pattern this solver was analysed for.
    pub fn pattern(&self) -> &Arc<SparsityPattern> {
        &self.pattern
    }

    /// Numeric factorization of the matrix with `values` on the analysed pattern.
    pub fn factorize(&mut self, values: &[f64]) -> Result<()> {
        check_values(&self.pattern, values)?;
        self.factorized = false;
        let a = SparseColMatRef::new(symbolic_ref(&self.pattern), values);
        let stack = MemStack::new(&mut self.factor_mem);
        self.symbolic
            .factorize_numeric_lu(&mut self.numeric, a, par(), stack, Default::default())
            .map_err(|e| {
                FemError::LinearSolver(format!("LU factorization failed (singular matrix?): {e:?}"))
            })?;
        self.factorized = true;
        Ok(())
    }

    /// Solves `A x = b` in place with the current factors.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<()> {
        self.solve_impl(rhs, false)
    }

    /// Solves `A^T x = b` in place with the current factors.
    pub fn solve_transpose_in_place(&mut self, rhs: &mut [f64]) -> Result<()> {
        self.solve_impl(rhs, true)
    }

    fn solve_impl(&mut self, rhs: &mut [f64], transpose: bool) -> Result<()> {
        let n = self.pattern.n();
        check_solve(self.factorized, n, rhs)?;
        let lu = LuRef::new_unchecked(&self.symbolic, &self.numeric);
        let b = MatMut::from_column_major_slice_mut(rhs, n, 1);
        let stack = MemStack::new(&mut self.solve_mem);
        if transpose {
            lu.solve_transpose_in_place_with_conj(Conj::No, b, par(), stack);
        } else {
            lu.solve_in_place_with_conj(Conj::No, b, par(), stack);
        }
        if let Some(k) = rhs.iter().position(|v| !v.is_finite()) {
            return Err(FemError::LinearSolver(format!(
                "solution component {k} is not finite: the matrix is singular or nearly so"
            )));
        }
        Ok(())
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
