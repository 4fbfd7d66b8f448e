//! The slender cantilever of issue 10: a bar 0.35 x 0.02 m (SVK, nu = 0.4) under its
//! own weight, tip deflection about three heights. With the default Newton options
//! (line search on) the static solve converges: where the monotone line search
//! finds no decrease, the full Newton step is taken (non-monotone fallback).

use voxrs_fem::mesh::{structured_rectangle, CellKind};
use voxrs_fem::solid::{solve_static, MaterialModel, SolidMaterial, SolidModel};
use voxrs_fem::NewtonOptions;

#[test]
fn gravity_loaded_slender_cantilever_converges_with_the_default_line_search() {
    let (l, h) = (0.35, 0.02);
    let mesh = structured_rectangle(70, 4, [0.0, 0.0], [l, h], CellKind::Quad4).unwrap();
    let (e, rho, g) = (1e7, 1000.0, 9.81);
    let mat = SolidMaterial::undamped(MaterialModel::StVenantKirchhoff, e, 0.4, rho).unwrap();
    let mut m = SolidModel::new(mesh, &[(0, mat)]).unwrap();
    m.fix("left", &[0, 1]).unwrap();
    // the weight as consistent nodal forces: f = M [0, -g] (mass row sums)
    let n = m.n_dofs();
    let mut ones_y = vec![0.0; n];
    for i in 0..n / 2 {
        ones_y[2 * i + 1] = -g;
    }
    let mut f = vec![0.0; n];
    m.mass_matrix().mul_vec(&ones_y, &mut f);
    m.set_nodal_forces(&f).unwrap();
    // the reference: the same solve with the line search off
    let mut u_off = vec![0.0; n];
    let off = NewtonOptions {
        line_search: false,
        ..NewtonOptions::default()
    };
    let rep_off = solve_static(&mut m, &mut u_off, 8, off).unwrap();
    // the monotone line search alone (no full steps) crawls and fails: the bug pinned
    let monotone = NewtonOptions {
        full_step_fallbacks: 0,
        ..NewtonOptions::default()
    };
    let mut u_mono = vec![0.0; n];
    let mono = solve_static(&mut m, &mut u_mono, 8, monotone);
    assert!(
        mono.is_err(),
        "the monotone line search converged: the test lost its bite"
    );
    let mut u = vec![0.0; n];
    let rep = solve_static(&mut m, &mut u, 8, NewtonOptions::default()).unwrap();
    let tip = (0..m.mesh().n_nodes())
        .max_by(|&a, &b| {
            m.mesh().node(a)[0]
                .partial_cmp(&m.mesh().node(b)[0])
                .unwrap()
        })
        .unwrap();
    let defl = -u[2 * tip + 1];
    let its: Vec<usize> = rep.steps.iter().map(|s| s.iterations).collect();
    let its_off: Vec<usize> = rep_off.steps.iter().map(|s| s.iterations).collect();
    eprintln!(
        "tip deflection {:.2} heights, Newton iterations per load step {its:?} (line search \
         off: {its_off:?})",
        defl / h
    );
    assert!(defl > 2.0 * h && defl < 5.0 * h, "deflection {defl}");
    assert!((u[2 * tip + 1] - u_off[2 * tip + 1]).abs() < 1e-8 * defl);
}
