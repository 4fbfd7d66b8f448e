//! The three ways to compute the Newton corrections (full Newton with a direct
//! solve, modified Newton with stale LU factors, GMRES preconditioned by stale LU
//! factors) converge to the same steps to the Newton tolerance.

mod common;
use common::*;
use voxrs_fem::split_lu::Factorization;
use voxrs_fem::{CellKind, FactorPrecision};
use voxrs_flow::solver::{FlowOptions, FlowSolver, LinearSolverMode};
use voxrs_flow::state::FlowModel;

struct Run {
    state: Vec<f64>,
    iterations: usize,
    factorizations: usize,
    gmres_iterations: usize,
}

fn run(model: FlowModel, mode: LinearSolverMode, steps: usize) -> Run {
    run_with(model, mode, FactorPrecision::Double, 0, steps)
}

fn run_with(
    model: FlowModel,
    mode: LinearSolverMode,
    factor_precision: FactorPrecision,
    gmres_guess_steps: usize,
    steps: usize,
) -> Run {
    run_factored(
        model,
        mode,
        factor_precision,
        Factorization::General,
        gmres_guess_steps,
        steps,
    )
}

fn run_factored(
    model: FlowModel,
    mode: LinearSolverMode,
    factor_precision: FactorPrecision,
    factorization: Factorization,
    gmres_guess_steps: usize,
    steps: usize,
) -> Run {
    let mesh = channel(24, 8, 0.02, 0.004, CellKind::Quad4, 0.2);
    let opts = FlowOptions {
        model,
        dt: 1e-4,
        rho_inf: 0.5,
        linear_solver: mode,
        factor_precision,
        factorization,
        gmres_guess_steps,
        ..Default::default()
    };
    let bcs = pressure_driven(10.0);
    let mut s = FlowSolver::new(mesh, opts, bcs).unwrap();
    let expected = match mode {
        LinearSolverMode::Direct => Factorization::General,
        _ => factorization,
    };
    let mut r = Run {
        state: Vec::new(),
        iterations: 0,
        factorizations: 0,
        gmres_iterations: 0,
    };
    for _ in 0..steps {
        let rep = s.step().unwrap();
        r.iterations += rep.iterations;
        r.factorizations += rep.factorizations;
        r.gmres_iterations += rep.gmres_iterations;
    }
    r.state = s.state().to_vec();
    assert_eq!(s.factorization(), expected, "the factorization fell back");
    r
}

/// Largest difference relative to the largest value, for velocity and pressure.
fn rel_diff(a: &[f64], b: &[f64]) -> (f64, f64) {
    let scale = |f: usize| {
        a.iter()
            .skip(f)
            .step_by(3)
            .fold(0.0f64, |m, v| m.max(v.abs()))
    };
    let diff = |f: usize| {
        a.iter()
            .zip(b)
            .skip(f)
            .step_by(3)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
    };
    (diff(0).max(diff(1)) / scale(0), diff(2) / scale(2))
}

#[test]
fn gmres_with_stale_lu_matches_direct_newton() {
    let steps = 15;
    for model in [FlowModel::Compressible, FlowModel::Incompressible] {
        let direct = run(model, LinearSolverMode::Direct, steps);
        let gmres = run(model, LinearSolverMode::GmresStaleLu, steps);
        let modified = run(model, LinearSolverMode::ModifiedNewton, steps);
        let (dv, dp) = rel_diff(&direct.state, &gmres.state);
        let (mv, mp) = rel_diff(&direct.state, &modified.state);
        println!(
            "{model:?}: direct {} it / {} LU; gmres {} it / {} LU / {} GMRES it; \
             modified {} it / {} LU; gmres - direct: v {dv:.2e}, p {dp:.2e}; \
             modified - direct: v {mv:.2e}, p {mp:.2e}",
            direct.iterations,
            direct.factorizations,
            gmres.iterations,
            gmres.factorizations,
            gmres.gmres_iterations,
            modified.iterations,
            modified.factorizations
        );
        // Newton rtol 1e-9 per step, accumulated over the steps.
        assert!(dv < 1e-7 && dp < 1e-7, "gmres vs direct: {dv:e} {dp:e}");
        // GMRES did the linear solves (not a fallback to factoring every iteration).
        assert!(gmres.gmres_iterations > 0);
        assert!(
            gmres.factorizations < direct.factorizations / 2,
            "{} factorizations with GMRES, {} direct",
            gmres.factorizations,
            direct.factorizations
        );
    }
}

/// Single-precision factors (GMRES and modified Newton): the residual is evaluated in
/// double precision, so the steps converge to the same solution to the Newton
/// tolerance, with about as many iterations as with double-precision factors.
#[test]
fn single_precision_factors_give_the_same_steps() {
    let steps = 15;
    for model in [FlowModel::Compressible, FlowModel::Incompressible] {
        let direct = run(model, LinearSolverMode::Direct, steps);
        for mode in [
            LinearSolverMode::GmresStaleLu,
            LinearSolverMode::ModifiedNewton,
        ] {
            let double = run(model, mode, steps);
            let single = run_with(model, mode, FactorPrecision::Single, 0, steps);
            let what = format!("{model:?} {mode:?} f32 factors");
            assert_same_steps(&what, &direct, &single, "f64 factors", &double, steps);
        }
    }
}

/// `got` ends at the same state as the full-Newton run `direct` (below 1e-7
/// relative in velocity and pressure) with at most `steps / 3` more Newton plus
/// GMRES iterations than `base`.
fn assert_same_steps(
    what: &str,
    direct: &Run,
    got: &Run,
    base_name: &str,
    base: &Run,
    steps: usize,
) {
    let (dv, dp) = rel_diff(&direct.state, &got.state);
    println!(
        "{what}: {} it / {} LU / {} GMRES it, {base_name} {} it / {} LU / {} GMRES it; \
         - direct: v {dv:.2e}, p {dp:.2e}",
        got.iterations,
        got.factorizations,
        got.gmres_iterations,
        base.iterations,
        base.factorizations,
        base.gmres_iterations
    );
    assert!(dv < 1e-7 && dp < 1e-7, "{what} vs direct: {dv:e} {dp:e}");
    let work = |r: &Run| r.iterations + r.gmres_iterations;
    assert!(
        work(got) <= work(base) + steps / 3,
        "{what}: {} iterations, {base_name} {}",
        work(got),
        work(base)
    );
}

/// Envelope factors (reverse Cuthill–McKee, no pivoting) in both precisions: the
/// same steps as full Newton to the Newton tolerance, in both air models and both
/// modes that reuse factors, and no breakdown (no fall back to the general LU).
#[test]
fn envelope_factors_give_the_same_steps() {
    let steps = 15;
    for model in [FlowModel::Compressible, FlowModel::Incompressible] {
        let direct = run(model, LinearSolverMode::Direct, steps);
        for mode in [
            LinearSolverMode::GmresStaleLu,
            LinearSolverMode::ModifiedNewton,
        ] {
            let general = run_with(model, mode, FactorPrecision::Single, 0, steps);
            for precision in [FactorPrecision::Single, FactorPrecision::Double] {
                let env = run_factored(model, mode, precision, Factorization::Envelope, 0, steps);
                let what = format!("{model:?} {mode:?} {precision:?} envelope factors");
                assert_same_steps(&what, &direct, &env, "general f32", &general, steps);
            }
        }
    }
}

/// GMRES started from the least-squares guess on the last step increments: the same
/// steps, fewer GMRES iterations.
#[test]
fn gmres_guess_from_past_increments_gives_the_same_steps_in_fewer_iterations() {
    let steps = 15;
    for model in [FlowModel::Compressible, FlowModel::Incompressible] {
        let direct = run(model, LinearSolverMode::Direct, steps);
        let plain = run(model, LinearSolverMode::GmresStaleLu, steps);
        let guess = run_with(
            model,
            LinearSolverMode::GmresStaleLu,
            FactorPrecision::Double,
            2,
            steps,
        );
        let (dv, dp) = rel_diff(&direct.state, &guess.state);
        println!(
            "{model:?}: GMRES iterations {} with the guess, {} without; guess - direct: \
             v {dv:.2e}, p {dp:.2e}",
            guess.gmres_iterations, plain.gmres_iterations
        );
        assert!(dv < 1e-7 && dp < 1e-7, "guess vs direct: {dv:e} {dp:e}");
        assert!(guess.gmres_iterations < plain.gmres_iterations);
    }
}

#[test]
fn linear_solver_names_parse_and_bad_ones_are_named() {
    assert_eq!(
        LinearSolverMode::parse("gmres_stale_lu").unwrap(),
        LinearSolverMode::GmresStaleLu
    );
    assert_eq!(
        LinearSolverMode::parse("modified_newton").unwrap(),
        LinearSolverMode::ModifiedNewton
    );
    assert_eq!(
        LinearSolverMode::parse("direct").unwrap(),
        LinearSolverMode::Direct
    );
    let e = LinearSolverMode::parse("cg").unwrap_err().to_string();
    assert!(
        e.contains("linear_solver") && e.contains("gmres_stale_lu"),
        "{e}"
    );
    let bad = FlowOptions {
        gmres_rtol: 1.5,
        ..Default::default()
    };
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("gmres_rtol"));
}
