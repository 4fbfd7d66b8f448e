//! Equal-order quadratic elements (P2/P2 on tri6, Q2/Q2 on quad9) in the flow solver.
//!
//! Plane Poiseuille flow (parabolic velocity, linear pressure) lies in the discrete
//! space of straight-sided quadratic cells, and with `- mu lap v` in the strong
//! residual every stabilization term vanishes for it: the discrete solution is the
//! exact one to round-off, on distorted meshes, with the pressure drop imposed weakly
//! at both ends. The manufactured solution of tests/manufactured.rs measures the
//! spatial rate of the velocity (3 expected).

mod common;
use common::*;
use std::f64::consts::PI;
use std::sync::Arc;
use voxrs_fem::{CellKind, CellValues, Mesh};
use voxrs_flow::air::Air;
use voxrs_flow::bc::BoundaryCondition;
use voxrs_flow::outputs;
use voxrs_flow::solver::{FlowOptions, FlowSolver, SourceFn};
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
    let bcs = vec![
        BoundaryCondition::pressure("left", DP),
        BoundaryCondition::pressure("right", 0.0),
        BoundaryCondition::no_slip("bottom"),
        BoundaryCondition::no_slip("top"),
    ];
    let mut s = FlowSolver::new(mesh.clone(), opts, bcs).unwrap();
    for _ in 0..12 {
        s.step().unwrap();
    }
    let mu = opts.air.viscosity_pa_s;
    let g = DP / L;
    let umax = g * H * H / (8.0 * mu);
    let (mut ev, mut ep) = (0.0f64, 0.0f64);
    let y = s.state();
    for (i, x) in mesh.nodes().iter().enumerate() {
        let u = g / (2.0 * mu) * x[1] * (H - x[1]);
        ev = ev.max((y[3 * i] - u).abs()).max(y[3 * i + 1].abs());
        ep = ep.max((y[3 * i + 2] - DP * (1.0 - x[0] / L)).abs());
    }
    (ev / umax, ep / DP, s)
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

// ----- manufactured solution (the setup of tests/manufactured.rs) -----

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

/// Exact (v_x, v_y, p) and their time derivatives (g = h of tests/manufactured.rs).
fn exact(x: [f64; 2], t: f64) -> ([f64; 3], [f64; 3]) {
    let (sa, ca, sb, cb) = (
        (PI * x[0]).sin(),
        (PI * x[0]).cos(),
        (PI * x[1]).sin(),
        (PI * x[1]).cos(),
    );
    let v = [sa * cb * g(t), -ca * sb * g(t), sa * sb * g(t)];
    let vt = [sa * cb * dg(t), -ca * sb * dg(t), sa * sb * dg(t)];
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
        let gp = [PI * ca * sb * g(t), PI * sa * cb * g(t)];
        let rho = RHO * (1.0 + v[2] / k);
        let f0 = rho * (vt[0] + conv[0]) + gp[0] + 2.0 * PI * PI * MU * v[0];
        let f1 = rho * (vt[1] + conv[1]) + gp[1] + 2.0 * PI * PI * MU * v[1];
        let s = (vt[2] + v[0] * gp[0] + v[1] * gp[1]) / k;
        [f0, f1, s]
    })
}

fn solve_manufactured(n: usize, steps: usize, kind: CellKind) -> FlowSolver {
    let lin = channel(n, n, 1.0, 1.0, kind, 0.2);
    let mesh = Arc::new(lin.to_quadratic().unwrap());
    let air = Air {
        density_kg_m3: RHO,
        viscosity_pa_s: MU,
        sound_speed_m_s: (K_SLOW / RHO).sqrt(),
        ..Air::default()
    };
    let opts = FlowOptions {
        model: FlowModel::Compressible,
        air,
        dt: T_END / steps as f64,
        rho_inf: 0.5,
        rtol: 1e-11,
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
    s.set_source(Some(source(K_SLOW)));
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

/// L2 norm of the error of `fields` (0, 1: velocity; 2: pressure) against the exact
/// solution, by a degree-6 rule.
fn l2_error(s: &FlowSolver, fields: &[usize]) -> f64 {
    let mesh = s.mesh();
    let mut cv = CellValues::new(6);
    let mut e2 = 0.0;
    let mut buf = Vec::new();
    for c in 0..mesh.n_cells() {
        let nodes = mesh.cell(c);
        buf.clear();
        buf.extend(nodes.iter().map(|&i| mesh.node(i)));
        cv.reinit(mesh.cell_kind(c), &buf).unwrap();
        for q in 0..cv.n_points() {
            let nb = cv.basis(q);
            let ex = exact(cv.point(q), s.time()).0;
            for &f in fields {
                let uh: f64 = nodes
                    .iter()
                    .enumerate()
                    .map(|(a, &nd)| nb[a] * s.state()[3 * nd + f])
                    .sum();
                e2 += (uh - ex[f]).powi(2) * cv.jxw(q);
            }
        }
    }
    e2.sqrt()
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

        let u = [3.0, -1.0];
        let opts = FlowOptions {
            dt: 1e-4,
            rho_inf: 0.5,
            ..Default::default()
        };
        let mut bcs: Vec<BoundaryCondition> = ["left", "bottom", "top"]
            .iter()
            .map(|t| BoundaryCondition::velocity(t, move |_, _| u))
            .collect();
        bcs.push(BoundaryCondition::pressure("right", 0.0));
        let mut s = FlowSolver::new(mesh.clone(), opts, bcs).unwrap();
        let n = mesh.n_nodes();
        let y: Vec<f64> = (0..n).flat_map(|_| [u[0], u[1], 0.0]).collect();
        s.set_state(&y).unwrap();
        let x0 = mesh.nodes().to_vec();
        let mut worst: f64 = 0.0;
        for k in 1..=10 {
            let t = k as f64 * opts.dt;
            let a = 1.5e-3 * (2.0 * PI * 500.0 * t).sin();
            let next: Vec<[f64; 2]> = x0
                .iter()
                .map(|p| {
                    let b = (PI * p[0] / l).sin() * (PI * p[1] / h).sin();
                    [p[0] + a * b, p[1] + 0.5 * a * b * (PI * p[0] / l).cos()]
                })
                .collect();
            s.set_next_coordinates(&next).unwrap();
            s.step().unwrap();
            for c in s.state().chunks(3) {
                worst = worst
                    .max((c[0] - u[0]).abs())
                    .max((c[1] - u[1]).abs())
                    .max(c[2].abs());
            }
        }
        println!(
            "{:?}: max deviation from uniform flow {worst:.3e}",
            kind.quadratic()
        );
        assert!(worst < 1e-10, "{worst}");
    }
}
