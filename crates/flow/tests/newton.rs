//! The Newton iteration's predictor changes the work, not the converged step.

mod common;
use common::*;
use voxrs_fem::CellKind;
use voxrs_flow::solver::{FlowOptions, FlowSolver, Predictor};
use voxrs_flow::state::FlowModel;

fn run(model: FlowModel, predictor: Predictor) -> (Vec<f64>, usize) {
    let mesh = channel(16, 6, 0.02, 0.004, CellKind::Quad4, 0.2);
    let opts = FlowOptions {
        model,
        predictor,
        dt: 1e-4,
        rho_inf: 0.5,
        reuse_factorization: true,
        ..Default::default()
    };
    let bcs = pressure_driven(10.0);
    let mut s = FlowSolver::new(mesh, opts, bcs).unwrap();
    let mut its = 0;
    for _ in 0..20 {
        its += s.step().unwrap().iterations;
    }
    (s.state().to_vec(), its)
}

#[test]
fn both_predictors_converge_to_the_same_steps() {
    for model in [FlowModel::Compressible, FlowModel::Incompressible] {
        let (a, ia) = run(model, Predictor::ConstantState);
        let (b, ib) = run(model, Predictor::ConstantRate);
        let scale = |f: usize| {
            a.iter()
                .skip(f)
                .step_by(3)
                .fold(0.0f64, |m, v| m.max(v.abs()))
        };
        let diff = |f: usize| {
            a.iter()
                .zip(&b)
                .skip(f)
                .step_by(3)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        };
        let (dv, dp) = (diff(0).max(diff(1)) / scale(0), diff(2) / scale(2));
        println!(
            "{model:?}: iterations {ia} (constant state) vs {ib} (constant rate); \
             max difference velocity {dv:.2e}, pressure {dp:.2e} (relative)"
        );
        assert!(dv < 1e-7 && dp < 1e-7, "{dv} {dp}");
    }
}

/// A channel started from rest by a large pressure difference (jet-like velocities),
/// full Newton; returns the solver.
fn jet_solver(max_iterations: usize, max_step_cuts: usize, dt: f64) -> FlowSolver {
    let mesh = channel(16, 6, 0.02, 0.004, CellKind::Quad4, 0.2);
    let opts = FlowOptions {
        model: FlowModel::Compressible,
        dt,
        linear_solver: voxrs_flow::solver::LinearSolverMode::Direct,
        max_iterations,
        max_step_cuts,
        ..Default::default()
    };
    FlowSolver::new(mesh, opts, pressure_driven(2000.0)).unwrap()
}

fn max_rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// A step whose Newton iteration fails at `dt` is taken as sub-steps, and gives the
/// state of the same sub-steps taken one by one.
#[test]
fn a_failed_step_is_cut_into_sub_steps_that_equal_explicit_half_steps() {
    let dt = 1e-4;
    // How many iterations a full step from rest needs.
    let mut probe = jet_solver(20, 0, dt);
    let full = probe.step().unwrap().iterations;
    // Allow one fewer: the full step must fail and be cut.
    let mut cut = jet_solver(full - 1, 4, dt);
    let rep = cut.step().unwrap();
    println!(
        "full step from rest: {full} iterations; with at most {}: {} sub-steps, {} iterations",
        full - 1,
        rep.substeps,
        rep.iterations
    );
    assert!(rep.substeps >= 2, "the step should have been cut");
    assert!((cut.time() - dt).abs() < 1e-18 && cut.steps() == 1);
    // The same sub-steps one by one (uniform halving: substeps is a power of two and
    // each sub-step of dt/substeps converged).
    assert!(rep.substeps.is_power_of_two());
    let mut explicit = jet_solver(20, 0, dt / rep.substeps as f64);
    for _ in 0..rep.substeps {
        explicit.step().unwrap();
    }
    let d = max_rel_diff(explicit.state(), cut.state());
    println!(
        "cut step vs {} explicit sub-steps: max difference {d:.2e} (relative)",
        rep.substeps
    );
    assert!(d < 1e-7, "{d}");
    // The run goes on at the full step afterwards.
    let next = cut.step().unwrap();
    assert!(next.iterations >= 1);
}

/// A step that fails even at the smallest sub-step is an error naming the cut, and
/// leaves the state at the start of the step.
#[test]
fn a_step_failing_at_every_cut_leaves_the_state_at_its_start() {
    let mut s = jet_solver(20, 2, 1e-4);
    s.step().unwrap();
    let before = s.state().to_vec();
    let t = s.time();
    let mut opts = *s.options();
    opts.max_iterations = 1;
    opts.rtol = 0.0;
    opts.atol = 0.0;
    opts.xtol = 0.0;
    let mut strict = FlowSolver::new(s.mesh().clone(), opts, pressure_driven(2000.0)).unwrap();
    strict.set_state(&before).unwrap();
    strict.set_time(t);
    let err = strict.step().unwrap_err().to_string();
    println!("{err}");
    assert!(err.contains("sub-steps down to dt/4"), "{err}");
    assert_eq!(strict.state(), before.as_slice());
    assert_eq!(strict.time(), t);
    assert_eq!(strict.steps(), 0);
}
