//! Shared helpers of the flow integration tests.
#![allow(dead_code)]

use std::sync::Arc;
use voxrs_fem::mesh::{distort_interior, structured_rectangle};
use voxrs_fem::{CellKind, Mesh};

/// A channel [0, l] x [0, h] of nx x ny cells, optionally with interior distortion.
pub fn channel(nx: usize, ny: usize, l: f64, h: f64, kind: CellKind, distortion: f64) -> Arc<Mesh> {
    let mut m = structured_rectangle(nx, ny, [0.0, 0.0], [l, h], kind).unwrap();
    if distortion > 0.0 {
        distort_interior(&mut m, distortion, (l / nx as f64).min(h / ny as f64), 7).unwrap();
    }
    Arc::new(m)
}

/// Least-squares slope of log(e) against log(h).
/// A channel driven by `dp` [Pa] between its left and right ends (weak pressures),
/// no-slip top and bottom walls.
pub fn pressure_driven(dp: f64) -> Vec<voxrs_flow::bc::BoundaryCondition> {
    use voxrs_flow::bc::BoundaryCondition;
    vec![
        BoundaryCondition::pressure("left", dp),
        BoundaryCondition::pressure("right", 0.0),
        BoundaryCondition::no_slip("bottom"),
        BoundaryCondition::no_slip("top"),
    ]
}

/// Uniform velocity `u` prescribed on the left, bottom and top edges, p = 0 on the right.
pub fn uniform_inflow(u: [f64; 2]) -> Vec<voxrs_flow::bc::BoundaryCondition> {
    use voxrs_flow::bc::BoundaryCondition;
    let mut bcs: Vec<BoundaryCondition> = ["left", "bottom", "top"]
        .iter()
        .map(|t| BoundaryCondition::velocity(t, move |_, _| u))
        .collect();
    bcs.push(BoundaryCondition::pressure("right", 0.0));
    bcs
}

pub fn fitted_rate(h: &[f64], e: &[f64]) -> f64 {
    let n = h.len() as f64;
    let lx: Vec<f64> = h.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = e.iter().map(|v| v.ln()).collect();
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let num: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let den: f64 = lx.iter().map(|x| (x - mx).powi(2)).sum();
    num / den
}

/// |Hann-windowed DTFT| of `x` (sample step `dt`) at frequency `f` [Hz].
pub fn windowed_amplitude(x: &[f64], dt: f64, f: f64) -> f64 {
    let n = x.len();
    let (mut re, mut im) = (0.0, 0.0);
    for (k, v) in x.iter().enumerate() {
        let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / (n - 1) as f64).cos();
        let ph = 2.0 * std::f64::consts::PI * f * k as f64 * dt;
        re += w * v * ph.cos();
        im -= w * v * ph.sin();
    }
    re.hypot(im) * 2.0 / (0.5 * n as f64)
}

/// Frequency of the spectral peak of `x` in [f_lo, f_hi]: a coarse scan of the
/// windowed DTFT, then golden-section refinement of its maximum.
pub fn peak_frequency(x: &[f64], dt: f64, f_lo: f64, f_hi: f64) -> f64 {
    let t = x.len() as f64 * dt;
    let df = 0.25 / t;
    let mut best = (f_lo, 0.0);
    let mut f = f_lo;
    while f <= f_hi {
        let a = windowed_amplitude(x, dt, f);
        if a > best.1 {
            best = (f, a);
        }
        f += df;
    }
    let (mut a, mut b) = (best.0 - df, best.0 + df);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if windowed_amplitude(x, dt, c) > windowed_amplitude(x, dt, d) {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}
pub mod mms;

/// Plane Poiseuille flow from rest in the channel `[0, l] x [0, h]` of `mesh`: pressure
/// `dp` at `left`, 0 at `right`, no-slip `bottom` and `top`, 12 steps of `opts.dt`.
/// Returns (max nodal velocity error / u_max, max nodal pressure error / dp, solver)
/// against `u = G y (h - y) / (2 mu)`, `p = dp (1 - x / l)`.
pub fn poiseuille_run(
    mesh: Arc<Mesh>,
    opts: voxrs_flow::solver::FlowOptions,
    (l, h, dp): (f64, f64, f64),
) -> (f64, f64, voxrs_flow::solver::FlowSolver) {
    use voxrs_flow::bc::BoundaryCondition;
    let bcs = vec![
        BoundaryCondition::pressure("left", dp),
        BoundaryCondition::pressure("right", 0.0),
        BoundaryCondition::no_slip("bottom"),
        BoundaryCondition::no_slip("top"),
    ];
    let mut s = voxrs_flow::solver::FlowSolver::new(mesh.clone(), opts, bcs).unwrap();
    for _ in 0..12 {
        s.step().unwrap();
    }
    let mu = opts.air.viscosity_pa_s;
    let g = dp / l;
    let umax = g * h * h / (8.0 * mu);
    let (mut ev, mut ep) = (0.0f64, 0.0f64);
    let y = s.state();
    for (i, x) in mesh.nodes().iter().enumerate() {
        let u = g / (2.0 * mu) * x[1] * (h - x[1]);
        ev = ev.max((y[3 * i] - u).abs()).max(y[3 * i + 1].abs());
        ep = ep.max((y[3 * i + 2] - dp * (1.0 - x[0] / l)).abs());
    }
    (ev / umax, ep / dp, s)
}

/// Uniform flow `u = (3, -1)` m/s (velocity given on `left`, `bottom`, `top`, p = 0 at
/// `right`) on the channel `[0, l] x [0, h]` of `mesh`, whose interior nodes follow a
/// smooth displacement of amplitude 1.5 mm that vanishes on the boundary, for `steps`
/// steps of 1e-4 s (rho_inf = 0.5). Returns the largest deviation from the uniform
/// state over all steps and nodes.
pub fn free_stream_deviation(
    mesh: Arc<Mesh>,
    model: voxrs_flow::state::FlowModel,
    (l, h): (f64, f64),
    steps: usize,
) -> f64 {
    use std::f64::consts::PI;
    use voxrs_flow::solver::{FlowOptions, FlowSolver};
    let u = [3.0, -1.0];
    let opts = FlowOptions {
        model,
        dt: 1e-4,
        rho_inf: 0.5,
        ..Default::default()
    };
    let bcs = uniform_inflow(u);
    let mut s = FlowSolver::new(mesh.clone(), opts, bcs).unwrap();
    let y: Vec<f64> = (0..mesh.n_nodes())
        .flat_map(|_| [u[0], u[1], 0.0])
        .collect();
    s.set_state(&y).unwrap();
    let x0 = mesh.nodes().to_vec();
    let mut worst: f64 = 0.0;
    for k in 1..=steps {
        // A smooth displacement field of amplitude 1.5 mm (0.6 cells of the 16 x 8
        // channel) that vanishes on the boundary.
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
    worst
}

/// The lid-driven cavity [0, 1]^2 of n x n cells: lid velocity (1, 0) on `top`,
/// no-slip on the other sides (they win at the two lid corners), an incompressible
/// fluid of density 1 and viscosity `1/re` (Reynolds number `re` on the lid speed and
/// the side).
pub fn cavity(
    n: usize,
    kind: CellKind,
    re: f64,
) -> (
    Arc<Mesh>,
    voxrs_flow::solver::FlowOptions,
    Vec<voxrs_flow::bc::BoundaryCondition>,
) {
    use voxrs_flow::bc::BoundaryCondition;
    let mesh = channel(n, n, 1.0, 1.0, kind, 0.0);
    let opts = voxrs_flow::solver::FlowOptions {
        model: voxrs_flow::state::FlowModel::Incompressible,
        air: voxrs_flow::air::Air {
            density_kg_m3: 1.0,
            viscosity_pa_s: 1.0 / re,
            ..Default::default()
        },
        linear_solver: voxrs_flow::solver::LinearSolverMode::Direct,
        ..Default::default()
    };
    let bcs = vec![
        BoundaryCondition::velocity("top", |_, _| [1.0, 0.0]),
        BoundaryCondition::no_slip("left"),
        BoundaryCondition::no_slip("right"),
        BoundaryCondition::no_slip("bottom"),
    ];
    (mesh, opts, bcs)
}
