//! The stagnation-temperature ideal-gas option (paper eqs. 8a, 8b): its sound speed,
//! the temperature of a uniform flow, and its effect on acoustic frequencies.

mod common;
use common::*;
use voxrs_fem::CellKind;
use voxrs_flow::air::Air;
use voxrs_flow::bc::BoundaryCondition;
use voxrs_flow::outputs::{density, temperature, PointProbe};
use voxrs_flow::solver::{FlowOptions, FlowSolver};
use voxrs_flow::state::{FlowModel, IdealGas, ThermalModel};

/// sqrt(kappa R T) of the paper's air at T0 = 309 K against the tabulated 353 m/s.
#[test]
fn ideal_gas_sound_speed_matches_the_paper_table() {
    let air = Air::paper_36c();
    let gas = IdealGas::of(&air);
    let c = gas.sound_speed(0.0);
    println!(
        "sqrt(kappa R T0) = {c:.3} m/s (T0 = {} K), table 353 m/s",
        air.stagnation_temperature_k
    );
    // 36 °C = 309.15 K; the table rounds to 353 m/s and T0 to 309 K.
    assert!((c - 353.0).abs() / 353.0 < 2.5e-3, "{c}");
    // T = T0 - v^2/(2 Cp): 30 m/s cools by 0.448 K.
    let dt = air.stagnation_temperature_k - gas.temperature(900.0);
    assert!((dt - 900.0 / (2.0 * 1004.0)).abs() < 1e-12, "{dt}");
    assert!(gas.temperature(1e7).is_nan());
    let bad = FlowOptions {
        model: FlowModel::Incompressible,
        thermal: ThermalModel::StagnationTemperature,
        ..Default::default()
    };
    let msg = bad.validate().unwrap_err().to_string();
    assert!(msg.contains("thermal"), "{msg}");
}

/// A uniform flow of 30 m/s stays uniform and carries T = T0 - v^2/(2 Cp).
#[test]
fn uniform_flow_keeps_the_stagnation_temperature_relation() {
    let mesh = channel(12, 6, 0.02, 0.01, CellKind::Quad4, 0.2);
    let u = [30.0, 0.0];
    let opts = FlowOptions {
        thermal: ThermalModel::StagnationTemperature,
        dt: 1e-5,
        ..Default::default()
    };
    let bcs = uniform_inflow(u);
    let mut s = FlowSolver::new(mesh.clone(), opts, bcs).unwrap();
    let n = mesh.n_nodes();
    let mut y = vec![0.0; 3 * n];
    for i in 0..n {
        y[3 * i] = u[0];
    }
    s.set_state(&y).unwrap();
    for _ in 0..10 {
        s.step().unwrap();
    }
    let air = Air::paper_36c();
    let t_expect = air.stagnation_temperature_k - 900.0 / (2.0 * air.cp_j_kg_k);
    let mut worst: f64 = 0.0;
    for (c, t) in s.state().chunks(3).zip(temperature(&s)) {
        worst = worst
            .max((c[0] - u[0]).abs())
            .max(c[1].abs())
            .max(c[2].abs())
            .max((t - t_expect).abs());
    }
    println!("T = {t_expect:.6} K, max deviation {worst:.3e}");
    assert!(worst < 1e-10, "{worst}");
    assert!(density(&s)
        .iter()
        .all(|&r| (r - air.density_kg_m3).abs() < 1e-12));
}

/// First resonance of a closed-open duct (L = 0.2 m) at rest.
fn first_mode(air: Air, thermal: ThermalModel) -> f64 {
    let (l, dt, steps) = (0.2, 2e-5, 1500);
    let mesh = channel(100, 1, l, 0.01, CellKind::Quad4, 0.0);
    let opts = FlowOptions {
        air,
        thermal,
        dt,
        reuse_factorization: true,
        ..Default::default()
    };
    let bcs = vec![
        BoundaryCondition::slip("left", 0),
        BoundaryCondition::pressure("right", 0.0),
        BoundaryCondition::slip("bottom", 1),
        BoundaryCondition::slip("top", 1),
    ];
    let mut s = FlowSolver::new(mesh.clone(), opts, bcs).unwrap();
    let mut y = vec![0.0; 3 * mesh.n_nodes()];
    for (i, x) in mesh.nodes().iter().enumerate() {
        y[3 * i + 2] = (-((x[0] - 0.05) / 0.02f64).powi(2)).exp();
    }
    s.set_state(&y).unwrap();
    let mut probe = PointProbe::new([0.0, 0.005]);
    let mut sig = Vec::with_capacity(steps);
    for _ in 0..steps {
        s.step().unwrap();
        sig.push(probe.sample(&s).unwrap()[2]);
    }
    let f0 = air.sound_speed_m_s / (4.0 * l);
    peak_frequency(&sig, dt, 0.8 * f0, 1.2 * f0)
}

/// The option replaces the tabulated c by sqrt(kappa R T0): at rest every frequency
/// scales by sqrt(kappa R T0) / c (here -0.18%), which the measured first mode shows.
#[test]
fn stagnation_temperature_option_shifts_frequencies_by_the_sound_speed_ratio() {
    let air = Air::paper_36c();
    let f_baro = first_mode(air, ThermalModel::Barotropic);
    let f_gas = first_mode(air, ThermalModel::StagnationTemperature);
    let predicted = IdealGas::of(&air).sound_speed(0.0) / air.sound_speed_m_s;
    let ratio = f_gas / f_baro;
    println!(
        "first mode: barotropic {f_baro:.3} Hz, ideal gas {f_gas:.3} Hz, ratio {ratio:.6}, predicted {predicted:.6}"
    );
    assert!((ratio - predicted).abs() < 2e-5, "{ratio} vs {predicted}");
    assert!(
        (1.0 - ratio) > 1e-3,
        "the option must change the frequency: {ratio}"
    );
}
