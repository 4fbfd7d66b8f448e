//! Unstructured 2D meshes of mixed cells (tri3, quad4, tri6, quad9).
//!
//! A [`Mesh`] holds node coordinates, cells in a flat connectivity array with a
//! region id each, boundary edges grouped by named tags, and named node sets.
//! Every constructor and mutator validates what it is given, so a `Mesh` that
//! exists is usable: cells are counter-clockwise with a positive Jacobian at
//! every corner, every node is used, every tagged edge is a face of a cell.
//! Errors name the offending cell, edge or node by index.
//!
//! Quadratic cells (tri6, quad9) list their corners first, then one node per edge
//! in the order of [`CellKind::local_edges`], then (quad9) the centre. A boundary
//! edge is still stored by its two corners; [`Mesh::edge_nodes`] adds the mid node.
//! [`Mesh::to_quadratic`] turns a linear mesh into a straight-sided quadratic one.

mod generate;

pub use generate::{distort_interior, structured_rectangle, MAX_RECTANGLE_CELLS};

use crate::error::{FemError, Result};
use std::collections::{BTreeMap, HashMap};

/// The kind of a 2D cell. Node ordering is counter-clockwise, corners first; quadratic
/// cells then list the mid-edge nodes in the order of [`CellKind::local_edges`]
/// (edge k from corner k to corner k+1), then (quad9) the centre node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CellKind {
    /// Linear triangle, 3 nodes.
    Tri3,
    /// Bilinear quadrilateral, 4 nodes.
    Quad4,
    /// Quadratic triangle, 6 nodes (3 corners, 3 mid-edge).
    Tri6,
    /// Biquadratic quadrilateral, 9 nodes (4 corners, 4 mid-edge, centre).
    Quad9,
}

impl CellKind {
    /// Number of nodes of the cell.
    pub fn n_nodes(self) -> usize {
        match self {
            CellKind::Tri3 => 3,
            CellKind::Quad4 => 4,
            CellKind::Tri6 => 6,
            CellKind::Quad9 => 9,
        }
    }
    /// Number of corner nodes (the first `n_corners` nodes of the cell).
    pub fn n_corners(self) -> usize {
        match self {
            CellKind::Tri3 | CellKind::Tri6 => 3,
            CellKind::Quad4 | CellKind::Quad9 => 4,
        }
    }
    /// Local corner indices of each edge, counter-clockwise.
    pub fn local_edges(self) -> &'static [[usize; 2]] {
        match self {
            CellKind::Tri3 | CellKind::Tri6 => &[[0, 1], [1, 2], [2, 0]],
            CellKind::Quad4 | CellKind::Quad9 => &[[0, 1], [1, 2], [2, 3], [3, 0]],
        }
    }
    /// Local index of the mid node of edge `k` (quadratic cells), `None` for linear
    /// cells or an edge index out of range.
    pub fn edge_mid_node(self, k: usize) -> Option<usize> {
        let nc = self.n_corners();
        (self.is_quadratic() && k < nc).then_some(nc + k)
    }
    /// Polynomial degree of the cell's basis (1 or 2).
    pub fn order(self) -> usize {
        if self.is_quadratic() {
            2
        } else {
            1
        }
    }
    /// Whether the cell is quadratic (tri6, quad9).
    pub fn is_quadratic(self) -> bool {
        matches!(self, CellKind::Tri6 | CellKind::Quad9)
    }
    /// Whether the cell is a triangle (tri3, tri6).
    pub fn is_triangle(self) -> bool {
        matches!(self, CellKind::Tri3 | CellKind::Tri6)
    }
    /// The linear kind with the same corners (tri3 for tri6, quad4 for quad9).
    pub fn linear(self) -> CellKind {
        match self {
            CellKind::Tri3 | CellKind::Tri6 => CellKind::Tri3,
            CellKind::Quad4 | CellKind::Quad9 => CellKind::Quad4,
        }
    }
    /// The quadratic kind with the same corners (tri6 for tri3, quad9 for quad4).
    pub fn quadratic(self) -> CellKind {
        match self {
            CellKind::Tri3 | CellKind::Tri6 => CellKind::Tri6,
            CellKind::Quad4 | CellKind::Quad9 => CellKind::Quad9,
        }
    }
    /// The kind of the cell's edges (line2, or line3 for quadratic cells).
    pub fn edge_kind(self) -> EdgeKind {
        if self.is_quadratic() {
            EdgeKind::Line3
        } else {
            EdgeKind::Line2
        }
    }
    /// Integer code used across the Python boundary (VTK cell type numbers: 5
    /// triangle, 9 quad, 22 quadratic triangle, 28 biquadratic quad).
    pub fn vtk_id(self) -> u8 {
        match self {
            CellKind::Tri3 => 5,
            CellKind::Quad4 => 9,
            CellKind::Tri6 => 22,
            CellKind::Quad9 => 28,
        }
    }
    /// The kind of a VTK cell type number (see [`CellKind::vtk_id`]).
    pub fn from_vtk_id(id: u8) -> Option<CellKind> {
        match id {
            5 => Some(CellKind::Tri3),
            9 => Some(CellKind::Quad4),
            22 => Some(CellKind::Tri6),
            28 => Some(CellKind::Quad9),
            _ => None,
        }
    }
}

/// The kind of a boundary edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EdgeKind {
    /// Two-node line.
    Line2,
    /// Three-node line: the two ends, then the middle node.
    Line3,
}

impl EdgeKind {
    /// Number of nodes of the edge.
    pub fn n_nodes(self) -> usize {
        match self {
            EdgeKind::Line2 => 2,
            EdgeKind::Line3 => 3,
        }
    }
}

/// A tagged boundary edge: its nodes (oriented with the domain on the left),
/// the cell it bounds and the tag it carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryEdge {
    pub nodes: [usize; 2],
    /// Index of the cell this edge is a face of.
    pub cell: usize,
    /// Tag id (index into [`Mesh::tag_names`]).
    pub tag: usize,
}

/// A 2D mesh. See the module documentation for its invariants.
#[derive(Debug, Clone, Default)]
pub struct Mesh {
    nodes: Vec<[f64; 2]>,
    cell_kinds: Vec<CellKind>,
    cell_offsets: Vec<usize>,
    cell_nodes: Vec<usize>,
    regions: Vec<u32>,
    region_names: BTreeMap<u32, String>,
    edges: Vec<BoundaryEdge>,
    tag_names: Vec<String>,
    node_sets: BTreeMap<String, Vec<usize>>,
}

/// Undirected face (min node, max node) -> (cell, first node, second node) of each use.
type FaceMap = HashMap<(usize, usize), Vec<(usize, usize, usize)>>;

/// Relative tolerance under which a corner Jacobian counts as degenerate.
const DEGENERATE_RTOL: f64 = 1e-12;

impl Mesh {
    /// Builds a mesh from nodes and cells (kind and node list each) with a region id per cell.
    ///
    /// Fails on out-of-range or repeated node indices, inverted or degenerate cells,
    /// non-finite coordinates and nodes used by no cell.
    pub fn new(
        nodes: Vec<[f64; 2]>,
        cells: &[(CellKind, Vec<usize>)],
        regions: Vec<u32>,
    ) -> Result<Self> {
        let mut kinds = Vec::with_capacity(cells.len());
        let mut offsets = Vec::with_capacity(cells.len() + 1);
        let mut conn = Vec::new();
        offsets.push(0);
        for (i, (k, c)) in cells.iter().enumerate() {
            if c.len() != k.n_nodes() {
                return Err(FemError::InvalidMesh(format!(
                    "cell {i} of kind {k:?} has {} nodes, expected {}",
                    c.len(),
                    k.n_nodes()
                )));
            }
            kinds.push(*k);
            conn.extend_from_slice(c);
            offsets.push(conn.len());
        }
        Self::from_flat(nodes, kinds, offsets, conn, regions)
    }

    /// Builds a mesh from flat connectivity: `cell_nodes[cell_offsets[i]..cell_offsets[i+1]]`.
    pub fn from_flat(
        nodes: Vec<[f64; 2]>,
        cell_kinds: Vec<CellKind>,
        cell_offsets: Vec<usize>,
        cell_nodes: Vec<usize>,
        regions: Vec<u32>,
    ) -> Result<Self> {
        let mesh = Mesh {
            nodes,
            cell_kinds,
            cell_offsets,
            cell_nodes,
            regions,
            ..Default::default()
        };
        mesh.validate()?;
        Ok(mesh)
    }

    /// Checks every invariant; the constructors and mutators call it.
    pub fn validate(&self) -> Result<()> {
        let n_nodes = self.nodes.len();
        let n_cells = self.cell_kinds.len();
        if n_cells == 0 {
            return Err(FemError::InvalidMesh("the mesh has no cells".into()));
        }
        if self.cell_offsets.len() != n_cells + 1
            || self.cell_offsets[0] != 0
            || *self.cell_offsets.last().unwrap_or(&0) != self.cell_nodes.len()
        {
            return Err(FemError::InvalidMesh(
                "cell offsets do not match the connectivity array".into(),
            ));
        }
        if self.regions.len() != n_cells {
            return Err(FemError::InvalidMesh(format!(
                "{} region ids given for {} cells",
                self.regions.len(),
                n_cells
            )));
        }
        for (i, p) in self.nodes.iter().enumerate() {
            if !p[0].is_finite() || !p[1].is_finite() {
                return Err(FemError::InvalidMesh(format!(
                    "node {i} has a non-finite coordinate ({}, {})",
                    p[0], p[1]
                )));
            }
        }
        let mut used = vec![false; n_nodes];
        for c in 0..n_cells {
            let kind = self.cell_kinds[c];
            let (a, b) = (self.cell_offsets[c], self.cell_offsets[c + 1]);
            if b < a || b - a != kind.n_nodes() {
                return Err(FemError::InvalidMesh(format!(
                    "cell {c} of kind {kind:?} has {} nodes, expected {}",
                    b.saturating_sub(a),
                    kind.n_nodes()
                )));
            }
            let conn = &self.cell_nodes[a..b];
            for (j, &n) in conn.iter().enumerate() {
                if n >= n_nodes {
                    return Err(FemError::InvalidMesh(format!(
                        "cell {c} refers to node {n}, but the mesh has {n_nodes} nodes"
                    )));
                }
                if conn[..j].contains(&n) {
                    return Err(FemError::InvalidMesh(format!(
                        "cell {c} lists node {n} twice (degenerate cell)"
                    )));
                }
                used[n] = true;
            }
            self.check_cell_shape(c)?;
        }
        if self.cell_kinds.iter().any(|k| k.is_quadratic()) {
            self.check_quadratic_conformity()?;
        }
        if let Some(unused) = used.iter().position(|u| !u) {
            let count = used.iter().filter(|u| !**u).count();
            return Err(FemError::InvalidMesh(format!(
                "node {unused} is used by no cell ({count} unused nodes in all)"
            )));
        }
        for (e, edge) in self.edges.iter().enumerate() {
            self.check_edge(e, edge)?;
        }
        for (name, set) in &self.node_sets {
            if let Some(&n) = set.iter().find(|&&n| n >= n_nodes) {
                return Err(FemError::InvalidMesh(format!(
                    "node set '{name}' refers to node {n}, but the mesh has {n_nodes} nodes"
                )));
            }
        }
        Ok(())
    }

    fn check_cell_shape(&self, c: usize) -> Result<()> {
        let conn = self.cell(c);
        let nc = self.cell_kinds[c].n_corners();
        let p: Vec<[f64; 2]> = conn[..nc].iter().map(|&n| self.nodes[n]).collect();
        // Scale: squared longest edge, so the degeneracy test is size independent.
        let mut h2: f64 = 0.0;
        for i in 0..nc {
            let q = p[(i + 1) % nc];
            h2 = h2.max((q[0] - p[i][0]).powi(2) + (q[1] - p[i][1]).powi(2));
        }
        for i in 0..nc {
            let prev = p[(i + nc - 1) % nc];
            let next = p[(i + 1) % nc];
            let a = [next[0] - p[i][0], next[1] - p[i][1]];
            let b = [prev[0] - p[i][0], prev[1] - p[i][1]];
            let det = a[0] * b[1] - a[1] * b[0];
            if det <= DEGENERATE_RTOL * h2 {
                let what = if det < -DEGENERATE_RTOL * h2 {
                    "inverted or clockwise"
                } else {
                    "degenerate"
                };
                return Err(FemError::BadCell {
                    cell: c,
                    what,
                    corner: i,
                    det,
                });
            }
        }
        if self.cell_kinds[c].is_quadratic() {
            self.check_quadratic_jacobian(c, h2)?;
        }
        Ok(())
    }

    /// Neighbours must agree on a shared edge: both quadratic with the same mid node (a
    /// different one would leave a crack), or both linear (a linear cell next to a
    /// quadratic one is non-conforming).
    fn check_quadratic_conformity(&self) -> Result<()> {
        let mut seen: HashMap<(usize, usize), (usize, Option<usize>)> = HashMap::new();
        for c in 0..self.n_cells() {
            let kind = self.cell_kinds[c];
            let conn = self.cell(c);
            for (k, le) in kind.local_edges().iter().enumerate() {
                let (a, b) = (conn[le[0]], conn[le[1]]);
                let mid = kind.edge_mid_node(k).map(|m| conn[m]);
                match seen.entry((a.min(b), a.max(b))) {
                    std::collections::hash_map::Entry::Vacant(v) => {
                        v.insert((c, mid));
                    }
                    std::collections::hash_map::Entry::Occupied(o) => {
                        let (c0, m0) = *o.get();
                        if m0 != mid {
                            let what = match (m0, mid) {
                                (Some(x), Some(y)) => {
                                    format!("with different mid nodes ({x} and {y})")
                                }
                                _ => "but only one of them is quadratic (non-conforming)".into(),
                            };
                            return Err(FemError::InvalidMesh(format!(
                                "cells {c0} and {c} share the edge ({a}, {b}) {what}"
                            )));
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// A quadratic cell with valid corners may still fold when its edge or centre
    /// nodes are far from their straight-sided places: its isoparametric Jacobian
    /// must be positive at every node (where it is most often negative first) and at
    /// the cell's centre.
    fn check_quadratic_jacobian(&self, c: usize, h2: f64) -> Result<()> {
        let kind = self.cell_kinds[c];
        let el = crate::element::reference_cell(kind);
        let conn = self.cell(c);
        let nn = conn.len();
        let mut g = [[0.0; 2]; crate::element::MAX_CELL_NODES];
        let centre = if kind.is_triangle() {
            [1.0 / 3.0, 1.0 / 3.0]
        } else {
            [0.0, 0.0]
        };
        let pts = el.node_points();
        // det J of a straight cell is 2A (reference triangle of area 1/2) or A/4
        // (reference square of area 4), against the corner cross products (2A, about
        // A) of the linear test: the same relative threshold in those units.
        let scale = if kind.is_triangle() { 1.0 } else { 0.25 };
        for (k, xi) in pts.iter().chain(std::iter::once(&centre)).enumerate() {
            el.populate_basis_gradients(*xi, &mut g[..nn]);
            let mut j = [[0.0; 2]; 2];
            for (i, &n) in conn.iter().enumerate() {
                for a in 0..2 {
                    for b in 0..2 {
                        j[a][b] += self.nodes[n][a] * g[i][b];
                    }
                }
            }
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            if det <= DEGENERATE_RTOL * scale * h2 {
                let what = if k < nn {
                    "folded (non-positive isoparametric Jacobian at a node; corner = local node index)"
                } else {
                    "folded (non-positive isoparametric Jacobian at its centre; corner = node count)"
                };
                return Err(FemError::BadCell {
                    cell: c,
                    what,
                    corner: k,
                    det,
                });
            }
        }
        Ok(())
    }

    fn check_edge(&self, e: usize, edge: &BoundaryEdge) -> Result<()> {
        if edge.tag >= self.tag_names.len() {
            return Err(FemError::InvalidMesh(format!(
                "boundary edge {e} carries tag id {}, but only {} tags exist",
                edge.tag,
                self.tag_names.len()
            )));
        }
        if edge.cell >= self.n_cells() {
            return Err(FemError::InvalidMesh(format!(
                "boundary edge {e} refers to cell {}, but the mesh has {} cells",
                edge.cell,
                self.n_cells()
            )));
        }
        let conn = self.cell(edge.cell);
        let kind = self.cell_kinds[edge.cell];
        let is_face = kind
            .local_edges()
            .iter()
            .any(|le| conn[le[0]] == edge.nodes[0] && conn[le[1]] == edge.nodes[1]);
        if !is_face {
            return Err(FemError::InvalidMesh(format!(
                "boundary edge {e} ({}, {}) with tag '{}' is not a counter-clockwise face of cell {}",
                edge.nodes[0], edge.nodes[1], self.tag_names[edge.tag], edge.cell
            )));
        }
        Ok(())
    }

    // ----- accessors -----

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }
    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.cell_kinds.len()
    }
    /// Node coordinates in metres.
    pub fn nodes(&self) -> &[[f64; 2]] {
        &self.nodes
    }
    /// Coordinates of node `n`.
    pub fn node(&self, n: usize) -> [f64; 2] {
        self.nodes[n]
    }
    /// Node indices of cell `c`.
    pub fn cell(&self, c: usize) -> &[usize] {
        &self.cell_nodes[self.cell_offsets[c]..self.cell_offsets[c + 1]]
    }
    /// Kind of cell `c`.
    pub fn cell_kind(&self, c: usize) -> CellKind {
        self.cell_kinds[c]
    }
    /// Kinds of all cells.
    pub fn cell_kinds(&self) -> &[CellKind] {
        &self.cell_kinds
    }
    /// Flat connectivity array.
    pub fn cell_nodes_flat(&self) -> &[usize] {
        &self.cell_nodes
    }
    /// Offsets into the flat connectivity (length `n_cells + 1`).
    pub fn cell_offsets(&self) -> &[usize] {
        &self.cell_offsets
    }
    /// Region id of every cell.
    pub fn regions(&self) -> &[u32] {
        &self.regions
    }
    /// Region id of cell `c`.
    pub fn region(&self, c: usize) -> u32 {
        self.regions[c]
    }
    /// Sorted distinct region ids.
    pub fn region_ids(&self) -> Vec<u32> {
        let mut r = self.regions.clone();
        r.sort_unstable();
        r.dedup();
        r
    }
    /// Names given to regions.
    pub fn region_names(&self) -> &BTreeMap<u32, String> {
        &self.region_names
    }
    /// Gives region `id` a name.
    pub fn set_region_name(&mut self, id: u32, name: &str) {
        self.region_names.insert(id, name.to_string());
    }
    /// Region id of the region called `name`.
    pub fn region_id(&self, name: &str) -> Option<u32> {
        self.region_names
            .iter()
            .find(|(_, n)| n.as_str() == name)
            .map(|(id, _)| *id)
    }
    /// Coordinates of the nodes of cell `c`, written into `out` (cleared first).
    pub fn cell_coords_into(&self, c: usize, out: &mut Vec<[f64; 2]>) {
        out.clear();
        out.extend(self.cell(c).iter().map(|&n| self.nodes[n]));
    }
    /// All tagged boundary edges.
    pub fn boundary_edges(&self) -> &[BoundaryEdge] {
        &self.edges
    }
    /// Tag names; an edge's `tag` indexes this list.
    pub fn tag_names(&self) -> &[String] {
        &self.tag_names
    }
    /// Id of tag `name`, or an error listing the tags that exist.
    pub fn tag_id(&self, name: &str) -> Result<usize> {
        self.tag_names
            .iter()
            .position(|t| t == name)
            .ok_or_else(|| {
                FemError::InvalidInput(format!(
                    "no boundary tag '{name}' in the mesh (tags: {})",
                    self.tag_names.join(", ")
                ))
            })
    }
    /// The edges carrying tag `name`.
    pub fn edges_with_tag(&self, name: &str) -> Result<Vec<BoundaryEdge>> {
        let id = self.tag_id(name)?;
        Ok(self.edges.iter().filter(|e| e.tag == id).copied().collect())
    }
    /// All nodes of a boundary edge: its two corners (domain on the left) and, on a
    /// quadratic cell, the mid node last (the node order of [`EdgeKind::Line3`]).
    pub fn edge_nodes(&self, edge: &BoundaryEdge) -> Vec<usize> {
        let mut v = edge.nodes.to_vec();
        if let Some(m) = self.edge_mid(edge.cell, edge.nodes) {
            v.push(m);
        }
        v
    }

    /// The kind of a boundary edge (that of its cell's edges).
    pub fn edge_kind(&self, edge: &BoundaryEdge) -> EdgeKind {
        self.cell_kinds[edge.cell].edge_kind()
    }

    /// Mid node of the face `(a, b)` of cell `c` (quadratic cells), in either orientation.
    fn edge_mid(&self, c: usize, nodes: [usize; 2]) -> Option<usize> {
        let kind = self.cell_kinds[c];
        if !kind.is_quadratic() {
            return None;
        }
        let conn = self.cell(c);
        kind.local_edges().iter().enumerate().find_map(|(k, le)| {
            let (a, b) = (conn[le[0]], conn[le[1]]);
            ((a == nodes[0] && b == nodes[1]) || (a == nodes[1] && b == nodes[0]))
                .then(|| conn[kind.edge_mid_node(k).unwrap_or(0)])
        })
    }

    /// Sorted distinct nodes on the edges tagged `name` (mid nodes of quadratic edges
    /// included).
    pub fn tag_nodes(&self, name: &str) -> Result<Vec<usize>> {
        let mut n: Vec<usize> = self
            .edges_with_tag(name)?
            .iter()
            .flat_map(|e| self.edge_nodes(e))
            .collect();
        n.sort_unstable();
        n.dedup();
        Ok(n)
    }
    /// Named node sets.
    pub fn node_sets(&self) -> &BTreeMap<String, Vec<usize>> {
        &self.node_sets
    }
    /// The node set `name`, or the nodes of the boundary tag `name` if no such set exists.
    pub fn nodes_named(&self, name: &str) -> Result<Vec<usize>> {
        match self.node_sets.get(name) {
            Some(s) => Ok(s.clone()),
            None => {
                self.tag_nodes(name).map_err(|_| {
                    FemError::InvalidInput(format!(
                    "no node set or boundary tag '{name}' in the mesh (tags: {}; node sets: {})",
                    self.tag_names.join(", "),
                    self.node_sets.keys().cloned().collect::<Vec<_>>().join(", ")
                ))
                })
            }
        }
    }

    // ----- mutators (each validates what it adds) -----

    /// Adds a named node set (sorted and deduplicated).
    pub fn add_node_set(&mut self, name: &str, nodes: &[usize]) -> Result<()> {
        if let Some(&n) = nodes.iter().find(|&&n| n >= self.n_nodes()) {
            return Err(FemError::InvalidMesh(format!(
                "node set '{name}' refers to node {n}, but the mesh has {} nodes",
                self.n_nodes()
            )));
        }
        let mut v = nodes.to_vec();
        v.sort_unstable();
        v.dedup();
        self.node_sets.insert(name.to_string(), v);
        Ok(())
    }

    fn intern_tag(&mut self, name: &str) -> Result<usize> {
        if name.is_empty() {
            return Err(FemError::InvalidMesh("a boundary tag name is empty".into()));
        }
        Ok(match self.tag_names.iter().position(|t| t == name) {
            Some(i) => i,
            None => {
                self.tag_names.push(name.to_string());
                self.tag_names.len() - 1
            }
        })
    }

    /// Tags the edges given by their two end nodes (either orientation). Each must be a
    /// face of a cell; it is stored oriented counter-clockwise with respect to that cell.
    pub fn add_tagged_edges(&mut self, name: &str, edges: &[[usize; 2]]) -> Result<()> {
        let faces = self.face_map();
        let tag = self.intern_tag(name)?;
        let mut added = Vec::with_capacity(edges.len());
        for (k, e) in edges.iter().enumerate() {
            let key = (e[0].min(e[1]), e[0].max(e[1]));
            match faces.get(&key) {
                Some(list) => {
                    let (cell, a, b) = list[0];
                    added.push(BoundaryEdge {
                        nodes: [a, b],
                        cell,
                        tag,
                    });
                }
                None => {
                    return Err(FemError::InvalidMesh(format!(
                        "edge {k} ({}, {}) given for tag '{name}' is not a face of any cell",
                        e[0], e[1]
                    )))
                }
            }
        }
        self.edges.extend(added);
        Ok(())
    }

    /// Tags every boundary face (used by exactly one cell) whose midpoint satisfies `pred`.
    /// Returns the number of edges tagged.
    pub fn tag_boundary_where<F: Fn([f64; 2]) -> bool>(
        &mut self,
        name: &str,
        pred: F,
    ) -> Result<usize> {
        let sel: Vec<[usize; 2]> = self
            .exterior_faces()
            .into_iter()
            .filter(|e| {
                let (p, q) = (self.nodes[e.nodes[0]], self.nodes[e.nodes[1]]);
                pred([(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0])
            })
            .map(|e| e.nodes)
            .collect();
        let n = sel.len();
        self.add_tagged_edges(name, &sel)?;
        Ok(n)
    }

    /// Faces used by exactly one cell, oriented with the cell on the left. Their tag
    /// field is `usize::MAX` (they are not stored).
    pub fn exterior_faces(&self) -> Vec<BoundaryEdge> {
        let mut out: Vec<BoundaryEdge> = self
            .face_map()
            .into_values()
            .filter(|l| l.len() == 1)
            .map(|l| BoundaryEdge {
                nodes: [l[0].1, l[0].2],
                cell: l[0].0,
                tag: usize::MAX,
            })
            .collect();
        out.sort_by_key(|e| (e.cell, e.nodes));
        out
    }

    /// Sorted distinct nodes of the exterior faces (the whole boundary, tagged or not;
    /// mid nodes of quadratic edges included).
    pub fn exterior_nodes(&self) -> Vec<usize> {
        let mut v: Vec<usize> = self
            .exterior_faces()
            .iter()
            .flat_map(|e| self.edge_nodes(e))
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// Map from undirected face (min, max) to the cells using it, with the face's
    /// counter-clockwise orientation in each cell.
    fn face_map(&self) -> FaceMap {
        let mut m = FaceMap::new();
        for c in 0..self.n_cells() {
            let conn = self.cell(c);
            for le in self.cell_kinds[c].local_edges() {
                let (a, b) = (conn[le[0]], conn[le[1]]);
                m.entry((a.min(b), a.max(b))).or_default().push((c, a, b));
            }
        }
        m
    }

    /// Replaces node coordinates (same count), checking that no cell inverts.
    pub fn set_nodes(&mut self, nodes: Vec<[f64; 2]>) -> Result<()> {
        if nodes.len() != self.nodes.len() {
            return Err(FemError::InvalidInput(format!(
                "{} coordinates given for a mesh of {} nodes",
                nodes.len(),
                self.nodes.len()
            )));
        }
        let old = std::mem::replace(&mut self.nodes, nodes);
        for c in 0..self.n_cells() {
            if let Err(e) = self.check_cell_shape(c) {
                self.nodes = old;
                return Err(e);
            }
        }
        Ok(())
    }

    /// The mesh with the mid nodes of the quadratic edges tagged `name` moved to
    /// `project(mid)` (a projection onto the curved boundary the tag approximates, e.g.
    /// `c + r (x - c)/|x - c|` for a circle), and the centre of each quad9 cell with
    /// such an edge moved to the transfinite (Gordon-Hall) blend of its edges,
    /// `x_c = (sum of mid nodes)/2 - (sum of corners)/4` (the corner mean where no edge
    /// moved), so the curvature spreads into the cell. Corners stay where they are
    /// (they should lie on the curve already). Fails if an edge of the tag is not
    /// quadratic, if `project` fails or gives a non-finite point, or if a cell would
    /// invert (the error names it; nothing changes).
    pub fn curve_tag<F>(&self, name: &str, mut project: F) -> Result<Mesh>
    where
        F: FnMut([f64; 2]) -> Result<[f64; 2]>,
    {
        let edges = self.edges_with_tag(name)?;
        let mut nodes = self.nodes.clone();
        let mut touched = Vec::new();
        for e in &edges {
            let en = self.edge_nodes(e);
            if en.len() != 3 {
                return Err(FemError::InvalidMesh(format!(
                    "curve_tag: edge ({}, {}) of tag `{name}` belongs to cell {} of kind {:?}, \
                     not a quadratic cell (call to_quadratic first)",
                    e.nodes[0], e.nodes[1], e.cell, self.cell_kinds[e.cell]
                )));
            }
            let m = en[2];
            let x = project(self.nodes[m])?;
            if !(x[0].is_finite() && x[1].is_finite()) {
                return Err(FemError::InvalidInput(format!(
                    "curve_tag: the projection of node {m} at ({}, {}) on tag `{name}` is \
                     ({}, {}); allowed: finite coordinates",
                    self.nodes[m][0], self.nodes[m][1], x[0], x[1]
                )));
            }
            nodes[m] = x;
            touched.push(e.cell);
        }
        touched.sort_unstable();
        touched.dedup();
        for &c in &touched {
            if self.cell_kinds[c] == CellKind::Quad9 {
                let conn = self.cell(c);
                let mut x = [0.0; 2];
                for k in 0..4 {
                    for d in 0..2 {
                        x[d] += 0.5 * nodes[conn[4 + k]][d] - 0.25 * nodes[conn[k]][d];
                    }
                }
                nodes[conn[8]] = x;
            }
        }
        let mut m = self.clone();
        m.set_nodes(nodes)?;
        Ok(m)
    }

    /// Total area of the mesh (sum of cell areas, by the shoelace formula on corners).
    pub fn area(&self) -> f64 {
        (0..self.n_cells()).map(|c| self.cell_area(c)).sum()
    }

    /// Area of cell `c`: shoelace formula on the corners of a linear cell; the
    /// integral of the isoparametric `det J` on a quadratic one (exact: `det J` is a
    /// polynomial of degree 2 on tri6 and 3 in each variable on quad9), which equals
    /// the shoelace area when the cell is straight-sided.
    pub fn cell_area(&self, c: usize) -> f64 {
        let kind = self.cell_kinds[c];
        if kind.is_quadratic() {
            let el = crate::element::reference_cell(kind);
            let rule = el.quadrature(4);
            let conn = self.cell(c);
            let nn = conn.len();
            let mut g = [[0.0; 2]; crate::element::MAX_CELL_NODES];
            let mut a = 0.0;
            for (xi, w) in rule.points.iter().zip(&rule.weights) {
                el.populate_basis_gradients(*xi, &mut g[..nn]);
                let mut j = [[0.0; 2]; 2];
                for (i, &n) in conn.iter().enumerate() {
                    for d in 0..2 {
                        for b in 0..2 {
                            j[d][b] += self.nodes[n][d] * g[i][b];
                        }
                    }
                }
                a += w * (j[0][0] * j[1][1] - j[0][1] * j[1][0]);
            }
            return a;
        }
        let conn = self.cell(c);
        let nc = self.cell_kinds[c].n_corners();
        let mut a = 0.0;
        for i in 0..nc {
            let p = self.nodes[conn[i]];
            let q = self.nodes[conn[(i + 1) % nc]];
            a += p[0] * q[1] - q[0] * p[1];
        }
        0.5 * a
    }

    /// Axis-aligned bounding box `([xmin, ymin], [xmax, ymax])`.
    pub fn bounding_box(&self) -> ([f64; 2], [f64; 2]) {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for p in &self.nodes {
            for d in 0..2 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        (lo, hi)
    }

    /// Shape quality of each cell: (max edge / min edge aspect ratio, minimum interior angle in degrees).
    /// Quadratic cells: of the straight polygon through their corners.
    pub fn cell_quality(&self, c: usize) -> (f64, f64) {
        let conn = self.cell(c);
        let nc = self.cell_kinds[c].n_corners();
        let mut lmin = f64::INFINITY;
        let mut lmax: f64 = 0.0;
        let mut amin = f64::INFINITY;
        for i in 0..nc {
            let p = self.nodes[conn[i]];
            let q = self.nodes[conn[(i + 1) % nc]];
            let r = self.nodes[conn[(i + nc - 1) % nc]];
            let l = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
            lmin = lmin.min(l);
            lmax = lmax.max(l);
            let a = [q[0] - p[0], q[1] - p[1]];
            let b = [r[0] - p[0], r[1] - p[1]];
            let cosang = (a[0] * b[0] + a[1] * b[1]) / ((a[0].hypot(a[1])) * (b[0].hypot(b[1])));
            amin = amin.min(cosang.clamp(-1.0, 1.0).acos().to_degrees());
        }
        (lmax / lmin, amin)
    }

    /// Merges `other` into `self`, fusing nodes closer than `tol` (metres). Tags and node
    /// sets of the same name are joined; region ids are kept as they are. Returns the map
    /// from `other`'s node indices to the merged indices.
    pub fn merge(&mut self, other: &Mesh, tol: f64) -> Result<Vec<usize>> {
        let cell = tol.max(f64::MIN_POSITIVE);
        let key = |p: [f64; 2]| ((p[0] / cell).round() as i64, (p[1] / cell).round() as i64);
        let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
        for (i, p) in self.nodes.iter().enumerate() {
            grid.entry(key(*p)).or_default().push(i);
        }
        let mut map = Vec::with_capacity(other.n_nodes());
        for p in &other.nodes {
            let (kx, ky) = key(*p);
            let mut found = None;
            'search: for dx in -1..=1 {
                for dy in -1..=1 {
                    if let Some(l) = grid.get(&(kx + dx, ky + dy)) {
                        for &i in l {
                            let q = self.nodes[i];
                            if (q[0] - p[0]).hypot(q[1] - p[1]) <= tol {
                                found = Some(i);
                                break 'search;
                            }
                        }
                    }
                }
            }
            map.push(match found {
                Some(i) => i,
                None => {
                    self.nodes.push(*p);
                    self.nodes.len() - 1
                }
            });
        }
        let cell_base = self.n_cells();
        for c in 0..other.n_cells() {
            self.cell_kinds.push(other.cell_kinds[c]);
            self.cell_nodes
                .extend(other.cell(c).iter().map(|&n| map[n]));
            self.cell_offsets.push(self.cell_nodes.len());
            self.regions.push(other.regions[c]);
        }
        for (id, name) in &other.region_names {
            self.region_names.entry(*id).or_insert_with(|| name.clone());
        }
        for e in &other.edges {
            let tag = self.intern_tag(&other.tag_names[e.tag])?;
            self.edges.push(BoundaryEdge {
                nodes: [map[e.nodes[0]], map[e.nodes[1]]],
                cell: e.cell + cell_base,
                tag,
            });
        }
        for (name, set) in &other.node_sets {
            let entry = self.node_sets.entry(name.clone()).or_default();
            entry.extend(set.iter().map(|&n| map[n]));
            entry.sort_unstable();
            entry.dedup();
        }
        self.validate()?;
        Ok(map)
    }

    /// Mirrors the mesh about the vertical line `x = x0`, keeping cells counter-clockwise.
    pub fn mirrored_x(&self, x0: f64) -> Mesh {
        let mut m = self.clone();
        for p in &mut m.nodes {
            p[0] = 2.0 * x0 - p[0];
        }
        // Reverse each cell's orientation: keep corner 0, reverse the other corners;
        // quadratic cells: the mid nodes follow their edges (edge k of the mirrored
        // cell is the old edge nc-1-k), the centre stays last.
        for c in 0..m.n_cells() {
            let (a, b) = (m.cell_offsets[c], m.cell_offsets[c + 1]);
            let nc = m.cell_kinds[c].n_corners();
            m.cell_nodes[a + 1..a + nc].reverse();
            if m.cell_kinds[c].is_quadratic() {
                m.cell_nodes[a + nc..a + 2 * nc].reverse();
            }
            debug_assert!(b >= a + nc);
        }
        for e in &mut m.edges {
            e.nodes.swap(0, 1);
        }
        m
    }

    /// The straight-sided quadratic mesh on the same corners: tri3 -> tri6, quad4 ->
    /// quad9, one new node at the midpoint of each edge (shared by the cells on both
    /// sides), a quad9 centre at the mean of its four corners (the centre of the
    /// bilinear map, so the quadratic map equals the bilinear one and the cell keeps
    /// its shape). Corner nodes keep their indices; new nodes follow them, edge nodes
    /// first (in order of first use by the cells), then the centres. Cells keep their
    /// order and regions, tagged edges their corners and cells (so their tags now
    /// cover the mid nodes too), region names stay. A node set gets the mid node of
    /// every edge whose two ends are both in it (a set of boundary nodes then holds
    /// the whole quadratic boundary); centres join no set. Fails if a cell is already
    /// quadratic.
    pub fn to_quadratic(&self) -> Result<Mesh> {
        if let Some(c) = self.cell_kinds.iter().position(|k| k.is_quadratic()) {
            return Err(FemError::InvalidMesh(format!(
                "to_quadratic: cell {c} is already quadratic ({:?}); the mesh must be linear",
                self.cell_kinds[c]
            )));
        }
        let mut nodes = self.nodes.clone();
        let mut mid: HashMap<(usize, usize), usize> = HashMap::new();
        let mut edge_list: Vec<(usize, usize)> = Vec::new();
        let mut conn_new: Vec<Vec<usize>> = Vec::with_capacity(self.n_cells());
        for c in 0..self.n_cells() {
            let kind = self.cell_kinds[c];
            let conn = self.cell(c);
            let mut v = conn.to_vec();
            for le in kind.local_edges() {
                let (a, b) = (conn[le[0]], conn[le[1]]);
                let key = (a.min(b), a.max(b));
                let id = *mid.entry(key).or_insert_with(|| {
                    let (p, q) = (self.nodes[a], self.nodes[b]);
                    nodes.push([0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])]);
                    edge_list.push(key);
                    nodes.len() - 1
                });
                v.push(id);
            }
            conn_new.push(v);
        }
        for c in 0..self.n_cells() {
            if self.cell_kinds[c] == CellKind::Quad4 {
                let mut x = [0.0; 2];
                for &n in &self.cell(c)[..4] {
                    x[0] += 0.25 * self.nodes[n][0];
                    x[1] += 0.25 * self.nodes[n][1];
                }
                nodes.push(x);
                conn_new[c].push(nodes.len() - 1);
            }
        }
        let kinds: Vec<CellKind> = self.cell_kinds.iter().map(|k| k.quadratic()).collect();
        let mut offsets = Vec::with_capacity(self.n_cells() + 1);
        offsets.push(0);
        let mut flat = Vec::new();
        for v in &conn_new {
            flat.extend_from_slice(v);
            offsets.push(flat.len());
        }
        let mut m = Mesh::from_flat(nodes, kinds, offsets, flat, self.regions.clone())?;
        m.region_names = self.region_names.clone();
        m.tag_names = self.tag_names.clone();
        m.edges = self.edges.clone();
        for (name, set) in &self.node_sets {
            let mut inset = vec![false; self.n_nodes()];
            for &n in set {
                inset[n] = true;
            }
            let mut v = set.clone();
            for &(a, b) in &edge_list {
                if inset[a] && inset[b] {
                    v.push(mid[&(a, b)]);
                }
            }
            v.sort_unstable();
            m.node_sets.insert(name.clone(), v);
        }
        m.validate()?;
        Ok(m)
    }
}
