//! Newton converges quadratically on a nonlinear Poisson problem and reports
//! divergence with its residual history; the Lanczos eigen solver finds the
//! Dirichlet Laplacian's eigenvalues and converges under refinement.

use std::f64::consts::PI;
use std::sync::Arc;
use voxrs_fem::eigen::{lowest_eigenpairs, lowest_eigenpairs_constrained, EigenOptions};
use voxrs_fem::element::CellValues;
use voxrs_fem::kernels::{add_diffusion, add_mass};
use voxrs_fem::mesh::{structured_rectangle, CellKind, Mesh};
use voxrs_fem::sparse::{CscMatrix, SparsityPattern};
use voxrs_fem::{
    Assembler, DirichletBc, DofMap, FemError, Newton, NewtonOptions, NonlinearSystem, SolverKind,
};

/// -div((1 + u^2) grad u) = f, u = 0 on the boundary.
struct NonlinearPoisson {
    mesh: Mesh,
    asm: Assembler,
    bc: DirichletBc,
}

impl NonlinearSystem for NonlinearPoisson {
    fn evaluate(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        jac: Option<&mut [f64]>,
    ) -> voxrs_fem::Result<()> {
        let mesh = &self.mesh;
        let want_j = jac.is_some();
        let mut scratch = vec![0.0; self.asm.pattern().nnz()];
        let jv: &mut [f64] = match jac {
            Some(j) => j,
            None => &mut scratch,
        };
        self.asm.assemble(
            if want_j { Some(&mut *jv) } else { None },
            Some(&mut *r),
            || (CellValues::new(3), Vec::new()),
            |(cv, xy), ls| {
                mesh.cell_coords_into(ls.element, xy);
                cv.reinit(mesh.cell_kind(ls.element), xy)?;
                let n = ls.n();
                for q in 0..cv.n_points() {
                    let (nb, g, w) = (cv.basis(q), cv.gradients(q), cv.jxw(q));
                    let mut u = 0.0;
                    let mut gu = [0.0; 2];
                    for i in 0..n {
                        let xi = x[ls.dofs[i]];
                        u += nb[i] * xi;
                        gu[0] += g[i][0] * xi;
                        gu[1] += g[i][1] * xi;
                    }
                    let k = 1.0 + u * u;
                    for i in 0..n {
                        let gi_gu = g[i][0] * gu[0] + g[i][1] * gu[1];
                        ls.vector[i] += w * (k * gi_gu - 10.0 * nb[i]);
                        for j in 0..n {
                            let gij = g[i][0] * g[j][0] + g[i][1] * g[j][1];
                            ls.matrix[i * n + j] += w * (k * gij + 2.0 * u * nb[j] * gi_gu);
                        }
                    }
                }
                Ok(())
            },
        )?;
        self.bc.zero_constrained(r);
        if want_j {
            self.bc.apply(self.asm.pattern(), jv, None, None);
        }
        Ok(())
    }
}

#[test]
fn newton_converges_quadratically_on_nonlinear_poisson() {
    let mesh = structured_rectangle(16, 16, [0.0, 0.0], [1.0, 1.0], CellKind::Quad4).unwrap();
    let dm = DofMap::new(mesh.n_nodes(), 1).unwrap();
    let (flat, off) = dm.cell_dofs(&mesh);
    let asm = Assembler::new(dm.n_dofs(), &flat, &off, &[]).unwrap();
    let bc = DirichletBc::new(asm.pattern(), &mesh.exterior_nodes()).unwrap();
    let pattern = asm.pattern().clone();
    let mut sys = NonlinearPoisson { mesh, asm, bc };
    let mut newton = Newton::new(
        pattern,
        SolverKind::Lu,
        NewtonOptions {
            rtol: 1e-13,
            ..Default::default()
        },
    )
    .unwrap();
    let mut x = vec![0.0; dm.n_dofs()];
    let rep = newton.solve(&mut sys, &mut x).unwrap();
    println!("residual history: {:?}", rep.residual_history);
    let h = &rep.residual_history;
    assert!(rep.iterations <= 7, "{} iterations", rep.iterations);
    // quadratic: log r_{k+1} / log r_k -> 2 once in the asymptotic range
    let mut seen = false;
    for k in 1..h.len() - 1 {
        let (a, b, c) = (h[k - 1] / h[0], h[k] / h[0], h[k + 1] / h[0]);
        if b < 1e-2 && c > 1e-13 {
            let order = (c.ln() - b.ln()) / (b.ln() - a.ln());
            println!("observed order at iteration {k}: {order:.2}");
            assert!(order > 1.7, "convergence order {order}");
            seen = true;
        }
    }
    assert!(seen, "no asymptotic iteration observed");
}

/// Newton for a one-unknown system.
fn scalar_newton(options: NewtonOptions) -> Newton {
    let p = Arc::new(SparsityPattern::from_element_dofs(1, [&[0usize][..]]).unwrap());
    Newton::new(p, SolverKind::Lu, options).unwrap()
}

struct NoRoot;
impl NonlinearSystem for NoRoot {
    fn evaluate(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        jac: Option<&mut [f64]>,
    ) -> voxrs_fem::Result<()> {
        // r(x) = x^2 + 1 has no real root
        r[0] = x[0] * x[0] + 1.0;
        if let Some(j) = jac {
            j[0] = 2.0 * x[0] + 1e-3;
        }
        Ok(())
    }
}

#[test]
fn newton_divergence_is_an_error_with_history() {
    let mut newton = scalar_newton(NewtonOptions {
        max_iterations: 12,
        ..Default::default()
    });
    let mut x = vec![3.0];
    let e = newton.solve(&mut NoRoot, &mut x).unwrap_err();
    match &e {
        FemError::NewtonDiverged { history, .. } => assert!(!history.is_empty()),
        other => panic!("unexpected error {other:?}"),
    }
    assert!(e.to_string().contains("residual history ["), "{e}");
}

fn laplace_matrices(mesh: &Mesh) -> (CscMatrix, CscMatrix) {
    let dm = DofMap::new(mesh.n_nodes(), 1).unwrap();
    let (flat, off) = dm.cell_dofs(mesh);
    let mut asm = Assembler::new(dm.n_dofs(), &flat, &off, &[]).unwrap();
    let mut k = CscMatrix::zeros(asm.pattern().clone());
    let mut m = CscMatrix::zeros(asm.pattern().clone());
    for (target, mass) in [(&mut k, false), (&mut m, true)] {
        asm.assemble(
            Some(&mut target.values),
            None,
            || (CellValues::new(2), Vec::new()),
            |(cv, xy), ls| {
                mesh.cell_coords_into(ls.element, xy);
                cv.reinit(mesh.cell_kind(ls.element), xy)?;
                let n = ls.n();
                if mass {
                    add_mass(cv, 1.0, 1, 0, n, ls.matrix);
                } else {
                    add_diffusion(cv, 1.0, 1, 0, n, ls.matrix);
                }
                Ok(())
            },
        )
        .unwrap();
    }
    (k, m)
}

#[test]
fn dirichlet_laplacian_eigenvalues_converge_to_analytic() {
    // unit square: lambda = pi^2 (m^2 + n^2): 2, 5, 5, 8, 10, 10 times pi^2
    let exact: Vec<f64> = [2.0, 5.0, 5.0, 8.0, 10.0, 10.0]
        .iter()
        .map(|v| v * PI * PI)
        .collect();
    let mut prev_err = f64::INFINITY;
    for n in [8, 16, 32] {
        let mesh = structured_rectangle(n, n, [0.0, 0.0], [1.0, 1.0], CellKind::Quad4).unwrap();
        let (k, m) = laplace_matrices(&mesh);
        let b = mesh.exterior_nodes();
        let free: Vec<usize> = (0..mesh.n_nodes())
            .filter(|i| b.binary_search(i).is_err())
            .collect();
        let r = lowest_eigenpairs_constrained(&k, &m, &free, 6, EigenOptions::default()).unwrap();
        let err = r
            .values
            .iter()
            .zip(&exact)
            .map(|(a, b)| (a - b).abs() / b)
            .fold(0.0, f64::max);
        println!(
            "n={n}: eigenvalues / pi^2 = {:?}, max rel err {err:.2e}",
            r.values.iter().map(|v| v / PI / PI).collect::<Vec<_>>()
        );
        assert!(
            r.residuals.iter().all(|x| *x < 1e-8),
            "residuals {:?}",
            r.residuals
        );
        assert!(
            err < prev_err / 3.0,
            "not converging: {err} after {prev_err}"
        );
        prev_err = err;
        // M-orthonormal
        let v0 = r.vector(0);
        let mut mv = vec![0.0; v0.len()];
        m.mul_vec(v0, &mut mv);
        let nrm: f64 = v0.iter().zip(&mv).map(|(a, b)| a * b).sum();
        assert!((nrm - 1.0).abs() < 1e-10);
    }
    assert!(prev_err < 0.01, "fine-mesh error {prev_err}");
}

#[test]
fn neumann_laplacian_finds_the_zero_mode_with_a_negative_shift() {
    let mesh = structured_rectangle(10, 5, [0.0, 0.0], [2.0, 1.0], CellKind::Tri3).unwrap();
    let (k, m) = laplace_matrices(&mesh);
    let r = lowest_eigenpairs(
        &k,
        &m,
        3,
        EigenOptions {
            shift: -1.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(r.values[0].abs() < 1e-9, "{:?}", r.values);
    // next: (pi/2)^2 and pi^2 (modes along x of a 2 x 1 box)
    assert!(
        (r.values[1] / (PI * PI / 4.0) - 1.0).abs() < 0.02,
        "{:?}",
        r.values
    );
    assert!(
        (r.values[2] / (PI * PI) - 1.0).abs() < 0.05,
        "{:?}",
        r.values
    );
}

/// A system whose residual cannot be evaluated away from x = 0 (like an element that
/// inverts): Newton must say so instead of blaming the line search.
struct FailsAwayFromZero;
impl NonlinearSystem for FailsAwayFromZero {
    fn evaluate(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        jac: Option<&mut [f64]>,
    ) -> voxrs_fem::Result<()> {
        if x[0].abs() > 1e-3 {
            return Err(FemError::InvalidInput("cell 4 inverted".into()));
        }
        r[0] = 1.0;
        if let Some(j) = jac {
            j[0] = -1.0;
        }
        Ok(())
    }
}

#[test]
fn newton_reports_evaluation_failures_at_trial_points() {
    let mut newton = scalar_newton(NewtonOptions {
        max_backtracks: 2,
        ..Default::default()
    });
    let mut x = vec![0.0];
    let e = newton
        .solve(&mut FailsAwayFromZero, &mut x)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("could not be evaluated") && e.contains("cell 4 inverted"),
        "{e}"
    );
    assert_eq!(x[0], 0.0, "the last accepted iterate is kept");
}

/// `r(x) = x + 0.1 x^3 - b`: mildly nonlinear, its tangent changes little near the root.
struct MildCubic {
    b: f64,
}
impl NonlinearSystem for MildCubic {
    fn evaluate(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        jac: Option<&mut [f64]>,
    ) -> voxrs_fem::Result<()> {
        r[0] = x[0] + 0.1 * x[0].powi(3) - self.b;
        if let Some(j) = jac {
            j[0] = 1.0 + 0.3 * x[0] * x[0];
        }
        Ok(())
    }
}

#[test]
fn modified_newton_keeps_factors_across_solves_and_reaches_the_same_root() {
    let opts = NewtonOptions {
        reuse_factorization: true,
        rtol: 1e-12,
        ..Default::default()
    };
    let mut newton = scalar_newton(opts);
    let mut full = scalar_newton(NewtonOptions {
        rtol: 1e-12,
        ..Default::default()
    });
    // A sequence of nearby problems, as the steps of a time integration.
    let (mut x, mut y) = (vec![0.9], vec![0.9]);
    let mut factorizations = Vec::new();
    for k in 0..6 {
        let b = 1.0 + 0.01 * k as f64;
        let rep = newton.solve(&mut MildCubic { b }, &mut x).unwrap();
        full.solve(&mut MildCubic { b }, &mut y).unwrap();
        factorizations.push(rep.factorizations);
        assert!((x[0] - y[0]).abs() < 1e-10, "{} vs {}", x[0], y[0]);
    }
    // The first solve factors; later ones reuse the kept factors (no new one).
    assert!(factorizations[0] >= 1);
    assert!(
        factorizations[1..].iter().all(|&f| f == 0),
        "{factorizations:?}"
    );
}

/// Newton at the round-off floor (issue 14): started from a converged solution with
/// tolerances no residual can meet (`rtol = atol = 0`), it stops at the floor
/// `factor eps || |J| |x| ||` instead of spending its iterations; with the test off the
/// same solve fails.
#[test]
fn newton_stops_at_the_round_off_floor() {
    let build = || {
        let mesh = structured_rectangle(16, 16, [0.0, 0.0], [1.0, 1.0], CellKind::Quad4).unwrap();
        let dm = DofMap::new(mesh.n_nodes(), 1).unwrap();
        let (flat, off) = dm.cell_dofs(&mesh);
        let asm = Assembler::new(dm.n_dofs(), &flat, &off, &[]).unwrap();
        let bc = DirichletBc::new(asm.pattern(), &mesh.exterior_nodes()).unwrap();
        NonlinearPoisson { mesh, asm, bc }
    };
    let mut sys = build();
    let pattern = sys.asm.pattern().clone();
    let n = pattern.n();
    let mut newton =
        Newton::new(pattern.clone(), SolverKind::Lu, NewtonOptions::default()).unwrap();
    let mut x = vec![0.0; n];
    newton.solve(&mut sys, &mut x).unwrap();
    // Perturb the converged solution by 1e-6 relative, then ask for the impossible.
    let x0: Vec<f64> = x.iter().map(|v| v * (1.0 + 1e-6)).collect();
    let strict = NewtonOptions {
        rtol: 0.0,
        atol: 0.0,
        xtol: 0.0,
        max_iterations: 20,
        ..Default::default()
    };
    let mut newton = Newton::new(pattern.clone(), SolverKind::Lu, strict).unwrap();
    let mut x = x0.clone();
    let rep = newton.solve(&mut sys, &mut x).unwrap();
    println!(
        "from 1e-6 off the root: {} iterations, history {:?}, floor {:.3e}",
        rep.iterations, rep.residual_history, rep.residual_floor
    );
    assert!(rep.stopped_at_floor && rep.iterations <= 3, "{rep:?}");
    let mut off = Newton::new(
        pattern,
        SolverKind::Lu,
        NewtonOptions {
            round_off_factor: 0.0,
            ..strict
        },
    )
    .unwrap();
    let mut x = x0;
    let e = off.solve(&mut sys, &mut x);
    println!("floor test off: {e:?}");
    assert!(e.is_err());
}
