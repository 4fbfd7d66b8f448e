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

fn study(kind: CellKind) -> (f64, f64) {
    let ns = [8, 16, 32, 64];
    let mut h = vec![];
    let mut e0 = vec![];
    let mut e1 = vec![];
    for &n in &ns {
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
