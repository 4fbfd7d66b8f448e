//! Meshes and models shared by the contact tests.
#![allow(dead_code)]

use voxrs_fem::mesh::{structured_rectangle, CellKind, Mesh};
use voxrs_fem::solid::{MaterialModel, SolidMaterial, SolidModel};

/// Copies the edges of tag `from` to a new tag `to`.
pub fn retag(mesh: &mut Mesh, from: &str, to: &str) {
    let e: Vec<[usize; 2]> = mesh
        .edges_with_tag(from)
        .unwrap()
        .iter()
        .map(|e| e.nodes)
        .collect();
    mesh.add_tagged_edges(to, &e).unwrap();
}

/// Two blocks `width x height`, the lower `[0, w] x [0, h]` with `nx_low x ny` cells
/// and the upper `[0, w] x [h + gap, 2 h + gap]` with `nx_up x ny` cells; tags
/// `low_*`, `up_*` for their sides.
pub fn two_blocks(nx_low: usize, nx_up: usize, ny: usize, w: f64, h: f64, gap: f64) -> Mesh {
    let mut low = structured_rectangle(nx_low, ny, [0.0, 0.0], [w, h], CellKind::Quad4).unwrap();
    for s in ["left", "right", "top", "bottom"] {
        retag(&mut low, s, &format!("low_{s}"));
    }
    let mut up = structured_rectangle(nx_up, ny, [0.0, h + gap], [w, h], CellKind::Quad4).unwrap();
    for s in ["left", "right", "top", "bottom"] {
        retag(&mut up, s, &format!("up_{s}"));
    }
    low.merge(&up, 1e-12 * w).unwrap();
    low
}

/// Small-strain elastic material.
pub fn linear(e: f64, nu: f64) -> SolidMaterial {
    SolidMaterial::undamped(MaterialModel::LinearElastic, e, nu, 1000.0).unwrap()
}

/// A model of `mesh` (all cells region 0) with `mat`.
pub fn model(mesh: Mesh, mat: SolidMaterial) -> SolidModel {
    SolidModel::new(mesh, &[(0, mat)]).unwrap()
}

/// The node of `name` closest to `p`.
pub fn node_near(m: &SolidModel, name: &str, p: [f64; 2]) -> usize {
    let nodes = m.mesh().nodes_named(name).unwrap();
    *nodes
        .iter()
        .min_by(|&&a, &&b| {
            let d = |n: usize| {
                let q = m.mesh().node(n);
                (q[0] - p[0]).hypot(q[1] - p[1])
            };
            d(a).partial_cmp(&d(b)).unwrap()
        })
        .unwrap()
}
