//! Patch test: linear fields are reproduced to round-off on distorted meshes of
//! quads, triangles and both mixed, with Dirichlet data on the boundary.

mod common;
use common::*;
use voxrs_fem::mesh::{distort_interior, structured_rectangle, CellKind};

fn linear(p: [f64; 2]) -> f64 {
    1.0 + 2.0 * p[0] - 3.0 * p[1]
}

fn max_nodal_error(m: &voxrs_fem::Mesh, u: &[f64]) -> f64 {
    m.nodes()
        .iter()
        .zip(u)
        .map(|(p, v)| (v - linear(*p)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn poisson_patch_test_quads_random_distortion() {
    for kind in [CellKind::Quad4, CellKind::Tri3] {
        let mut m = structured_rectangle(7, 6, [0.0, 0.0], [1.4, 1.2], kind).unwrap();
        distort_interior(&mut m, 0.3, 0.2, 42).unwrap();
        let u = solve_poisson(&m, |_| 0.0, linear);
        let err = max_nodal_error(&m, &u);
        println!("{kind:?}: max nodal error {err:.2e}");
        assert!(err < 1e-12, "{kind:?}: patch test error {err:e}");
        let (e0, e1) = errors(&m, &u, linear, |_| [2.0, -3.0]);
        assert!(e0 < 1e-12 && e1 < 1e-11, "{kind:?}: L2 {e0:e} H1 {e1:e}");
    }
}

#[test]
fn poisson_patch_test_mixed_mesh() {
    let mut m = mixed_mesh(5);
    distort_interior(&mut m, 0.25, 0.1, 7).unwrap();
    let u = solve_poisson(&m, |_| 0.0, linear);
    let err = max_nodal_error(&m, &u);
    assert!(err < 1e-12, "mixed patch test error {err:e}");
}
