//! Quadratic cells (tri6, quad9) in the mesh: `to_quadratic`, validation, tags and
//! node sets with mid nodes, and the mesh operations that must keep working.

use voxrs_fem::mesh::{distort_interior, structured_rectangle, CellKind, EdgeKind, Mesh};

fn rect(kind: CellKind, nx: usize, ny: usize) -> Mesh {
    structured_rectangle(nx, ny, [0.0, 0.0], [2.0, 1.0], kind).unwrap()
}

#[test]
fn cell_kind_metadata_of_quadratic_cells() {
    assert_eq!(CellKind::Tri6.n_nodes(), 6);
    assert_eq!(CellKind::Quad9.n_nodes(), 9);
    assert_eq!(CellKind::Tri6.n_corners(), 3);
    assert_eq!(CellKind::Quad9.n_corners(), 4);
    assert_eq!(CellKind::Tri6.local_edges(), CellKind::Tri3.local_edges());
    assert_eq!(CellKind::Quad9.local_edges(), CellKind::Quad4.local_edges());
    assert_eq!(CellKind::Tri6.edge_mid_node(2), Some(5));
    assert_eq!(CellKind::Quad9.edge_mid_node(3), Some(7));
    assert_eq!(CellKind::Quad9.edge_mid_node(4), None);
    assert_eq!(CellKind::Quad4.edge_mid_node(0), None);
    assert_eq!(CellKind::Tri6.vtk_id(), 22);
    assert_eq!(CellKind::Quad9.vtk_id(), 28);
    for k in [
        CellKind::Tri3,
        CellKind::Quad4,
        CellKind::Tri6,
        CellKind::Quad9,
    ] {
        assert_eq!(CellKind::from_vtk_id(k.vtk_id()), Some(k));
        assert_eq!(k.linear().quadratic(), k.quadratic());
    }
    assert_eq!(CellKind::Quad9.edge_kind(), EdgeKind::Line3);
    assert_eq!(EdgeKind::Line3.n_nodes(), 3);
}

#[test]
fn to_quadratic_shares_mid_nodes_and_keeps_corners_tags_and_sets() {
    for kind in [CellKind::Quad4, CellKind::Tri3] {
        let (nx, ny) = (4, 3);
        let mut lin = rect(kind, nx, ny);
        distort_interior(&mut lin, 0.2, 0.3, 3).unwrap();
        lin.add_node_set("left_nodes", &lin.tag_nodes("left").unwrap())
            .unwrap();
        lin.set_region_name(0, "air");
        let quad = lin.to_quadratic().unwrap();
        // Euler: edges = corners + cells - 1 (one hole-free component).
        let n_edges = lin.n_nodes() + lin.n_cells() - 1;
        let centres = if kind == CellKind::Quad4 {
            lin.n_cells()
        } else {
            0
        };
        assert_eq!(quad.n_nodes(), lin.n_nodes() + n_edges + centres);
        assert_eq!(&quad.nodes()[..lin.n_nodes()], lin.nodes());
        assert_eq!(quad.n_cells(), lin.n_cells());
        for c in 0..lin.n_cells() {
            assert_eq!(quad.cell_kind(c), kind.quadratic());
            assert_eq!(&quad.cell(c)[..kind.n_corners()], lin.cell(c));
            // Mid nodes at the edge midpoints.
            for (k, le) in kind.local_edges().iter().enumerate() {
                let m = quad.node(quad.cell(c)[kind.quadratic().edge_mid_node(k).unwrap()]);
                let (p, q) = (lin.node(lin.cell(c)[le[0]]), lin.node(lin.cell(c)[le[1]]));
                assert!((m[0] - 0.5 * (p[0] + q[0])).abs() < 1e-15);
                assert!((m[1] - 0.5 * (p[1] + q[1])).abs() < 1e-15);
            }
            assert!((quad.cell_area(c) - lin.cell_area(c)).abs() < 1e-14);
        }
        assert!((quad.area() - 2.0).abs() < 1e-13);
        assert_eq!(quad.region_id("air"), Some(0));
        // Tags: same corner edges; their nodes now include the mid nodes.
        for tag in ["left", "right", "bottom", "top"] {
            let e_lin = lin.edges_with_tag(tag).unwrap();
            let e_quad = quad.edges_with_tag(tag).unwrap();
            assert_eq!(e_lin, e_quad);
            let n = quad.tag_nodes(tag).unwrap();
            assert_eq!(n.len(), 2 * e_lin.len() + 1, "{tag}");
            for e in &e_quad {
                let en = quad.edge_nodes(e);
                assert_eq!(en.len(), 3);
                assert_eq!(quad.edge_kind(e), EdgeKind::Line3);
                let (p, q, m) = (quad.node(en[0]), quad.node(en[1]), quad.node(en[2]));
                assert!((m[0] - 0.5 * (p[0] + q[0])).abs() < 1e-15);
            }
        }
        // Node sets: the mid node joins when both ends are in the set.
        let set = &quad.node_sets()["left_nodes"];
        assert_eq!(set, &quad.tag_nodes("left").unwrap());
        assert_eq!(quad.nodes_named("left_nodes").unwrap(), *set);
        // Exterior: every boundary node, mid nodes included.
        let ext = quad.exterior_nodes();
        assert_eq!(ext.len(), 2 * (2 * nx + 2 * ny));
        assert_eq!(quad.exterior_faces().len(), 2 * nx + 2 * ny);
        // Already quadratic: a clear error.
        let e = quad.to_quadratic().unwrap_err().to_string();
        assert!(
            e.contains("already quadratic") && e.contains("cell 0"),
            "{e}"
        );
    }
}

#[test]
fn structured_rectangle_of_quadratic_kinds_equals_to_quadratic() {
    for kind in [CellKind::Tri6, CellKind::Quad9] {
        let a = rect(kind, 3, 2);
        let b = rect(kind.linear(), 3, 2).to_quadratic().unwrap();
        assert_eq!(a.nodes(), b.nodes());
        assert_eq!(a.cell_nodes_flat(), b.cell_nodes_flat());
        assert_eq!(a.boundary_edges(), b.boundary_edges());
    }
}

#[test]
fn folded_quadratic_cell_is_rejected_with_its_index() {
    // A tri6 whose mid node of edge 0 is pushed across the opposite corner folds the
    // map although its corners are fine.
    let nodes = vec![
        [0.0, 0.0],
        [1.0, 0.0],
        [0.0, 1.0],
        [0.5, 0.9], // mid of edge 0-1, far inside
        [0.5, 0.5],
        [0.0, 0.5],
    ];
    let e = Mesh::new(
        nodes.clone(),
        &[(CellKind::Tri6, (0..6).collect())],
        vec![0],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("cell 0") && e.contains("folded"), "{e}");
    // Straight-sided: accepted; moving a mid node too far by set_nodes: refused, and
    // the mesh keeps its coordinates.
    let mut good = nodes.clone();
    good[3] = [0.5, 0.0];
    let mut m = Mesh::new(good.clone(), &[(CellKind::Tri6, (0..6).collect())], vec![0]).unwrap();
    let e = m.set_nodes(nodes).unwrap_err().to_string();
    assert!(e.contains("folded"), "{e}");
    assert_eq!(m.nodes(), good.as_slice());
    // Inverted corners keep the existing message.
    let mut cw = good.clone();
    cw.swap(1, 2);
    let e = Mesh::new(cw, &[(CellKind::Tri6, (0..6).collect())], vec![0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("inverted"), "{e}");
    // Wrong node count names the kind.
    let e = Mesh::new(good, &[(CellKind::Quad9, (0..6).collect())], vec![0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("Quad9") && e.contains("expected 9"), "{e}");
}

#[test]
fn curved_quad9_area_is_the_isoparametric_integral() {
    let mut m = rect(CellKind::Quad9, 1, 1);
    // Node of the bottom edge (corners 0-1 at y = 0) moved down by s: area + 2/3 * 2 * s.
    let mid = m.cell(0)[4];
    let mut x = m.nodes().to_vec();
    let s = 0.1;
    x[mid][1] -= s;
    m.set_nodes(x).unwrap();
    assert!(
        (m.area() - (2.0 + 2.0 / 3.0 * 2.0 * s)).abs() < 1e-13,
        "{}",
        m.area()
    );
}

#[test]
fn mirrored_and_merged_quadratic_meshes_stay_valid() {
    for kind in [CellKind::Tri6, CellKind::Quad9] {
        let m = rect(kind, 3, 2);
        let r = m.mirrored_x(0.0);
        r.validate().unwrap();
        assert!((r.area() - m.area()).abs() < 1e-13);
        // Mirrored mid nodes still sit at their edge midpoints.
        for c in 0..r.n_cells() {
            for (k, le) in kind.local_edges().iter().enumerate() {
                let conn = r.cell(c);
                let (p, q) = (r.node(conn[le[0]]), r.node(conn[le[1]]));
                let mm = r.node(conn[kind.edge_mid_node(k).unwrap()]);
                assert!((mm[0] - 0.5 * (p[0] + q[0])).abs() < 1e-15);
                assert!((mm[1] - 0.5 * (p[1] + q[1])).abs() < 1e-15);
            }
        }
        assert_eq!(
            r.tag_nodes("left").unwrap().len(),
            m.tag_nodes("left").unwrap().len()
        );
        // Merge the mirror image with the original along x = 0 (the "left" side).
        let mut both = m.clone();
        let map = both.merge(&r, 1e-9).unwrap();
        assert_eq!(map.len(), r.n_nodes());
        assert!((both.area() - 2.0 * m.area()).abs() < 1e-12);
        // The shared side's 2 ny + 1 nodes (mid nodes included) are fused.
        assert_eq!(both.n_nodes(), 2 * m.n_nodes() - (2 * 2 + 1));
        // Corner quality of the straight cells.
        let (ar, amin) = both.cell_quality(0);
        assert!(ar >= 1.0 && amin > 0.0);
    }
}

#[test]
fn neighbours_must_share_mid_nodes_and_be_of_the_same_order() {
    // Two tri6 on the unit square sharing the diagonal 0-2.
    let mut nodes = vec![
        [0.0, 0.0],
        [1.0, 0.0],
        [1.0, 1.0],
        [0.0, 1.0],
        [0.5, 0.0],
        [1.0, 0.5],
        [0.5, 0.5], // mid of the diagonal
        [0.5, 1.0],
        [0.0, 0.5],
    ];
    let a = (CellKind::Tri6, vec![0, 1, 2, 4, 5, 6]);
    let b = (CellKind::Tri6, vec![0, 2, 3, 6, 7, 8]);
    Mesh::new(nodes.clone(), &[a.clone(), b], vec![0, 0]).unwrap();
    // A second node on the diagonal for the other cell: a crack.
    nodes.push([0.5, 0.5]);
    let cracked = (CellKind::Tri6, vec![0, 2, 3, 9, 7, 8]);
    let e = Mesh::new(nodes.clone(), &[a.clone(), cracked], vec![0, 0])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("different mid nodes") && e.contains("cells 0 and 1"),
        "{e}"
    );
    // A linear neighbour of a quadratic cell: non-conforming.
    let lin = (CellKind::Tri3, vec![0, 2, 3]);
    let e = Mesh::new(nodes[..7].to_vec(), &[a, lin], vec![0, 0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("non-conforming"), "{e}");
}

/// `curve_tag` (issue 14): the mid nodes of the tag land on the projection, the quad9
/// centres of the cells on it move to the Gordon-Hall blend, nothing else moves; a
/// projection that folds a cell, or a linear mesh, is refused.
#[test]
fn curve_tag_moves_mid_nodes_onto_the_curve() {
    // the top side y = 1 of [0, 2] x [0, 1] bent to y = 1 + 0.1 sin(pi x) (through the
    // corners at x = 0, 1, 2)
    let curve = |x: [f64; 2]| Ok([x[0], 1.0 + 0.1 * (std::f64::consts::PI * x[0]).sin()]);
    for kind in [CellKind::Quad4, CellKind::Tri3] {
        let m = rect(kind, 2, 2).to_quadratic().unwrap();
        let c = m.curve_tag("top", curve).unwrap();
        let top = m.tag_nodes("top").unwrap();
        let mut moved = Vec::new();
        for n in 0..m.n_nodes() {
            let (a, b) = (m.node(n), c.node(n));
            if a != b {
                moved.push(n);
            }
        }
        for &n in &top {
            let x = c.node(n);
            assert!(
                (x[1] - curve(x).unwrap()[1]).abs() < 1e-15,
                "{kind:?} node {n}"
            );
        }
        for c_ in 0..c.n_cells() {
            if c.cell_kind(c_) == CellKind::Quad9 {
                let conn = c.cell(c_);
                let mut x = [0.0; 2];
                for k in 0..4 {
                    let (m, e) = (c.node(conn[4 + k]), c.node(conn[k]));
                    for (d, xd) in x.iter_mut().enumerate() {
                        *xd += 0.5 * m[d] - 0.25 * e[d];
                    }
                }
                let xc = c.node(conn[8]);
                assert!((x[0] - xc[0]).abs() < 1e-15 && (x[1] - xc[1]).abs() < 1e-15);
            }
        }
        // only the two top mid nodes and (quads) the two top cells' centres moved
        let expect = if kind == CellKind::Quad4 { 4 } else { 2 };
        assert_eq!(moved.len(), expect, "{kind:?}: {moved:?}");
        // a projection that pushes the mid nodes through the cells is refused
        let e = m
            .curve_tag("top", |x| Ok([x[0], x[1] - 0.9]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("cell"), "{e}");
    }
    let e = rect(CellKind::Quad4, 2, 2)
        .curve_tag("top", curve)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a quadratic cell"), "{e}");
    let e = rect(CellKind::Quad4, 2, 2)
        .to_quadratic()
        .unwrap()
        .curve_tag("top", |_| Ok([f64::NAN, 0.0]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("finite"), "{e}");
}
