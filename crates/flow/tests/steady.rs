//! The steady solve (issue 14): Newton on the steady equations with the stabilization
//! at the current iterate converges in a few iterations and gives the state a long
//! time march reaches.

mod common;
use common::*;
use voxrs_fem::CellKind;
use voxrs_flow::solver::{FlowSolver, SteadyOptions};

fn max_diff(a: &[f64], b: &[f64], field: usize) -> (f64, f64) {
    let (mut d, mut m) = (0.0f64, 0.0f64);
    for n in 0..a.len() / 3 {
        let i = 3 * n + field;
        d = d.max((a[i] - b[i]).abs());
        m = m.max(a[i].abs());
    }
    (d, m)
}

#[test]
fn steady_cavity_re100_converges_quadratically_and_matches_the_time_march() {
    for kind in [CellKind::Quad9, CellKind::Tri6] {
        let (mesh, mut opts, bcs) = cavity(12, kind, 100.0);
        opts.pressure_reference = Some((0, 0.0));
        let mut s = FlowSolver::new(mesh.clone(), opts, bcs.clone()).unwrap();
        let rep = s.solve_steady(SteadyOptions::default()).unwrap();
        println!(
            "{kind:?}: steady solve from rest {} iterations ({} backtracks), {:.3} s, history {:?}",
            rep.iterations, rep.backtracks, rep.total_s, rep.residual_history
        );
        assert!(
            rep.iterations <= 10,
            "{kind:?}: {} iterations",
            rep.iterations
        );
        // Quadratic: once below 1e-3 of the start, each residual at most ~ the square.
        let h = &rep.residual_history;
        let rel: Vec<f64> = h.iter().map(|r| r / h[0]).collect();
        for k in 1..rel.len() - 1 {
            if rel[k] < 1e-3 && rel[k + 1] > 1e-13 {
                assert!(
                    rel[k + 1] < 10.0 * rel[k] * rel[k],
                    "{kind:?}: not quadratic: {rel:?}"
                );
            }
        }
        // The time march (backward Euler, dt = 1e4 s) to its steady state.
        opts.dt = 1e4;
        opts.rho_inf = 0.0;
        opts.atol = 0.0;
        opts.max_iterations = 30;
        let mut t = FlowSolver::new(mesh, opts, bcs).unwrap();
        let mut steps = 0;
        loop {
            let r = t.step().unwrap();
            steps += 1;
            if r.residual_history[0] < 1e-11 || steps == 60 {
                break;
            }
        }
        let (dv, vmax) = max_diff(s.state(), t.state(), 0);
        let (dw, _) = max_diff(s.state(), t.state(), 1);
        let (dp, pmax) = max_diff(s.state(), t.state(), 2);
        println!(
            "{kind:?}: steady vs {steps} steps of 1e4 s: velocity {:.3e}, pressure {:.3e} (relative)",
            dv.max(dw) / vmax,
            dp / pmax
        );
        assert!(steps < 60);
        assert!(dv.max(dw) < 1e-6 * vmax && dp < 1e-6 * pmax);
    }
}

/// The control: with the stabilization held fixed in each iteration's Jacobian, the
/// same solve converges only linearly (more iterations for the same tolerance).
#[test]
fn without_the_stabilization_derivative_newton_is_slower() {
    let (mesh, mut opts, bcs) = cavity(12, CellKind::Quad9, 100.0);
    opts.pressure_reference = Some((0, 0.0));
    let mut a = FlowSolver::new(mesh.clone(), opts, bcs.clone()).unwrap();
    let full = a.solve_steady(SteadyOptions::default()).unwrap();
    let mut b = FlowSolver::new(mesh, opts, bcs).unwrap();
    let frozen = b.solve_steady(SteadyOptions {
        consistent_stabilization: false,
        max_iterations: 60,
        ..Default::default()
    });
    match &frozen {
        Ok(r) => println!(
            "frozen stabilization: {} iterations against {}; history {:?}",
            r.iterations, full.iterations, r.residual_history
        ),
        Err(e) => println!("frozen stabilization failed: {e}"),
    }
    assert!(frozen.map_or(true, |r| r.iterations > full.iterations + 2));
}

/// A pressure-driven Poiseuille channel on distorted quad9 cells: the steady solve
/// gives the parabola to round-off (as the time march does, docs/flow.md).
#[test]
fn steady_poiseuille_is_exact_on_quadratic_cells() {
    let (l, hh, dp) = (0.02, 0.004, 1.0);
    let mesh = channel(8, 4, l, hh, CellKind::Quad4, 0.25);
    let mesh = std::sync::Arc::new(mesh.to_quadratic().unwrap());
    let opts = voxrs_flow::solver::FlowOptions {
        model: voxrs_flow::state::FlowModel::Incompressible,
        linear_solver: voxrs_flow::solver::LinearSolverMode::Direct,
        ..Default::default()
    };
    let mu = opts.air.viscosity_pa_s;
    let mut s = FlowSolver::new(mesh.clone(), opts, pressure_driven(dp)).unwrap();
    let rep = s.solve_steady(SteadyOptions::default()).unwrap();
    let g = dp / l;
    let umax = g * hh * hh / (8.0 * mu);
    let mut err = 0.0f64;
    for (n, x) in mesh.nodes().iter().enumerate() {
        let u = g * x[1] * (hh - x[1]) / (2.0 * mu);
        err = err
            .max((s.state()[3 * n] - u).abs())
            .max(s.state()[3 * n + 1].abs());
    }
    println!(
        "steady Poiseuille quad9: {} iterations, history {:?}, max velocity error / u_max {:.3e}",
        rep.iterations,
        rep.residual_history,
        err / umax
    );
    assert!(err < 1e-10 * umax);
    assert!(rep.iterations <= 4);
}

/// With the step's factors in single precision (GMRES or modified-Newton modes) the
/// steady solve factors in double precision: the same iterations and solution as with
/// the direct mode.
#[test]
fn steady_solve_with_single_precision_step_factors() {
    let (mesh, mut opts, bcs) = cavity(12, CellKind::Quad9, 100.0);
    opts.pressure_reference = Some((0, 0.0));
    let mut a = FlowSolver::new(mesh.clone(), opts, bcs.clone()).unwrap();
    let ra = a.solve_steady(SteadyOptions::default()).unwrap();
    for mode in [
        voxrs_flow::solver::LinearSolverMode::GmresStaleLu,
        voxrs_flow::solver::LinearSolverMode::ModifiedNewton,
    ] {
        opts.linear_solver = mode;
        opts.factor_precision = voxrs_fem::FactorPrecision::Single;
        let mut b = FlowSolver::new(mesh.clone(), opts, bcs.clone()).unwrap();
        let rb = b.solve_steady(SteadyOptions::default()).unwrap();
        let (dv, vmax) = max_diff(a.state(), b.state(), 0);
        println!(
            "{mode:?}: {} iterations against {}; velocity difference {:.2e}",
            rb.iterations,
            ra.iterations,
            dv / vmax
        );
        assert_eq!(rb.iterations, ra.iterations);
        assert!(dv < 1e-12 * vmax);
        // and the time steps after it still run
        b.step().unwrap();
    }
}
