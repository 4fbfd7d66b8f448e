//! Manufactured unsteady solution of the compressible model (nonlinear density,
//! convection, viscosity, all stabilization terms): observed spatial and temporal
//! convergence rates, fitted by least squares.

mod common;
use common::mms::{self, K_SLOW, T_END};
use common::*;
use voxrs_fem::CellKind;
use voxrs_flow::solver::FlowSolver;

/// The manufactured solution on an `n` x `n` (distorted) quad mesh of the unit square.
fn solve(
    n: usize,
    steps: usize,
    distortion: f64,
    stabilization_dt: f64,
    k: f64,
    rho_inf: f64,
    consistent_start: bool,
) -> FlowSolver {
    let mesh = channel(n, n, 1.0, 1.0, CellKind::Quad4, distortion);
    mms::solve(mesh, steps, stabilization_dt, k, rho_inf, consistent_start)
}

/// L2 norm of (u_h - u) over `fields`, degree-4 rule.
fn l2_error(s: &FlowSolver, other: Option<&FlowSolver>, fields: &[usize]) -> f64 {
    mms::l2_error(s, other, fields, 4)
}

/// L2 norm of the pressure difference to `other` with the mean difference removed:
/// the pressure of an enclosed incompressible flow (velocity given on the whole
/// boundary) is defined only up to a constant. With K = 1e15 Pa that constant is held
/// by the `(1/K) dp/dt` term alone, i.e. by round-off, and wanders between runs
/// (measured: the plain L2 differences were 2.5e-3, 2.5e-3, 4.9e-4, fitted rate 1.2,
/// while the mean-free ones fall by 4.0 per halving).
fn pressure_l2_modulo_mean(s: &FlowSolver, other: &FlowSolver) -> f64 {
    let d = mms::point_differences(s, Some(other), 2, 4);
    let area: f64 = d.iter().map(|(_, w)| w).sum();
    let mean = d.iter().map(|(v, w)| v * w).sum::<f64>() / area;
    d.iter()
        .map(|(v, w)| (v - mean).powi(2) * w)
        .sum::<f64>()
        .sqrt()
}

#[test]
fn manufactured_solution_converges_at_second_order_in_space() {
    let mut hs = vec![];
    let (mut ev, mut ep) = (vec![], vec![]);
    for n in [8usize, 16, 32] {
        let s = solve(n, 32, 0.2, 0.0, K_SLOW, 0.5, true);
        let (v, p) = (l2_error(&s, None, &[0, 1]), l2_error(&s, None, &[2]));
        println!("n = {n}: velocity L2 error {v:.3e}, pressure L2 error {p:.3e}");
        hs.push(1.0 / n as f64);
        ev.push(v);
        ep.push(p);
    }
    let (rv, rp) = (fitted_rate(&hs, &ev), fitted_rate(&hs, &ep));
    println!("fitted spatial rates: velocity {rv:.3}, pressure {rp:.3}");
    assert!((rv - 2.0).abs() < 0.2, "velocity rate {rv}");
    assert!(rp > 1.4, "pressure rate {rp}");
}

/// Temporal self-convergence on an 8 x 8 distorted mesh against dt = T/1024, with
/// tau_M on a fixed time scale (with tau ~ dt/2 the spatial operator itself changes
/// with dt and a self-convergence study mixes in its spatial error). Returns the
/// fitted velocity and pressure rates over dt = T/steps (the pressure modulo its mean
/// for the incompressible model, see [`pressure_l2_modulo_mean`]).
fn temporal_rates(k: f64, rho_inf: f64, consistent_start: bool, steps: &[usize]) -> (f64, f64) {
    let n = 8;
    let tau_dt = T_END / 32.0;
    let reference = solve(n, 1024, 0.2, tau_dt, k, rho_inf, consistent_start);
    let mut dts = vec![];
    let (mut ev, mut ep) = (vec![], vec![]);
    for &steps in steps {
        let s = solve(n, steps, 0.2, tau_dt, k, rho_inf, consistent_start);
        let v = l2_error(&s, Some(&reference), &[0, 1]);
        let p_plain = l2_error(&s, Some(&reference), &[2]);
        let p_free = pressure_l2_modulo_mean(&s, &reference);
        println!(
            "K = {k:e}, rho_inf = {rho_inf}, consistent start {consistent_start}: dt = T/{steps}: \
             L2 difference to dt = T/1024: velocity {v:.3e}, pressure {p_plain:.3e}, \
             pressure modulo its mean {p_free:.3e}"
        );
        let p = if k >= 1e12 { p_free } else { p_plain };
        dts.push(T_END / steps as f64);
        ev.push(v);
        ep.push(p);
    }
    let (rv, rp) = (fitted_rate(&dts, &ev), fitted_rate(&dts, &ep));
    println!("fitted temporal rates: velocity {rv:.3}, pressure {rp:.3}");
    (rv, rp)
}

/// Compressible model (K = 100 Pa, c = 10 m/s), rho_inf = 1 (midpoint rule).
#[test]
fn manufactured_solution_converges_at_second_order_in_time() {
    let (rv, _) = temporal_rates(K_SLOW, 1.0, true, &[32, 64, 128]);
    assert!((rv - 2.0).abs() < 0.15, "temporal rate {rv}");
}

/// Compressible, rho_inf = 0.5: second order only with a consistent initial rate
/// (the backward-Euler start step); with the continuous solution's rate as initial
/// data the error of that rate enters the state at first order.
#[test]
fn manufactured_solution_second_order_in_time_with_dissipation() {
    let (rv, rp) = temporal_rates(K_SLOW, 0.5, true, &[32, 64, 128]);
    assert!((rv - 2.0).abs() < 0.15, "velocity temporal rate {rv}");
    assert!((rp - 2.0).abs() < 0.15, "pressure temporal rate {rp}");
}

/// Incompressible (K = 1e15 Pa), rho_inf = 0.5 and 0: velocity and pressure (modulo
/// its undetermined mean) second order.
#[test]
fn manufactured_solution_incompressible_second_order_in_time_with_dissipation() {
    for rho_inf in [0.5, 0.0] {
        let (rv, rp) = temporal_rates(1e15, rho_inf, true, &[32, 64, 128]);
        assert!(
            (rv - 2.0).abs() < 0.15,
            "rho_inf {rho_inf}: velocity temporal rate {rv}"
        );
        assert!(
            (rp - 2.0).abs() < 0.15,
            "rho_inf {rho_inf}: pressure temporal rate {rp}"
        );
    }
}

/// The cause, measured: the same runs without the consistent start.
#[test]
#[ignore = "diagnostic (about 20 s): prints the first-order rates without the consistent start"]
fn manufactured_temporal_rate_without_consistent_start() {
    temporal_rates(K_SLOW, 0.5, false, &[16, 32, 64, 128]);
    temporal_rates(1e15, 0.5, false, &[32, 64, 128]);
}
