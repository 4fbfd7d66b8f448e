//! Binding of the coupled phonation simulation (`voxrs_coupling::Phonation`):
//! `voxrs._core.PhonationSimulation`, wrapped by `voxrs.Simulation` in Python.
//! Conversion only; the numerics are in `crates/coupling`.

use crate::convert::count_i64;
use crate::errors::{
    fem_err, CheckpointError, ConvergenceError, InputError, MeshError, SolverError,
};
use crate::flow::flow_err;
use crate::interrupt::interruptible;
use crate::phonation::{phon_err, PyCase};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use voxrs_coupling::{
    CheckpointInfo, CoupledReport, CouplingError, InterfacePredictor, Phonation, PhonationOptions,
    Scheme,
};
use voxrs_fem::FemError;
use voxrs_flow::error::FlowError;
use voxrs_flow::state::FlowModel;

fn is_interrupt(e: &CouplingError) -> bool {
    match e {
        CouplingError::StepFailed { source, .. } => is_interrupt(source),
        CouplingError::Fem(FemError::Interrupted) => true,
        CouplingError::Flow(FlowError::Fem(FemError::Interrupted)) => true,
        _ => false,
    }
}

/// Converts a coupling error into the matching Python exception.
pub fn coupling_err(e: CouplingError) -> PyErr {
    if is_interrupt(&e) {
        return pyo3::exceptions::PyKeyboardInterrupt::new_err(e.to_string());
    }
    match e {
        CouplingError::InvalidInput { .. } | CouplingError::Interface(_) => {
            InputError::new_err(e.to_string())
        }
        CouplingError::StepFailed { ref source, .. } => {
            let msg = e.to_string();
            match source.as_ref() {
                CouplingError::Flow(FlowError::MeshQuality { .. }) => MeshError::new_err(msg),
                CouplingError::Fem(FemError::LinearSolver(_))
                | CouplingError::Flow(FlowError::Fem(FemError::LinearSolver(_))) => {
                    SolverError::new_err(msg)
                }
                _ => ConvergenceError::new_err(msg),
            }
        }
        CouplingError::NotConverged { .. } => ConvergenceError::new_err(e.to_string()),
        CouplingError::Checkpoint { .. } => CheckpointError::new_err(e.to_string()),
        CouplingError::Fem(f) => fem_err(f),
        CouplingError::Flow(f) => flow_err(f),
        CouplingError::Phonation(p) => phon_err(p),
    }
}

fn report_dict<'py>(py: Python<'py>, r: &CoupledReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("subiterations", r.subiterations)?;
    d.set_item("interface_residual", r.interface_residual)?;
    d.set_item("flow_iterations", r.flow_iterations)?;
    d.set_item("flow_gmres_iterations", r.flow_gmres_iterations)?;
    d.set_item("flow_substeps", r.flow_substeps)?;
    d.set_item("solid_iterations", r.solid_iterations)?;
    d.set_item("solid_factorizations", r.solid_factorizations)?;
    d.set_item("closed_rows", r.closed_rows)?;
    d.set_item("zero_velocity_nodes", r.zero_velocity_nodes)?;
    d.set_item("interface_work_j_per_m", r.interface_work_j_per_m)?;
    d.set_item("fluid_s", r.times.fluid_s)?;
    d.set_item("structure_s", r.times.structure_s)?;
    d.set_item("mesh_motion_s", r.times.mesh_motion_s)?;
    d.set_item("transfer_s", r.times.transfer_s)?;
    d.set_item("closure_s", r.times.closure_s)?;
    d.set_item("total_s", r.times.total_s)?;
    Ok(d)
}

/// Runs `n` coupled steps of `step` without the GIL (Ctrl-C stops between and within
/// steps) and returns the last one's report.
fn step_n<'py>(
    py: Python<'py>,
    n: i64,
    what: &str,
    mut step: impl FnMut() -> Result<CoupledReport, CouplingError> + Send,
) -> PyResult<Bound<'py, PyDict>> {
    let n = count_i64(n, what, 1, 100_000_000)?;
    let rep = interruptible(py, "the coupled steps", || {
        let mut last = CoupledReport::default();
        for _ in 0..n {
            voxrs_fem::interrupt::check().map_err(fem_err)?;
            last = step().map_err(coupling_err)?;
        }
        Ok(last)
    })?;
    report_dict(py, &rep)
}

/// The fluid's node positions (under `nodes_key`) [m], velocity [m/s] and pressure
/// [Pa] now.
fn flow_fields<'py>(
    py: Python<'py>,
    flow: &voxrs_flow::solver::FlowSolver,
    nodes_key: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let x = flow.coordinates();
    let y = flow.state();
    let n = x.len();
    let d = PyDict::new(py);
    let xs: Vec<f64> = x.iter().flat_map(|p| [p[0], p[1]]).collect();
    d.set_item(nodes_key, PyArray1::from_vec(py, xs).reshape([n, 2])?)?;
    let v: Vec<f64> = (0..n).flat_map(|k| [y[3 * k], y[3 * k + 1]]).collect();
    d.set_item("velocity", PyArray1::from_vec(py, v).reshape([n, 2])?)?;
    let p: Vec<f64> = (0..n).map(|k| y[3 * k + 2]).collect();
    d.set_item("pressure", PyArray1::from_vec(py, p))?;
    Ok(d)
}

/// Accumulated wall time by phase [s] as a dict.
fn times_dict<'py>(
    py: Python<'py>,
    t: &voxrs_coupling::simulation::PhaseTimes,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("fluid_s", t.fluid_s)?;
    d.set_item("structure_s", t.structure_s)?;
    d.set_item("mesh_motion_s", t.mesh_motion_s)?;
    d.set_item("transfer_s", t.transfer_s)?;
    d.set_item("closure_s", t.closure_s)?;
    d.set_item("total_s", t.total_s)?;
    Ok(d)
}

/// What a checkpoint file says about itself, as a dict.
fn checkpoint_dict<'py>(
    py: Python<'py>,
    path: &str,
    i: &CheckpointInfo,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("path", path)?;
    d.set_item("bytes", i.bytes)?;
    d.set_item("format_version", i.format_version)?;
    d.set_item("voxrs_version", &i.voxrs_version)?;
    d.set_item("threads", i.threads)?;
    d.set_item("steps", i.steps)?;
    d.set_item("time_s", i.time_s)?;
    d.set_item("fingerprint_hash", format!("{:016x}", i.fingerprint_hash))?;
    let f = PyDict::new(py);
    for (k, v) in &i.fingerprint {
        f.set_item(k, v)?;
    }
    d.set_item("fingerprint", f)?;
    Ok(d)
}

/// What the checkpoint file at ``path`` says about itself (its frame and checksum
/// checked; no model built): ``bytes``, ``format_version``, ``voxrs_version``,
/// ``threads``, ``steps``, ``time_s``, ``fingerprint_hash`` and ``fingerprint``
/// (``{"case:<field>" | "option:<name>" | "model:<property>": value}``).
#[pyfunction]
fn checkpoint_info<'py>(
    py: Python<'py>,
    #[pyo3(from_py_with = crate::convert::text)] path: String,
) -> PyResult<Bound<'py, PyDict>> {
    let p = path.clone();
    let info = interruptible(py, "reading the checkpoint", move || {
        voxrs_coupling::checkpoint_info(&p).map_err(coupling_err)
    })?;
    checkpoint_dict(py, &path, &info)
}

/// The paper's coupled model of a case (both folds, contact, the airway, closure),
/// stepping in Rust. See ``voxrs.Simulation`` for the documented Python class.
#[pyclass(name = "PhonationSimulation", module = "voxrs._core")]
pub struct PySimulation {
    inner: Phonation,
}

#[pymethods]
impl PySimulation {
    /// Builds the model of ``case``, runs the pre-adduction and puts the air at rest
    /// around the folds. ``flow`` overrides the case's ``[flow] model``; ``dt`` its
    /// ``[time] step_s``; ``coupling`` its ``[time] coupling``; ``seal`` its
    /// ``[boundary] closure_seal``. With ``checkpoint`` (a path), the run of this case
    /// and these options continues from that checkpoint file instead (refused, with
    /// ``CheckpointError``, if it was written for another case or other options).
    #[new]
    #[pyo3(signature = (case, flow=None, coupling=None, predictor=None, dt=None, rho_inf=0.8, hht_alpha=-0.05, tolerance=1e-3, max_subiterations=20, preadduction_load_steps=4, seal=None, checkpoint=None, acceleration=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        case: &PyCase,
        #[pyo3(from_py_with = crate::convert::text_or_none)] flow: Option<String>,
        #[pyo3(from_py_with = crate::convert::text_or_none)] coupling: Option<String>,
        #[pyo3(from_py_with = crate::convert::text_or_none)] predictor: Option<String>,
        #[pyo3(from_py_with = crate::convert::real_or_none)] dt: Option<f64>,
        #[pyo3(from_py_with = crate::convert::real)] rho_inf: f64,
        #[pyo3(from_py_with = crate::convert::real)] hht_alpha: f64,
        #[pyo3(from_py_with = crate::convert::real)] tolerance: f64,
        #[pyo3(from_py_with = crate::convert::non_negative)] max_subiterations: usize,
        #[pyo3(from_py_with = crate::convert::non_negative)] preadduction_load_steps: usize,
        #[pyo3(from_py_with = crate::convert::text_or_none)] seal: Option<String>,
        #[pyo3(from_py_with = crate::convert::text_or_none)] checkpoint: Option<String>,
        #[pyo3(from_py_with = crate::convert::text_or_none)] acceleration: Option<String>,
    ) -> PyResult<Self> {
        let c = case.inner.clone();
        let mut opts = PhonationOptions::from_case(&c).map_err(coupling_err)?;
        if let Some(f) = flow {
            opts.flow_model = FlowModel::parse(&f).map_err(flow_err)?;
        }
        if let Some(dt) = dt {
            opts.dt_s = dt;
        }
        opts.rho_inf = rho_inf;
        opts.hht_alpha = hht_alpha;
        opts.preadduction_load_steps = preadduction_load_steps;
        if let Some(coupling) = coupling {
            opts.coupling.scheme = Scheme::parse(&coupling).map_err(coupling_err)?;
        }
        if let Some(predictor) = predictor {
            opts.coupling.predictor =
                InterfacePredictor::parse(&predictor).map_err(coupling_err)?;
        }
        opts.coupling.tolerance = tolerance;
        opts.coupling.max_subiterations = max_subiterations;
        if let Some(a) = acceleration {
            opts.coupling.acceleration =
                voxrs_coupling::Acceleration::parse(&a).map_err(coupling_err)?;
        }
        if let Some(seal) = seal {
            opts.seal = voxrs_coupling::Seal::parse(&seal).map_err(coupling_err)?;
        }
        let inner = interruptible(py, "building the simulation", move || {
            match checkpoint {
                None => Phonation::new(&c, opts),
                Some(path) => Phonation::restore(&c, opts, path),
            }
            .map_err(coupling_err)
        })?;
        Ok(PySimulation { inner })
    }

    /// Writes a checkpoint of the run to ``path`` (atomically: a temporary file
    /// beside it, renamed over it) and returns what ``checkpoint_info`` reads.
    fn save_checkpoint<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::text)] path: String,
    ) -> PyResult<Bound<'py, PyDict>> {
        let inner = &self.inner;
        let p = path.clone();
        let info = interruptible(py, "writing the checkpoint", move || {
            inner.save_checkpoint(&p).map_err(coupling_err)
        })?;
        checkpoint_dict(py, &path, &info)
    }

    /// Advances ``n`` coupled steps (GIL released, Ctrl-C stops between and within
    /// steps); returns the last step's report. A failed step leaves the simulation at
    /// its start and raises; the recorded history is kept.
    #[pyo3(signature = (n=1))]
    fn step<'py>(&mut self, py: Python<'py>, n: i64) -> PyResult<Bound<'py, PyDict>> {
        let inner = &mut self.inner;
        step_n(py, n, "Simulation.step: n", || inner.step())
    }

    /// Simulation time [s].
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }
    /// Time step [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.simulation().dt()
    }
    /// Coupled steps taken.
    #[getter]
    fn steps(&self) -> usize {
        self.inner.simulation().steps()
    }
    /// The air model, "compressible" or "incompressible".
    #[getter]
    fn flow_model(&self) -> &'static str {
        match self.inner.options().flow_model {
            FlowModel::Compressible => "compressible",
            FlowModel::Incompressible => "incompressible",
        }
    }
    /// The coupling scheme, "explicit" or "implicit".
    #[getter]
    fn coupling(&self) -> &'static str {
        self.inner.options().coupling.scheme.name()
    }
    /// The interface predictor, "previous" or "linear".
    #[getter]
    fn predictor(&self) -> &'static str {
        self.inner.options().coupling.predictor.name()
    }
    /// How the implicit coupling is accelerated, "aitken" or "iqn-ils".
    #[getter]
    fn acceleration(&self) -> &'static str {
        self.inner.options().coupling.acceleration.name()
    }
    /// How the closed glottis stops the flow: "downstream", "whole" or "valve".
    #[getter]
    fn seal(&self) -> &'static str {
        self.inner.options().seal.name()
    }
    /// How many times the air mesh motion was re-linearized about the current mesh
    /// (`[flow] mesh_motion = "incremental"`; 0 for the reference motion).
    #[getter]
    fn mesh_rebases(&self) -> usize {
        self.inner.simulation().mesh_motion().rebases()
    }
    /// Speed of sound [m/s].
    #[getter]
    fn sound_speed_m_s(&self) -> f64 {
        self.inner.sound_speed_m_s()
    }
    /// Probe names, in the order of the history's probe signals.
    #[getter]
    fn probe_names(&self) -> Vec<String> {
        self.inner.probe_names().to_vec()
    }

    /// The recorded signals (one entry per time level, the initial state first) as a
    /// dict of numpy arrays; probe signals as ``p_<name>_pa`` and ``v_<name>_m_s``.
    /// ``last_only``: the values of the current time level only, as floats.
    #[pyo3(signature = (last_only=false))]
    fn history<'py>(&self, py: Python<'py>, last_only: bool) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        self.for_each_signal(|k, v| {
            if last_only {
                d.set_item(k, v.last().copied().unwrap_or(f64::NAN))
            } else {
                d.set_item(k, PyArray1::from_slice(py, v))
            }
        })?;
        Ok(d)
    }

    /// The fold displacement [m] of solid nodes ``nodes``, shape ``(k, 2)``.
    fn displacement<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::indices)] nodes: Vec<usize>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let u = &self.inner.simulation().solid().state().u;
        let n = u.len() / 2;
        let mut flat = Vec::with_capacity(2 * nodes.len());
        for &k in &nodes {
            if k >= n {
                return Err(InputError::new_err(format!(
                    "fold node {k} does not exist (the folds have {n} nodes)"
                )));
            }
            flat.extend([u[2 * k], u[2 * k + 1]]);
        }
        PyArray1::from_vec(py, flat).reshape([nodes.len(), 2])
    }

    /// Current fields for plotting: ``air_nodes`` (n, 2) [m], ``velocity`` (n, 2)
    /// [m/s], ``pressure`` (n,) [Pa], ``fold_nodes`` (deformed, (m, 2)) [m].
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sim = self.inner.simulation();
        let d = flow_fields(py, sim.flow(), "air_nodes")?;
        let mesh = sim.solid().model().mesh();
        let u = &sim.solid().state().u;
        let fx: Vec<f64> = (0..mesh.n_nodes())
            .flat_map(|n| {
                let q = mesh.node(n);
                [q[0] + u[2 * n], q[1] + u[2 * n + 1]]
            })
            .collect();
        d.set_item(
            "fold_nodes",
            PyArray1::from_vec(py, fx).reshape([mesh.n_nodes(), 2])?,
        )?;
        d.set_item(
            "zero_velocity_nodes",
            sim.closure_state().zero_velocity_nodes.clone(),
        )?;
        Ok(d)
    }

    /// Accumulated wall time by phase [s].
    fn phase_times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        times_dict(py, self.inner.simulation().phase_times())
    }

    /// The meshes in their reference configuration: ``(air, folds)`` (both folds in one
    /// mesh; node order that of ``fields()``'s ``air_nodes`` and ``fold_nodes``).
    fn meshes(&self, py: Python<'_>) -> PyResult<(crate::mesh::PyMesh, crate::mesh::PyMesh)> {
        let sim = self.inner.simulation();
        let air = crate::mesh::PyMesh::from_mesh(py, (**sim.flow().mesh()).clone())?;
        let folds = crate::mesh::PyMesh::from_mesh(py, (**sim.solid().model().mesh()).clone())?;
        Ok((air, folds))
    }

    /// What the pre-adduction gave: contact elements (of the medial ones), contact
    /// length [mm], largest contact pressure [Pa].
    fn preadduction<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = self.inner.preadduction();
        let d = PyDict::new(py);
        d.set_item("contact_elements", p.contact_elements)?;
        d.set_item("medial_elements", p.medial_elements)?;
        d.set_item("contact_length_mm", p.contact_length_m * 1e3)?;
        d.set_item("max_contact_pressure_pa", p.max_contact_pressure_pa)?;
        Ok(d)
    }
}

/// Registers the class.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySimulation>()?;
    m.add_function(wrap_pyfunction!(checkpoint_info, m)?)?;
    m.add_class::<PyFsiSimulation>()
}

impl PySimulation {
    /// Calls `put` with the name and values of every recorded signal.
    fn for_each_signal(&self, mut put: impl FnMut(&str, &[f64]) -> PyResult<()>) -> PyResult<()> {
        let h = self.inner.history();
        put("t", &h.t_s)?;
        put("glottal_width_m", &h.glottal_width_m)?;
        put("width_inferior_m", &h.width_inferior_m)?;
        put("width_superior_m", &h.width_superior_m)?;
        put("left_edge_x_m", &h.left_edge_x_m)?;
        put("right_edge_x_m", &h.right_edge_x_m)?;
        put("right_inferior_ux_m", &h.right_inferior_ux_m)?;
        put("right_superior_ux_m", &h.right_superior_ux_m)?;
        for (k, name) in self.inner.probe_names().iter().enumerate() {
            put(&format!("p_{name}_pa"), &h.probe_pressure_pa[k])?;
            put(&format!("v_{name}_m_s"), &h.probe_velocity_m_s[k])?;
        }
        put("flow_rate_m2_s", &h.glottal_flow_m2_s)?;
        put("inlet_flow_m2_s", &h.inlet_flow_m2_s)?;
        put("max_velocity_m_s", &h.max_velocity_m_s)?;
        let c = self.inner.sound_speed_m_s();
        let mach: Vec<f64> = h.max_velocity_m_s.iter().map(|v| v / c).collect();
        put("mach", &mach)?;
        put("contact_elements", &h.contact_elements)?;
        put("contact_length_m", &h.contact_length_m)?;
        put("closed_rows", &h.closed_rows)?;
        put("interface_work_j_per_m", &h.interface_work_j_per_m)?;
        put("damping_work_j_per_m", &h.damping_work_j_per_m)?;
        put("friction_work_j_per_m", &h.friction_work_j_per_m)?;
        put("kinetic_energy_j_per_m", &h.kinetic_energy_j_per_m)?;
        put("strain_energy_j_per_m", &h.strain_energy_j_per_m)?;
        put("worst_cell_quality", &h.worst_cell_quality)?;
        put("flow_iterations", &h.flow_iterations)?;
        put("solid_iterations", &h.solid_iterations)?;
        put("subiterations", &h.subiterations)?;
        put("fluid_s", &h.fluid_s)?;
        put("structure_s", &h.structure_s)?;
        put("mesh_motion_s", &h.mesh_motion_s)?;
        put("transfer_s", &h.transfer_s)?;
        put("closure_s", &h.closure_s)?;
        put("observe_s", &h.observe_s)?;
        put("step_s", &h.step_s)?;
        Ok(())
    }
}

/// A general fluid-structure simulation: any fluid mesh and solid model sharing a
/// tagged interface. See ``voxrs.FsiSimulation``.
#[pyclass(name = "FsiSimulation", module = "voxrs._core")]
pub struct PyFsiSimulation {
    inner: voxrs_coupling::Simulation,
}

#[pymethods]
impl PyFsiSimulation {
    #[new]
    #[pyo3(signature = (fluid_mesh, conditions, solid, interface, model="incompressible".to_string(), dt=1e-4, rho_inf=0.8, air=None, hht_alpha=-0.05, coupling="implicit".to_string(), predictor="linear".to_string(), tolerance=1e-4, max_subiterations=30, linear_solver="direct".to_string(), interface_tolerance_m=1e-9, acceleration="aitken".to_string()))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        fluid_mesh: &Bound<'_, crate::mesh::PyMesh>,
        conditions: &Bound<'_, pyo3::types::PyList>,
        solid: &Bound<'_, crate::solid::PySolidModel>,
        interface: (String, String),
        #[pyo3(from_py_with = crate::convert::text)] model: String,
        #[pyo3(from_py_with = crate::convert::real)] dt: f64,
        #[pyo3(from_py_with = crate::convert::real)] rho_inf: f64,
        air: Option<&Bound<'_, PyDict>>,
        #[pyo3(from_py_with = crate::convert::real)] hht_alpha: f64,
        #[pyo3(from_py_with = crate::convert::text)] coupling: String,
        #[pyo3(from_py_with = crate::convert::text)] predictor: String,
        #[pyo3(from_py_with = crate::convert::real)] tolerance: f64,
        #[pyo3(from_py_with = crate::convert::non_negative)] max_subiterations: usize,
        #[pyo3(from_py_with = crate::convert::text)] linear_solver: String,
        #[pyo3(from_py_with = crate::convert::real)] interface_tolerance_m: f64,
        #[pyo3(from_py_with = crate::convert::text)] acceleration: String,
    ) -> PyResult<Self> {
        use std::sync::Arc;
        use voxrs_fem::solid::{HhtIntegrator, HhtOptions, SolidState};
        use voxrs_flow::mesh_motion::{MeshMotion, MeshMotionOptions};
        use voxrs_flow::solver::{FlowOptions, FlowSolver, LinearSolverMode};
        let mesh: Arc<voxrs_fem::Mesh> = fluid_mesh.get().inner.clone();
        let mut bcs = Vec::new();
        for item in conditions.iter() {
            let d = item.cast::<PyDict>().map_err(|_| {
                InputError::new_err("each boundary condition must be a dict with `kind` and `tag`")
            })?;
            bcs.push(crate::flow::parse_condition(d, &mesh)?);
        }
        let opts = FlowOptions {
            model: FlowModel::parse(&model).map_err(flow_err)?,
            air: crate::flow::parse_air(air)?,
            dt,
            rho_inf,
            linear_solver: LinearSolverMode::parse(&linear_solver).map_err(flow_err)?,
            ..Default::default()
        };
        let solid_model = solid.borrow().inner.clone();
        let (ftag, stag) = interface;
        let copts = voxrs_coupling::CouplingOptions {
            scheme: Scheme::parse(&coupling).map_err(coupling_err)?,
            predictor: InterfacePredictor::parse(&predictor).map_err(coupling_err)?,
            tolerance,
            tolerance_m: 0.0,
            max_subiterations,
            acceleration: voxrs_coupling::Acceleration::parse(&acceleration)
                .map_err(coupling_err)?,
            ..Default::default()
        };
        let inner = interruptible(py, "building the FSI simulation", move || {
            let build = || -> Result<voxrs_coupling::Simulation, CouplingError> {
                let flow = FlowSolver::new(mesh.clone(), opts, bcs)?;
                let motion = MeshMotion::new(mesh.clone(), MeshMotionOptions::default(), None)?;
                let smesh = solid_model.mesh().clone();
                let map = voxrs_coupling::InterfaceMap::new(
                    &mesh,
                    &ftag,
                    &smesh,
                    &stag,
                    interface_tolerance_m,
                )?;
                let n = solid_model.n_dofs();
                let hht = HhtOptions::new(hht_alpha, dt);
                let s = HhtIntegrator::new(solid_model, SolidState::zeros(n), hht)?;
                voxrs_coupling::Simulation::new(flow, s, motion, map, &ftag, None, copts)
            };
            build().map_err(coupling_err)
        })?;
        Ok(PyFsiSimulation { inner })
    }

    /// Advances ``n`` coupled steps; returns the last step's report.
    #[pyo3(signature = (n=1))]
    fn step<'py>(&mut self, py: Python<'py>, n: i64) -> PyResult<Bound<'py, PyDict>> {
        let inner = &mut self.inner;
        step_n(py, n, "FsiSimulation.step: n", || inner.step())
    }

    /// Simulation time [s].
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }
    /// Time step [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt()
    }
    /// Coupled steps taken.
    #[getter]
    fn steps(&self) -> usize {
        self.inner.steps()
    }
    /// Solid displacement [m], shape (n_solid_nodes, 2).
    fn displacement<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let u = self.inner.solid().state().u.clone();
        let n = u.len() / 2;
        PyArray1::from_vec(py, u).reshape([n, 2])
    }
    /// Solid velocity [m/s], shape (n_solid_nodes, 2).
    fn solid_velocity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let v = self.inner.solid().state().v.clone();
        let n = v.len() / 2;
        PyArray1::from_vec(py, v).reshape([n, 2])
    }
    /// Fluid node positions [m], velocity [m/s] and pressure [Pa] now.
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        flow_fields(py, self.inner.flow(), "nodes")
    }
    /// `(v_x, v_y, p)` of the fluid at a point [m] now.
    fn probe(&self, x: f64, y: f64) -> PyResult<(f64, f64, f64)> {
        let v = voxrs_flow::outputs::probe(self.inner.flow(), [x, y]).map_err(flow_err)?;
        Ok((v[0], v[1], v[2]))
    }
    /// Total force of the fluid on the solid in the last step [N/m], (F_x, F_y).
    fn interface_force(&self) -> (f64, f64) {
        let f = self.inner.interface_forces();
        (f.iter().step_by(2).sum(), f.iter().skip(1).step_by(2).sum())
    }
    /// Work of the fluid on the solid since the start [J/m].
    #[getter]
    fn interface_work_j_per_m(&self) -> f64 {
        self.inner.interface_work_j_per_m()
    }
    /// Accumulated wall time by phase [s].
    fn phase_times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        times_dict(py, self.inner.phase_times())
    }
}
