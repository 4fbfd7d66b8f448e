//! The flow solver on the phonation airway (a coarse [i:] air mesh): the glottal jet
//! started from rest by the lung pressure. Modified Newton with stale factors once
//! diverged here (step 22, residual growing after a stale correction); a step whose
//! residual grows is now restarted as full Newton, and the run matches full Newton.

use std::sync::Arc;
use voxrs_flow::bc::BoundaryCondition;
use voxrs_flow::solver::{FlowOptions, FlowSolver, LinearSolverMode};
use voxrs_flow::state::FlowModel;
use voxrs_phonation::case::Case;
use voxrs_phonation::model::PhonationModel;

fn run(mesh: Arc<voxrs_fem::Mesh>, mode: LinearSolverMode, steps: usize) -> (Vec<f64>, usize) {
    let opts = FlowOptions {
        model: FlowModel::Incompressible,
        dt: 1e-4,
        linear_solver: mode,
        ..Default::default()
    };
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
    let (direct, _) = run(mesh.clone(), LinearSolverMode::Direct, steps);
    let (modified, restarts) = run(mesh, LinearSolverMode::ModifiedNewton, steps);
    let vmax = direct
        .iter()
        .enumerate()
        .filter(|(i, _)| i % 3 != 2)
        .fold(0.0f64, |m, (_, v)| m.max(v.abs()));
    let dv = direct
        .iter()
        .zip(&modified)
        .enumerate()
        .filter(|(i, _)| i % 3 != 2)
        .fold(0.0f64, |m, (_, (a, b))| m.max((a - b).abs()));
    println!(
        "{steps} steps, jet {vmax:.2} m/s; modified Newton restarted {restarts} steps as full \
         Newton; max velocity difference to full Newton {:.2e} of the jet",
        dv / vmax
    );
    assert!(vmax > 5.0, "the jet should have formed: {vmax}");
    assert!(dv < 1e-6 * vmax, "modified vs full Newton: {:e}", dv / vmax);
    assert!(
        restarts > 0,
        "the growth guard was expected to act in this run"
    );
}
