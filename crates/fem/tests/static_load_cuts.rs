//! A load step that Newton cannot take at once is cut into halves (and grown back),
//! from the last accepted state: a slender cantilever bent by a tip displacement of
//! a tip load in one nominal load step.

use voxrs_fem::mesh::structured_rectangle;
use voxrs_fem::newton::NewtonOptions;
use voxrs_fem::solid::{solve_static, MaterialModel, SolidMaterial, SolidModel};
use voxrs_fem::CellKind;

const TIP_TRACTION: f64 = 80.0;

fn cantilever() -> SolidModel {
    let mesh = structured_rectangle(40, 2, [0.0, 0.0], [1.0, 0.025], CellKind::Quad4).unwrap();
    let mat =
        SolidMaterial::new(MaterialModel::StVenantKirchhoff, 1e6, 0.3, 1000.0, 0.0, 0.0).unwrap();
    let mut m = SolidModel::new(mesh, &[(0, mat)]).unwrap();
    m.fix("left", &[0, 1]).unwrap();
    // A tip shear load [Pa] that bends the beam through large rotations.
    m.add_traction("right", [0.0, TIP_TRACTION]).unwrap();
    m
}

#[test]
fn a_failed_load_step_is_cut_and_the_solve_reaches_the_full_load() {
    let opts = NewtonOptions {
        max_iterations: 8,
        ..Default::default()
    };
    let mut one = cantilever();
    let mut u1 = vec![0.0; one.n_dofs()];
    let rep = solve_static(&mut one, &mut u1, 1, opts).unwrap();
    // More than the one nominal step was needed, and the end is at the full load.
    assert!(rep.solves_per_step.len() > 1, "{:?}", rep.solves_per_step);
    let tip = one.mesh().tag_nodes("right").unwrap();
    let uy = u1[2 * tip[0] + 1];
    assert!(uy > 0.3, "tip deflection {uy}: a large-rotation case");
    // The same equilibrium as many small steps give.
    let mut many = cantilever();
    let mut u2 = vec![0.0; many.n_dofs()];
    solve_static(&mut many, &mut u2, 32, opts).unwrap();
    let d = u1
        .iter()
        .zip(&u2)
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    assert!(d < 1e-6, "difference {d}");
}
