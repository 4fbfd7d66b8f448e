//! Equal-order quadratic elements (P2/P2 on tri6, Q2/Q2 on quad9) in the flow solver.
//!
//! Plane Poiseuille flow (parabolic velocity, linear pressure) lies in the discrete
//! space of straight-sided quadratic cells, and with `- mu lap v` in the strong
//! residual every stabilization term vanishes for it: the discrete solution is the
//! exact one to round-off, on distorted meshes, with the pressure drop imposed weakly
//! at both ends. The manufactured solution of tests/manufactured.rs measures the
//! spatial rate of the velocity (3 expected).

mod common;
use common::mms;
use common::*;
use std::sync::Arc;
use voxrs_fem::{CellKind, Mesh};
use voxrs_flow::outputs;
use voxrs_flow::solver::{FlowOptions, FlowSolver};
use voxrs_flow::state::FlowModel;

const L: f64 = 4e-3;
const H: f64 = 1e-3;
const DP: f64 = 0.01;

/// The distorted linear channel of tests/poiseuille.rs, made quadratic.
fn quadratic_channel(nx: usize, ny: usize, kind: CellKind, distortion: f64) -> Arc<Mesh> {
    let lin = channel(nx, ny, L, H, kind, distortion);
    Arc::new(lin.to_quadratic().unwrap())
}

/// Poiseuille from rest, as tests/poiseuille.rs: 12 steps of dt = 1 s (about 15
/// viscous times H^2/nu each) with rho_inf = 0, pressure ends, no-slip walls.
/// `atol = 0`: the residual of this flow is of order dp H = 1e-5 N/m, so the default
/// absolute tolerance 1e-14 would accept an error of 1e-9 relative (measured: 1.6e-9
/// with it); the relative, increment and stagnation tests then end each step.
/// Returns (max nodal velocity error / u_max, max nodal pressure error / dp, solver).
fn poiseuille(mesh: Arc<Mesh>, model: FlowModel) -> (f64, f64, FlowSolver) {
    let opts = FlowOptions {
        model,
        dt: 1.0,
        rho_inf: 0.0,
        atol: 0.0,
        ..Default::default()
    };
    poiseuille_run(mesh, opts, (L, H, DP))
}

#[test]
fn incompressible_poiseuille_is_exact_on_distorted_quadratic_meshes() {
    let mu = FlowOptions::default().air.viscosity_pa_s;
    let g = DP / L;
    let q_exact = g * H.powi(3) / (12.0 * mu);
    for kind in [CellKind::Quad4, CellKind::Tri3] {
        for (nx, ny) in [(8, 4), (6, 5)] {
            let mesh = quadratic_channel(nx, ny, kind, 0.25);
            let (ev, ep, mut s) = poiseuille(mesh.clone(), FlowModel::Incompressible);
            let qk = kind.quadratic();
            println!(
                "{qk:?} {nx}x{ny} distorted: velocity error {ev:.3e}, pressure error {ep:.3e}"
            );
            assert!(ev < 1e-12 && ep < 1e-12, "{qk:?}: {ev:.3e} {ep:.3e}");
            // Flow rate: through the outlet tag, the inlet tag and a line (probes by
            // the inverse isoparametric map).
            let q_out = outputs::flow_rate_tag(&s, "right").unwrap();
            let q_in = outputs::flow_rate_tag(&s, "left").unwrap();
            let q_line = outputs::flow_rate_line(&s, [0.37 * L, 0.0], [0.37 * L, H], 7).unwrap();
            let eq = [q_out, -q_in, q_line]
                .iter()
                .map(|q| (q / q_exact - 1.0).abs())
                .fold(0.0, f64::max);
            println!("{qk:?}: flow rate relative error {eq:.3e} (outlet {q_out:.9e}, exact {q_exact:.9e})");
            assert!(eq < 1e-12, "flow rate error {eq:.3e}");
            // Wall forces: consistent nodal forces and the direct traction integral
            // both carry the pressure drop (exact gradients now).
            let expect = DP * H;
            let mut total = 0.0;
            let mut direct = 0.0;
            for tag in ["top", "bottom"] {
                let f = s.boundary_forces(tag).unwrap();
                total += f.iter().step_by(2).sum::<f64>();
                direct += outputs::traction_integral(&s, tag).unwrap()[0];
            }
            println!(
                "{qk:?}: wall force {:.3e}, traction integral {:.3e} (relative errors)",
                (total / expect - 1.0).abs(),
                (direct / expect - 1.0).abs()
            );
            assert!((total / expect - 1.0).abs() < 1e-12);
            assert!((direct / expect - 1.0).abs() < 1e-12);
            // Vorticity omega = -du/dy = -(g / 2 mu)(H - 2y), exact at every node.
            let w = outputs::vorticity(&s).unwrap();
            let wmax = g * H / (2.0 * mu);
            let ew = mesh
                .nodes()
                .iter()
                .zip(&w)
                .map(|(x, w)| (w + g / (2.0 * mu) * (H - 2.0 * x[1])).abs())
                .fold(0.0, f64::max);
            println!("{qk:?}: vorticity error {:.3e}", ew / wmax);
            assert!(ew / wmax < 1e-12);
            // A probe in the interior of a cell.
            let pt = [0.613 * L, 0.287 * H];
            let v = outputs::probe(&s, pt).unwrap();
            let u = g / (2.0 * mu) * pt[1] * (H - pt[1]);
            assert!(
                (v[0] - u).abs() < 1e-12 * u && (v[2] - DP * (1.0 - pt[0] / L)).abs() < 1e-12 * DP
            );
        }
    }
}

/// The compressible model at dp = 0.01 Pa: density varies by dp/K ~ 7e-8 along the
/// channel, so the flow is not exactly parabolic; within 1e-3 of the analytic
/// incompressible solution (relative to u_max and dp).
#[test]
fn compressible_poiseuille_on_quadratic_meshes_is_within_1e_3() {
    for kind in [CellKind::Quad4, CellKind::Tri3] {
        let mesh = quadratic_channel(8, 4, kind, 0.25);
        let (ev, ep, _) = poiseuille(mesh, FlowModel::Compressible);
        println!(
            "{:?} compressible: velocity error {ev:.3e}, pressure error {ep:.3e}",
            kind.quadratic()
        );
        assert!(ev < 1e-3 && ep < 1e-3, "{ev:.3e} {ep:.3e}");
    }
}

// ----- manufactured solution (tests/common/mms.rs, as tests/manufactured.rs) -----

fn solve_manufactured(n: usize, steps: usize, kind: CellKind) -> FlowSolver {
    let lin = channel(n, n, 1.0, 1.0, kind, 0.2);
    let mesh = Arc::new(lin.to_quadratic().unwrap());
    mms::solve(mesh, steps, 0.0, mms::K_SLOW, 0.5, true)
}

/// L2 norm of the error of `fields` (0, 1: velocity; 2: pressure) against the exact
/// solution, by a degree-6 rule.
fn l2_error(s: &FlowSolver, fields: &[usize]) -> f64 {
    mms::l2_error(s, None, fields, 6)
}

/// Fitted spatial rates (velocity, pressure) on distorted straight-sided quadratic
/// meshes of `ns` cells a side (the corner kind `kind` made quadratic), `steps` steps.
fn spatial_rates(kind: CellKind, ns: &[usize], steps: usize) -> (f64, f64) {
    let mut hs = vec![];
    let (mut ev, mut ep) = (vec![], vec![]);
    for &n in ns {
        let s = solve_manufactured(n, steps, kind);
        let (v, p) = (l2_error(&s, &[0, 1]), l2_error(&s, &[2]));
        println!(
            "{:?} n = {n}, {steps} steps: velocity L2 error {v:.3e}, pressure L2 error {p:.3e}",
            kind.quadratic()
        );
        hs.push(1.0 / n as f64);
        ev.push(v);
        ep.push(p);
    }
    let (rv, rp) = (fitted_rate(&hs, &ev), fitted_rate(&hs, &ep));
    println!(
        "{:?}: fitted spatial rates: velocity {rv:.3}, pressure {rp:.3}",
        kind.quadratic()
    );
    (rv, rp)
}

/// Spatial rates on distorted quad9 and tri6 meshes, n = 4, 6, 8 cells a side, 32
/// steps to T = 0.25 s as in tests/manufactured.rs (measured: velocity 3.27 / 3.32,
/// pressure 3.27 / 3.52 for quad9 / tri6; n = 4, 8, 12: velocity 3.11 / 3.27).
#[test]
fn manufactured_solution_converges_at_third_order_with_quadratic_elements() {
    for kind in [CellKind::Quad4, CellKind::Tri3] {
        let (rv, rp) = spatial_rates(kind, &[4, 6, 8], 32);
        assert!(rv > 2.6, "velocity rate {rv}");
        assert!(rp > 1.8, "pressure rate {rp}");
    }
}

/// The finer sequence n = 4, 8, 16 with 64 steps (measured: velocity 3.21 / 3.32,
/// pressure 3.31 / 3.54 for quad9 / tri6).
#[test]
#[ignore = "about 35 s: the finer sequence of the quadratic manufactured solution"]
fn manufactured_solution_quadratic_finer_sequence() {
    for kind in [CellKind::Quad4, CellKind::Tri3] {
        let (rv, rp) = spatial_rates(kind, &[4, 8, 16], 64);
        assert!(rv > 2.6, "velocity rate {rv}");
        assert!(rp > 1.8, "pressure rate {rp}");
    }
}

/// Moving quadratic meshes: the pseudo-elastic motion (quadratic elements) moves
/// every node rigidly for a rigid boundary motion, and uniform flow stays uniform
/// while the interior nodes (mid and centre nodes included, so cells curve) follow a
/// large smooth motion, as in tests/free_stream.rs.
#[test]
fn quadratic_meshes_move_and_preserve_uniform_flow() {
    use voxrs_flow::mesh_motion::{MeshMotion, MeshMotionOptions};
    let (l, h) = (0.02, 0.01);
    for kind in [CellKind::Quad4, CellKind::Tri3] {
        let mesh = Arc::new(channel(8, 4, l, h, kind, 0.2).to_quadratic().unwrap());
        let mut mm = MeshMotion::new(mesh.clone(), MeshMotionOptions::default(), None).unwrap();
        assert_eq!(mm.constrained_nodes(), mesh.exterior_nodes().as_slice());
        let shift = [1e-3, -0.5e-3];
        let pos = mm.positions(&vec![shift; mesh.n_nodes()]).unwrap();
        let rigid = pos
            .iter()
            .zip(mesh.nodes())
            .map(|(p, x)| (p[0] - x[0] - shift[0]).abs() + (p[1] - x[1] - shift[1]).abs())
            .fold(0.0, f64::max);
        assert!(rigid < 1e-15, "rigid motion error {rigid:.3e}");

        let worst = free_stream_deviation(mesh, FlowModel::Compressible, (l, h), 10);
        println!(
            "{:?}: max deviation from uniform flow {worst:.3e}",
            kind.quadratic()
        );
        assert!(worst < 1e-10, "{worst}");
    }
}
