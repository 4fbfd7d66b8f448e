//! `voxrs.FlowSimulation`: the flow solver of `voxrs-flow` on a `voxrs.Mesh`.
//!
//! Conversion only: options and boundary conditions from Python values, fields to
//! numpy arrays, errors to the voxrs exception hierarchy. Stepping releases the GIL.

use crate::convert::{check_shape, count_i64, f64_array, i64_array};
use crate::errors::{fem_err, InputError, MeshError};
use crate::interrupt::interruptible;
use crate::mesh::PyMesh;
use numpy::ndarray::Ix2;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::Arc;
use voxrs_fem::split_lu::Factorization;
use voxrs_flow::air::Air;
use voxrs_flow::bc::BoundaryCondition;
use voxrs_flow::error::FlowError;
use voxrs_flow::outputs;
use voxrs_flow::solver::{
    FlowOptions, FlowSolver, LinearSolverMode, Linearization, Predictor, StabilizationVelocity,
    StepReport,
};
use voxrs_flow::state::{FlowModel, ThermalModel};

/// Converts a flow error into the matching Python exception.
pub fn flow_err(e: FlowError) -> PyErr {
    match e {
        FlowError::Fem(f) => fem_err(f),
        FlowError::MeshQuality { .. } => MeshError::new_err(e.to_string()),
        other => InputError::new_err(other.to_string()),
    }
}

fn array2<'py>(
    py: Python<'py>,
    flat: Vec<f64>,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows = flat.len() / cols;
    PyArray1::from_vec(py, flat).reshape([rows, cols])
}

/// The smooth ramp `(1 - cos(pi t / T)) / 2` from 0 at t = 0 to 1 at t = T (1 after;
/// always 1 for T = 0).
fn ramp_factor(t: f64, ramp_s: f64) -> f64 {
    if ramp_s <= 0.0 || t >= ramp_s {
        1.0
    } else if t <= 0.0 {
        0.0
    } else {
        0.5 * (1.0 - (std::f64::consts::PI * t / ramp_s).cos())
    }
}

/// The spatial factor of a condition on `tag`: 1 ("uniform") or `4 s (1 - s)`
/// ("parabolic"), `s` the position along the tag's longer extent, 0 and 1 at its
/// ends (a Poiseuille inflow).
fn profile_factor(
    mesh: &voxrs_fem::Mesh,
    tag: &str,
    kind: &str,
) -> PyResult<Arc<dyn Fn([f64; 2]) -> f64 + Send + Sync>> {
    match kind {
        "uniform" => Ok(Arc::new(|_| 1.0)),
        "parabolic" => {
            let nodes = mesh.tag_nodes(tag).map_err(fem_err)?;
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for &n in &nodes {
                let x = mesh.node(n);
                for c in 0..2 {
                    lo[c] = lo[c].min(x[c]);
                    hi[c] = hi[c].max(x[c]);
                }
            }
            let axis = if hi[0] - lo[0] >= hi[1] - lo[1] { 0 } else { 1 };
            let (a, b) = (lo[axis], hi[axis]);
            if b <= a {
                return Err(InputError::new_err(format!(
                    "profile \"parabolic\" on tag `{tag}`: the tag has no extent"
                )));
            }
            Ok(Arc::new(move |x: [f64; 2]| {
                let s = ((x[axis] - a) / (b - a)).clamp(0.0, 1.0);
                4.0 * s * (1.0 - s)
            }))
        }
        other => Err(InputError::new_err(format!(
            "boundary condition profile `{other}`; allowed: \"uniform\", \"parabolic\""
        ))),
    }
}

/// A Python callable `f(x, y, t)` returning `n` numbers, as a function the solver can
/// call from any thread (it takes the GIL for the call). A call that raises or
/// returns the wrong thing prints the Python error and gives NaN, so that the step
/// fails with a non-finite residual instead of running on.
fn python_function(f: Py<PyAny>, n: usize) -> voxrs_flow::bc::VectorFn {
    Arc::new(move |x, t| {
        Python::attach(|py| {
            let out = f.bind(py).call1((x[0], x[1], t)).and_then(|r| {
                if n == 1 {
                    r.extract::<f64>().map(|v| [v, 0.0])
                } else {
                    r.extract::<(f64, f64)>().map(|v| [v.0, v.1])
                }
            });
            match out {
                Ok(v) => v,
                Err(e) => {
                    e.print(py);
                    [f64::NAN; 2]
                }
            }
        })
    })
}

/// Air (or liquid) properties from a dict of the `Air` field names (the rest default
/// to the paper's air at 36 degrees C).
pub(crate) fn parse_air(air: Option<&Bound<'_, PyDict>>) -> PyResult<Air> {
    let mut a = Air::default();
    if let Some(d) = air {
        for (k, v) in d.iter() {
            let key: String = k.extract()?;
            let val: f64 = v.extract()?;
            match key.as_str() {
                "sound_speed_m_s" => a.sound_speed_m_s = val,
                "viscosity_pa_s" => a.viscosity_pa_s = val,
                "density_kg_m3" => a.density_kg_m3 = val,
                "heat_capacity_ratio" => a.heat_capacity_ratio = val,
                "gas_constant_j_kg_k" => a.gas_constant_j_kg_k = val,
                "cp_j_kg_k" => a.cp_j_kg_k = val,
                "conductivity_w_m_k" => a.conductivity_w_m_k = val,
                "stagnation_temperature_k" => a.stagnation_temperature_k = val,
                "atmospheric_pressure_pa" => a.atmospheric_pressure_pa = val,
                other => {
                    return Err(InputError::new_err(format!(
                        "air property `{other}` is unknown; allowed: sound_speed_m_s, viscosity_pa_s, density_kg_m3, heat_capacity_ratio, gas_constant_j_kg_k, cp_j_kg_k, conductivity_w_m_k, stagnation_temperature_k, atmospheric_pressure_pa"
                    )))
                }
            }
        }
    }
    Ok(a)
}

/// A boundary condition from its dict: ``kind``, ``tag`` and, where needed, ``value``
/// (a number or pair, or a callable ``f(x, y, t)`` [m, s] returning one), ``profile``
/// ("uniform" or "parabolic": scales a constant value along the tag), ``ramp_s``
/// (a smooth start from 0 over this time [s]) and ``component``.
pub(crate) fn parse_condition(
    d: &Bound<'_, PyDict>,
    mesh: &voxrs_fem::Mesh,
) -> PyResult<BoundaryCondition> {
    let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
        d.get_item(k)?.ok_or_else(|| {
            InputError::new_err(format!("boundary condition {d}: missing key `{k}`"))
        })
    };
    let kind: String = get("kind")?.extract()?;
    let tag: String = get("tag")?.extract()?;
    let ramp_s: f64 = match d.get_item("ramp_s")? {
        Some(v) => crate::convert::real(&v)?,
        None => 0.0,
    };
    if !(ramp_s.is_finite() && ramp_s >= 0.0) {
        return Err(InputError::new_err(format!(
            "boundary condition on `{tag}`: ramp_s = {ramp_s} must be a time >= 0 [s]"
        )));
    }
    let profile_name: String = match d.get_item("profile")? {
        Some(v) => crate::convert::text(&v)?,
        None => "uniform".into(),
    };
    let profile = profile_factor(mesh, &tag, &profile_name)?;
    let tag_name = tag.clone();
    // A value of `n` components: constant (times profile and ramp) or a callable (times the ramp).
    let value = |n: usize| -> PyResult<voxrs_flow::bc::VectorFn> {
        let v = get("value")?;
        if v.is_callable() {
            if profile_name != "uniform" {
                return Err(InputError::new_err(format!(
                    "boundary condition on `{tag_name}`: a callable value takes no profile (put it in the function)"
                )));
            }
            let f = python_function(v.unbind(), n);
            return Ok(Arc::new(move |x, t| {
                let r = ramp_factor(t, ramp_s);
                let y = f(x, t);
                [r * y[0], r * y[1]]
            }));
        }
        let c: [f64; 2] = if n == 1 {
            [crate::convert::real(&v)?, 0.0]
        } else {
            let (a, b) = crate::convert::real_pair(&v)?;
            [a, b]
        };
        let profile = profile.clone();
        Ok(Arc::new(move |x, t| {
            let s = profile(x) * ramp_factor(t, ramp_s);
            [s * c[0], s * c[1]]
        }))
    };
    Ok(match kind.as_str() {
        "pressure" => {
            let f = value(1)?;
            BoundaryCondition::Pressure {
                tag,
                pressure: Arc::new(move |x, t| f(x, t)[0]),
            }
        }
        "traction" => BoundaryCondition::Traction {
            tag,
            traction: value(2)?,
        },
        "velocity" => BoundaryCondition::Velocity {
            tag,
            velocity: value(2)?,
        },
        "no_slip" => BoundaryCondition::no_slip(&tag),
        "moving_wall" => BoundaryCondition::MovingWall { tag },
        "slip" => {
            let c: usize = get("component")?.extract()?;
            BoundaryCondition::slip(&tag, c)
        }
        "pressure_dirichlet" => {
            let f = value(1)?;
            BoundaryCondition::PressureDirichlet {
                tag,
                pressure: Arc::new(move |x, t| f(x, t)[0]),
            }
        }
        other => {
            return Err(InputError::new_err(format!(
                "boundary condition kind `{other}`; allowed: pressure, traction, velocity, no_slip, moving_wall, slip, pressure_dirichlet"
            )))
        }
    })
}

fn report_dict<'py>(py: Python<'py>, r: &StepReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("iterations", r.iterations)?;
    d.set_item("factorizations", r.factorizations)?;
    d.set_item("gmres_iterations", r.gmres_iterations)?;
    d.set_item("restarted_as_full_newton", r.restarted_as_full_newton)?;
    d.set_item("backtracks", r.backtracks)?;
    d.set_item("substeps", r.substeps)?;
    d.set_item("residual_history", r.residual_history.clone())?;
    d.set_item("assembly_s", r.assembly_s)?;
    d.set_item("factorization_s", r.factorization_s)?;
    d.set_item("solve_s", r.solve_s)?;
    d.set_item("total_s", r.total_s)?;
    d.set_item("residual_floor", r.residual_floor)?;
    d.set_item("stopped_at_floor", r.stopped_at_floor)?;
    Ok(d)
}

/// The pressure reference from ``fix_pressure``: ``(node, value)`` or ``((x, y),
/// value)`` (the node nearest to the point), or None.
fn parse_fix_pressure(
    v: Option<&Bound<'_, PyAny>>,
    mesh: &voxrs_fem::Mesh,
) -> PyResult<Option<(usize, f64)>> {
    let Some(v) = v.filter(|v| !v.is_none()) else {
        return Ok(None);
    };
    let usage = "fix_pressure: allowed: (node, value) or ((x, y), value) [Pa], or None";
    let (at, value): (Bound<'_, PyAny>, Bound<'_, PyAny>) = v
        .extract()
        .map_err(|_| InputError::new_err(format!("fix_pressure: got {v}; {usage}")))?;
    let value = crate::convert::real(&value)?;
    if !value.is_finite() {
        return Err(InputError::new_err(format!(
            "fix_pressure: value {value}; {usage} (finite)"
        )));
    }
    let node = if let Ok(n) = at.extract::<i64>() {
        usize::try_from(n)
            .ok()
            .filter(|&n| n < mesh.n_nodes())
            .ok_or_else(|| {
                InputError::new_err(format!(
                    "fix_pressure: node {n}; allowed: 0 to {}",
                    mesh.n_nodes() - 1
                ))
            })?
    } else if let Ok((x, y)) = at.extract::<(f64, f64)>() {
        let d2 = |p: [f64; 2]| (p[0] - x).powi(2) + (p[1] - y).powi(2);
        (0..mesh.n_nodes())
            .min_by(|&a, &b| d2(mesh.node(a)).total_cmp(&d2(mesh.node(b))))
            .unwrap_or(0)
    } else {
        return Err(InputError::new_err(format!(
            "fix_pressure: node or point {at}; {usage}"
        )));
    };
    Ok(Some((node, value)))
}

/// A flow-only simulation (ALE Navier–Stokes, compressible or incompressible air).
///
/// ``conditions`` is a list of dicts with ``kind`` (pressure, traction, velocity,
/// no_slip, moving_wall, slip, pressure_dirichlet), ``tag`` and, where needed,
/// ``value`` (Pa, or a pair in m/s or Pa) or ``component`` (0 = x, 1 = y).
///
/// ``linear_solver`` is ``"direct"``, ``"modified_newton"`` or ``"gmres_stale_lu"``;
/// left out it follows ``reuse_factorization`` (default on: GMRES preconditioned by
/// stale LU factors for both air models, the faster on the phonating airway by
/// ``benchmarks/bench_airway_motion.py``; off: direct). ``factor_precision``
/// (``"single"`` by default, or ``"double"``) is the precision of the reused LU
/// factors of those two modes; the residual is always evaluated in double precision
/// and ``"direct"`` always factors in double precision. ``gmres_guess_steps`` (GMRES
/// mode): each linear solve starts from the least-squares combination of the last
/// that many step increments (0: from zero). ``split_factorization`` (default on):
/// on meshes of at least 20 000 unknowns and with two or more threads, the Jacobian
/// is factored on two halves of the mesh and their interface, both halves side by
/// side (the same solutions; ``factorization_is_split`` says whether it is in use).
/// ``factorization``: ``"auto"`` (default: ``"envelope"`` where the matrix's
/// envelope is narrow, an RMS bandwidth of at most 90 unknowns, else ``"general"``),
/// ``"general"`` (faer's sparse LU with partial pivoting) or ``"envelope"`` (reverse
/// Cuthill–McKee order, no pivoting: far cheaper on long, thin meshes such as an
/// airway; a breakdown falls back to ``"general"``) for the reused factors of those
/// two modes; ``"direct"`` always uses the general LU.
///
/// ``rho_inf`` (default 0.8) is the spectral radius of generalized-alpha at infinite
/// step: 1 is the undamped midpoint rule, whose end-of-step pressure saw-tooths and
/// which failed on the [i:] airway at 4.5 ms; 0.8 damps the 2-step mode by 0.8 per
/// step and a 2 kHz formant by 0.3% per cycle (docs/flow.md). ``max_step_cuts``: a step
/// whose Newton iteration fails is retried as halved sub-steps, down to
/// ``dt / 2**max_step_cuts`` (0: fail at once; the report's ``substeps`` counts them).
/// ``stabilization_velocity``, the velocity in tau and the SUPG weight:
/// ``"alpha_levels"`` (default: extrapolated from the alpha levels of the last two
/// steps), ``"start_of_step"`` (``v_n``) or ``"extrapolated"`` (``v_n + alpha_f dt
/// dv/dt_n``, which kept a 2-step saw-tooth alive in the glottal jet). ``linearization``:
/// ``"newton"`` (default, fully implicit) or ``"extrapolated"`` (linearly implicit: the
/// advective velocity and the density's pressure from the same known extrapolation, one
/// linear solve per step).
///
/// ``atol`` is the absolute Newton tolerance on the residual norm (default 1e-14);
/// flows with very small loads (a Poiseuille channel at dp = 0.01 Pa has residuals of
/// order 1e-5 N/m) need ``atol=0`` to converge to round-off. Whatever the
/// tolerances, Newton stops when the residual reaches its round-off floor,
/// ``round_off_factor * eps * || |J| |y| ||`` (default factor 10; 0: off; the report
/// has ``residual_floor`` and ``stopped_at_floor``).
///
/// ``fix_pressure``: ``(node, value)`` or ``((x, y), value)`` (the nearest node) fixes
/// the pressure [Pa] there: for enclosed flows (velocity given on the whole boundary),
/// whose pressure is otherwise defined only up to a constant.
///
/// ``solve_steady()`` solves the steady equations by Newton's method (see there).
///
/// ``supg_pspg`` and ``lsic`` scale the stabilization terms (default 1; for studies
/// only: equal-order elements need PSPG, and the verified numbers are at 1).
#[pyclass(name = "FlowSimulation", module = "voxrs._core")]
pub struct PyFlowSimulation {
    inner: FlowSolver,
}

#[pymethods]
impl PyFlowSimulation {
    #[new]
    #[pyo3(signature = (mesh, conditions, model="compressible".to_string(), dt=1e-4, rho_inf=0.8, air=None, reuse_factorization=true, max_iterations=20, rtol=1e-9, thermal="barotropic".to_string(), xtol=1e-12, predictor="constant_state".to_string(), linear_solver=None, gmres_rtol=1e-5, gmres_refactor_iterations=10, factor_precision="single".to_string(), atol=1e-14, gmres_guess_steps=2, split_factorization=true, factorization="auto".to_string(), max_step_cuts=4, stabilization_velocity="alpha_levels".to_string(), linearization="newton".to_string(), fix_pressure=None, round_off_factor=voxrs_fem::newton::ROUND_OFF_FACTOR, supg_pspg=1.0, lsic=1.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        mesh: &PyMesh,
        conditions: &Bound<'_, PyList>,
        #[pyo3(from_py_with = crate::convert::text)] model: String,
        #[pyo3(from_py_with = crate::convert::real)] dt: f64,
        #[pyo3(from_py_with = crate::convert::real)] rho_inf: f64,
        air: Option<&Bound<'_, PyDict>>,
        #[pyo3(from_py_with = crate::convert::flag)] reuse_factorization: bool,
        #[pyo3(from_py_with = crate::convert::non_negative)] max_iterations: usize,
        #[pyo3(from_py_with = crate::convert::real)] rtol: f64,
        #[pyo3(from_py_with = crate::convert::text)] thermal: String,
        #[pyo3(from_py_with = crate::convert::real)] xtol: f64,
        #[pyo3(from_py_with = crate::convert::text)] predictor: String,
        #[pyo3(from_py_with = crate::convert::text_or_none)] linear_solver: Option<String>,
        #[pyo3(from_py_with = crate::convert::real)] gmres_rtol: f64,
        #[pyo3(from_py_with = crate::convert::non_negative)] gmres_refactor_iterations: usize,
        #[pyo3(from_py_with = crate::convert::text)] factor_precision: String,
        #[pyo3(from_py_with = crate::convert::real)] atol: f64,
        #[pyo3(from_py_with = crate::convert::non_negative)] gmres_guess_steps: usize,
        #[pyo3(from_py_with = crate::convert::flag)] split_factorization: bool,
        factorization: String,
        #[pyo3(from_py_with = crate::convert::non_negative)] max_step_cuts: usize,
        #[pyo3(from_py_with = crate::convert::text)] stabilization_velocity: String,
        #[pyo3(from_py_with = crate::convert::text)] linearization: String,
        fix_pressure: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::real)] round_off_factor: f64,
        #[pyo3(from_py_with = crate::convert::real)] supg_pspg: f64,
        #[pyo3(from_py_with = crate::convert::real)] lsic: f64,
    ) -> PyResult<Self> {
        let pressure_reference = parse_fix_pressure(fix_pressure, &mesh.inner)?;
        let linearization = Linearization::parse(&linearization).map_err(flow_err)?;
        let stabilization_velocity =
            StabilizationVelocity::parse(&stabilization_velocity).map_err(flow_err)?;
        let factor_precision =
            voxrs_flow::solver::parse_factor_precision(&factor_precision).map_err(flow_err)?;
        let predictor = Predictor::parse(&predictor).map_err(flow_err)?;
        let model = FlowModel::parse(&model).map_err(flow_err)?;
        let thermal = ThermalModel::parse(&thermal).map_err(flow_err)?;
        // `linear_solver` (when given) overrides `reuse_factorization`. Otherwise, with
        // reuse, GMRES with stale LU factors for both air models, the faster mode on
        // the phonating airway (benchmarks/bench_airway_motion.py, prescribed fold
        // motion with closure): incompressible 264 ms a step against 759 ms for
        // modified Newton (6.2 Newton iterations and 1.7 LU a step, the closure's
        // changing constrained set refactoring each time); compressible 198 / 333 ms
        // against 243 / 437 ms on the channel. (Modified Newton remained faster on
        // the channel without closure for incompressible air: 88 against 122 ms.)
        let linear_solver = match linear_solver {
            Some(name) => LinearSolverMode::parse(&name).map_err(flow_err)?,
            None if !reuse_factorization => LinearSolverMode::Direct,
            None => LinearSolverMode::GmresStaleLu,
        };
        let a = parse_air(air)?;
        let opts = FlowOptions {
            model,
            thermal,
            air: a,
            dt,
            rho_inf,
            reuse_factorization: false,
            linear_solver,
            gmres_rtol,
            gmres_refactor_iterations,
            factor_precision,
            gmres_guess_steps,
            split_factorization,
            factorization: Factorization::parse(&factorization).map_err(fem_err)?,
            max_iterations,
            rtol,
            atol,
            xtol,
            predictor,
            max_step_cuts,
            stabilization_velocity,
            linearization,
            pressure_reference,
            round_off_factor,
            supg_pspg,
            lsic,
            ..Default::default()
        };
        let mut bcs = Vec::new();
        for item in conditions.iter() {
            let d = item.cast::<PyDict>().map_err(|_| {
                InputError::new_err("each boundary condition must be a dict with `kind` and `tag`")
            })?;
            bcs.push(parse_condition(d, &mesh.inner)?);
        }
        let m = mesh.inner.clone();
        let inner = interruptible(py, "building the flow solver", || {
            FlowSolver::new(m, opts, bcs).map_err(flow_err)
        })?;
        Ok(PyFlowSimulation { inner })
    }

    /// Advances ``n`` time steps (the GIL is released); returns the last step's report.
    #[pyo3(signature = (n=1))]
    fn step<'py>(&mut self, py: Python<'py>, n: i64) -> PyResult<Bound<'py, PyDict>> {
        let n = count_i64(n, "FlowSimulation.step: n", 1, 100_000_000)?;
        let inner = &mut self.inner;
        let rep = interruptible(py, "the flow steps", || {
            let mut last = StepReport::default();
            for _ in 0..n {
                voxrs_fem::interrupt::check().map_err(fem_err)?;
                last = inner.step().map_err(flow_err)?;
            }
            Ok(last)
        })?;
        report_dict(py, &rep)
    }

    /// Solves the steady equations on the current mesh at the current time by Newton's
    /// method from the current state (the GIL is released), and makes the solution
    /// the current state. The stabilization parameters and the SUPG weight are those of
    /// the iterate, with their derivative in the Jacobian
    /// (``consistent_stabilization``, default on: quadratic convergence); a correction
    /// that makes the residual grow is halved. Converged at ``rtol`` times the initial
    /// residual, ``atol``, or the round-off floor. Returns a dict: ``iterations``,
    /// ``residual_history``, ``backtracks``, ``residual_floor``,
    /// ``stopped_at_floor``, ``total_s``. Raises ``ConvergenceError`` (state
    /// unchanged) if it does not converge: start closer (a few time steps, or the
    /// solution at a lower Reynolds number).
    #[pyo3(signature = (max_iterations=30, rtol=1e-10, atol=0.0, consistent_stabilization=true, max_backtracks=8))]
    fn solve_steady<'py>(
        &mut self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::non_negative)] max_iterations: usize,
        #[pyo3(from_py_with = crate::convert::real)] rtol: f64,
        #[pyo3(from_py_with = crate::convert::real)] atol: f64,
        #[pyo3(from_py_with = crate::convert::flag)] consistent_stabilization: bool,
        #[pyo3(from_py_with = crate::convert::non_negative)] max_backtracks: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let o = voxrs_flow::solver::SteadyOptions {
            max_iterations,
            rtol,
            atol,
            consistent_stabilization,
            max_backtracks,
        };
        let inner = &mut self.inner;
        let r = interruptible(py, "the steady solve", || {
            inner.solve_steady(o).map_err(flow_err)
        })?;
        let d = PyDict::new(py);
        d.set_item("iterations", r.iterations)?;
        d.set_item("residual_history", r.residual_history)?;
        d.set_item("backtracks", r.backtracks)?;
        d.set_item("residual_floor", r.residual_floor)?;
        d.set_item("stopped_at_floor", r.stopped_at_floor)?;
        d.set_item("total_s", r.total_s)?;
        Ok(d)
    }

    /// Fixes the pressure [Pa] at a node from the next step or solve on:
    /// ``fix_pressure(node, value)`` or ``fix_pressure((x, y), value)`` (the nearest
    /// node); ``fix_pressure(None)`` removes it.
    #[pyo3(signature = (at, value=0.0))]
    fn fix_pressure(
        &mut self,
        py: Python<'_>,
        at: Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::real)] value: f64,
    ) -> PyResult<()> {
        let r = if at.is_none() {
            None
        } else {
            let t = pyo3::types::PyTuple::new(py, [at, value.into_pyobject(py)?.into_any()])?;
            parse_fix_pressure(Some(t.as_any()), self.inner.mesh())?
        };
        self.inner.set_pressure_reference(r).map_err(flow_err)
    }

    /// Report of the last step (iterations, factorizations, timings in s).
    fn last_report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        report_dict(py, self.inner.last_report())
    }

    /// Simulation time [s].
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }
    /// Number of steps taken.
    #[getter]
    fn steps(&self) -> usize {
        self.inner.steps()
    }
    /// Spectral radius of generalized-alpha at infinite step in use.
    #[getter]
    fn rho_inf(&self) -> f64 {
        self.inner.options().rho_inf
    }
    /// Time step [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.options().dt
    }
    /// The factorization of the reused factors in use: ``"general"`` or
    /// ``"envelope"`` (``"general"`` after an envelope LU broke down, and always for
    /// ``linear_solver="direct"``).
    #[getter]
    fn factorization(&self) -> &'static str {
        self.inner.factorization().name()
    }
    /// True while the Jacobian is factored on two subdomains (``split_factorization``).
    #[getter]
    fn factorization_is_split(&self) -> bool {
        self.inner.factorization_is_split()
    }
    /// Number of unknowns (3 per node).
    #[getter]
    fn n_dofs(&self) -> usize {
        self.inner.n_dofs()
    }
    /// Velocity [m/s], shape (n_nodes, 2).
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(
            py,
            outputs::velocity(&self.inner)
                .into_iter()
                .flatten()
                .collect(),
            2,
        )
    }
    /// Gauge pressure [Pa], shape (n_nodes,).
    #[getter]
    fn pressure<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, outputs::pressure(&self.inner))
    }
    /// Static temperature [K] (T0 - |v|^2/(2 Cp) with thermal="stagnation_temperature").
    #[getter]
    fn temperature<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, outputs::temperature(&self.inner))
    }
    /// Density [kg/m^3] from the state equation.
    #[getter]
    fn density<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, outputs::density(&self.inner))
    }
    /// Vorticity [1/s] (lumped L2 projection).
    #[getter]
    fn vorticity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(
            py,
            outputs::vorticity(&self.inner).map_err(flow_err)?,
        ))
    }
    /// Current node positions [m], shape (n_nodes, 2).
    #[getter]
    fn coordinates<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(
            py,
            self.inner.coordinates().iter().flatten().copied().collect(),
            2,
        )
    }
    /// ``(vx, vy, p)`` interpolated at the point ``(x, y)`` [m].
    fn probe(
        &self,
        #[pyo3(from_py_with = crate::convert::real)] x: f64,
        #[pyo3(from_py_with = crate::convert::real)] y: f64,
    ) -> PyResult<(f64, f64, f64)> {
        let v = outputs::probe(&self.inner, [x, y]).map_err(flow_err)?;
        Ok((v[0], v[1], v[2]))
    }
    /// Outward flow rate through the edges of ``tag`` [m^2/s per unit depth].
    fn flow_rate(&self, #[pyo3(from_py_with = crate::convert::text)] tag: String) -> PyResult<f64> {
        outputs::flow_rate_tag(&self.inner, &tag).map_err(flow_err)
    }
    /// Flow rate through the segment a -> b, positive to its right [m^2/s].
    #[pyo3(signature = (a, b, n_segments=64))]
    fn flow_rate_line(
        &self,
        #[pyo3(from_py_with = crate::convert::real_pair)] a: (f64, f64),
        #[pyo3(from_py_with = crate::convert::real_pair)] b: (f64, f64),
        #[pyo3(from_py_with = crate::convert::non_negative)] n_segments: usize,
    ) -> PyResult<f64> {
        outputs::flow_rate_line(&self.inner, [a.0, a.1], [b.0, b.1], n_segments).map_err(flow_err)
    }
    /// Consistent nodal forces [N/m] of the fluid on the wall ``tag``, shape (n_nodes, 2).
    fn boundary_forces<'py>(
        &mut self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::text)] tag: String,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let f = self.inner.boundary_forces(&tag).map_err(flow_err)?;
        array2(py, f, 2)
    }
    /// Brinkman drag coefficient per cell [Pa s/m^2] (the momentum equation gets
    /// ``-alpha (v - w)``: a porous medium moving with the mesh), from the next step
    /// on; an empty array removes it.
    fn set_cell_drag(
        &mut self,
        #[pyo3(from_py_with = crate::convert::reals)] drag: Vec<f64>,
    ) -> PyResult<()> {
        self.inner.set_cell_drag(&drag).map_err(flow_err)
    }
    /// Forces v = 0 on these nodes from the next step on (glottal closure).
    fn set_zero_velocity_nodes(&mut self, nodes: &Bound<'_, PyAny>) -> PyResult<()> {
        let what = "set_zero_velocity_nodes: nodes";
        let nodes = i64_array(nodes, what)?;
        check_shape(&nodes, what, "(k,)", 1, None)?;
        let v: Vec<usize> = nodes
            .as_array()
            .iter()
            .map(|&i| {
                usize::try_from(i).map_err(|_| {
                    InputError::new_err(format!(
                        "{what}: got node index {i}; allowed: indices >= 0"
                    ))
                })
            })
            .collect::<PyResult<_>>()?;
        self.inner.set_zero_velocity_nodes(&v).map_err(flow_err)
    }
    /// Node positions [m] at the end of the next step (mesh motion), shape (n_nodes, 2).
    fn set_next_coordinates(&mut self, coords: &Bound<'_, PyAny>) -> PyResult<()> {
        let what = "set_next_coordinates: coords";
        let coords = f64_array(coords, what)?;
        check_shape(&coords, what, "(n_nodes, 2)", 2, Some(&[2]))?;
        let a = coords
            .as_array()
            .into_dimensionality::<Ix2>()
            .map_err(|e| InputError::new_err(e.to_string()))?;
        let c: Vec<[f64; 2]> = a.rows().into_iter().map(|r| [r[0], r[1]]).collect();
        self.inner.set_next_coordinates(&c).map_err(flow_err)
    }
    /// Changes the value of the constant pressure condition on ``tag`` [Pa].
    fn set_pressure(
        &mut self,
        #[pyo3(from_py_with = crate::convert::text)] tag: String,
        #[pyo3(from_py_with = crate::convert::real)] value: f64,
    ) -> PyResult<()> {
        let k = self
            .inner
            .conditions()
            .iter()
            .position(|b| matches!(b, BoundaryCondition::Pressure { .. }) && b.tag() == tag)
            .ok_or_else(|| InputError::new_err(format!("no pressure condition on tag `{tag}`")))?;
        self.inner
            .set_condition(k, BoundaryCondition::pressure(&tag, value))
            .map_err(flow_err)
    }
}

/// Registers the flow classes.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyFlowSimulation>()?;
    Ok(())
}
