//! The `voxrs._core` extension module. It converts types and errors and holds no
//! numerics: everything it exposes is implemented in the numeric crates.

mod contact;
mod convert;
mod errors;
mod flow;
mod interrupt;
mod mesh;
mod mesh_motion;
mod phonation;
mod simulation;
mod solid;

use pyo3::prelude::*;

/// Number of threads used by assembly and the sparse solvers.
#[pyfunction]
fn num_threads() -> usize {
    voxrs_fem::assembly::current_num_threads()
}

/// Sets the number of threads once, before any parallel work.
#[pyfunction]
fn set_num_threads(n: &Bound<'_, PyAny>) -> PyResult<()> {
    let n = convert::count(n, "set_num_threads: n", 1, 1024)?;
    voxrs_fem::assembly::init_thread_pool(n).map_err(errors::fem_err)
}

/// Runs the core benchmark (`voxrs_fem::bench::fluid_like_system`) and returns its timings
/// and the matrix in CSC form: `(timings: dict, col_ptr, row_idx, values, rhs)`.
#[pyfunction]
#[pyo3(signature = (nx=220, ny=50, repeats=3))]
#[allow(clippy::type_complexity)]
fn bench_fem_core<'py>(
    py: Python<'py>,
    #[pyo3(from_py_with = crate::convert::non_negative)] nx: usize,
    #[pyo3(from_py_with = crate::convert::non_negative)] ny: usize,
    #[pyo3(from_py_with = crate::convert::non_negative)] repeats: usize,
) -> PyResult<(
    Bound<'py, pyo3::types::PyDict>,
    Bound<'py, numpy::PyArray1<i64>>,
    Bound<'py, numpy::PyArray1<i64>>,
    Bound<'py, numpy::PyArray1<f64>>,
    Bound<'py, numpy::PyArray1<f64>>,
)> {
    let (t, a, rhs) = interrupt::interruptible(py, "the core benchmark", || {
        voxrs_fem::bench::fluid_like_system(nx, ny, repeats).map_err(errors::fem_err)
    })?;
    let d = pyo3::types::PyDict::new(py);
    d.set_item("n_cells", t.n_cells)?;
    d.set_item("n_dofs", t.n_dofs)?;
    d.set_item("nnz", t.nnz)?;
    d.set_item("pattern_build_s", t.pattern_build_s)?;
    d.set_item("assembly_s", t.assembly_s)?;
    d.set_item("symbolic_lu_s", t.symbolic_lu_s)?;
    d.set_item("refactor_lu_s", t.refactor_lu_s)?;
    d.set_item("solve_s", t.solve_s)?;
    d.set_item("relative_residual", t.relative_residual)?;
    d.set_item("threads", voxrs_fem::assembly::current_num_threads())?;
    let cp: Vec<i64> = a.pattern.col_ptr().iter().map(|&x| x as i64).collect();
    let ri: Vec<i64> = a.pattern.row_idx().iter().map(|&x| x as i64).collect();
    Ok((
        d,
        numpy::PyArray1::from_vec(py, cp),
        numpy::PyArray1::from_vec(py, ri),
        numpy::PyArray1::from_vec(py, a.values),
        numpy::PyArray1::from_vec(py, rhs),
    ))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("__commit__", env!("VOXRS_COMMIT"))?;
    // Load numpy's C API now, inside the import: loaded lazily on the first array, an
    // import interrupted by Ctrl-C there would surface as a panic of rust-numpy.
    let _ = numpy::PyArray1::<f64>::zeros(m.py(), 0, false);
    errors::register(m)?;
    m.add_class::<mesh::PyMesh>()?;
    flow::register(m)?;
    mesh_motion::register(m)?;
    m.add_function(wrap_pyfunction!(num_threads, m)?)?;
    m.add_function(wrap_pyfunction!(set_num_threads, m)?)?;
    m.add_function(wrap_pyfunction!(bench_fem_core, m)?)?;
    solid::register(m)?;
    phonation::register(m)?;
    contact::register(m)?;
    simulation::register(m)?;
    Ok(())
}
