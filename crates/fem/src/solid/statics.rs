//! Static equilibrium `f_int(u) = lambda f_ext(u)` by load stepping with Newton.
//!
//! The load factor rises in equal steps `lambda_k = k / n`; at each step the
//! prescribed displacements move linearly from their starting values to their
//! targets, the previous solution is the initial guess, and Newton (consistent
//! tangent including the follower-pressure stiffness, line search) solves the step.
//! Extra contributions (contact) enter through [`solve_static_with`]: each load
//! step is solved, augmented and committed as [`super::contribution`] describes.

use super::contribution::{self, SolidContribution};
use super::model::SolidModel;
use crate::error::{FemError, Result};
use crate::linsolve::SolverKind;
use crate::newton::{Newton, NewtonOptions, NewtonReport, NonlinearSystem};

/// What a static solve reports: one Newton report per Newton solve (a load step
/// without contributions has one; with augmented-Lagrangian contributions, one
/// per multiplier update), and the number of solves of each load step.
#[derive(Debug, Clone)]
pub struct StaticReport {
    pub steps: Vec<NewtonReport>,
    /// Newton solves per load step (1 + number of multiplier updates).
    pub solves_per_step: Vec<usize>,
}

impl StaticReport {
    /// Total Newton iterations.
    pub fn total_iterations(&self) -> usize {
        self.steps.iter().map(|s| s.iterations).sum()
    }
}

struct StaticSystem<'a, 'c> {
    model: &'a mut SolidModel,
    contributions: &'a mut [&'c mut dyn SolidContribution],
    scale: f64,
    fext: Vec<f64>,
}

impl NonlinearSystem for StaticSystem<'_, '_> {
    fn evaluate(&mut self, x: &[f64], r: &mut [f64], mut jac: Option<&mut [f64]>) -> Result<()> {
        self.model.internal_force(x, Some(r), jac.as_deref_mut())?;
        contribution::add_all(self.contributions, self.model, x, r, jac.as_deref_mut())?;
        self.model
            .external_force(x, self.scale, &mut self.fext, jac.as_deref_mut());
        for (ri, fi) in r.iter_mut().zip(&self.fext) {
            *ri -= fi;
        }
        self.model.apply_constraints(jac, Some(r));
        Ok(())
    }
}

/// Solves for the static equilibrium under the model's loads and prescribed
/// displacements in `load_steps` equal steps, starting from (and overwriting) `u`.
pub fn solve_static(
    model: &mut SolidModel,
    u: &mut [f64],
    load_steps: usize,
    options: NewtonOptions,
) -> Result<StaticReport> {
    solve_static_with(model, u, load_steps, options, &mut [])
}

/// Halvings of a failed load step before the static solve gives up.
pub const MAX_LOAD_CUTS: u32 = 5;

/// As [`solve_static`], with extra force contributions (e.g. contact pairs) whose
/// couplings are first reserved in the model's pattern. Each load step is solved
/// again after every `augment` that asks for it, then committed. A load step whose
/// Newton iteration fails is taken again as two halves (down to `1/2^MAX_LOAD_CUTS`
/// of it), from the last accepted state.
pub fn solve_static_with(
    model: &mut SolidModel,
    u: &mut [f64],
    load_steps: usize,
    options: NewtonOptions,
    contributions: &mut [&mut dyn SolidContribution],
) -> Result<StaticReport> {
    if load_steps == 0 {
        return Err(FemError::InvalidInput(
            "load_steps = 0 is not allowed (must be >= 1)".into(),
        ));
    }
    if u.len() != model.n_dofs() {
        return Err(FemError::InvalidInput(format!(
            "displacement of length {} for a model with {} dofs",
            u.len(),
            model.n_dofs()
        )));
    }
    contribution::reserve_all(contributions, model)?;
    let mut newton = Newton::new(model.pattern().clone(), SolverKind::Lu, options)?;
    let start: Vec<f64> = model.dirichlet().dofs().iter().map(|&d| u[d]).collect();
    let targets = model.prescribed_values().to_vec();
    let dofs = model.dirichlet().dofs().to_vec();
    let n = model.n_dofs();
    let mut steps = Vec::with_capacity(load_steps);
    let mut solves_per_step = Vec::with_capacity(load_steps);
    // Load factor reached, and the increment: `1 / load_steps`, halved (down to
    // `1 / (load_steps 2^MAX_LOAD_CUTS)`) when a step fails and grown back after two
    // good ones. A failed step leaves no trace: `u` and the contributions' history go
    // back to the last accepted step.
    let full = 1.0 / load_steps as f64;
    let mut lambda0 = 0.0;
    let mut inc = full;
    let mut good_in_a_row = 0;
    let mut k = 0;
    while lambda0 < 1.0 - 1e-12 {
        k += 1;
        let lambda = (lambda0 + inc).min(1.0);
        let u_saved = u.to_vec();
        let saved: Vec<_> = contributions.iter().map(|c| c.snapshot()).collect();
        let steps_before = steps.len();
        let attempt = (|| -> Result<usize> {
            for ((&d, &s), &g) in dofs.iter().zip(&start).zip(&targets) {
                u[d] = s + lambda * (g - s);
            }
            let mut solves = 0;
            // Later solves of a step (after multiplier updates) start near the solution:
            // they are held to the absolute accuracy of the first, not to `rtol` of their
            // own small initial residual (unreachable below round-off).
            newton.options.atol = options.atol;
            loop {
                let mut sys = StaticSystem {
                    model,
                    contributions,
                    scale: lambda,
                    fext: vec![0.0; n],
                };
                let rep = newton.solve(&mut sys, u)?;
                if solves == 0 {
                    let r0 = rep.residual_history.first().copied().unwrap_or(0.0);
                    newton.options.atol = options.atol.max(options.rtol * r0);
                }
                steps.push(rep);
                solves += 1;
                if contribution::augment_all(contributions, model, u)? {
                    break;
                }
            }
            Ok(solves)
        })();
        match attempt {
            Ok(solves) => {
                contribution::commit_all(contributions, model, u, 0.0)?;
                solves_per_step.push(solves);
                lambda0 = lambda;
                good_in_a_row += 1;
                if good_in_a_row >= 2 && inc < full {
                    inc = (2.0 * inc).min(full);
                    good_in_a_row = 0;
                }
            }
            Err(FemError::NewtonDiverged { reason, history })
                if inc > full / (1u64 << MAX_LOAD_CUTS) as f64 * 1.5 =>
            {
                let _ = (reason, history);
                u.copy_from_slice(&u_saved);
                for (c, sn) in contributions.iter_mut().zip(&saved) {
                    if let Some(sn) = sn {
                        c.restore(sn.as_ref())?;
                    }
                }
                steps.truncate(steps_before);
                inc *= 0.5;
                good_in_a_row = 0;
            }
            Err(FemError::NewtonDiverged { reason, history }) => {
                return Err(FemError::NewtonDiverged {
                    reason: format!(
                        "load step {k} (factor {lambda}, increment {inc:.3e} after {MAX_LOAD_CUTS} halvings of 1/{load_steps}): {reason}"
                    ),
                    history,
                })
            }
            Err(e) => return Err(e),
        }
    }
    Ok(StaticReport {
        steps,
        solves_per_step,
    })
}
