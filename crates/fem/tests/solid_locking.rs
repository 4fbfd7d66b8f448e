//! Volumetric locking: Cook's membrane at nu = 0.4999 (plane strain, linear elasticity).
//!
//! Geometry (Cook 1974): trapezoid with corners (0,0), (48,44), (48,60), (0,44) [m],
//! left edge clamped, right edge loaded by a uniform shear traction of total 100 N/m;
//! E = 250 Pa. The quantity is the vertical displacement of the top-right corner.
//! The converged reference is our own: F-bar on 16, 32 and 64 cells a side,
//! Richardson-extrapolated with the observed order (the finest is within 1%; the literature quotes
//! about 7.7 m for this nearly incompressible setting, which the test also checks
//! loosely). On a 20 x 20 mesh F-bar must be within 2% of it while plain full
//! integration Q4 is off by more than 30% (both shown); a mesh where eight scattered
//! quads are split into triangles must stay within 2% (triangles, which lock on
//! their own, do not spoil the result where they are few).

use voxrs_fem::mesh::{structured_rectangle, CellKind, Mesh};
use voxrs_fem::newton::NewtonOptions;
use voxrs_fem::solid::{solve_static, MaterialModel, QuadFormulation, SolidMaterial, SolidModel};

/// Cook's membrane on an `n x n` mesh; the quads whose (column, row) is in `split` are
/// cut into two triangles each.
fn cook_mesh(n: usize, split: &[(usize, usize)]) -> Mesh {
    let m = structured_rectangle(n, n, [0.0, 0.0], [1.0, 1.0], CellKind::Quad4).unwrap();
    let mut cells = Vec::new();
    for c in 0..m.n_cells() {
        let v = m.cell(c).to_vec();
        if split.contains(&(c % n, c / n)) {
            cells.push((CellKind::Tri3, vec![v[0], v[1], v[2]]));
            cells.push((CellKind::Tri3, vec![v[0], v[2], v[3]]));
        } else {
            cells.push((CellKind::Quad4, v));
        }
    }
    let nodes: Vec<[f64; 2]> = m
        .nodes()
        .iter()
        .map(|p| {
            let (xi, eta) = (p[0], p[1]);
            let yb = 44.0 * xi;
            let yt = 44.0 + 16.0 * xi;
            [48.0 * xi, yb + eta * (yt - yb)]
        })
        .collect();
    let nc = cells.len();
    let mut mesh = Mesh::new(nodes, &cells, vec![0; nc]).unwrap();
    mesh.tag_boundary_where("left", |p| p[0].abs() < 1e-9)
        .unwrap();
    mesh.tag_boundary_where("right", |p| (p[0] - 48.0).abs() < 1e-9)
        .unwrap();
    mesh
}

fn tip_displacement(n: usize, split: &[(usize, usize)], nu: f64, form: QuadFormulation) -> f64 {
    tip_displacement_with(MaterialModel::LinearElastic, 1, n, split, nu, form)
}

fn tip_displacement_with(
    material: MaterialModel,
    load_steps: usize,
    n: usize,
    split: &[(usize, usize)],
    nu: f64,
    form: QuadFormulation,
) -> f64 {
    let mesh = cook_mesh(n, split);
    let tip = (0..mesh.n_nodes())
        .find(|&k| {
            let p = mesh.node(k);
            (p[0] - 48.0).abs() < 1e-9 && (p[1] - 60.0).abs() < 1e-9
        })
        .unwrap();
    let mat = SolidMaterial::undamped(material, 250.0, nu, 1.0).unwrap();
    let mut model = SolidModel::with_formulation(mesh, &[(0, mat)], form).unwrap();
    model.fix("left", &[0, 1]).unwrap();
    model.add_traction("right", [0.0, 100.0 / 16.0]).unwrap();
    let mut u = vec![0.0; model.n_dofs()];
    // Plain Newton: near incompressibility the residual norm after a full step is
    // dominated by lambda times second-order volume changes, and a norm-decrease line
    // search rejects steps that converge quadratically.
    let opts = NewtonOptions {
        line_search: false,
        ..NewtonOptions::default()
    };
    solve_static(&mut model, &mut u, load_steps, opts).unwrap();
    u[2 * tip + 1]
}

#[test]
fn cooks_membrane_fbar_is_locking_free_and_plain_q4_locks() {
    let nu = 0.4999;
    let fb = QuadFormulation::FBar;
    let v16 = tip_displacement(16, &[], nu, fb);
    let v32 = tip_displacement(32, &[], nu, fb);
    let v64 = tip_displacement(64, &[], nu, fb);
    // Richardson extrapolation with the observed order p of the three meshes.
    let ratio = (v32 - v16) / (v64 - v32);
    let p = ratio.log2();
    let reference = v64 + (v64 - v32) / (ratio - 1.0);
    println!(
        "F-bar: v(16) = {v16:.5}, v(32) = {v32:.5}, v(64) = {v64:.5}; observed order {p:.2}, \
         extrapolated reference {reference:.5}"
    );
    assert!(
        ratio > 1.5,
        "F-bar does not converge monotonically: ratio {ratio}"
    );
    assert!((v64 - reference).abs() / reference < 0.01);
    assert!(
        (reference - 7.7).abs() / 7.7 < 0.03,
        "reference {reference} vs ~7.7 (literature)"
    );

    let n = 20;
    let v_fbar = tip_displacement(n, &[], nu, fb);
    let v_q4 = tip_displacement(n, &[], nu, QuadFormulation::Standard);
    // Eight quads (2% of the cells) split into triangles, scattered over the membrane.
    let split = [
        (2, 3),
        (6, 15),
        (10, 10),
        (14, 2),
        (16, 12),
        (3, 11),
        (11, 18),
        (18, 6),
    ];
    let v_mixed = tip_displacement(n, &split, nu, fb);
    let err = |v: f64| (v - reference).abs() / reference;
    println!(
        "{n} x {n}: F-bar {v_fbar:.5} (error {:.2}%), plain Q4 {v_q4:.5} (error {:.1}%), \
         F-bar with {} triangles {v_mixed:.5} (error {:.2}%)",
        100.0 * err(v_fbar),
        100.0 * err(v_q4),
        2 * split.len(),
        100.0 * err(v_mixed)
    );
    assert!(err(v_fbar) < 0.02, "F-bar error {}", err(v_fbar));
    assert!(err(v_q4) > 0.30, "plain Q4 error {}", err(v_q4));
    assert!(err(v_mixed) < 0.02, "mixed-mesh error {}", err(v_mixed));
    let spoil = (v_mixed - v_fbar).abs() / reference;
    println!(
        "effect of the triangles: {:.2}% of the reference",
        100.0 * spoil
    );
    assert!(spoil < 0.005, "triangles change the result by {spoil}");
}

/// The same in large deformation: neo-Hookean Cook's membrane (tip displacement about
/// 14% of the width, 16 load steps, plain Newton): F-bar on 20 x 20 within 2% of the
/// F-bar reference (10/20/40, Richardson with the observed order), plain Q4 locked.
#[test]
fn neo_hookean_cooks_membrane_fbar_is_locking_free() {
    let (nu, fb, nh) = (0.4999, QuadFormulation::FBar, MaterialModel::NeoHookean);
    let v10 = tip_displacement_with(nh, 16, 10, &[], nu, fb);
    let v20 = tip_displacement_with(nh, 16, 20, &[], nu, fb);
    let v40 = tip_displacement_with(nh, 16, 40, &[], nu, fb);
    let ratio = (v20 - v10) / (v40 - v20);
    let reference = v40 + (v40 - v20) / (ratio - 1.0);
    let q20 = tip_displacement_with(nh, 16, 20, &[], nu, QuadFormulation::Standard);
    let err = |v: f64| (v - reference).abs() / reference;
    println!(
        "neo-Hookean: v(10, 20, 40) = {v10:.5}, {v20:.5}, {v40:.5}, observed order {:.2}, \
         reference {reference:.5}; 20 x 20 F-bar {v20:.5} ({:.2}%), plain Q4 {q20:.5} ({:.1}%)",
        ratio.log2(),
        100.0 * err(v20),
        100.0 * err(q20)
    );
    assert!(ratio > 1.5 && (v40 - reference).abs() / reference < 0.01);
    assert!(err(v20) < 0.02 && err(q20) > 0.30);
}
