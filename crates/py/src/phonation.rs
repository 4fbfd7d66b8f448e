//! Bindings of the phonation crate: case loading (validation errors become
//! `voxrs.CaseError`), the built-in meshes as `voxrs.Mesh`, probes, and the modal
//! analyses of fold and tract. Conversion only; the numerics are in Rust crates.

use crate::convert::count;
use crate::errors::{fem_err, CaseError, InputError, MeshError};
use crate::interrupt::interruptible_owned;
use crate::mesh::PyMesh;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use voxrs_phonation::case::{Case, MODAL_COUNT_RANGE};
use voxrs_phonation::modal::{fold_frequencies_of_mesh, tract_formants_of_mesh};
use voxrs_phonation::model::PhonationModel;
use voxrs_phonation::PhonationError;

/// Converts a phonation error into the matching Python exception.
pub fn phon_err(e: PhonationError) -> PyErr {
    match e {
        PhonationError::Field { .. } | PhonationError::Parse { .. } => {
            CaseError::new_err(e.to_string())
        }
        PhonationError::Io { .. } => CaseError::new_err(e.to_string()),
        PhonationError::Geometry(_) => MeshError::new_err(e.to_string()),
        PhonationError::Fem(f) => fem_err(f),
    }
}

/// Runs `f` on its own data so that Ctrl-C stops it within about a second and no panic
/// crosses into Python (`what` names it in the message of a panic).
fn guarded<T: Send + 'static>(
    py: Python<'_>,
    what: &str,
    f: impl FnOnce() -> Result<T, PhonationError> + Send + 'static,
) -> PyResult<T> {
    interruptible_owned(py, what, f, phon_err)
}

/// A validated case file (the Rust side of ``voxrs.load_case``).
#[pyclass(name = "CaseData", module = "voxrs._core", frozen)]
pub struct PyCase {
    pub inner: Case,
}

#[pymethods]
impl PyCase {
    /// Reads and validates the case file at ``path``.
    #[staticmethod]
    fn load(#[pyo3(from_py_with = crate::convert::text)] path: String) -> PyResult<Self> {
        Ok(PyCase {
            inner: Case::load(&path).map_err(phon_err)?,
        })
    }
    /// Parses and validates case text; ``base_dir`` resolves relative paths.
    #[staticmethod]
    #[pyo3(signature = (text, origin="<string>".to_string(), base_dir="".to_string()))]
    fn parse(
        #[pyo3(from_py_with = crate::convert::text)] text: String,
        #[pyo3(from_py_with = crate::convert::text)] origin: String,
        #[pyo3(from_py_with = crate::convert::text)] base_dir: String,
    ) -> PyResult<Self> {
        Ok(PyCase {
            inner: Case::parse(&text, &origin, &base_dir).map_err(phon_err)?,
        })
    }
    /// The case as TOML text.
    fn to_toml(&self) -> PyResult<String> {
        self.inner.to_toml().map_err(phon_err)
    }
    /// Name of the case.
    #[getter]
    fn name(&self) -> String {
        self.inner.case.name.clone()
    }
    /// Gmsh files replacing the built-in geometry, ``(folds, air)`` resolved against
    /// the case's directory, or ``None``.
    #[getter]
    fn mesh_files(&self) -> Option<(String, String)> {
        self.inner
            .geometry
            .mesh_files
            .as_ref()
            .map(|m| (self.inner.resolve(&m.folds), self.inner.resolve(&m.air)))
    }
    /// Speed of sound of the air, m/s.
    #[getter]
    fn sound_speed_m_s(&self) -> f64 {
        self.inner.air.sound_speed_m_s
    }
    /// Number of fold modes and formants the case asks for.
    #[getter]
    fn modal_counts(&self) -> (usize, usize) {
        (
            self.inner.output.fold_modes as usize,
            self.inner.output.formants as usize,
        )
    }
}

/// The built-in meshes of a case: a dict with ``folds`` (both folds), ``left_fold``,
/// ``air`` (``voxrs.Mesh`` each) and ``probes`` (``{name: (x, y)}`` in metres).
#[pyfunction]
fn build_phonation_meshes<'py>(py: Python<'py>, case: &PyCase) -> PyResult<Bound<'py, PyDict>> {
    let case = case.inner.clone();
    let model = guarded(py, "meshing", move || PhonationModel::build(&case))?;
    let d = PyDict::new(py);
    let probes = PyDict::new(py);
    for p in &model.air.probes {
        probes.set_item(&p.name, (p.point[0], p.point[1]))?;
    }
    d.set_item("probes", probes)?;
    d.set_item("folds", Py::new(py, PyMesh::from_mesh(py, model.folds)?)?)?;
    d.set_item(
        "left_fold",
        Py::new(py, PyMesh::from_mesh(py, model.left_fold.mesh)?)?,
    )?;
    d.set_item("air", Py::new(py, PyMesh::from_mesh(py, model.air.mesh)?)?)?;
    Ok(d)
}

/// The lowest ``n`` natural frequencies (Hz) of a fold mesh (regions 1-4 =
/// epithelium, SLP, ligament, muscle; a tag ending in ``clamped``) with the case's
/// layer materials.
#[pyfunction]
fn fold_frequencies(
    py: Python<'_>,
    mesh: &PyMesh,
    case: &PyCase,
    n: &Bound<'_, PyAny>,
) -> PyResult<Vec<f64>> {
    let (lo, hi) = MODAL_COUNT_RANGE;
    let n = count(
        n,
        "fold_frequencies: n (fold modes)",
        lo as usize,
        hi as usize,
    )?;
    let mats = case.inner.layer_materials();
    let m = mesh.inner.clone();
    guarded(py, "the fold modal analysis", move || {
        fold_frequencies_of_mesh(&m, &mats, n)
    })
}

/// The lowest ``n`` formants (Hz) of an air mesh (its ``supraglottal`` region if it
/// has one; ``p = 0`` on the ``outlet`` tag) at the case's sound speed.
#[pyfunction]
fn tract_formants(
    py: Python<'_>,
    mesh: &PyMesh,
    case: &PyCase,
    n: &Bound<'_, PyAny>,
) -> PyResult<Vec<f64>> {
    let (lo, hi) = MODAL_COUNT_RANGE;
    let n = count(n, "tract_formants: n (formants)", lo as usize, hi as usize)?;
    let c = case.inner.air.sound_speed_m_s;
    let m = mesh.inner.clone();
    guarded(py, "the tract modal analysis", move || {
        tract_formants_of_mesh(&m, c, n)
    })
}

/// 1D chain-matrix resonances (Hz, below ``f_max_hz``) of tube sections closed at the
/// first and open (p = 0) at the last.
#[pyfunction]
#[pyo3(signature = (lengths_m, areas, sound_speed_m_s, f_max_hz=5000.0))]
fn tube_resonances(
    #[pyo3(from_py_with = crate::convert::reals)] lengths_m: Vec<f64>,
    #[pyo3(from_py_with = crate::convert::reals)] areas: Vec<f64>,
    #[pyo3(from_py_with = crate::convert::real)] sound_speed_m_s: f64,
    #[pyo3(from_py_with = crate::convert::real)] f_max_hz: f64,
) -> PyResult<Vec<f64>> {
    if lengths_m.len() != areas.len() || lengths_m.is_empty() {
        return Err(InputError::new_err(format!(
            "{} lengths and {} areas given; need the same positive number",
            lengths_m.len(),
            areas.len()
        )));
    }
    if lengths_m
        .iter()
        .chain(&areas)
        .any(|v| !(v.is_finite() && *v > 0.0))
        || sound_speed_m_s.is_nan()
        || sound_speed_m_s <= 0.0
    {
        return Err(InputError::new_err(
            "lengths, areas and the sound speed must be positive numbers",
        ));
    }
    Ok(voxrs_phonation::tube1d::resonances(
        &lengths_m,
        &areas,
        sound_speed_m_s,
        f_max_hz,
    ))
}

/// Registers the phonation classes and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCase>()?;
    m.add("MODAL_COUNT_RANGE", MODAL_COUNT_RANGE)?;
    m.add_function(wrap_pyfunction!(build_phonation_meshes, m)?)?;
    m.add_function(wrap_pyfunction!(fold_frequencies, m)?)?;
    m.add_function(wrap_pyfunction!(tract_formants, m)?)?;
    m.add_function(wrap_pyfunction!(tube_resonances, m)?)?;
    Ok(())
}
