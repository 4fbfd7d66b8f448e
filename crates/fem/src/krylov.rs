//! Restarted GMRES with right preconditioning, for nonsymmetric sparse systems.
//!
//! Solves `A x = b` where `A` is given only as a product `y = A x` (an operator
//! closure, e.g. [`crate::sparse::mul_vec`] on the current CSC values) and `M^{-1}`
//! as an in-place preconditioner closure (e.g. [`crate::SparseLu::solve_in_place`]
//! with *stale* factors of an earlier matrix). Right preconditioning,
//! `A M^{-1} u = b`, `x = x_0 + M^{-1} u`, keeps the minimized residual the true
//! residual `||b - A x||_2`, so the stopping test needs no extra product.
//!
//! Arnoldi with modified Gram–Schmidt, the least-squares problem on the Hessenberg
//! matrix updated by Givens rotations (the residual norm of every iteration is known
//! without forming `x`). The preconditioned vectors `z_j = M^{-1} v_j` are kept (the
//! flexible form of Saad 1993, identical in exact arithmetic for a fixed `M`), which
//! saves one preconditioner application per restart cycle at the price of a second
//! basis. All storage is allocated in [`Gmres::new`]; a solve allocates nothing.
//!
//! With `M = A` exactly, `A M^{-1} = I` and the first iteration converges: a
//! preconditioner from factors that are nearly current costs one or two
//! back-substitutions per solve.

use crate::error::{FemError, Result};

/// Stopping and restart parameters of [`Gmres`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmresOptions {
    /// Krylov dimension before a restart (GMRES(m)).
    pub restart: usize,
    /// Largest total number of iterations (preconditioner applications in the Arnoldi
    /// process) over all restart cycles.
    pub max_iterations: usize,
    /// Converged when `||b - A x||_2 <= max(rtol ||b||_2, atol)`.
    pub rtol: f64,
    /// Absolute floor of the residual norm (units of `b`).
    pub atol: f64,
}

impl Default for GmresOptions {
    fn default() -> Self {
        GmresOptions {
            restart: 30,
            max_iterations: 100,
            rtol: 1e-8,
            atol: 0.0,
        }
    }
}

impl GmresOptions {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        if self.restart == 0 {
            return Err(FemError::InvalidInput(
                "gmres restart = 0 (allowed: >= 1)".into(),
            ));
        }
        if self.max_iterations == 0 {
            return Err(FemError::InvalidInput(
                "gmres max_iterations = 0 (allowed: >= 1)".into(),
            ));
        }
        for (f, v) in [("rtol", self.rtol), ("atol", self.atol)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(FemError::InvalidInput(format!(
                    "gmres {f} = {v} (allowed: finite and >= 0)"
                )));
            }
        }
        Ok(())
    }
}

/// What a converged solve did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmresReport {
    /// Iterations (preconditioner applications and operator products in the Arnoldi
    /// process; a restart adds one operator product for the true residual).
    pub iterations: usize,
    /// Final residual norm `||b - A x||_2` (the Givens estimate, or the true residual
    /// after a restart).
    pub residual: f64,
    /// `||b||_2`.
    pub rhs_norm: f64,
}

/// Preallocated restarted GMRES for systems of one size.
pub struct Gmres {
    n: usize,
    opts: GmresOptions,
    /// Orthonormal Arnoldi basis, `restart + 1` vectors of length `n`, contiguous.
    v: Vec<f64>,
    /// Preconditioned basis `z_j = M^{-1} v_j`, `restart` vectors.
    z: Vec<f64>,
    /// Hessenberg matrix, column-major `(restart + 1) x restart`.
    h: Vec<f64>,
    cs: Vec<f64>,
    sn: Vec<f64>,
    g: Vec<f64>,
    y: Vec<f64>,
    r: Vec<f64>,
    history: Vec<f64>,
}

impl Gmres {
    /// Storage for systems of size `n`.
    pub fn new(n: usize, opts: GmresOptions) -> Result<Self> {
        opts.validate()?;
        let m = opts.restart;
        Ok(Gmres {
            n,
            opts,
            v: vec![0.0; n * (m + 1)],
            z: vec![0.0; n * m],
            h: vec![0.0; (m + 1) * m],
            cs: vec![0.0; m],
            sn: vec![0.0; m],
            g: vec![0.0; m + 1],
            y: vec![0.0; m],
            r: vec![0.0; n],
            history: Vec::with_capacity(opts.max_iterations + opts.max_iterations / m + 2),
        })
    }

    /// The options.
    pub fn options(&self) -> &GmresOptions {
        &self.opts
    }

    /// Changes the tolerances (not the restart length, which sizes the storage).
    pub fn set_tolerances(&mut self, rtol: f64, atol: f64) -> Result<()> {
        let o = GmresOptions {
            rtol,
            atol,
            ..self.opts
        };
        o.validate()?;
        self.opts = o;
        Ok(())
    }

    /// Residual norm at the start and after each iteration of the last solve
    /// (after a restart: the true residual once more).
    pub fn residual_history(&self) -> &[f64] {
        &self.history
    }

    /// Solves `A x = b`, starting from the given `x` (zero it for a zero guess).
    /// `apply(x, y)` sets `y = A x`; `precondition(v)` overwrites `v` with `M^{-1} v`.
    /// Fails with [`FemError::LinearSolver`] naming the residual history when the
    /// tolerance is not met within `max_iterations`, or when a closure fails.
    pub fn solve<A, P>(
        &mut self,
        mut apply: A,
        mut precondition: P,
        b: &[f64],
        x: &mut [f64],
    ) -> Result<GmresReport>
    where
        A: FnMut(&[f64], &mut [f64]) -> Result<()>,
        P: FnMut(&mut [f64]) -> Result<()>,
    {
        let n = self.n;
        if b.len() != n || x.len() != n {
            return Err(FemError::InvalidInput(format!(
                "gmres: b has length {}, x has length {}, system size {n}",
                b.len(),
                x.len()
            )));
        }
        let m = self.opts.restart;
        let ld = m + 1;
        self.history.clear();
        let bnorm = norm(b);
        let tol = (self.opts.rtol * bnorm).max(self.opts.atol);
        // r = b - A x
        let true_residual = |x: &[f64], r: &mut [f64], apply: &mut A| -> Result<f64> {
            if x.iter().all(|&v| v == 0.0) {
                r.copy_from_slice(b);
            } else {
                apply(x, r)?;
                for (ri, bi) in r.iter_mut().zip(b) {
                    *ri = bi - *ri;
                }
            }
            Ok(norm(r))
        };
        let mut beta = true_residual(x, &mut self.r, &mut apply)?;
        self.history.push(beta);
        let mut total = 0usize;
        loop {
            if beta <= tol {
                return Ok(GmresReport {
                    iterations: total,
                    residual: beta,
                    rhs_norm: bnorm,
                });
            }
            if !beta.is_finite() || total >= self.opts.max_iterations {
                return Err(self.failure(total, tol, bnorm));
            }
            for (vi, ri) in self.v[..n].iter_mut().zip(&self.r) {
                *vi = ri / beta;
            }
            self.g.iter_mut().for_each(|g| *g = 0.0);
            self.g[0] = beta;
            let mut k = 0;
            let mut est = beta;
            while k < m && total < self.opts.max_iterations {
                let j = k;
                // z_j = M^{-1} v_j ; w = A z_j stored as v_{j+1}.
                {
                    let (vj, _) = self.v[j * n..].split_at(n);
                    let zj = &mut self.z[j * n..(j + 1) * n];
                    zj.copy_from_slice(vj);
                    precondition(zj)?;
                }
                {
                    let (head, tail) = self.v.split_at_mut((j + 1) * n);
                    let _ = head;
                    apply(&self.z[j * n..(j + 1) * n], &mut tail[..n])?;
                }
                // Modified Gram–Schmidt.
                for i in 0..=j {
                    let (head, tail) = self.v.split_at_mut((j + 1) * n);
                    let vi = &head[i * n..(i + 1) * n];
                    let w = &mut tail[..n];
                    let hij: f64 = vi.iter().zip(w.iter()).map(|(a, b)| a * b).sum();
                    for (wk, vk) in w.iter_mut().zip(vi) {
                        *wk -= hij * vk;
                    }
                    self.h[j * ld + i] = hij;
                }
                let w = &mut self.v[(j + 1) * n..(j + 2) * n];
                let hn = norm(w);
                self.h[j * ld + j + 1] = hn;
                if hn > 0.0 {
                    w.iter_mut().for_each(|x| *x /= hn);
                }
                // Previous rotations on column j, then a new one to zero h[j+1, j].
                for i in 0..j {
                    let (a, b) = (self.h[j * ld + i], self.h[j * ld + i + 1]);
                    self.h[j * ld + i] = self.cs[i] * a + self.sn[i] * b;
                    self.h[j * ld + i + 1] = -self.sn[i] * a + self.cs[i] * b;
                }
                let (a, b) = (self.h[j * ld + j], self.h[j * ld + j + 1]);
                let d = a.hypot(b);
                let (c, s) = if d == 0.0 { (1.0, 0.0) } else { (a / d, b / d) };
                self.cs[j] = c;
                self.sn[j] = s;
                self.h[j * ld + j] = d;
                self.h[j * ld + j + 1] = 0.0;
                self.g[j + 1] = -s * self.g[j];
                self.g[j] *= c;
                est = self.g[j + 1].abs();
                total += 1;
                k += 1;
                self.history.push(est);
                if est <= tol || hn == 0.0 || !est.is_finite() {
                    break;
                }
            }
            // y = H^{-1} g (upper triangular k x k), x += Z y.
            for i in (0..k).rev() {
                let mut s = self.g[i];
                for l in i + 1..k {
                    s -= self.h[l * ld + i] * self.y[l];
                }
                let hii = self.h[i * ld + i];
                self.y[i] = if hii != 0.0 { s / hii } else { 0.0 };
            }
            for l in 0..k {
                let yl = self.y[l];
                for (xi, zi) in x.iter_mut().zip(&self.z[l * n..(l + 1) * n]) {
                    *xi += yl * zi;
                }
            }
            if est <= tol {
                return Ok(GmresReport {
                    iterations: total,
                    residual: est,
                    rhs_norm: bnorm,
                });
            }
            // Restart from the true residual.
            beta = true_residual(x, &mut self.r, &mut apply)?;
            self.history.push(beta);
        }
    }

    fn failure(&self, total: usize, tol: f64, bnorm: f64) -> FemError {
        let hist: Vec<String> = self.history.iter().map(|r| format!("{r:.3e}")).collect();
        FemError::LinearSolver(format!(
            "GMRES({}) did not converge in {total} iterations (max_iterations = {}): \
             residual {:.3e} > tolerance {tol:.3e} (rtol {:.1e} x ||b|| {bnorm:.3e}, atol {:.1e}); \
             residual history [{}]",
            self.opts.restart,
            self.opts.max_iterations,
            self.history.last().copied().unwrap_or(f64::NAN),
            self.opts.rtol,
            self.opts.atol,
            hist.join(", ")
        ))
    }
}

/// Initial guess from a subspace: `x = U a` with `a` minimizing `||b - A U a||_2`
/// over the span of the columns `u_i` of `basis` (e.g. the last few solutions of a
/// sequence of similar systems). `A U` is formed with one product per column and
/// orthonormalized by modified Gram–Schmidt (`work` keeps the `k` vectors between
/// calls); a column whose image is numerically dependent on the previous ones
/// (remaining norm below `1e-10` of its own) is left out. Costs `k` products and no
/// preconditioner application; the residual of the guess is never larger than `||b||`
/// (`a = 0` is in the set). Returns that residual norm, `sqrt(||b||^2 - sum g_i^2)`.
pub fn subspace_guess<A>(
    mut apply: A,
    basis: &[Vec<f64>],
    b: &[f64],
    x: &mut [f64],
    work: &mut Vec<Vec<f64>>,
) -> Result<f64>
where
    A: FnMut(&[f64], &mut [f64]) -> Result<()>,
{
    let n = b.len();
    if x.len() != n || basis.iter().any(|u| u.len() != n) {
        return Err(FemError::InvalidInput(format!(
            "subspace_guess: b has length {n}, x {}, basis vectors {:?}",
            x.len(),
            basis.iter().map(Vec::len).collect::<Vec<_>>()
        )));
    }
    let k = basis.len();
    work.resize_with(k, Vec::new);
    // kept[j] = (column index, R column) for the orthonormal columns q_j = work[idx].
    let mut kept: Vec<(usize, Vec<f64>)> = Vec::with_capacity(k);
    for (i, u) in basis.iter().enumerate() {
        // The kept columns all precede column i.
        let (head, tail) = work.split_at_mut(i);
        let c = &mut tail[0];
        c.resize(n, 0.0);
        apply(u, c)?;
        let c_norm = norm(c);
        let mut r = vec![0.0; kept.len() + 1];
        for (j, (idx, _)) in kept.iter().enumerate() {
            let q = &head[*idx];
            let h: f64 = q.iter().zip(c.iter()).map(|(a, b)| a * b).sum();
            c.iter_mut().zip(q).for_each(|(ci, qi)| *ci -= h * qi);
            r[j] = h;
        }
        let rem = norm(c);
        if !(rem > 1e-10 * c_norm && rem.is_finite()) {
            continue;
        }
        c.iter_mut().for_each(|v| *v /= rem);
        r[kept.len()] = rem;
        kept.push((i, r));
    }
    // g = Q^T b, then R a = g (upper triangular), x = U a.
    let g: Vec<f64> = kept
        .iter()
        .map(|(idx, _)| work[*idx].iter().zip(b).map(|(q, bi)| q * bi).sum())
        .collect();
    let m = kept.len();
    let mut a = vec![0.0; m];
    for j in (0..m).rev() {
        let mut s = g[j];
        for (l, al) in a.iter().enumerate().skip(j + 1) {
            s -= kept[l].1[j] * al;
        }
        a[j] = s / kept[j].1[j];
    }
    x.iter_mut().for_each(|v| *v = 0.0);
    for (j, (idx, _)) in kept.iter().enumerate() {
        for (xi, ui) in x.iter_mut().zip(&basis[*idx]) {
            *xi += a[j] * ui;
        }
    }
    let b2: f64 = b.iter().map(|v| v * v).sum();
    let g2: f64 = g.iter().map(|v| v * v).sum();
    Ok((b2 - g2).max(0.0).sqrt())
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sparse::{mul_vec, SparsityPattern};
    use crate::SparseLu;
    use std::sync::Arc;

    /// Nonsymmetric convection–diffusion matrix on an `nx x nx` grid (5-point,
    /// upwind convection of strength `peclet`), with its pattern.
    fn convection_diffusion(nx: usize, peclet: f64) -> (Arc<SparsityPattern>, Vec<f64>) {
        let n = nx * nx;
        let idx = |i: usize, j: usize| i * nx + j;
        let mut entries: Vec<(usize, usize, f64)> = Vec::new();
        for i in 0..nx {
            for j in 0..nx {
                let r = idx(i, j);
                entries.push((r, r, 4.0 + peclet));
                if i > 0 {
                    entries.push((r, idx(i - 1, j), -1.0 - peclet));
                }
                if i + 1 < nx {
                    entries.push((r, idx(i + 1, j), -1.0));
                }
                if j > 0 {
                    entries.push((r, idx(i, j - 1), -1.0 - 0.5 * peclet));
                }
                if j + 1 < nx {
                    entries.push((r, idx(i, j + 1), -1.0 + 0.3 * peclet));
                }
            }
        }
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); n];
        for &(r, c, _) in &entries {
            cols[c].push(r);
        }
        for c in cols.iter_mut() {
            c.sort_unstable();
            c.dedup();
        }
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        for c in &cols {
            row_idx.extend_from_slice(c);
            col_ptr.push(row_idx.len());
        }
        let pattern = Arc::new(SparsityPattern::from_csc(n, col_ptr, row_idx).unwrap());
        let mut values = vec![0.0; pattern.nnz()];
        for &(r, c, v) in &entries {
            let k = pattern.find(r, c).unwrap();
            values[k] += v;
        }
        (pattern, values)
    }

    /// `y = A x` for the test matrix.
    fn operator<'a>(
        p: &'a SparsityPattern,
        a: &'a [f64],
    ) -> impl FnMut(&[f64], &mut [f64]) -> Result<()> + 'a {
        move |x, y| {
            mul_vec(p, a, x, y);
            Ok(())
        }
    }

    fn rhs(n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| ((i * 7919) % 97) as f64 / 97.0 - 0.4)
            .collect()
    }

    /// The least-squares guess recovers a solution that lies in the span, drops a
    /// dependent column, and otherwise reports its true residual, never above ||b||.
    #[test]
    fn subspace_guess_is_the_least_squares_solution_on_the_span() {
        let (p, a) = convection_diffusion(10, 1.0);
        let n = p.n();
        let u1: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let u2: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos()).collect();
        let u_dep: Vec<f64> = u1.iter().map(|v| -2.0 * v).collect();
        // b = A (0.5 u1 - 3 u2): in the span.
        let xs: Vec<f64> = u1.iter().zip(&u2).map(|(a, b)| 0.5 * a - 3.0 * b).collect();
        let mut b = vec![0.0; n];
        mul_vec(&p, &a, &xs, &mut b);
        let mut x = vec![0.0; n];
        let mut work = Vec::new();
        let basis = vec![u1.clone(), u_dep, u2.clone()];
        let r = subspace_guess(operator(&p, &a), &basis, &b, &mut x, &mut work).unwrap();
        let e = x
            .iter()
            .zip(&xs)
            .map(|(u, v)| (u - v).abs())
            .fold(0.0, f64::max);
        assert!(
            e < 1e-12 && r < 1e-10 * norm(&b),
            "error {e:e}, residual {r:e}"
        );
        // A right-hand side outside the span: the reported residual is the true one.
        let b2 = rhs(n);
        let r2 = subspace_guess(operator(&p, &a), &basis, &b2, &mut x, &mut work).unwrap();
        let mut ax = vec![0.0; n];
        mul_vec(&p, &a, &x, &mut ax);
        let true_r = norm(&ax.iter().zip(&b2).map(|(u, v)| v - u).collect::<Vec<_>>());
        assert!((r2 - true_r).abs() < 1e-10 * norm(&b2) && r2 <= norm(&b2));
        // An empty basis leaves the zero guess; a wrong length is named.
        let r0 = subspace_guess(operator(&p, &a), &[], &b2, &mut x, &mut work).unwrap();
        assert!(x.iter().all(|&v| v == 0.0) && (r0 - norm(&b2)).abs() < 1e-12);
        let err = subspace_guess(operator(&p, &a), &[vec![0.0; 3]], &b2, &mut x, &mut work);
        assert!(err.unwrap_err().to_string().contains("subspace_guess"));
    }

    #[test]
    fn unpreconditioned_gmres_matches_direct_solve_on_nonsymmetric_system() {
        let (p, a) = convection_diffusion(12, 2.0);
        let n = p.n();
        let b = rhs(n);
        let mut lu = SparseLu::new(p.clone()).unwrap();
        lu.factorize(&a).unwrap();
        let mut x_direct = b.clone();
        lu.solve_in_place(&mut x_direct).unwrap();
        // Restart shorter than the needed Krylov dimension: exercises restarts.
        let mut g = Gmres::new(
            n,
            GmresOptions {
                restart: 10,
                max_iterations: 2000,
                rtol: 1e-12,
                atol: 0.0,
            },
        )
        .unwrap();
        let mut x = vec![0.0; n];
        let rep = g.solve(operator(&p, &a), |_| Ok(()), &b, &mut x).unwrap();
        assert!(
            rep.iterations > 10,
            "restarts exercised: {}",
            rep.iterations
        );
        let err = x
            .iter()
            .zip(&x_direct)
            .map(|(u, v)| (u - v).abs())
            .fold(0.0, f64::max);
        let scale = x_direct.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(err <= 1e-9 * scale, "err {err:e}, scale {scale:e}");
        // The reported residual is the true one (to round-off).
        let mut ax = vec![0.0; n];
        mul_vec(&p, &a, &x, &mut ax);
        let r: f64 = ax
            .iter()
            .zip(&b)
            .map(|(u, v)| (u - v).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(r <= 1e-11 * norm(&b), "true residual {r:e}");
    }

    #[test]
    fn exact_lu_preconditioner_converges_in_one_iteration() {
        let (p, a) = convection_diffusion(15, 5.0);
        let n = p.n();
        let b = rhs(n);
        let mut lu = SparseLu::new(p.clone()).unwrap();
        lu.factorize(&a).unwrap();
        let mut g = Gmres::new(
            n,
            GmresOptions {
                rtol: 1e-10,
                ..Default::default()
            },
        )
        .unwrap();
        let mut x = vec![0.0; n];
        let rep = g
            .solve(operator(&p, &a), |v| lu.solve_in_place(v), &b, &mut x)
            .unwrap();
        assert_eq!(rep.iterations, 1);
        assert_eq!(g.residual_history().len(), 2);
        assert!(rep.residual <= 1e-10 * rep.rhs_norm);
    }

    #[test]
    fn stale_lu_preconditioner_needs_few_iterations() {
        // Factors of a perturbed matrix (another convection strength) precondition
        // the current one: a handful of iterations instead of dozens.
        let (p, a) = convection_diffusion(15, 5.0);
        let (_, a_old) = convection_diffusion(15, 4.0);
        let n = p.n();
        let b = rhs(n);
        let mut lu = SparseLu::new(p.clone()).unwrap();
        lu.factorize(&a_old).unwrap();
        let opts = GmresOptions {
            rtol: 1e-10,
            max_iterations: 500,
            ..Default::default()
        };
        let mut g = Gmres::new(n, opts).unwrap();
        let mut x = vec![0.0; n];
        let with = g
            .solve(operator(&p, &a), |v| lu.solve_in_place(v), &b, &mut x)
            .unwrap();
        let mut x0 = vec![0.0; n];
        let without = g.solve(operator(&p, &a), |_| Ok(()), &b, &mut x0).unwrap();
        assert!(
            with.iterations <= 12 && with.iterations * 3 < without.iterations,
            "stale LU: {} iterations, none: {}",
            with.iterations,
            without.iterations
        );
    }

    #[test]
    fn non_convergence_is_an_error_with_the_residual_history() {
        let (p, a) = convection_diffusion(12, 2.0);
        let n = p.n();
        let b = rhs(n);
        let mut g = Gmres::new(
            n,
            GmresOptions {
                restart: 5,
                max_iterations: 7,
                rtol: 1e-12,
                atol: 0.0,
            },
        )
        .unwrap();
        let mut x = vec![0.0; n];
        let err = g
            .solve(operator(&p, &a), |_| Ok(()), &b, &mut x)
            .unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, FemError::LinearSolver(_)));
        assert!(msg.contains("did not converge in 7 iterations"), "{msg}");
        assert!(msg.contains("residual history ["), "{msg}");
        // 1 initial + 5 + true residual at the restart + 2 + the final true residual.
        assert_eq!(g.residual_history().len(), 10, "{msg}");
        let h = g.residual_history();
        assert!(h.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-12)), "{h:?}");
    }

    #[test]
    fn bad_options_and_sizes_are_named() {
        let e = Gmres::new(
            3,
            GmresOptions {
                restart: 0,
                ..Default::default()
            },
        )
        .err()
        .unwrap();
        assert!(e.to_string().contains("restart"));
        let mut g = Gmres::new(3, GmresOptions::default()).unwrap();
        let e = g
            .solve(|_, _| Ok(()), |_| Ok(()), &[1.0; 2], &mut [0.0; 3])
            .unwrap_err();
        assert!(e.to_string().contains("length 2"), "{e}");
        assert!(g.set_tolerances(-1.0, 0.0).is_err());
    }
}
