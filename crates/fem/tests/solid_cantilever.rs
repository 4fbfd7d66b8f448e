//! The slender cantilever of issue 10: a bar 0.35 x 0.02 m (SVK, nu = 0.4) under its
//! own weight (a body force: its consistent nodal forces sum to the weight), tip
//! deflection about 2.3 heights. With the default Newton options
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
    // the weight as a body force: its consistent nodal forces sum to the weight
    let n = m.n_dofs();
    m.add_body_force(None, [0.0, -g]).unwrap();
    let fy: f64 = m.body_forces().iter().skip(1).step_by(2).sum();
    assert!(
        (fy + rho * g * l * h).abs() < 1e-12 * rho * g * l * h,
        "{fy}"
    );
    let fx: f64 = m.body_forces().iter().step_by(2).sum();
    assert!(fx.abs() < 1e-12 * rho * g * l * h);
    assert!(m.add_body_force(Some(7), [0.0, -g]).is_err());
    assert!(m.add_body_force(None, [f64::NAN, 0.0]).is_err());
    // the reference: the same solve with the line search off
    let mut u_off = vec![0.0; n];
    let off = NewtonOptions {
        line_search: false,
        ..NewtonOptions::default()
    };
    let rep_off = solve_static(&mut m, &mut u_off, 8, off).unwrap();
    let mut u = vec![0.0; n];
    let rep = solve_static(&mut m, &mut u, 8, NewtonOptions::default()).unwrap();
    // the monotone line search alone (no full steps) crawls: the bug pinned. It used to
    // fail outright; since Newton stops at the round-off floor (issue 14) the crawl
    // ends there, after the load steps were cut many times (measured: 4289 iterations
    // in 256 load steps against 56 in 8 with the default options).
    let monotone = NewtonOptions {
        full_step_fallbacks: 0,
        ..NewtonOptions::default()
    };
    let mut u_mono = vec![0.0; n];
    let mono = solve_static(&mut m, &mut u_mono, 8, monotone);
    if let Ok(r) = &mono {
        eprintln!(
            "monotone line search: {} iterations in {} load steps",
            r.total_iterations(),
            r.steps.len()
        );
    }
    assert!(
        mono.map_or(true, |r| r.total_iterations() > 10 * rep.total_iterations()),
        "the monotone line search converged without crawling: the test lost its bite"
    );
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
