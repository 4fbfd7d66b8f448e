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

/// L2 norm of (u_h - u) for the velocity (fields 0, 1) or the pressure (field 2),
/// with `u` either the exact solution or another discrete solution on the same mesh.
fn l2_error(s: &FlowSolver, other: Option<&FlowSolver>, fields: &[usize]) -> f64 {
    let mesh = s.mesh();
    let mut cv = CellValues::new(4);
    let mut e2 = 0.0;
    let mut buf = Vec::new();
    for c in 0..mesh.n_cells() {
        let nodes = mesh.cell(c);
        buf.clear();
        buf.extend(nodes.iter().map(|&i| mesh.node(i)));
        cv.reinit(mesh.cell_kind(c), &buf).unwrap();
        for q in 0..cv.n_points() {
            let nb = cv.basis(q);
            for &f in fields {
                let mut uh = 0.0;
                let mut ur = 0.0;
                for (a, &nd) in nodes.iter().enumerate() {
                    uh += nb[a] * s.state()[3 * nd + f];
                    if let Some(o) = other {
                        ur += nb[a] * o.state()[3 * nd + f];
                    }
                }
                if other.is_none() {
                    ur = exact(cv.point(q), s.time()).0[f];
                }
                e2 += (uh - ur).powi(2) * cv.jxw(q);
            }
        }
    }
    e2.sqrt()
}

#[test]
fn manufactured_solution_converges_at_second_order_in_space() {
    let mut hs = vec![];
    let (mut ev, mut ep) = (vec![], vec![]);
    for n in [8usize, 16, 32] {
        let s = solve(n, 32, 0.2, 0.0, K_SLOW, 0.5);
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

/// Temporal self-convergence of the compressible model (K = 100 Pa, c = 10 m/s) with
/// rho_inf = 1, against dt = T/1024 on the same mesh.
///
/// Measured (velocity): local rates 1.91 and 2.01 between T/32, T/64, T/128 (fitted
/// below). Not met for rho_inf < 1: with rho_inf = 0.5 the fitted rate over
/// T/16..T/128 is 1.80, and the incompressible variant (K = 1e15 Pa) shows a first-order
/// tail at a tiny level for rho_inf = 0.8 and 0 (velocity differences 1e-5 .. 1e-6),
/// while rho_inf = 1 is second order there too; see docs/flow.md.
#[test]
fn manufactured_solution_converges_at_second_order_in_time() {
    // tau_M with a fixed time scale, so that every run integrates the same
    // semi-discrete system (with tau ~ dt/2 the spatial operator itself changes with
    // dt and a self-convergence study mixes in its spatial error).
    let n = 8;
    let tau_dt = T_END / 32.0;
    let reference = solve(n, 1024, 0.2, tau_dt, K_SLOW, 1.0);
    let mut dts = vec![];
    let (mut ev, mut ep) = (vec![], vec![]);
    for steps in [32usize, 64, 128] {
        let s = solve(n, steps, 0.2, tau_dt, K_SLOW, 1.0);
        let v = l2_error(&s, Some(&reference), &[0, 1]);
        let p = l2_error(&s, Some(&reference), &[2]);
        println!(
            "dt = T/{steps}: L2 difference to dt = T/1024: velocity {v:.3e}, pressure {p:.3e}"
        );
        dts.push(T_END / steps as f64);
        ev.push(v);
        ep.push(p);
    }
    let (rv, rp) = (fitted_rate(&dts, &ev), fitted_rate(&dts, &ep));
    println!("fitted temporal rates: velocity {rv:.3}, pressure {rp:.3}");
    assert!((rv - 2.0).abs() < 0.15, "temporal rate {rv}");
}
