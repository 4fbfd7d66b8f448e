//! `voxrs.MeshMotion`: the pseudo-elastic motion of a fluid mesh
//! (`voxrs_flow::mesh_motion`), with its quality check.
//!
//! Conversion only: displacements in, node positions out, errors to the voxrs
//! exception hierarchy.

use crate::convert::{f64_array, fmt_shape, i64_array};
use crate::errors::InputError;
use crate::flow::flow_err;
use crate::interrupt::interruptible;
use crate::mesh::PyMesh;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use voxrs_flow::mesh_motion::{MeshMotion, MeshMotionOptions};

/// `obj` as one `[x, y]` per mesh node (any lossless numeric array or list).
fn rows2(obj: &Bound<'_, PyAny>, what: &str, n: usize) -> PyResult<Vec<[f64; 2]>> {
    let a = f64_array(obj, what)?;
    let shape = a.shape().to_vec();
    if shape != [n, 2] {
        return Err(InputError::new_err(format!(
            "{what}: got an array of shape {}; allowed: shape ({n}, 2), one row per mesh node",
            fmt_shape(&shape)
        )));
    }
    let v = a.as_array();
    Ok((0..n).map(|i| [v[[i, 0]], v[[i, 1]]]).collect())
}

/// Pseudo-elastic motion of a fluid mesh: the mesh is a linear elastic solid on its
/// reference configuration (Young modulus per cell ``(A_mean / A_cell)**chi``,
/// ``chi = stiffening_exponent``); the displacements of the constrained nodes (by
/// default every boundary node) are prescribed and the interior follows. The operator
/// is factored once; each motion is one back-substitution. A motion that would bring
/// any cell's quality (min of area / reference area and, for quads, corner Jacobian /
/// area) below ``min_quality`` raises ``MeshError`` and moves nothing.
///
/// For large motions, ``rebase(x)`` (or ``rebase_if_distorted(x)`` with
/// ``rebase_quality > 0``) re-assembles the pseudo-solid on a deformed configuration
/// ``x``, usually the last accepted mesh; later motions are linearized about it.
#[pyclass(name = "MeshMotion", module = "voxrs._core")]
pub struct PyMeshMotion {
    inner: MeshMotion,
    n_nodes: usize,
}

#[pymethods]
impl PyMeshMotion {
    #[new]
    #[pyo3(signature = (mesh, constrained_nodes=None, stiffening_exponent=0.0, poisson_ratio=0.3, min_quality=0.02, rebase_quality=0.0))]
    fn new(
        py: Python<'_>,
        mesh: &PyMesh,
        constrained_nodes: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::real)] stiffening_exponent: f64,
        #[pyo3(from_py_with = crate::convert::real)] poisson_ratio: f64,
        #[pyo3(from_py_with = crate::convert::real)] min_quality: f64,
        #[pyo3(from_py_with = crate::convert::real)] rebase_quality: f64,
    ) -> PyResult<Self> {
        let nodes = match constrained_nodes {
            Some(obj) => {
                let what = "MeshMotion: constrained_nodes";
                let a = i64_array(obj, what)?;
                if a.shape().len() != 1 {
                    return Err(InputError::new_err(format!(
                        "{what}: got an array of shape {}; allowed: a 1-D array of node indices",
                        fmt_shape(a.shape())
                    )));
                }
                let mut out = Vec::with_capacity(a.len());
                for &n in a.as_array().iter() {
                    if n < 0 {
                        return Err(InputError::new_err(format!(
                            "constrained_nodes: node index {n} is negative"
                        )));
                    }
                    out.push(n as usize);
                }
                Some(out)
            }
            None => None,
        };
        let opts = MeshMotionOptions {
            stiffening_exponent,
            poisson_ratio,
            min_quality,
            rebase_quality,
        };
        let mesh = mesh.inner.clone();
        let n_nodes = mesh.n_nodes();
        let inner = interruptible(py, "MeshMotion", move || {
            MeshMotion::new(mesh, opts, nodes.as_deref()).map_err(flow_err)
        })?;
        Ok(PyMeshMotion { inner, n_nodes })
    }

    /// Indices of the nodes whose displacement is prescribed.
    #[getter]
    fn constrained_nodes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let v: Vec<i64> = self
            .inner
            .constrained_nodes()
            .iter()
            .map(|&n| n as i64)
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// Node positions [m], shape (n_nodes, 2), for the displacements ``u`` [m] of shape
    /// (n_nodes, 2) (only the rows of the constrained nodes are read). Raises
    /// ``MeshError`` if a cell would fall below ``min_quality``. With ``last`` (the
    /// last accepted positions) and rebasing enabled, a refused motion is tried once
    /// more rebased onto ``last``.
    #[pyo3(signature = (u, last=None))]
    fn positions<'py>(
        &mut self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
        last: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let u = rows2(u, "MeshMotion.positions: u", self.n_nodes)?;
        let last = match last {
            Some(x) => Some(rows2(x, "MeshMotion.positions: last", self.n_nodes)?),
            None => None,
        };
        let inner = &mut self.inner;
        let pos = interruptible(py, "MeshMotion.positions", move || {
            match &last {
                Some(x) => inner.positions_or_rebase(&u, x),
                None => inner.positions(&u),
            }
            .map_err(flow_err)
        })?;
        let flat: Vec<f64> = pos.iter().flat_map(|p| [p[0], p[1]]).collect();
        PyArray1::from_vec(py, flat).reshape([self.n_nodes, 2])
    }

    /// Makes the node positions ``x`` (n_nodes, 2) the base of later motions (the
    /// pseudo-solid is assembled and factored on them). Raises ``MeshError`` if a
    /// cell of ``x`` is inverted.
    fn rebase(&mut self, py: Python<'_>, x: &Bound<'_, PyAny>) -> PyResult<()> {
        let x = rows2(x, "MeshMotion.rebase: x", self.n_nodes)?;
        let inner = &mut self.inner;
        interruptible(py, "MeshMotion.rebase", move || {
            inner.rebase(&x).map_err(flow_err)
        })
    }

    /// Chooses the operator from the accepted mesh ``x`` (never when
    /// ``rebase_quality`` is 0): rebases onto ``x`` once a cell has lost more than
    /// ``rebase_quality`` of its base area or shape, and goes back to the reference
    /// operator once its motion keeps every cell within ``(1 + rebase_quality) / 2``
    /// of the reference (no drift over cycles). Returns whether the operator changed.
    fn rebase_if_distorted(&mut self, py: Python<'_>, x: &Bound<'_, PyAny>) -> PyResult<bool> {
        let x = rows2(x, "MeshMotion.rebase_if_distorted: x", self.n_nodes)?;
        let inner = &mut self.inner;
        interruptible(py, "MeshMotion.rebase_if_distorted", move || {
            inner.rebase_if_distorted(&x).map_err(flow_err)
        })
    }

    /// How many times the motion was rebased.
    #[getter]
    fn rebases(&self) -> usize {
        self.inner.rebases()
    }

    /// ``(cell, quality)`` of the worst cell at node positions ``x`` (n_nodes, 2).
    fn worst_cell(&self, x: &Bound<'_, PyAny>) -> PyResult<(usize, f64)> {
        let x = rows2(x, "MeshMotion.worst_cell: x", self.n_nodes)?;
        Ok(self.inner.worst_cell(&x))
    }
}

/// Registers the mesh-motion class.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyMeshMotion>()?;
    Ok(())
}
