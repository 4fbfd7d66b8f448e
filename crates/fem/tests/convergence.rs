//! Manufactured-solution convergence of the Poisson problem: fitted L2 rate 2 ± 0.1
//! and H1 rate 1 ± 0.1 on quads and triangles of a smoothly distorted mesh.

mod common;
use common::*;
use std::f64::consts::PI;
use voxrs_fem::mesh::CellKind;

fn u(p: [f64; 2]) -> f64 {
    (PI * p[0]).sin() * (1.5 * p[1]).exp() + p[0] * p[1]
}
fn grad(p: [f64; 2]) -> [f64; 2] {
    [
        PI * (PI * p[0]).cos() * (1.5 * p[1]).exp() + p[1],
        1.5 * (PI * p[0]).sin() * (1.5 * p[1]).exp() + p[0],
    ]
}
fn f(p: [f64; 2]) -> f64 {
    // -Δu
    (PI * PI - 2.25) * (PI * p[0]).sin() * (1.5 * p[1]).exp()
}

/// Fitted (L2, H1) rates on smoothly distorted squares of `ns` cells a side.
fn study_on(kind: CellKind, ns: &[usize]) -> (f64, f64) {
    let mut h = vec![];
    let mut e0 = vec![];
    let mut e1 = vec![];
    for &n in ns {
        let m = distorted_square(n, kind, 0.03);
        let uh = solve_poisson(&m, f, u);
        let (a, b) = errors(&m, &uh, u, grad);
        println!("{kind:?} n={n:3}: L2 {a:.4e}  H1 {b:.4e}");
        h.push(1.0 / n as f64);
        e0.push(a);
        e1.push(b);
    }
    (fitted_rate(&h, &e0), fitted_rate(&h, &e1))
}

fn study(kind: CellKind) -> (f64, f64) {
    study_on(kind, &[8, 16, 32, 64])
}

#[test]
fn poisson_rates_quads() {
    let (r0, r1) = study(CellKind::Quad4);
    println!("quad4: L2 rate {r0:.3}, H1 rate {r1:.3}");
    assert!((r0 - 2.0).abs() < 0.1, "L2 rate {r0}");
    assert!((r1 - 1.0).abs() < 0.1, "H1 rate {r1}");
}

#[test]
fn poisson_rates_triangles() {
    let (r0, r1) = study(CellKind::Tri3);
    println!("tri3: L2 rate {r0:.3}, H1 rate {r1:.3}");
    assert!((r0 - 2.0).abs() < 0.1, "L2 rate {r0}");
    assert!((r1 - 1.0).abs() < 0.1, "H1 rate {r1}");
}

/// Quadratic elements on the same smoothly distorted square: the distortion moves the
/// mid and centre nodes too, so the cells are curved (isoparametric). Expected L2
/// rate 3, H1 rate 2.
fn study_quadratic(kind: CellKind) -> (f64, f64) {
    study_on(kind, &[4, 8, 16, 32])
}

#[test]
fn poisson_rates_quadratic_cells() {
    for kind in [CellKind::Quad9, CellKind::Tri6] {
        let (r0, r1) = study_quadratic(kind);
        println!("{kind:?}: L2 rate {r0:.3}, H1 rate {r1:.3}");
        assert!((r0 - 3.0).abs() < 0.15, "{kind:?} L2 rate {r0}");
        assert!((r1 - 2.0).abs() < 0.15, "{kind:?} H1 rate {r1}");
    }
}

/// Quadratic patch test: a quadratic solution (constant load) is reproduced to
/// round-off on a randomly distorted straight-sided quadratic mesh (the linear mesh
/// distorted, then made quadratic).
#[test]
fn quadratic_fields_are_exact_on_distorted_straight_sided_quadratic_meshes() {
    let uq = |p: [f64; 2]| {
        1.0 + p[0] - 2.0 * p[1] + 0.7 * p[0] * p[0] - 0.4 * p[0] * p[1] + 1.3 * p[1] * p[1]
    };
    let gq = |p: [f64; 2]| {
        [
            1.0 + 1.4 * p[0] - 0.4 * p[1],
            -2.0 - 0.4 * p[0] + 2.6 * p[1],
        ]
    };
    let fq = |_: [f64; 2]| -(1.4 + 2.6);
    for kind in [CellKind::Quad4, CellKind::Tri3] {
        let mut lin =
            voxrs_fem::mesh::structured_rectangle(6, 5, [0.0, 0.0], [1.0, 1.0], kind).unwrap();
        voxrs_fem::mesh::distort_interior(&mut lin, 0.25, 1.0 / 6.0, 11).unwrap();
        let m = lin.to_quadratic().unwrap();
        let uh = solve_poisson(&m, fq, uq);
        let nodal = m
            .nodes()
            .iter()
            .zip(&uh)
            .map(|(p, v)| (v - uq(*p)).abs())
            .fold(0.0, f64::max);
        let (e0, e1) = errors(&m, &uh, uq, gq);
        println!(
            "{:?}: max nodal error {nodal:.3e}, L2 {e0:.3e}, H1 {e1:.3e}",
            kind.quadratic()
        );
        assert!(nodal < 1e-12 && e1 < 1e-11, "{nodal:.3e} {e1:.3e}");
    }
}
