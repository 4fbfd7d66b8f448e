//! `voxrs.Mesh`: a validated mesh with cached read-only numpy arrays.

use crate::convert::{check_shape, count, f64_array, i64_array};
use crate::errors::{fem_err, named_dict, InputError};
use crate::interrupt::interruptible;
use numpy::ndarray::Ix2;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::Arc;
use voxrs_fem::mesh::{structured_rectangle, CellKind, Mesh};

/// A 2D mesh of tri3/quad4 (or tri6/quad9) cells with regions, tagged boundary edges
/// and node sets.
///
/// Arrays (``nodes``, ``cells``, ...) are read-only views held by the Mesh object.
#[pyclass(name = "Mesh", module = "voxrs._core", frozen)]
pub struct PyMesh {
    pub inner: Arc<Mesh>,
    nodes: Py<PyArray2<f64>>,
    cells: Py<PyArray2<i64>>,
    cell_types: Py<PyArray1<u8>>,
    regions: Py<PyArray1<u32>>,
}

/// Marks a freshly built array read-only (it is a view of the mesh's data).
pub fn readonly<'py, T>(a: Bound<'py, T>) -> PyResult<Bound<'py, T>> {
    let kw = PyDict::new(a.py());
    kw.set_item("write", false)?;
    a.as_any().call_method("setflags", (), Some(&kw))?;
    Ok(a)
}

impl PyMesh {
    /// Wraps a core mesh, building its cached arrays.
    pub fn from_mesh(py: Python<'_>, mesh: Mesh) -> PyResult<Self> {
        let n = mesh.n_nodes();
        let flat: Vec<f64> = mesh.nodes().iter().flat_map(|p| [p[0], p[1]]).collect();
        let nodes = readonly(PyArray1::from_vec(py, flat).reshape([n, 2])?)?;
        let nc = mesh.n_cells();
        // 4 columns for linear meshes (as before); 6 or 9 when quadratic cells exist.
        let width = mesh
            .cell_kinds()
            .iter()
            .map(|k| k.n_nodes())
            .max()
            .unwrap_or(4)
            .max(4);
        let mut cells = vec![-1i64; nc * width];
        for c in 0..nc {
            for (k, &v) in mesh.cell(c).iter().enumerate() {
                cells[c * width + k] = v as i64;
            }
        }
        let cells = readonly(PyArray1::from_vec(py, cells).reshape([nc, width])?)?;
        let types: Vec<u8> = mesh.cell_kinds().iter().map(|k| k.vtk_id()).collect();
        let cell_types = readonly(PyArray1::from_vec(py, types))?;
        let regions = readonly(PyArray1::from_vec(py, mesh.regions().to_vec()))?;
        Ok(PyMesh {
            inner: Arc::new(mesh),
            nodes: nodes.unbind(),
            cells: cells.unbind(),
            cell_types: cell_types.unbind(),
            regions: regions.unbind(),
        })
    }
}

/// `Mesh::curve_tag` with a Python projection (its exceptions are passed on).
fn curve(m: &Mesh, tag: &str, project: &Bound<'_, PyAny>) -> PyResult<Mesh> {
    if !project.is_callable() {
        return Err(InputError::new_err(format!(
            "curving tag `{tag}`: the projection must be a callable project(x, y) -> (x', y')"
        )));
    }
    let mut raised: Option<PyErr> = None;
    let out = m.curve_tag(tag, |x| {
        let out = project.call1((x[0], x[1])).and_then(|r| {
            r.extract::<(f64, f64)>().map_err(|_| {
                InputError::new_err(format!(
                    "curving tag `{tag}`: project({}, {}) returned {r}; allowed: two numbers (x', y')",
                    x[0], x[1]
                ))
            })
        });
        match out {
            Ok((a, b)) => Ok([a, b]),
            Err(e) => {
                let msg = format!("the projection of ({}, {}) on tag `{tag}` failed: {e}", x[0], x[1]);
                raised = Some(e);
                Err(voxrs_fem::FemError::InvalidInput(msg))
            }
        }
    });
    match (out, raised) {
        (Ok(m), _) => Ok(m),
        (Err(_), Some(e)) => Err(e),
        (Err(e), None) => Err(fem_err(e)),
    }
}

#[pymethods]
impl PyMesh {
    /// Builds a mesh from ``nodes`` (n x 2, metres), ``cells`` (m x 3 or m x 4, or
    /// m x 4 with -1 padding for triangles; quadratic cells: 6 (tri6) or 9 (quad9)
    /// nodes, corners first, then mid-edge nodes, then the quad9 centre, -1 padded) and
    /// ``regions`` (m ids, default 0).
    #[new]
    #[pyo3(signature = (nodes, cells, regions=None))]
    fn new(
        py: Python<'_>,
        nodes: &Bound<'_, PyAny>,
        cells: &Bound<'_, PyAny>,
        regions: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let nodes = f64_array(nodes, "Mesh: nodes")?;
        check_shape(&nodes, "Mesh: nodes", "(n_nodes, 2)", 2, Some(&[2]))?;
        let na = nodes
            .as_array()
            .into_dimensionality::<Ix2>()
            .map_err(|e| InputError::new_err(e.to_string()))?;
        if let Some(bad) = na.iter().position(|v| !v.is_finite()) {
            return Err(InputError::new_err(format!(
                "Mesh: nodes: coordinate {} of node {} is {}; allowed: finite numbers",
                bad % 2,
                bad / 2,
                na.iter().nth(bad).copied().unwrap_or(f64::NAN)
            )));
        }
        let pts: Vec<[f64; 2]> = na.rows().into_iter().map(|r| [r[0], r[1]]).collect();
        let cells = i64_array(cells, "Mesh: cells")?;
        check_shape(
            &cells,
            "Mesh: cells",
            "(n_cells, 3, 4, 6 or 9), -1 padded",
            2,
            Some(&[3, 4, 6, 9]),
        )?;
        let ca = cells
            .as_array()
            .into_dimensionality::<Ix2>()
            .map_err(|e| InputError::new_err(e.to_string()))?;
        let mut list = Vec::with_capacity(ca.shape()[0]);
        for (i, r) in ca.rows().into_iter().enumerate() {
            let v: Vec<i64> = r.iter().copied().filter(|&x| x >= 0).collect();
            if v.len() != r.len() && r.iter().take(v.len()).any(|&x| x < 0) {
                return Err(InputError::new_err(format!(
                    "Mesh: cells: row {i} has -1 padding before a node index; allowed: -1 only at the end of a row"
                )));
            }
            let kind = match v.len() {
                3 => CellKind::Tri3,
                4 => CellKind::Quad4,
                6 => CellKind::Tri6,
                9 => CellKind::Quad9,
                k => {
                    return Err(InputError::new_err(format!(
                        "Mesh: cells: row {i} has {k} node indices; allowed: 3, 4, 6 or 9 (tri3, quad4, tri6, quad9)"
                    )))
                }
            };
            list.push((kind, v.iter().map(|&x| x as usize).collect::<Vec<_>>()));
        }
        let regs: Vec<u32> = match regions {
            Some(r) => {
                let r = i64_array(r, "Mesh: regions")?;
                check_shape(&r, "Mesh: regions", "(n_cells,)", 1, None)?;
                let r = r.as_array();
                let mut out = Vec::with_capacity(r.len());
                for (i, &x) in r.iter().enumerate() {
                    if x < 0 || x > u32::MAX as i64 {
                        return Err(InputError::new_err(format!(
                            "Mesh: regions: got {x} for cell {i}; allowed: integers from 0 to {}",
                            u32::MAX
                        )));
                    }
                    out.push(x as u32);
                }
                out
            }
            None => vec![0; list.len()],
        };
        let mesh = Mesh::new(pts, &list, regs).map_err(fem_err)?;
        PyMesh::from_mesh(py, mesh)
    }

    /// A structured ``nx`` x ``ny`` mesh of a rectangle with sides tagged
    /// ``left``, ``right``, ``bottom``, ``top``; ``kind`` is ``"quad"``, ``"tri"``,
    /// ``"quad9"`` or ``"tri6"``.
    #[staticmethod]
    #[pyo3(signature = (nx, ny, origin=(0.0, 0.0), size=(1.0, 1.0), kind="quad".to_string()))]
    fn rectangle(
        py: Python<'_>,
        nx: &Bound<'_, PyAny>,
        ny: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::real_pair)] origin: (f64, f64),
        #[pyo3(from_py_with = crate::convert::real_pair)] size: (f64, f64),
        #[pyo3(from_py_with = crate::convert::text)] kind: String,
    ) -> PyResult<Self> {
        let k = match kind.as_str() {
            "quad" => CellKind::Quad4,
            "tri" => CellKind::Tri3,
            "quad9" => CellKind::Quad9,
            "tri6" => CellKind::Tri6,
            other => {
                return Err(InputError::new_err(format!(
                    "Mesh.rectangle: kind: got '{other}'; allowed: 'quad', 'tri', 'quad9', 'tri6'"
                )))
            }
        };
        let max = voxrs_fem::mesh::MAX_RECTANGLE_CELLS;
        let nx = count(nx, "Mesh.rectangle: nx", 1, max)?;
        let ny = count(ny, "Mesh.rectangle: ny", 1, max)?;
        let m = interruptible(py, "Mesh.rectangle", || {
            structured_rectangle(nx, ny, [origin.0, origin.1], [size.0, size.1], k).map_err(fem_err)
        })?;
        PyMesh::from_mesh(py, m)
    }

    /// Node coordinates, shape (n_nodes, 2), metres.
    #[getter]
    fn nodes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.nodes.bind(py).clone()
    }
    /// Cell connectivity, shape (n_cells, 4) (linear meshes; triangles are padded
    /// with -1), or (n_cells, 6 or 9) when the mesh has quadratic cells.
    #[getter]
    fn cells<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        self.cells.bind(py).clone()
    }
    /// VTK cell type of each cell (5 = triangle, 9 = quad, 22 = tri6, 28 = quad9).
    #[getter]
    fn cell_types<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u8>> {
        self.cell_types.bind(py).clone()
    }
    /// Region id of each cell.
    #[getter]
    fn regions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        self.regions.bind(py).clone()
    }
    /// Region names by id.
    #[getter]
    fn region_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = PyDict::new(py);
        for (k, v) in self.inner.region_names() {
            d.set_item(*k, v)?;
        }
        named_dict(d, "region id")
    }
    /// Boundary tag names.
    #[getter]
    fn tag_names(&self) -> Vec<String> {
        self.inner.tag_names().to_vec()
    }
    /// Tagged boundary edges by tag: ``{name: array (k, 2) of node pairs}``, oriented with
    /// the domain on the left.
    #[getter]
    fn tags<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = PyDict::new(py);
        for name in self.inner.tag_names() {
            let e = self.inner.edges_with_tag(name).map_err(fem_err)?;
            let flat: Vec<i64> = e
                .iter()
                .flat_map(|x| [x.nodes[0] as i64, x.nodes[1] as i64])
                .collect();
            let arr = readonly(PyArray1::from_vec(py, flat).reshape([e.len(), 2])?)?;
            d.set_item(name, arr)?;
        }
        named_dict(d, "boundary tag")
    }
    /// Nodes on the edges of boundary tag ``name`` (sorted).
    fn tag_nodes<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::text)] name: String,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let n = self.inner.tag_nodes(&name).map_err(fem_err)?;
        Ok(PyArray1::from_vec(
            py,
            n.into_iter().map(|x| x as i64).collect(),
        ))
    }
    /// Named node sets: ``{name: array of node indices}``.
    #[getter]
    fn node_sets<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = PyDict::new(py);
        for (k, v) in self.inner.node_sets() {
            d.set_item(
                k,
                PyArray1::from_vec(py, v.iter().map(|&x| x as i64).collect()),
            )?;
        }
        named_dict(d, "node set")
    }
    /// Number of nodes.
    #[getter]
    fn n_nodes(&self) -> usize {
        self.inner.n_nodes()
    }
    /// Number of cells.
    #[getter]
    fn n_cells(&self) -> usize {
        self.inner.n_cells()
    }
    /// Total area (m^2).
    fn area(&self) -> f64 {
        self.inner.area()
    }
    /// The straight-sided quadratic mesh (tri3 -> tri6, quad4 -> quad9) on the same
    /// corners: mid nodes at edge midpoints, quad9 centres at the corner mean; corner
    /// indices, regions, tags and node sets kept (see the core's ``Mesh::to_quadratic``).
    ///
    /// ``curved``: a dict ``{tag: project}`` with ``project(x, y) -> (x', y')`` the
    /// projection onto the curve the tag approximates (a circle of centre ``c`` and
    /// radius ``r``: ``c + r (p - c)/|p - c|``): the mid nodes of that tag's edges are
    /// put on the curve and the quad9 centres next to them follow (see
    /// :meth:`curve_boundary`).
    #[pyo3(signature = (curved=None))]
    fn to_quadratic(&self, py: Python<'_>, curved: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut m = self.inner.to_quadratic().map_err(fem_err)?;
        if let Some(d) = curved {
            for (k, f) in d.iter() {
                let tag: String = k.extract().map_err(|_| {
                    InputError::new_err(format!(
                        "Mesh.to_quadratic: curved: key {k} is not a tag name (str)"
                    ))
                })?;
                m = curve(&m, &tag, &f)?;
            }
        }
        PyMesh::from_mesh(py, m)
    }
    /// A new mesh with the mid nodes of the quadratic edges tagged ``tag`` moved to
    /// ``project(x, y) -> (x', y')`` (the curve the tag approximates) and the centres
    /// of the quad9 cells on them moved to the transfinite blend of their edges. Raises
    /// ``MeshError`` naming the cell if one would fold, ``InputError`` if ``project``
    /// does not return two finite numbers.
    fn curve_boundary(
        &self,
        py: Python<'_>,
        #[pyo3(from_py_with = crate::convert::text)] tag: String,
        project: Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let m = curve(&self.inner, &tag, &project)?;
        PyMesh::from_mesh(py, m)
    }
    /// A new mesh with the node coordinates ``nodes`` (shape ``(n_nodes, 2)``) and the
    /// same cells, tags and node sets; raises ``MeshError`` naming the first cell that
    /// would be inverted, degenerate or (quadratic cells) folded.
    fn with_nodes(&self, py: Python<'_>, nodes: &Bound<'_, PyAny>) -> PyResult<Self> {
        let what = "Mesh.with_nodes: nodes";
        let a = f64_array(nodes, what)?;
        check_shape(&a, what, "(n_nodes, 2)", 2, Some(&[2]))?;
        let a = a
            .as_array()
            .into_dimensionality::<Ix2>()
            .map_err(|e| InputError::new_err(e.to_string()))?;
        if let Some(bad) = a.iter().position(|v| !v.is_finite()) {
            return Err(InputError::new_err(format!(
                "{what}: coordinate {} of node {} is not finite; allowed: finite numbers",
                bad % 2,
                bad / 2
            )));
        }
        let pts: Vec<[f64; 2]> = a.rows().into_iter().map(|r| [r[0], r[1]]).collect();
        let mut m = (*self.inner).clone();
        m.set_nodes(pts).map_err(fem_err)?;
        PyMesh::from_mesh(py, m)
    }
    /// Per-cell quality: array (n_cells, 2) of (edge aspect ratio, minimum angle in degrees).
    fn quality<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.inner.n_cells();
        let flat: Vec<f64> = (0..n)
            .flat_map(|c| {
                let (a, b) = self.inner.cell_quality(c);
                [a, b]
            })
            .collect();
        PyArray1::from_vec(py, flat).reshape([n, 2])
    }
    /// A new mesh with tag ``name`` added on the exterior edges whose midpoint satisfies
    /// ``predicate(x, y) -> bool``.
    fn with_boundary_tag(
        &self,
        py: Python<'_>,
        #[pyo3(from_py_with = crate::convert::text)] name: String,
        predicate: Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let mut m = (*self.inner).clone();
        let faces = m.exterior_faces();
        let mut sel = Vec::new();
        for f in faces {
            let (p, q) = (m.node(f.nodes[0]), m.node(f.nodes[1]));
            let hit: bool = predicate
                .call1(((p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0))?
                .is_truthy()?;
            if hit {
                sel.push(f.nodes);
            }
        }
        m.add_tagged_edges(&name, &sel).map_err(fem_err)?;
        PyMesh::from_mesh(py, m)
    }
    fn __repr__(&self) -> String {
        format!(
            "Mesh(n_nodes={}, n_cells={}, regions={:?}, tags={:?})",
            self.inner.n_nodes(),
            self.inner.n_cells(),
            self.inner.region_ids(),
            self.inner.tag_names()
        )
    }
    /// Names of the node sets.
    fn node_set_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.inner.node_sets().keys())
    }
}
