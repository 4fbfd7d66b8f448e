//! Large deformation: a slender cantilever under a dead end load against the elastica.
//!
//! Plane strain with nu = 0 (so the beam modulus is E), L = 1 m, h = 0.02 m, St.
//! Venant–Kirchhoff, 500 x 8 F-bar quads, clamped at x = 0, a vertical traction on the free end of total
//! P = k EI / L^2 with k = 3 (tip rotation about 56 degrees). The reference is the
//! inextensible elastica `theta'' = -k cos(theta)`, `theta(0) = 0`, `theta'(1) = 0`,
//! solved here by shooting with RK4, checked against Mattiasson's table (IJNME 17,
//! 1981: k = 3 gives u_y/L = 0.60325, (L - x)/L = 0.25442). The finite-element tip
//! displacement (mid-thickness node) must be within 1% of it; the Newton residuals
//! of every load step are printed, and quadratic convergence is asserted on the
//! displacement error of a Newton solve by hand (see the test).

use voxrs_fem::linsolve::SparseLu;
use voxrs_fem::mesh::{structured_rectangle, CellKind};
use voxrs_fem::newton::NewtonOptions;
use voxrs_fem::solid::{solve_static, MaterialModel, SolidMaterial, SolidModel};

/// `(theta'(0), x_tip, y_tip)` of the elastica for load parameter `k` (unit length).
fn elastica(k: f64) -> (f64, f64, f64) {
    let n = 4000;
    let h = 1.0 / n as f64;
    // State (theta, theta', x, y); returns the final state.
    let integrate = |kappa0: f64| -> [f64; 4] {
        let rhs = |s: [f64; 4]| [s[1], -k * s[0].cos(), s[0].cos(), s[0].sin()];
        let mut s = [0.0, kappa0, 0.0, 0.0];
        for _ in 0..n {
            let k1 = rhs(s);
            let add = |a: [f64; 4], b: [f64; 4], c: f64| {
                [
                    a[0] + c * b[0],
                    a[1] + c * b[1],
                    a[2] + c * b[2],
                    a[3] + c * b[3],
                ]
            };
            let k2 = rhs(add(s, k1, h / 2.0));
            let k3 = rhs(add(s, k2, h / 2.0));
            let k4 = rhs(add(s, k3, h));
            for i in 0..4 {
                s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        s
    };
    // Bisection on theta'(1) = 0 for theta'(0) in (0, k] (moment at the root <= k).
    let (mut lo, mut hi) = (0.0, k);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if integrate(mid)[1] > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let s = integrate(0.5 * (lo + hi));
    (0.5 * (lo + hi), s[2], s[3])
}

#[test]
fn elastica_reference_matches_mattiasson() {
    let (_, x, y) = elastica(3.0);
    println!("elastica k = 3: (L - x)/L = {:.5}, y/L = {y:.5}", 1.0 - x);
    assert!((1.0 - x - 0.25442).abs() < 2e-5 && (y - 0.60325).abs() < 2e-5);
    let (_, x, y) = elastica(1.0);
    assert!((1.0 - x - 0.05643).abs() < 2e-5 && (y - 0.30172).abs() < 2e-5);
}

/// Plain Newton by hand on `f_int(u) = scale f_ext`: returns the iterates.
fn newton_iterates(model: &mut SolidModel, u0: &[f64], scale: f64, iters: usize) -> Vec<Vec<f64>> {
    let n = model.n_dofs();
    let mut lu = SparseLu::new(model.pattern().clone()).unwrap();
    let mut jac = vec![0.0; model.pattern().nnz()];
    let (mut r, mut fe) = (vec![0.0; n], vec![0.0; n]);
    let mut u = u0.to_vec();
    let mut out = vec![u.clone()];
    for _ in 0..iters {
        model
            .internal_force(&u, Some(&mut r), Some(&mut jac))
            .unwrap();
        model.external_force(&u, scale, &mut fe, Some(&mut jac));
        for (a, b) in r.iter_mut().zip(&fe) {
            *a = b - *a;
        }
        model.apply_constraints(Some(&mut jac), Some(&mut r));
        lu.factorize(&jac).unwrap();
        lu.solve_in_place(&mut r).unwrap();
        for (a, b) in u.iter_mut().zip(&r) {
            *a += b;
        }
        out.push(u.clone());
    }
    out
}

/// Relative displacement errors of Newton's iterates in the first of `steps` load
/// steps (from the unloaded state), against the converged end of the same iteration.
fn newton_errors(model: &mut SolidModel, steps: usize) -> Vec<f64> {
    let u0 = vec![0.0; model.n_dofs()];
    let mut it = newton_iterates(model, &u0, 1.0 / steps as f64, 12);
    let u_star = it.pop().unwrap();
    let ns = u_star.iter().map(|x| x * x).sum::<f64>().sqrt();
    it.iter()
        .map(|x| {
            x.iter()
                .zip(&u_star)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
                / ns
        })
        .collect()
}

#[test]
fn cantilever_end_load_matches_the_elastica_with_quadratic_newton() {
    let (length, h) = (1.0, 0.02);
    let (nx, ny) = (500, 8);
    let e = 1.0e7;
    let k = 3.0;
    let mesh = structured_rectangle(nx, ny, [0.0, -h / 2.0], [length, h], CellKind::Quad4).unwrap();
    let tip = (0..mesh.n_nodes())
        .find(|&n| {
            let p = mesh.node(n);
            (p[0] - length).abs() < 1e-12 && p[1].abs() < 1e-12
        })
        .unwrap();
    let mat = SolidMaterial::undamped(MaterialModel::StVenantKirchhoff, e, 0.0, 1000.0).unwrap();
    let mut model = SolidModel::new(mesh, &[(0, mat)]).unwrap();
    model.fix("left", &[0, 1]).unwrap();
    let ei = e * h * h * h / 12.0;
    let p = k * ei / (length * length);
    model.add_traction("right", [0.0, p / h]).unwrap();
    let mut u = vec![0.0; model.n_dofs()];
    let opts = NewtonOptions {
        rtol: 1e-12,
        // The residual-norm line search rejects the (good) full steps of a slender
        // beam, whose residual after a bending predictor is dominated by membrane
        // forces: plain Newton.
        line_search: false,
        ..NewtonOptions::default()
    };
    let steps = 8;
    let rep = solve_static(&mut model, &mut u, steps, opts).unwrap();
    for (s, r) in rep.steps.iter().enumerate() {
        let hist: Vec<String> = r
            .residual_history
            .iter()
            .map(|v| format!("{v:.3e}"))
            .collect();
        println!("load step {}: residuals [{}]", s + 1, hist.join(", "));
        assert!(
            r.iterations <= 10,
            "step {}: {} iterations",
            s + 1,
            r.iterations
        );
    }
    // Quadratic convergence, measured on the displacement error (the residual norm of a
    // slender beam mixes membrane and bending scales and reaches its round-off floor
    // eps |K| |u| after one asymptotic iteration). Redo the first load step by hand from
    // the unloaded state with the same tangent and record |u_k - u*| / |u*|.
    let errors = newton_errors(&mut model, steps);
    // Quadratic: e_{k+1} <= C e_k^2 with one bounded C over several decades (linear
    // convergence would make e_{k+1} / e_k^2 = rho / e_k grow without bound).
    let floor = errors.iter().cloned().fold(f64::INFINITY, f64::min);
    let ratios: Vec<f64> = errors
        .windows(2)
        .filter(|w| w[0] < 1e-2 && w[1] > 10.0 * floor)
        .map(|w| w[1] / (w[0] * w[0]))
        .collect();
    let errs: Vec<String> = errors.iter().map(|e| format!("{e:.3e}")).collect();
    println!(
        "first load step by hand: |u_k - u*|/|u*| = [{}], e_(k+1)/e_k^2 = {ratios:.1?}",
        errs.join(", ")
    );
    assert!(
        ratios.len() >= 2,
        "too few iterations in the asymptotic range"
    );
    assert!(ratios.iter().all(|&c| c < 1e3), "not quadratic: {ratios:?}");
    let (_, xe, ye) = elastica(k);
    let (ux_ref, uy_ref) = (xe - 1.0, ye);
    let (ux, uy) = (u[2 * tip] / length, u[2 * tip + 1] / length);
    let (ex, ey) = (
        (ux - ux_ref).abs() / ux_ref.abs(),
        (uy - uy_ref).abs() / uy_ref,
    );
    println!(
        "tip: u_x/L = {ux:.5} (elastica {ux_ref:.5}, error {:.3}%), u_y/L = {uy:.5} \
         (elastica {uy_ref:.5}, error {:.3}%)",
        100.0 * ex,
        100.0 * ey
    );
    assert!(ex < 0.01 && ey < 0.01);
}
