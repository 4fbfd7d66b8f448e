//! Plane Poiseuille flow driven by a pressure drop between natural (pressure) ends.

mod common;
use common::*;
use voxrs_fem::CellKind;
use voxrs_flow::outputs;
use voxrs_flow::solver::{FlowOptions, FlowSolver};
use voxrs_flow::state::FlowModel;

const L: f64 = 4e-3;
const H: f64 = 1e-3;
const DP: f64 = 0.01;

/// Largest nodal error of the velocity relative to u_max, and |p error| / dp.
fn run(
    nx: usize,
    ny: usize,
    kind: CellKind,
    distortion: f64,
    model: FlowModel,
) -> (f64, f64, FlowSolver) {
    run_with(nx, ny, kind, distortion, model, 1.0)
}

fn run_with(
    nx: usize,
    ny: usize,
    kind: CellKind,
    distortion: f64,
    model: FlowModel,
    stab: f64,
) -> (f64, f64, FlowSolver) {
    let mesh = channel(nx, ny, L, H, kind, distortion);
    let opts = FlowOptions {
        model,
        dt: 1.0,
        rho_inf: 0.0,
        supg_pspg: stab,
        lsic: stab,
        ..Default::default()
    };
    poiseuille_run(mesh, opts, (L, H, DP))
}

#[test]
fn incompressible_poiseuille_on_distorted_meshes_converges_at_second_order() {
    for kind in [CellKind::Quad4, CellKind::Tri3] {
        let mut hs = vec![];
        let mut es = vec![];
        let (ev, ep, _) = run(16, 8, kind, 0.0, FlowModel::Incompressible);
        println!("{kind:?} structured n=8: velocity error {ev:.3e}, pressure error {ep:.3e}");
        for n in [4usize, 8, 16] {
            let (ev, ep, _) = run(2 * n, n, kind, 0.25, FlowModel::Incompressible);
            println!("{kind:?} distorted n={n}: velocity error {ev:.3e}, pressure error {ep:.3e}");
            hs.push(1.0 / n as f64);
            es.push(ev);
        }
        let rate = fitted_rate(&hs, &es);
        println!("{kind:?}: fitted rate {rate:.3}");
        assert!(rate > 1.8, "rate {rate}");
        assert!(es[2] < 0.05);
    }
}

/// At a small pressure drop the compressible model gives the incompressible discrete
/// solution within 1e-3 (relative to u_max and dp), on the same distorted mesh.
#[test]
fn compressible_poiseuille_at_small_pressure_drop_is_within_1e_3() {
    let (_, _, si) = run(8, 8, CellKind::Quad4, 0.25, FlowModel::Incompressible);
    let (ev, ep, sc) = run(8, 8, CellKind::Quad4, 0.25, FlowModel::Compressible);
    println!("compressible distorted: error to exact: velocity {ev:.3e}, pressure {ep:.3e}");
    let umax = DP / L * H * H / (8.0 * 1.81351e-5);
    let (mut dv, mut dp) = (0.0f64, 0.0f64);
    for (a, b) in si.state().chunks(3).zip(sc.state().chunks(3)) {
        dv = dv.max((a[0] - b[0]).abs()).max((a[1] - b[1]).abs());
        dp = dp.max((a[2] - b[2]).abs());
    }
    println!(
        "compressible vs incompressible: velocity {:.3e}, pressure {:.3e}",
        dv / umax,
        dp / DP
    );
    assert!(dv / umax < 1e-3 && dp / DP < 1e-3);
}

#[test]
fn wall_forces_balance_the_pressure_drop_and_match_the_traction_integral() {
    let (_, _, mut s) = run(8, 8, CellKind::Quad4, 0.25, FlowModel::Incompressible);
    let mut total = [0.0; 2];
    for tag in ["top", "bottom"] {
        let f = s.boundary_forces(tag).unwrap();
        for n in 0..f.len() / 2 {
            total[0] += f[2 * n];
            total[1] += f[2 * n + 1];
        }
    }
    // Global momentum balance of the discrete equations: the walls carry the
    // pressure drop, less the net convective momentum flux of the discrete solution
    // (relative size u_max rho u_max / (dp/H) ~ 4e-5 here).
    let expect = DP * H; // inlet minus outlet pressure force per unit depth
    println!("wall force {:.6e} N/m, expected {expect:.6e}", total[0]);
    assert!((total[0] - expect).abs() < 1e-4 * expect, "{total:?}");
    let direct_top = outputs::traction_integral(&s, "top").unwrap();
    let direct_bot = outputs::traction_integral(&s, "bottom").unwrap();
    let direct = direct_top[0] + direct_bot[0];
    println!("direct traction integral {direct:.6e}");
    // The direct integral uses the one-sided gradient of the wall cell: first order,
    // relative error h/H = 1/8 for the parabola; the consistent forces do not have it.
    assert!((direct - expect).abs() < 0.15 * expect);
    assert!((total[0] - expect).abs() < 0.01 * (direct - expect).abs());
    let q = outputs::flow_rate_tag(&s, "right").unwrap();
    let q_line = outputs::flow_rate_line(&s, [0.5 * L, 0.0], [0.5 * L, H], 64).unwrap();
    let q_exact = DP / L * H.powi(3) / (12.0 * 1.81351e-5);
    println!("flow rate outlet {q:.6e}, line {q_line:.6e}, exact {q_exact:.6e}");
    // Global mass balance of the discrete continuity equation (partition of unity):
    // what enters at the inlet leaves at the outlet, to round-off.
    let q_in = outputs::flow_rate_tag(&s, "left").unwrap();
    println!("inlet {q_in:.6e}");
    assert!((q + q_in).abs() < 1e-9 * q, "{q} {q_in}");
    // Locally the PSPG term of linear elements (no mu lap v in the strong residual)
    // shifts flux towards the pressure ends: mid-channel within 5% on 8 x 8 cells.
    assert!(
        (q_line - q_exact).abs() < 0.05 * q_exact,
        "normal (t_y, -t_x) = +x"
    );
}

/// What the stabilized Q1/P1 solution does reproduce (the exact field is not in the
/// space, and PSPG with the strong residual lacking `mu lap v` is not consistent for it):
/// the outlet flow rate against `G H^3 / (12 mu)` and the pressure drop (imposed weakly
/// at both ends) on distorted meshes; both converge, neither is round-off exact.
#[test]
fn incompressible_poiseuille_flow_rate_and_pressure_drop_converge() {
    let mu = FlowOptions::default().air.viscosity_pa_s;
    let q_exact = DP / L * H.powi(3) / (12.0 * mu);
    for kind in [CellKind::Quad4, CellKind::Tri3] {
        let (mut hs, mut eq, mut edp) = (vec![], vec![], vec![]);
        for n in [4usize, 8, 16] {
            let (_, _, s) = run(2 * n, n, kind, 0.25, FlowModel::Incompressible);
            let q = outputs::flow_rate_tag(&s, "right").unwrap();
            // Mean pressure over each end: the drop that drives the flow.
            let p_end = |tag: &str| {
                let nodes = s.mesh().tag_nodes(tag).unwrap();
                nodes.iter().map(|&i| s.state()[3 * i + 2]).sum::<f64>() / nodes.len() as f64
            };
            let dp = p_end("left") - p_end("right");
            let (e_q, e_dp) = ((q / q_exact - 1.0).abs(), (dp / DP - 1.0).abs());
            println!(
                "{kind:?} n={n}: outlet flow rate error {e_q:.3e}, pressure drop error {e_dp:.3e}"
            );
            hs.push(1.0 / n as f64);
            eq.push(e_q);
            edp.push(e_dp);
        }
        let rq = fitted_rate(&hs, &eq);
        let rdp = fitted_rate(&hs, &edp);
        println!("{kind:?}: fitted rates: flow rate {rq:.3}, pressure drop {rdp:.3}");
        assert!(rdp > 1.0, "pressure drop error rate {rdp}");
        assert!(rq > 1.7, "flow rate error rate {rq}");
        assert!(eq[2] < 0.025, "flow rate error {}", eq[2]);
        assert!(edp[2] < 0.03, "pressure drop error {}", edp[2]);
    }
}

/// Where the Poiseuille error comes from (structured 16 x 8 quads): the Galerkin part
/// alone (no SUPG/PSPG/LSIC) is nodally exact for the velocity (1D linear elements are
/// nodally exact for a constant load), to the Newton tolerance, though its
/// equal-order pressure is then unstable (checkerboard); with the stabilization
/// scaled by s the velocity error grows in proportion to s: it is all the
/// inconsistency of PSPG/SUPG without `mu lap v` in the strong residual.
#[test]
fn poiseuille_velocity_error_is_the_stabilization_inconsistency() {
    let (e0, p0, _) = run_with(16, 8, CellKind::Quad4, 0.0, FlowModel::Incompressible, 0.0);
    let (e3, p3, _) = run_with(16, 8, CellKind::Quad4, 0.0, FlowModel::Incompressible, 1e-3);
    let (e1, p1, _) = run_with(16, 8, CellKind::Quad4, 0.0, FlowModel::Incompressible, 1.0);
    println!(
        "stabilization scale 0: velocity {e0:.3e}, pressure {p0:.3e}; 1e-3: {e3:.3e}, {p3:.3e}; 1: {e1:.3e}, {p1:.3e}"
    );
    assert!(e0 < 1e-8, "Galerkin nodal velocity error {e0}");
    assert!(
        p0 > 0.1,
        "without stabilization the pressure should be unstable: {p0}"
    );
    let ratio = e1 / e3;
    assert!(
        ratio > 300.0 && ratio < 3000.0,
        "error not proportional to the scale: {ratio}"
    );
}
