//! Acoustics of the compressible model in ducts: resonances of a closed-open duct
//! at two time steps against the time scheme's dispersion, numerical damping, the
//! speed of a Gaussian pulse; the incompressible model carries no wave.

mod common;
use common::*;
use std::sync::Arc;
use voxrs_fem::CellKind;
use voxrs_flow::bc::BoundaryCondition;
use voxrs_flow::outputs::PointProbe;
use voxrs_flow::solver::{FlowOptions, FlowSolver};
use voxrs_flow::state::FlowModel;
use voxrs_flow::time::GeneralizedAlpha;

const C: f64 = 353.0;
const RHO: f64 = 1.205;

/// Duct [0, l] x [0, hgt]: closed (v_x = 0) at x = 0, open (p = 0) at x = l, slip walls.
fn duct(nx: usize, l: f64, dt: f64, rho_inf: f64, model: FlowModel) -> FlowSolver {
    let mesh = channel(nx, 2, l, 0.01, CellKind::Quad4, 0.0);
    let opts = FlowOptions {
        model,
        dt,
        rho_inf,
        reuse_factorization: true,
        ..Default::default()
    };
    let bcs = vec![
        BoundaryCondition::slip("left", 0),
        BoundaryCondition::pressure("right", 0.0),
        BoundaryCondition::slip("bottom", 1),
        BoundaryCondition::slip("top", 1),
    ];
    FlowSolver::new(mesh, opts, bcs).unwrap()
}

/// Gaussian pressure pulse p = A exp(-((x - x0)/s)^2) at rest, with the consistent
/// initial acceleration dv/dt = -grad p / rho.
fn gaussian_pulse(s: &mut FlowSolver, x0: f64, width: f64, amp: f64) {
    let nodes = s.mesh().nodes().to_vec();
    let mut y = vec![0.0; 3 * nodes.len()];
    let mut yd = vec![0.0; 3 * nodes.len()];
    for (i, x) in nodes.iter().enumerate() {
        let e = ((x[0] - x0) / width).powi(2);
        let p = amp * (-e).exp();
        y[3 * i + 2] = p;
        yd[3 * i] = 2.0 * (x[0] - x0) / (width * width) * p / RHO;
    }
    s.set_state_and_rate(&y, &yd).unwrap();
}

/// Pressure at the closed end after `n_steps`.
fn ring(dt: f64, n_steps: usize, rho_inf: f64) -> Vec<f64> {
    let l = 0.2;
    let mut s = duct(200, l, dt, rho_inf, FlowModel::Compressible);
    gaussian_pulse(&mut s, 0.05, 0.01, 1.0);
    let mut probe = PointProbe::new([0.0, 0.005]);
    let mut sig = Vec::with_capacity(n_steps);
    for _ in 0..n_steps {
        s.step().unwrap();
        sig.push(probe.sample(&s).unwrap()[2]);
    }
    sig
}

fn quarter_wave(n: usize) -> f64 {
    (2 * n - 1) as f64 * C / (4.0 * 0.2)
}

/// Decay per cycle of mode `f` between the two halves of the record.
fn damping_per_cycle(sig: &[f64], dt: f64, f: f64) -> f64 {
    let h = sig.len() / 2;
    let a1 = windowed_amplitude(&sig[..h], dt, f);
    let a2 = windowed_amplitude(&sig[h..2 * h], dt, f);
    (a2 / a1).powf(1.0 / (f * h as f64 * dt))
}

#[test]
fn closed_open_duct_rings_at_quarter_wave_frequencies_and_matches_the_dispersion() {
    let ga = GeneralizedAlpha::new(1.0).unwrap();
    // dt = 1e-5 s, 40 ms of record.
    let dt_fine = 1e-5;
    let fine = ring(dt_fine, 4000, 1.0);
    let mut f_fine = [0.0; 3];
    for n in 1..=3 {
        let f0 = quarter_wave(n);
        let f = peak_frequency(&fine, dt_fine, 0.8 * f0, 1.2 * f0);
        f_fine[n - 1] = f;
        println!(
            "dt=1e-5: mode {n}: {f:.2} Hz, exact {f0:.2} Hz, error {:+.3}%",
            100.0 * (f / f0 - 1.0)
        );
        assert!((f / f0 - 1.0).abs() < 5e-3);
    }
    // dt = 1e-4 s (the paper's step), 100 ms of record.
    let dt = 1e-4;
    let coarse = ring(dt, 1000, 1.0);
    for n in 1..=3 {
        let f0 = quarter_wave(n);
        let f = peak_frequency(&coarse, dt, 0.7 * f0, 1.1 * f0);
        // Prediction: the scheme's phase error applied to the semi-discrete mode,
        // whose frequency the fine step measures (its own phase error removed).
        let fs = f_fine[n - 1]
            / ga.mode_response(2.0 * std::f64::consts::PI * f_fine[n - 1], dt_fine)
                .frequency_ratio;
        let pred = fs
            * ga.mode_response(2.0 * std::f64::consts::PI * fs, dt)
                .frequency_ratio;
        println!(
            "dt=1e-4: mode {n}: {f:.2} Hz, error {:+.3}% vs exact; predicted {pred:.2} Hz ({:+.3}%), measured - predicted {:+.3}%",
            100.0 * (f / f0 - 1.0),
            100.0 * (pred / f0 - 1.0),
            100.0 * (f / pred - 1.0)
        );
        assert!(
            (f / pred - 1.0).abs() < 5e-3,
            "mode {n}: {f} vs predicted {pred}"
        );
    }
    let d_fine = damping_per_cycle(&fine, dt_fine, f_fine[2]);
    let f3c = peak_frequency(&coarse, dt, 0.7 * quarter_wave(3), 1.1 * quarter_wave(3));
    let d_coarse = damping_per_cycle(&coarse, dt, f3c);
    println!("amplitude ratio per cycle near 2 kHz: dt=1e-5: {d_fine:.5}, dt=1e-4: {d_coarse:.5}");
    assert!(d_fine > 0.99 && d_fine <= 1.0001);
    assert!(d_coarse > 0.99 && d_coarse <= 1.0001);
    for rho_inf in [1.0, 0.8, 0.5] {
        let g = GeneralizedAlpha::new(rho_inf).unwrap();
        let w = 2.0 * std::f64::consts::PI * 2000.0;
        println!(
            "scheme alone at 2 kHz, rho_inf={rho_inf}: amplitude per cycle dt=1e-5: {:.6}, dt=1e-4: {:.6}; frequency ratio dt=1e-4: {:.4}",
            g.mode_response(w, 1e-5).amplitude_per_cycle,
            g.mode_response(w, 1e-4).amplitude_per_cycle,
            g.mode_response(w, 1e-4).frequency_ratio
        );
    }
}

#[test]
fn gaussian_pulse_travels_at_the_speed_of_sound() {
    // A pulse of width s = 3 cm on 2 mm cells. Its peak moves at the group velocity
    // of the midpoint rule, c / (1 + (omega dt / 2)^2), averaged over the pulse's
    // spectrum: a lag of about (c dt)^2 / (2 s^2): 0.69% at dt = 1e-5 s (measured
    // -0.61%), 0.17% at dt = 5e-6 s, the step used here.
    let dt = 5e-6;
    let mut s = duct(600, 1.2, dt, 1.0, FlowModel::Compressible);
    gaussian_pulse(&mut s, 0.2, 0.03, 1.0);
    // Position of the right-going peak along y = 0 by a parabola through the largest node.
    let peak = |s: &FlowSolver| {
        let x = s.coordinates();
        let y = s.state();
        let mut best = (0usize, f64::NEG_INFINITY);
        for (i, xi) in x.iter().enumerate() {
            // Search near the expected position (the reflected left-going half has the
            // same height).
            let near = (xi[0] - (0.2 + C * s.time())).abs() < 0.1;
            if xi[1] == 0.0 && near && y[3 * i + 2] > best.1 {
                best = (i, y[3 * i + 2]);
            }
        }
        let i = best.0;
        let (pm, p0, pp) = (y[3 * (i - 1) + 2], y[3 * i + 2], y[3 * (i + 1) + 2]);
        let h = x[i + 1][0] - x[i][0];
        x[i][0] + 0.5 * h * (pm - pp) / (pm - 2.0 * p0 + pp)
    };
    for _ in 0..80 {
        s.step().unwrap();
    }
    let (t1, x1) = (s.time(), peak(&s));
    for _ in 0..320 {
        s.step().unwrap();
    }
    let (t2, x2) = (s.time(), peak(&s));
    let speed = (x2 - x1) / (t2 - t1);
    println!(
        "pulse speed {speed:.3} m/s (c = {C}), error {:+.3}%",
        100.0 * (speed / C - 1.0)
    );
    assert!((speed / C - 1.0).abs() < 5e-3);
}

/// A piston (v_x = U sin(2 pi f t) at x = 0) drives the duct: the compressible air
/// carries a wave front at c; the incompressible air moves as one body at once.
#[test]
fn incompressible_model_carries_no_wave() {
    let (u0, f, l) = (1e-3, 2000.0, 0.2);
    let run = |model: FlowModel, c: f64| {
        let mesh = channel(200, 2, l, 0.01, CellKind::Quad4, 0.0);
        let air = voxrs_flow::air::Air {
            sound_speed_m_s: c,
            ..Default::default()
        };
        let opts = FlowOptions {
            model,
            air,
            dt: 1e-5,
            rho_inf: 0.5,
            reuse_factorization: true,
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
        let mut out = vec![];
        for _ in 0..20 {
            s.step().unwrap();
            out.push((s.time(), probe.sample(&s).unwrap()));
        }
        out
    };
    let inc = run(FlowModel::Incompressible, C);
    let com = run(FlowModel::Compressible, C);
    // Incompressible: the mid-duct velocity is the piston velocity at the same instant.
    for (t, v) in &inc {
        let u = u0 * (2.0 * std::f64::consts::PI * f * t).sin();
        assert!((v[0] - u).abs() < 1e-6 * u0, "t={t}: {} vs {u}", v[0]);
    }
    // Compressible: nothing arrives at x = 0.1 m before t = 0.1/c = 0.28 ms.
    let vmax: f64 = com.iter().map(|(_, v)| v[0].abs()).fold(0.0, f64::max);
    println!("compressible mid-duct |v| before the front: {vmax:.3e} m/s (piston {u0:.1e})");
    assert!(vmax < 1e-3 * u0);
}
