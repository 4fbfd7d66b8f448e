//! Degrees of freedom: any number of fields per node, interleaved.
//!
//! Dof `node * n_fields + field`. Interleaving keeps the unknowns of a node
//! together, which gives the sparse factorization small dense blocks.

use crate::error::{FemError, Result};
use crate::mesh::Mesh;

/// Map from (node, field) to global dof index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DofMap {
    n_nodes: usize,
    n_fields: usize,
}

impl DofMap {
    /// A map of `n_fields >= 1` fields on each of `n_nodes` nodes.
    pub fn new(n_nodes: usize, n_fields: usize) -> Result<Self> {
        if n_fields == 0 {
            return Err(FemError::InvalidInput(
                "a dof map needs at least one field per node".into(),
            ));
        }
        Ok(DofMap { n_nodes, n_fields })
    }
    /// Total number of dofs.
    pub fn n_dofs(&self) -> usize {
        self.n_nodes * self.n_fields
    }
    /// Number of fields per node.
    pub fn n_fields(&self) -> usize {
        self.n_fields
    }
    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.n_nodes
    }
    /// Global dof of `field` at `node`.
    #[inline]
    pub fn dof(&self, node: usize, field: usize) -> usize {
        node * self.n_fields + field
    }
    /// Node and field of a global dof.
    #[inline]
    pub fn node_field(&self, dof: usize) -> (usize, usize) {
        (dof / self.n_fields, dof % self.n_fields)
    }
    /// Dofs of the nodes `nodes` in node-major order, written into `out` (cleared first).
    pub fn nodes_dofs_into(&self, nodes: &[usize], out: &mut Vec<usize>) {
        out.clear();
        for &n in nodes {
            for f in 0..self.n_fields {
                out.push(self.dof(n, f));
            }
        }
    }
    /// Dofs of every cell of `mesh`, in a flat list with offsets.
    pub fn cell_dofs(&self, mesh: &Mesh) -> (Vec<usize>, Vec<usize>) {
        let mut flat = Vec::with_capacity(mesh.cell_nodes_flat().len() * self.n_fields);
        let mut offsets = Vec::with_capacity(mesh.n_cells() + 1);
        offsets.push(0);
        for c in 0..mesh.n_cells() {
            for &n in mesh.cell(c) {
                for f in 0..self.n_fields {
                    flat.push(self.dof(n, f));
                }
            }
            offsets.push(flat.len());
        }
        (flat, offsets)
    }
    /// Dofs of `field` at each node of `nodes`.
    pub fn field_dofs(&self, nodes: &[usize], field: usize) -> Vec<usize> {
        nodes.iter().map(|&n| self.dof(n, field)).collect()
    }
}
