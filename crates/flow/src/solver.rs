//! The flow simulation: generalized-alpha steps solved by a monolithic Newton method.
//!
//! All unknowns `(v_x, v_y, p)` of all nodes are solved together. The sparsity
//! pattern is built once ([`voxrs_fem::Assembler`]) and the LU's symbolic analysis is
//! done once for the run ([`voxrs_fem::SparseLu`]); each Newton iteration assembles
//! the residual and (when needed) the consistent Jacobian in parallel, imposes the
//! strong conditions without touching the pattern, and back-substitutes.
//!
//! Modified Newton (`reuse_factorization`): the last LU factors are kept across
//! iterations and across time steps, and refactored only when the residual stops
//! contracting fast enough (ratio above `reuse_max_ratio`), when the constrained set
//! changes, or at the first step. For acoustics at small Mach number the Jacobian
//! hardly changes between steps, so most steps then cost residual assemblies and
//! back-substitutions only.
//!
//! GMRES with stale factors (`linear_solver = GmresStaleLu`): each iteration assembles
//! the current Jacobian (values only) and solves `J dy = -r` by GMRES
//! ([`voxrs_fem::krylov`]) right-preconditioned with the last LU factors, so Newton
//! keeps its quadratic convergence while the factors age; refactored only when GMRES
//! needs more than `gmres_refactor_iterations` iterations or fails.
//!
//! Moving meshes: the caller gives the node positions at `t_{n+1}`
//! ([`FlowSolver::set_next_coordinates`]); the residual is evaluated on the
//! configuration `x_{n+alpha_f}` with the mesh velocity `w = (x_{n+1} - x_n)/dt`,
//! the configuration and velocity that make the generalized-alpha update of the
//! coordinates exact. The convective ALE form then preserves uniform flow exactly
//! (the discrete geometric conservation law; see docs/flow.md).

use crate::air::Air;
use crate::bc::BoundaryCondition;
use crate::error::{FlowError, Result};
use crate::ns::{cell_residual, cell_values_for, CellInput, KernelParams};
use crate::state::{FlowModel, IdealGas, StateEquation, ThermalModel};
use crate::time::GeneralizedAlpha;
use std::sync::Arc;
use std::time::Instant;
use voxrs_fem::krylov::{Gmres, GmresOptions};
use voxrs_fem::split_lu::{AnyLu, Factorization};
use voxrs_fem::{
    Assembler, BoundaryEdgeValues, CellValues, DirichletBc, DofMap, FactorPrecision, FemError, Mesh,
};

/// A body force [N/m^3] and mass source [1/s] as a function of position and time
/// (manufactured solutions, gravity-free forcing).
pub type SourceFn = Arc<dyn Fn([f64; 2], f64) -> [f64; 3] + Send + Sync>;

/// Initial guess of `y_{n+1}` in each step's Newton iteration (the converged step
/// does not depend on it, only the number of iterations).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Predictor {
    /// `y_{n+1} = y_n`: initial residual `O(dt)`.
    #[default]
    ConstantState,
    /// `y_{n+1} = y_n + dt ẏ_n`: initial residual `O(dt^2)` for smooth motion.
    /// Measured (benchmarks/bench_flow.py, channel from rest): no fewer iterations,
    /// since the convergence test is relative to the smaller initial residual.
    ConstantRate,
}

impl Predictor {
    /// Parses "constant_state" / "constant_rate".
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "constant_state" => Ok(Predictor::ConstantState),
            "constant_rate" => Ok(Predictor::ConstantRate),
            other => Err(FlowError::InvalidParameter {
                field: "predictor",
                value: other.to_string(),
                allowed: "\"constant_state\" or \"constant_rate\"".into(),
            }),
        }
    }
}

/// The velocity `v~` of the stabilization parameters `tau_M`, `tau_C` and of the SUPG
/// weight `(v~ - w)·grad q` in a step. Either choice is known before the step, so tau
/// is constant during the Newton iterations and the Jacobian stays exact; and either
/// keeps the method consistent (the stabilization terms multiply the strong residual).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StabilizationVelocity {
    /// `v~ = v_n`, the converged velocity at the start of the step. A first-order lag
    /// of the stabilization: measured on the incompressible manufactured solution
    /// (8 x 8 cells, rho_inf = 0.5) it brings the pressure's temporal rate down to 1.76.
    StartOfStep,
    /// `v~` extrapolated linearly in time to `t_{n+alpha_f}` from the converged
    /// velocities at the alpha levels `t_{n-1+alpha_f}`, `t_{n-2+alpha_f}` of the two
    /// previous steps (the default; `v_n` for the first two steps after the state is
    /// set). Second order like `Extrapolated`, but built from the levels at which the
    /// discrete equations hold, where the 2-step mode of the end-of-step values is
    /// absent (for the incompressible pressure exactly: `p_{n+alpha_f}` is smooth while
    /// `p_{n+1} = (p_{n+alpha_f} - (1 - alpha_f) p_n)/alpha_f` carries the mode).
    #[default]
    AlphaLevels,
    /// `v~ = v_n + alpha_f dt v̇_n`, extrapolated to `t_{n+alpha_f}`. The rate `v̇_n`
    /// of generalized-alpha carries the scheme's least damped high-frequency mode
    /// (period two steps, amplitude ratio `-rho_inf` per step) at twice its amplitude
    /// in `v` divided by `gamma dt`: fed back into tau and the SUPG direction it kept
    /// that mode alive in the glottal jet of the [i:] airway (a 2-step saw-tooth of
    /// +-4 Pa 1 mm below the glottal exit at rho_inf = 0.8, and Newton failures),
    /// which the start-of-step velocity does not (measured; docs/flow.md).
    Extrapolated,
}

impl StabilizationVelocity {
    /// Parses "alpha_levels" / "start_of_step" / "extrapolated".
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "alpha_levels" => Ok(StabilizationVelocity::AlphaLevels),
            "start_of_step" => Ok(StabilizationVelocity::StartOfStep),
            "extrapolated" => Ok(StabilizationVelocity::Extrapolated),
            other => Err(FlowError::InvalidParameter {
                field: "stabilization_velocity",
                value: other.to_string(),
                allowed: "\"alpha_levels\", \"start_of_step\" or \"extrapolated\"".into(),
            }),
        }
    }
}

/// How the nonlinear terms of a step are treated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Linearization {
    /// Fully implicit: the step's nonlinear equations solved by Newton (the default).
    #[default]
    Newton,
    /// Linearly implicit: the advective velocity of the convective terms and the
    /// density's pressure are the known extrapolations (`stabilization_velocity`, and
    /// the same rule for the pressure), so each step is one linear system, solved to the
    /// Newton tolerance (GMRES to `rtol`, not `gmres_rtol`). Second order with
    /// `"alpha_levels"` or `"extrapolated"`; no nonlinear iteration that can fail.
    Extrapolated,
}

impl Linearization {
    /// Parses "newton" / "extrapolated".
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "newton" => Ok(Linearization::Newton),
            "extrapolated" => Ok(Linearization::Extrapolated),
            other => Err(FlowError::InvalidParameter {
                field: "linearization",
                value: other.to_string(),
                allowed: "\"newton\" or \"extrapolated\"".into(),
            }),
        }
    }
}

/// How each Newton iteration solves `J dy = -r`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinearSolverMode {
    /// Full Newton: the Jacobian is assembled and factored at every iteration.
    /// (With `reuse_factorization = true` this selects `ModifiedNewton`.)
    #[default]
    Direct,
    /// Modified Newton: the last LU factors replace the Jacobian across iterations
    /// and steps; refactored when the residual contracts by less than
    /// `reuse_max_ratio` per iteration.
    ModifiedNewton,
    /// Inexact Newton: the current Jacobian is assembled at each iteration (values
    /// only) and `J dy = -r` is solved by GMRES right-preconditioned with the last
    /// LU factors (of an earlier Jacobian); refactored when GMRES needs more than
    /// `gmres_refactor_iterations` iterations or fails.
    GmresStaleLu,
}

impl LinearSolverMode {
    /// Parses "direct" / "modified_newton" / "gmres_stale_lu".
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "direct" => Ok(LinearSolverMode::Direct),
            "modified_newton" => Ok(LinearSolverMode::ModifiedNewton),
            "gmres_stale_lu" => Ok(LinearSolverMode::GmresStaleLu),
            other => Err(FlowError::InvalidParameter {
                field: "linear_solver",
                value: other.to_string(),
                allowed: "\"direct\", \"modified_newton\" or \"gmres_stale_lu\"".into(),
            }),
        }
    }
}

/// Parses a factor precision name: `"single"` or `"double"`.
pub fn parse_factor_precision(s: &str) -> Result<FactorPrecision> {
    match s {
        "single" => Ok(FactorPrecision::Single),
        "double" => Ok(FactorPrecision::Double),
        other => Err(FlowError::InvalidParameter {
            field: "factor_precision",
            value: other.to_string(),
            allowed: "\"single\" or \"double\"".into(),
        }),
    }
}

/// Residual reduction in a step below which a Newton iteration whose residual stopped
/// contracting (ratio > 1/2) is taken as converged at the round-off floor.
pub const STAGNATION_REDUCTION: f64 = 1e-6;

/// Growth of the residual over its value at the start of the step beyond which the
/// Newton iteration is taken as diverging and stopped (the step is then cut; see
/// [`FlowOptions::max_step_cuts`]).
pub const DIVERGENCE_GROWTH: f64 = 1e4;

/// Largest number of successive halvings of one Newton correction whose residual grew
/// (full Newton and GMRES modes).
pub const MAX_BACKTRACKS: usize = 3;

/// Whether `e` is a failure of the step's nonlinear or linear solve (which a shorter
/// step may cure), as opposed to bad input or an invalid mesh.
fn is_step_failure(e: &FlowError) -> bool {
    matches!(
        e,
        FlowError::Fem(FemError::NewtonDiverged { .. }) | FlowError::Fem(FemError::LinearSolver(_))
    )
}

/// Options of a flow simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowOptions {
    /// The air model (the paper's switch).
    pub model: FlowModel,
    /// Thermal model on top of the compressible one (barotropic by default).
    pub thermal: ThermalModel,
    /// Air properties.
    pub air: Air,
    /// Time step [s].
    pub dt: f64,
    /// Generalized-alpha spectral radius at infinite step, in [0, 1].
    pub rho_inf: f64,
    /// Largest number of Newton iterations per step.
    pub max_iterations: usize,
    /// Converged when the residual norm falls below `rtol` times its value at the
    /// start of the step ...
    pub rtol: f64,
    /// ... or below `atol` ...
    pub atol: f64,
    /// ... or the largest increment is below `xtol` times the largest unknown of its
    /// kind (velocity, pressure). Checked right after the update, so such a step needs
    /// no final residual assembly. With `reuse_factorization` the contraction per
    /// iteration is at most `reuse_max_ratio`, so the remaining error is below
    /// `xtol reuse_max_ratio / (1 - reuse_max_ratio)` of the flow's scale.
    pub xtol: f64,
    /// Initial guess of each step.
    pub predictor: Predictor,
    /// Modified Newton: keep LU factors across iterations and steps. Kept for
    /// compatibility: `true` with `linear_solver = Direct` means `ModifiedNewton`.
    pub reuse_factorization: bool,
    /// How the Newton corrections are computed (see [`LinearSolverMode`]).
    pub linear_solver: LinearSolverMode,
    /// GMRES mode: relative tolerance (forcing term) of each linear solve,
    /// `||J dy + r|| <= gmres_rtol ||r||`; the solve also stops once the linear
    /// residual is below `rtol / 2` of the step's initial residual (no oversolving
    /// past the Newton tolerance).
    pub gmres_rtol: f64,
    /// GMRES mode: refactor (with the current Jacobian) after a solve that needed
    /// more than this many iterations.
    pub gmres_refactor_iterations: usize,
    /// GMRES mode: largest number of GMRES iterations of one solve (restart length
    /// 30); beyond it the current Jacobian is factored and the correction solved directly.
    pub gmres_max_iterations: usize,
    /// With reuse: refactor when the residual contracts by less than this per iteration.
    pub reuse_max_ratio: f64,
    /// Scale of the SUPG/PSPG terms (1 = on; 0 only for studies).
    pub supg_pspg: f64,
    /// Scale of the LSIC (grad-div) term.
    pub lsic: f64,
    /// Time step [s] in the transient limit `(2/dt)^2` of tau_M; 0 means the actual
    /// `dt` (Tezduyar's choice). A fixed value makes the semi-discrete system
    /// independent of `dt` (temporal convergence studies).
    pub stabilization_dt: f64,
    /// For `rho_inf < 1`: make the first step after the state is set (or the solver
    /// built) a backward-Euler step, which yields a rate consistent with the discrete
    /// equations. Generalized-alpha with `rho_inf < 1` carries an error of the initial
    /// rate `delta` into the state as `O(dt delta)` (coefficient
    /// `(alpha_m - gamma)/alpha_m = (alpha_f - 1/2)/alpha_m`, zero only for
    /// `rho_inf = 1`): with the rate of the continuous solution, or zero, as initial
    /// data the run is first order (measured; docs/flow.md).
    pub consistent_start: bool,
    /// Precision of the LU factors of the `ModifiedNewton` and `GmresStaleLu` modes
    /// (`Direct` always factors in double precision). Single-precision factors
    /// halve the bytes each back-substitution streams; their `1e-7` relative
    /// perturbation is far below the staleness of reused factors, and the Newton
    /// residual itself is always evaluated in double precision, so the converged
    /// step is the same to the Newton tolerance (`tests/linear_solvers.rs`).
    pub factor_precision: FactorPrecision,
    /// GMRES mode: start each linear solve from the least-squares combination of the
    /// increments `y_{n+1} - y_n` of the last `gmres_guess_steps` steps (and of the
    /// step's earlier Newton corrections), `min ||J U a + r||` ([`voxrs_fem::krylov::
    /// subspace_guess`]): one sparse product per vector and no back-substitution. 0:
    /// zero initial guess.
    pub gmres_guess_steps: usize,
    /// Take the pressure in the residual at t_{n+1} instead of t_{n+alpha_f}
    /// (as Bazilevs et al. 2007 do for incompressible flow, where the pressure is a
    /// Lagrange multiplier without a rate). Default off: measured on the
    /// manufactured solution (incompressible, rho_inf = 0.5) the velocity is the
    /// same and second order either way, but `p_{n+1}` then approximates the
    /// pressure at t_{n+alpha_f} and its temporal rate (modulo its undetermined mean)
    /// drops to 1.1, against 1.99 with the default.
    pub pressure_at_step_end: bool,
    /// Factor the Jacobian on two subdomains and their interface
    /// ([`voxrs_fem::split_lu::SplitLu`]): the mesh cut at the median of the node
    /// coordinate along its principal axis, the two subdomain factorizations and
    /// back-substitutions run side by side on two threads. Used only with more than
    /// one thread and at least [`voxrs_fem::split_lu::MIN_SPLIT_UNKNOWNS`] unknowns
    /// (otherwise, or if the cut fails, one factorization). The solutions are those of
    /// the same matrix (to round-off in double precision).
    pub split_factorization: bool,
    /// The factorization of the `ModifiedNewton` and `GmresStaleLu` modes
    /// (`Direct` always uses the general, pivoting LU):
    /// [`Factorization::General`] (faer's sparse LU, COLAMD, partial pivoting),
    /// [`Factorization::Envelope`] (reverse Cuthill–McKee order, no pivoting,
    /// [`voxrs_fem::EnvelopeLu`]), far cheaper on long, thin domains such as an
    /// airway, or [`Factorization::Auto`] (the default: the envelope LU where the
    /// matrix's envelope is narrow, [`voxrs_fem::split_lu::AUTO_MAX_RMS_BANDWIDTH`],
    /// else the general one). The converged steps are the same to the Newton tolerance: these
    /// factors only precondition (GMRES) or approximate (modified Newton) the
    /// Jacobian, and the residual is always exact. An envelope factorization that
    /// breaks down falls back to the general one.
    pub factorization: Factorization,
    /// When a step's Newton iteration fails, retry the interval as two half steps
    /// (the mesh moving linearly between its two positions), each of which may be
    /// halved again, down to steps of `dt / 2^max_step_cuts`. 0: a failed step is an
    /// error at once. The caller still sees one step of `dt`; the report says how many
    /// sub-steps it took ([`StepReport::substeps`]).
    pub max_step_cuts: usize,
    /// The velocity in the stabilization parameters and the SUPG weight.
    pub stabilization_velocity: StabilizationVelocity,
    /// Fully implicit (Newton) or linearly implicit steps.
    pub linearization: Linearization,
    /// Newton also stops when the residual is at its round-off floor,
    /// `round_off_factor * eps * || |J| |y| ||` over the unconstrained rows (the size of
    /// the terms the residual sums, from the last assembled Jacobian; see
    /// [`voxrs_fem::newton::round_off_floor`]). 0 switches the test off. Without it a
    /// step whose tolerances lie below the floor (`atol = 0` from a converged state)
    /// spends all its iterations and fails.
    pub round_off_factor: f64,
    /// Pressure fixed at one node, `(node, value [Pa])`: a strong condition on that
    /// node's pressure. For enclosed incompressible flows (every boundary a velocity
    /// condition), whose pressure is otherwise defined only up to a constant.
    pub pressure_reference: Option<(usize, f64)>,
}

impl Default for FlowOptions {
    fn default() -> Self {
        FlowOptions {
            model: FlowModel::Compressible,
            thermal: ThermalModel::Barotropic,
            air: Air::paper_36c(),
            dt: 1e-4,
            rho_inf: 0.8,
            max_iterations: 20,
            rtol: 1e-9,
            atol: 1e-14,
            xtol: 1e-12,
            predictor: Predictor::ConstantState,
            reuse_factorization: false,
            reuse_max_ratio: 0.1,
            linear_solver: LinearSolverMode::Direct,
            gmres_rtol: 1e-5,
            gmres_refactor_iterations: 10,
            gmres_max_iterations: 60,
            supg_pspg: 1.0,
            lsic: 1.0,
            stabilization_dt: 0.0,
            consistent_start: true,
            pressure_at_step_end: false,
            factor_precision: FactorPrecision::Double,
            gmres_guess_steps: 0,
            split_factorization: true,
            factorization: Factorization::Auto,
            max_step_cuts: 4,
            stabilization_velocity: StabilizationVelocity::AlphaLevels,
            linearization: Linearization::Newton,
            round_off_factor: voxrs_fem::newton::ROUND_OFF_FACTOR,
            pressure_reference: None,
        }
    }
}

impl FlowOptions {
    /// Checks every option; the error names the first bad field.
    pub fn validate(&self) -> Result<()> {
        self.air.validate()?;
        crate::error::positive("dt", self.dt)?;
        GeneralizedAlpha::new(self.rho_inf)?;
        if self.thermal == ThermalModel::StagnationTemperature
            && self.model != FlowModel::Compressible
        {
            return Err(FlowError::InvalidParameter {
                field: "thermal",
                value: "stagnation_temperature".into(),
                allowed:
                    "requires model = compressible (the incompressible model has no sound speed)"
                        .into(),
            });
        }
        let bad = |field: &'static str, v: f64, allowed: &str| FlowError::InvalidParameter {
            field,
            value: format!("{v}"),
            allowed: allowed.into(),
        };
        if self.max_iterations == 0 {
            return Err(bad("max_iterations", 0.0, "must be >= 1"));
        }
        for (f, v) in [
            ("rtol", self.rtol),
            ("atol", self.atol),
            ("xtol", self.xtol),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(f, v, "must be finite and >= 0"));
            }
        }
        if !(self.reuse_max_ratio > 0.0 && self.reuse_max_ratio < 1.0) {
            return Err(bad(
                "reuse_max_ratio",
                self.reuse_max_ratio,
                "must lie in (0, 1)",
            ));
        }
        if !(self.gmres_rtol > 0.0 && self.gmres_rtol < 1.0) {
            return Err(bad("gmres_rtol", self.gmres_rtol, "must lie in (0, 1)"));
        }
        if self.gmres_max_iterations == 0 {
            return Err(bad("gmres_max_iterations", 0.0, "must be >= 1"));
        }
        if let Some((_, value)) = self.pressure_reference {
            if !value.is_finite() {
                return Err(bad(
                    "pressure_reference",
                    value,
                    "a finite pressure [Pa] at the node",
                ));
            }
        }
        for (f, v) in [
            ("supg_pspg", self.supg_pspg),
            ("lsic", self.lsic),
            ("stabilization_dt", self.stabilization_dt),
            ("round_off_factor", self.round_off_factor),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(f, v, "must be finite and >= 0"));
            }
        }
        Ok(())
    }

    /// The mode in effect (`reuse_factorization` promotes `Direct` to `ModifiedNewton`).
    pub fn effective_linear_solver(&self) -> LinearSolverMode {
        match (self.linear_solver, self.reuse_factorization) {
            (LinearSolverMode::Direct, true) => LinearSolverMode::ModifiedNewton,
            (m, _) => m,
        }
    }
}

/// Restart length of the GMRES of [`LinearSolverMode::GmresStaleLu`].
pub const GMRES_RESTART: usize = 30;

/// What one time step did, with its timings [s].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepReport {
    /// Newton iterations (linear solves).
    pub iterations: usize,
    /// Numeric LU factorizations.
    pub factorizations: usize,
    /// GMRES iterations (preconditioner applications) over the step's Newton iterations.
    pub gmres_iterations: usize,
    /// Modified Newton: a correction made the residual grow, so the step was restarted
    /// from its predictor as full Newton.
    pub restarted_as_full_newton: bool,
    /// Residual norm before each iteration and after the last (of the last sub-step
    /// when the step was cut).
    pub residual_history: Vec<f64>,
    /// Corrections halved because the residual grew (backtracking line search).
    pub backtracks: usize,
    /// Sub-steps the step took: 1, or more when a failed Newton iteration made the
    /// solver cut the step (see [`FlowOptions::max_step_cuts`]).
    pub substeps: usize,
    /// Time in assembly (residual and Jacobian, strong conditions).
    pub assembly_s: f64,
    /// Time in numeric factorizations.
    pub factorization_s: f64,
    /// Time in back-substitutions (GMRES mode: the whole GMRES solves).
    pub solve_s: f64,
    /// Wall time of the whole step.
    pub total_s: f64,
    /// Round-off floor of the residual norm at the last Jacobian assembly
    /// ([`FlowOptions::round_off_factor`]; 0 when not estimated).
    pub residual_floor: f64,
    /// The step stopped because the residual reached `residual_floor` (above `atol`
    /// and `rtol` times its initial value).
    pub stopped_at_floor: bool,
}

/// Options of [`FlowSolver::solve_steady`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyOptions {
    /// Largest number of Newton iterations.
    pub max_iterations: usize,
    /// Converged when the residual norm falls below `rtol` times its initial value ...
    pub rtol: f64,
    /// ... or below `atol`, or to its round-off floor
    /// ([`FlowOptions::round_off_factor`]).
    pub atol: f64,
    /// The Jacobian includes the derivative of the stabilization parameters and of
    /// the SUPG weight with respect to the velocity (they are evaluated at the current
    /// iterate), by central differences cell by cell; without it Newton holds them
    /// fixed within each iteration (a Picard-like linearization of those terms) and
    /// converges linearly.
    pub consistent_stabilization: bool,
    /// Largest number of successive halvings of a correction that made the residual
    /// grow.
    pub max_backtracks: usize,
}

impl Default for SteadyOptions {
    fn default() -> Self {
        SteadyOptions {
            max_iterations: 30,
            rtol: 1e-10,
            atol: 0.0,
            consistent_stabilization: true,
            max_backtracks: 8,
        }
    }
}

/// What [`FlowSolver::solve_steady`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SteadyReport {
    /// Newton iterations (linear solves).
    pub iterations: usize,
    /// Residual norm before each iteration and after the last (backtracked trial
    /// points not included).
    pub residual_history: Vec<f64>,
    /// Corrections halved because the residual grew.
    pub backtracks: usize,
    /// Round-off floor of the residual at the last iterate.
    pub residual_floor: f64,
    /// Stopped because the residual reached the floor (above the tolerances).
    pub stopped_at_floor: bool,
    /// Wall time [s].
    pub total_s: f64,
}

struct Scratch {
    /// Cell values of linear cells (degree 2) ...
    cv: CellValues,
    /// ... and of quadratic cells (degree 5, with second derivatives).
    cv_quadratic: CellValues,
    coords: Vec<[f64; 2]>,
    state: Vec<f64>,
    rate: Vec<f64>,
    w: Vec<[f64; 2]>,
    vt: Vec<[f64; 2]>,
    pt: Vec<f64>,
    src: Vec<[f64; 3]>,
    /// Residuals at perturbed stabilization velocities (steady solve).
    r_plus: Vec<f64>,
    r_minus: Vec<f64>,
}

/// What [`FlowSolver::checkpoint`] saves.
#[derive(Clone)]
pub struct FlowCheckpoint {
    y_n: Vec<f64>,
    yd_n: Vec<f64>,
    x_n: Vec<[f64; 2]>,
    x_next: Vec<[f64; 2]>,
    time: f64,
    steps: usize,
    start_pending: bool,
    alpha_history: [Vec<[f64; 3]>; 2],
    alpha_history_t: [f64; 2],
    alpha_history_len: usize,
    increments: Vec<Vec<f64>>,
    closed_nodes: Vec<usize>,
}

impl FlowCheckpoint {
    /// Time of the checkpoint [s].
    pub fn time(&self) -> f64 {
        self.time
    }
    /// The state `(v_x, v_y, p)` per node.
    pub fn state(&self) -> &[f64] {
        &self.y_n
    }
}

/// A flow simulation on one mesh with fixed connectivity.
pub struct FlowSolver {
    mesh: Arc<Mesh>,
    opts: FlowOptions,
    state_eq: StateEquation,
    ga: GeneralizedAlpha,
    /// Parameters of the step being taken (or last taken): `ga`, or backward Euler
    /// for the start step.
    step_ga: GeneralizedAlpha,
    /// The rate `yd_n` is not known to be consistent (new solver, state set).
    start_pending: bool,
    dofmap: DofMap,
    assembler: Assembler,
    lu: AnyLu,
    factorized: bool,
    /// The matrix `lu` factors (while `factorized`): what a checkpoint keeps of the
    /// stale factors, which precondition and start later steps.
    lu_values: Vec<f64>,
    gmres: Gmres,
    krylov_rhs: Vec<f64>,
    /// Increments of the last steps, most recent first (GMRES initial guesses).
    increments: Vec<Vec<f64>>,
    /// Basis of the guess space of the current solve (its first `guess_len` vectors;
    /// the buffers are kept between steps), and the scratch of `subspace_guess`.
    guess_basis: Vec<Vec<f64>>,
    guess_len: usize,
    guess_work: Vec<Vec<f64>>,
    /// `J x` of the GMRES mode on all threads.
    product: voxrs_fem::sparse::ParallelProduct,
    jac: Vec<f64>,
    res: Vec<f64>,
    dy: Vec<f64>,
    x_n: Vec<[f64; 2]>,
    x_next: Vec<[f64; 2]>,
    x_af: Vec<[f64; 2]>,
    w: Vec<[f64; 2]>,
    y_n: Vec<f64>,
    yd_n: Vec<f64>,
    y: Vec<f64>,
    yd: Vec<f64>,
    y_af: Vec<f64>,
    /// The predictor of the step (with its prescribed values).
    y_start: Vec<f64>,
    yd_am: Vec<f64>,
    v_tau: Vec<[f64; 2]>,
    /// Known pressure of the density in a linearized step (same rule as `v_tau`).
    p_tau: Vec<f64>,
    bcs: Vec<BoundaryCondition>,
    /// Edges (all their nodes: two ends, then the mid node of a quadratic edge) of
    /// each natural condition, by index into `bcs`.
    natural_edges: Vec<(usize, Vec<Vec<usize>>)>,
    /// Nodes of each strong condition.
    strong_nodes: Vec<(usize, Vec<usize>)>,
    closed_nodes: Vec<usize>,
    /// Cells with all nodes on the zero-velocity set: cut out (see `rebuild_dirichlet`).
    closure_cells: Vec<bool>,
    /// Brinkman drag coefficient per cell [Pa s/m^2] (empty: none).
    cell_drag: Vec<f64>,
    /// Nodes without any fluid cell (inside a closure): pressure held at its value.
    frozen_pressure: Vec<usize>,
    dirichlet: DirichletBc,
    /// Prescribed values at the constrained dofs (same order as `dirichlet.dofs()`).
    dir_values: Vec<f64>,
    /// Scratch of length n_dofs for the prescribed values (no allocation per step).
    dir_scratch: Vec<f64>,
    /// Edge values of the natural boundary integrals (reused): degree 2 on line2 edges,
    /// 4 on the line3 edges of quadratic cells (the Line3 basis times a linear pressure
    /// is cubic).
    edge_values: BoundaryEdgeValues,
    source: Option<SourceFn>,
    time: f64,
    steps: usize,
    last_report: StepReport,
    /// Time step of the kept LU factors.
    lu_dt: f64,
    /// Converged velocities at the alpha levels of the last two steps (most recent
    /// first), their times, and how many are valid (`StabilizationVelocity::AlphaLevels`).
    alpha_history: [Vec<[f64; 3]>; 2],
    alpha_history_t: [f64; 2],
    alpha_history_len: usize,
    /// Round-off floor of the residual from the last assembled Jacobian.
    residual_floor: f64,
    floor_work: Vec<f64>,
    /// The kernel evaluates the steady equations (no time terms, stabilization at the
    /// iterate): set by `solve_steady`, until the next step.
    steady: bool,
    /// With `steady`: add the derivative of tau and the SUPG weight to the Jacobian.
    steady_consistent: bool,
    /// Double-precision factors of the steady solve when the step's factors are in
    /// single precision (built on first use).
    steady_lu: Option<AnyLu>,
}

/// Coordinate of each unknown's node along the principal axis of the node cloud
/// (the eigenvector of the largest eigenvalue of the coordinates' covariance), for
/// `fields` unknowns per node: the key along which the split factorization cuts.
fn principal_axis_key(nodes: &[[f64; 2]], fields: usize) -> Vec<f64> {
    let n = nodes.len().max(1) as f64;
    let mean = nodes
        .iter()
        .fold([0.0; 2], |m, x| [m[0] + x[0] / n, m[1] + x[1] / n]);
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for x in nodes {
        let (dx, dy) = (x[0] - mean[0], x[1] - mean[1]);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    // Angle of the major axis of the 2 x 2 covariance.
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let (c, s) = (theta.cos(), theta.sin());
    nodes
        .iter()
        .flat_map(|x| std::iter::repeat_n(c * x[0] + s * x[1], fields))
        .collect()
}

/// Appends a copy of `v` to the first `len` vectors of `pool`, reusing a kept buffer
/// when there is one; returns the copy.
fn push_guess<'a>(pool: &'a mut Vec<Vec<f64>>, len: &mut usize, v: &[f64]) -> &'a mut Vec<f64> {
    if *len == pool.len() {
        pool.push(Vec::with_capacity(v.len()));
    }
    let u = &mut pool[*len];
    u.clear();
    u.extend_from_slice(v);
    *len += 1;
    u
}

fn fem(e: FemError) -> FlowError {
    FlowError::Fem(e)
}

impl FlowSolver {
    /// A solver at rest (`v = 0`, `p = 0`) on `mesh` with the boundary conditions `bcs`.
    pub fn new(mesh: Arc<Mesh>, opts: FlowOptions, bcs: Vec<BoundaryCondition>) -> Result<Self> {
        opts.validate()?;
        let state_eq = StateEquation::new(opts.model, &opts.air)?;
        let ga = GeneralizedAlpha::new(opts.rho_inf)?;
        let n = mesh.n_nodes();
        let dofmap = DofMap::new(n, 3).map_err(fem)?;
        let (flat, offsets) = dofmap.cell_dofs(&mesh);
        let assembler = Assembler::new(dofmap.n_dofs(), &flat, &offsets, &[]).map_err(fem)?;
        let pattern = assembler.pattern().clone();
        // Direct Newton factors in double precision with the general (pivoting) LU.
        let (precision, kind) = match opts.effective_linear_solver() {
            LinearSolverMode::Direct => (FactorPrecision::Double, Factorization::General),
            _ => (opts.factor_precision, opts.factorization),
        };
        let key = opts
            .split_factorization
            .then(|| principal_axis_key(mesh.nodes(), 3));
        let lu = AnyLu::with_factorization(pattern.clone(), precision, key.as_deref(), kind)
            .map_err(fem)?;
        let mut natural_edges = Vec::new();
        let mut strong_nodes = Vec::new();
        for (k, bc) in bcs.iter().enumerate() {
            let edges = mesh
                .edges_with_tag(bc.tag())
                .map_err(|e| FlowError::InvalidBoundary(format!("condition {k} ({bc:?}): {e}")))?;
            if edges.is_empty() {
                return Err(FlowError::InvalidBoundary(format!(
                    "condition {k} ({bc:?}): tag `{}` has no edges",
                    bc.tag()
                )));
            }
            if let BoundaryCondition::VelocityComponent { component, .. } = bc {
                if *component > 1 {
                    return Err(FlowError::InvalidBoundary(format!(
                        "condition {k} ({bc:?}): velocity component {component} (allowed: 0 = x, 1 = y)"
                    )));
                }
            }
            if bc.is_strong() {
                let nodes = mesh.tag_nodes(bc.tag()).map_err(fem)?;
                strong_nodes.push((k, nodes));
            } else {
                natural_edges.push((k, edges.iter().map(|e| mesh.edge_nodes(e)).collect()));
            }
        }
        if let Some((node, _)) = opts.pressure_reference {
            if node >= n {
                return Err(FlowError::InvalidParameter {
                    field: "pressure_reference",
                    value: format!("node {node}"),
                    allowed: format!("a node index < {n}"),
                });
            }
        }
        let x = mesh.nodes().to_vec();
        let nd = dofmap.n_dofs();
        let dirichlet = DirichletBc::new(&pattern, &[]).map_err(fem)?;
        let mut s = FlowSolver {
            opts,
            state_eq,
            ga,
            step_ga: ga,
            start_pending: true,
            dofmap,
            assembler,
            lu,
            factorized: false,
            lu_values: Vec::new(),
            gmres: Gmres::new(
                nd,
                GmresOptions {
                    restart: GMRES_RESTART.min(opts.gmres_max_iterations),
                    max_iterations: opts.gmres_max_iterations,
                    rtol: opts.gmres_rtol,
                    atol: 0.0,
                },
            )
            .map_err(fem)?,
            krylov_rhs: vec![0.0; nd],
            increments: Vec::new(),
            guess_basis: Vec::new(),
            guess_len: 0,
            guess_work: Vec::new(),
            product: voxrs_fem::sparse::ParallelProduct::new(&pattern),
            jac: vec![0.0; pattern.nnz()],
            res: vec![0.0; nd],
            dy: vec![0.0; nd],
            x_n: x.clone(),
            x_next: x.clone(),
            x_af: x,
            w: vec![[0.0; 2]; n],
            y_n: vec![0.0; nd],
            yd_n: vec![0.0; nd],
            y: vec![0.0; nd],
            yd: vec![0.0; nd],
            y_af: vec![0.0; nd],
            y_start: vec![0.0; nd],
            yd_am: vec![0.0; nd],
            v_tau: vec![[0.0; 2]; n],
            bcs,
            natural_edges,
            strong_nodes,
            closed_nodes: Vec::new(),
            closure_cells: vec![false; mesh.n_cells()],
            cell_drag: Vec::new(),
            frozen_pressure: Vec::new(),
            dirichlet,
            dir_values: Vec::new(),
            dir_scratch: vec![0.0; nd],
            edge_values: BoundaryEdgeValues::new(2, 4),
            source: None,
            time: 0.0,
            steps: 0,
            last_report: StepReport::default(),
            lu_dt: 0.0,
            alpha_history: [vec![[0.0; 3]; n], vec![[0.0; 3]; n]],
            p_tau: vec![0.0; n],
            alpha_history_t: [0.0; 2],
            alpha_history_len: 0,
            residual_floor: 0.0,
            floor_work: Vec::new(),
            steady: false,
            steady_consistent: false,
            steady_lu: None,
            mesh,
        };
        s.rebuild_dirichlet()?;
        Ok(s)
    }

    fn rebuild_dirichlet(&mut self) -> Result<()> {
        let mut dofs = Vec::new();
        for (k, nodes) in &self.strong_nodes {
            let fields: &[usize] = match self.bcs[*k] {
                BoundaryCondition::PressureDirichlet { .. } => &[2],
                BoundaryCondition::VelocityComponent { component: 0, .. } => &[0],
                BoundaryCondition::VelocityComponent { .. } => &[1],
                _ => &[0, 1],
            };
            for &n in nodes {
                for &f in fields {
                    dofs.push(self.dofmap.dof(n, f));
                }
            }
        }
        if let Some((n, _)) = self.opts.pressure_reference {
            dofs.push(self.dofmap.dof(n, 2));
        }
        for &n in &self.closed_nodes {
            dofs.push(self.dofmap.dof(n, 0));
            dofs.push(self.dofmap.dof(n, 1));
        }
        // Cells whose nodes are all closed are cut out of the fluid (no momentum, no
        // continuity, no stabilization): with linear elements PSPG adds the mass flux
        // (tau/rho) grad p (no mu lap v in r_M), which leaked through the closed
        // region while its cells were kept (9.4% of the open flow; 1.1% with PSPG
        // scaled by 0.1 there). Cutting them disconnects the two sides. The pressure
        // at nodes left without any fluid cell is held at its value (no equation).
        let mut is_closed = vec![false; self.mesh.n_nodes()];
        for &n in &self.closed_nodes {
            is_closed[n] = true;
        }
        let mut has_fluid = vec![false; self.mesh.n_nodes()];
        for c in 0..self.mesh.n_cells() {
            let cell = self.mesh.cell(c);
            self.closure_cells[c] = cell.iter().all(|&n| is_closed[n]);
            if !self.closure_cells[c] {
                for &n in cell {
                    has_fluid[n] = true;
                }
            }
        }
        self.frozen_pressure.clear();
        for (n, &f) in has_fluid.iter().enumerate() {
            if !f {
                self.frozen_pressure.push(n);
                dofs.push(self.dofmap.dof(n, 2));
            }
        }
        self.dirichlet = DirichletBc::new(self.assembler.pattern(), &dofs).map_err(fem)?;
        self.dir_values = vec![0.0; self.dirichlet.dofs().len()];
        self.factorized = false;
        Ok(())
    }

    /// Forces `v = 0` on `nodes` from the next step on (replacing the previous set);
    /// the pattern is unchanged, only the constrained rows change.
    pub fn set_zero_velocity_nodes(&mut self, nodes: &[usize]) -> Result<()> {
        let n = self.mesh.n_nodes();
        if let Some(&bad) = nodes.iter().find(|&&i| i >= n) {
            return Err(FlowError::InvalidParameter {
                field: "zero_velocity_nodes",
                value: format!("{bad}"),
                allowed: format!("node indices must be < {n}"),
            });
        }
        let mut v = nodes.to_vec();
        v.sort_unstable();
        v.dedup();
        if v != self.closed_nodes {
            self.closed_nodes = v;
            self.rebuild_dirichlet()?;
        }
        Ok(())
    }

    /// Sets a Brinkman drag coefficient `alpha` [Pa s/m^2] per cell (the force
    /// `-alpha (v - w)` in the momentum equation, `w` the mesh velocity: a porous medium, e.g. a porous glottal
    /// closure); an empty slice removes it. Takes effect from the next step.
    pub fn set_cell_drag(&mut self, drag: &[f64]) -> Result<()> {
        if !drag.is_empty() && drag.len() != self.mesh.n_cells() {
            return Err(FlowError::InvalidParameter {
                field: "cell_drag",
                value: format!("{} values", drag.len()),
                allowed: format!("one per cell ({}) or none", self.mesh.n_cells()),
            });
        }
        if let Some(bad) = drag.iter().find(|a| !(a.is_finite() && **a >= 0.0)) {
            return Err(FlowError::InvalidParameter {
                field: "cell_drag",
                value: format!("{bad}"),
                allowed: "finite and >= 0 [Pa s/m^2]".into(),
            });
        }
        self.cell_drag.clear();
        if drag.iter().any(|&a| a > 0.0) {
            self.cell_drag.extend_from_slice(drag);
        }
        Ok(())
    }

    /// The boundary conditions, in the order given.
    pub fn conditions(&self) -> &[BoundaryCondition] {
        &self.bcs
    }

    /// Replaces condition `k` by `bc` on the same tag and of the same kind (strong or
    /// weak, same constrained components), e.g. a lung pressure that changes in time.
    pub fn set_condition(&mut self, k: usize, bc: BoundaryCondition) -> Result<()> {
        let old = self.bcs.get(k).ok_or_else(|| {
            FlowError::InvalidBoundary(format!(
                "condition index {k} out of range ({} conditions)",
                self.bcs.len()
            ))
        })?;
        let same = old.tag() == bc.tag()
            && std::mem::discriminant(old) == std::mem::discriminant(&bc)
            && match (old, &bc) {
                (
                    BoundaryCondition::VelocityComponent { component: a, .. },
                    BoundaryCondition::VelocityComponent { component: b, .. },
                ) => a == b,
                _ => true,
            };
        if !same {
            return Err(FlowError::InvalidBoundary(format!(
                "condition {k} is {old:?}; it can only be replaced by one of the same kind on the same tag, not {bc:?}"
            )));
        }
        self.bcs[k] = bc;
        Ok(())
    }

    /// Body force [N/m^3] and mass source [1/s] (for manufactured solutions).
    pub fn set_source(&mut self, source: Option<SourceFn>) {
        self.source = source;
    }

    /// Node positions at the end of the next step [m] (the mesh motion); validated.
    pub fn set_next_coordinates(&mut self, coords: &[[f64; 2]]) -> Result<()> {
        if coords.len() != self.mesh.n_nodes() {
            return Err(FlowError::InvalidParameter {
                field: "coordinates",
                value: format!("{} nodes", coords.len()),
                allowed: format!("exactly {} nodes", self.mesh.n_nodes()),
            });
        }
        let mut cv = CellValues::new(2);
        let mut buf = Vec::new();
        for c in 0..self.mesh.n_cells() {
            buf.clear();
            buf.extend(self.mesh.cell(c).iter().map(|&i| coords[i]));
            cv.reinit(self.mesh.cell_kind(c), &buf).map_err(|e| {
                FlowError::Fem(FemError::InvalidMesh(format!(
                    "next coordinates: cell {c}: {e}"
                )))
            })?;
        }
        self.x_next.copy_from_slice(coords);
        Ok(())
    }

    /// Moves the mesh to `coords` now, without motion (no mesh velocity: for the
    /// initial configuration, e.g. pre-adducted folds); validated like
    /// [`FlowSolver::set_next_coordinates`].
    pub fn set_coordinates(&mut self, coords: &[[f64; 2]]) -> Result<()> {
        self.set_next_coordinates(coords)?;
        self.x_n.copy_from_slice(coords);
        self.x_af.copy_from_slice(coords);
        self.w.iter_mut().for_each(|w| *w = [0.0; 2]);
        Ok(())
    }

    /// A copy of everything a step changes, to go back to with
    /// [`FlowSolver::restore`] (a retried step, implicit coupling sub-iterations).
    /// The factorization is not part of it: it is a preconditioner or a Newton
    /// matrix, rebuilt when it no longer serves.
    pub fn checkpoint(&self) -> FlowCheckpoint {
        FlowCheckpoint {
            y_n: self.y_n.clone(),
            yd_n: self.yd_n.clone(),
            x_n: self.x_n.clone(),
            x_next: self.x_next.clone(),
            time: self.time,
            steps: self.steps,
            start_pending: self.start_pending,
            alpha_history: self.alpha_history.clone(),
            alpha_history_t: self.alpha_history_t,
            alpha_history_len: self.alpha_history_len,
            increments: self.increments.clone(),
            closed_nodes: self.closed_nodes.clone(),
        }
    }

    /// Goes back to `cp` (taken from this solver).
    pub fn restore(&mut self, cp: &FlowCheckpoint) -> Result<()> {
        if cp.y_n.len() != self.y_n.len() || cp.x_n.len() != self.x_n.len() {
            return Err(FlowError::InvalidParameter {
                field: "checkpoint",
                value: format!("{} unknowns", cp.y_n.len()),
                allowed: format!("a checkpoint of this solver ({} unknowns)", self.y_n.len()),
            });
        }
        self.y_n.clone_from(&cp.y_n);
        self.yd_n.clone_from(&cp.yd_n);
        self.y.clone_from(&cp.y_n);
        self.x_n.clone_from(&cp.x_n);
        self.x_next.clone_from(&cp.x_next);
        self.time = cp.time;
        self.steps = cp.steps;
        self.start_pending = cp.start_pending;
        self.alpha_history.clone_from(&cp.alpha_history);
        self.alpha_history_t = cp.alpha_history_t;
        self.alpha_history_len = cp.alpha_history_len;
        self.increments.clone_from(&cp.increments);
        if cp.closed_nodes != self.closed_nodes {
            self.closed_nodes.clone_from(&cp.closed_nodes);
            self.rebuild_dirichlet()?;
        }
        Ok(())
    }

    /// Writes everything the next steps of this solver depend on to a checkpoint
    /// stream: the state and its rate, the node positions (now, next, at the alpha
    /// level) and the mesh velocity, time and step count, the integrator of the last
    /// step, the GMRES guess increments, the stabilization history, the zero-velocity
    /// set and the cell drag, the residual floor, the last report (its iteration
    /// count decides the next step's first assembly), and the kept LU factors as the
    /// matrix they factor (so that a restored solver preconditions and refactors
    /// exactly where this one would). The configuration (mesh, options, boundary
    /// conditions) is the solver's as built; the factors of a steady solve are not
    /// kept (the next time step does not use them).
    pub fn save_state(&self, w: &mut voxrs_fem::stateio::StateWriter) {
        w.section("flow");
        w.f64s(&self.y_n);
        w.f64s(&self.yd_n);
        w.points(&self.x_n);
        w.points(&self.x_next);
        w.points(&self.x_af);
        w.points(&self.w);
        w.f64(self.time);
        w.usize(self.steps);
        w.f64(self.opts.dt);
        w.bool(self.start_pending);
        let g = &self.step_ga;
        for v in [g.rho_inf, g.alpha_m, g.alpha_f, g.gamma] {
            w.f64(v);
        }
        w.usize(self.increments.len());
        for inc in &self.increments {
            w.f64s(inc);
        }
        w.triples(&self.alpha_history[0]);
        w.triples(&self.alpha_history[1]);
        w.f64(self.alpha_history_t[0]);
        w.f64(self.alpha_history_t[1]);
        w.usize(self.alpha_history_len);
        w.usizes(&self.closed_nodes);
        w.f64s(&self.cell_drag);
        w.f64(self.residual_floor);
        w.bool(self.steady);
        w.bool(self.steady_consistent);
        let r = &self.last_report;
        for v in [
            r.iterations,
            r.factorizations,
            r.gmres_iterations,
            r.backtracks,
            r.substeps,
        ] {
            w.usize(v);
        }
        w.bool(r.restarted_as_full_newton);
        w.bool(r.stopped_at_floor);
        w.f64s(&r.residual_history);
        for v in [
            r.assembly_s,
            r.factorization_s,
            r.solve_s,
            r.total_s,
            r.residual_floor,
        ] {
            w.f64(v);
        }
        let kept = self.factorized && !self.steady;
        w.bool(kept);
        if kept {
            w.bool(self.lu.is_split());
            w.f64(self.lu_dt);
            w.f64s(&self.lu_values);
        }
    }

    /// Reads what [`FlowSolver::save_state`] wrote into a solver built on the same
    /// mesh with the same options (sizes are checked; the error names the value that
    /// does not fit). The kept factors are rebuilt from their matrix: the same values
    /// give the same factors bit for bit.
    pub fn load_state(&mut self, r: &mut voxrs_fem::stateio::StateReader) -> Result<()> {
        r.section("flow").map_err(fem)?;
        let (nd, n) = (self.y_n.len(), self.x_n.len());
        let f = |e| fem(e);
        let y_n = r.f64s_exact("flow.y_n", nd).map_err(f)?;
        let yd_n = r.f64s_exact("flow.yd_n", nd).map_err(f)?;
        let x_n = r.points_exact("flow.x_n", n).map_err(f)?;
        let x_next = r.points_exact("flow.x_next", n).map_err(f)?;
        let x_af = r.points_exact("flow.x_af", n).map_err(f)?;
        let w = r.points_exact("flow.mesh_velocity", n).map_err(f)?;
        let time = r.f64("flow.time").map_err(f)?;
        let steps = r.usize("flow.steps").map_err(f)?;
        let dt = r.f64("flow.dt").map_err(f)?;
        let start_pending = r.bool("flow.start_pending").map_err(f)?;
        let mut g = [0.0; 4];
        for v in g.iter_mut() {
            *v = r.f64("flow.step_integrator").map_err(f)?;
        }
        let step_ga = GeneralizedAlpha {
            rho_inf: g[0],
            alpha_m: g[1],
            alpha_f: g[2],
            gamma: g[3],
        };
        let k = r.usize("flow.increments").map_err(f)?;
        if k > self.opts.gmres_guess_steps {
            return Err(fem(FemError::Checkpoint(format!(
                "{k} GMRES guess increments where this solver keeps at most {}",
                self.opts.gmres_guess_steps
            ))));
        }
        let increments = (0..k)
            .map(|_| r.f64s_exact("flow.increment", nd))
            .collect::<voxrs_fem::Result<Vec<_>>>()
            .map_err(f)?;
        let ah0 = r.triples_exact("flow.alpha_history", n).map_err(f)?;
        let ah1 = r.triples_exact("flow.alpha_history", n).map_err(f)?;
        let aht = [
            r.f64("flow.alpha_history_t").map_err(f)?,
            r.f64("flow.alpha_history_t").map_err(f)?,
        ];
        let ahl = r.usize("flow.alpha_history_len").map_err(f)?.min(2);
        let closed = r.indices("flow.zero_velocity_nodes", n).map_err(f)?;
        let drag = r.f64s("flow.cell_drag").map_err(f)?;
        let residual_floor = r.f64("flow.residual_floor").map_err(f)?;
        let steady = r.bool("flow.steady").map_err(f)?;
        let steady_consistent = r.bool("flow.steady_consistent").map_err(f)?;
        let mut counts = [0usize; 5];
        for v in counts.iter_mut() {
            *v = r.usize("flow.last_report").map_err(f)?;
        }
        let restarted = r.bool("flow.last_report").map_err(f)?;
        let at_floor = r.bool("flow.last_report").map_err(f)?;
        let history = r.f64s("flow.last_report.residual_history").map_err(f)?;
        let mut times = [0.0; 5];
        for v in times.iter_mut() {
            *v = r.f64("flow.last_report").map_err(f)?;
        }
        let kept = r.bool("flow.kept_factors").map_err(f)?;
        let factors = if kept {
            let split = r.bool("flow.kept_factors.split").map_err(f)?;
            let lu_dt = r.f64("flow.kept_factors.dt").map_err(f)?;
            let values = r
                .f64s_exact("flow.kept_factors", self.jac.len())
                .map_err(f)?;
            Some((split, lu_dt, values))
        } else {
            None
        };
        // All read and checked: take it over.
        self.set_cell_drag(&drag)?;
        self.set_zero_velocity_nodes(&closed)?;
        self.y.clone_from(&y_n);
        self.yd.clone_from(&yd_n);
        self.y_n = y_n;
        self.yd_n = yd_n;
        self.x_n = x_n;
        self.x_next = x_next;
        self.x_af = x_af;
        self.w = w;
        self.time = time;
        self.steps = steps;
        self.opts.dt = dt;
        self.start_pending = start_pending;
        self.step_ga = step_ga;
        self.increments = increments;
        self.alpha_history = [ah0, ah1];
        self.alpha_history_t = aht;
        self.alpha_history_len = ahl;
        self.residual_floor = residual_floor;
        self.steady = steady;
        self.steady_consistent = steady_consistent;
        self.last_report = StepReport {
            iterations: counts[0],
            factorizations: counts[1],
            gmres_iterations: counts[2],
            backtracks: counts[3],
            substeps: counts[4],
            restarted_as_full_newton: restarted,
            stopped_at_floor: at_floor,
            residual_history: history,
            assembly_s: times[0],
            factorization_s: times[1],
            solve_s: times[2],
            total_s: times[3],
            residual_floor: times[4],
        };
        self.factorized = false;
        if let Some((split, lu_dt, values)) = factors {
            if !split {
                // This run's split factorization had fallen back to one of the whole
                // matrix (a singular block), for good.
                self.lu.make_whole().map_err(fem)?;
            }
            self.lu.factorize(&values).map_err(fem)?;
            self.lu_values = values;
            self.lu_dt = lu_dt;
            self.factorized = true;
        }
        Ok(())
    }

    /// Sets the state (`(v_x, v_y, p)` node-major, length 3 n) at the current time; rates are reset to 0.
    pub fn set_state(&mut self, y: &[f64]) -> Result<()> {
        if y.len() != self.y_n.len() {
            return Err(FlowError::InvalidParameter {
                field: "state",
                value: format!("length {}", y.len()),
                allowed: format!("length {} (3 per node)", self.y_n.len()),
            });
        }
        self.y_n.copy_from_slice(y);
        self.y.copy_from_slice(y);
        self.yd_n.iter_mut().for_each(|v| *v = 0.0);
        self.start_pending = true;
        self.alpha_history_len = 0;
        self.increments.clear();
        Ok(())
    }

    /// Sets the state and its rates (for exact initial data). With `rho_inf < 1` and
    /// `consistent_start` the first step is still a backward-Euler step: the rate
    /// of a continuous solution is not the rate of the discrete equations.
    pub fn set_state_and_rate(&mut self, y: &[f64], yd: &[f64]) -> Result<()> {
        self.set_state(y)?;
        if yd.len() != self.yd_n.len() {
            return Err(FlowError::InvalidParameter {
                field: "rate",
                value: format!("length {}", yd.len()),
                allowed: format!("length {}", self.yd_n.len()),
            });
        }
        self.yd_n.copy_from_slice(yd);
        Ok(())
    }

    /// Sets the simulation time [s].
    pub fn set_time(&mut self, t: f64) {
        self.time = t;
    }

    /// Current time [s].
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Steps taken.
    pub fn steps(&self) -> usize {
        self.steps
    }
    /// The mesh (reference connectivity and reference coordinates).
    pub fn mesh(&self) -> &Arc<Mesh> {
        &self.mesh
    }
    /// Node positions at the current time [m].
    pub fn coordinates(&self) -> &[[f64; 2]] {
        &self.x_n
    }
    /// The state `(v_x, v_y, p)` per node at the current time.
    pub fn state(&self) -> &[f64] {
        &self.y_n
    }
    /// The options.
    pub fn options(&self) -> &FlowOptions {
        &self.opts
    }
    /// The state equation in use.
    pub fn state_equation(&self) -> &StateEquation {
        &self.state_eq
    }
    /// The time integrator's parameters.
    pub fn integrator(&self) -> &GeneralizedAlpha {
        &self.ga
    }
    /// True while the Jacobian is factored on two subdomains
    /// ([`FlowOptions::split_factorization`]; false for small systems, one thread, or
    /// after a split factorization met a singular block and fell back).
    pub fn factorization_is_split(&self) -> bool {
        self.lu.is_split()
    }

    /// The factorization of the reused factors in use
    /// ([`FlowOptions::factorization`]; `General` after an envelope LU broke down,
    /// and always in the `Direct` mode).
    pub fn factorization(&self) -> Factorization {
        self.lu.factorization()
    }

    /// The report of the last step.
    pub fn last_report(&self) -> &StepReport {
        &self.last_report
    }
    /// Number of unknowns.
    pub fn n_dofs(&self) -> usize {
        self.y.len()
    }
    /// Mesh velocity of the last step [m/s] per node.
    pub fn mesh_velocity(&self) -> &[[f64; 2]] {
        &self.w
    }

    /// Changes the time step (the Jacobian is refactored at the next step).
    pub fn set_dt(&mut self, dt: f64) -> Result<()> {
        crate::error::positive("dt", dt)?;
        self.opts.dt = dt;
        self.factorized = false;
        Ok(())
    }

    /// The prescribed values at t_{n+1} for the constrained dofs.
    fn update_dirichlet_values(&mut self, t1: f64) {
        let val = &mut self.dir_scratch;
        for (k, nodes) in &self.strong_nodes {
            for &n in nodes {
                let x = self.x_next[n];
                match &self.bcs[*k] {
                    BoundaryCondition::Velocity { velocity, .. } => {
                        let v = velocity(x, t1);
                        val[3 * n] = v[0];
                        val[3 * n + 1] = v[1];
                    }
                    BoundaryCondition::NoSlip { .. } => {
                        val[3 * n] = 0.0;
                        val[3 * n + 1] = 0.0;
                    }
                    BoundaryCondition::MovingWall { .. } => {
                        val[3 * n] = self.w[n][0];
                        val[3 * n + 1] = self.w[n][1];
                    }
                    BoundaryCondition::PressureDirichlet { pressure, .. } => {
                        val[3 * n + 2] = pressure(x, t1);
                    }
                    BoundaryCondition::VelocityComponent {
                        component, value, ..
                    } => {
                        val[3 * n + *component] = value(x, t1);
                    }
                    _ => {}
                }
            }
        }
        if let Some((n, p)) = self.opts.pressure_reference {
            val[3 * n + 2] = p;
        }
        for &n in &self.closed_nodes {
            val[3 * n] = 0.0;
            val[3 * n + 1] = 0.0;
        }
        for &n in &self.frozen_pressure {
            val[3 * n + 2] = self.y_n[3 * n + 2];
        }
        for (k, &d) in self.dirichlet.dofs().iter().enumerate() {
            self.dir_values[k] = val[d];
        }
    }

    /// Sets or removes the pressure reference `(node, value [Pa])` (see
    /// [`FlowOptions::pressure_reference`]), from the next step or solve on.
    pub fn set_pressure_reference(&mut self, reference: Option<(usize, f64)>) -> Result<()> {
        let n = self.mesh.n_nodes();
        if let Some((node, value)) = reference {
            if node >= n || !value.is_finite() {
                return Err(FlowError::InvalidParameter {
                    field: "pressure_reference",
                    value: format!("node {node}, value {value}"),
                    allowed: format!("a node index < {n} and a finite pressure [Pa]"),
                });
            }
        }
        if reference != self.opts.pressure_reference {
            self.opts.pressure_reference = reference;
            self.rebuild_dirichlet()?;
        }
        Ok(())
    }

    /// The round-off floor of the residual from the Jacobian just assembled into
    /// `self.jac` (before the strong conditions) at the iterate `self.y`.
    fn update_floor(&mut self) {
        let dirichlet = &self.dirichlet;
        let skip = |i: usize| dirichlet.is_constrained(i);
        self.residual_floor = voxrs_fem::newton::round_off_floor(
            self.assembler.pattern(),
            &self.jac,
            &self.y,
            Some(&skip),
            self.opts.round_off_factor,
            &mut self.floor_work,
        );
    }

    /// The ideal-gas data when the stagnation-temperature model is on.
    pub fn ideal_gas(&self) -> Option<IdealGas> {
        (self.opts.thermal == ThermalModel::StagnationTemperature)
            .then(|| IdealGas::of(&self.opts.air))
    }

    /// Whether the residual takes the pressure at t_{n+1}.
    fn pressure_at_end(&self) -> bool {
        self.opts.pressure_at_step_end
    }

    /// Rates and intermediate states from the current iterate `y`.
    fn update_levels(&mut self) {
        let g = self.step_ga.gamma;
        let dt = self.opts.dt;
        let (am, af) = (self.step_ga.alpha_m, self.step_ga.alpha_f);
        for i in 0..self.y.len() {
            self.yd[i] = (self.y[i] - self.y_n[i]) / (g * dt) - (1.0 - g) / g * self.yd_n[i];
            self.yd_am[i] = self.yd_n[i] + am * (self.yd[i] - self.yd_n[i]);
            self.y_af[i] = self.y_n[i] + af * (self.y[i] - self.y_n[i]);
        }
        if self.pressure_at_end() {
            for i in (2..self.y.len()).step_by(3) {
                self.y_af[i] = self.y[i];
            }
        }
    }

    /// Assembles the residual (without natural boundary terms if `interior_only`) and,
    /// if `with_jacobian`, the Jacobian into `self.jac`.
    fn assemble(&mut self, with_jacobian: bool, interior_only: bool, t_af: f64) -> Result<()> {
        self.assemble_parts(with_jacobian, true, interior_only, t_af)
    }

    /// As [`Self::assemble`]; `with_residual = false` assembles the Jacobian only.
    fn assemble_parts(
        &mut self,
        with_jacobian: bool,
        with_residual: bool,
        interior_only: bool,
        t_af: f64,
    ) -> Result<()> {
        let steady = self.steady;
        let mut params = KernelParams {
            rho0: self.state_eq.rho0,
            bulk_modulus: self.state_eq.bulk_modulus_pa,
            mu: self.opts.air.viscosity_pa_s,
            dt: if self.opts.stabilization_dt > 0.0 {
                self.opts.stabilization_dt
            } else {
                self.opts.dt
            },
            c_rate: self.step_ga.rate_coefficient(self.opts.dt),
            c_state: self.step_ga.alpha_f,
            c_state_p: if self.pressure_at_end() {
                1.0
            } else {
                self.step_ga.alpha_f
            },
            supg_pspg: self.opts.supg_pspg,
            lsic: self.opts.lsic,
            ideal_gas: self.ideal_gas(),
            pspg: 1.0,
            linearized: self.opts.linearization == Linearization::Extrapolated,
        };
        if steady {
            // No time terms; tau without its transient limit ((2/dt)^2 = 0).
            params.dt = f64::INFINITY;
            params.c_rate = 0.0;
            params.c_state = 1.0;
            params.c_state_p = 1.0;
            params.linearized = false;
        }
        // Steady solve: the derivative of the residual with respect to the
        // stabilization velocity (= the iterate's velocity) by central differences of
        // step `fd_step` in each nodal component.
        let fd = steady && self.steady_consistent && with_jacobian;
        let fd_step = if fd {
            let vmax = self
                .y_af
                .chunks_exact(3)
                .fold(0.0f64, |m, y| m.max(y[0].hypot(y[1])));
            1e-6 * if vmax > 0.0 { vmax } else { 1.0 }
        } else {
            0.0
        };
        let closure_cells = &self.closure_cells;
        let cell_drag = &self.cell_drag;
        let mesh = &self.mesh;
        let (x_af, w, y_af, yd_am, v_tau, p_tau) = (
            &self.x_af,
            &self.w,
            &self.y_af,
            &self.yd_am,
            &self.v_tau,
            &self.p_tau,
        );
        let source = self.source.clone();
        let jac = if with_jacobian {
            Some(self.jac.as_mut_slice())
        } else {
            None
        };
        let res = if with_residual {
            Some(self.res.as_mut_slice())
        } else {
            None
        };
        self.assembler
            .assemble(
                jac,
                res,
                || Scratch {
                    cv: CellValues::new(2),
                    cv_quadratic: cell_values_for(voxrs_fem::CellKind::Quad9),
                    coords: Vec::with_capacity(4),
                    state: Vec::with_capacity(12),
                    rate: Vec::with_capacity(12),
                    w: Vec::with_capacity(4),
                    vt: Vec::with_capacity(4),
                    pt: Vec::with_capacity(4),
                    src: Vec::new(),
                    r_plus: Vec::new(),
                    r_minus: Vec::new(),
                },
                |s, local| {
                    let e = local.element;
                    if closure_cells[e] {
                        // Cut out of the fluid by a closure.
                        return Ok(());
                    }
                    let nodes = mesh.cell(e);
                    s.coords.clear();
                    s.state.clear();
                    s.rate.clear();
                    s.w.clear();
                    s.vt.clear();
                    s.pt.clear();
                    for &n in nodes {
                        s.coords.push(x_af[n]);
                        s.state.extend_from_slice(&y_af[3 * n..3 * n + 3]);
                        s.rate.extend_from_slice(&yd_am[3 * n..3 * n + 3]);
                        s.w.push(w[n]);
                        s.vt.push(v_tau[n]);
                        if params.linearized {
                            s.pt.push(p_tau[n]);
                        }
                    }
                    let kind = mesh.cell_kind(e);
                    let cv = if kind.is_quadratic() {
                        &mut s.cv_quadratic
                    } else {
                        &mut s.cv
                    };
                    cv.reinit(kind, &s.coords).map_err(|err| {
                        FemError::InvalidMesh(format!("cell {e} at t_(n+alpha_f): {err}"))
                    })?;
                    let sources = if let Some(f) = &source {
                        s.src.clear();
                        for q in 0..cv.n_points() {
                            s.src.push(f(cv.point(q), t_af));
                        }
                        Some(s.src.as_slice())
                    } else {
                        None
                    };
                    let input = CellInput {
                        coords: &s.coords,
                        state: &s.state,
                        rate: &s.rate,
                        mesh_velocity: &s.w,
                        tau_velocity: &s.vt,
                        tau_pressure: &s.pt,
                        sources,
                        drag: cell_drag.get(e).copied().unwrap_or(0.0),
                    };
                    let jac = if with_jacobian {
                        Some(&mut *local.matrix)
                    } else {
                        None
                    };
                    cell_residual(cv, &params, &input, local.vector, jac);
                    if fd {
                        let nd = 3 * nodes.len();
                        s.r_plus.resize(nd, 0.0);
                        s.r_minus.resize(nd, 0.0);
                        let mut vt = s.vt.clone();
                        for b in 0..nodes.len() {
                            for j in 0..2 {
                                let v0 = vt[b][j];
                                for (sign, out) in [(1.0, &mut s.r_plus), (-1.0, &mut s.r_minus)] {
                                    vt[b][j] = v0 + sign * fd_step;
                                    out.iter_mut().for_each(|v| *v = 0.0);
                                    let inp = CellInput {
                                        tau_velocity: &vt,
                                        ..input
                                    };
                                    cell_residual(cv, &params, &inp, out, None);
                                }
                                vt[b][j] = v0;
                                let col = 3 * b + j;
                                for r in 0..nd {
                                    local.matrix[r * nd + col] +=
                                        (s.r_plus[r] - s.r_minus[r]) / (2.0 * fd_step);
                                }
                            }
                        }
                    }
                    Ok(())
                },
            )
            .map_err(fem)?;
        if with_residual && !interior_only {
            self.add_natural(t_af)?;
        }
        Ok(())
    }

    /// Subtracts the natural boundary loads `<q_v, t>` at t_{n+alpha_f}.
    fn add_natural(&mut self, t_af: f64) -> Result<()> {
        let mut xy = Vec::with_capacity(3);
        for (k, edges) in &self.natural_edges {
            let bc = &self.bcs[*k];
            for e in edges {
                xy.clear();
                xy.extend(e.iter().map(|&n| self.x_af[n]));
                let ev = self.edge_values.reinit(&xy).map_err(fem)?;
                for q in 0..ev.n_points() {
                    let x = ev.point(q);
                    let nrm = ev.normal(q);
                    let t = match bc {
                        BoundaryCondition::Pressure { pressure, .. } => {
                            let p = pressure(x, t_af);
                            [-p * nrm[0], -p * nrm[1]]
                        }
                        BoundaryCondition::Traction { traction, .. } => traction(x, t_af),
                        _ => [0.0; 2],
                    };
                    let nb = ev.basis(q);
                    for (&node, &na) in e.iter().zip(nb) {
                        for (i, ti) in t.iter().enumerate() {
                            self.res[3 * node + i] -= na * ti * ev.jxw(q);
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// Advances one time step of `dt`. On failure the state is left at the start of
    /// the step.
    ///
    /// If the Newton iteration of the step fails (no convergence, or a residual that
    /// is not finite), the interval is taken as two half steps, each halved again if it
    /// fails, down to `dt / 2^max_step_cuts`, the mesh moving linearly from its
    /// positions at `t_n` to those at `t_{n+1}`. A step of generalized-alpha depends
    /// only on `(y_n, ẏ_n)`, so sub-steps of any length join the run without
    /// restarting the scheme; they are second order like the others. (Measured on the
    /// [i:] airway from rest: the glottal jet at a cell Courant number near 140 makes
    /// isolated steps whose Newton iteration from the previous state does not
    /// converge; halving them once or twice lets the run go on.)
    pub fn step(&mut self) -> Result<StepReport> {
        let t_start = Instant::now();
        let first_error = match self.step_single() {
            Ok(rep) => return Ok(rep),
            Err(e) if self.opts.max_step_cuts > 0 && is_step_failure(&e) => e,
            Err(e) => return Err(e),
        };
        // The rare path: snapshot the start of the step (allocations are fine here).
        let dt = self.opts.dt;
        let t_end = self.time + dt;
        let x_end = self.x_next.clone();
        let saved = (
            self.y_n.clone(),
            self.yd_n.clone(),
            self.x_n.clone(),
            self.time,
            self.steps,
            self.start_pending,
        );
        let mut total = StepReport::default();
        let out = self.advance_by_halves(t_end, &x_end, 1, &mut total);
        self.opts.dt = dt;
        self.x_next.copy_from_slice(&x_end);
        match out {
            Ok(()) => {
                self.time = t_end;
                self.steps = saved.4 + 1;
                total.total_s = t_start.elapsed().as_secs_f64();
                self.last_report = total.clone();
                Ok(total)
            }
            Err(e) => {
                let (y_n, yd_n, x_n, time, steps, start_pending) = saved;
                self.y_n = y_n;
                self.yd_n = yd_n;
                self.x_n = x_n;
                self.y.copy_from_slice(&self.y_n);
                self.time = time;
                self.steps = steps;
                self.start_pending = start_pending;
                self.factorized = false;
                if !is_step_failure(&e) {
                    // Not a convergence failure (an interrupt, a bad mesh): as it is.
                    return Err(e);
                }
                let history = match &first_error {
                    FlowError::Fem(FemError::NewtonDiverged { history, .. }) => history.clone(),
                    _ => Vec::new(),
                };
                Err(FlowError::Fem(FemError::NewtonDiverged {
                    reason: format!(
                        "flow step from t = {time:.6e} s to {t_end:.6e} s failed, also when cut \
                         into sub-steps down to dt/{} ({e}); the state is left at the start \
                         of the step. Try a smaller dt, a smaller rho_inf (more numerical \
                         dissipation) or linear_solver = \"direct\"",
                        1usize << self.opts.max_step_cuts
                    ),
                    history,
                }))
            }
        }
    }

    /// Advances from the current time to `t_end` (mesh to `x_end`) as two half steps,
    /// halving a failed one again while `depth < max_step_cuts`.
    fn advance_by_halves(
        &mut self,
        t_end: f64,
        x_end: &[[f64; 2]],
        depth: usize,
        total: &mut StepReport,
    ) -> Result<()> {
        let t_mid = self.time + 0.5 * (t_end - self.time);
        let x_mid: Vec<[f64; 2]> = self
            .x_n
            .iter()
            .zip(x_end)
            .map(|(a, b)| [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])])
            .collect();
        for (t_target, x_target) in [(t_mid, x_mid.as_slice()), (t_end, x_end)] {
            self.opts.dt = t_target - self.time;
            self.x_next.copy_from_slice(x_target);
            match self.step_single() {
                Ok(r) => {
                    total.iterations += r.iterations;
                    total.factorizations += r.factorizations;
                    total.gmres_iterations += r.gmres_iterations;
                    total.backtracks += r.backtracks;
                    total.restarted_as_full_newton |= r.restarted_as_full_newton;
                    total.assembly_s += r.assembly_s;
                    total.factorization_s += r.factorization_s;
                    total.solve_s += r.solve_s;
                    total.residual_history = r.residual_history;
                    total.substeps += 1;
                }
                Err(e) if depth < self.opts.max_step_cuts && is_step_failure(&e) => {
                    self.advance_by_halves(t_target, x_target, depth + 1, total)?;
                }
                Err(e) => return Err(e),
            }
            // Land exactly on the target time (no drift from the halved steps).
            self.time = t_target;
        }
        Ok(())
    }

    /// One generalized-alpha step of `opts.dt` from the current state to the mesh
    /// position `x_next`.
    fn step_single(&mut self) -> Result<StepReport> {
        let t_start = Instant::now();
        if self.steady {
            // The levels of the steady solve are not those of a step.
            self.steady = false;
            self.factorized = false;
        }
        let dt = self.opts.dt;
        if dt != self.lu_dt {
            // The Jacobian's rate coefficient changed: stale factors would not do.
            self.factorized = false;
        }
        let euler_start = self.start_pending && self.opts.consistent_start && self.ga.rho_inf < 1.0;
        let new_ga = if euler_start {
            GeneralizedAlpha::backward_euler()
        } else {
            self.ga
        };
        if new_ga != self.step_ga {
            // Other coefficients in the Jacobian: stale factors would not do.
            self.factorized = false;
        }
        self.step_ga = new_ga;
        let af = self.step_ga.alpha_f;
        let t1 = self.time + dt;
        let t_af = self.time + af * dt;
        let extrapolate = match self.opts.stabilization_velocity {
            StabilizationVelocity::Extrapolated => af * dt,
            _ => 0.0,
        };
        // Linear extrapolation from the last two alpha levels: v~ = v1 + s (v1 - v2).
        let from_alpha_levels = (self.opts.stabilization_velocity
            == StabilizationVelocity::AlphaLevels
            && self.alpha_history_len == 2)
            .then(|| {
                let [t1, t2] = self.alpha_history_t;
                (t_af - t1) / (t1 - t2)
            });
        for i in 0..self.x_n.len() {
            for d in 0..2 {
                self.w[i][d] = (self.x_next[i][d] - self.x_n[i][d]) / dt;
                self.x_af[i][d] = self.x_n[i][d] + af * (self.x_next[i][d] - self.x_n[i][d]);
            }
            // Velocity of the stabilization parameters, from known data so that tau
            // stays constant during the Newton iterations (exact Jacobian); see
            // `StabilizationVelocity`.
            let (vt, pt) = match from_alpha_levels {
                Some(s) => {
                    let (v1, v2) = (self.alpha_history[0][i], self.alpha_history[1][i]);
                    (
                        [v1[0] + s * (v1[0] - v2[0]), v1[1] + s * (v1[1] - v2[1])],
                        v1[2] + s * (v1[2] - v2[2]),
                    )
                }
                None => (
                    [
                        self.y_n[3 * i] + extrapolate * self.yd_n[3 * i],
                        self.y_n[3 * i + 1] + extrapolate * self.yd_n[3 * i + 1],
                    ],
                    self.y_n[3 * i + 2] + extrapolate * self.yd_n[3 * i + 2],
                ),
            };
            self.v_tau[i] = vt;
            self.p_tau[i] = pt;
        }
        // Predictor, then the prescribed values; the rates follow from y.
        match self.opts.predictor {
            Predictor::ConstantState => self.y.copy_from_slice(&self.y_n),
            Predictor::ConstantRate => {
                for ((y, y0), r0) in self.y.iter_mut().zip(&self.y_n).zip(&self.yd_n) {
                    *y = y0 + dt * r0;
                }
            }
        }
        self.update_dirichlet_values(t1);
        for (k, &d) in self.dirichlet.dofs().iter().enumerate() {
            self.y[d] = self.dir_values[k];
        }
        self.y_start.copy_from_slice(&self.y);
        let krylov_mode = self.opts.effective_linear_solver() == LinearSolverMode::GmresStaleLu;
        // GMRES guess space: the increments of the last steps (constrained dofs zeroed:
        // the corrections vanish there).
        self.guess_len = 0;
        if krylov_mode && self.opts.gmres_guess_steps > 0 {
            for k in 0..self.increments.len().min(self.opts.gmres_guess_steps) {
                let u = push_guess(
                    &mut self.guess_basis,
                    &mut self.guess_len,
                    &self.increments[k],
                );
                self.dirichlet.zero_constrained(u);
            }
        }
        let mut rep = StepReport::default();
        let mut r0 = f64::NAN;
        let mut r_prev = f64::NAN;
        let mode = self.opts.effective_linear_solver();
        let reuse = mode != LinearSolverMode::Direct;
        let krylov = mode == LinearSolverMode::GmresStaleLu;
        let mut need_factor = !self.factorized || !reuse;
        // Set once a modified-Newton step has been restarted as full Newton.
        let mut full_newton = false;
        let mut converged = false;
        let mut halvings = 0;
        rep.substeps = 1;
        let linear_step = self.opts.linearization == Linearization::Extrapolated;
        for it in 0..=self.opts.max_iterations {
            // Ctrl-C from the caller: stop here; the state stays at the start of the
            // step (the next step starts from y_n again).
            voxrs_fem::interrupt::check().map_err(fem)?;
            let backtracking = mode != LinearSolverMode::ModifiedNewton || full_newton;
            self.update_levels();
            let ta = Instant::now();
            // GMRES mode: the Jacobian is assembled together with the residual (one pass)
            // while the iteration count of the last step says another iteration will be
            // needed (always at the first iteration); otherwise only once the residual
            // says so. (Reusing the first Jacobian for the whole step was measured: the
            // lagged Newton then needs a third iteration, no gain.)
            let joint = krylov && it < self.last_report.iterations.max(1);
            let with_jac = (need_factor && !krylov) || joint;
            self.assemble(with_jac, false, t_af)?;
            if with_jac {
                self.update_floor();
            }
            self.dirichlet.zero_constrained(&mut self.res);
            let mut r = voxrs_fem::sparse::norm2(&self.res);
            rep.assembly_s += ta.elapsed().as_secs_f64();
            rep.residual_history.push(r);
            if !r.is_finite() {
                break;
            }
            if it == 0 {
                r0 = r;
            }
            if r > DIVERGENCE_GROWTH * r0 {
                break;
            }
            if backtracking && it > 0 && r > r_prev && halvings < MAX_BACKTRACKS {
                // The full correction made the residual grow: take half of it back
                // (a backtracking line search on the residual norm) and look again.
                halvings += 1;
                rep.backtracks += 1;
                for (y, d) in self.y.iter_mut().zip(self.dy.iter_mut()) {
                    *d *= 0.5;
                    *y -= *d;
                }
                continue;
            }
            halvings = 0;
            if r <= self.opts.atol || (it > 0 && r <= self.opts.rtol * r0) {
                converged = true;
                break;
            }
            // At the round-off floor: no iteration can reduce the residual further.
            if r <= self.residual_floor {
                rep.stopped_at_floor = true;
                converged = true;
                break;
            }
            // Round-off floor: the residual no longer contracts after it has fallen by
            // STAGNATION_REDUCTION (a good predictor can leave `rtol r0` below what
            // round-off can reach).
            if it >= 2 && r > 0.5 * r_prev && r <= STAGNATION_REDUCTION * r0 {
                converged = true;
                break;
            }
            if it == self.opts.max_iterations {
                break;
            }
            if mode == LinearSolverMode::ModifiedNewton && it > 0 && !with_jac {
                if r > r_prev && !full_newton {
                    // A correction made the residual grow: restart the step from its
                    // predictor as full Newton (Jacobian factored at every iterate). Taking
                    // back only the last stale correction was not enough: measured on the
                    // incompressible jet of the [i:] airway started from rest, modified
                    // Newton diverged at step 22 (and, with that fix alone, at step 24),
                    // while full Newton from the predictor converges in 3-4 iterations.
                    self.y.copy_from_slice(&self.y_start);
                    self.update_levels();
                    let ta = Instant::now();
                    self.assemble(true, false, t_af)?;
                    self.update_floor();
                    self.dirichlet.zero_constrained(&mut self.res);
                    r = voxrs_fem::sparse::norm2(&self.res);
                    rep.assembly_s += ta.elapsed().as_secs_f64();
                    rep.residual_history.push(r);
                    rep.restarted_as_full_newton = true;
                    full_newton = true;
                    need_factor = true;
                } else if r > self.opts.reuse_max_ratio * r_prev {
                    // The stale factors contract too slowly: refactor now with a fresh
                    // Jacobian.
                    let ta = Instant::now();
                    self.assemble(true, false, t_af)?;
                    self.update_floor();
                    self.dirichlet.zero_constrained(&mut self.res);
                    rep.assembly_s += ta.elapsed().as_secs_f64();
                    need_factor = true;
                }
            }
            if krylov {
                // The current Jacobian (values only) with the strong conditions.
                let ta = Instant::now();
                if !joint {
                    self.assemble_parts(true, false, false, t_af)?;
                }
                self.update_floor();
                let pattern = self.assembler.pattern().clone();
                self.dirichlet.apply(&pattern, &mut self.jac, None, None);
                rep.assembly_s += ta.elapsed().as_secs_f64();
                let mut direct = need_factor;
                if !need_factor {
                    let ts = Instant::now();
                    let atol = 0.5 * self.opts.rtol * r0;
                    // A linear step is done by one solve to the Newton tolerance.
                    let forcing = if linear_step && self.opts.rtol > 0.0 {
                        (0.5 * self.opts.rtol).min(self.opts.gmres_rtol)
                    } else {
                        self.opts.gmres_rtol
                    };
                    self.gmres.set_tolerances(forcing, atol).map_err(fem)?;
                    for (b, r) in self.krylov_rhs.iter_mut().zip(&self.res) {
                        *b = -r;
                    }
                    self.dy.iter_mut().for_each(|d| *d = 0.0);
                    if self.guess_len > 0 {
                        let (jac, product) = (&self.jac, &mut self.product);
                        voxrs_fem::krylov::subspace_guess(
                            |x, y| {
                                product.apply(&pattern, jac, x, y);
                                Ok(())
                            },
                            &self.guess_basis[..self.guess_len],
                            &self.krylov_rhs,
                            &mut self.dy,
                            &mut self.guess_work,
                        )
                        .map_err(fem)?;
                    }
                    let (jac, lu, product) = (&self.jac, &mut self.lu, &mut self.product);
                    let out = self.gmres.solve(
                        |x, y| {
                            product.apply(&pattern, jac, x, y);
                            Ok(())
                        },
                        |v| lu.solve_in_place(v),
                        &self.krylov_rhs,
                        &mut self.dy,
                    );
                    rep.solve_s += ts.elapsed().as_secs_f64();
                    match out {
                        Ok(g) => {
                            rep.gmres_iterations += g.iterations;
                            // Slow: the factors are too stale; refactor with the current
                            // Jacobian for the next iterations and steps. (The limit is
                            // for a solve to `gmres_rtol`; a deeper solve of a linear
                            // step gets the same iterations per decade.)
                            let limit = self.opts.gmres_refactor_iterations as f64
                                * (forcing.ln() / self.opts.gmres_rtol.ln());
                            need_factor = g.iterations as f64 > limit;
                        }
                        Err(FemError::LinearSolver(_)) => {
                            rep.gmres_iterations += self.opts.gmres_max_iterations;
                            direct = true;
                        }
                        Err(e) => return Err(fem(e)),
                    }
                }
                if direct || need_factor {
                    let tf = Instant::now();
                    self.lu.factorize(&self.jac).map_err(fem)?;
                    self.lu_values.clone_from(&self.jac);
                    rep.factorization_s += tf.elapsed().as_secs_f64();
                    rep.factorizations += 1;
                    self.factorized = true;
                    self.lu_dt = dt;
                    need_factor = false;
                }
                let ts = Instant::now();
                if direct {
                    for (d, r) in self.dy.iter_mut().zip(&self.res) {
                        *d = -r;
                    }
                    self.lu.solve_in_place(&mut self.dy).map_err(fem)?;
                }
                self.dirichlet.zero_constrained(&mut self.dy);
                if self.opts.gmres_guess_steps > 0 {
                    // This correction joins the guess space of the step's next solve.
                    push_guess(&mut self.guess_basis, &mut self.guess_len, &self.dy);
                }
                rep.solve_s += ts.elapsed().as_secs_f64();
            } else {
                if need_factor {
                    let ta = Instant::now();
                    let pattern = self.assembler.pattern().clone();
                    self.dirichlet.apply(&pattern, &mut self.jac, None, None);
                    rep.assembly_s += ta.elapsed().as_secs_f64();
                    let tf = Instant::now();
                    self.lu.factorize(&self.jac).map_err(fem)?;
                    self.lu_values.clone_from(&self.jac);
                    rep.factorization_s += tf.elapsed().as_secs_f64();
                    rep.factorizations += 1;
                    self.factorized = true;
                    self.lu_dt = dt;
                    need_factor = !reuse || full_newton;
                }
                let ts = Instant::now();
                for (d, r) in self.dy.iter_mut().zip(&self.res) {
                    *d = -r;
                }
                self.lu.solve_in_place(&mut self.dy).map_err(fem)?;
                self.dirichlet.zero_constrained(&mut self.dy);
                rep.solve_s += ts.elapsed().as_secs_f64();
            }
            let ts = Instant::now();
            for (y, d) in self.y.iter_mut().zip(&self.dy) {
                *y += d;
            }
            rep.solve_s += ts.elapsed().as_secs_f64();
            rep.iterations += 1;
            r_prev = r;
            if self.increment_ratio() <= self.opts.xtol {
                // Converged on the increment: no final residual assembly needed.
                self.update_levels();
                converged = true;
                break;
            }
        }
        if !converged {
            self.y.copy_from_slice(&self.y_n);
            self.factorized = false;
            return Err(FlowError::Fem(FemError::NewtonDiverged {
                reason: format!(
                    "flow step at t = {t1:.6e} s: no convergence in {} iterations",
                    self.opts.max_iterations
                ),
                history: rep.residual_history,
            }));
        }
        rep.residual_floor = self.residual_floor;
        // Accept.
        if krylov_mode && self.opts.gmres_guess_steps > 0 {
            let mut inc = if self.increments.len() >= self.opts.gmres_guess_steps {
                self.increments.pop().unwrap_or_default()
            } else {
                Vec::new()
            };
            inc.clear();
            inc.extend(self.y.iter().zip(&self.y_n).map(|(a, b)| a - b));
            self.increments.insert(0, inc);
        }
        if self.opts.stabilization_velocity == StabilizationVelocity::AlphaLevels {
            // The converged state at this step's alpha level joins the history.
            self.alpha_history.swap(0, 1);
            for (v, y) in self.alpha_history[0]
                .iter_mut()
                .zip(self.y_af.chunks_exact(3))
            {
                *v = [y[0], y[1], y[2]];
            }
            self.alpha_history_t = [t_af, self.alpha_history_t[0]];
            self.alpha_history_len = (self.alpha_history_len + 1).min(2);
        }
        self.y_n.copy_from_slice(&self.y);
        self.yd_n.copy_from_slice(&self.yd);
        self.x_n.copy_from_slice(&self.x_next);
        self.time = t1;
        self.steps += 1;
        self.start_pending = false;
        rep.total_s = t_start.elapsed().as_secs_f64();
        self.last_report = rep.clone();
        Ok(rep)
    }

    /// Largest increment of the last update relative to the largest unknown of its
    /// kind: `max(|dv|_inf / |v|_inf, |dp|_inf / |p|_inf)` (a kind that is zero
    /// everywhere with a zero increment counts as 0).
    fn increment_ratio(&self) -> f64 {
        let (mut dv, mut vmax, mut dp, mut pmax) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for n in 0..self.x_n.len() {
            for i in 0..2 {
                dv = dv.max(self.dy[3 * n + i].abs());
                vmax = vmax.max(self.y[3 * n + i].abs());
            }
            dp = dp.max(self.dy[3 * n + 2].abs());
            pmax = pmax.max(self.y[3 * n + 2].abs());
        }
        let ratio = |d: f64, m: f64| if d == 0.0 { 0.0 } else { d / m };
        ratio(dv, vmax).max(ratio(dp, pmax))
    }

    /// Solves the steady equations on the current mesh at the current time (boundary
    /// data at `t`, no mesh velocity) by Newton's method from the current state, and
    /// makes the solution the current state (rates zero; the next time step starts
    /// from it as from a state set by [`FlowSolver::set_state`]).
    ///
    /// The steady residual is the time-dependent one without the rate terms: the same
    /// Galerkin, SUPG, PSPG and LSIC terms with `tau_M = [(2|a|/h_UGN)^2 + (4 nu /
    /// h^2)^2]^(-1/2)` (no transient limit) and `tau_C`, both, like the SUPG weight,
    /// evaluated at the current iterate's velocity. With
    /// [`SteadyOptions::consistent_stabilization`] their derivative is in the Jacobian
    /// (central differences per cell), so Newton converges quadratically (to the
    /// accuracy of the differences). A correction that makes the residual grow is
    /// halved (up to `max_backtracks` times). The time-dependent steps are unchanged.
    /// On failure the state is left as it was. Node positions given by
    /// [`FlowSolver::set_next_coordinates`] and not yet stepped to are dropped (the
    /// solve is on the current mesh); set them again before the next step.
    pub fn solve_steady(&mut self, o: SteadyOptions) -> Result<SteadyReport> {
        let t_start = Instant::now();
        let bad = |field: &'static str, v: String, allowed: &str| FlowError::InvalidParameter {
            field,
            value: v,
            allowed: allowed.into(),
        };
        if o.max_iterations == 0 {
            return Err(bad("max_iterations", "0".into(), "must be >= 1"));
        }
        for (f, v) in [("rtol", o.rtol), ("atol", o.atol)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(f, format!("{v}"), "must be finite and >= 0"));
            }
        }
        let t = self.time;
        // The current mesh, at rest.
        self.x_next.copy_from_slice(&self.x_n);
        self.x_af.copy_from_slice(&self.x_n);
        self.w.iter_mut().for_each(|w| *w = [0.0; 2]);
        self.y.copy_from_slice(&self.y_n);
        self.update_dirichlet_values(t);
        for (k, &d) in self.dirichlet.dofs().iter().enumerate() {
            self.y[d] = self.dir_values[k];
        }
        self.yd_am.iter_mut().for_each(|v| *v = 0.0);
        self.yd.iter_mut().for_each(|v| *v = 0.0);
        self.steady = true;
        self.steady_consistent = o.consistent_stabilization;
        self.factorized = false;
        let mut rep = SteadyReport::default();
        let (mut r0, mut r_prev) = (f64::NAN, f64::NAN);
        let mut halvings = 0;
        let mut converged = false;
        let mut failure = String::new();
        for it in 0..=o.max_iterations + o.max_backtracks * o.max_iterations {
            voxrs_fem::interrupt::check().map_err(fem)?;
            self.y_af.copy_from_slice(&self.y);
            for (vt, y) in self.v_tau.iter_mut().zip(self.y.chunks_exact(3)) {
                *vt = [y[0], y[1]];
            }
            self.assemble(true, false, t)?;
            self.update_floor();
            self.dirichlet.zero_constrained(&mut self.res);
            let r = voxrs_fem::sparse::norm2(&self.res);
            if !r.is_finite() {
                failure = format!(
                    "the residual is not finite after {} iterations",
                    rep.iterations
                );
                break;
            }
            if it == 0 {
                r0 = r;
            }
            if it > 0 && r > r_prev {
                if halvings < o.max_backtracks {
                    halvings += 1;
                    rep.backtracks += 1;
                    for (y, d) in self.y.iter_mut().zip(self.dy.iter_mut()) {
                        *d *= 0.5;
                        *y -= *d;
                    }
                    continue;
                }
                failure = format!(
                    "iteration {}: the residual grew although the correction was halved {} times",
                    rep.iterations, o.max_backtracks
                );
                break;
            }
            halvings = 0;
            rep.residual_history.push(r);
            if r <= o.atol || (rep.iterations > 0 && r <= o.rtol * r0) {
                converged = true;
                break;
            }
            if r <= self.residual_floor {
                rep.stopped_at_floor = true;
                converged = true;
                break;
            }
            if rep.iterations == o.max_iterations {
                failure = format!("no convergence in {} iterations", o.max_iterations);
                break;
            }
            let pattern = self.assembler.pattern().clone();
            self.dirichlet.apply(&pattern, &mut self.jac, None, None);
            // Newton's corrections in double precision (the factors of the modified
            // Newton and GMRES modes may be single: too coarse for a full Newton step).
            let single = self.opts.effective_linear_solver() != LinearSolverMode::Direct
                && self.opts.factor_precision != FactorPrecision::Double;
            if single && self.steady_lu.is_none() {
                let key = self
                    .opts
                    .split_factorization
                    .then(|| principal_axis_key(self.mesh.nodes(), 3));
                self.steady_lu = Some(
                    AnyLu::new(pattern.clone(), FactorPrecision::Double, key.as_deref())
                        .map_err(fem)?,
                );
            }
            let lu = match (&mut self.steady_lu, single) {
                (Some(lu), true) => lu,
                _ => &mut self.lu,
            };
            if let Err(e) = lu.factorize(&self.jac) {
                failure = format!("iteration {}: {e}", rep.iterations);
                break;
            }
            for (d, r) in self.dy.iter_mut().zip(&self.res) {
                *d = -r;
            }
            lu.solve_in_place(&mut self.dy).map_err(fem)?;
            self.dirichlet.zero_constrained(&mut self.dy);
            for (y, d) in self.y.iter_mut().zip(&self.dy) {
                *y += d;
            }
            rep.iterations += 1;
            r_prev = r;
        }
        self.factorized = false;
        rep.residual_floor = self.residual_floor;
        rep.total_s = t_start.elapsed().as_secs_f64();
        if !converged {
            self.steady = false;
            self.y.copy_from_slice(&self.y_n);
            return Err(FlowError::Fem(FemError::NewtonDiverged {
                reason: format!(
                    "steady solve at t = {t:.6e} s: {failure}; try a start closer to the \
                     solution (time steps first), a lower Reynolds number to continue from, \
                     or more iterations"
                ),
                history: rep.residual_history,
            }));
        }
        self.y_n.copy_from_slice(&self.y);
        self.yd_n.iter_mut().for_each(|v| *v = 0.0);
        self.start_pending = true;
        self.alpha_history_len = 0;
        self.increments.clear();
        Ok(rep)
    }

    /// Consistent nodal forces [N/m] that the fluid exerts on the boundary `tag`
    /// (pressure and viscous, at t_{n+alpha_f} of the last step), as a vector with two
    /// entries per mesh node (zero off the tag): `F_a = -R_a`, the momentum residual
    /// (without the strong conditions) at the tag's nodes, i.e. the reaction of the
    /// imposed velocity. Meant for walls with imposed velocity (no-slip, moving walls:
    /// the fluid-structure interface); at free nodes `R_a = 0` at convergence. By the
    /// partition of unity their sum balances the rest of the discrete momentum
    /// equation exactly (checked against the pressure drop of Poiseuille flow).
    pub fn boundary_forces(&mut self, tag: &str) -> Result<Vec<f64>> {
        let nodes = self.mesh.tag_nodes(tag).map_err(fem)?;
        // Re-evaluate the interior residual at the converged levels of the last step.
        let saved = self.res.clone();
        let t_af = if self.steady {
            self.time
        } else {
            self.time - (1.0 - self.step_ga.alpha_f) * self.opts.dt
        };
        self.assemble(false, false, t_af)?;
        let mut f = vec![0.0; 2 * self.mesh.n_nodes()];
        for &n in &nodes {
            f[2 * n] = -self.res[3 * n];
            f[2 * n + 1] = -self.res[3 * n + 1];
        }
        self.res = saved;
        Ok(f)
    }
}
