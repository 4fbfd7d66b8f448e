//! Lowest eigenpairs of `K x = lambda M x` by shift-invert Lanczos.
//!
//! `K` symmetric, `M` symmetric positive definite, both on one pattern. The
//! operator `(K - sigma M)^{-1} M` is symmetric in the `M` inner product; its
//! largest eigenvalues `theta` give the eigenvalues nearest above the shift,
//! `lambda = sigma + 1/theta`. One sparse LU of `K - sigma M` serves all
//! iterations. The Lanczos basis is fully re-orthogonalized (twice, in the M
//! inner product), and grown until the wanted Ritz pairs have residual
//! estimates under the tolerance. Eigenvectors come out M-orthonormal
//! (mass-normalized).

use crate::error::{FemError, Result};
use crate::linsolve::SparseLu;
use crate::sparse::{mul_vec, CscMatrix};
use nalgebra::{DMatrix, SymmetricEigen};
use std::sync::Arc;

/// Options of the eigen solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EigenOptions {
    /// Shift `sigma` (eigenvalue units). Eigenvalues nearest above it are found; use a
    /// small negative value for structures with rigid-body modes.
    pub shift: f64,
    /// Relative residual tolerance `|K x - lambda M x| / |lambda M x|` (estimated).
    pub tol: f64,
    /// Largest Lanczos basis size.
    pub max_basis: usize,
}

impl Default for EigenOptions {
    fn default() -> Self {
        EigenOptions {
            shift: 0.0,
            tol: 1e-10,
            max_basis: 600,
        }
    }
}

/// Eigenpairs: ascending eigenvalues, and M-orthonormal vectors (column `i` is
/// `vectors[i * n .. (i + 1) * n]`).
#[derive(Debug, Clone)]
pub struct EigenPairs {
    pub values: Vec<f64>,
    pub vectors: Vec<f64>,
    pub n: usize,
    /// Relative residual `|K x - lambda M x| / (max(|lambda|, |sigma|) |M x|)` of each pair, computed.
    pub residuals: Vec<f64>,
}

impl EigenPairs {
    /// Eigenvector `i`.
    pub fn vector(&self, i: usize) -> &[f64] {
        &self.vectors[i * self.n..(i + 1) * self.n]
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The `n_modes` eigenpairs of `K x = lambda M x` nearest above `options.shift`.
pub fn lowest_eigenpairs(
    k: &CscMatrix,
    m: &CscMatrix,
    n_modes: usize,
    options: EigenOptions,
) -> Result<EigenPairs> {
    let n = k.n();
    if m.n() != n || k.pattern != m.pattern && *k.pattern != *m.pattern {
        return Err(FemError::InvalidInput(
            "eigen solver: K and M must share one sparsity pattern".into(),
        ));
    }
    if n_modes == 0 || n_modes > n {
        return Err(FemError::InvalidInput(format!(
            "eigen solver: {n_modes} modes requested of a system with {n} unknowns"
        )));
    }
    let pattern = Arc::clone(&k.pattern);
    let shifted: Vec<f64> = k
        .values
        .iter()
        .zip(&m.values)
        .map(|(a, b)| a - options.shift * b)
        .collect();
    let mut lu = SparseLu::new(Arc::clone(&pattern))?;
    lu.factorize(&shifted).map_err(|e| {
        FemError::Eigen(format!(
            "K - sigma M is singular at shift {} ({e}); choose another shift",
            options.shift
        ))
    })?;
    let max_basis = options.max_basis.min(n).max(n_modes);
    let mut basis_size = (2 * n_modes + 20).min(max_basis);
    loop {
        let (res, at_floor) = lanczos(&pattern, k, m, &mut lu, n_modes, basis_size, options)?;
        // Converged when each pair meets the tolerance or sits at the round-off floor
        // (for stiff, multi-scale systems `eps |K| / lambda_1` can exceed `tol`).
        let done = res
            .residuals
            .iter()
            .zip(&at_floor)
            .all(|(r, f)| *r <= options.tol.max(1e-13) * 10.0 || *f);
        if done || basis_size >= max_basis {
            if !done {
                let worst = res.residuals.iter().cloned().fold(0.0, f64::max);
                return Err(FemError::Eigen(format!(
                    "Lanczos did not converge with a basis of {basis_size}: worst relative residual {worst:.2e}"
                )));
            }
            return Ok(res);
        }
        basis_size = (basis_size * 2).min(max_basis);
    }
}

fn lanczos(
    pattern: &crate::sparse::SparsityPattern,
    k: &CscMatrix,
    m: &CscMatrix,
    lu: &mut SparseLu,
    n_modes: usize,
    steps: usize,
    options: EigenOptions,
) -> Result<(EigenPairs, Vec<bool>)> {
    let n = k.n();
    // 1-norms (max column sums) of K and M, for the round-off floor of the residuals.
    let col_norm = |a: &CscMatrix| -> f64 {
        (0..n)
            .map(|j| {
                (a.pattern.col_ptr()[j]..a.pattern.col_ptr()[j + 1])
                    .map(|p| a.values[p].abs())
                    .sum::<f64>()
            })
            .fold(0.0, f64::max)
    };
    let (norm_k, norm_m) = (col_norm(k), col_norm(m));
    let mut at_floor = Vec::new();
    // Deterministic start vector with content in every dof.
    let mut q: Vec<f64> = (0..n)
        .map(|i| 1.0 + ((i * 7919) % 101) as f64 / 101.0)
        .collect();
    let mut mq = vec![0.0; n];
    let mut w = vec![0.0; n];
    let mut mw = vec![0.0; n];
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(steps + 1);
    let mut mbasis: Vec<Vec<f64>> = Vec::with_capacity(steps + 1);
    mul_vec(pattern, &m.values, &q, &mut mq);
    let nrm = dot(&q, &mq).sqrt();
    if nrm.is_nan() || nrm <= 0.0 {
        return Err(FemError::Eigen(
            "the mass matrix is not positive definite".into(),
        ));
    }
    q.iter_mut().for_each(|v| *v /= nrm);
    mq.iter_mut().for_each(|v| *v /= nrm);
    let mut alpha = Vec::new();
    let mut beta: Vec<f64> = Vec::new();
    basis.push(q);
    mbasis.push(mq);
    for j in 0..steps {
        crate::interrupt::check()?;
        w.copy_from_slice(&mbasis[j]);
        lu.solve_in_place(&mut w)?;
        // Full re-orthogonalization in the M inner product, twice.
        let mut a_j = 0.0;
        for pass in 0..2 {
            for (i, (qi, mqi)) in basis.iter().zip(&mbasis).enumerate() {
                let c = dot(&w, mqi);
                if pass == 0 && i == j {
                    a_j = c;
                } else if pass == 1 && i == j {
                    a_j += c;
                }
                w.iter_mut().zip(qi).for_each(|(x, y)| *x -= c * y);
            }
        }
        alpha.push(a_j);
        mul_vec(pattern, &m.values, &w, &mut mw);
        let b = dot(&w, &mw).max(0.0).sqrt();
        if j + 1 == steps || b <= 1e-14 * a_j.abs().max(1e-300) {
            beta.push(b);
            break;
        }
        beta.push(b);
        basis.push(w.iter().map(|x| x / b).collect());
        mbasis.push(mw.iter().map(|x| x / b).collect());
    }
    let msize = alpha.len();
    let mut t = DMatrix::<f64>::zeros(msize, msize);
    for i in 0..msize {
        t[(i, i)] = alpha[i];
        if i + 1 < msize {
            t[(i, i + 1)] = beta[i];
            t[(i + 1, i)] = beta[i];
        }
    }
    let eig = SymmetricEigen::new(t);
    // Largest theta first.
    let mut order: Vec<usize> = (0..msize).collect();
    order.sort_by(|&a, &b| {
        eig.eigenvalues[b]
            .partial_cmp(&eig.eigenvalues[a])
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let take = n_modes.min(msize);
    let mut values = Vec::with_capacity(take);
    let mut vectors = vec![0.0; take * n];
    let mut residuals = Vec::with_capacity(take);
    let mut kx = vec![0.0; n];
    let mut mx = vec![0.0; n];
    for (slot, &i) in order.iter().take(take).enumerate() {
        let theta = eig.eigenvalues[i];
        let lambda = options.shift + 1.0 / theta;
        let v = &mut vectors[slot * n..(slot + 1) * n];
        for (c, qc) in basis.iter().take(msize).enumerate() {
            let s = eig.eigenvectors[(c, i)];
            v.iter_mut().zip(qc).for_each(|(x, y)| *x += s * y);
        }
        mul_vec(pattern, &m.values, v, &mut mx);
        let nrm = dot(v, &mx).sqrt();
        v.iter_mut().for_each(|x| *x /= nrm);
        mul_vec(pattern, &k.values, v, &mut kx);
        mul_vec(pattern, &m.values, v, &mut mx);
        let num: f64 = kx
            .iter()
            .zip(&mx)
            .map(|(a, b)| (a - lambda * b).powi(2))
            .sum::<f64>()
            .sqrt();
        // Relative to |lambda| (or |sigma| for eigenvalues near zero, e.g. rigid-body modes).
        let den = (lambda.abs().max(options.shift.abs()) * dot(&mx, &mx).sqrt()).max(1e-300);
        values.push(lambda);
        residuals.push(num / den);
        // Backward-error floor: |K x - lambda M x| <= 1e5 eps (|K|_1 + |lambda| |M|_1) |x|,
        // a backward error of about 2e-11, where the computed residual is round-off.
        let xn = dot(v, v).sqrt();
        at_floor.push(num <= 1e5 * f64::EPSILON * (norm_k + lambda.abs() * norm_m) * xn);
    }
    // Ascending eigenvalues.
    let mut idx: Vec<usize> = (0..take).collect();
    idx.sort_by(|&a, &b| {
        values[a]
            .partial_cmp(&values[b])
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut out = EigenPairs {
        values: idx.iter().map(|&i| values[i]).collect(),
        vectors: vec![0.0; take * n],
        n,
        residuals: idx.iter().map(|&i| residuals[i]).collect(),
    };
    let at_floor: Vec<bool> = idx.iter().map(|&i| at_floor[i]).collect();
    for (slot, &i) in idx.iter().enumerate() {
        out.vectors[slot * n..(slot + 1) * n].copy_from_slice(&vectors[i * n..(i + 1) * n]);
    }
    if take < n_modes {
        return Err(FemError::Eigen(format!(
            "the Krylov space broke down after {msize} vectors; only {take} of {n_modes} modes found"
        )));
    }
    Ok((out, at_floor))
}

/// Eigenpairs of the system restricted to the `free` dofs (sorted), with the vectors
/// scattered back to full length (zeros at constrained dofs).
pub fn lowest_eigenpairs_constrained(
    k: &CscMatrix,
    m: &CscMatrix,
    free: &[usize],
    n_modes: usize,
    options: EigenOptions,
) -> Result<EigenPairs> {
    let kr = k.submatrix(free);
    let mr = m.submatrix(free);
    let r = lowest_eigenpairs(&kr, &mr, n_modes, options)?;
    let n = k.n();
    let mut vectors = vec![0.0; r.values.len() * n];
    for i in 0..r.values.len() {
        let src = r.vector(i);
        for (a, &d) in free.iter().enumerate() {
            vectors[i * n + d] = src[a];
        }
    }
    Ok(EigenPairs {
        values: r.values,
        vectors,
        n,
        residuals: r.residuals,
    })
}
