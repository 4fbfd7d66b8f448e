//! The Jacobian factored on two subdomains (`split_factorization`, the default on
//! large meshes with two threads) gives the steps of one factorization: to round-off
//! with full Newton in double precision, to the Newton tolerance with GMRES and
//! single-precision stale factors.

mod common;
use common::*;
use voxrs_fem::{CellKind, FactorPrecision};
use voxrs_flow::solver::{FlowOptions, FlowSolver, LinearSolverMode};
use voxrs_flow::state::FlowModel;

fn run(mode: LinearSolverMode, precision: FactorPrecision, split: bool) -> (Vec<f64>, bool) {
    // 140 x 50 distorted quads: 21 573 unknowns, above the split threshold.
    let mesh = channel(140, 50, 0.1, 0.02, CellKind::Quad4, 0.2);
    let opts = FlowOptions {
        model: FlowModel::Compressible,
        dt: 1e-4,
        linear_solver: mode,
        factor_precision: precision,
        gmres_guess_steps: 2,
        split_factorization: split,
        ..Default::default()
    };
    let bcs = pressure_driven(10.0);
    let mut s = FlowSolver::new(mesh, opts, bcs).unwrap();
    for _ in 0..3 {
        s.step().unwrap();
    }
    (s.state().to_vec(), s.factorization_is_split())
}

fn max_velocity_difference(a: &[f64], b: &[f64]) -> (f64, f64) {
    let (mut d, mut scale) = (0.0f64, 0.0f64);
    for (i, (u, v)) in a.iter().zip(b).enumerate() {
        if i % 3 != 2 {
            d = d.max((u - v).abs());
            scale = scale.max(v.abs());
        }
    }
    (d, scale)
}

#[test]
fn split_factorization_gives_the_steps_of_one_factorization() {
    let two_threads = rayon::current_num_threads() > 1;
    let (whole, was_split) = run(LinearSolverMode::Direct, FactorPrecision::Double, false);
    assert!(!was_split);
    let (split, is_split) = run(LinearSolverMode::Direct, FactorPrecision::Double, true);
    assert_eq!(is_split, two_threads);
    let (d, scale) = max_velocity_difference(&split, &whole);
    assert!(scale > 1e-3, "the flow has started ({scale:e} m/s)");
    assert!(
        d < 1e-12 * scale,
        "direct: split vs whole {d:e} of {scale:e}"
    );

    let (split_gmres, _) = run(
        LinearSolverMode::GmresStaleLu,
        FactorPrecision::Single,
        true,
    );
    let (d, scale) = max_velocity_difference(&split_gmres, &whole);
    assert!(
        d < 1e-7 * scale,
        "GMRES single split vs direct whole {d:e} of {scale:e}"
    );
}
