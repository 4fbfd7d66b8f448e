//! `voxrs.MeshMotion`: the pseudo-elastic motion of a fluid mesh
//! (`voxrs_flow::mesh_motion`), with its quality check.
//!
//! Conversion only: displacements in, node positions out, errors to the voxrs
//! exception hierarchy.

use crate::flow::flow_err;
use crate::mesh::PyMesh;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::prelude::*;
use voxrs_flow::mesh_motion::{MeshMotion, MeshMotionOptions};

use crate::errors::InputError;

fn rows2(a: &PyReadonlyArray2<'_, f64>, what: &str, n: usize) -> PyResult<Vec<[f64; 2]>> {
    let a = a.as_array();
    if a.ncols() != 2 || a.nrows() != n {
        return Err(InputError::new_err(format!(
            "{what} must have shape ({n}, 2) (one row per mesh node), got ({}, {})",
            a.nrows(),
            a.ncols()
        )));
    }
    Ok(a.rows().into_iter().map(|r| [r[0], r[1]]).collect())
}

/// Pseudo-elastic motion of a fluid mesh: the mesh is a linear elastic solid on its
/// reference configuration (Young modulus per cell ``(A_mean / A_cell)**chi``,
/// ``chi = stiffening_exponent``); the displacements of the constrained nodes (by
/// default every boundary node) are prescribed and the interior follows. The operator
/// is factored once; each motion is one back-substitution. A motion that would bring
/// any cell's quality (min of area / reference area and, for quads, corner Jacobian /
/// area) below ``min_quality`` raises ``MeshError`` and moves nothing.
#[pyclass(name = "MeshMotion", module = "voxrs._core")]
pub struct PyMeshMotion {
    inner: MeshMotion,
    n_nodes: usize,
}

#[pymethods]
impl PyMeshMotion {
    #[new]
    #[pyo3(signature = (mesh, constrained_nodes=None, stiffening_exponent=0.0, poisson_ratio=0.3, min_quality=0.02))]
    fn new(
        py: Python<'_>,
        mesh: &PyMesh,
        constrained_nodes: Option<Vec<i64>>,
        stiffening_exponent: f64,
        poisson_ratio: f64,
        min_quality: f64,
    ) -> PyResult<Self> {
        let nodes = match constrained_nodes {
            Some(v) => {
                let mut out = Vec::with_capacity(v.len());
                for n in v {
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
        };
        let mesh = mesh.inner.clone();
        let n_nodes = mesh.n_nodes();
        let inner = py
            .detach(|| MeshMotion::new(mesh, opts, nodes.as_deref()))
            .map_err(flow_err)?;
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
    /// ``MeshError`` if a cell would fall below ``min_quality``.
    fn positions<'py>(
        &mut self,
        py: Python<'py>,
        u: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let u = rows2(&u, "displacements", self.n_nodes)?;
        let inner = &mut self.inner;
        let pos = py.detach(|| inner.positions(&u)).map_err(flow_err)?;
        let flat: Vec<f64> = pos.iter().flat_map(|p| [p[0], p[1]]).collect();
        PyArray1::from_vec(py, flat).reshape([self.n_nodes, 2])
    }

    /// ``(cell, quality)`` of the worst cell at node positions ``x`` (n_nodes, 2).
    fn worst_cell(&self, x: PyReadonlyArray2<'_, f64>) -> PyResult<(usize, f64)> {
        let x = rows2(&x, "positions", self.n_nodes)?;
        Ok(self.inner.worst_cell(&x))
    }
}

/// Registers the mesh-motion class.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyMeshMotion>()?;
    Ok(())
}
