//! Free-stream preservation on a mesh moved by a large smooth motion (the discrete
//! geometric conservation law of the convective ALE form).

mod common;
use common::*;
use std::f64::consts::PI;
use voxrs_fem::CellKind;
use voxrs_flow::bc::BoundaryCondition;
use voxrs_flow::solver::{FlowOptions, FlowSolver};
use voxrs_flow::state::FlowModel;

fn run(model: FlowModel, kind: CellKind) -> f64 {
    let (l, h) = (0.02, 0.01);
    let mesh = channel(16, 8, l, h, kind, 0.2);
    let u = [3.0, -1.0];
    let opts = FlowOptions {
        model,
        dt: 1e-4,
        rho_inf: 0.5,
        ..Default::default()
    };
    let mut bcs: Vec<BoundaryCondition> = ["left", "bottom", "top"]
        .iter()
        .map(|t| BoundaryCondition::velocity(t, move |_, _| u))
        .collect();
    bcs.push(BoundaryCondition::pressure("right", 0.0));
    let mut s = FlowSolver::new(mesh.clone(), opts, bcs).unwrap();
    let n = mesh.n_nodes();
    let mut y = vec![0.0; 3 * n];
    for i in 0..n {
        y[3 * i] = u[0];
        y[3 * i + 1] = u[1];
    }
    s.set_state(&y).unwrap();
    let x0 = mesh.nodes().to_vec();
    let mut worst: f64 = 0.0;
    for k in 1..=40 {
        // Interior nodes swirl by up to ~30% of the cell size... and more: a smooth
        // displacement field of amplitude 1.5 mm (0.6 cells) that vanishes on the boundary.
        let t = k as f64 * opts.dt;
        let a = 1.5e-3 * (2.0 * PI * 500.0 * t).sin();
        let next: Vec<[f64; 2]> = x0
            .iter()
            .map(|p| {
                let b = (PI * p[0] / l).sin() * (PI * p[1] / h).sin();
                [p[0] + a * b, p[1] + 0.5 * a * b * (PI * p[0] / l).cos()]
            })
            .collect();
        s.set_next_coordinates(&next).unwrap();
        s.step().unwrap();
        for c in s.state().chunks(3) {
            worst = worst
                .max((c[0] - u[0]).abs())
                .max((c[1] - u[1]).abs())
                .max(c[2].abs());
        }
    }
    worst
}

#[test]
fn uniform_flow_stays_uniform_on_a_moving_mesh() {
    for model in [FlowModel::Compressible, FlowModel::Incompressible] {
        for kind in [CellKind::Quad4, CellKind::Tri3] {
            let e = run(model, kind);
            println!("{model:?} {kind:?}: max deviation from uniform flow {e:.3e}");
            assert!(e < 1e-10, "{e}");
        }
    }
}
