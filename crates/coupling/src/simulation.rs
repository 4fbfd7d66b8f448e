//! The coupled simulation: the paper's algorithm (its Fig. 2) for one time step.
//!
//! ```text
//!   t_n ──► where the solid interface is at t_{n+1}  (explicit: the solid's latest
//!           │                                          position, as the paper; or a
//!           │                                          linear predictor)
//!           ├─► glottal closure and fluid-mesh motion (ALE) from it
//!           ├─► fluid on the moving mesh, t_n → t_{n+1}
//!           ├─► fluid traction onto the solid interface, as consistent nodal forces
//!           ├─► structure with contact (HHT-alpha), t_n → t_{n+1}
//!           └─► implicit only: interface residual; Aitken-relaxed new position;
//!               fluid and solid back to t_n, again, until the residual is small
//!   t_{n+1}
//! ```
//!
//! [`Simulation::step`] is exactly that, written out in [`Simulation::advance`]. A
//! step that fails anywhere (a flow step that does not converge even when cut, a
//! structural Newton failure, a fluid mesh that would invert, an implicit coupling
//! that does not converge) leaves the whole simulation at `t_n` and names the
//! phase: nothing computed before is lost.

use crate::closure::{ClosureState, GlottalClosure};
use crate::error::{CouplingError, Result};
use crate::interface::InterfaceMap;
use std::time::Instant;
use voxrs_fem::solid::HhtIntegrator;
use voxrs_fem::stateio::{StateReader, StateWriter};
use voxrs_flow::mesh_motion::MeshMotion;
use voxrs_flow::solver::FlowSolver;

/// How the solid interface position of the new time level is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheme {
    /// One pass per step (the paper's explicit staggered scheme).
    Explicit,
    /// Sub-iterations to the interface tolerance, with Aitken relaxation.
    Implicit,
}

impl Scheme {
    /// Parses "explicit" / "implicit".
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "explicit" => Ok(Scheme::Explicit),
            "implicit" => Ok(Scheme::Implicit),
            o => Err(CouplingError::input(
                "coupling",
                format!("'{o}'"),
                "\"explicit\" or \"implicit\"",
            )),
        }
    }

    /// The name `parse` reads.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Explicit => "explicit",
            Scheme::Implicit => "implicit",
        }
    }
}

/// Where the fluid mesh is put at `t_{n+1}` before the structure has moved there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InterfacePredictor {
    /// At the solid's position at `t_n` (the paper: the mesh is morphed after the
    /// structural solution, and the next fluid step runs to it).
    Previous,
    /// At `u_n + dt v_n`.
    Linear,
}

impl InterfacePredictor {
    /// Parses "previous" / "linear".
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "previous" => Ok(InterfacePredictor::Previous),
            "linear" => Ok(InterfacePredictor::Linear),
            o => Err(CouplingError::input(
                "predictor",
                format!("'{o}'"),
                "\"previous\" or \"linear\"",
            )),
        }
    }

    /// The name `parse` reads.
    pub fn name(self) -> &'static str {
        match self {
            InterfacePredictor::Previous => "previous",
            InterfacePredictor::Linear => "linear",
        }
    }
}

/// How the implicit coupling finds the next interface position from the last ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Acceleration {
    /// Relaxation by Aitken's dynamic factor (Irons-Tuck), from `initial_relaxation`.
    Aitken,
    /// Interface quasi-Newton with an inverse Jacobian from a least-squares model
    /// (IQN-ILS, Degroote et al. 2009), built from the sub-iterations of this step.
    IqnIls,
}

impl Acceleration {
    /// Parses "aitken" / "iqn-ils".
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "aitken" => Ok(Acceleration::Aitken),
            "iqn-ils" | "iqn_ils" => Ok(Acceleration::IqnIls),
            o => Err(CouplingError::input(
                "acceleration",
                format!("'{o}'"),
                "\"aitken\" or \"iqn-ils\"",
            )),
        }
    }

    /// The name `parse` reads.
    pub fn name(self) -> &'static str {
        match self {
            Acceleration::Aitken => "aitken",
            Acceleration::IqnIls => "iqn-ils",
        }
    }
}

/// Options of the coupling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CouplingOptions {
    pub scheme: Scheme,
    pub predictor: InterfacePredictor,
    /// Implicit: sub-iterations at most.
    pub max_subiterations: usize,
    /// Implicit: converged when the largest interface displacement residual is below
    /// `tolerance` times the largest interface displacement increment of the step ...
    pub tolerance: f64,
    /// ... or below this length [m].
    pub tolerance_m: f64,
    /// Implicit: the first relaxation factor of each step (Aitken or IQN-ILS after
    /// that).
    pub initial_relaxation: f64,
    /// Implicit: how the sub-iterations are accelerated.
    pub acceleration: Acceleration,
    /// IQN-ILS: the sub-iterations of this many earlier steps are kept in its model
    /// (IQN-ILS(q)); 0 builds it from the current step only.
    pub reuse_steps: usize,
}

impl Default for CouplingOptions {
    fn default() -> Self {
        CouplingOptions {
            scheme: Scheme::Explicit,
            predictor: InterfacePredictor::Previous,
            max_subiterations: 20,
            tolerance: 1e-3,
            tolerance_m: 1e-10,
            initial_relaxation: 0.5,
            acceleration: Acceleration::Aitken,
            reuse_steps: 8,
        }
    }
}

impl CouplingOptions {
    /// Checks the options; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        if self.max_subiterations < 1 {
            return Err(CouplingError::input("max_subiterations", 0, ">= 1"));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(CouplingError::input(
                "tolerance",
                self.tolerance,
                "finite and > 0",
            ));
        }
        if !(self.tolerance_m.is_finite() && self.tolerance_m >= 0.0) {
            return Err(CouplingError::input(
                "tolerance_m",
                self.tolerance_m,
                "finite and >= 0 [m]",
            ));
        }
        if self.reuse_steps > 100 {
            return Err(CouplingError::input(
                "reuse_steps",
                self.reuse_steps,
                "0 to 100",
            ));
        }
        if !(self.initial_relaxation > 0.0 && self.initial_relaxation <= 1.0) {
            return Err(CouplingError::input(
                "initial_relaxation",
                self.initial_relaxation,
                "in (0, 1]",
            ));
        }
        Ok(())
    }
}

/// Wall time of each phase [s].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseTimes {
    pub fluid_s: f64,
    pub structure_s: f64,
    pub mesh_motion_s: f64,
    pub transfer_s: f64,
    pub closure_s: f64,
    pub total_s: f64,
}

impl PhaseTimes {
    fn add(&mut self, o: &PhaseTimes) {
        self.fluid_s += o.fluid_s;
        self.structure_s += o.structure_s;
        self.mesh_motion_s += o.mesh_motion_s;
        self.transfer_s += o.transfer_s;
        self.closure_s += o.closure_s;
        self.total_s += o.total_s;
    }
}

fn write_times(w: &mut StateWriter, t: &PhaseTimes) {
    for v in [
        t.fluid_s,
        t.structure_s,
        t.mesh_motion_s,
        t.transfer_s,
        t.closure_s,
        t.total_s,
    ] {
        w.f64(v);
    }
}

fn read_times(r: &mut StateReader) -> Result<PhaseTimes> {
    let mut v = [0.0; 6];
    for x in v.iter_mut() {
        *x = r.f64("coupling.phase_times")?;
    }
    Ok(PhaseTimes {
        fluid_s: v[0],
        structure_s: v[1],
        mesh_motion_s: v[2],
        transfer_s: v[3],
        closure_s: v[4],
        total_s: v[5],
    })
}

/// What one coupled step did.
#[derive(Debug, Clone, Default)]
pub struct CoupledReport {
    /// Coupling passes (1 for the explicit scheme).
    pub subiterations: usize,
    /// Relative interface residual of the last pass (implicit; 0 for explicit).
    pub interface_residual: f64,
    pub flow_iterations: usize,
    pub flow_gmres_iterations: usize,
    pub flow_substeps: usize,
    pub solid_iterations: usize,
    /// Structural Newton solves (more than one when the contact multipliers were
    /// updated) and factorizations.
    pub solid_solves: usize,
    pub solid_factorizations: usize,
    /// Structural sub-steps the step needed (1, or 2 or 4 after a failed whole step).
    pub solid_substeps: usize,
    /// Coupled sub-steps the step was taken in: 1, or 2 or 4 after implicit
    /// sub-iterations that did not converge (not kept in checkpoints' last report).
    pub coupled_substeps: usize,
    /// Rows closed and zero-velocity nodes at the new time level.
    pub closed_rows: usize,
    pub zero_velocity_nodes: usize,
    /// Work done by the fluid on the solid over the step [J/m].
    pub interface_work_j_per_m: f64,
    pub times: PhaseTimes,
}

impl CoupledReport {
    /// Adds one of `parts` coupled sub-steps: work and times summed, the worst
    /// residual, the closure state of the last.
    fn add_substep(&mut self, r: &CoupledReport, parts: usize) {
        self.subiterations += r.subiterations;
        self.interface_residual = self.interface_residual.max(r.interface_residual);
        self.flow_iterations += r.flow_iterations;
        self.flow_gmres_iterations += r.flow_gmres_iterations;
        self.flow_substeps += r.flow_substeps;
        self.solid_iterations += r.solid_iterations;
        self.solid_solves += r.solid_solves;
        self.solid_factorizations += r.solid_factorizations;
        self.solid_substeps = self.solid_substeps.max(r.solid_substeps * parts);
        self.closed_rows = r.closed_rows;
        self.zero_velocity_nodes = r.zero_velocity_nodes;
        self.interface_work_j_per_m += r.interface_work_j_per_m;
        self.times.add(&r.times);
        self.coupled_substeps = parts;
    }
}

/// Newton work of one structural step, over its sub-steps.
#[derive(Debug, Clone, Copy, Default)]
struct SolidStepReport {
    newton_iterations: usize,
    solves: usize,
    factorizations: usize,
    substeps: usize,
}

impl SolidStepReport {
    fn add(&mut self, r: &voxrs_fem::solid::StepReport) {
        self.newton_iterations += r.newton_iterations;
        self.solves += r.solves;
        self.factorizations += r.factorizations;
    }
}

/// A fluid and a structure coupled on an interface, with optional closure.
pub struct Simulation {
    flow: FlowSolver,
    solid: HhtIntegrator,
    motion: MeshMotion,
    interface: InterfaceMap,
    /// The fluid tag whose nodal forces load the structure.
    fluid_tag: String,
    closure: Option<GlottalClosure>,
    closure_state: ClosureState,
    x_ref: Vec<[f64; 2]>,
    options: CouplingOptions,
    /// Work vectors.
    u_fluid: Vec<[f64; 2]>,
    f_solid: Vec<f64>,
    times: PhaseTimes,
    steps: usize,
    last: CoupledReport,
    interface_work_j_per_m: f64,
    /// The solid dofs of the interface (fixed for the run; shared, so that a step
    /// reads them while it changes the rest).
    interface_dofs: std::sync::Arc<[usize]>,
    /// IQN-ILS: the difference columns of the last `reuse_steps` steps.
    iqn_history: IqnHistory,
}

impl Simulation {
    /// Couples `flow` and `solid` on `interface` (whose fluid nodes must be on the
    /// fluid tag `fluid_tag`, which carries a moving-wall condition), with the fluid
    /// mesh moved by `motion` (its constrained nodes must include the interface) and an
    /// optional `closure`. The flow mesh is put where the solid's current state says
    /// (with the closure applied), at rest.
    pub fn new(
        flow: FlowSolver,
        solid: HhtIntegrator,
        motion: MeshMotion,
        interface: InterfaceMap,
        fluid_tag: &str,
        closure: Option<GlottalClosure>,
        options: CouplingOptions,
    ) -> Result<Self> {
        options.validate()?;
        let mesh = flow.mesh().clone();
        let n = mesh.n_nodes();
        if solid.model().n_dofs() != 2 * solid.model().mesh().n_nodes() {
            return Err(CouplingError::Interface(
                "the solid must have two dofs per node".into(),
            ));
        }
        let tag_nodes = mesh.tag_nodes(fluid_tag)?;
        let constrained = motion.constrained_nodes();
        for &k in interface.fluid_nodes() {
            if tag_nodes.binary_search(&k).is_err() {
                return Err(CouplingError::Interface(format!(
                    "fluid interface node {k} is not on the fluid tag '{fluid_tag}'"
                )));
            }
            if constrained.binary_search(&k).is_err() {
                return Err(CouplingError::Interface(format!(
                    "fluid interface node {k} is not constrained by the mesh motion"
                )));
            }
        }
        let moving_wall = flow.conditions().iter().any(|c| {
            c.tag() == fluid_tag
                && matches!(c, voxrs_flow::bc::BoundaryCondition::MovingWall { .. })
        });
        if !moving_wall {
            return Err(CouplingError::Interface(format!(
                "the fluid tag '{fluid_tag}' needs a moving-wall condition (the air moves with the solid there)"
            )));
        }
        let interface_dofs = interface.solid_dofs().into();
        let x_ref: Vec<[f64; 2]> = (0..n).map(|i| mesh.node(i)).collect();
        let n_solid = solid.model().n_dofs();
        let mut sim = Simulation {
            flow,
            solid,
            motion,
            interface,
            fluid_tag: fluid_tag.to_string(),
            closure,
            closure_state: ClosureState::default(),
            x_ref,
            options,
            u_fluid: vec![[0.0; 2]; n],
            f_solid: vec![0.0; n_solid],
            times: PhaseTimes::default(),
            steps: 0,
            last: CoupledReport::default(),
            interface_work_j_per_m: 0.0,
            interface_dofs,
            iqn_history: IqnHistory::default(),
        };
        let u0 = sim.solid.state().u.clone();
        // An incremental motion reaches a first mesh far from the reference (the
        // pre-adducted folds) in increments, if one go is refused.
        sim.prescribe_fluid_boundary(&u0);
        let x0 = if sim.motion.options().rebase_quality > 0.0 {
            sim.motion.positions_in_increments(&sim.u_fluid, 16)?
        } else {
            sim.motion.positions(&sim.u_fluid)?
        };
        sim.flow.set_coordinates(&x0)?;
        sim.flow
            .set_zero_velocity_nodes(&sim.closure_state.zero_velocity_nodes)?;
        if let Some(c) = &sim.closure {
            let drag = c.cell_drag(&sim.closure_state, sim.flow.mesh().n_cells());
            sim.flow.set_cell_drag(&drag)?;
        }
        Ok(sim)
    }

    /// Advances one coupled time step. On failure everything is left at `t_n`.
    pub fn step(&mut self) -> Result<CoupledReport> {
        let t_n = self.time();
        let flow_cp = self.flow.checkpoint();
        let solid_cp = self.solid.checkpoint();
        let closure_cp = self.closure_state.clone();
        let start = Instant::now();
        let outcome = match self.advance(&flow_cp, &solid_cp) {
            Ok(rep) => Ok(rep),
            Err((phase, e)) => {
                // Back to t_n, as it was.
                self.flow.restore(&flow_cp)?;
                self.solid.restore(&solid_cp)?;
                self.closure_state = closure_cp.clone();
                // Implicit sub-iterations that did not converge: the same step as 2,
                // then 4 coupled sub-steps (each to the tolerance).
                let parts = (phase == "coupling").then(|| {
                    [2usize, 4].into_iter().find_map(|parts| {
                        self.advance_in_parts(parts, &flow_cp, &solid_cp, &closure_cp)
                            .ok()
                    })
                });
                parts.flatten().ok_or((phase, e))
            }
        };
        match outcome {
            Ok(mut rep) => {
                rep.times.total_s = start.elapsed().as_secs_f64();
                self.times.add(&rep.times);
                self.steps += 1;
                self.interface_work_j_per_m += rep.interface_work_j_per_m;
                self.last = rep.clone();
                Ok(rep)
            }
            Err((phase, e)) => Err(CouplingError::StepFailed {
                t_s: t_n,
                phase,
                source: Box::new(e),
            }),
        }
    }

    /// The step from the checkpoints as `parts` coupled sub-steps of `dt / parts`
    /// (flow and structure both), each converged on its own. On failure everything
    /// is put back at the checkpoints and the time step restored. The IQN-ILS model
    /// starts afresh for the sub-steps (its columns belong to the other step size).
    fn advance_in_parts(
        &mut self,
        parts: usize,
        flow_cp: &voxrs_flow::solver::FlowCheckpoint,
        solid_cp: &voxrs_fem::solid::HhtCheckpoint,
        closure_cp: &ClosureState,
    ) -> std::result::Result<CoupledReport, (&'static str, CouplingError)> {
        let dt = self.flow.options().dt;
        let dt_solid = self.solid.options().dt_s;
        let history = std::mem::take(&mut self.iqn_history);
        let base = self.motion.base().map(|b| b.to_vec());
        let rebases = self.motion.rebases();
        let set = |sim: &mut Self, a: f64, b: f64| -> Result<()> {
            sim.flow.set_dt(a)?;
            sim.solid.set_time_step(b)?;
            Ok(())
        };
        set(self, dt / parts as f64, dt_solid / parts as f64).map_err(|e| ("coupling", e))?;
        let mut total = CoupledReport::default();
        let mut result = Ok(());
        for _ in 0..parts {
            let fcp = self.flow.checkpoint();
            let scp = self.solid.checkpoint();
            match self.advance(&fcp, &scp) {
                Ok(r) => total.add_substep(&r, parts),
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        let reset = set(self, dt, dt_solid);
        if let Err(e) = result {
            self.flow
                .restore(flow_cp)
                .map_err(|e| ("fluid", e.into()))?;
            self.solid
                .restore(solid_cp)
                .map_err(|e| ("structure", e.into()))?;
            self.closure_state = closure_cp.clone();
            self.iqn_history = history;
            // The mesh motion as it was (a sub-step may have rebased it).
            match &base {
                Some(b) => self
                    .motion
                    .rebase(b)
                    .map_err(|e| ("mesh motion", e.into()))?,
                None => self.motion.return_to_reference(),
            }
            self.motion.set_rebases(rebases);
            reset.map_err(|e| ("coupling", e))?;
            return Err(e);
        }
        reset.map_err(|e| ("coupling", e))?;
        // The columns of the sub-steps belong to their step size.
        self.iqn_history = IqnHistory::default();
        Ok(total)
    }

    /// The time step of the paper's Fig. 2 (see the module docs). Errors carry the
    /// phase they happened in.
    fn advance(
        &mut self,
        flow_cp: &voxrs_flow::solver::FlowCheckpoint,
        solid_cp: &voxrs_fem::solid::HhtCheckpoint,
    ) -> std::result::Result<CoupledReport, (&'static str, CouplingError)> {
        let dt = self.flow.options().dt;
        let mut rep = CoupledReport::default();
        let u_n = solid_cp.state().u.clone();
        // Where the solid interface is taken at t_{n+1} for the fluid.
        let mut d = match self.options.predictor {
            InterfacePredictor::Previous => u_n.clone(),
            InterfacePredictor::Linear => {
                let v = &solid_cp.state().v;
                u_n.iter().zip(v).map(|(u, v)| u + dt * v).collect()
            }
        };
        // The mesh motion is linearized about the mesh at t_n once its cells have
        // departed far enough from the last base (never with a reference motion).
        let t = Instant::now();
        let x_n = self.flow.coordinates().to_vec();
        self.motion
            .rebase_if_distorted(&x_n)
            .map_err(|e| ("mesh motion", e.into()))?;
        rep.times.mesh_motion_s += t.elapsed().as_secs_f64();
        let iface = self.interface_dofs.clone();
        let mut prev_r: Option<Vec<f64>> = None;
        let mut omega = self.options.initial_relaxation;
        let iqn_on = self.options.scheme == Scheme::Implicit
            && self.options.acceleration == Acceleration::IqnIls;
        let mut iqn = IqnIls::new(if iqn_on {
            self.iqn_history.clone()
        } else {
            IqnHistory::default()
        });
        let passes = match self.options.scheme {
            Scheme::Explicit => 1,
            Scheme::Implicit => self.options.max_subiterations,
        };
        for pass in 0..passes {
            if pass > 0 {
                self.flow
                    .restore(flow_cp)
                    .map_err(|e| ("fluid", e.into()))?;
                self.solid
                    .restore(solid_cp)
                    .map_err(|e| ("structure", e.into()))?;
            }
            // 1. Glottal closure and the fluid mesh at t_{n+1} (ALE). Sub-iterations
            // keep the first pass's zero-velocity set (the mesh still follows `d`): a set
            // that switches between passes makes the interface map discontinuous, and
            // the fixed-point iteration stalls (measured at 6.7 ms of the [i:] case).
            let t = Instant::now();
            let frozen = (pass > 0).then(|| self.closure_state.zero_velocity_nodes.clone());
            let x_next = self
                .fluid_mesh_at(&d, &x_n)
                .map_err(|e| ("mesh motion", e))?;
            if let Some(z) = frozen {
                self.closure_state.zero_velocity_nodes = z;
            }
            rep.times.mesh_motion_s += t.elapsed().as_secs_f64();
            let t = Instant::now();
            self.flow
                .set_next_coordinates(&x_next)
                .map_err(|e| ("mesh motion", e.into()))?;
            self.flow
                .set_zero_velocity_nodes(&self.closure_state.zero_velocity_nodes)
                .map_err(|e| ("closure", e.into()))?;
            if let Some(c) = &self.closure {
                let drag = c.cell_drag(&self.closure_state, self.flow.mesh().n_cells());
                self.flow
                    .set_cell_drag(&drag)
                    .map_err(|e| ("closure", e.into()))?;
            }
            rep.times.closure_s += t.elapsed().as_secs_f64();
            // 2. The fluid on the moving mesh.
            let t = Instant::now();
            let fr = self.flow.step().map_err(|e| ("fluid", e.into()))?;
            rep.times.fluid_s += t.elapsed().as_secs_f64();
            rep.flow_iterations += fr.iterations;
            rep.flow_gmres_iterations += fr.gmres_iterations;
            rep.flow_substeps += fr.substeps;
            // 3. The fluid traction onto the solid interface.
            let t = Instant::now();
            let f_fluid = self
                .flow
                .boundary_forces(&self.fluid_tag)
                .map_err(|e| ("transfer", e.into()))?;
            self.f_solid.iter_mut().for_each(|v| *v = 0.0);
            self.interface
                .add_forces(&f_fluid, &mut self.f_solid, |_| false);
            self.solid
                .model_mut()
                .set_nodal_forces(&self.f_solid)
                .map_err(|e| ("transfer", e.into()))?;
            rep.times.transfer_s += t.elapsed().as_secs_f64();
            // 4. The structure with contact (in halved sub-steps under the same loads
            // if a whole step fails; see `structure_step`).
            let t = Instant::now();
            let sr = self
                .structure_step(solid_cp)
                .map_err(|e| ("structure", e))?;
            rep.times.structure_s += t.elapsed().as_secs_f64();
            rep.solid_iterations += sr.newton_iterations;
            rep.solid_solves += sr.solves;
            rep.solid_factorizations += sr.factorizations;
            rep.solid_substeps = rep.solid_substeps.max(sr.substeps);
            rep.subiterations = pass + 1;
            rep.coupled_substeps = 1;
            if self.options.scheme == Scheme::Explicit {
                break;
            }
            // 5. Implicit: the interface residual and the relaxed new position.
            let u_new = &self.solid.state().u;
            let r: Vec<f64> = iface.iter().map(|&i| u_new[i] - d[i]).collect();
            let r_max = r.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
            let inc = iface
                .iter()
                .fold(0.0f64, |a, &i| a.max((u_new[i] - u_n[i]).abs()));
            rep.interface_residual = if inc > 0.0 { r_max / inc } else { 0.0 };
            if iqn_on {
                iqn.push(iface.iter().map(|&i| u_new[i]).collect(), r.clone());
            }
            if r_max <= self.options.tolerance * inc || r_max <= self.options.tolerance_m {
                break;
            }
            if pass + 1 == passes {
                return Err((
                    "coupling",
                    CouplingError::NotConverged {
                        t_s: flow_cp.time(),
                        residual: rep.interface_residual,
                        tolerance: self.options.tolerance,
                        iterations: passes,
                    },
                ));
            }
            match self.options.acceleration {
                Acceleration::Aitken => {
                    if let Some(pr) = &prev_r {
                        // Aitken: omega_k = -omega_{k-1} r_{k-1}·(r_k - r_{k-1}) / |r_k - r_{k-1}|^2
                        let (mut num, mut den) = (0.0, 0.0);
                        for (a, b) in pr.iter().zip(&r) {
                            num += a * (b - a);
                            den += (b - a) * (b - a);
                        }
                        if den > 0.0 {
                            omega = (-omega * num / den).clamp(-2.0, 2.0);
                        }
                    }
                    // The whole solid displacement follows; only the interface dofs matter.
                    for (k, &i) in iface.iter().enumerate() {
                        d[i] += omega * r[k];
                    }
                }
                Acceleration::IqnIls => {
                    let next = iqn.next(self.options.initial_relaxation);
                    for (k, &i) in iface.iter().enumerate() {
                        d[i] = next[k];
                    }
                }
            }
            prev_r = Some(r);
        }
        if iqn_on {
            self.iqn_history = iqn.finish(self.options.reuse_steps);
        }
        // The work of the fluid on the solid over the step: F · (u_{n+1} - u_n).
        let u_new = &self.solid.state().u;
        rep.interface_work_j_per_m = iface
            .iter()
            .map(|&i| self.f_solid[i] * (u_new[i] - u_n[i]))
            .sum();
        rep.closed_rows = self.closure_state.closed_rows.len();
        rep.zero_velocity_nodes = self.closure_state.zero_velocity_nodes.len();
        Ok(rep)
    }

    /// One structural step of `dt` under the loads set. If it fails (a Newton
    /// iteration that stalls, typically while the contact state cycles between two
    /// sets, or an element that inverts), the structure goes back to `solid_cp` and
    /// takes the step as 2, then 4 sub-steps of equal length under the same loads
    /// (the explicit coupling holds the loads over the step anyway); the error of the
    /// last try is returned if all fail. `substeps` reports how many were needed.
    fn structure_step(
        &mut self,
        solid_cp: &voxrs_fem::solid::HhtCheckpoint,
    ) -> Result<SolidStepReport> {
        let dt = self.solid.options().dt_s;
        let first = match self.solid.step() {
            Ok(r) => {
                let mut one = SolidStepReport {
                    substeps: 1,
                    ..Default::default()
                };
                one.add(&r);
                return Ok(one);
            }
            Err(e) => e,
        };
        let mut last = first;
        for parts in [2usize, 4] {
            self.solid.restore(solid_cp)?;
            // The checkpoint holds the loads of t_n: put this step's back.
            self.solid.model_mut().set_nodal_forces(&self.f_solid)?;
            self.solid.set_time_step(dt / parts as f64)?;
            let mut total = SolidStepReport {
                substeps: parts,
                ..Default::default()
            };
            let mut ok = true;
            for _ in 0..parts {
                match self.solid.step() {
                    Ok(r) => total.add(&r),
                    Err(e) => {
                        last = e;
                        ok = false;
                        break;
                    }
                }
            }
            self.solid.set_time_step(dt)?;
            if ok {
                return Ok(total);
            }
        }
        Err(last.into())
    }

    /// Positions of the fluid nodes for the solid displacement `u_solid`: the
    /// interface follows the solid, the closure is applied (and its state kept), the
    /// rest by the mesh motion.
    /// With rebasing enabled, a motion refused for its quality is tried once more
    /// linearized about the mesh at t_n, `x_n` (if that is not already the base).
    fn fluid_mesh_at(&mut self, u_solid: &[f64], x_n: &[[f64; 2]]) -> Result<Vec<[f64; 2]>> {
        self.prescribe_fluid_boundary(u_solid);
        Ok(self.motion.positions_or_rebase(&self.u_fluid, x_n)?)
    }

    /// The displacement of the fluid's constrained nodes (`u_fluid`) for the solid
    /// displacement `u_solid`: the interface follows the solid, then the closure is
    /// applied (and its state kept).
    fn prescribe_fluid_boundary(&mut self, u_solid: &[f64]) {
        self.u_fluid.iter_mut().for_each(|v| *v = [0.0; 2]);
        self.interface.displacement(u_solid, &mut self.u_fluid);
        self.closure_state = match &self.closure {
            Some(c) => c.apply(&self.x_ref, &mut self.u_fluid),
            None => ClosureState::default(),
        };
    }

    /// The fluid mesh motion (its base configuration and how often it was rebased).
    pub fn mesh_motion(&self) -> &MeshMotion {
        &self.motion
    }

    /// Writes everything the next steps depend on to a checkpoint stream: the flow
    /// ([`FlowSolver::save_state`]), the structure with its contact
    /// ([`HhtIntegrator::save_state`]), the closure state, the interface forces of the
    /// last step, the step count, the accumulated phase times, the last report and
    /// the interface work, and the IQN-ILS columns kept from earlier steps. (Aitken's
    /// factor and residuals start afresh each step.) The
    /// file around it is [`crate::Phonation::save_checkpoint`].
    pub fn save_state(&self, w: &mut StateWriter) -> Result<()> {
        w.section("coupling");
        self.flow.save_state(w);
        self.solid.save_state(w)?;
        let c = &self.closure_state;
        w.usizes(&c.closed_rows);
        w.usizes(&c.zero_velocity_nodes);
        w.f64(c.min_gap_m);
        w.f64s(&c.row_gaps_m);
        w.f64s(&self.f_solid);
        w.section("mesh_motion");
        w.usize(self.motion.rebases());
        match self.motion.base() {
            Some(b) => {
                w.bool(true);
                w.points(b);
            }
            None => w.bool(false),
        }
        w.usize(self.steps);
        w.f64(self.interface_work_j_per_m);
        write_times(w, &self.times);
        let r = &self.last;
        for v in [
            r.subiterations,
            r.flow_iterations,
            r.flow_gmres_iterations,
            r.flow_substeps,
            r.solid_iterations,
            r.solid_solves,
            r.solid_factorizations,
            r.solid_substeps,
            r.closed_rows,
            r.zero_velocity_nodes,
        ] {
            w.usize(v);
        }
        w.f64(r.interface_residual);
        w.f64(r.interface_work_j_per_m);
        write_times(w, &r.times);
        w.section("iqn_history");
        w.usize(self.iqn_history.steps.len());
        for (v, wcols) in &self.iqn_history.steps {
            w.usize(v.len());
            for (a, b) in v.iter().zip(wcols) {
                w.f64s(a);
                w.f64s(b);
            }
        }
        Ok(())
    }

    /// Reads what [`Simulation::save_state`] wrote into a simulation built from the
    /// same parts (sizes are checked; the error names the value that does not fit).
    pub fn load_state(&mut self, r: &mut StateReader) -> Result<()> {
        r.section("coupling")?;
        self.flow.load_state(r)?;
        self.solid.load_state(r)?;
        let n_rows = self.closure.as_ref().map_or(0, |c| c.n_rows());
        let closed_rows = r.indices("coupling.closed_rows", n_rows)?;
        let zero = r.indices("coupling.zero_velocity_nodes", self.x_ref.len())?;
        let min_gap_m = r.f64("coupling.min_gap")?;
        let row_gaps_m = r.f64s_exact("coupling.row_gaps", self.closure_state.row_gaps_m.len())?;
        r.f64s_into("coupling.interface_forces", &mut self.f_solid)?;
        r.section("mesh_motion")?;
        let rebases = r.usize("mesh_motion.rebases")?;
        if r.bool("mesh_motion.rebased")? {
            let b = r.points_exact("mesh_motion.base", self.x_ref.len())?;
            self.motion.rebase(&b)?;
        }
        self.motion.set_rebases(rebases);
        self.steps = r.usize("coupling.steps")?;
        self.interface_work_j_per_m = r.f64("coupling.interface_work")?;
        self.times = read_times(r)?;
        let mut c = [0usize; 10];
        for v in c.iter_mut() {
            *v = r.usize("coupling.last_report")?;
        }
        let interface_residual = r.f64("coupling.last_report")?;
        let interface_work_j_per_m = r.f64("coupling.last_report")?;
        let times = read_times(r)?;
        self.last = CoupledReport {
            subiterations: c[0],
            flow_iterations: c[1],
            flow_gmres_iterations: c[2],
            flow_substeps: c[3],
            solid_iterations: c[4],
            solid_solves: c[5],
            solid_factorizations: c[6],
            solid_substeps: c[7],
            closed_rows: c[8],
            zero_velocity_nodes: c[9],
            coupled_substeps: 1,
            interface_residual,
            interface_work_j_per_m,
            times,
        };
        self.closure_state = ClosureState {
            closed_rows,
            zero_velocity_nodes: zero,
            min_gap_m,
            row_gaps_m,
        };
        r.section("iqn_history")?;
        let n_iface = self.interface_dofs.len();
        let groups = r.usize("iqn_history.steps")?;
        if groups > 100 {
            return Err(CouplingError::Interface(format!(
                "checkpoint: iqn_history.steps = {groups}; allowed: at most 100"
            )));
        }
        let mut hist = IqnHistory::default();
        for _ in 0..groups {
            let cols = r.usize("iqn_history.columns")?;
            if cols > 1000 {
                return Err(CouplingError::Interface(format!(
                    "checkpoint: iqn_history.columns = {cols}; allowed: at most 1000"
                )));
            }
            let mut v = Vec::with_capacity(cols);
            let mut wc = Vec::with_capacity(cols);
            for _ in 0..cols {
                v.push(r.f64s_exact("iqn_history.v", n_iface)?);
                wc.push(r.f64s_exact("iqn_history.w", n_iface)?);
            }
            hist.steps.push_back((v, wc));
        }
        self.iqn_history = hist;
        Ok(())
    }

    /// Simulation time [s].
    pub fn time(&self) -> f64 {
        self.flow.time()
    }
    /// Time step [s].
    pub fn dt(&self) -> f64 {
        self.flow.options().dt
    }
    /// Coupled steps taken.
    pub fn steps(&self) -> usize {
        self.steps
    }
    /// The flow solver.
    pub fn flow(&self) -> &FlowSolver {
        &self.flow
    }
    /// The flow solver (e.g. to change a boundary condition between steps).
    pub fn flow_mut(&mut self) -> &mut FlowSolver {
        &mut self.flow
    }
    /// The structural integrator.
    pub fn solid(&self) -> &HhtIntegrator {
        &self.solid
    }
    /// The structural integrator (mutable: energies, loads).
    pub fn solid_mut(&mut self) -> &mut HhtIntegrator {
        &mut self.solid
    }
    /// The interface map.
    pub fn interface(&self) -> &InterfaceMap {
        &self.interface
    }
    /// The closure, if any.
    pub fn closure(&self) -> Option<&GlottalClosure> {
        self.closure.as_ref()
    }
    /// The closure state at the current time level.
    pub fn closure_state(&self) -> &ClosureState {
        &self.closure_state
    }
    /// The nodal forces of the fluid on the solid applied in the last step [N/m].
    pub fn interface_forces(&self) -> &[f64] {
        &self.f_solid
    }
    /// Work done by the fluid on the solid since the start [J/m].
    pub fn interface_work_j_per_m(&self) -> f64 {
        self.interface_work_j_per_m
    }
    /// Accumulated wall time by phase [s].
    pub fn phase_times(&self) -> &PhaseTimes {
        &self.times
    }
    /// The report of the last step.
    pub fn last_report(&self) -> &CoupledReport {
        &self.last
    }
    /// Options.
    pub fn options(&self) -> &CouplingOptions {
        &self.options
    }
    /// Quality of the worst fluid cell now `(cell, quality)`.
    pub fn worst_fluid_cell(&self) -> (usize, f64) {
        self.motion.worst_cell(self.flow.coordinates())
    }
}

/// The difference columns of one step: residual differences `V`, output differences `W`.
type IqnColumns = (Vec<Vec<f64>>, Vec<Vec<f64>>);

/// The IQN-ILS columns of earlier steps, newest step first.
#[derive(Debug, Clone, Default)]
pub(crate) struct IqnHistory {
    steps: std::collections::VecDeque<IqnColumns>,
}

/// The interface quasi-Newton update with a least-squares inverse Jacobian (IQN-ILS,
/// Degroote, Bathe and Vierendeels 2009), over the sub-iterations of one step and
/// those kept from earlier steps (IQN-ILS(q)).
///
/// With `x~_k` the structure's interface displacement for the input `x_k` and the
/// residual `r_k = x~_k - x_k`, the columns `V = [r_k - r_i]` and `W = [x~_k - x~_i]`
/// (i < k, then the kept columns of earlier steps) give `c` minimizing `|V c + r_k|`,
/// and `x_{k+1} = x~_k + W c`. Without any column (the first pass of a run) it
/// relaxes: `x_1 = x_0 + omega_0 r_0`. Columns close to linearly dependent on the
/// newer ones are dropped (QR filtering), which keeps the least-squares problem well
/// posed when the iteration stagnates or old columns repeat new ones.
#[derive(Debug, Default)]
pub(crate) struct IqnIls {
    /// The structure's outputs and residuals of every pass of this step, oldest first.
    outputs: Vec<Vec<f64>>,
    residuals: Vec<Vec<f64>>,
    history: IqnHistory,
}

/// Columns whose part orthogonal to the newer ones is below this fraction of their
/// norm are dropped.
const IQN_FILTER: f64 = 1e-2;

impl IqnIls {
    /// A step's update, with the columns kept from earlier steps.
    pub(crate) fn new(history: IqnHistory) -> Self {
        IqnIls {
            history,
            ..Default::default()
        }
    }

    /// Records the pass just made: the structure's interface output and its residual.
    pub(crate) fn push(&mut self, u_tilde: Vec<f64>, r: Vec<f64>) {
        self.outputs.push(u_tilde);
        self.residuals.push(r);
    }

    /// This step's difference columns, newest first.
    fn current_columns(&self) -> IqnColumns {
        let k = self.residuals.len() - 1;
        let (r, u) = (&self.residuals[k], &self.outputs[k]);
        let mut v = Vec::with_capacity(k);
        let mut w = Vec::with_capacity(k);
        for i in (0..k).rev() {
            v.push(
                r.iter()
                    .zip(&self.residuals[i])
                    .map(|(a, b)| a - b)
                    .collect(),
            );
            w.push(u.iter().zip(&self.outputs[i]).map(|(a, b)| a - b).collect());
        }
        (v, w)
    }

    /// The next input after the last pass pushed.
    pub(crate) fn next(&self, omega0: f64) -> Vec<f64> {
        let k = self.residuals.len() - 1;
        let (r, u_tilde) = (&self.residuals[k], &self.outputs[k]);
        let (mut v, mut w) = self.current_columns();
        for (hv, hw) in &self.history.steps {
            v.extend(hv.iter().cloned());
            w.extend(hw.iter().cloned());
        }
        if v.is_empty() {
            // x_k = x~_k - r_k; relax.
            return u_tilde
                .iter()
                .zip(r)
                .map(|(u, r)| u - r + omega0 * r)
                .collect();
        }
        // Modified Gram-Schmidt QR of V with filtering: q columns, R upper triangular.
        let mut q: Vec<Vec<f64>> = Vec::new();
        let mut rr: Vec<Vec<f64>> = Vec::new(); // rr[col] = coefficients on q[0..=col]
        let mut kept: Vec<usize> = Vec::new();
        for (c, col) in v.iter().enumerate() {
            let norm0 = dot(col, col).sqrt();
            if norm0 == 0.0 {
                continue;
            }
            let mut x = col.clone();
            let mut coef = Vec::with_capacity(q.len() + 1);
            for qi in &q {
                let h = dot(qi, &x);
                for (xj, qj) in x.iter_mut().zip(qi) {
                    *xj -= h * qj;
                }
                coef.push(h);
            }
            let norm = dot(&x, &x).sqrt();
            if norm <= IQN_FILTER * norm0 {
                continue;
            }
            x.iter_mut().for_each(|xj| *xj /= norm);
            coef.push(norm);
            q.push(x);
            rr.push(coef);
            kept.push(c);
        }
        let mut next: Vec<f64> = u_tilde.to_vec();
        if q.is_empty() {
            return next;
        }
        // R c = -Q^T r, by back substitution (rr[col][row]).
        let m = q.len();
        let rhs: Vec<f64> = q.iter().map(|qi| -dot(qi, r)).collect();
        let mut cvec = vec![0.0; m];
        for row in (0..m).rev() {
            let mut s = rhs[row];
            for col in row + 1..m {
                s -= rr[col][row] * cvec[col];
            }
            cvec[row] = s / rr[row][row];
        }
        for (ci, &col) in cvec.iter().zip(&kept) {
            for (nj, wj) in next.iter_mut().zip(&w[col]) {
                *nj += ci * wj;
            }
        }
        next
    }

    /// The columns to keep after a converged step: this step's in front, at most
    /// `reuse` steps.
    pub(crate) fn finish(mut self, reuse: usize) -> IqnHistory {
        if reuse == 0 {
            return IqnHistory::default();
        }
        if self.residuals.len() > 1 {
            let cols = self.current_columns();
            self.history.steps.push_front(cols);
        }
        self.history.steps.truncate(reuse);
        self.history
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn affine(a: [[f64; 3]; 3], b: [f64; 3]) -> impl Fn(&[f64]) -> Vec<f64> {
        move |x: &[f64]| {
            (0..3)
                .map(|i| (0..3).map(|j| a[i][j] * x[j]).sum::<f64>() + b[i])
                .collect()
        }
    }

    fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
    }

    /// On an affine map H(x) = A x + b the update is a secant method: it solves the
    /// fixed point x = H(x) exactly within n + 1 passes in n unknowns, also where plain
    /// iteration diverges (spectral radius of A above 1), as strong added mass does.
    /// With the columns kept, the next step (another b) is solved in one update.
    #[test]
    fn iqn_ils_solves_an_affine_fixed_point_that_plain_iteration_does_not() {
        let a = [[1.8, 0.3, 0.0], [-0.2, -1.5, 0.4], [0.1, 0.0, 0.9]];
        let h = affine(a, [0.3, -0.2, 0.5]);
        let mut x = vec![0.0; 3];
        let mut iqn = IqnIls::default();
        let mut res = f64::INFINITY;
        for _ in 0..6 {
            let u = h(&x);
            res = max_abs_diff(&u, &x);
            let r: Vec<f64> = u.iter().zip(&x).map(|(u, x)| u - x).collect();
            iqn.push(u, r);
            if res < 1e-12 {
                break;
            }
            x = iqn.next(0.5);
        }
        assert!(res < 1e-12, "residual {res:e}");
        // Plain fixed-point iteration from the same start grows.
        let mut y = vec![0.0; 3];
        for _ in 0..20 {
            y = h(&y);
        }
        assert!(y.iter().any(|v| v.abs() > 10.0));
        // The next step with the kept columns.
        let h2 = affine(a, [0.6, -0.4, 1.0]);
        let mut iqn = IqnIls::new(iqn.finish(4));
        let x0 = vec![0.0; 3];
        let u = h2(&x0);
        let r: Vec<f64> = u.iter().zip(&x0).map(|(u, x)| u - x).collect();
        iqn.push(u, r);
        let x1 = iqn.next(0.5);
        let res1 = max_abs_diff(&h2(&x1), &x1);
        assert!(res1 < 1e-10, "with kept columns: residual {res1:e}");
        // Without reuse nothing is kept.
        assert!(IqnIls::new(IqnHistory::default())
            .finish(0)
            .steps
            .is_empty());
    }

    #[test]
    fn iqn_ils_drops_dependent_columns() {
        // The same pass twice: the difference is zero and is dropped, and the update is
        // the plain fixed-point one.
        let mut iqn = IqnIls::default();
        let u = vec![1.0, 2.0];
        let r = vec![0.1, -0.1];
        iqn.push(u.clone(), r.clone());
        let _ = iqn.next(0.5);
        iqn.push(u.clone(), r.clone());
        let x = iqn.next(0.5);
        assert_eq!(x, u);
    }

    #[test]
    fn acceleration_names_round_trip() {
        for a in [Acceleration::Aitken, Acceleration::IqnIls] {
            assert_eq!(Acceleration::parse(a.name()).unwrap(), a);
        }
        assert!(Acceleration::parse("broyden").is_err());
    }
}
