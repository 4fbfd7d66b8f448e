//! The fluid-structure interface: which solid points each fluid interface node
//! follows, and the transfer of the fluid's nodal forces back onto the solid.
//!
//! Every fluid node on the fluid's interface tag is projected, in the reference
//! configuration, onto the closest edge of the solid's interface tag: the node
//! follows the solid there, `u_f = (1 - s) u_a + s u_b`. Conforming meshes (the
//! phonation generator shares the fold surface nodes) give `s = 0` or `1`: the
//! displacement is passed on exactly. The forces go back with the transpose of the
//! same map, `F_a += (1 - s) F_f`, `F_b += s F_f`: the total force and the power
//! `F · v` are the same on both sides (conservative transfer), also for meshes that
//! do not match.

use crate::error::{CouplingError, Result};
use voxrs_fem::mesh::Mesh;

/// The map between a fluid interface and a solid interface.
#[derive(Debug, Clone)]
pub struct InterfaceMap {
    fluid_nodes: Vec<usize>,
    /// Per fluid node: the two solid nodes and their weights.
    stencil: Vec<([usize; 2], [f64; 2])>,
    solid_nodes: Vec<usize>,
    n_fluid: usize,
    n_solid: usize,
    max_distance_m: f64,
    /// Fluid node -> its index in `fluid_nodes` (usize::MAX off the interface).
    index_of: Vec<usize>,
}

fn closest(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> (f64, f64) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let s = if l2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = [a[0] + s * dx, a[1] + s * dy];
    (s, (p[0] - q[0]).hypot(p[1] - q[1]))
}

impl InterfaceMap {
    /// Maps the nodes of `fluid_tag` on `fluid` onto the edges of `solid_tag` on
    /// `solid`. A fluid node farther than `tolerance_m` from every solid edge is an
    /// error (the two meshes do not share that interface).
    pub fn new(
        fluid: &Mesh,
        fluid_tag: &str,
        solid: &Mesh,
        solid_tag: &str,
        tolerance_m: f64,
    ) -> Result<Self> {
        if !(tolerance_m.is_finite() && tolerance_m >= 0.0) {
            return Err(CouplingError::input(
                "interface tolerance_m",
                tolerance_m,
                "a finite length >= 0",
            ));
        }
        let fluid_nodes = fluid.tag_nodes(fluid_tag)?;
        let edges = solid.edges_with_tag(solid_tag)?;
        if fluid_nodes.is_empty() || edges.is_empty() {
            return Err(CouplingError::Interface(format!(
                "the fluid tag '{fluid_tag}' ({} nodes) or the solid tag '{solid_tag}' ({} edges) is empty",
                fluid_nodes.len(),
                edges.len()
            )));
        }
        let segs: Vec<[usize; 2]> = edges
            .iter()
            .map(|e| {
                let en = solid.edge_nodes(e);
                [en[0], en[1]]
            })
            .collect();
        let mut stencil = Vec::with_capacity(fluid_nodes.len());
        let mut max_d: f64 = 0.0;
        for &n in &fluid_nodes {
            let p = fluid.node(n);
            let mut best = (f64::INFINITY, [0usize; 2], 0.0);
            for s in &segs {
                let (t, d) = closest(p, solid.node(s[0]), solid.node(s[1]));
                if d < best.0 {
                    best = (d, *s, t);
                }
            }
            let (d, s, t) = best;
            if d > tolerance_m {
                let q = p;
                return Err(CouplingError::Interface(format!(
                    "fluid node {n} of '{fluid_tag}' at ({:.6e}, {:.6e}) m is {d:.3e} m from the solid's \
                     '{solid_tag}' (tolerance {tolerance_m:.3e} m): the meshes do not share this interface",
                    q[0], q[1]
                )));
            }
            max_d = max_d.max(d);
            // Snap to a node when the projection is on it (conforming meshes).
            let w = if t <= 1e-12 {
                [1.0, 0.0]
            } else if t >= 1.0 - 1e-12 {
                [0.0, 1.0]
            } else {
                [1.0 - t, t]
            };
            stencil.push((s, w));
        }
        let mut solid_nodes: Vec<usize> = stencil
            .iter()
            .flat_map(|(s, w)| {
                s.iter()
                    .zip(w)
                    .filter(|(_, &w)| w != 0.0)
                    .map(|(&n, _)| n)
                    .collect::<Vec<_>>()
            })
            .collect();
        solid_nodes.sort_unstable();
        solid_nodes.dedup();
        let mut index_of = vec![usize::MAX; fluid.n_nodes()];
        for (k, &f) in fluid_nodes.iter().enumerate() {
            index_of[f] = k;
        }
        Ok(InterfaceMap {
            index_of,
            fluid_nodes,
            stencil,
            solid_nodes,
            n_fluid: fluid.n_nodes(),
            n_solid: solid.n_nodes(),
            max_distance_m: max_d,
        })
    }

    /// The fluid nodes of the interface (sorted).
    pub fn fluid_nodes(&self) -> &[usize] {
        &self.fluid_nodes
    }
    /// The solid nodes the interface reads (sorted).
    pub fn solid_nodes(&self) -> &[usize] {
        &self.solid_nodes
    }
    /// Index of fluid node `n` among [`InterfaceMap::fluid_nodes`], if it is on the interface.
    pub fn index_of(&self, n: usize) -> Option<usize> {
        self.index_of.get(n).copied().filter(|&k| k != usize::MAX)
    }
    /// The solid dofs the interface reads (`2 n`, `2 n + 1` of each solid node).
    pub fn solid_dofs(&self) -> Vec<usize> {
        self.solid_nodes
            .iter()
            .flat_map(|&n| [2 * n, 2 * n + 1])
            .collect()
    }
    /// Largest distance between a fluid node and its solid point [m] (0 for shared nodes).
    pub fn max_distance_m(&self) -> f64 {
        self.max_distance_m
    }

    /// The solid point followed by the k-th fluid interface node: `(nodes, weights)`.
    pub fn stencil(&self, k: usize) -> ([usize; 2], [f64; 2]) {
        self.stencil[k]
    }

    /// Displacement [m] of each fluid interface node from the solid displacement
    /// `u_solid` (two entries per solid node), written into `out` (one per fluid node;
    /// other nodes untouched).
    pub fn displacement(&self, u_solid: &[f64], out: &mut [[f64; 2]]) {
        debug_assert_eq!(u_solid.len(), 2 * self.n_solid);
        debug_assert_eq!(out.len(), self.n_fluid);
        for (&n, (s, w)) in self.fluid_nodes.iter().zip(&self.stencil) {
            out[n] = [
                w[0] * u_solid[2 * s[0]] + w[1] * u_solid[2 * s[1]],
                w[0] * u_solid[2 * s[0] + 1] + w[1] * u_solid[2 * s[1] + 1],
            ];
        }
    }

    /// Adds the fluid's nodal forces `f_fluid` [N/m] (two entries per fluid node) at
    /// the interface nodes onto `f_solid` (two entries per solid node), by the
    /// transpose of [`InterfaceMap::displacement`]; `skip(k)` true leaves out the
    /// k-th fluid interface node.
    pub fn add_forces(&self, f_fluid: &[f64], f_solid: &mut [f64], skip: impl Fn(usize) -> bool) {
        debug_assert_eq!(f_fluid.len(), 2 * self.n_fluid);
        debug_assert_eq!(f_solid.len(), 2 * self.n_solid);
        for (k, (&n, (s, w))) in self.fluid_nodes.iter().zip(&self.stencil).enumerate() {
            if skip(k) {
                continue;
            }
            for (&a, &wa) in s.iter().zip(w) {
                if wa != 0.0 {
                    f_solid[2 * a] += wa * f_fluid[2 * n];
                    f_solid[2 * a + 1] += wa * f_fluid[2 * n + 1];
                }
            }
        }
    }
}
