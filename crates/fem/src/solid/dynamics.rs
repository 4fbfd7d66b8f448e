//! Transient dynamics by the HHT-alpha method (Hilber, Hughes & Taylor 1977).
//!
//! Semi-discrete equations `M a + C v + f_int(u) = f_ext(u, t)`. With `alpha` in
//! `[-1/3, 0]`, `gamma = (1 - 2 alpha)/2`, `beta = (1 - alpha)^2 / 4` (second order,
//! unconditionally stable; `alpha = 0` is the trapezoidal rule, which conserves the
//! energy of a linear undamped system; `alpha < 0` damps high frequencies, with
//! spectral radius `(1 + alpha)/(1 - alpha)` as `omega dt -> infinity`), a step solves
//!
//! `M a_{n+1} + (1 + alpha) g_{n+1} - alpha g_n = 0`, `g = C v + f_int(u) - f_ext(u, t)`,
//!
//! `u_{n+1} = u_n + dt v_n + dt^2 ((1/2 - beta) a_n + beta a_{n+1})`,
//! `v_{n+1} = v_n + dt ((1 - gamma) a_n + gamma a_{n+1})`
//!
//! for `u_{n+1}` by Newton (from the constant-velocity predictor `u_n + dt v_n`, or
//! from `u_n` if Newton fails from there) with the tangent
//! `M / (beta dt^2) + (1 + alpha) (gamma C / (beta dt) + K_T - K_ext)`.
//! The force at the previous step, `g_n`, is kept, so a step costs the Newton
//! iterations only. External loads (pressure values, nodal forces, prescribed
//! displacements) may be changed between steps through [`HhtIntegrator::model_mut`];
//! the values set before a step are those at `t_{n+1}`. All work vectors are
//! allocated in [`HhtIntegrator::new`]: a step allocates nothing but the Newton
//! residual history.
//!
//! Extra contributions (contact, [`super::SolidContribution`]) given to
//! [`HhtIntegrator::with_contributions`] act at `t_{n+1}` in full, outside the alpha
//! weighting: `M a_{n+1} + (1 + alpha) g_{n+1} - alpha g_n + f_c(u_{n+1}) = 0`. A
//! contact force weighted like `g` would act on (`-alpha f_c(u_n)`) through the step
//! after the bodies separate and push them apart with energy they never had.
//! After Newton converges each contribution is asked to `augment` (Newton solves
//! again while one updates its multipliers) and then to `commit` the step. In the
//! first iterate from the predictor the contributions are evaluated by
//! [`super::SolidContribution::add_force_predicted`], where a contact linearizes its
//! committed state ([`HhtOptions::contribution_predictor`]).

// Index loops over several same-length vectors at once.
#![allow(clippy::needless_range_loop)]

use super::contribution::SolidContribution;
use super::model::SolidModel;
use crate::error::{FemError, Result};
use crate::linsolve::{SolverKind, SparseLu};
use crate::newton::{Newton, NewtonOptions, NonlinearSystem};
use crate::stateio::{StateReader, StateWriter};

/// Options of the HHT-alpha integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HhtOptions {
    /// HHT parameter in `[-1/3, 0]` (0 = trapezoidal rule).
    pub alpha: f64,
    /// Time step [s].
    pub dt_s: f64,
    /// Newton options of each step.
    pub newton: NewtonOptions,
    /// Factor the step's matrix on the Rayon pool (`true`) or on the calling thread
    /// (`false`, the default): faer's parallel sparse LU was the slower on the folds'
    /// 11 272 unknowns, 43.6 against 33.4 ms a factorization on 2 cores
    /// (`crates/coupling/examples/solid_cost.rs`); the assembly stays parallel.
    pub parallel_factorization: bool,
    /// In the first Newton iterate from the constant-velocity predictor, evaluate the
    /// extra contributions by [`SolidContribution::add_force_predicted`] (default
    /// `true`; `false`: by `add_force`, at the predictor like any iterate). A contact
    /// pair there linearizes the elements closed at `u_n` about `u_n`: at the
    /// predictor, surfaces in contact have moved apart or into each other by `dt` times
    /// their relative velocity, which exceeds the penetration of a penalty contact by
    /// orders of magnitude, so the active set seen there is noise (in the fold
    /// transient all 64 closed nodes were open at the predictor of one step in three),
    /// and the first Newton correction, built on it, gained little.
    pub contribution_predictor: bool,
}

impl HhtOptions {
    /// Options with the default Newton settings.
    pub fn new(alpha: f64, dt_s: f64) -> Self {
        HhtOptions {
            alpha,
            dt_s,
            newton: NewtonOptions::default(),
            parallel_factorization: false,
            contribution_predictor: true,
        }
    }
    /// Newmark `(gamma, beta)` of this alpha.
    pub fn newmark(&self) -> (f64, f64) {
        let a = self.alpha;
        (0.5 * (1.0 - 2.0 * a), 0.25 * (1.0 - a) * (1.0 - a))
    }
    fn validate(&self) -> Result<()> {
        if !(self.alpha >= -1.0 / 3.0 && self.alpha <= 0.0) {
            return Err(FemError::InvalidInput(format!(
                "HHT alpha = {} is not allowed (must be in [-1/3, 0])",
                self.alpha
            )));
        }
        if !(self.dt_s > 0.0 && self.dt_s.is_finite()) {
            return Err(FemError::InvalidInput(format!(
                "time step dt = {} s is not allowed (must be finite and > 0)",
                self.dt_s
            )));
        }
        Ok(())
    }
}

/// State of a transient solid: displacement [m], velocity [m/s], acceleration
/// [m/s^2] (interleaved per node) and time [s].
#[derive(Debug, Clone, PartialEq)]
pub struct SolidState {
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    pub t_s: f64,
}

impl SolidState {
    /// Rest at `t = 0`.
    pub fn zeros(n_dofs: usize) -> Self {
        SolidState {
            u: vec![0.0; n_dofs],
            v: vec![0.0; n_dofs],
            a: vec![0.0; n_dofs],
            t_s: 0.0,
        }
    }
}

/// What one step reports.
#[derive(Debug, Clone, PartialEq)]
pub struct StepReport {
    /// Newton iterations, summed over the solves of the step.
    pub newton_iterations: usize,
    /// Newton solves (1 + multiplier updates of the contributions).
    pub solves: usize,
    pub factorizations: usize,
    /// Residual norm per Newton iteration.
    pub residual_history: Vec<f64>,
}

/// Work vectors of a step.
#[derive(Debug, Clone)]
struct Work {
    a1: Vec<f64>,
    v1: Vec<f64>,
    fint: Vec<f64>,
    fext: Vec<f64>,
    tmp: Vec<f64>,
    tmp2: Vec<f64>,
    /// Force of the contributions at the last evaluation.
    fc: Vec<f64>,
    last_x: Vec<f64>,
}

/// What [`HhtIntegrator::checkpoint`] saves.
pub struct HhtCheckpoint {
    state: SolidState,
    g_prev: Vec<f64>,
    nodal_forces: Vec<f64>,
    contributions: Vec<Option<Box<dyn std::any::Any + Send + Sync>>>,
}

impl HhtCheckpoint {
    /// The saved state.
    pub fn state(&self) -> &SolidState {
        &self.state
    }
}

/// HHT-alpha integrator owning its model, state, Newton solver and work vectors.
pub struct HhtIntegrator {
    model: SolidModel,
    options: HhtOptions,
    state: SolidState,
    /// `g_n = C v_n + f_int(u_n) - f_ext(u_n, t_n)`.
    g_prev: Vec<f64>,
    newton: Newton,
    work: Work,
    x: Vec<f64>,
    contributions: Vec<Box<dyn SolidContribution>>,
}

struct HhtSystem<'a> {
    model: &'a mut SolidModel,
    contributions: &'a mut [Box<dyn SolidContribution>],
    state: &'a SolidState,
    g_prev: &'a [f64],
    work: &'a mut Work,
    alpha: f64,
    gamma: f64,
    dt: f64,
    c0: f64,
    c1: f64,
    c2: f64,
    damped: bool,
    /// The next evaluation is the first iterate from the constant-velocity predictor:
    /// the contributions are asked for `add_force_predicted` (cleared by it).
    predicted: bool,
}

impl NonlinearSystem for HhtSystem<'_> {
    fn evaluate(&mut self, x: &[f64], r: &mut [f64], mut jac: Option<&mut [f64]>) -> Result<()> {
        let s = self.state;
        let w = &mut *self.work;
        for i in 0..x.len() {
            w.a1[i] = self.c0 * (x[i] - s.u[i]) - self.c1 * s.v[i] - self.c2 * s.a[i];
            w.v1[i] = s.v[i] + self.dt * ((1.0 - self.gamma) * s.a[i] + self.gamma * w.a1[i]);
        }
        self.model
            .internal_force(x, Some(&mut w.fint), jac.as_deref_mut())?;
        self.model
            .external_force(x, 1.0, &mut w.fext, jac.as_deref_mut());
        w.last_x.copy_from_slice(x);
        let ap = 1.0 + self.alpha;
        self.model.mass_matrix().mul_vec(&w.a1, &mut w.tmp);
        if self.damped {
            self.model.damping_matrix().mul_vec(&w.v1, &mut w.tmp2);
        } else {
            w.tmp2.iter_mut().for_each(|v| *v = 0.0);
        }
        for i in 0..x.len() {
            r[i] =
                w.tmp[i] + ap * (w.tmp2[i] + w.fint[i] - w.fext[i]) - self.alpha * self.g_prev[i];
        }
        if let Some(j) = jac.as_deref_mut() {
            let m = &self.model.mass_matrix().values;
            let c = &self.model.damping_matrix().values;
            let cg = ap * self.gamma * self.c1;
            for k in 0..j.len() {
                j[k] = ap * j[k] + self.c0 * m[k] + if self.damped { cg * c[k] } else { 0.0 };
            }
        }
        if !self.contributions.is_empty() {
            w.fc.iter_mut().for_each(|v| *v = 0.0);
            if std::mem::take(&mut self.predicted) {
                for c in self.contributions.iter_mut() {
                    c.add_force_predicted(self.model, &s.u, x, &mut w.fc, jac.as_deref_mut())?;
                }
            } else {
                super::contribution::add_all(
                    self.contributions,
                    self.model,
                    x,
                    &mut w.fc,
                    jac.as_deref_mut(),
                )?;
            }
            for i in 0..x.len() {
                r[i] += w.fc[i];
            }
        }
        self.model.apply_constraints(jac, Some(r));
        Ok(())
    }
}

impl HhtIntegrator {
    /// An integrator from `initial` (its acceleration is recomputed from the equation
    /// of motion, zero at constrained dofs).
    pub fn new(model: SolidModel, initial: SolidState, options: HhtOptions) -> Result<Self> {
        Self::with_contributions(model, initial, options, Vec::new())
    }

    /// As [`HhtIntegrator::new`], with extra force contributions (e.g. contact pairs),
    /// whose couplings are first reserved in the model's pattern.
    pub fn with_contributions(
        mut model: SolidModel,
        initial: SolidState,
        options: HhtOptions,
        contributions: Vec<Box<dyn SolidContribution>>,
    ) -> Result<Self> {
        options.validate()?;
        let mut groups = Vec::new();
        for c in &contributions {
            groups.extend(c.couplings(&model)?);
        }
        model.reserve_couplings(&groups)?;
        let n = model.n_dofs();
        for (name, v) in [("u", &initial.u), ("v", &initial.v), ("a", &initial.a)] {
            if v.len() != n {
                return Err(FemError::InvalidInput(format!(
                    "initial state '{name}' of length {} for a model with {n} dofs",
                    v.len()
                )));
            }
        }
        let mut newton = Newton::new(model.pattern().clone(), SolverKind::Lu, options.newton)?;
        newton.set_sequential(!options.parallel_factorization);
        let work = Work {
            a1: vec![0.0; n],
            v1: vec![0.0; n],
            fint: vec![0.0; n],
            fext: vec![0.0; n],
            tmp: vec![0.0; n],
            tmp2: vec![0.0; n],
            fc: vec![0.0; n],
            last_x: vec![0.0; n],
        };
        let mut it = HhtIntegrator {
            model,
            options,
            state: initial,
            g_prev: vec![0.0; n],
            newton,
            work,
            x: vec![0.0; n],
            contributions,
        };
        it.refresh_force()?;
        // Consistent initial acceleration: M a_0 = -g_0 - f_c(u_0) on the free dofs.
        let mut mvals = it.model.mass_matrix().values.clone();
        it.model.apply_constraints(Some(&mut mvals), None);
        let mut lu = SparseLu::new(it.model.pattern().clone())?;
        lu.factorize(&mvals)?;
        let mut fc0 = vec![0.0; n];
        super::contribution::add_all(
            &mut it.contributions,
            &it.model,
            &it.state.u,
            &mut fc0,
            None,
        )?;
        let mut a0: Vec<f64> = it.g_prev.iter().zip(&fc0).map(|(g, f)| -g - f).collect();
        it.model.apply_constraints(None, Some(&mut a0));
        lu.solve_in_place(&mut a0)?;
        it.state.a = a0;
        Ok(it)
    }

    /// Recomputes `g_n` from the current state.
    fn refresh_force(&mut self) -> Result<()> {
        let w = &mut self.work;
        let s = &self.state;
        // The contributions are not part of `g_n`: the step's residual takes them at
        // t_{n+1} only (weight 1), as `step` leaves `g_prev` too. (Including them here
        // counted a pre-stressed contact twice in the initial acceleration, and gave the
        // first step a spurious force `-alpha f_c(u_0)`.)
        self.model.internal_force(&s.u, Some(&mut w.fint), None)?;
        self.model.external_force(&s.u, 1.0, &mut w.fext, None);
        if self.model.is_damped() {
            self.model.damping_matrix().mul_vec(&s.v, &mut w.tmp2);
        } else {
            w.tmp2.iter_mut().for_each(|v| *v = 0.0);
        }
        for i in 0..self.g_prev.len() {
            self.g_prev[i] = w.tmp2[i] + w.fint[i] - w.fext[i];
        }
        Ok(())
    }

    /// Advances one time step.
    ///
    /// On failure (Newton divergence, inverted element) the state is left at `t_n`.
    pub fn step(&mut self) -> Result<StepReport> {
        let (gamma, beta) = self.options.newmark();
        let dt = self.options.dt_s;
        // Absolute residual tolerance on the scale of the forces at t_n, so that a good
        // predictor (small initial residual) does not make the relative test
        // unreachable below round-off: `rtol` times the force scale, or `rtol` times
        // `|M u_n| / (beta dt^2)`, the residual of a relative displacement change of
        // `rtol` through the inertia term (whose acceleration is a difference of
        // displacements times `1 / (beta dt^2)`: its round-off sets the floor).
        let (forces, inertia) = self.force_scale(1.0 / (beta * dt * dt));
        self.newton.options.atol = self
            .options
            .newton
            .atol
            .max(self.options.newton.rtol * forces)
            .max(self.options.newton.rtol * inertia);
        let damped = self.model.is_damped();
        // Predictor: constant velocity, u_n + dt v_n (on the layered benchmark it needs
        // fewer Newton iterations than the constant-acceleration predictor, whose
        // accelerations are noisy in thin layers); if Newton fails from there (e.g. an
        // element inverted), start again from u_n.
        let mut result = Err(FemError::InvalidInput(String::new()));
        let mut iterations = 0;
        let mut solves = 0;
        for predictor in [true, false] {
            for i in 0..self.x.len() {
                let s = &self.state;
                self.x[i] = if predictor {
                    s.u[i] + dt * s.v[i]
                } else {
                    s.u[i]
                };
            }
            self.model.set_prescribed(&mut self.x, 1.0);
            iterations = 0;
            solves = 0;
            result = loop {
                let mut sys = HhtSystem {
                    model: &mut self.model,
                    contributions: &mut self.contributions,
                    state: &self.state,
                    g_prev: &self.g_prev,
                    work: &mut self.work,
                    alpha: self.options.alpha,
                    gamma,
                    dt,
                    c0: 1.0 / (beta * dt * dt),
                    c1: 1.0 / (beta * dt),
                    c2: 0.5 / beta - 1.0,
                    damped,
                    predicted: predictor && solves == 0 && self.options.contribution_predictor,
                };
                let rep = self.newton.solve(&mut sys, &mut self.x);
                let Ok(rep) = rep else { break rep };
                iterations += rep.iterations;
                solves += 1;
                let mut all = true;
                for c in self.contributions.iter_mut() {
                    match c.augment(&self.model, &self.x, dt) {
                        Ok(done) => all &= done,
                        Err(e) => return Err(e),
                    }
                }
                if all {
                    break Ok(rep);
                }
            };
            if result.is_ok() {
                break;
            }
        }
        let rep = result.map_err(|e| match e {
            FemError::NewtonDiverged { reason, history } => FemError::NewtonDiverged {
                reason: format!("HHT step to t = {:.6e} s: {reason}", self.state.t_s + dt),
                history,
            },
            FemError::InvalidInput(m) => FemError::InvalidInput(format!(
                "HHT step to t = {:.6e} s: {m}",
                self.state.t_s + dt
            )),
            other => other,
        })?;
        // Forces at the accepted iterate (reuse the last evaluation if it was there).
        if self.work.last_x != self.x {
            let w = &mut self.work;
            self.model
                .internal_force(&self.x, Some(&mut w.fint), None)?;
            self.model.external_force(&self.x, 1.0, &mut w.fext, None);
        }
        for c in self.contributions.iter_mut() {
            c.commit(&self.model, &self.x, dt)?;
        }
        let w = &mut self.work;
        let s = &mut self.state;
        let (c0, c1, c2) = (1.0 / (beta * dt * dt), 1.0 / (beta * dt), 0.5 / beta - 1.0);
        for i in 0..self.x.len() {
            let a1 = c0 * (self.x[i] - s.u[i]) - c1 * s.v[i] - c2 * s.a[i];
            s.v[i] += dt * ((1.0 - gamma) * s.a[i] + gamma * a1);
            s.a[i] = a1;
        }
        s.u.copy_from_slice(&self.x);
        s.t_s += dt;
        if damped {
            self.model.damping_matrix().mul_vec(&s.v, &mut w.tmp2);
        } else {
            w.tmp2.iter_mut().for_each(|v| *v = 0.0);
        }
        for i in 0..self.g_prev.len() {
            self.g_prev[i] = w.tmp2[i] + w.fint[i] - w.fext[i];
        }
        Ok(StepReport {
            newton_iterations: iterations,
            solves,
            factorizations: rep.factorizations,
            residual_history: rep.residual_history,
        })
    }

    /// `(|M a_n| + |f_int(u_n)| + |f_ext(u_n)|, c0 |M u_n|)` over the free dofs [N/m]
    /// (`work` holds the forces of the last converged step).
    fn force_scale(&mut self, c0: f64) -> (f64, f64) {
        let w = &mut self.work;
        let bc = self.model.dirichlet();
        let norm = |v: &[f64]| -> f64 {
            v.iter()
                .enumerate()
                .filter(|(i, _)| !bc.is_constrained(*i))
                .map(|(_, x)| x * x)
                .sum::<f64>()
                .sqrt()
        };
        self.model.mass_matrix().mul_vec(&self.state.a, &mut w.tmp);
        let forces = norm(&w.tmp) + norm(&w.fint) + norm(&w.fext);
        self.model.mass_matrix().mul_vec(&self.state.u, &mut w.tmp);
        (forces, c0 * norm(&w.tmp))
    }

    /// The current state.
    pub fn state(&self) -> &SolidState {
        &self.state
    }

    /// Restores a saved state (as returned by [`HhtIntegrator::state`]); the previous-step
    /// force is recomputed from it with the model's current loads.
    pub fn set_state(&mut self, state: SolidState) -> Result<()> {
        let n = self.model.n_dofs();
        if state.u.len() != n || state.v.len() != n || state.a.len() != n {
            return Err(FemError::InvalidInput(format!(
                "state vectors of lengths {}, {}, {} for a model with {n} dofs",
                state.u.len(),
                state.v.len(),
                state.a.len()
            )));
        }
        self.state = state;
        self.refresh_force()
    }

    /// A copy of everything a step changes (state, previous-step force, the
    /// contributions' history), to go back to with [`HhtIntegrator::restore`]: a
    /// retried step, or the sub-iterations of an implicit coupling.
    pub fn checkpoint(&self) -> HhtCheckpoint {
        HhtCheckpoint {
            state: self.state.clone(),
            g_prev: self.g_prev.clone(),
            nodal_forces: self.model.nodal_forces().to_vec(),
            contributions: self.contributions.iter().map(|c| c.snapshot()).collect(),
        }
    }

    /// Goes back to `cp` (taken from this integrator). Contributions without a
    /// snapshot keep their state.
    pub fn restore(&mut self, cp: &HhtCheckpoint) -> Result<()> {
        if cp.state.u.len() != self.model.n_dofs()
            || cp.contributions.len() != self.contributions.len()
        {
            return Err(FemError::InvalidInput(
                "HHT checkpoint of another model".into(),
            ));
        }
        self.state.clone_from(&cp.state);
        self.g_prev.clone_from(&cp.g_prev);
        self.model.set_nodal_forces(&cp.nodal_forces)?;
        for (c, s) in self.contributions.iter_mut().zip(&cp.contributions) {
            if let Some(s) = s {
                c.restore(s.as_ref())?;
            }
        }
        Ok(())
    }

    /// Writes everything the next steps depend on to a checkpoint stream: the state
    /// `u, v, a, t`, the previous-step force `g_n`, the nodal forces of the model, the
    /// forces of the last converged step (the next step's tolerance scale), the
    /// Newton factors kept for modified Newton (as the matrix they factor) and the
    /// contributions' state. Other loads and constraints are the model's as built.
    pub fn save_state(&self, w: &mut StateWriter) -> Result<()> {
        w.section("hht");
        let s = &self.state;
        w.f64s(&s.u);
        w.f64s(&s.v);
        w.f64s(&s.a);
        w.f64(s.t_s);
        w.f64(self.options.dt_s);
        w.f64s(&self.g_prev);
        w.f64s(self.model.nodal_forces());
        w.f64s(&self.work.fint);
        w.f64s(&self.work.fext);
        w.f64s(&self.work.last_x);
        match self.newton.kept_factorization() {
            Some(m) => {
                w.bool(true);
                w.f64s(m);
            }
            None => w.bool(false),
        }
        w.usize(self.contributions.len());
        for c in &self.contributions {
            c.save_state(w)?;
        }
        Ok(())
    }

    /// Reads what [`HhtIntegrator::save_state`] wrote, into an integrator of the same
    /// model (sizes are checked; the error names the value that does not fit).
    pub fn load_state(&mut self, r: &mut StateReader) -> Result<()> {
        r.section("hht")?;
        let n = self.model.n_dofs();
        let u = r.f64s_exact("hht.u", n)?;
        let v = r.f64s_exact("hht.v", n)?;
        let a = r.f64s_exact("hht.a", n)?;
        let t_s = r.f64("hht.t")?;
        let dt_s = r.f64("hht.dt")?;
        r.f64s_into("hht.g_prev", &mut self.g_prev)?;
        let forces = r.f64s_exact("hht.nodal_forces", n)?;
        r.f64s_into("hht.fint", &mut self.work.fint)?;
        r.f64s_into("hht.fext", &mut self.work.fext)?;
        r.f64s_into("hht.last_x", &mut self.work.last_x)?;
        if dt_s != self.options.dt_s {
            self.set_time_step(dt_s)?;
        }
        self.newton.invalidate_factorization();
        if r.bool("hht.kept_factorization")? {
            let m = r.f64s("hht.kept_factorization")?;
            self.newton.restore_factorization(&m)?;
        }
        let k = r.usize("hht.contributions")?;
        if k != self.contributions.len() {
            return Err(FemError::Checkpoint(format!(
                "{k} solid contributions in the checkpoint where this model has {}",
                self.contributions.len()
            )));
        }
        for c in self.contributions.iter_mut() {
            c.load_state(r)?;
        }
        self.model.set_nodal_forces(&forces)?;
        self.state = SolidState { u, v, a, t_s };
        Ok(())
    }

    /// The model (loads and constraints may be changed between steps).
    pub fn model(&self) -> &SolidModel {
        &self.model
    }
    /// Mutable model.
    pub fn model_mut(&mut self) -> &mut SolidModel {
        &mut self.model
    }
    /// The extra contributions (downcast with `as_any` to read their results).
    pub fn contributions(&self) -> &[Box<dyn SolidContribution>] {
        &self.contributions
    }
    /// Mutable extra contributions.
    pub fn contributions_mut(&mut self) -> &mut [Box<dyn SolidContribution>] {
        &mut self.contributions
    }
    /// Options.
    pub fn options(&self) -> &HhtOptions {
        &self.options
    }

    /// Changes the time step of the next steps [s] (the state `u, v, a` and the
    /// previous-step force do not depend on it; a factorization kept for modified
    /// Newton does, and is dropped).
    pub fn set_time_step(&mut self, dt_s: f64) -> Result<()> {
        let mut o = self.options;
        o.dt_s = dt_s;
        o.validate()?;
        self.options = o;
        self.newton.invalidate_factorization();
        Ok(())
    }

    /// `(kinetic, strain)` energy [J/m] of the current state.
    pub fn energies(&mut self) -> Result<(f64, f64)> {
        let k = self.model.kinetic_energy(&self.state.v, &mut self.work.tmp);
        let w = self.model.strain_energy(&self.state.u)?;
        Ok((k, w))
    }
}
