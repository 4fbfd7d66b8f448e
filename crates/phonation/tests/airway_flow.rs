//! The flow solver on the phonation airway (a coarse [i:] air mesh): the glottal jet
//! started from rest by the lung pressure. Modified Newton with stale factors once
//! diverged here (step 22, residual growing after a stale correction); a step whose
//! residual grows is now restarted as full Newton, and the run matches full Newton.
//! That divergence happened under the former defaults (undamped midpoint rule and the
//! rate-extrapolated stabilization velocity), which this regression test keeps; at the
//! current defaults the guard is not needed on this run, and the modes agree too.

use std::sync::Arc;
use voxrs_flow::bc::BoundaryCondition;
use voxrs_flow::solver::{FlowOptions, FlowSolver, LinearSolverMode, StabilizationVelocity};
use voxrs_flow::state::FlowModel;
use voxrs_phonation::case::Case;
use voxrs_phonation::model::PhonationModel;

fn run(
    mesh: Arc<voxrs_fem::Mesh>,
    mode: LinearSolverMode,
    steps: usize,
    former_defaults: bool,
) -> (Vec<f64>, usize) {
    let mut opts = FlowOptions {
        model: FlowModel::Incompressible,
        dt: 1e-4,
        linear_solver: mode,
        ..Default::default()
    };
    if former_defaults {
        opts.rho_inf = 1.0;
        opts.stabilization_velocity = StabilizationVelocity::Extrapolated;
    }
    let bcs = vec![
        BoundaryCondition::pressure("inlet", 270.0),
        BoundaryCondition::pressure("outlet", 0.0),
        BoundaryCondition::no_slip("walls"),
        BoundaryCondition::no_slip("fold_interface"),
    ];
    let mut s = FlowSolver::new(mesh, opts, bcs).unwrap();
    let mut restarts = 0;
    for k in 0..steps {
        let r = s
            .step()
            .unwrap_or_else(|e| panic!("{mode:?}: step {k} failed: {e}"));
        restarts += r.restarted_as_full_newton as usize;
    }
    (s.state().to_vec(), restarts)
}

#[test]
fn glottal_jet_from_rest_converges_with_modified_newton() {
    let path = format!("{}/../../cases/vowel_i.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("air_cells = 11000", "air_cells = 2500");
    let case = Case::parse(
        &text,
        &path,
        &format!("{}/../../cases", env!("CARGO_MANIFEST_DIR")),
    )
    .unwrap();
    let model = PhonationModel::build(&case).unwrap();
    let mesh = Arc::new(model.air.mesh.clone());
    let steps = 26;
    for former_defaults in [true, false] {
        let (direct, _) = run(
            mesh.clone(),
            LinearSolverMode::Direct,
            steps,
            former_defaults,
        );
        let (modified, restarts) = run(
            mesh.clone(),
            LinearSolverMode::ModifiedNewton,
            steps,
            former_defaults,
        );
        compare(&direct, &modified, restarts, steps, former_defaults);
    }
}

fn compare(direct: &[f64], modified: &[f64], restarts: usize, steps: usize, former: bool) {
    let vmax = direct
        .iter()
        .enumerate()
        .filter(|(i, _)| i % 3 != 2)
        .fold(0.0f64, |m, (_, v)| m.max(v.abs()));
    let dv = direct
        .iter()
        .zip(modified)
        .enumerate()
        .filter(|(i, _)| i % 3 != 2)
        .fold(0.0f64, |m, (_, (a, b))| m.max((a - b).abs()));
    println!(
        "{} defaults: {steps} steps, jet {vmax:.2} m/s; modified Newton restarted {restarts} \
         steps as full Newton; max velocity difference to full Newton {:.2e} of the jet",
        if former { "former" } else { "current" },
        dv / vmax
    );
    assert!(vmax > 5.0, "the jet should have formed: {vmax}");
    assert!(dv < 1e-6 * vmax, "modified vs full Newton: {:e}", dv / vmax);
    if former {
        assert!(
            restarts > 0,
            "the growth guard was expected to act in this run"
        );
    }
}
