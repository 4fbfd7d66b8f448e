//! Womersley flow between plates: an oscillating pressure drop drives a fully
//! developed oscillating profile; amplitude and phase of the centreline velocity
//! against the analytic solution (Womersley number 4).

mod common;
use common::*;
use nalgebra::Complex;
use std::f64::consts::PI;
use std::sync::Arc;
use voxrs_fem::CellKind;
use voxrs_flow::bc::BoundaryCondition;
use voxrs_flow::outputs::PointProbe;
use voxrs_flow::solver::{FlowOptions, FlowSolver};
use voxrs_flow::state::FlowModel;

const H: f64 = 2e-3;
const L: f64 = 2e-3;
const G: f64 = 10.0; // pressure-gradient amplitude [Pa/m]

/// Complex amplitude of u(y) for -dp/dx = G cos(omega t): u = Re(U(y) e^{i omega t}).
fn profile(y: f64, omega: f64, nu: f64, rho: f64) -> Complex<f64> {
    let i = Complex::new(0.0, 1.0);
    let lam = (i * omega / nu).sqrt();
    let eta = y - 0.5 * H;
    (Complex::new(G, 0.0) / (i * omega * rho))
        * (Complex::new(1.0, 0.0) - (lam * eta).cosh() / (lam * 0.5 * H).cosh())
}

#[test]
fn womersley_amplitude_and_phase_within_one_percent() {
    let air = voxrs_flow::air::Air::default();
    let (nu, rho) = (air.kinematic_viscosity(), air.density_kg_m3);
    let alpha = 4.0;
    let omega = alpha * alpha * nu / (0.25 * H * H);
    let period = 2.0 * PI / omega;
    let n_per = 200;
    let dt = period / n_per as f64;
    let mesh = channel(8, 16, L, H, CellKind::Quad4, 0.0);
    let opts = FlowOptions {
        model: FlowModel::Incompressible,
        dt,
        rho_inf: 0.5,
        ..Default::default()
    };
    let bcs = vec![
        BoundaryCondition::Pressure {
            tag: "left".into(),
            pressure: Arc::new(move |_, t| G * L * (omega * t).cos()),
        },
        BoundaryCondition::pressure("right", 0.0),
        BoundaryCondition::no_slip("bottom"),
        BoundaryCondition::no_slip("top"),
    ];
    let mut s = FlowSolver::new(mesh.clone(), opts, bcs).unwrap();
    // Start on the exact periodic solution (state and rate at t = 0).
    let n = mesh.n_nodes();
    let (mut y, mut yd) = (vec![0.0; 3 * n], vec![0.0; 3 * n]);
    for (k, x) in mesh.nodes().iter().enumerate() {
        let u = profile(x[1], omega, nu, rho);
        y[3 * k] = u.re;
        yd[3 * k] = (u * Complex::new(0.0, omega)).re;
        y[3 * k + 2] = G * (L - x[0]);
        yd[3 * k + 2] = 0.0;
    }
    s.set_state_and_rate(&y, &yd).unwrap();
    let mut probe = PointProbe::new([0.5 * L, 0.5 * H]);
    let (mut a, mut b) = (0.0, 0.0);
    for step in 1..=2 * n_per {
        s.step().unwrap();
        if step > n_per {
            let u = probe.sample(&s).unwrap()[0];
            let t = s.time();
            a += 2.0 / n_per as f64 * u * (omega * t).cos();
            b -= 2.0 / n_per as f64 * u * (omega * t).sin();
        }
    }
    let measured = Complex::new(a, b);
    let exact = profile(0.5 * H, omega, nu, rho);
    let amp_err = measured.norm() / exact.norm() - 1.0;
    let phase_err = measured.arg() - exact.arg();
    println!(
        "Womersley alpha = {alpha}: centreline amplitude {:.5e} (exact {:.5e}, error {:+.3}%), phase {:.4} rad (exact {:.4}, error {:+.3}% of it)",
        measured.norm(),
        exact.norm(),
        100.0 * amp_err,
        measured.arg(),
        exact.arg(),
        100.0 * phase_err / exact.arg().abs()
    );
    assert!(amp_err.abs() < 0.01);
    assert!(phase_err.abs() < 0.01 * exact.arg().abs());
}
