//! Newton's method with a backtracking line search on a fixed sparse pattern.
//!
//! The system supplies its residual and Jacobian values; [`Newton`] owns the
//! linear solver (symbolic analysis once), decides when to refactor (every
//! iteration, or every `refactor_every` iterations for modified Newton) and
//! reports the residual history. When the backtracking line search finds no
//! decrease, the full step is taken anyway a few times in a row (non-monotone
//! fallback, [`NewtonOptions::full_step_fallbacks`]). Divergence (non-finite
//! residual, stagnating line search, iteration limit) is an error that carries the
//! history and says what to try.
//!
//! Round-off floor: the residual cannot fall below the rounding error of the sums
//! that make it. [`round_off_floor`] estimates it from the Jacobian of the current
//! iterate, `factor * eps * || |J| |x| ||` (the size of the terms of each row before
//! they cancel, times the unit round-off), and a residual below it counts as
//! converged whatever `rtol` and `atol` ask ([`NewtonOptions::round_off_factor`]).

use crate::error::{FemError, Result};
use crate::linsolve::{LinearSolver, SolverKind};
use crate::sparse::{abs_mul_vec, norm2, SparsityPattern};
use std::sync::Arc;

/// A nonlinear system `r(x) = 0` with a Jacobian on a fixed pattern.
pub trait NonlinearSystem {
    /// Evaluates the residual `r(x)` and, if `jacobian` is given, `dr/dx` on the pattern.
    /// Constrained dofs must have zero residual and identity-like Jacobian rows.
    fn evaluate(
        &mut self,
        x: &[f64],
        residual: &mut [f64],
        jacobian: Option<&mut [f64]>,
    ) -> Result<()>;
}

/// Newton options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    /// Maximum number of iterations.
    pub max_iterations: usize,
    /// Converged when `|r| <= rtol |r_0|` ...
    pub rtol: f64,
    /// ... or `|r| <= atol`.
    pub atol: f64,
    /// ... or the increment `|dx| <= xtol (1 + |x|)` together with `|r| <= sqrt(rtol) |r_0|`.
    pub xtol: f64,
    /// Backtracking line search on `|r|` (halving, Armijo with c = 1e-4).
    pub line_search: bool,
    /// Largest number of halvings in the line search.
    pub max_backtracks: usize,
    /// Refactor the Jacobian every this many iterations (1 = full Newton).
    pub refactor_every: usize,
    /// Full Newton steps taken against the line search: when it finds no decrease (at
    /// most this many times in a row), and after three damped steps in a row (a
    /// watchdog, at most this many times per solve); 0 = never. Newton's iterates may
    /// raise `|r|` on their way to a root (a slender structure turning through large
    /// rotations, a contact active set settling), where a monotone line search stalls
    /// or crawls.
    pub full_step_fallbacks: usize,
    /// Modified Newton across solves: keep the LU factors of an earlier Jacobian (of
    /// this solve or of an earlier one) as long as the residual contracts by at least
    /// `reuse_max_ratio` per iteration; refactor at the current iterate when it does
    /// not, or when the kept factors give a damped or no decrease. The converged
    /// solution satisfies the same residual test; only the path to it changes. For
    /// time steps whose effective tangent is dominated by a term that does not change
    /// (the mass over `beta dt^2` of a structure), most steps then need no
    /// factorization at all.
    pub reuse_factorization: bool,
    /// See `reuse_factorization` (in (0, 1)).
    pub reuse_max_ratio: f64,
    /// Converged also when `|r| <= round_off_factor * eps * || |J| |x| ||`, the
    /// round-off floor of the residual ([`round_off_floor`]); 0 switches the test off.
    /// A residual at that level cannot be reduced further by any iteration (the terms
    /// it sums are that large), so without the test a tolerance below the floor
    /// (`atol = 0` and an `rtol` the start leaves out of reach) spends every
    /// remaining iteration and then reports a failure.
    pub round_off_factor: f64,
}

/// Default of [`NewtonOptions::round_off_factor`]. A residual entry sums `k` terms
/// (cells x quadrature points x terms, of order 100) whose absolute sizes add up to
/// the row of `|J| |x|`; rounded independently, their error is about
/// `eps || |J| |x| || / sqrt(k)` (worst case `k eps`); 10 sits above the expected
/// floor, far below the worst-case bound, and keeps the solution within ten times
/// the accuracy the rounding of the residual allows.
pub const ROUND_OFF_FACTOR: f64 = 10.0;

/// The round-off floor of a residual whose Jacobian at `x` is `jac` on `pattern`:
/// `factor * eps * || |J| |x| ||` over the rows not in `skip` (constrained rows,
/// whose residual is zeroed). `work` is scratch of any length.
pub fn round_off_floor(
    pattern: &SparsityPattern,
    jac: &[f64],
    x: &[f64],
    skip: Option<&dyn Fn(usize) -> bool>,
    factor: f64,
    work: &mut Vec<f64>,
) -> f64 {
    if factor <= 0.0 {
        return 0.0;
    }
    work.resize(pattern.n(), 0.0);
    abs_mul_vec(pattern, jac, x, work);
    if let Some(skip) = skip {
        for (i, w) in work.iter_mut().enumerate() {
            if skip(i) {
                *w = 0.0;
            }
        }
    }
    factor * f64::EPSILON * norm2(work)
}

impl Default for NewtonOptions {
    fn default() -> Self {
        NewtonOptions {
            max_iterations: 25,
            rtol: 1e-10,
            atol: 1e-14,
            xtol: 1e-12,
            line_search: true,
            max_backtracks: 8,
            refactor_every: 1,
            full_step_fallbacks: 4,
            reuse_factorization: false,
            reuse_max_ratio: 0.25,
            round_off_factor: ROUND_OFF_FACTOR,
        }
    }
}

/// What a converged Newton solve reports.
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonReport {
    /// Iterations taken (linear solves).
    pub iterations: usize,
    /// Residual norm before each iteration and after the last.
    pub residual_history: Vec<f64>,
    /// Number of numeric factorizations.
    pub factorizations: usize,
    /// The last residual was at the round-off floor ([`round_off_floor`]) and above
    /// the tolerances.
    pub stopped_at_floor: bool,
    /// The round-off floor of the last Jacobian evaluation (0: not estimated).
    pub residual_floor: f64,
}

/// Newton solver owning its linear solver and work vectors.
pub struct Newton {
    pub options: NewtonOptions,
    pattern: Arc<SparsityPattern>,
    floor_work: Vec<f64>,
    solver: LinearSolver,
    jac: Vec<f64>,
    r: Vec<f64>,
    r_trial: Vec<f64>,
    dx: Vec<f64>,
    x_trial: Vec<f64>,
    /// The linear solver holds factors (of some earlier Jacobian).
    factored: bool,
}

impl Newton {
    /// The residual norm at the full step `x + dx` (left in `x_trial` and `r_trial`),
    /// or `None` when the evaluation fails or its residual is not finite.
    fn full_step_residual<S: NonlinearSystem>(&mut self, system: &mut S, x: &[f64]) -> Option<f64> {
        for ((xt, xi), di) in self.x_trial.iter_mut().zip(x.iter()).zip(&self.dx) {
            *xt = xi + di;
        }
        system
            .evaluate(&self.x_trial, &mut self.r_trial, None)
            .ok()
            .map(|()| norm2(&self.r_trial))
            .filter(|rt| rt.is_finite())
    }

    /// A Newton solver for systems on `pattern`, using the direct solver `kind`.
    pub fn new(
        pattern: Arc<SparsityPattern>,
        kind: SolverKind,
        options: NewtonOptions,
    ) -> Result<Self> {
        let n = pattern.n();
        let nnz = pattern.nnz();
        Ok(Newton {
            options,
            solver: LinearSolver::new(kind, pattern.clone())?,
            pattern,
            floor_work: Vec::new(),
            jac: vec![0.0; nnz],
            r: vec![0.0; n],
            r_trial: vec![0.0; n],
            dx: vec![0.0; n],
            x_trial: vec![0.0; n],
            factored: false,
        })
    }

    /// Forgets the stored factorization, so that the next solve factors afresh (for a
    /// system whose Jacobian changed by more than an iterate does: another time step).
    pub fn invalidate_factorization(&mut self) {
        self.factored = false;
    }

    /// The matrix of the factors kept for the next solve (modified Newton,
    /// `reuse_factorization`, after a factorization), `None` when the next solve
    /// factors afresh anyway. With reuse, the Jacobian buffer is written only right
    /// before it is factored, so it holds the factored matrix. For checkpoints: the
    /// factors are rebuilt from it by [`Newton::restore_factorization`].
    pub fn kept_factorization(&self) -> Option<&[f64]> {
        (self.options.reuse_factorization && self.factored).then_some(self.jac.as_slice())
    }

    /// Factors `values` (from [`Newton::kept_factorization`]) as the kept factors of
    /// the next solve: the same matrix gives the same factors, bit for bit.
    pub fn restore_factorization(&mut self, values: &[f64]) -> Result<()> {
        if values.len() != self.jac.len() {
            return Err(FemError::Checkpoint(format!(
                "kept Newton factorization of {} values for a pattern of {}",
                values.len(),
                self.jac.len()
            )));
        }
        self.factored = false;
        self.jac.copy_from_slice(values);
        self.solver.factorize(&self.jac)?;
        self.factored = true;
        Ok(())
    }

    /// The round-off floor of the residual at `x` from the Jacobian in `self.jac`
    /// (of `x`); all rows count (constrained rows have zero residual and identity-like
    /// Jacobian rows: they add `|x_c|`, small against the term sizes).
    fn floor(&mut self, x: &[f64]) -> f64 {
        round_off_floor(
            &self.pattern,
            &self.jac,
            x,
            None,
            self.options.round_off_factor,
            &mut self.floor_work,
        )
    }

    /// Factorizations and solves on the calling thread (`true`) or the Rayon pool.
    pub fn set_sequential(&mut self, sequential: bool) {
        if let LinearSolver::Lu(lu) = &mut self.solver {
            lu.set_sequential(sequential);
        }
    }

    /// Solves `r(x) = 0` starting from `x` (overwritten with the solution).
    ///
    /// On failure `x` holds the last accepted iterate and the error carries the history.
    pub fn solve<S: NonlinearSystem>(
        &mut self,
        system: &mut S,
        x: &mut [f64],
    ) -> Result<NewtonReport> {
        let o = self.options;
        if x.len() != self.r.len() {
            return Err(FemError::InvalidInput(format!(
                "Newton: state of length {} for a system of {} unknowns",
                x.len(),
                self.r.len()
            )));
        }
        let mut history = Vec::new();
        let mut factorizations = 0;
        let reuse = o.reuse_factorization;
        // Factors of an earlier Jacobian in use (modified Newton).
        let mut stale = reuse && self.factored;
        let mut need_factor = !stale;
        let mut floor = 0.0;
        if stale {
            system.evaluate(x, &mut self.r, None)?;
        } else {
            system.evaluate(x, &mut self.r, Some(&mut self.jac))?;
            floor = self.floor(x);
        }
        let mut rnorm = norm2(&self.r);
        let r0 = rnorm;
        history.push(rnorm);
        let diverged = |reason: String, h: &Vec<f64>| FemError::NewtonDiverged {
            reason,
            history: h.clone(),
        };
        if !rnorm.is_finite() {
            return Err(diverged(
                "the initial residual is not finite".into(),
                &history,
            ));
        }
        let mut jac_fresh = !stale;
        let mut fallbacks_in_a_row = 0;
        let mut fallbacks = 0;
        let mut damped_in_a_row = 0;
        for it in 0..o.max_iterations {
            crate::interrupt::check()?;
            let tolerance = rnorm <= o.atol || rnorm <= o.rtol * r0;
            if tolerance || rnorm <= floor {
                return Ok(NewtonReport {
                    iterations: it,
                    residual_history: history,
                    factorizations,
                    stopped_at_floor: !tolerance,
                    residual_floor: floor,
                });
            }
            let refactor = if reuse {
                need_factor
            } else {
                it % o.refactor_every.max(1) == 0
            };
            if refactor {
                if !jac_fresh {
                    system.evaluate(x, &mut self.r, Some(&mut self.jac))?;
                    floor = self.floor(x);
                }
                self.factored = false;
                self.solver
                    .factorize(&self.jac)
                    .map_err(|e| diverged(format!("iteration {it}: {e}"), &history))?;
                self.factored = true;
                factorizations += 1;
                stale = false;
                need_factor = false;
            }
            jac_fresh = false;
            for (d, r) in self.dx.iter_mut().zip(&self.r) {
                *d = -r;
            }
            self.solver
                .solve_in_place(&mut self.dx)
                .map_err(|e| diverged(format!("iteration {it}: {e}"), &history))?;
            // Backtracking line search on |r|.
            let rnorm_before = rnorm;
            let mut step = 1.0;
            let mut accepted = false;
            let mut last_eval_error: Option<FemError> = None;
            let tries = if o.line_search { o.max_backtracks } else { 0 };
            // After three damped steps in a row, one full step (watchdog): a residual
            // that falls only by tiny steps is the sign of a path Newton takes in a few
            // full steps (large rotations of a slender body).
            let watchdog =
                o.line_search && damped_in_a_row >= 3 && fallbacks < o.full_step_fallbacks;
            if watchdog {
                if let Some(rt) = self.full_step_residual(system, x) {
                    accepted = true;
                    rnorm = rt;
                    fallbacks += 1;
                    damped_in_a_row = 0;
                }
            }
            for _ in 0..=(if accepted { 0 } else { tries }) {
                if accepted {
                    break;
                }
                for ((xt, xi), di) in self.x_trial.iter_mut().zip(x.iter()).zip(&self.dx) {
                    *xt = xi + step * di;
                }
                let rt = match system.evaluate(&self.x_trial, &mut self.r_trial, None) {
                    Ok(()) => norm2(&self.r_trial),
                    Err(e) => {
                        // e.g. an element inverted at the trial point: try a shorter step
                        last_eval_error = Some(e);
                        f64::INFINITY
                    }
                };
                if rt.is_finite() && (!o.line_search || rt <= (1.0 - 1e-4 * step) * rnorm) {
                    accepted = true;
                    rnorm = rt;
                    break;
                }
                step *= 0.5;
            }
            if reuse && stale && (!accepted || step < 1.0) {
                // The kept factors gave no (or only a damped) decrease: refactor at
                // the current iterate and take this iteration again.
                need_factor = true;
                rnorm = rnorm_before;
                continue;
            }
            if !accepted && o.line_search && fallbacks_in_a_row < o.full_step_fallbacks {
                // non-monotone fallback: the full step, if its residual is finite
                if let Some(rt) = self.full_step_residual(system, x) {
                    accepted = true;
                    rnorm = rt;
                    step = 1.0;
                    fallbacks_in_a_row += 1;
                    fallbacks += 1;
                }
            } else if accepted {
                fallbacks_in_a_row = 0;
            }
            if accepted && step < 1.0 {
                damped_in_a_row += 1;
            } else if accepted {
                damped_in_a_row = 0;
            }
            if !accepted {
                let why = match (&last_eval_error, o.line_search) {
                    (Some(e), _) => format!(
                        "iteration {it}: the residual could not be evaluated at the trial point(s), last error: {e}"
                    ),
                    (None, true) => format!(
                        "iteration {it}: the line search found no decrease of the residual in {} halvings \
                         (after {fallbacks_in_a_row} full steps in a row without one); try more load \
                         steps (or a smaller time step), or the line search off",
                        o.max_backtracks
                    ),
                    (None, false) => format!("iteration {it}: the residual became non-finite"),
                };
                return Err(diverged(why, &history));
            }
            let r_prev = history.last().copied().unwrap_or(rnorm);
            x.copy_from_slice(&self.x_trial);
            std::mem::swap(&mut self.r, &mut self.r_trial);
            history.push(rnorm);
            if reuse {
                // The factors are of an earlier iterate from now on.
                stale = true;
                if rnorm > o.reuse_max_ratio * r_prev {
                    need_factor = true;
                }
            }
            let dxn = step * norm2(&self.dx);
            let xn = norm2(x);
            let tolerance = rnorm <= o.atol
                || rnorm <= o.rtol * r0
                || (dxn <= o.xtol * (1.0 + xn) && rnorm <= o.rtol.sqrt() * r0);
            if tolerance {
                return Ok(NewtonReport {
                    iterations: it + 1,
                    residual_history: history,
                    factorizations,
                    stopped_at_floor: false,
                    residual_floor: floor,
                });
            }
            if !reuse && (o.refactor_every <= 1 || (it + 1) % o.refactor_every == 0) {
                system.evaluate(x, &mut self.r, Some(&mut self.jac))?;
                floor = self.floor(x);
                jac_fresh = true;
            }
        }
        Err(diverged(
            format!(
                "no convergence in {} iterations ({fallbacks} full steps taken where the line \
                 search found no decrease); try more load steps (or a smaller time step), more \
                 iterations, or the line search off",
                o.max_iterations
            ),
            &history,
        ))
    }
}
