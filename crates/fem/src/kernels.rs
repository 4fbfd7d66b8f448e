//! Local weak forms of scalar problems, written to read like the mathematics.
//!
//! Each function adds one integral over a cell to a local system whose dofs
//! are `n_fields` fields per node (node-major), acting on `field`. They are
//! the building blocks of Poisson and Helmholtz problems and of tests.

use crate::element::CellValues;

/// `a(u, v) = ∫ k ∇u · ∇v` for component `field` of `n_fields`.
pub fn add_diffusion(
    cv: &CellValues,
    k: f64,
    n_fields: usize,
    field: usize,
    n_local: usize,
    ke: &mut [f64],
) {
    let nn = cv.n_nodes();
    for q in 0..cv.n_points() {
        let g = cv.gradients(q);
        let w = k * cv.jxw(q);
        for i in 0..nn {
            let ri = i * n_fields + field;
            for j in 0..nn {
                let cj = j * n_fields + field;
                ke[ri * n_local + cj] += w * (g[i][0] * g[j][0] + g[i][1] * g[j][1]);
            }
        }
    }
}

/// `m(u, v) = ∫ rho u v` for component `field` of `n_fields`.
pub fn add_mass(
    cv: &CellValues,
    rho: f64,
    n_fields: usize,
    field: usize,
    n_local: usize,
    me: &mut [f64],
) {
    let nn = cv.n_nodes();
    for q in 0..cv.n_points() {
        let n = cv.basis(q);
        let w = rho * cv.jxw(q);
        for i in 0..nn {
            let ri = i * n_fields + field;
            for j in 0..nn {
                me[ri * n_local + j * n_fields + field] += w * n[i] * n[j];
            }
        }
    }
}

/// `l(v) = ∫ f v` with `f` evaluated at the physical quadrature points.
pub fn add_source<F: Fn([f64; 2]) -> f64>(
    cv: &CellValues,
    f: F,
    n_fields: usize,
    field: usize,
    fe: &mut [f64],
) {
    let nn = cv.n_nodes();
    for q in 0..cv.n_points() {
        let n = cv.basis(q);
        let w = f(cv.point(q)) * cv.jxw(q);
        for i in 0..nn {
            fe[i * n_fields + field] += w * n[i];
        }
    }
}
