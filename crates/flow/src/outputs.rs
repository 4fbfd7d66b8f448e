//! Outputs of a flow solution: nodal fields, point probes, flow rates and boundary
//! forces, all on the current (moved) configuration.
//!
//! * Fields: velocity, pressure, density `rho(p)` of the state equation, and the
//!   vorticity `omega = dv_y/dx - dv_x/dy` by a lumped L2 projection of the
//!   cellwise gradient (`omega_a = sum_e int N_a omega_h / sum_e int N_a`) on linear
//!   cells. On quadratic cells row-sum lumping fails (the P2 corner functions
//!   integrate to zero), so there each cell gives the vorticity of its own field at
//!   each of its nodes, weighted by the cell area (`omega_a = sum_e A_e
//!   omega_e(x_a) / sum_e A_e`): exact wherever the velocity is quadratic.
//! * Probes: the cell containing the point is found (bounding box, then the inverse
//!   isoparametric map by Newton's method, for all cell kinds) and the FE field is
//!   interpolated there.
//! * Flow rate [m^2/s per unit depth]: `int v·n ds` over a tagged edge set (exact
//!   quadrature of the FE field) or over a straight line through the mesh (Gauss
//!   points on sub-segments, each one a probe).
//! * Boundary forces: the consistent nodal forces come from
//!   [`crate::solver::FlowSolver::boundary_forces`]; [`traction_integral`] integrates
//!   `-(mu dv/dn - p n)` directly, the check that both agree.

use crate::error::{FlowError, Result};
use crate::solver::FlowSolver;
use voxrs_fem::element::{reference_cell, MAX_CELL_NODES};
use voxrs_fem::{BoundaryEdgeValues, CellValues, FemError, Mesh};

/// Edge values for the flow-rate and traction integrals (degree 3 on line2 edges, 4 on
/// line3).
fn edge_values() -> BoundaryEdgeValues {
    BoundaryEdgeValues::new(3, 4)
}

/// Nodal velocity [m/s].
pub fn velocity(s: &FlowSolver) -> Vec<[f64; 2]> {
    s.state().chunks(3).map(|c| [c[0], c[1]]).collect()
}

/// Nodal gauge pressure [Pa].
pub fn pressure(s: &FlowSolver) -> Vec<f64> {
    s.state().chunks(3).map(|c| c[2]).collect()
}

/// Nodal static temperature [K]: `T0 - |v|^2 / (2 Cp)` with the stagnation-temperature
/// model, the air's `T0` (uniform) otherwise.
pub fn temperature(s: &FlowSolver) -> Vec<f64> {
    let air = s.options().air;
    match s.ideal_gas() {
        Some(gas) => s
            .state()
            .chunks(3)
            .map(|c| gas.temperature(c[0] * c[0] + c[1] * c[1]))
            .collect(),
        None => vec![air.stagnation_temperature_k; s.mesh().n_nodes()],
    }
}

/// Nodal density [kg/m^3] from the state equation.
pub fn density(s: &FlowSolver) -> Vec<f64> {
    let eq = *s.state_equation();
    match s.ideal_gas() {
        // rho = rho_0 (1 + p / K(T)), K = rho_0 kappa R T.
        Some(gas) => s
            .state()
            .chunks(3)
            .map(|c| {
                let t = gas.temperature(c[0] * c[0] + c[1] * c[1]);
                eq.rho0 * (1.0 + c[2] / (eq.rho0 * gas.kappa_r * t))
            })
            .collect(),
        None => s.state().chunks(3).map(|c| eq.density(c[2])).collect(),
    }
}

/// Nodal vorticity [1/s] by lumped L2 projection on the current configuration.
pub fn vorticity(s: &FlowSolver) -> Result<Vec<f64>> {
    let mesh = s.mesh();
    let x = s.coordinates();
    let y = s.state();
    let n = mesh.n_nodes();
    let mut num = vec![0.0; n];
    let mut den = vec![0.0; n];
    let mut cv = CellValues::new(2);
    let mut cv_area = CellValues::new(4);
    let mut buf = Vec::new();
    let mut g = [[0.0; 2]; MAX_CELL_NODES];
    for c in 0..mesh.n_cells() {
        let nodes = mesh.cell(c);
        buf.clear();
        buf.extend(nodes.iter().map(|&i| x[i]));
        let kind = mesh.cell_kind(c);
        let bad = |e: FemError| FlowError::Fem(FemError::InvalidMesh(format!("cell {c}: {e}")));
        if kind.is_quadratic() {
            cv_area.reinit(kind, &buf).map_err(bad)?;
            let area: f64 = (0..cv_area.n_points()).map(|q| cv_area.jxw(q)).sum();
            let el = reference_cell(kind);
            let nn = nodes.len();
            for (a, xi) in el.node_points().iter().enumerate() {
                el.populate_basis_gradients(*xi, &mut g[..nn]);
                let inv = inverse_jacobian(&g[..nn], &buf).ok_or_else(|| {
                    bad(FemError::InvalidInput(format!("singular map at node {a}")))
                })?;
                let mut w = 0.0;
                for (b, &nd) in nodes.iter().enumerate() {
                    let gx = g[b][0] * inv[0][0] + g[b][1] * inv[1][0];
                    let gy = g[b][0] * inv[0][1] + g[b][1] * inv[1][1];
                    w += y[3 * nd + 1] * gx - y[3 * nd] * gy;
                }
                num[nodes[a]] += area * w;
                den[nodes[a]] += area;
            }
            continue;
        }
        cv.reinit(kind, &buf).map_err(bad)?;
        for q in 0..cv.n_points() {
            let g = cv.gradients(q);
            let mut w = 0.0;
            for (a, &nd) in nodes.iter().enumerate() {
                w += y[3 * nd + 1] * g[a][0] - y[3 * nd] * g[a][1];
            }
            for (a, &nd) in nodes.iter().enumerate() {
                num[nd] += cv.basis(q)[a] * w * cv.jxw(q);
                den[nd] += cv.basis(q)[a] * cv.jxw(q);
            }
        }
    }
    Ok(num.iter().zip(&den).map(|(a, b)| a / b).collect())
}

/// `inv[b][a] = dxi_b / dx_a` of the map with reference gradients `g` on nodes
/// `coords`, or `None` where it is singular.
fn inverse_jacobian(g: &[[f64; 2]], coords: &[[f64; 2]]) -> Option<[[f64; 2]; 2]> {
    let mut j = [[0.0; 2]; 2];
    for (gi, xi) in g.iter().zip(coords) {
        for d in 0..2 {
            for b in 0..2 {
                j[d][b] += xi[d] * gi[b];
            }
        }
    }
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    (det.abs() > 1e-300 && det.is_finite()).then(|| {
        [
            [j[1][1] / det, -j[0][1] / det],
            [-j[1][0] / det, j[0][0] / det],
        ]
    })
}

/// Reference coordinates of `point` in cell `c` (coordinates `x`), if it lies inside
/// (with a relative tolerance `1e-10`). Quadratic cells may bulge past the bounding
/// box of their nodes; their box is widened by a quarter of its size.
pub fn locate_in_cell(mesh: &Mesh, x: &[[f64; 2]], c: usize, point: [f64; 2]) -> Option<[f64; 2]> {
    let kind = mesh.cell_kind(c);
    let el = reference_cell(kind);
    let nodes = mesh.cell(c);
    let nn = nodes.len();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for &i in nodes {
        for d in 0..2 {
            lo[d] = lo[d].min(x[i][d]);
            hi[d] = hi[d].max(x[i][d]);
        }
    }
    let mut tol = 1e-10 * ((hi[0] - lo[0]) + (hi[1] - lo[1]));
    if kind.is_quadratic() {
        tol += 0.25 * (hi[0] - lo[0]).max(hi[1] - lo[1]);
    }
    if point[0] < lo[0] - tol
        || point[0] > hi[0] + tol
        || point[1] < lo[1] - tol
        || point[1] > hi[1] + tol
    {
        return None;
    }
    let mut xi = if kind.is_triangle() {
        [1.0 / 3.0, 1.0 / 3.0]
    } else {
        [0.0, 0.0]
    };
    let mut nb = [0.0; MAX_CELL_NODES];
    let mut gb = [[0.0; 2]; MAX_CELL_NODES];
    for _ in 0..30 {
        el.populate_basis(xi, &mut nb[..nn]);
        el.populate_basis_gradients(xi, &mut gb[..nn]);
        let (mut r, mut j) = ([0.0; 2], [[0.0; 2]; 2]);
        for a in 0..nn {
            for d in 0..2 {
                r[d] += nb[a] * x[nodes[a]][d];
                for b in 0..2 {
                    j[d][b] += x[nodes[a]][d] * gb[a][b];
                }
            }
        }
        r = [point[0] - r[0], point[1] - r[1]];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if det.abs() < 1e-300 {
            return None;
        }
        let d0 = (j[1][1] * r[0] - j[0][1] * r[1]) / det;
        let d1 = (-j[1][0] * r[0] + j[0][0] * r[1]) / det;
        xi = [xi[0] + d0, xi[1] + d1];
        if d0.abs() + d1.abs() < 1e-14 {
            break;
        }
    }
    let t = 1e-9;
    let inside = if kind.is_triangle() {
        xi[0] >= -t && xi[1] >= -t && xi[0] + xi[1] <= 1.0 + t
    } else {
        xi[0].abs() <= 1.0 + t && xi[1].abs() <= 1.0 + t
    };
    (inside && xi[0].is_finite() && xi[1].is_finite()).then_some(xi)
}

/// The cell containing `point` and its reference coordinates there.
pub fn locate(mesh: &Mesh, x: &[[f64; 2]], point: [f64; 2]) -> Result<(usize, [f64; 2])> {
    (0..mesh.n_cells())
        .find_map(|c| locate_in_cell(mesh, x, c, point).map(|xi| (c, xi)))
        .ok_or(FlowError::PointOutside {
            x: point[0],
            y: point[1],
        })
}

/// `(v_x, v_y, p)` interpolated at `point` [m].
pub fn probe(s: &FlowSolver, point: [f64; 2]) -> Result<[f64; 3]> {
    let mesh = s.mesh();
    let (c, xi) = locate(mesh, s.coordinates(), point)?;
    Ok(interpolate(s, c, xi))
}

/// `(v_x, v_y, p)` at reference point `xi` of cell `c`.
pub fn interpolate(s: &FlowSolver, c: usize, xi: [f64; 2]) -> [f64; 3] {
    let mesh = s.mesh();
    let nodes = mesh.cell(c);
    let mut nb = [0.0; MAX_CELL_NODES];
    reference_cell(mesh.cell_kind(c)).populate_basis(xi, &mut nb[..nodes.len()]);
    let y = s.state();
    let mut out = [0.0; 3];
    for (a, &n) in nodes.iter().enumerate() {
        for f in 0..3 {
            out[f] += nb[a] * y[3 * n + f];
        }
    }
    out
}

/// A probe at a fixed point: the cell is located once per call of [`PointProbe::sample`]
/// only if the mesh moved out from under the cached cell.
#[derive(Debug, Clone)]
pub struct PointProbe {
    pub point: [f64; 2],
    cell: Option<usize>,
}

impl PointProbe {
    /// A probe at `point` [m].
    pub fn new(point: [f64; 2]) -> Self {
        PointProbe { point, cell: None }
    }
    /// The cell the probe was last found in (tried first at the next sample: a point
    /// on an edge of two cells reads the one it was found in).
    pub fn cell(&self) -> Option<usize> {
        self.cell
    }
    /// Sets the cell tried first (for a probe restored from a checkpoint).
    pub fn set_cell(&mut self, cell: Option<usize>) {
        self.cell = cell;
    }
    /// `(v_x, v_y, p)` at the probe.
    pub fn sample(&mut self, s: &FlowSolver) -> Result<[f64; 3]> {
        if let Some(c) = self.cell {
            if let Some(xi) = locate_in_cell(s.mesh(), s.coordinates(), c, self.point) {
                return Ok(interpolate(s, c, xi));
            }
        }
        let (c, xi) = locate(s.mesh(), s.coordinates(), self.point)?;
        self.cell = Some(c);
        Ok(interpolate(s, c, xi))
    }
}

/// Flow rate `int v·n ds` [m^2/s] out of the domain through the edges of `tag`.
pub fn flow_rate_tag(s: &FlowSolver, tag: &str) -> Result<f64> {
    let mesh = s.mesh();
    let edges = mesh.edges_with_tag(tag).map_err(FlowError::Fem)?;
    let x = s.coordinates();
    let y = s.state();
    let mut evs = edge_values();
    let mut q_total = 0.0;
    let mut xy = Vec::with_capacity(3);
    for e in edges {
        let en = mesh.edge_nodes(&e);
        xy.clear();
        xy.extend(en.iter().map(|&n| x[n]));
        let ev = evs.reinit(&xy).map_err(FlowError::Fem)?;
        for q in 0..ev.n_points() {
            let nb = ev.basis(q);
            let nrm = ev.normal(q);
            let mut vn = 0.0;
            for (&n, &na) in en.iter().zip(nb) {
                vn += na * (y[3 * n] * nrm[0] + y[3 * n + 1] * nrm[1]);
            }
            q_total += vn * ev.jxw(q);
        }
    }
    Ok(q_total)
}

/// Flow rate [m^2/s] through the straight line from `a` to `b`, positive towards the
/// right-hand normal `(t_y, -t_x)` of the direction `t = (b - a)/|b - a|`; integrated
/// with two Gauss points on each of `n_segments` sub-segments.
pub fn flow_rate_line(s: &FlowSolver, a: [f64; 2], b: [f64; 2], n_segments: usize) -> Result<f64> {
    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
    if len <= 0.0 || n_segments == 0 {
        return Err(FlowError::InvalidParameter {
            field: "flow_rate_line",
            value: format!("length {len}, {n_segments} segments"),
            allowed: "a line of positive length and at least one segment".into(),
        });
    }
    let t = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
    let nrm = [t[1], -t[0]];
    let g = 0.5 / 3f64.sqrt();
    let ds = len / n_segments as f64;
    let mut q_total = 0.0;
    for k in 0..n_segments {
        for off in [0.5 - g, 0.5 + g] {
            let sp = (k as f64 + off) * ds;
            let v = probe(s, [a[0] + sp * t[0], a[1] + sp * t[1]])?;
            q_total += 0.5 * ds * (v[0] * nrm[0] + v[1] * nrm[1]);
        }
    }
    Ok(q_total)
}

/// Direct integral of the force per unit depth [N/m] that the fluid exerts on the
/// boundary `tag`: `F = -int (mu grad v · n - p n) ds`, with the gradient of the
/// adjacent cell (the viscous form the solver uses).
///
/// **For wall forces (drag, lift, the load on a structure) use
/// [`FlowSolver::boundary_forces`] instead** (summed over the nodes for the total): the
/// consistent reaction of the discrete momentum equation, which converges at twice
/// the order of this direct integral (the boundary gradient converges at the order of
/// the velocity's gradient only). Measured: 1.2% low against the consistent force on a
/// fine linear mesh (issue 14); Poiseuille on Q1 8.806e-6 against 9.9996e-6 N/m
/// (docs/flow.md); the Re 20 cylinder drag of docs/cfd.md comes from the consistent
/// forces. This integral is kept as an independent check.
pub fn traction_integral(s: &FlowSolver, tag: &str) -> Result<[f64; 2]> {
    let mesh = s.mesh();
    let edges = mesh.edges_with_tag(tag).map_err(FlowError::Fem)?;
    let x = s.coordinates();
    let y = s.state();
    let mu = s.options().air.viscosity_pa_s;
    let mut evs = edge_values();
    let mut f = [0.0; 2];
    let mut buf = Vec::new();
    let mut xy = Vec::with_capacity(3);
    for e in edges {
        let en = mesh.edge_nodes(&e);
        xy.clear();
        xy.extend(en.iter().map(|&n| x[n]));
        let ev = evs.reinit(&xy).map_err(FlowError::Fem)?;
        let nodes = mesh.cell(e.cell);
        buf.clear();
        buf.extend(nodes.iter().map(|&i| x[i]));
        for q in 0..ev.n_points() {
            let pt = ev.point(q);
            let xi = locate_in_cell(mesh, x, e.cell, pt)
                .ok_or(FlowError::PointOutside { x: pt[0], y: pt[1] })?;
            // Gradients at xi: J from the reference gradients.
            let el = reference_cell(mesh.cell_kind(e.cell));
            let nn = nodes.len();
            let mut nb = [0.0; MAX_CELL_NODES];
            let mut gb = [[0.0; 2]; MAX_CELL_NODES];
            el.populate_basis(xi, &mut nb[..nn]);
            el.populate_basis_gradients(xi, &mut gb[..nn]);
            let mut j = [[0.0; 2]; 2];
            for a in 0..nn {
                for d in 0..2 {
                    for b in 0..2 {
                        j[d][b] += buf[a][d] * gb[a][b];
                    }
                }
            }
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            let inv = [
                [j[1][1] / det, -j[0][1] / det],
                [-j[1][0] / det, j[0][0] / det],
            ];
            let nrm = ev.normal(q);
            let (mut p, mut dvdn) = (0.0, [0.0; 2]);
            for a in 0..nn {
                let g = [
                    gb[a][0] * inv[0][0] + gb[a][1] * inv[1][0],
                    gb[a][0] * inv[0][1] + gb[a][1] * inv[1][1],
                ];
                let gn = g[0] * nrm[0] + g[1] * nrm[1];
                let n = nodes[a];
                p += nb[a] * y[3 * n + 2];
                dvdn[0] += y[3 * n] * gn;
                dvdn[1] += y[3 * n + 1] * gn;
            }
            for i in 0..2 {
                f[i] -= (mu * dvdn[i] - p * nrm[i]) * ev.jxw(q);
            }
        }
    }
    Ok(f)
}
