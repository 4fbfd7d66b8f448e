//! Study of the time per step on the benchmark channel (220 x 50 quads), printing
//! what each step did. `cargo run --release -p voxrs-flow --example step_study --
//! [compressible|incompressible] [direct|modified_newton|gmres_stale_lu] [steps]`
//! Environment: `F32` (single-precision factors), `GUESS=k` (GMRES guess from the last
//! k increments), `REFAC=n` (refactor after a solve needing more than n GMRES
//! iterations), `GRTOL=r` (GMRES tolerance of each correction), `RATE` (constant-rate
//! predictor), `WHOLE` (one factorization instead of the two-subdomain split),
//! `QUIET` (summary line only).
use std::sync::Arc;
use voxrs_fem::mesh::structured_rectangle;
use voxrs_fem::{CellKind, FactorPrecision};
use voxrs_flow::bc::BoundaryCondition;
use voxrs_flow::solver::{FlowOptions, FlowSolver, LinearSolverMode};
use voxrs_flow::state::FlowModel;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let model = match args.get(1).map(String::as_str) {
        Some("incompressible") => FlowModel::Incompressible,
        _ => FlowModel::Compressible,
    };
    let mode = LinearSolverMode::parse(args.get(2).map(String::as_str).unwrap_or("gmres_stale_lu"))
        .unwrap();
    let steps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(25);
    let mesh =
        Arc::new(structured_rectangle(220, 50, [0.0, 0.0], [0.2, 0.02], CellKind::Quad4).unwrap());
    let opts = FlowOptions {
        model,
        dt: 1e-4,
        linear_solver: mode,
        factor_precision: if std::env::var("F32").is_ok() {
            FactorPrecision::Single
        } else {
            FactorPrecision::Double
        },
        gmres_guess_steps: std::env::var("GUESS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(0),
        predictor: if std::env::var("RATE").is_ok() {
            voxrs_flow::solver::Predictor::ConstantRate
        } else {
            voxrs_flow::solver::Predictor::ConstantState
        },
        gmres_refactor_iterations: std::env::var("REFAC")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(15),
        gmres_rtol: std::env::var("GRTOL")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(FlowOptions::default().gmres_rtol),
        split_factorization: std::env::var("WHOLE").is_err(),
        ..Default::default()
    };
    let bcs = vec![
        BoundaryCondition::pressure("left", 10.0),
        BoundaryCondition::pressure("right", 0.0),
        BoundaryCondition::no_slip("top"),
        BoundaryCondition::no_slip("bottom"),
    ];
    let mut s = FlowSolver::new(mesh, opts, bcs).unwrap();
    let mut tot = 0.0;
    let mut counts = [0usize; 3];
    for k in 0..steps {
        let r = s.step().unwrap();
        if std::env::var("QUIET").is_err() {
            println!(
            "step {k:3}: it {} gmres {:2} lu {} | asm {:6.1} fact {:6.1} solve {:6.1} total {:6.1} ms | r {:?}",
            r.iterations,
            r.gmres_iterations,
            r.factorizations,
            1e3 * r.assembly_s,
            1e3 * r.factorization_s,
            1e3 * r.solve_s,
            1e3 * r.total_s,
            r.residual_history.iter().map(|v| format!("{v:.1e}")).collect::<Vec<_>>()
        );
        }
        if k >= 5 {
            tot += r.total_s;
            counts[0] += r.iterations;
            counts[1] += r.gmres_iterations;
            counts[2] += r.factorizations;
        }
    }
    println!(
        "{model:?} {mode:?} F32={} REFAC={:?} GUESS={:?}: mean over steps 5..: {:.1} ms; \
         per step: Newton {:.2}, GMRES {:.2}, LU {:.3}",
        std::env::var("F32").is_ok(),
        std::env::var("REFAC").ok(),
        std::env::var("GUESS").ok(),
        1e3 * tot / (steps - 5) as f64,
        counts[0] as f64 / (steps - 5) as f64,
        counts[1] as f64 / (steps - 5) as f64,
        counts[2] as f64 / (steps - 5) as f64,
    );
}
