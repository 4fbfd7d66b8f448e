//! The voxrs exception hierarchy and the conversion of Rust errors into it.
//!
//! `VoxrsError` is the base; each failure class has a subclass so that users can
//! catch what they can handle (bad input, a solver that diverged) and let the rest
//! propagate. Every Rust error crossing into Python goes through `fem_err` (or the
//! crate-specific converters beside it); nothing panics across the boundary.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use voxrs_fem::FemError;

create_exception!(
    voxrs,
    VoxrsError,
    PyException,
    "Base class of every voxrs error."
);
create_exception!(
    voxrs,
    InputError,
    VoxrsError,
    "Invalid input: a value, size or option out of range."
);
create_exception!(
    voxrs,
    MeshError,
    InputError,
    "A mesh that fails validation (inverted cell, unused node, bad tag)."
);
create_exception!(
    voxrs,
    CaseError,
    InputError,
    "A case file that fails validation; the message names the field."
);
create_exception!(
    voxrs,
    SolverError,
    VoxrsError,
    "A numerical solver failed (singular matrix, no convergence)."
);
create_exception!(
    voxrs,
    ConvergenceError,
    SolverError,
    "A nonlinear or eigen solver did not converge; see the residual history."
);

/// Converts a core error into the matching Python exception.
pub fn fem_err(e: FemError) -> PyErr {
    let msg = e.to_string();
    match e {
        FemError::InvalidMesh(_) | FemError::BadCell { .. } => MeshError::new_err(msg),
        FemError::InvalidInput(_) => InputError::new_err(msg),
        FemError::LinearSolver(_) => SolverError::new_err(msg),
        FemError::NewtonDiverged { .. } | FemError::Eigen(_) => ConvergenceError::new_err(msg),
    }
}

/// Registers the exception classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("VoxrsError", py.get_type::<VoxrsError>())?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("MeshError", py.get_type::<MeshError>())?;
    m.add("CaseError", py.get_type::<CaseError>())?;
    m.add("SolverError", py.get_type::<SolverError>())?;
    m.add("ConvergenceError", py.get_type::<ConvergenceError>())?;
    Ok(())
}
