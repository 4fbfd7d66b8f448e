//! The manufactured unsteady solution shared by tests/manufactured.rs (linear cells)
//! and tests/quadratic.rs (quadratic cells): a compressible flow with nonlinear
//! density, convection, viscosity and all stabilization terms on the unit square,
//! velocity prescribed on the whole boundary.

use std::f64::consts::PI;
use std::sync::Arc;
use voxrs_fem::{CellValues, Mesh};
use voxrs_flow::air::Air;
use voxrs_flow::bc::BoundaryCondition;
use voxrs_flow::solver::{FlowOptions, FlowSolver, SourceFn};
use voxrs_flow::state::FlowModel;

pub const MU: f64 = 0.01;
pub const RHO: f64 = 1.0;
/// Bulk modulus of the slow compressible air (c = 10 m/s).
pub const K_SLOW: f64 = 100.0;
pub const T_END: f64 = 0.25;

fn g(t: f64) -> f64 {
    (2.0 * t).cos()
}
fn dg(t: f64) -> f64 {
    -2.0 * (2.0 * t).sin()
}

/// Exact (v_x, v_y, p) and their time derivatives.
pub fn exact(x: [f64; 2], t: f64) -> ([f64; 3], [f64; 3]) {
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

/// Body force and mass source that make [`exact`] a solution for bulk modulus `k`.
pub fn source(k: f64) -> SourceFn {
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

/// Runs the manufactured solution on `mesh` (the unit square) to T_END in `steps`
/// steps from the exact initial state and rate; returns the solver.
pub fn solve(
    mesh: Arc<Mesh>,
    steps: usize,
    stabilization_dt: f64,
    k: f64,
    rho_inf: f64,
    consistent_start: bool,
) -> FlowSolver {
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

/// `(u_h - u, JxW)` at every point of a degree-`degree` rule for field `f` (0, 1:
/// velocity, 2: pressure), with `u` either the exact solution or another discrete
/// solution on the same mesh.
pub fn point_differences(
    s: &FlowSolver,
    other: Option<&FlowSolver>,
    f: usize,
    degree: usize,
) -> Vec<(f64, f64)> {
    let mesh = s.mesh();
    let mut cv = CellValues::new(degree);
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
pub fn l2_error(
    s: &FlowSolver,
    other: Option<&FlowSolver>,
    fields: &[usize],
    degree: usize,
) -> f64 {
    fields
        .iter()
        .flat_map(|&f| point_differences(s, other, f, degree))
        .map(|(d, w)| d * d * w)
        .sum::<f64>()
        .sqrt()
}
