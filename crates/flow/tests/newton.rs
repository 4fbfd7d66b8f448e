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
