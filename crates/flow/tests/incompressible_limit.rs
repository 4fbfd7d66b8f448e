//! The compressible model tends to the incompressible one as the sound speed grows:
//! a piston-driven duct (100 Hz), difference of the mid-duct pressure falling like 1/c^2.

mod common;
use common::*;
use std::sync::Arc;
use voxrs_fem::CellKind;
use voxrs_flow::air::Air;
use voxrs_flow::bc::BoundaryCondition;
use voxrs_flow::outputs::PointProbe;
use voxrs_flow::solver::{FlowOptions, FlowSolver};
use voxrs_flow::state::FlowModel;

fn run(model: FlowModel, c: f64) -> Vec<[f64; 3]> {
    let (u0, f) = (1e-3, 100.0);
    let mesh = channel(50, 2, 0.2, 0.01, CellKind::Quad4, 0.0);
    let air = Air {
        sound_speed_m_s: c,
        ..Air::default()
    };
    let opts = FlowOptions {
        model,
        air,
        dt: 1e-4,
        rho_inf: 0.0,
        ..Default::default()
    };
    let bcs = vec![
        BoundaryCondition::VelocityComponent {
            tag: "left".into(),
            component: 0,
            value: Arc::new(move |_, t| u0 * (2.0 * std::f64::consts::PI * f * t).sin()),
        },
        BoundaryCondition::pressure("right", 0.0),
        BoundaryCondition::slip("bottom", 1),
        BoundaryCondition::slip("top", 1),
    ];
    let mut s = FlowSolver::new(mesh, opts, bcs).unwrap();
    let mut probe = PointProbe::new([0.1, 0.005]);
    (0..50)
        .map(|_| {
            s.step().unwrap();
            probe.sample(&s).unwrap()
        })
        .collect()
}

#[test]
fn compressible_model_tends_to_the_incompressible_one_as_c_grows() {
    let inc = run(FlowModel::Incompressible, 353.0);
    let pmax = inc.iter().map(|v| v[2].abs()).fold(0.0, f64::max);
    let mut cs = vec![];
    let mut errs = vec![];
    for c in [7060.0, 14120.0, 28240.0, 56480.0] {
        let com = run(FlowModel::Compressible, c);
        // After the start-up acoustic transient (annihilated by rho_inf = 0: its modes
        // have omega dt >> 1) the difference is the compressibility, O((omega L / c)^2).
        let e = inc[10..]
            .iter()
            .zip(&com[10..])
            .map(|(a, b)| (a[2] - b[2]).abs())
            .fold(0.0, f64::max)
            / pmax;
        println!("c = {c} m/s: max |p_c - p_i| / max |p_i| = {e:.3e}");
        cs.push(c);
        errs.push(e);
    }
    let rate = fitted_rate(&cs, &errs);
    println!("fitted exponent of the difference in c: {rate:.3}");
    assert!(rate < -1.7 && rate > -2.3, "{rate}");
    assert!(errs[3] < 1e-5);
}
