//! Bad meshes are rejected with a message that names the offending entity.

use voxrs_fem::mesh::{structured_rectangle, CellKind, Mesh};

fn err(nodes: Vec<[f64; 2]>, cells: &[(CellKind, Vec<usize>)]) -> String {
    let n = cells.len();
    Mesh::new(nodes, cells, vec![0; n]).unwrap_err().to_string()
}

fn square() -> Vec<[f64; 2]> {
    vec![
        [0.0, 0.0],
        [1.0, 0.0],
        [1.0, 1.0],
        [0.0, 1.0],
        [2.0, 0.0],
        [2.0, 1.0],
    ]
}

#[test]
fn inverted_quad_is_rejected_with_its_index() {
    let e = err(
        square(),
        &[
            (CellKind::Quad4, vec![0, 1, 2, 3]),
            (CellKind::Quad4, vec![1, 5, 4, 2]), // clockwise
        ],
    );
    assert!(e.contains("cell 1") && e.contains("inverted"), "{e}");
}

#[test]
fn bow_tie_quad_is_rejected() {
    // nodes 2 and 3 swapped: self-intersecting quad
    let e = err(
        square()[..4].to_vec(),
        &[(CellKind::Quad4, vec![0, 1, 3, 2])],
    );
    assert!(e.contains("cell 0"), "{e}");
}

#[test]
fn degenerate_triangle_is_rejected() {
    let nodes = vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
    let e = err(nodes, &[(CellKind::Tri3, vec![0, 1, 2])]);
    assert!(e.contains("cell 0") && e.contains("degenerate"), "{e}");
}

#[test]
fn repeated_and_out_of_range_nodes_are_rejected() {
    let e = err(
        square()[..4].to_vec(),
        &[(CellKind::Quad4, vec![0, 1, 1, 3])],
    );
    assert!(e.contains("cell 0 lists node 1 twice"), "{e}");
    let e = err(
        square()[..4].to_vec(),
        &[(CellKind::Quad4, vec![0, 1, 2, 9])],
    );
    assert!(e.contains("cell 0 refers to node 9"), "{e}");
    let e = err(
        square()[..4].to_vec(),
        &[(CellKind::Tri3, vec![0, 1, 2, 3])],
    );
    assert!(e.contains("cell 0") && e.contains("expected 3"), "{e}");
}

#[test]
fn unused_node_is_rejected() {
    let e = err(square(), &[(CellKind::Quad4, vec![0, 1, 2, 3])]);
    assert!(
        e.contains("node 4 is used by no cell") && e.contains("2 unused"),
        "{e}"
    );
}

#[test]
fn non_finite_coordinate_is_rejected() {
    let mut n = square()[..4].to_vec();
    n[2][1] = f64::NAN;
    let e = err(n, &[(CellKind::Quad4, vec![0, 1, 2, 3])]);
    assert!(e.contains("node 2") && e.contains("non-finite"), "{e}");
}

#[test]
fn bad_tags_are_rejected() {
    let mut m = structured_rectangle(2, 2, [0.0, 0.0], [1.0, 1.0], CellKind::Quad4).unwrap();
    // a diagonal is not a face of any cell
    let e = m
        .add_tagged_edges("wall", &[[0, 4]])
        .unwrap_err()
        .to_string();
    assert!(e.contains("edge 0 (0, 4)") && e.contains("'wall'"), "{e}");
    let e = m.add_tagged_edges("", &[[0, 1]]).unwrap_err().to_string();
    assert!(e.contains("empty"), "{e}");
    let e = m.add_node_set("probe", &[100]).unwrap_err().to_string();
    assert!(e.contains("node set 'probe'") && e.contains("100"), "{e}");
    let e = m.tag_nodes("inlet").unwrap_err().to_string();
    assert!(
        e.contains("no boundary tag 'inlet'") && e.contains("left"),
        "{e}"
    );
}

#[test]
fn moving_nodes_into_an_inverted_cell_is_refused_and_keeps_the_old_mesh() {
    let mut m = structured_rectangle(2, 1, [0.0, 0.0], [2.0, 1.0], CellKind::Quad4).unwrap();
    let old = m.nodes().to_vec();
    let mut moved = old.clone();
    moved[1][0] = 2.5; // node 1 (bottom middle) pushed beyond the right cell
    let e = m.set_nodes(moved).unwrap_err().to_string();
    assert!(e.contains("cell 1"), "{e}");
    assert_eq!(m.nodes(), &old[..]);
}

#[test]
fn merge_and_mirror_keep_valid_meshes() {
    let a = structured_rectangle(3, 2, [0.0, 0.0], [1.0, 1.0], CellKind::Quad4).unwrap();
    let b = a.mirrored_x(0.0);
    assert!(b.validate().is_ok());
    assert!((b.area() - 1.0).abs() < 1e-14);
    let mut c = a.clone();
    let map = c.merge(&b, 1e-12).unwrap();
    assert_eq!(
        c.n_nodes(),
        2 * a.n_nodes() - 3,
        "the shared line x=0 is fused"
    );
    assert_eq!(map.len(), b.n_nodes());
    assert!((c.area() - 2.0).abs() < 1e-14);
    // 'left' of a and 'left' of b (now on the right side at x=-1... mirrored) are both kept
    assert_eq!(c.edges_with_tag("left").unwrap().len(), 4);
}
