//! Manufactured-solution convergence of the solid element in the small-strain limit.
//!
//! Linear elasticity (plane strain, E = 1e3 Pa, nu = 0.3) on the unit square with
//! `u = (sin(pi x) sin(pi y), sin(2 pi x) sin(pi y) / 2)` (zero on the boundary) and
//! the body force `b = -(lambda + mu) grad div u - mu lap u`, handed to the model as
//! nodal forces. On meshes of 8..64 cells a side, least-squares slopes of
//! log(error) vs log(h) must be 2 +- 0.1 (L2) and 1 +- 0.1 (H1 seminorm), for F-bar
//! quads and for triangles.

#![allow(clippy::needless_range_loop)]

use std::f64::consts::PI;
use voxrs_fem::element::CellValues;
use voxrs_fem::mesh::{structured_rectangle, CellKind, Mesh};
use voxrs_fem::newton::NewtonOptions;
use voxrs_fem::solid::{solve_static, MaterialModel, SolidMaterial, SolidModel};

const E: f64 = 1.0e3;
const NU: f64 = 0.3;

fn lame() -> (f64, f64) {
    (
        E * NU / ((1.0 + NU) * (1.0 - 2.0 * NU)),
        E / (2.0 * (1.0 + NU)),
    )
}

fn exact(p: [f64; 2]) -> ([f64; 2], [[f64; 2]; 2]) {
    let (x, y) = (p[0], p[1]);
    let (sx, cx, sy, cy) = (
        (PI * x).sin(),
        (PI * x).cos(),
        (PI * y).sin(),
        (PI * y).cos(),
    );
    let (s2x, c2x) = ((2.0 * PI * x).sin(), (2.0 * PI * x).cos());
    let u = [sx * sy, 0.5 * s2x * sy];
    let g = [
        [PI * cx * sy, PI * sx * cy],
        [PI * c2x * sy, 0.5 * PI * s2x * cy],
    ];
    (u, g)
}

fn body_force(p: [f64; 2]) -> [f64; 2] {
    let (x, y) = (p[0], p[1]);
    let (lam, mu) = lame();
    let (sx, cx, sy, cy) = (
        (PI * x).sin(),
        (PI * x).cos(),
        (PI * y).sin(),
        (PI * y).cos(),
    );
    let (s2x, c2x) = ((2.0 * PI * x).sin(), (2.0 * PI * x).cos());
    let ddx_div = -PI * PI * sx * sy + PI * PI * c2x * cy;
    let ddy_div = PI * PI * cx * cy - 0.5 * PI * PI * s2x * sy;
    let lap1 = -2.0 * PI * PI * sx * sy;
    let lap2 = -2.5 * PI * PI * s2x * sy;
    [
        -(lam + mu) * ddx_div - mu * lap1,
        -(lam + mu) * ddy_div - mu * lap2,
    ]
}

fn coords(m: &Mesh, c: usize) -> Vec<[f64; 2]> {
    m.cell(c).iter().map(|&n| m.node(n)).collect()
}

/// Solves on `mesh`, returns (L2 error, H1 seminorm error).
fn solve_and_measure(mesh: Mesh) -> (f64, f64) {
    let mat = SolidMaterial::undamped(MaterialModel::LinearElastic, E, NU, 1.0).unwrap();
    let mut model = SolidModel::new(mesh.clone(), &[(0, mat)]).unwrap();
    for tag in ["left", "right", "bottom", "top"] {
        model.fix(tag, &[0, 1]).unwrap();
    }
    // Body force as nodal forces f_a = int b N_a dV (degree-4 quadrature).
    let mut f = vec![0.0; model.n_dofs()];
    let mut cv = CellValues::new(4);
    for c in 0..mesh.n_cells() {
        cv.reinit(mesh.cell_kind(c), &coords(&mesh, c)).unwrap();
        for q in 0..cv.n_points() {
            let b = body_force(cv.point(q));
            for (a, &n) in mesh.cell(c).iter().enumerate() {
                let w = cv.basis(q)[a] * cv.jxw(q);
                f[2 * n] += b[0] * w;
                f[2 * n + 1] += b[1] * w;
            }
        }
    }
    model.set_nodal_forces(&f).unwrap();
    let mut u = vec![0.0; model.n_dofs()];
    solve_static(&mut model, &mut u, 1, NewtonOptions::default()).unwrap();
    let (mut e0, mut e1) = (0.0, 0.0);
    for c in 0..mesh.n_cells() {
        cv.reinit(mesh.cell_kind(c), &coords(&mesh, c)).unwrap();
        for q in 0..cv.n_points() {
            let (ue, ge) = exact(cv.point(q));
            let mut uh = [0.0; 2];
            let mut gh = [[0.0; 2]; 2];
            for (a, &n) in mesh.cell(c).iter().enumerate() {
                for i in 0..2 {
                    uh[i] += cv.basis(q)[a] * u[2 * n + i];
                    for j in 0..2 {
                        gh[i][j] += cv.gradients(q)[a][j] * u[2 * n + i];
                    }
                }
            }
            for i in 0..2 {
                e0 += (uh[i] - ue[i]).powi(2) * cv.jxw(q);
                for j in 0..2 {
                    e1 += (gh[i][j] - ge[i][j]).powi(2) * cv.jxw(q);
                }
            }
        }
    }
    (e0.sqrt(), e1.sqrt())
}

fn slope(h: &[f64], e: &[f64]) -> f64 {
    let n = h.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = (
        h.iter().map(|v| v.ln()).collect(),
        e.iter().map(|v| v.ln()).collect(),
    );
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

fn check_rates(kind: CellKind) {
    let ns = [8usize, 16, 32, 64];
    let mut h = vec![];
    let mut l2 = vec![];
    let mut h1 = vec![];
    for &n in &ns {
        let mesh = structured_rectangle(n, n, [0.0, 0.0], [1.0, 1.0], kind).unwrap();
        let (a, b) = solve_and_measure(mesh);
        println!("{kind:?} n = {n:3}: L2 error {a:.4e}, H1 error {b:.4e}");
        h.push(1.0 / n as f64);
        l2.push(a);
        h1.push(b);
    }
    let (s0, s1) = (slope(&h, &l2), slope(&h, &h1));
    println!("{kind:?}: fitted L2 rate {s0:.3}, H1 rate {s1:.3}");
    assert!((s0 - 2.0).abs() < 0.1, "{kind:?}: L2 rate {s0}");
    assert!((s1 - 1.0).abs() < 0.1, "{kind:?}: H1 rate {s1}");
}

#[test]
fn mms_rates_fbar_quads() {
    check_rates(CellKind::Quad4);
}

#[test]
fn mms_rates_triangles() {
    check_rates(CellKind::Tri3);
}
