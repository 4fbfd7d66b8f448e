//! Stress output: under a homogeneous deformation `x = F X` (all nodes prescribed) the
//! cell and nodal stresses equal the material's, on quads (F-bar) and triangles; and
//! superposing a rotation `R` rotates the Cauchy stress (`R sigma R^T`) and leaves the
//! second Piola–Kirchhoff stress unchanged (frame indifference of SVK and neo-Hookean).

#![allow(clippy::needless_range_loop)]

use voxrs_fem::mesh::{distort_interior, structured_rectangle, CellKind};
use voxrs_fem::solid::{MaterialModel, SolidMaterial, SolidModel};

fn homogeneous(model: &SolidModel, f: [[f64; 2]; 2]) -> Vec<f64> {
    let mut u = vec![0.0; model.n_dofs()];
    for (n, p) in model.mesh().nodes().iter().enumerate() {
        for i in 0..2 {
            u[2 * n + i] = f[i][0] * p[0] + f[i][1] * p[1] - p[i];
        }
    }
    u
}

#[test]
fn homogeneous_deformation_gives_the_material_stress_and_rotates_objectively() {
    let f = [[1.2, 0.1], [-0.05, 0.9]];
    let th: f64 = 0.7;
    let r = [[th.cos(), -th.sin()], [th.sin(), th.cos()]];
    let mut rf = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            rf[i][j] = r[i][0] * f[0][j] + r[i][1] * f[1][j];
        }
    }
    for model_kind in [MaterialModel::StVenantKirchhoff, MaterialModel::NeoHookean] {
        for kind in [CellKind::Quad4, CellKind::Tri3] {
            let mut mesh = structured_rectangle(3, 3, [0.0, 0.0], [1.0, 1.0], kind).unwrap();
            distort_interior(&mut mesh, 0.2, 0.33, 3).unwrap();
            let mat = SolidMaterial::undamped(model_kind, 1e4, 0.45, 1000.0).unwrap();
            let model = SolidModel::new(mesh, &[(0, mat)]).unwrap();
            let expect = mat.cauchy(&[f[0][0], f[0][1], f[1][0], f[1][1]]).unwrap();
            let expect_pk2 = mat.pk2(&[f[0][0], f[0][1], f[1][0], f[1][1]]).unwrap();
            let s = model.cell_stresses(&homogeneous(&model, f)).unwrap();
            let sn = model.nodal_stresses(&homogeneous(&model, f)).unwrap();
            let sr = model.cell_stresses(&homogeneous(&model, rf)).unwrap();
            let scale = expect.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            for (c, cs) in s.iter().enumerate().chain(sn.iter().enumerate()) {
                let want = [expect[0], expect[3], expect[1], expect[4]];
                for k in 0..4 {
                    assert!(
                        (cs.cauchy[k] - want[k]).abs() < 1e-9 * scale,
                        "{model_kind:?} {kind:?} {c}"
                    );
                }
            }
            for (a, b) in s.iter().zip(&sr) {
                // PK2 unchanged; Cauchy rotated.
                let want_pk2 = [expect_pk2[0], expect_pk2[3], expect_pk2[1], expect_pk2[4]];
                let sig = [[a.cauchy[0], a.cauchy[2]], [a.cauchy[2], a.cauchy[1]]];
                let mut rot = [[0.0; 2]; 2];
                for i in 0..2 {
                    for j in 0..2 {
                        for k in 0..2 {
                            for l in 0..2 {
                                rot[i][j] += r[i][k] * sig[k][l] * r[j][l];
                            }
                        }
                    }
                }
                let got = [b.cauchy[0], b.cauchy[1], b.cauchy[2]];
                let want = [rot[0][0], rot[1][1], rot[0][1]];
                for k in 0..3 {
                    assert!(
                        (got[k] - want[k]).abs() < 1e-9 * scale,
                        "{model_kind:?} {kind:?} rotated"
                    );
                }
                assert!((b.cauchy[3] - a.cauchy[3]).abs() < 1e-9 * scale);
                for k in 0..4 {
                    assert!(
                        (b.pk2[k] - want_pk2[k]).abs() < 1e-9 * scale,
                        "{model_kind:?} {kind:?} pk2"
                    );
                }
            }
        }
    }
}
