//! `voxrs.SolidModel` and `voxrs.SolidTransient`: the plane-strain solid of
//! `voxrs_fem::solid` (static, modal and HHT-alpha transient analyses). Conversion
//! only: dicts and numpy arrays in, numpy arrays out, errors through `fem_err`; the GIL
//! is released while Rust computes.

use crate::convert::{count, count_i64, f64_array, fmt_shape};
use crate::errors::{fem_err, InputError};
use crate::interrupt::interruptible;
use crate::mesh::PyMesh;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use voxrs_fem::newton::NewtonOptions;
use voxrs_fem::solid::{
    modal, rayleigh, solve_static, HhtIntegrator, HhtOptions, MaterialModel, QuadFormulation,
    SolidMaterial, SolidModel, SolidState,
};

/// `(freqs_hz, shapes)` of a modal analysis.
type ModalArrays<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray3<f64>>);

/// Interleaved dof vector -> array (n_nodes, 2).
fn nodal_array<'py>(py: Python<'py>, v: &[f64]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_vec(py, v.to_vec()).reshape([v.len() / 2, 2])
}

/// Array (n_nodes, 2) or (2 n_nodes,) -> interleaved dof vector (converted to float64
/// when lossless; see `convert`).
fn dof_vector(obj: &Bound<'_, PyAny>, n_dofs: usize, what: &str) -> PyResult<Vec<f64>> {
    let a = f64_array(obj, what)?;
    let shape = a.shape().to_vec();
    let ok = (shape.len() == 2 && shape[0] * 2 == n_dofs && shape[1] == 2)
        || (shape.len() == 1 && shape[0] == n_dofs);
    if !ok {
        return Err(InputError::new_err(format!(
            "{what}: got an array of shape {}; allowed: shape ({}, 2) or ({n_dofs},)",
            fmt_shape(&shape),
            n_dofs / 2
        )));
    }
    let v: Vec<f64> = a.as_array().iter().copied().collect();
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(InputError::new_err(format!(
            "{what}: entry {i} is {}; allowed: finite numbers",
            v[i]
        )));
    }
    Ok(v)
}

/// The most Newton iterations, load steps or time steps one call accepts.
const MAX_STEPS: usize = 100_000_000;

fn components(obj: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
    if let Ok(s) = obj.extract::<String>() {
        let mut out = vec![];
        for ch in s.chars() {
            match ch {
                'x' => out.push(0),
                'y' => out.push(1),
                other => {
                    return Err(InputError::new_err(format!(
                        "component '{other}' is not allowed (use 'x', 'y', 'xy' or [0, 1])"
                    )))
                }
            }
        }
        return Ok(out);
    }
    obj.extract::<Vec<usize>>()
        .map_err(|_| InputError::new_err("components must be 'x', 'y', 'xy' or a list of 0/1"))
}

fn parse_material(region: &str, d: &Bound<'_, PyDict>) -> PyResult<SolidMaterial> {
    const KEYS: [&str; 6] = ["E", "nu", "rho", "rayleigh_alpha", "rayleigh_beta", "model"];
    for (k, _) in d.iter() {
        let k: String = k.extract()?;
        if !KEYS.contains(&k.as_str()) {
            return Err(InputError::new_err(format!(
                "material of region {region}: unknown key '{k}' (allowed: {})",
                KEYS.join(", ")
            )));
        }
    }
    let get = |key: &str, default: Option<f64>| -> PyResult<f64> {
        match d.get_item(key)? {
            Some(v) => v.extract::<f64>().map_err(|_| {
                InputError::new_err(format!(
                    "material of region {region}: '{key}' must be a number"
                ))
            }),
            None => default.ok_or_else(|| {
                InputError::new_err(format!("material of region {region}: '{key}' is missing"))
            }),
        }
    };
    let model = match d.get_item("model")? {
        Some(v) => MaterialModel::parse(&v.extract::<String>()?).map_err(fem_err)?,
        None => MaterialModel::StVenantKirchhoff,
    };
    SolidMaterial::new(
        model,
        get("E", None)?,
        get("nu", None)?,
        get("rho", None)?,
        get("rayleigh_alpha", Some(0.0))?,
        get("rayleigh_beta", Some(0.0))?,
    )
    .map_err(|e| InputError::new_err(format!("material of region {region}: {e}")))
}

fn newton_options(max_iterations: usize, rtol: f64, line_search: bool) -> NewtonOptions {
    NewtonOptions {
        max_iterations,
        rtol,
        line_search,
        ..NewtonOptions::default()
    }
}

fn stress_dict<'py>(
    py: Python<'py>,
    s: &[voxrs_fem::solid::CellStress],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = s.len();
    let c: Vec<f64> = s.iter().flat_map(|x| x.cauchy).collect();
    let p: Vec<f64> = s.iter().flat_map(|x| x.pk2).collect();
    d.set_item("cauchy", PyArray1::from_vec(py, c).reshape([n, 4])?)?;
    d.set_item("pk2", PyArray1::from_vec(py, p).reshape([n, 4])?)?;
    Ok(d)
}

/// A 2D plane-strain solid (total Lagrangian; F-bar quads, tri3) on a mesh with a
/// material per region.
///
/// ``materials`` maps a region id or name to ``{"E": Pa, "nu": -, "rho": kg/m^3,
/// "rayleigh_alpha": 1/s, "rayleigh_beta": s, "model": "svk" | "neo_hookean" |
/// "linear"}`` (Rayleigh coefficients default to 0, the model to "svk").
/// ``formulation`` is ``"fbar"`` (default, locking-free) or ``"standard"``.
#[pyclass(name = "SolidModel", module = "voxrs._core")]
pub struct PySolidModel {
    pub(crate) inner: SolidModel,
    mesh: Py<PyMesh>,
    pub(crate) displacement: Vec<f64>,
    /// Newton iterations of each solve of the last static solve.
    last_static_iterations: Vec<usize>,
}

impl PySolidModel {
    /// Wraps a core model (with its loads and constraints) at `displacement` [m].
    pub(crate) fn from_model(
        py: Python<'_>,
        inner: SolidModel,
        displacement: Vec<f64>,
    ) -> PyResult<Self> {
        let mesh = Py::new(py, PyMesh::from_mesh(py, (**inner.mesh()).clone())?)?;
        Ok(PySolidModel {
            inner,
            mesh,
            displacement,
            last_static_iterations: Vec::new(),
        })
    }
}

#[pymethods]
impl PySolidModel {
    #[new]
    #[pyo3(signature = (mesh, materials, formulation="fbar".to_string()))]
    fn new(
        mesh: Bound<'_, PyMesh>,
        materials: &Bound<'_, PyDict>,
        #[pyo3(from_py_with = crate::convert::text)] formulation: String,
    ) -> PyResult<Self> {
        let m = mesh.get().inner.clone();
        let mut mats = Vec::new();
        for (k, v) in materials.iter() {
            let (id, label) = if let Ok(i) = k.extract::<u32>() {
                (i, i.to_string())
            } else if let Ok(name) = k.extract::<String>() {
                let id = m.region_id(&name).ok_or_else(|| {
                    InputError::new_err(format!(
                        "no region named '{name}' in the mesh (names: {:?})",
                        m.region_names().values().collect::<Vec<_>>()
                    ))
                })?;
                (id, format!("'{name}'"))
            } else {
                return Err(InputError::new_err(
                    "material keys must be region ids (int) or region names (str)",
                ));
            };
            let d = v.cast::<PyDict>().map_err(|_| {
                InputError::new_err(format!("material of region {label} must be a dict"))
            })?;
            mats.push((id, parse_material(&label, d)?));
        }
        let form = match formulation.as_str() {
            "fbar" => QuadFormulation::FBar,
            "standard" => QuadFormulation::Standard,
            other => {
                return Err(InputError::new_err(format!(
                    "formulation '{other}' is not allowed ('fbar' or 'standard')"
                )))
            }
        };
        let py = mesh.py();
        let inner = interruptible(py, "building the solid model", || {
            SolidModel::with_formulation(m, &mats, form).map_err(fem_err)
        })?;
        let n = inner.n_dofs();
        Ok(PySolidModel {
            inner,
            mesh: mesh.unbind(),
            displacement: vec![0.0; n],
            last_static_iterations: Vec::new(),
        })
    }

    /// The mesh.
    #[getter]
    fn mesh(&self, py: Python<'_>) -> Py<PyMesh> {
        self.mesh.clone_ref(py)
    }
    /// Number of displacement dofs (2 per node, interleaved x, y).
    #[getter]
    fn n_dofs(&self) -> usize {
        self.inner.n_dofs()
    }

    /// Fixes ``components`` ("x", "y", "xy" or [0, 1]; default both) of the node set or
    /// boundary tag ``name``.
    #[pyo3(signature = (name, components=None))]
    fn fix(
        &mut self,
        #[pyo3(from_py_with = crate::convert::text)] name: String,
        components: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let c = components.map_or(Ok(vec![0, 1]), self::components)?;
        self.inner.fix(&name, &c).map_err(fem_err)
    }

    /// Prescribes displacement ``value`` [m] of ``component`` (0/"x" or 1/"y") on ``name``.
    fn prescribe(
        &mut self,
        #[pyo3(from_py_with = crate::convert::text)] name: String,
        component: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::real)] value: f64,
    ) -> PyResult<()> {
        let c = self::components(component)?;
        if c.len() != 1 {
            return Err(InputError::new_err("prescribe takes exactly one component"));
        }
        self.inner.prescribe(&name, c[0], value).map_err(fem_err)
    }

    /// Fixes ``components`` of the given node indices.
    #[pyo3(signature = (nodes, components=None))]
    fn fix_nodes(
        &mut self,
        #[pyo3(from_py_with = crate::convert::indices)] nodes: Vec<usize>,
        components: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let c = components.map_or(Ok(vec![0, 1]), self::components)?;
        self.inner.fix_nodes(&nodes, &c).map_err(fem_err)
    }

    /// Removes all displacement conditions.
    fn clear_constraints(&mut self) -> PyResult<()> {
        self.inner.clear_constraints().map_err(fem_err)
    }

    /// Adds a follower pressure [Pa] (positive pushes into the body) on the edges tagged
    /// ``tag``; returns its index for ``set_pressure``.
    fn add_pressure(
        &mut self,
        #[pyo3(from_py_with = crate::convert::text)] tag: String,
        #[pyo3(from_py_with = crate::convert::real)] pressure: f64,
    ) -> PyResult<usize> {
        self.inner.add_pressure(&tag, pressure).map_err(fem_err)
    }
    /// Changes pressure load ``index`` to ``pressure`` [Pa].
    fn set_pressure(
        &mut self,
        #[pyo3(from_py_with = crate::convert::non_negative)] index: usize,
        #[pyo3(from_py_with = crate::convert::real)] pressure: f64,
    ) -> PyResult<()> {
        self.inner.set_pressure(index, pressure).map_err(fem_err)
    }
    /// Adds a dead traction (tx, ty) [Pa] on the edges tagged ``tag``.
    fn add_traction(
        &mut self,
        #[pyo3(from_py_with = crate::convert::text)] tag: String,
        #[pyo3(from_py_with = crate::convert::real_pair)] traction: (f64, f64),
    ) -> PyResult<usize> {
        self.inner
            .add_traction(&tag, [traction.0, traction.1])
            .map_err(fem_err)
    }
    /// Sets external nodal forces [N/m], shape (n_nodes, 2) or (2 n_nodes,).
    fn set_nodal_forces(&mut self, forces: &Bound<'_, PyAny>) -> PyResult<()> {
        let f = dof_vector(forces, self.inner.n_dofs(), "set_nodal_forces: forces")?;
        self.inner.set_nodal_forces(&f).map_err(fem_err)
    }

    /// Static equilibrium under the loads and prescribed displacements, in
    /// ``load_steps`` equal steps from the current displacement. Returns the
    /// displacement (n_nodes, 2) [m]; ``newton_iterations`` of each step are in
    /// ``last_static_iterations``.
    #[pyo3(signature = (load_steps=1, max_iterations=25, rtol=1e-10, line_search=true))]
    fn static_solve<'py>(
        &mut self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::integer)] load_steps: i64,
        #[pyo3(from_py_with = crate::convert::integer)] max_iterations: i64,
        #[pyo3(from_py_with = crate::convert::real)] rtol: f64,
        #[pyo3(from_py_with = crate::convert::flag)] line_search: bool,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let load_steps = count_i64(load_steps, "static_solve: load_steps", 1, MAX_STEPS)?;
        let max_iterations =
            count_i64(max_iterations, "static_solve: max_iterations", 1, MAX_STEPS)?;
        let opts = newton_options(max_iterations, rtol, line_search);
        let (inner, u) = (&mut self.inner, &mut self.displacement);
        let report = interruptible(py, "the static solve", || {
            solve_static(inner, u, load_steps, opts).map_err(fem_err)
        })?;
        self.last_static_iterations = report.steps.iter().map(|s| s.iterations).collect();
        nodal_array(py, &self.displacement)
    }

    /// Newton iterations of each load step of the last ``static_solve`` (a list).
    #[getter]
    fn last_static_iterations(&self) -> Vec<usize> {
        self.last_static_iterations.clone()
    }

    /// The displacement of the last static solve (n_nodes, 2) [m].
    #[getter]
    fn displacement<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        nodal_array(py, &self.displacement)
    }

    /// Sets the displacement state (n_nodes, 2) [m] (start of a static solve, or the
    /// state about which ``modal(prestressed=True)`` linearizes).
    #[setter]
    fn set_displacement(&mut self, u: &Bound<'_, PyAny>) -> PyResult<()> {
        self.displacement = dof_vector(u, self.inner.n_dofs(), "displacement")?;
        Ok(())
    }

    /// The lowest ``n_modes`` natural modes: ``(freqs_hz (n,), shapes (n, n_nodes, 2))``,
    /// shapes mass-normalized. With ``prestressed=True`` the tangent at the current
    /// displacement is used instead of the reference stiffness.
    #[pyo3(signature = (n_modes, prestressed=false))]
    fn modal<'py>(
        &mut self,
        py: Python<'py>,
        n_modes: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::flag)] prestressed: bool,
    ) -> PyResult<ModalArrays<'py>> {
        let n_modes = count(n_modes, "modal: n_modes", 1, self.inner.n_dofs().max(1))?;
        let (inner, u) = (&mut self.inner, &self.displacement);
        let modes = interruptible(py, "the modal analysis", || {
            if prestressed {
                modal::natural_frequencies_at(inner, u, n_modes)
            } else {
                modal::natural_frequencies(inner, n_modes)
            }
            .map_err(fem_err)
        })?;
        let nn = modes.n_dofs / 2;
        let k = modes.n_modes();
        let shapes = PyArray1::from_vec(py, modes.shapes).reshape([k, nn, 2])?;
        Ok((PyArray1::from_vec(py, modes.freq_hz), shapes))
    }

    /// Stresses of displacement ``u`` (default: the current one): ``{"cauchy", "pk2"}``,
    /// each (n, 4) with columns xx, yy, xy, zz [Pa]; per cell or (``at="nodes"``)
    /// area-averaged at nodes.
    #[pyo3(signature = (u=None, at="cells".to_string()))]
    fn stresses<'py>(
        &self,
        py: Python<'py>,
        u: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::text)] at: String,
    ) -> PyResult<Bound<'py, PyDict>> {
        let u = match u {
            Some(a) => dof_vector(a, self.inner.n_dofs(), "u")?,
            None => self.displacement.clone(),
        };
        let inner = &self.inner;
        let s = match at.as_str() {
            "cells" => interruptible(py, "the stresses", || {
                inner.cell_stresses(&u).map_err(fem_err)
            }),
            "nodes" => interruptible(py, "the stresses", || {
                inner.nodal_stresses(&u).map_err(fem_err)
            }),
            other => {
                return Err(InputError::new_err(format!(
                    "at = '{other}' is not allowed ('cells' or 'nodes')"
                )))
            }
        }?;
        stress_dict(py, &s)
    }

    /// A transient HHT-alpha integrator of a copy of this model (loads and constraints
    /// as now), from displacement ``u0`` (default: the current one) and velocity ``v0``
    /// (default 0). ``alpha`` in [-1/3, 0]; ``dt`` [s].
    #[pyo3(signature = (dt, alpha=-0.05, u0=None, v0=None, max_iterations=25, rtol=1e-10, line_search=true))]
    #[allow(clippy::too_many_arguments)]
    fn transient(
        &self,
        py: Python<'_>,
        #[pyo3(from_py_with = crate::convert::real)] dt: f64,
        #[pyo3(from_py_with = crate::convert::real)] alpha: f64,
        u0: Option<&Bound<'_, PyAny>>,
        v0: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::integer)] max_iterations: i64,
        #[pyo3(from_py_with = crate::convert::real)] rtol: f64,
        #[pyo3(from_py_with = crate::convert::flag)] line_search: bool,
    ) -> PyResult<PySolidTransient> {
        let max_iterations = count_i64(max_iterations, "transient: max_iterations", 1, MAX_STEPS)?;
        let n = self.inner.n_dofs();
        let u = match u0 {
            Some(a) => dof_vector(a, n, "u0")?,
            None => self.displacement.clone(),
        };
        let v = match v0 {
            Some(a) => dof_vector(a, n, "v0")?,
            None => vec![0.0; n],
        };
        let mut opts = HhtOptions::new(alpha, dt);
        opts.newton = newton_options(max_iterations, rtol, line_search);
        let model = self.inner.clone();
        let state = SolidState {
            u,
            v,
            a: vec![0.0; n],
            t_s: 0.0,
        };
        let inner = interruptible(py, "the transient integrator", || {
            HhtIntegrator::new(model, state, opts).map_err(fem_err)
        })?;
        Ok(PySolidTransient {
            inner,
            last_iterations: 0,
            history: History::default(),
        })
    }
}

/// HHT-alpha time stepping of a solid model (create with ``SolidModel.transient``).
#[pyclass(name = "SolidTransient", module = "voxrs._core")]
pub struct PySolidTransient {
    pub(crate) inner: HhtIntegrator,
    pub(crate) last_iterations: usize,
    /// Nodes whose displacement is recorded after every step, and the record.
    pub(crate) history: History,
}

/// Displacements of chosen nodes after every step (kept in Rust, so that a long run
/// needs no copy of the whole field per step into Python).
#[derive(Default)]
pub(crate) struct History {
    nodes: Vec<usize>,
    times: Vec<f64>,
    /// `[u_x, u_y]` per recorded node per step, step-major.
    values: Vec<[f64; 2]>,
}

impl History {
    fn record(&mut self, it: &HhtIntegrator) {
        if self.nodes.is_empty() {
            return;
        }
        let st = it.state();
        self.times.push(st.t_s);
        self.values
            .extend(self.nodes.iter().map(|&n| [st.u[2 * n], st.u[2 * n + 1]]));
    }
}

#[pymethods]
impl PySolidTransient {
    /// Advances one step; returns ``{"newton_iterations", "residual_history"}``.
    fn step<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let inner = &mut self.inner;
        let rep = interruptible(py, "the time step", || inner.step().map_err(fem_err))?;
        self.last_iterations = rep.newton_iterations;
        self.history.record(&self.inner);
        let d = PyDict::new(py);
        d.set_item("newton_iterations", rep.newton_iterations)?;
        d.set_item("residual_history", PyList::new(py, rep.residual_history)?)?;
        Ok(d)
    }

    /// Advances ``n_steps`` steps in Rust; returns the Newton iterations of each step.
    fn run(&mut self, py: Python<'_>, n_steps: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
        let n_steps = count(n_steps, "run: n_steps", 0, MAX_STEPS)?;
        let (inner, history) = (&mut self.inner, &mut self.history);
        interruptible(py, "the time steps", || {
            (0..n_steps)
                .map(|_| {
                    let r = inner.step()?;
                    history.record(inner);
                    Ok(r.newton_iterations)
                })
                .collect::<voxrs_fem::Result<Vec<usize>>>()
                .map_err(fem_err)
        })
    }

    /// Records the displacement of ``nodes`` (indices) after every following step,
    /// replacing an earlier record; read it with ``history()``.
    fn record(
        &mut self,
        #[pyo3(from_py_with = crate::convert::indices)] nodes: Vec<usize>,
    ) -> PyResult<()> {
        let n = self.inner.model().n_dofs() / 2;
        if let Some(&bad) = nodes.iter().find(|&&i| i >= n) {
            return Err(InputError::new_err(format!(
                "record: nodes: got the index {bad}; allowed: node indices below {n}"
            )));
        }
        self.history = History {
            nodes,
            ..Default::default()
        };
        Ok(())
    }

    /// The record: ``{"nodes" (k,), "time" (n_steps,) [s], "displacement" (n_steps, k,
    /// 2) [m]}``.
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let h = &self.history;
        let d = PyDict::new(py);
        let nodes: Vec<i64> = h.nodes.iter().map(|&n| n as i64).collect();
        d.set_item("nodes", PyArray1::from_vec(py, nodes))?;
        d.set_item("time", PyArray1::from_vec(py, h.times.clone()))?;
        let flat: Vec<f64> = h.values.iter().flat_map(|v| [v[0], v[1]]).collect();
        let values = PyArray1::from_vec(py, flat).reshape([h.times.len(), h.nodes.len(), 2])?;
        d.set_item("displacement", values)?;
        Ok(d)
    }

    /// Displacement of ``nodes`` (indices) now, shape (k, 2) [m].
    fn displacement_of<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::indices)] nodes: Vec<usize>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let u = &self.inner.state().u;
        let n = u.len() / 2;
        let mut flat = Vec::with_capacity(2 * nodes.len());
        for &i in &nodes {
            if i >= n {
                return Err(InputError::new_err(format!(
                    "displacement_of: nodes: got the index {i}; allowed: node indices below {n}"
                )));
            }
            flat.extend_from_slice(&[u[2 * i], u[2 * i + 1]]);
        }
        PyArray1::from_vec(py, flat).reshape([nodes.len(), 2])
    }

    /// Time [s].
    #[getter]
    fn time(&self) -> f64 {
        self.inner.state().t_s
    }
    /// Time step [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.options().dt_s
    }
    /// Displacement (n_nodes, 2) [m].
    #[getter]
    fn displacement<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        nodal_array(py, &self.inner.state().u)
    }
    /// Velocity (n_nodes, 2) [m/s].
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        nodal_array(py, &self.inner.state().v)
    }
    /// Acceleration (n_nodes, 2) [m/s^2].
    #[getter]
    fn acceleration<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        nodal_array(py, &self.inner.state().a)
    }
    /// ``(kinetic, strain)`` energy [J/m].
    fn energies(&mut self) -> PyResult<(f64, f64)> {
        self.inner.energies().map_err(fem_err)
    }
    /// Cell (or ``at="nodes"``) stresses of the current state, as ``SolidModel.stresses``.
    #[pyo3(signature = (at="cells".to_string()))]
    fn stresses<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::text)] at: String,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (m, u) = (self.inner.model(), &self.inner.state().u);
        let s = match at.as_str() {
            "cells" => m.cell_stresses(u),
            "nodes" => m.nodal_stresses(u),
            other => {
                return Err(InputError::new_err(format!(
                    "at = '{other}' is not allowed ('cells' or 'nodes')"
                )))
            }
        }
        .map_err(fem_err)?;
        stress_dict(py, &s)
    }
    /// Sets the external nodal forces [N/m] acting at the end of the next step.
    fn set_nodal_forces(&mut self, forces: &Bound<'_, PyAny>) -> PyResult<()> {
        let n = self.inner.model().n_dofs();
        let f = dof_vector(forces, n, "set_nodal_forces: forces")?;
        self.inner.model_mut().set_nodal_forces(&f).map_err(fem_err)
    }
    /// Changes pressure load ``index`` [Pa] for the next step.
    fn set_pressure(
        &mut self,
        #[pyo3(from_py_with = crate::convert::non_negative)] index: usize,
        #[pyo3(from_py_with = crate::convert::real)] pressure: f64,
    ) -> PyResult<()> {
        self.inner
            .model_mut()
            .set_pressure(index, pressure)
            .map_err(fem_err)
    }
    /// Prescribes displacement ``value`` [m] of ``component`` on ``name`` for the next step.
    fn prescribe(
        &mut self,
        #[pyo3(from_py_with = crate::convert::text)] name: String,
        component: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::real)] value: f64,
    ) -> PyResult<()> {
        let c = self::components(component)?;
        if c.len() != 1 {
            return Err(InputError::new_err("prescribe takes exactly one component"));
        }
        self.inner
            .model_mut()
            .prescribe(&name, c[0], value)
            .map_err(fem_err)
    }
    /// The state as a dict ``{"u", "v", "a" (n_dofs,), "t"}`` (for ``restore_state``).
    fn save_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.state();
        let d = PyDict::new(py);
        d.set_item("u", PyArray1::from_vec(py, s.u.clone()))?;
        d.set_item("v", PyArray1::from_vec(py, s.v.clone()))?;
        d.set_item("a", PyArray1::from_vec(py, s.a.clone()))?;
        d.set_item("t", s.t_s)?;
        Ok(d)
    }
    /// Restores a state saved by ``save_state``.
    fn restore_state(&mut self, state: &Bound<'_, PyDict>) -> PyResult<()> {
        let n = self.inner.model().n_dofs();
        let get = |k: &str| -> PyResult<Vec<f64>> {
            let v = state
                .get_item(k)?
                .ok_or_else(|| InputError::new_err(format!("state has no '{k}'")))?;
            dof_vector(&v, n, &format!("restore_state: state['{k}']"))
        };
        let t: f64 = state
            .get_item("t")?
            .ok_or_else(|| InputError::new_err("state has no 't'"))?
            .extract()?;
        let s = SolidState {
            u: get("u")?,
            v: get("v")?,
            a: get("a")?,
            t_s: t,
        };
        self.inner.set_state(s).map_err(fem_err)
    }
}

/// Rayleigh ``(alpha [1/s], beta [s])`` giving damping ratio ``zeta1`` at ``f1_hz`` and
/// ``zeta2`` at ``f2_hz`` (zeta = alpha / (2 omega) + beta omega / 2).
#[pyfunction]
fn rayleigh_coefficients(
    #[pyo3(from_py_with = crate::convert::real)] zeta1: f64,
    #[pyo3(from_py_with = crate::convert::real)] f1_hz: f64,
    #[pyo3(from_py_with = crate::convert::real)] zeta2: f64,
    #[pyo3(from_py_with = crate::convert::real)] f2_hz: f64,
) -> PyResult<(f64, f64)> {
    rayleigh::rayleigh_coefficients(zeta1, f1_hz, zeta2, f2_hz).map_err(fem_err)
}

/// Registers the solid classes and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySolidModel>()?;
    m.add_class::<PySolidTransient>()?;
    m.add_function(wrap_pyfunction!(rayleigh_coefficients, m)?)?;
    Ok(())
}
