//! Static equilibrium `f_int(u) = lambda f_ext(u)` by load stepping with Newton.
//!
//! The load factor rises in equal steps `lambda_k = k / n`; at each step the
//! prescribed displacements move linearly from their starting values to their
//! targets, the previous solution is the initial guess, and Newton (consistent
//! tangent including the follower-pressure stiffness, line search) solves the step.

use super::model::SolidModel;
use crate::error::{FemError, Result};
use crate::linsolve::SolverKind;
use crate::newton::{Newton, NewtonOptions, NewtonReport, NonlinearSystem};

/// What a static solve reports: one Newton report per load step.
#[derive(Debug, Clone)]
pub struct StaticReport {
    pub steps: Vec<NewtonReport>,
}

impl StaticReport {
    /// Total Newton iterations.
    pub fn total_iterations(&self) -> usize {
        self.steps.iter().map(|s| s.iterations).sum()
    }
}

struct StaticSystem<'a> {
    model: &'a mut SolidModel,
    scale: f64,
    fext: Vec<f64>,
}

impl NonlinearSystem for StaticSystem<'_> {
    fn evaluate(&mut self, x: &[f64], r: &mut [f64], mut jac: Option<&mut [f64]>) -> Result<()> {
        self.model.internal_force(x, Some(r), jac.as_deref_mut())?;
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
    let mut newton = Newton::new(model.pattern().clone(), SolverKind::Lu, options)?;
    let start: Vec<f64> = model.dirichlet().dofs().iter().map(|&d| u[d]).collect();
    let targets = model.prescribed_values().to_vec();
    let dofs = model.dirichlet().dofs().to_vec();
    let n = model.n_dofs();
    let mut steps = Vec::with_capacity(load_steps);
    for k in 1..=load_steps {
        let lambda = k as f64 / load_steps as f64;
        for ((&d, &s), &g) in dofs.iter().zip(&start).zip(&targets) {
            u[d] = s + lambda * (g - s);
        }
        let mut sys = StaticSystem {
            model,
            scale: lambda,
            fext: vec![0.0; n],
        };
        let rep = newton.solve(&mut sys, u).map_err(|e| match e {
            FemError::NewtonDiverged { reason, history } => FemError::NewtonDiverged {
                reason: format!("load step {k}/{load_steps} (factor {lambda}): {reason}"),
                history,
            },
            other => other,
        })?;
        steps.push(rep);
    }
    Ok(StaticReport { steps })
}
