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
    CheckpointError,
    InputError,
    "A checkpoint file that cannot be read or written, is damaged, or belongs to \
     another case, other options or another model; the message names what."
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
        FemError::Interrupted => pyo3::exceptions::PyKeyboardInterrupt::new_err(msg),
        FemError::Checkpoint(_) => CheckpointError::new_err(msg),
    }
}

/// Registers the exception classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("VoxrsError", py.get_type::<VoxrsError>())?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("MeshError", py.get_type::<MeshError>())?;
    m.add("CaseError", py.get_type::<CaseError>())?;
    m.add("CheckpointError", py.get_type::<CheckpointError>())?;
    m.add("SolverError", py.get_type::<SolverError>())?;
    m.add("ConvergenceError", py.get_type::<ConvergenceError>())?;
    let code = PyModule::from_code(
        py,
        NAMED_DICT,
        c"voxrs/_named_dict.py",
        c"voxrs._named_dict",
    )?;
    let class = code.getattr("make")?.call1((py.get_type::<MeshError>(),))?;
    m.add("_NamedDict", class)?;
    Ok(())
}

/// A dict of a mesh's named things (tags, node sets, regions) whose missing keys raise
/// `voxrs.MeshError` with the known names, like `Mesh.tag_nodes` does, not `KeyError`.
const NAMED_DICT: &std::ffi::CStr = c"
def make(MeshError):
    class NamedDict(dict):
        def __init__(self, what, items):
            super().__init__(items)
            self.what = what

        def __missing__(self, key):
            known = ', '.join(repr(k) for k in self) or 'none'
            raise MeshError(f'no {self.what} {key!r} in the mesh; known: {known}')

    NamedDict.__module__ = 'voxrs'
    NamedDict.__qualname__ = 'NamedDict'
    return NamedDict
";

/// `{name: value}` as a dict whose missing keys raise `voxrs.MeshError` (see `NAMED_DICT`).
pub fn named_dict<'py>(
    d: Bound<'py, pyo3::types::PyDict>,
    what: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let py = d.py();
    py.import("voxrs._core")?
        .getattr("_NamedDict")?
        .call1((what, d))
}
