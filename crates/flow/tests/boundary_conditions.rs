//! Strong conditions that change in time: a zero-velocity node set that closes and
//! reopens a channel (glottal closure) on the same pattern, walls that follow the
//! mesh, and replacing a pressure condition between steps.

mod common;
use common::*;
use voxrs_fem::CellKind;
use voxrs_flow::bc::BoundaryCondition;
use voxrs_flow::outputs;
use voxrs_flow::solver::{FlowOptions, FlowSolver};
use voxrs_flow::state::FlowModel;

#[test]
fn closing_a_node_set_stops_the_flow_and_reopening_restores_it() {
    let mesh = channel(20, 6, 4e-3, 1e-3, CellKind::Quad4, 0.0);
    let opts = FlowOptions {
        model: FlowModel::Incompressible,
        dt: 1e-4,
        rho_inf: 0.5,
        ..Default::default()
    };
    let bcs = vec![
        BoundaryCondition::pressure("left", 0.01),
        BoundaryCondition::pressure("right", 0.0),
        BoundaryCondition::no_slip("bottom"),
        BoundaryCondition::no_slip("top"),
    ];
    let mut s = FlowSolver::new(mesh.clone(), opts, bcs).unwrap();
    for _ in 0..100 {
        s.step().unwrap();
    }
    let q_open = outputs::flow_rate_tag(&s, "right").unwrap();
    // Close three columns of nodes around x = 2 mm (the "glottis": a region of nodes,
    // as the paper's gap criterion gives; a single column does not stop a Q1 flow,
    // whose continuity holds only weakly across the two cells beside it).
    let closed: Vec<usize> = mesh
        .nodes()
        .iter()
        .enumerate()
        .filter(|(_, x)| (x[0] - 2e-3).abs() < 0.2e-3 + 1e-9)
        .map(|(i, _)| i)
        .collect();
    assert_eq!(closed.len(), 21);
    // Two columns already close a channel (one column of cut cells between them).
    let two: Vec<usize> = mesh
        .nodes()
        .iter()
        .enumerate()
        .filter(|(_, x)| (x[0] - 2.1e-3).abs() < 0.1e-3 + 1e-9)
        .map(|(i, _)| i)
        .collect();
    assert_eq!(two.len(), 14);
    s.set_zero_velocity_nodes(&two).unwrap();
    for _ in 0..50 {
        s.step().unwrap();
    }
    let q_two = outputs::flow_rate_tag(&s, "right").unwrap();
    println!("two closed columns: flow rate {q_two:.4e} m^2/s");
    assert!(q_two.abs() < 1e-12 * q_open, "leak {q_two:e}");
    s.set_zero_velocity_nodes(&closed).unwrap();
    for _ in 0..100 {
        s.step().unwrap();
    }
    let q_closed = outputs::flow_rate_tag(&s, "right").unwrap();
    for &n in &closed {
        assert_eq!(s.state()[3 * n], 0.0);
        assert_eq!(s.state()[3 * n + 1], 0.0);
    }
    s.set_zero_velocity_nodes(&[]).unwrap();
    for _ in 0..100 {
        s.step().unwrap();
    }
    let q_reopened = outputs::flow_rate_tag(&s, "right").unwrap();
    println!("flow rate open {q_open:.4e}, closed {q_closed:.4e}, reopened {q_reopened:.4e} m^2/s");
    // The cells with all nodes closed are cut out of the fluid, so nothing crosses
    // (measured -1.1e-27 m^2/s against 8.8e-6 open; before, the PSPG flux
    // (tau/rho) grad p of linear elements leaked 9.4%, 1.1% with PSPG scaled by 0.1).
    // After reopening the flow returns (10 ms of 67 ms viscous time: within 2%).
    assert!(q_closed.abs() < 1e-12 * q_open, "leak {q_closed:e}");
    assert!((q_reopened - q_open).abs() < 0.02 * q_open);
    assert!(s.set_zero_velocity_nodes(&[10_000]).is_err());
}

#[test]
fn walls_that_follow_a_translating_mesh_carry_the_fluid_along() {
    let mesh = channel(8, 4, 2e-3, 1e-3, CellKind::Tri3, 0.2);
    let opts = FlowOptions {
        model: FlowModel::Compressible,
        dt: 1e-4,
        ..Default::default()
    };
    let tags = ["left", "right", "bottom", "top"];
    let bcs = tags
        .iter()
        .map(|t| BoundaryCondition::MovingWall { tag: t.to_string() })
        .collect();
    let mut s = FlowSolver::new(mesh.clone(), opts, bcs).unwrap();
    let w = [0.3, -0.2];
    let n = mesh.n_nodes();
    let mut y = vec![0.0; 3 * n];
    for i in 0..n {
        y[3 * i] = w[0];
        y[3 * i + 1] = w[1];
    }
    s.set_state(&y).unwrap();
    for k in 1..=10 {
        let t = k as f64 * opts.dt;
        let next: Vec<[f64; 2]> = mesh
            .nodes()
            .iter()
            .map(|p| [p[0] + w[0] * t, p[1] + w[1] * t])
            .collect();
        s.set_next_coordinates(&next).unwrap();
        s.step().unwrap();
    }
    for c in s.state().chunks(3) {
        assert!((c[0] - w[0]).abs() < 1e-12 && (c[1] - w[1]).abs() < 1e-12 && c[2].abs() < 1e-9);
    }
    let mv = s.mesh_velocity()[3];
    assert!((mv[0] - w[0]).abs() < 1e-9 && (mv[1] - w[1]).abs() < 1e-9);
}

#[test]
fn a_pressure_condition_can_be_replaced_but_not_by_another_kind() {
    let mesh = channel(4, 2, 4e-3, 1e-3, CellKind::Quad4, 0.0);
    let bcs = vec![
        BoundaryCondition::pressure("left", 1.0),
        BoundaryCondition::no_slip("top"),
    ];
    let mut s = FlowSolver::new(mesh, FlowOptions::default(), bcs).unwrap();
    s.set_condition(0, BoundaryCondition::pressure("left", 2.0))
        .unwrap();
    let err = s
        .set_condition(0, BoundaryCondition::no_slip("left"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("same kind"), "{err}");
    assert!(s
        .set_condition(5, BoundaryCondition::pressure("left", 2.0))
        .is_err());
    let bad = FlowSolver::new(
        channel(4, 2, 1.0, 1.0, CellKind::Quad4, 0.0),
        FlowOptions::default(),
        vec![BoundaryCondition::slip("left", 2)],
    );
    assert!(bad.err().unwrap().to_string().contains("component 2"));
}
