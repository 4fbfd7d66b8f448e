//! Manufactured unsteady solution of the compressible model (nonlinear density,
//! convection, viscosity, all stabilization terms): observed spatial and temporal
//! convergence rates, fitted by least squares.

mod common;
use common::*;
use std::f64::consts::PI;
use std::sync::Arc;
use voxrs_fem::{CellKind, CellValues};
use voxrs_flow::air::Air;
use voxrs_flow::bc::BoundaryCondition;
use voxrs_flow::solver::{FlowOptions, FlowSolver, SourceFn};
use voxrs_flow::state::FlowModel;

const MU: f64 = 0.01;
const RHO: f64 = 1.0;
const K_SLOW: f64 = 100.0;
const T_END: f64 = 0.25;

fn g(t: f64) -> f64 {
    (2.0 * t).cos()
}
fn dg(t: f64) -> f64 {
    -2.0 * (2.0 * t).sin()
}
fn h(t: f64) -> f64 {
    (2.0 * t).cos()
}
fn dh(t: f64) -> f64 {
    -2.0 * (2.0 * t).sin()
}

/// Exact (v_x, v_y, p) and their time derivatives.
fn exact(x: [f64; 2], t: f64) -> ([f64; 3], [f64; 3]) {
    let (sa, ca, sb, cb) = (
        (PI * x[0]).sin(),
        (PI * x[0]).cos(),
        (PI * x[1]).sin(),
        (PI * x[1]).cos(),
    );
    let v = [sa * cb * g(t), -ca * sb * g(t), sa * sb * h(t)];
    let vt = [sa * cb * dg(t), -ca * sb * dg(t), sa * sb * dh(t)];
    (v, vt)
}

fn source(k: f64) -> SourceFn {
    Arc::new(move |x: [f64; 2], t: f64| {
        let (sa, ca, sb, cb) = (
            (PI * x[0]).sin(),
            (PI * x[0]).cos(),
            (PI * x[1]).sin(),
            (PI * x[1]).cos(),
        );
        let (v, vt) = exact(x, t);
        let conv = [PI * g(t) * g(t) * sa * ca, PI * g(t) * g(t) * sb * cb];
        let gp = [PI * ca * sb * h(t), PI * sa * cb * h(t)];
        let rho = RHO * (1.0 + v[2] / k);
        let f0 = rho * (vt[0] + conv[0]) + gp[0] + 2.0 * PI * PI * MU * v[0];
        let f1 = rho * (vt[1] + conv[1]) + gp[1] + 2.0 * PI * PI * MU * v[1];
        let s = (vt[2] + v[0] * gp[0] + v[1] * gp[1]) / k;
        [f0, f1, s]
    })
}

/// Runs to T_END; returns the solver.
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
    let air = Air {
        density_kg_m3: RHO,
        viscosity_pa_s: MU,
        sound_speed_m_s: (k / RHO).sqrt(),
        ..Air::default()
    };
    let opts = FlowOptions {
        model: FlowModel::Compressible,
        air,
        dt: T_END / steps as f64,
        rho_inf,
        rtol: 1e-11,
        stabilization_dt,
        consistent_start,
        ..Default::default()
    };
    let bcs = ["left", "right", "bottom", "top"]
        .iter()
        .map(|t| {
            BoundaryCondition::velocity(t, |x, t| {
                let (v, _) = exact(x, t);
                [v[0], v[1]]
            })
        })
        .collect();
    let mut s = FlowSolver::new(mesh.clone(), opts, bcs).unwrap();
    s.set_source(Some(source(k)));
    let nn = mesh.n_nodes();
    let (mut y, mut yd) = (vec![0.0; 3 * nn], vec![0.0; 3 * nn]);
    for (k, x) in mesh.nodes().iter().enumerate() {
        let (v, vt) = exact(*x, 0.0);
        y[3 * k..3 * k + 3].copy_from_slice(&v);
        yd[3 * k..3 * k + 3].copy_from_slice(&vt);
    }
    s.set_state_and_rate(&y, &yd).unwrap();
    for _ in 0..steps {
        s.step().unwrap();
    }
    s
}

/// `(u_h - u, JxW)` at every quadrature point for field `f` (0, 1: velocity, 2:
/// pressure), with `u` either the exact solution or another discrete solution on the
/// same mesh.
fn point_differences(s: &FlowSolver, other: Option<&FlowSolver>, f: usize) -> Vec<(f64, f64)> {
    let mesh = s.mesh();
    let mut cv = CellValues::new(4);
    let mut out = Vec::new();
    let mut buf = Vec::new();
    for c in 0..mesh.n_cells() {
        let nodes = mesh.cell(c);
        buf.clear();
        buf.extend(nodes.iter().map(|&i| mesh.node(i)));
        cv.reinit(mesh.cell_kind(c), &buf).unwrap();
        for q in 0..cv.n_points() {
            let nb = cv.basis(q);
            let (mut uh, mut ur) = (0.0, 0.0);
            for (a, &nd) in nodes.iter().enumerate() {
                uh += nb[a] * s.state()[3 * nd + f];
                if let Some(o) = other {
                    ur += nb[a] * o.state()[3 * nd + f];
                }
            }
            if other.is_none() {
                ur = exact(cv.point(q), s.time()).0[f];
            }
            out.push((uh - ur, cv.jxw(q)));
        }
    }
    out
}

/// L2 norm of (u_h - u) over `fields` (see [`point_differences`]).
fn l2_error(s: &FlowSolver, other: Option<&FlowSolver>, fields: &[usize]) -> f64 {
    fields
        .iter()
        .flat_map(|&f| point_differences(s, other, f))
        .map(|(d, w)| d * d * w)
        .sum::<f64>()
        .sqrt()
}

/// L2 norm of the pressure difference to `other` with the mean difference removed:
/// the pressure of an enclosed incompressible flow (velocity given on the whole
/// boundary) is defined only up to a constant. With K = 1e15 Pa that constant is held
/// by the `(1/K) dp/dt` term alone, i.e. by round-off, and wanders between runs
/// (measured: the plain L2 differences were 2.5e-3, 2.5e-3, 4.9e-4, fitted rate 1.2,
/// while the mean-free ones fall by 4.0 per halving).
fn pressure_l2_modulo_mean(s: &FlowSolver, other: &FlowSolver) -> f64 {
    let d = point_differences(s, Some(other), 2);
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
