//! Extra contributions to the structural residual and tangent (contact, springs, ...).
//!
//! The solid solvers know nothing about contact. Anything that adds a force
//! `f_c(u)` [N/m] to the equilibrium of the structure implements
//! [`SolidContribution`]: the static solve then finds `f_int(u) + f_c(u) = f_ext(u)`
//! and HHT-alpha treats `f_c` like the internal force (weighted `1 + alpha` at
//! `t_{n+1}` and `-alpha` at `t_n`), with `d f_c / d u` added to the tangent, so
//! Newton keeps its quadratic convergence when the contribution's tangent is
//! consistent. The protocol of a step (a load step, or a time step) is:
//!
//! 1. Newton solves with [`SolidContribution::add_force`] evaluated at every iterate
//!    (the contribution may redo its search there: it is handed the current `u`);
//! 2. [`SolidContribution::augment`] is called at the converged `u`; if it returns
//!    `false` (e.g. augmented-Lagrangian multipliers were updated), Newton solves
//!    again from there, until every contribution returns `true`;
//! 3. [`SolidContribution::commit`] is called once at the accepted `u`, where
//!    history (e.g. the friction state) moves on.
//!
//! Couplings between dofs that are in no common cell (contact between two bodies)
//! must be in the fixed sparsity pattern before a solver builds its factorization:
//! [`SolidContribution::couplings`] lists them, and the solvers reserve them through
//! [`super::SolidModel::reserve_couplings`] before they start.

use super::model::SolidModel;
use crate::error::Result;
use crate::stateio::{StateReader, StateWriter};
use std::any::Any;

/// A force `f_c(u)` added to the internal force of a [`SolidModel`]. See the module docs.
pub trait SolidContribution: Send + Sync {
    /// Groups of dofs whose mutual couplings the tangent may fill (each group is
    /// coupled all-to-all in the pattern).
    fn couplings(&self, model: &SolidModel) -> Result<Vec<Vec<usize>>>;

    /// Adds `f_c(u)` [N/m] to `force` and, if given, `d f_c / d u` to `tangent`
    /// (values on `model.pattern()`). Must not change history: it is also called at
    /// line-search trial points.
    fn add_force(
        &mut self,
        model: &SolidModel,
        u: &[f64],
        force: &mut [f64],
        tangent: Option<&mut [f64]>,
    ) -> Result<()>;

    /// The first Newton iterate of a time step, at a predictor `u` of the step that
    /// started from the committed state `u_committed`: adds the force and tangent as
    /// [`SolidContribution::add_force`] does (the default). A contribution with an
    /// active set that the predictor does not resolve (a penalty contact, whose
    /// surfaces move by `dt` times their relative velocity at the predictor, more than
    /// their penetration) may instead linearize its committed state about
    /// `u_committed` here, so that the first Newton correction is built on it.
    fn add_force_predicted(
        &mut self,
        model: &SolidModel,
        u_committed: &[f64],
        u: &[f64],
        force: &mut [f64],
        tangent: Option<&mut [f64]>,
    ) -> Result<()> {
        let _ = u_committed;
        self.add_force(model, u, force, tangent)
    }

    /// Called at a converged `u`: returns `true` if the contribution accepts it,
    /// `false` if it changed its own parameters (multipliers) so that Newton must
    /// solve again. It must return an error rather than `false` forever. `dt_s` is
    /// the time step [s] (0 for a static load step).
    fn augment(&mut self, _model: &SolidModel, _u: &[f64], _dt_s: f64) -> Result<bool> {
        Ok(true)
    }

    /// The step ended at `u` (accepted): move history on. `dt_s` is the time step
    /// [s] (0 for a static load step).
    fn commit(&mut self, _model: &SolidModel, _u: &[f64], _dt_s: f64) -> Result<()> {
        Ok(())
    }

    /// A copy of the history that [`SolidContribution::commit`] moves on (friction
    /// state, multipliers), for checkpoints; `None` if there is none to keep.
    fn snapshot(&self) -> Option<Box<dyn Any + Send + Sync>> {
        None
    }

    /// Goes back to a [`SolidContribution::snapshot`] of this contribution.
    fn restore(&mut self, _snapshot: &(dyn Any + Send + Sync)) -> Result<()> {
        Ok(())
    }

    /// Writes everything the contribution's future (and its results until the next
    /// evaluation) depends on to a checkpoint stream, read back by
    /// [`SolidContribution::load_state`]. The default writes nothing, which is right
    /// only for a contribution without history: one that has a
    /// [`SolidContribution::snapshot`] and does not write its state refuses.
    fn save_state(&self, _w: &mut StateWriter) -> Result<()> {
        if self.snapshot().is_some() {
            return Err(crate::FemError::Checkpoint(
                "a solid contribution with history cannot be written to a checkpoint (it \
                 does not implement save_state)"
                    .into(),
            ));
        }
        Ok(())
    }

    /// Reads what [`SolidContribution::save_state`] wrote.
    fn load_state(&mut self, _r: &mut StateReader) -> Result<()> {
        Ok(())
    }

    /// For downcasting to the concrete type (to read its results).
    fn as_any(&self) -> &dyn Any;
    /// For downcasting to the concrete type (to change its settings).
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

/// Adds the forces (and tangents) of all `contributions` at `u` (borrowed, as the
/// static solve holds them, or boxed, as the HHT integrator owns them).
pub(crate) fn add_all<'c, C: std::ops::DerefMut<Target = dyn SolidContribution + 'c>>(
    contributions: &mut [C],
    model: &SolidModel,
    u: &[f64],
    force: &mut [f64],
    mut tangent: Option<&mut [f64]>,
) -> Result<()> {
    for c in contributions.iter_mut() {
        c.add_force(model, u, force, tangent.as_deref_mut())?;
    }
    Ok(())
}

/// Reserves the couplings of all `contributions` in the model's pattern.
pub(crate) fn reserve_all(
    contributions: &[&mut dyn SolidContribution],
    model: &mut SolidModel,
) -> Result<()> {
    let mut groups = Vec::new();
    for c in contributions {
        groups.extend(c.couplings(model)?);
    }
    model.reserve_couplings(&groups)
}

/// Calls `augment` on every contribution (static step); `true` if all accept `u`.
pub(crate) fn augment_all(
    contributions: &mut [&mut dyn SolidContribution],
    model: &SolidModel,
    u: &[f64],
) -> Result<bool> {
    let mut all = true;
    for c in contributions.iter_mut() {
        // every contribution updates, even after one has asked for another solve
        all &= c.augment(model, u, 0.0)?;
    }
    Ok(all)
}

/// Calls `commit` on every contribution.
pub(crate) fn commit_all(
    contributions: &mut [&mut dyn SolidContribution],
    model: &SolidModel,
    u: &[f64],
    dt_s: f64,
) -> Result<()> {
    for c in contributions.iter_mut() {
        c.commit(model, u, dt_s)?;
    }
    Ok(())
}
