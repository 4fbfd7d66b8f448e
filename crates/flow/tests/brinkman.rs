//! The Brinkman drag (`FlowSolver::set_cell_drag`): a porous channel has the exact
//! Brinkman–Poiseuille flux `q = (G/alpha) (h - (2/k) tanh(k h / 2))`,
//! `k = sqrt(alpha / mu)`, for the pressure gradient `G`; with no drag, the
//! Poiseuille flux `G h^3 / (12 mu)`.

use std::sync::Arc;
use voxrs_fem::mesh::structured_rectangle;
use voxrs_fem::CellKind;
use voxrs_flow::air::Air;
use voxrs_flow::bc::BoundaryCondition;
use voxrs_flow::outputs::flow_rate_tag;
use voxrs_flow::solver::{FlowOptions, FlowSolver};
use voxrs_flow::state::FlowModel;

fn flux(alpha: f64) -> (f64, f64) {
    // Re = 0.4: the developed-flow answer holds from the inlet on.
    let (l, h, dp, mu) = (0.005, 0.002, 0.0025, 1e-3);
    let mesh = Arc::new(structured_rectangle(20, 16, [0.0, 0.0], [l, h], CellKind::Quad4).unwrap());
    let opts = FlowOptions {
        model: FlowModel::Incompressible,
        air: Air {
            density_kg_m3: 1000.0,
            viscosity_pa_s: mu,
            ..Air::paper_36c()
        },
        dt: 1.0,
        rho_inf: 0.0,
        ..Default::default()
    };
    let bcs = vec![
        BoundaryCondition::pressure("left", dp),
        BoundaryCondition::pressure("right", 0.0),
        BoundaryCondition::no_slip("top"),
        BoundaryCondition::no_slip("bottom"),
    ];
    let mut s = FlowSolver::new(mesh.clone(), opts, bcs).unwrap();
    s.set_cell_drag(&vec![alpha; mesh.n_cells()]).unwrap();
    for _ in 0..60 {
        s.step().unwrap();
    }
    let q = flow_rate_tag(&s, "right").unwrap();
    let g = dp / l;
    let exact = if alpha > 0.0 {
        let k = (alpha / mu).sqrt();
        g / alpha * (h - 2.0 / k * (0.5 * k * h).tanh())
    } else {
        g * h * h * h / (12.0 * mu)
    };
    (q, exact)
}

#[test]
fn porous_channel_flux_matches_brinkman_poiseuille() {
    // The plain channel carries the discretization's own error (about 2% on this
    // 20 x 16 mesh: PSPG on bilinear cells); the drag is judged by the flux relative
    // to it, which cancels that part.
    let (q0, e0) = flux(0.0);
    println!("alpha = 0: q = {q0:.5e}, exact {e0:.5e}");
    assert!((q0 / e0 - 1.0).abs() < 0.03);
    // Boundary layers 1/k = 1 mm and 0.58 mm: resolved by the 0.125 mm cells.
    for alpha in [1e3, 3e3] {
        let (q, exact) = flux(alpha);
        println!(
            "alpha = {alpha:e}: q = {q:.5e}, exact {exact:.5e}, q/q0 = {:.4} (exact {:.4})",
            q / q0,
            exact / e0
        );
        assert!(
            ((q / q0) / (exact / e0) - 1.0).abs() < 0.01,
            "alpha {alpha}: {q} vs {exact}"
        );
    }
    // A nearly closed pore (k h = 63): the boundary layers (16 um) are far below the
    // cells, and the discrete flux is the plug flow G h / alpha (the exact one is 3%
    // below it, the layers' deficit).
    let (q, exact) = flux(1e6);
    let plug = 0.0025 / 0.005 * 0.002 / 1e6;
    println!("alpha = 1e6: q = {q:.5e}, plug flow {plug:.5e}, exact {exact:.5e}");
    assert!((q / plug - 1.0).abs() < 0.01, "{q} vs {plug}");
}

#[test]
fn bad_drag_is_refused() {
    let mesh =
        Arc::new(structured_rectangle(2, 2, [0.0, 0.0], [1.0, 1.0], CellKind::Quad4).unwrap());
    let mut s = FlowSolver::new(mesh, FlowOptions::default(), vec![]).unwrap();
    assert!(s
        .set_cell_drag(&[1.0; 3])
        .unwrap_err()
        .to_string()
        .contains("one per cell"));
    assert!(s
        .set_cell_drag(&[-1.0; 4])
        .unwrap_err()
        .to_string()
        .contains(">= 0"));
    s.set_cell_drag(&[]).unwrap();
}
