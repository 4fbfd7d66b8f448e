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
    /// Implicit: the first relaxation factor of each step (Aitken after that).
    pub initial_relaxation: f64,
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
    /// Rows closed and zero-velocity nodes at the new time level.
    pub closed_rows: usize,
    pub zero_velocity_nodes: usize,
    /// Work done by the fluid on the solid over the step [J/m].
    pub interface_work_j_per_m: f64,
    pub times: PhaseTimes,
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
        match self.advance(&flow_cp, &solid_cp) {
            Ok(mut rep) => {
                rep.times.total_s = start.elapsed().as_secs_f64();
                self.times.add(&rep.times);
                self.steps += 1;
                self.interface_work_j_per_m += rep.interface_work_j_per_m;
                self.last = rep.clone();
                Ok(rep)
            }
            Err((phase, e)) => {
                // Back to t_n, as it was.
                self.flow.restore(&flow_cp)?;
                self.solid.restore(&solid_cp)?;
                self.closure_state = closure_cp;
                Err(CouplingError::StepFailed {
                    t_s: t_n,
                    phase,
                    source: Box::new(e),
                })
            }
        }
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
            prev_r = Some(r);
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
    /// the interface work. (Sub-iterations of the implicit coupling start afresh each
    /// step: their Aitken factor and residuals are not carried across steps.) The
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
