//! Prescribed displacements through load stepping: moving the whole lateral side of a
//! layered block (the pre-adduction step of the paper, 0.3 mm) with nothing else
//! holding it translates it rigidly, stress-free, and the modes about that state equal
//! those about the reference state. Node sets work like tags.

use voxrs_fem::mesh::{structured_rectangle, CellKind};
use voxrs_fem::newton::NewtonOptions;
use voxrs_fem::solid::{modal, solve_static, MaterialModel, SolidMaterial, SolidModel};

#[test]
fn prescribed_lateral_shift_is_a_stress_free_rigid_translation() {
    let mut mesh =
        structured_rectangle(12, 10, [0.0, 0.0], [9e-3, 11e-3], CellKind::Quad4).unwrap();
    // Two regions (medial quarter soft), as layers.
    let regions: Vec<u32> = (0..mesh.n_cells())
        .map(|c| u32::from(c % 12 >= 9))
        .collect();
    mesh = voxrs_fem::Mesh::new(
        mesh.nodes().to_vec(),
        &(0..mesh.n_cells())
            .map(|c| (mesh.cell_kind(c), mesh.cell(c).to_vec()))
            .collect::<Vec<_>>(),
        regions,
    )
    .unwrap();
    mesh.tag_boundary_where("lateral", |p| p[0].abs() < 1e-12)
        .unwrap();
    let corner: Vec<usize> = (0..mesh.n_nodes())
        .filter(|&n| mesh.node(n)[0] == 0.0)
        .collect();
    mesh.add_node_set("lateral_nodes", &corner).unwrap();
    let m = |e: f64| {
        SolidMaterial::new(MaterialModel::StVenantKirchhoff, e, 0.49, 1040.0, 0.0, 0.0).unwrap()
    };
    let mut model = SolidModel::new(mesh, &[(0, m(65e3)), (1, m(2e3))]).unwrap();
    model.prescribe("lateral", 0, 0.3e-3).unwrap();
    model.fix("lateral_nodes", &[1]).unwrap();
    let mut u = vec![0.0; model.n_dofs()];
    let rep = solve_static(&mut model, &mut u, 3, NewtonOptions::default()).unwrap();
    assert_eq!(rep.steps.len(), 3);
    for n in 0..model.mesh().n_nodes() {
        assert!(
            (u[2 * n] - 0.3e-3).abs() < 1e-12 && u[2 * n + 1].abs() < 1e-12,
            "node {n}"
        );
    }
    let s = model.cell_stresses(&u).unwrap();
    assert!(s.iter().all(|c| c.cauchy.iter().all(|v| v.abs() < 1e-6)));
    let f0 = modal::natural_frequencies(&model, 3).unwrap().freq_hz;
    let f1 = modal::natural_frequencies_at(&mut model, &u, 3)
        .unwrap()
        .freq_hz;
    println!("clamped block: f = {f0:.3?} Hz (reference), {f1:.3?} Hz (after the shift)");
    for (a, b) in f0.iter().zip(&f1) {
        assert!((a - b).abs() < 1e-8 * a);
    }
    // Bad input names the problem.
    assert!(model.fix("no_such_tag", &[0]).is_err());
    assert!(model
        .fix("lateral", &[2])
        .unwrap_err()
        .to_string()
        .contains("component 2"));
}
