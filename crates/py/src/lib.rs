//! The `voxrs._core` extension module. It converts types and errors and holds no
//! numerics: everything it exposes is implemented in the numeric crates.

mod errors;
mod mesh;
mod phonation;

use pyo3::prelude::*;

/// Number of threads used by assembly and the sparse solvers.
#[pyfunction]
fn num_threads() -> usize {
    voxrs_fem::assembly::current_num_threads()
}

/// Sets the number of threads once, before any parallel work.
#[pyfunction]
fn set_num_threads(n: usize) -> PyResult<()> {
    voxrs_fem::assembly::init_thread_pool(n).map_err(errors::fem_err)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_class::<mesh::PyMesh>()?;
    m.add_function(wrap_pyfunction!(num_threads, m)?)?;
    m.add_function(wrap_pyfunction!(set_num_threads, m)?)?;
    phonation::register(m)?;
    Ok(())
}
