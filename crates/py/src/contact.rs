//! `voxrs.ContactPair` and the contact functions of `voxrs._core`: contact pairs on a
//! `SolidModel` (static and transient solves), their results as numpy arrays, and the
//! pre-adduction of a case. Conversion only: the numerics are in `voxrs_contact`,
//! `voxrs_fem::solid` and `voxrs_phonation::preadduction`.

use crate::errors::{fem_err, InputError};
use crate::interrupt::interruptible;
use crate::phonation::{phon_err, PyCase};
use crate::solid::{PySolidModel, PySolidTransient};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use voxrs_contact::{
    ContactOptions, ContactPair, ContactResults, ContactState, ContactStatus, PassState,
};
use voxrs_fem::newton::NewtonOptions;
use voxrs_fem::solid::{
    solve_static_with, HhtIntegrator, HhtOptions, SolidContribution, SolidModel, SolidState,
};
use voxrs_fem::FemError;

fn contact_err(e: voxrs_contact::ContactError) -> PyErr {
    fem_err(FemError::from(e))
}

/// A contact pair: two tagged surfaces of a ``SolidModel`` (symmetric two-pass
/// node-to-segment, augmented Lagrangian, regularized Coulomb friction), or one
/// surface against a rigid line through ``rigid_point`` [m] with unit normal
/// ``rigid_normal`` (pointing out of the obstacle).
///
/// ``friction`` is the Coulomb coefficient (>= 0); ``penalty_factor`` scales the
/// normal penalty ``E*/h`` of the surfaces (> 0); ``gap_tolerance`` [m] is the
/// largest penetration the multiplier updates accept (default: 1% of the smallest
/// cell depth on the surfaces); ``augment_in_time_steps`` turns the multiplier
/// updates on in transient steps too (off by default: see docs/contact.md);
/// ``reach`` [m] limits the node-segment pairs that may touch (and whose couplings
/// are reserved) to those that close in the reference configuration (default: all).
#[pyclass(name = "ContactPair", module = "voxrs._core")]
pub struct PyContactPair {
    pub(crate) inner: ContactPair,
}

#[pymethods]
impl PyContactPair {
    #[new]
    #[pyo3(signature = (model, surface, other=None, *, rigid_point=None, rigid_normal=None,
        friction=0.0, penalty_factor=10.0, gap_tolerance=None, max_augmentations=30,
        augment_in_time_steps=false, reach=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        model: &PySolidModel,
        #[pyo3(from_py_with = crate::convert::text)] surface: String,
        #[pyo3(from_py_with = crate::convert::text_or_none)] other: Option<String>,
        #[pyo3(from_py_with = crate::convert::real_pair_or_none)] rigid_point: Option<(f64, f64)>,
        #[pyo3(from_py_with = crate::convert::real_pair_or_none)] rigid_normal: Option<(f64, f64)>,
        #[pyo3(from_py_with = crate::convert::real)] friction: f64,
        #[pyo3(from_py_with = crate::convert::real)] penalty_factor: f64,
        #[pyo3(from_py_with = crate::convert::real_or_none)] gap_tolerance: Option<f64>,
        #[pyo3(from_py_with = crate::convert::non_negative)] max_augmentations: usize,
        #[pyo3(from_py_with = crate::convert::flag)] augment_in_time_steps: bool,
        #[pyo3(from_py_with = crate::convert::real_or_none)] reach: Option<f64>,
    ) -> PyResult<Self> {
        let opts = ContactOptions {
            friction_coefficient: friction,
            penalty_factor,
            gap_tolerance_m: gap_tolerance,
            max_augmentations,
            augment_in_time_steps,
            reach_m: reach,
            ..Default::default()
        };
        let m = &model.inner;
        let inner = match (other, rigid_point, rigid_normal) {
            (Some(o), None, None) => ContactPair::surfaces(m, &surface, &o, opts),
            (None, Some(p), Some(n)) => {
                ContactPair::rigid_line(m, &surface, [p.0, p.1], [n.0, n.1], opts)
            }
            _ => {
                return Err(InputError::new_err(
                    "give either a second surface tag (other) or both rigid_point and \
                     rigid_normal",
                ))
            }
        }
        .map_err(contact_err)?;
        Ok(PyContactPair { inner })
    }

    /// Normal penalty [Pa/m] chosen from the materials and the mesh.
    #[getter]
    fn normal_penalty(&self) -> f64 {
        self.inner.normal_penalty_pa_m()
    }
    /// Penetration tolerance of the multiplier updates [m].
    #[getter]
    fn gap_tolerance(&self) -> f64 {
        self.inner.gap_tolerance_m()
    }

    /// The results at the last evaluation (after a solve: its final state); see
    /// ``voxrs.contact.results_doc``.
    fn results<'py>(&self, py: Python<'py>, model: &PySolidModel) -> PyResult<Bound<'py, PyDict>> {
        results_dict(py, &self.inner.results(), &model.inner)
    }

    /// The committed history of the pair, which a solve hands to the next: a dict
    /// with ``passes`` (one dict per pass, that is per slave surface, its nodes in the
    /// order of ``results()``: ``slave`` (tag), ``multiplier_pa``, ``segment`` (index
    /// of the master segment the node was on, -1 for none), ``xi`` (its parameter on
    /// it, NaN for none), ``point_m`` (n, 2; the point on a rigid line, NaN for
    /// none), ``traction_pa`` (friction), ``closed`` (bool)) and
    /// ``frictional_work_j_per_m``. ``set_state`` takes it back.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let st = self.inner.state();
        let d = PyDict::new(py);
        let passes = PyList::empty(py);
        for p in &st.passes {
            let pd = PyDict::new(py);
            let n = p.multiplier_pa.len();
            pd.set_item("slave", &p.slave_tag)?;
            pd.set_item(
                "multiplier_pa",
                PyArray1::from_vec(py, p.multiplier_pa.clone()),
            )?;
            let seg: Vec<i64> = p
                .segment
                .iter()
                .map(|s| s.map_or(-1, |(k, _)| k as i64))
                .collect();
            let xi: Vec<f64> = p
                .segment
                .iter()
                .map(|s| s.map_or(f64::NAN, |(_, x)| x))
                .collect();
            pd.set_item("segment", PyArray1::from_vec(py, seg))?;
            pd.set_item("xi", PyArray1::from_vec(py, xi))?;
            let pts: Vec<f64> = p
                .point_m
                .iter()
                .flat_map(|q| q.unwrap_or([f64::NAN; 2]))
                .collect();
            pd.set_item("point_m", PyArray1::from_vec(py, pts).reshape([n, 2])?)?;
            pd.set_item("traction_pa", PyArray1::from_vec(py, p.traction_pa.clone()))?;
            pd.set_item("closed", PyArray1::from_vec(py, p.closed.clone()))?;
            passes.append(pd)?;
        }
        d.set_item("passes", passes)?;
        d.set_item("frictional_work_j_per_m", st.frictional_work_j_per_m)?;
        Ok(d)
    }

    /// Takes over a history from ``state()`` of a pair of the same surfaces (e.g. the
    /// pair of the pre-adduction), so that a solve continues from it. Checked: the
    /// passes and their lengths, the segment indices, finite values.
    fn set_state(&mut self, state: &Bound<'_, PyAny>) -> PyResult<()> {
        let st = state_from_py(state)?;
        self.inner.set_state(&st).map_err(contact_err)
    }

    /// Sets every multiplier to 0 (the penalty alone, as in time steps); see
    /// ``settle``.
    fn clear_multipliers(&mut self) {
        self.inner.clear_multipliers();
    }

    /// Solves the static equilibrium of ``model`` (from and into its displacement)
    /// again with this pair's multipliers taken away in ``stages`` equal parts, and
    /// leaves none: the state of the penalty alone, from which a transient (whose
    /// contact is the penalty alone) starts in equilibrium. Returns the Newton
    /// iterations of each stage. (A static solve ends with the multipliers of its last
    /// update, which a time step would add to the penalty force at the same gaps; a
    /// sticking contact may need several stages.)
    #[pyo3(signature = (model, stages=1))]
    fn settle(
        &mut self,
        py: Python<'_>,
        model: &mut PySolidModel,
        #[pyo3(from_py_with = crate::convert::non_negative)] stages: usize,
    ) -> PyResult<Vec<usize>> {
        let (inner, u, pair) = (&mut model.inner, &mut model.displacement, &mut self.inner);
        let reps = interruptible(py, "settle", move || {
            pair.settle(inner, u, stages, NewtonOptions::default())
                .map_err(fem_err)
        })?;
        Ok(reps.iter().map(|r| r.iterations).collect())
    }
}

/// A `ContactState` from the dict of `ContactPair.state()`.
fn state_from_py(obj: &Bound<'_, PyAny>) -> PyResult<ContactState> {
    let d = obj.cast::<PyDict>().map_err(|_| {
        InputError::new_err("a contact state must be a dict, as ContactPair.state() gives it")
    })?;
    fn item<'py>(d: &Bound<'py, PyDict>, key: &str, what: &str) -> PyResult<Bound<'py, PyAny>> {
        d.get_item(key)?
            .ok_or_else(|| InputError::new_err(format!("contact state: {what} has no '{key}'")))
    }
    let work = crate::convert::real(&item(d, "frictional_work_j_per_m", "the state")?)?;
    let list = item(d, "passes", "the state")?;
    let list = list
        .cast::<PyList>()
        .map_err(|_| InputError::new_err("contact state: 'passes' must be a list of dicts"))?;
    let mut passes = Vec::new();
    for (k, p) in list.iter().enumerate() {
        let what = format!("pass {k}");
        let p = p
            .cast::<PyDict>()
            .map_err(|_| InputError::new_err(format!("contact state: {what} must be a dict")))?;
        let floats = |key: &str| -> PyResult<Vec<f64>> {
            let a = crate::convert::f64_array(&item(p, key, &what)?, &format!("{what} '{key}'"))?;
            Ok(a.as_array().iter().copied().collect())
        };
        let slave_tag = crate::convert::text(&item(p, "slave", &what)?)?;
        let seg =
            crate::convert::i64_array(&item(p, "segment", &what)?, &format!("{what} 'segment'"))?;
        let seg: Vec<i64> = seg.as_array().iter().copied().collect();
        let xi = floats("xi")?;
        let pts = floats("point_m")?;
        let closed: Vec<bool> = item(p, "closed", &what)?
            .call_method0("tolist")
            .or_else(|_| item(p, "closed", &what))?
            .extract()
            .map_err(|_| {
                InputError::new_err(format!("contact state: {what} 'closed' must be booleans"))
            })?;
        if xi.len() != seg.len() || pts.len() != 2 * seg.len() {
            return Err(InputError::new_err(format!(
                "contact state: {what}: segment, xi and point_m (n, 2) must have the same n; got {}, {}, {} values",
                seg.len(),
                xi.len(),
                pts.len()
            )));
        }
        let segment = seg
            .iter()
            .zip(&xi)
            .map(|(&s, &x)| (s >= 0).then_some((s as usize, x)))
            .collect();
        let point_m = pts
            .chunks(2)
            .map(|q| (!(q[0].is_nan() && q[1].is_nan())).then_some([q[0], q[1]]))
            .collect();
        passes.push(PassState {
            slave_tag,
            multiplier_pa: floats("multiplier_pa")?,
            segment,
            point_m,
            traction_pa: floats("traction_pa")?,
            closed,
        });
    }
    Ok(ContactState {
        passes,
        frictional_work_j_per_m: work,
    })
}

/// The results of a pair as a dict of numpy arrays (one entry per surface).
pub(crate) fn results_dict<'py>(
    py: Python<'py>,
    r: &ContactResults,
    model: &SolidModel,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let surfaces = PyList::empty(py);
    for s in &r.surfaces {
        let sd = PyDict::new(py);
        sd.set_item("tag", &s.tag)?;
        let nodes: Vec<i64> = s.nodes.iter().map(|&n| n as i64).collect();
        sd.set_item("nodes", PyArray1::from_vec(py, nodes))?;
        let xy: Vec<f64> = s.nodes.iter().flat_map(|&n| model.mesh().node(n)).collect();
        sd.set_item(
            "reference_xy_m",
            PyArray1::from_vec(py, xy).reshape([s.nodes.len(), 2])?,
        )?;
        sd.set_item("gap_m", PyArray1::from_vec(py, s.gap_m.clone()))?;
        sd.set_item("pressure_pa", PyArray1::from_vec(py, s.pressure_pa.clone()))?;
        sd.set_item(
            "friction_traction_pa",
            PyArray1::from_vec(py, s.friction_traction_pa.clone()),
        )?;
        let code =
            |v: &[ContactStatus]| -> Vec<i64> { v.iter().map(|s| s.code() as i64).collect() };
        sd.set_item("status", PyArray1::from_vec(py, code(&s.status)))?;
        let segs: Vec<i64> = s.segments.iter().flatten().map(|&n| n as i64).collect();
        sd.set_item(
            "segments",
            PyArray1::from_vec(py, segs).reshape([s.segments.len(), 2])?,
        )?;
        sd.set_item(
            "segment_pressure_pa",
            PyArray1::from_vec(py, s.segment_pressure_pa.clone()),
        )?;
        sd.set_item(
            "segment_status",
            PyArray1::from_vec(py, code(&s.segment_status)),
        )?;
        sd.set_item("contact_elements", s.contact_elements)?;
        sd.set_item("contact_length_m", s.contact_length_m)?;
        sd.set_item("force_n_per_m", (s.force_n_per_m[0], s.force_n_per_m[1]))?;
        surfaces.append(sd)?;
    }
    d.set_item("surfaces", surfaces)?;
    d.set_item("max_penetration_m", r.max_penetration_m)?;
    d.set_item("frictional_work_j_per_m", r.frictional_work_j_per_m)?;
    Ok(d)
}

fn newton(max_iterations: usize, rtol: f64, line_search: bool) -> NewtonOptions {
    NewtonOptions {
        max_iterations,
        rtol,
        line_search,
        ..NewtonOptions::default()
    }
}

/// Static solve of ``model`` with contact ``pairs`` in ``load_steps`` load steps,
/// from (and into) the model's displacement. Returns ``{"newton_iterations"
/// (per Newton solve), "solves_per_step"}``.
#[pyfunction]
#[pyo3(signature = (model, pairs, load_steps=1, max_iterations=25, rtol=1e-10, line_search=true))]
fn static_solve_with_contact<'py>(
    py: Python<'py>,
    model: &mut PySolidModel,
    pairs: Vec<PyRefMut<'py, PyContactPair>>,
    #[pyo3(from_py_with = crate::convert::non_negative)] load_steps: usize,
    #[pyo3(from_py_with = crate::convert::non_negative)] max_iterations: usize,
    #[pyo3(from_py_with = crate::convert::real)] rtol: f64,
    #[pyo3(from_py_with = crate::convert::flag)] line_search: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let mut pairs = pairs;
    let opts = newton(max_iterations, rtol, line_search);
    let mut refs: Vec<&mut ContactPair> = pairs.iter_mut().map(|p| &mut p.inner).collect();
    let (inner, u) = (&mut model.inner, &mut model.displacement);
    let rep = interruptible(py, "static_solve_with_contact", move || {
        let mut dyns: Vec<&mut dyn SolidContribution> = refs
            .iter_mut()
            .map(|p| &mut **p as &mut dyn SolidContribution)
            .collect();
        solve_static_with(inner, u, load_steps, opts, &mut dyns).map_err(fem_err)
    })?;
    let d = PyDict::new(py);
    let its: Vec<usize> = rep.steps.iter().map(|s| s.iterations).collect();
    d.set_item("newton_iterations", its)?;
    d.set_item("solves_per_step", rep.solves_per_step)?;
    Ok(d)
}

/// A transient HHT-alpha integrator of a copy of ``model`` with copies of the
/// contact ``pairs`` (their current state), from ``u0`` (default: the model's
/// displacement) and ``v0`` (default 0). Read the pairs' results with
/// ``transient_contact_results(transient, k)``.
#[pyfunction]
#[pyo3(signature = (model, pairs, dt, alpha=-0.05, u0=None, v0=None, max_iterations=25,
    rtol=1e-10, line_search=true))]
#[allow(clippy::too_many_arguments)]
fn transient_with_contact(
    py: Python<'_>,
    model: &PySolidModel,
    pairs: Vec<PyRef<'_, PyContactPair>>,
    #[pyo3(from_py_with = crate::convert::real)] dt: f64,
    #[pyo3(from_py_with = crate::convert::real)] alpha: f64,
    u0: Option<&Bound<'_, PyAny>>,
    v0: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = crate::convert::non_negative)] max_iterations: usize,
    #[pyo3(from_py_with = crate::convert::real)] rtol: f64,
    #[pyo3(from_py_with = crate::convert::flag)] line_search: bool,
) -> PyResult<PySolidTransient> {
    let n = model.inner.n_dofs();
    let vec_of = |a: Option<&Bound<'_, PyAny>>, what: &str, default: &[f64]| match a {
        None => Ok(default.to_vec()),
        Some(obj) => {
            let a = crate::convert::f64_array(obj, what)?;
            let shape = a.shape().to_vec();
            let ok = (shape.len() == 2 && shape[0] * 2 == n && shape[1] == 2)
                || (shape.len() == 1 && shape[0] == n);
            if ok {
                Ok(a.as_array().iter().copied().collect::<Vec<f64>>())
            } else {
                Err(InputError::new_err(format!(
                    "{what} must have shape ({}, 2) or ({n},), got {shape:?}",
                    n / 2
                )))
            }
        }
    };
    let u = vec_of(u0, "u0", &model.displacement)?;
    let v = vec_of(v0, "v0", &vec![0.0; n])?;
    let mut opts = HhtOptions::new(alpha, dt);
    opts.newton = newton(max_iterations, rtol, line_search);
    let contributions: Vec<Box<dyn SolidContribution>> = pairs
        .iter()
        .map(|p| Box::new(p.inner.clone()) as Box<dyn SolidContribution>)
        .collect();
    let m = model.inner.clone();
    let state = SolidState {
        u,
        v,
        a: vec![0.0; n],
        t_s: 0.0,
    };
    let inner = interruptible(py, "transient_with_contact", move || {
        HhtIntegrator::with_contributions(m, state, opts, contributions).map_err(fem_err)
    })?;
    Ok(PySolidTransient::from_integrator(inner))
}

/// The results of contact pair ``k`` of a transient made by ``transient_with_contact``
/// (at its current state), as ``ContactPair.results`` gives them.
#[pyfunction]
#[pyo3(signature = (transient, k=0))]
fn transient_contact_results<'py>(
    py: Python<'py>,
    transient: &PySolidTransient,
    #[pyo3(from_py_with = crate::convert::non_negative)] k: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let it = transient.integrator();
    let n = it.contributions().len();
    let pair = it
        .contributions()
        .get(k)
        .and_then(|c| c.as_any().downcast_ref::<ContactPair>())
        .ok_or_else(|| {
            InputError::new_err(format!(
                "contact pair {k} does not exist (the transient has {n})"
            ))
        })?;
    results_dict(py, &pair.results(), it.model())
}

/// The pre-adduction of a case (paper, section 2.5): see
/// ``voxrs.Case.preadduction``.
#[pyfunction]
#[pyo3(signature = (case, load_steps=4))]
fn preadduction<'py>(
    py: Python<'py>,
    case: &PyCase,
    #[pyo3(from_py_with = crate::convert::non_negative)] load_steps: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let c = case.inner.clone();
    let p = interruptible(py, "the pre-adduction", move || {
        voxrs_phonation::preadduction::preadduction(&c, load_steps).map_err(phon_err)
    })?;
    let d = PyDict::new(py);
    let norm = |f: [f64; 2]| f[0].hypot(f[1]);
    d.set_item("contact_elements", p.contact_elements)?;
    d.set_item("medial_elements", p.medial_elements)?;
    d.set_item("contact_length_mm", p.contact_length_m * 1e3)?;
    d.set_item("max_contact_pressure_pa", p.max_contact_pressure_pa)?;
    d.set_item("left_force_n", norm(p.left_force_n_per_m))?;
    d.set_item("right_force_n", norm(p.right_force_n_per_m))?;
    d.set_item(
        "left_force_vector_n_per_m",
        (p.left_force_n_per_m[0], p.left_force_n_per_m[1]),
    )?;
    d.set_item(
        "right_force_vector_n_per_m",
        (p.right_force_n_per_m[0], p.right_force_n_per_m[1]),
    )?;
    d.set_item(
        "left_clamp_reaction_n_per_m",
        (
            p.left_clamp_reaction_n_per_m[0],
            p.left_clamp_reaction_n_per_m[1],
        ),
    )?;
    d.set_item(
        "right_clamp_reaction_n_per_m",
        (
            p.right_clamp_reaction_n_per_m[0],
            p.right_clamp_reaction_n_per_m[1],
        ),
    )?;
    d.set_item("newton_iterations", p.newton_iterations.clone())?;
    let n = p.displacement_m.len() / 2;
    d.set_item(
        "displacement_m",
        PyArray1::from_vec(py, p.displacement_m.clone()).reshape([n, 2])?,
    )?;
    let nc = p.cell_stress.len();
    let cauchy: Vec<f64> = p.cell_stress.iter().flat_map(|s| s.cauchy).collect();
    d.set_item(
        "cell_cauchy_stress_pa",
        PyArray1::from_vec(py, cauchy).reshape([nc, 4])?,
    )?;
    d.set_item("contact", results_dict(py, &p.contact, &p.model)?)?;
    // ready to continue: the pair with its committed state, the model at the state
    d.set_item(
        "pair",
        Py::new(
            py,
            PyContactPair {
                inner: p.pair.clone(),
            },
        )?,
    )?;
    d.set_item(
        "model",
        Py::new(
            py,
            PySolidModel::from_model(py, p.model.clone(), p.displacement_m.clone())?,
        )?,
    )?;
    Ok(d)
}

/// The simulated EGG (paper, section 2.6): the fraction of the ``total_elements``
/// medial elements in contact at each sample, smoothed by a Gaussian of standard
/// deviation ``sigma_s`` [s] for samples ``dt_s`` [s] apart (0: raw).
#[pyfunction]
#[pyo3(signature = (elements_in_contact, total_elements=24, dt_s=1e-4, sigma_s=2e-4))]
fn egg_signal<'py>(
    py: Python<'py>,
    #[pyo3(from_py_with = crate::convert::indices)] elements_in_contact: Vec<usize>,
    #[pyo3(from_py_with = crate::convert::non_negative)] total_elements: usize,
    #[pyo3(from_py_with = crate::convert::real)] dt_s: f64,
    #[pyo3(from_py_with = crate::convert::real)] sigma_s: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let e = voxrs_contact::egg_signal(&elements_in_contact, total_elements, dt_s, sigma_s)
        .map_err(contact_err)?;
    Ok(PyArray1::from_vec(py, e))
}

impl PySolidTransient {
    /// Wraps an integrator (with contributions) as a ``SolidTransient``.
    pub(crate) fn from_integrator(inner: HhtIntegrator) -> Self {
        PySolidTransient {
            inner,
            last_iterations: 0,
            history: Default::default(),
        }
    }
    /// The integrator.
    pub(crate) fn integrator(&self) -> &HhtIntegrator {
        &self.inner
    }
}

/// Registers the contact class and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyContactPair>()?;
    m.add_function(wrap_pyfunction!(static_solve_with_contact, m)?)?;
    m.add_function(wrap_pyfunction!(transient_with_contact, m)?)?;
    m.add_function(wrap_pyfunction!(transient_contact_results, m)?)?;
    m.add_function(wrap_pyfunction!(preadduction, m)?)?;
    m.add_function(wrap_pyfunction!(egg_signal, m)?)?;
    Ok(())
}
