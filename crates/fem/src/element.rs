//! Reference elements and their values on physical cells.
//!
//! A [`ReferenceElement`] fills caller buffers with shape-function values and
//! reference gradients at a point; it allocates nothing. [`CellValues`] and
//! [`EdgeValues`] map those to a physical cell or edge at every quadrature
//! point (values, physical gradients, `det J * w`, points, normals), reusing
//! their buffers from cell to cell. Assembly code sees only these two types.
//!
//! Elements: linear [`Tri3`], bilinear [`Quad4`], quadratic [`Tri6`] (P2),
//! biquadratic [`Quad9`] (Q2) and the edges [`Line2`], [`Line3`]. Every element
//! also gives its reference second derivatives; [`CellValues::with_hessians`]
//! maps them to physical second derivatives (isoparametric, with the curvature
//! term of the map, see [`CellValues::hessians`]) for strong residuals that need
//! `lap v`. Plain [`CellValues::new`] computes no second derivatives.

use crate::error::{FemError, Result};
use crate::mesh::{CellKind, EdgeKind};
use crate::quadrature::{line_rule, quad_rule, triangle_rule, QuadratureRule};

/// Shape functions of a reference element.
pub trait ReferenceElement: Sync + Send {
    /// Number of nodes (shape functions).
    fn n_nodes(&self) -> usize;
    /// Values `N_i(xi)` into `out[..n_nodes]`.
    fn populate_basis(&self, xi: [f64; 2], out: &mut [f64]);
    /// Reference gradients `dN_i/dxi` into `out[..n_nodes]` (second entry unused on lines).
    fn populate_basis_gradients(&self, xi: [f64; 2], out: &mut [[f64; 2]]);
    /// Reference second derivatives `d2N_i/dxi_a dxi_b` into `out[..n_nodes]`
    /// (symmetric; only `[0][0]` is used on lines).
    fn populate_basis_hessians(&self, xi: [f64; 2], out: &mut [[[f64; 2]; 2]]);
    /// Reference coordinates of the nodes, in the node order.
    fn node_points(&self) -> &'static [[f64; 2]];
    /// Quadrature rule exact to polynomial `degree` on this reference shape.
    fn quadrature(&self, degree: usize) -> QuadratureRule;
    /// Polynomial degree of the basis (1 for linear elements).
    fn order(&self) -> usize;
}

/// Linear triangle on `(0,0), (1,0), (0,1)`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Tri3;
/// Bilinear quadrilateral on `[-1, 1]^2`, nodes counter-clockwise from `(-1,-1)`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Quad4;
/// Linear line on `[-1, 1]`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Line2;

impl ReferenceElement for Tri3 {
    fn n_nodes(&self) -> usize {
        3
    }
    fn populate_basis(&self, xi: [f64; 2], out: &mut [f64]) {
        out[0] = 1.0 - xi[0] - xi[1];
        out[1] = xi[0];
        out[2] = xi[1];
    }
    fn populate_basis_gradients(&self, _xi: [f64; 2], out: &mut [[f64; 2]]) {
        out[0] = [-1.0, -1.0];
        out[1] = [1.0, 0.0];
        out[2] = [0.0, 1.0];
    }
    fn populate_basis_hessians(&self, _xi: [f64; 2], out: &mut [[[f64; 2]; 2]]) {
        for o in out.iter_mut().take(3) {
            *o = [[0.0; 2]; 2];
        }
    }
    fn node_points(&self) -> &'static [[f64; 2]] {
        &[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    }
    fn quadrature(&self, degree: usize) -> QuadratureRule {
        triangle_rule(degree)
    }
    fn order(&self) -> usize {
        1
    }
}

const QUAD4_SIGNS: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

impl ReferenceElement for Quad4 {
    fn n_nodes(&self) -> usize {
        4
    }
    fn populate_basis(&self, xi: [f64; 2], out: &mut [f64]) {
        for (o, s) in out.iter_mut().zip(QUAD4_SIGNS) {
            *o = 0.25 * (1.0 + s[0] * xi[0]) * (1.0 + s[1] * xi[1]);
        }
    }
    fn populate_basis_gradients(&self, xi: [f64; 2], out: &mut [[f64; 2]]) {
        for (o, s) in out.iter_mut().zip(QUAD4_SIGNS) {
            *o = [
                0.25 * s[0] * (1.0 + s[1] * xi[1]),
                0.25 * s[1] * (1.0 + s[0] * xi[0]),
            ];
        }
    }
    fn populate_basis_hessians(&self, _xi: [f64; 2], out: &mut [[[f64; 2]; 2]]) {
        // N = (1 + s0 xi)(1 + s1 eta)/4: only the mixed derivative s0 s1 / 4 survives.
        for (o, s) in out.iter_mut().zip(QUAD4_SIGNS) {
            let m = 0.25 * s[0] * s[1];
            *o = [[0.0, m], [m, 0.0]];
        }
    }
    fn node_points(&self) -> &'static [[f64; 2]] {
        &QUAD4_SIGNS
    }
    fn quadrature(&self, degree: usize) -> QuadratureRule {
        quad_rule(degree)
    }
    fn order(&self) -> usize {
        1
    }
}

impl ReferenceElement for Line2 {
    fn n_nodes(&self) -> usize {
        2
    }
    fn populate_basis(&self, xi: [f64; 2], out: &mut [f64]) {
        out[0] = 0.5 * (1.0 - xi[0]);
        out[1] = 0.5 * (1.0 + xi[0]);
    }
    fn populate_basis_gradients(&self, _xi: [f64; 2], out: &mut [[f64; 2]]) {
        out[0] = [-0.5, 0.0];
        out[1] = [0.5, 0.0];
    }
    fn populate_basis_hessians(&self, _xi: [f64; 2], out: &mut [[[f64; 2]; 2]]) {
        for o in out.iter_mut().take(2) {
            *o = [[0.0; 2]; 2];
        }
    }
    fn node_points(&self) -> &'static [[f64; 2]] {
        &[[-1.0, 0.0], [1.0, 0.0]]
    }
    fn quadrature(&self, degree: usize) -> QuadratureRule {
        line_rule(degree)
    }
    fn order(&self) -> usize {
        1
    }
}

/// Quadratic (P2) triangle on `(0,0), (1,0), (0,1)`: corners, then the mid-edge nodes
/// of the edges 0-1, 1-2, 2-0. With barycentric `L = (1 - xi - eta, xi, eta)`:
/// `N_k = L_k (2 L_k - 1)` at corner k, `N_{3+k} = 4 L_k L_{k+1}` on edge k.
#[derive(Debug, Clone, Copy, Default)]
pub struct Tri6;
/// Biquadratic (Q2) quadrilateral on `[-1, 1]^2`: corners counter-clockwise from
/// `(-1,-1)`, then the mid-edge nodes of the edges 0-1, 1-2, 2-3, 3-0, then the
/// centre. `N = l_a(xi) l_b(eta)` with the 1D quadratic Lagrange polynomials
/// `l_{-1} = s(s-1)/2, l_0 = 1 - s^2, l_1 = s(s+1)/2`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Quad9;
/// Quadratic line on `[-1, 1]`: nodes at `-1`, `1` (the corners) and `0` (the middle).
#[derive(Debug, Clone, Copy, Default)]
pub struct Line3;

/// Edges of the reference triangle as pairs of barycentric indices (edge k: k, k+1).
const TRI_EDGES: [[usize; 2]; 3] = [[0, 1], [1, 2], [2, 0]];
/// d L_k / d xi_a of the barycentric coordinates of the reference triangle.
const TRI_DL: [[f64; 2]; 3] = [[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]];

impl ReferenceElement for Tri6 {
    fn n_nodes(&self) -> usize {
        6
    }
    fn populate_basis(&self, xi: [f64; 2], out: &mut [f64]) {
        let l = [1.0 - xi[0] - xi[1], xi[0], xi[1]];
        for k in 0..3 {
            out[k] = l[k] * (2.0 * l[k] - 1.0);
        }
        for (k, e) in TRI_EDGES.iter().enumerate() {
            out[3 + k] = 4.0 * l[e[0]] * l[e[1]];
        }
    }
    fn populate_basis_gradients(&self, xi: [f64; 2], out: &mut [[f64; 2]]) {
        let l = [1.0 - xi[0] - xi[1], xi[0], xi[1]];
        for k in 0..3 {
            let f = 4.0 * l[k] - 1.0;
            out[k] = [f * TRI_DL[k][0], f * TRI_DL[k][1]];
        }
        for (k, e) in TRI_EDGES.iter().enumerate() {
            let (i, j) = (e[0], e[1]);
            out[3 + k] = [
                4.0 * (TRI_DL[i][0] * l[j] + l[i] * TRI_DL[j][0]),
                4.0 * (TRI_DL[i][1] * l[j] + l[i] * TRI_DL[j][1]),
            ];
        }
    }
    fn populate_basis_hessians(&self, _xi: [f64; 2], out: &mut [[[f64; 2]; 2]]) {
        // Constant: d2(L_k(2L_k - 1)) = 4 dL_k dL_k^T, d2(4 L_i L_j) = 4 (dL_i dL_j^T + dL_j dL_i^T).
        for k in 0..3 {
            let d = TRI_DL[k];
            for a in 0..2 {
                for b in 0..2 {
                    out[k][a][b] = 4.0 * d[a] * d[b];
                }
            }
        }
        for (k, e) in TRI_EDGES.iter().enumerate() {
            let (di, dj) = (TRI_DL[e[0]], TRI_DL[e[1]]);
            for a in 0..2 {
                for b in 0..2 {
                    out[3 + k][a][b] = 4.0 * (di[a] * dj[b] + dj[a] * di[b]);
                }
            }
        }
    }
    fn node_points(&self) -> &'static [[f64; 2]] {
        &[
            [0.0, 0.0],
            [1.0, 0.0],
            [0.0, 1.0],
            [0.5, 0.0],
            [0.5, 0.5],
            [0.0, 0.5],
        ]
    }
    fn quadrature(&self, degree: usize) -> QuadratureRule {
        triangle_rule(degree)
    }
    fn order(&self) -> usize {
        2
    }
}

/// 1D quadratic Lagrange polynomials on the nodes -1, 0, 1 (index 0, 1, 2) and their
/// first and second derivatives.
fn lagrange2(s: f64) -> ([f64; 3], [f64; 3], [f64; 3]) {
    (
        [0.5 * s * (s - 1.0), 1.0 - s * s, 0.5 * s * (s + 1.0)],
        [s - 0.5, -2.0 * s, s + 0.5],
        [1.0, -2.0, 1.0],
    )
}

/// Tensor indices (xi index, eta index) of the Quad9 nodes, index 0, 1, 2 = -1, 0, 1.
const QUAD9_TENSOR: [[usize; 2]; 9] = [
    [0, 0],
    [2, 0],
    [2, 2],
    [0, 2],
    [1, 0],
    [2, 1],
    [1, 2],
    [0, 1],
    [1, 1],
];

impl ReferenceElement for Quad9 {
    fn n_nodes(&self) -> usize {
        9
    }
    fn populate_basis(&self, xi: [f64; 2], out: &mut [f64]) {
        let (lx, _, _) = lagrange2(xi[0]);
        let (ly, _, _) = lagrange2(xi[1]);
        for (o, t) in out.iter_mut().zip(QUAD9_TENSOR) {
            *o = lx[t[0]] * ly[t[1]];
        }
    }
    fn populate_basis_gradients(&self, xi: [f64; 2], out: &mut [[f64; 2]]) {
        let (lx, dx, _) = lagrange2(xi[0]);
        let (ly, dy, _) = lagrange2(xi[1]);
        for (o, t) in out.iter_mut().zip(QUAD9_TENSOR) {
            *o = [dx[t[0]] * ly[t[1]], lx[t[0]] * dy[t[1]]];
        }
    }
    fn populate_basis_hessians(&self, xi: [f64; 2], out: &mut [[[f64; 2]; 2]]) {
        let (lx, dx, ddx) = lagrange2(xi[0]);
        let (ly, dy, ddy) = lagrange2(xi[1]);
        for (o, t) in out.iter_mut().zip(QUAD9_TENSOR) {
            let m = dx[t[0]] * dy[t[1]];
            *o = [[ddx[t[0]] * ly[t[1]], m], [m, lx[t[0]] * ddy[t[1]]]];
        }
    }
    fn node_points(&self) -> &'static [[f64; 2]] {
        &[
            [-1.0, -1.0],
            [1.0, -1.0],
            [1.0, 1.0],
            [-1.0, 1.0],
            [0.0, -1.0],
            [1.0, 0.0],
            [0.0, 1.0],
            [-1.0, 0.0],
            [0.0, 0.0],
        ]
    }
    fn quadrature(&self, degree: usize) -> QuadratureRule {
        quad_rule(degree)
    }
    fn order(&self) -> usize {
        2
    }
}

impl ReferenceElement for Line3 {
    fn n_nodes(&self) -> usize {
        3
    }
    fn populate_basis(&self, xi: [f64; 2], out: &mut [f64]) {
        let (l, _, _) = lagrange2(xi[0]);
        out[0] = l[0];
        out[1] = l[2];
        out[2] = l[1];
    }
    fn populate_basis_gradients(&self, xi: [f64; 2], out: &mut [[f64; 2]]) {
        let (_, d, _) = lagrange2(xi[0]);
        out[0] = [d[0], 0.0];
        out[1] = [d[2], 0.0];
        out[2] = [d[1], 0.0];
    }
    fn populate_basis_hessians(&self, _xi: [f64; 2], out: &mut [[[f64; 2]; 2]]) {
        out[0] = [[1.0, 0.0], [0.0, 0.0]];
        out[1] = [[1.0, 0.0], [0.0, 0.0]];
        out[2] = [[-2.0, 0.0], [0.0, 0.0]];
    }
    fn node_points(&self) -> &'static [[f64; 2]] {
        &[[-1.0, 0.0], [1.0, 0.0], [0.0, 0.0]]
    }
    fn quadrature(&self, degree: usize) -> QuadratureRule {
        line_rule(degree)
    }
    fn order(&self) -> usize {
        2
    }
}

/// The reference element of a cell kind.
pub fn reference_cell(kind: CellKind) -> &'static dyn ReferenceElement {
    match kind {
        CellKind::Tri3 => &Tri3,
        CellKind::Quad4 => &Quad4,
        CellKind::Tri6 => &Tri6,
        CellKind::Quad9 => &Quad9,
    }
}

/// The reference element of an edge kind.
pub fn reference_edge(kind: EdgeKind) -> &'static dyn ReferenceElement {
    match kind {
        EdgeKind::Line2 => &Line2,
        EdgeKind::Line3 => &Line3,
    }
}

/// Largest number of nodes of any cell kind; sizes stack buffers.
pub const MAX_CELL_NODES: usize = 9;

/// Shape-function values of one cell at its quadrature points, in physical coordinates.
///
/// Created once per thread for a given quadrature degree and re-initialised per cell with
/// [`CellValues::reinit`]; its buffers grow to the largest cell seen and are then reused.
#[derive(Debug, Clone)]
pub struct CellValues {
    degree: usize,
    kind: Option<CellKind>,
    rule: QuadratureRule,
    n_nodes: usize,
    /// `n[q * n_nodes + i]` = N_i at point q.
    n: Vec<f64>,
    /// Reference gradients, same layout.
    dn_ref: Vec<[f64; 2]>,
    /// Physical gradients, same layout.
    dn: Vec<[f64; 2]>,
    jxw: Vec<f64>,
    det_j: Vec<f64>,
    x: Vec<[f64; 2]>,
    /// Whether second derivatives are computed (see [`CellValues::with_hessians`]).
    with_hessians: bool,
    /// Reference second derivatives, same layout (empty unless `with_hessians`).
    d2n_ref: Vec<[[f64; 2]; 2]>,
    /// Physical second derivatives, same layout (empty unless `with_hessians`).
    d2n: Vec<[[f64; 2]; 2]>,
}

impl CellValues {
    /// Values for quadrature exact to polynomial `degree`, without second derivatives.
    pub fn new(degree: usize) -> Self {
        CellValues {
            degree,
            kind: None,
            rule: QuadratureRule {
                points: vec![],
                weights: vec![],
            },
            n_nodes: 0,
            n: vec![],
            dn_ref: vec![],
            dn: vec![],
            jxw: vec![],
            det_j: vec![],
            x: vec![],
            with_hessians: false,
            d2n_ref: vec![],
            d2n: vec![],
        }
    }

    /// As [`CellValues::new`], and [`CellValues::hessians`] gives the physical second
    /// derivatives of the shape functions at each point.
    pub fn with_hessians(degree: usize) -> Self {
        CellValues {
            with_hessians: true,
            ..CellValues::new(degree)
        }
    }

    /// Whether this object computes second derivatives.
    pub fn computes_hessians(&self) -> bool {
        self.with_hessians
    }

    /// The cell kind of the last [`CellValues::reinit`] (`None` before the first).
    pub fn kind(&self) -> Option<CellKind> {
        self.kind
    }

    fn set_kind(&mut self, kind: CellKind) {
        if self.kind == Some(kind) {
            return;
        }
        let el = reference_cell(kind);
        self.rule = el.quadrature(self.degree);
        let nq = self.rule.len();
        let nn = el.n_nodes();
        self.n_nodes = nn;
        self.n.resize(nq * nn, 0.0);
        self.dn_ref.resize(nq * nn, [0.0; 2]);
        self.dn.resize(nq * nn, [0.0; 2]);
        self.jxw.resize(nq, 0.0);
        self.det_j.resize(nq, 0.0);
        self.x.resize(nq, [0.0; 2]);
        if self.with_hessians {
            self.d2n_ref.resize(nq * nn, [[0.0; 2]; 2]);
            self.d2n.resize(nq * nn, [[0.0; 2]; 2]);
        }
        for q in 0..nq {
            let xi = self.rule.points[q];
            el.populate_basis(xi, &mut self.n[q * nn..(q + 1) * nn]);
            el.populate_basis_gradients(xi, &mut self.dn_ref[q * nn..(q + 1) * nn]);
            if self.with_hessians {
                el.populate_basis_hessians(xi, &mut self.d2n_ref[q * nn..(q + 1) * nn]);
            }
        }
        self.kind = Some(kind);
    }

    /// Evaluates everything on the cell of `kind` with node coordinates `coords`.
    ///
    /// Returns an error naming the quadrature point if the Jacobian is not positive
    /// (the cell is inverted or degenerate in the current configuration).
    pub fn reinit(&mut self, kind: CellKind, coords: &[[f64; 2]]) -> Result<()> {
        self.set_kind(kind);
        let nn = self.n_nodes;
        debug_assert_eq!(coords.len(), nn);
        for q in 0..self.rule.len() {
            let dref = &self.dn_ref[q * nn..(q + 1) * nn];
            let nq = &self.n[q * nn..(q + 1) * nn];
            let mut j = [[0.0; 2]; 2]; // j[a][b] = dx_a / dxi_b
            let mut x = [0.0; 2];
            for i in 0..nn {
                for a in 0..2 {
                    x[a] += nq[i] * coords[i][a];
                    for b in 0..2 {
                        j[a][b] += coords[i][a] * dref[i][b];
                    }
                }
            }
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            if det <= 0.0 || !det.is_finite() {
                return Err(FemError::InvalidInput(format!(
                    "non-positive Jacobian {det:.3e} at quadrature point {q} (inverted cell)"
                )));
            }
            let inv = [
                [j[1][1] / det, -j[0][1] / det],
                [-j[1][0] / det, j[0][0] / det],
            ]; // inv[b][a] = dxi_b / dx_a
            let dn = &mut self.dn[q * nn..(q + 1) * nn];
            for i in 0..nn {
                dn[i] = [
                    dref[i][0] * inv[0][0] + dref[i][1] * inv[1][0],
                    dref[i][0] * inv[0][1] + dref[i][1] * inv[1][1],
                ];
            }
            self.det_j[q] = det;
            self.jxw[q] = det * self.rule.weights[q];
            self.x[q] = x;
            if self.with_hessians {
                self.map_hessians(q, coords, inv);
            }
        }
        Ok(())
    }

    /// Physical second derivatives at point `q`. Differentiating
    /// `dN/dxi_a = sum_k dN/dx_k dx_k/dxi_a` once more gives
    /// `H_ref = J^T H J + sum_k dN/dx_k d2x_k/dxi^2`, so
    /// `H = J^-T (H_ref - sum_k dN/dx_k d2x_k/dxi^2) J^-1`; the second term is the
    /// curvature of the isoparametric map (zero on affine cells, not on a
    /// non-parallelogram quad, whose map has a `xi eta` term).
    fn map_hessians(&mut self, q: usize, coords: &[[f64; 2]], inv: [[f64; 2]; 2]) {
        let nn = self.n_nodes;
        let range = q * nn..(q + 1) * nn;
        let href = &self.d2n_ref[range.clone()];
        // d2x_k / dxi_a dxi_b
        let mut xdd = [[[0.0; 2]; 2]; 2];
        for i in 0..nn {
            for k in 0..2 {
                for a in 0..2 {
                    for b in 0..2 {
                        xdd[k][a][b] += coords[i][k] * href[i][a][b];
                    }
                }
            }
        }
        let dn = &self.dn[range.clone()];
        let out = &mut self.d2n[range];
        for i in 0..nn {
            let mut m = href[i];
            for a in 0..2 {
                for b in 0..2 {
                    m[a][b] -= dn[i][0] * xdd[0][a][b] + dn[i][1] * xdd[1][a][b];
                }
            }
            // H[k][l] = sum_ab inv[a][k] m[a][b] inv[b][l], inv[a][k] = dxi_a/dx_k.
            let mut h = [[0.0; 2]; 2];
            for k in 0..2 {
                for l in 0..2 {
                    let mut v = 0.0;
                    for a in 0..2 {
                        for b in 0..2 {
                            v += inv[a][k] * m[a][b] * inv[b][l];
                        }
                    }
                    h[k][l] = v;
                }
            }
            out[i] = h;
        }
    }

    /// Number of quadrature points.
    pub fn n_points(&self) -> usize {
        self.rule.len()
    }
    /// Number of shape functions.
    pub fn n_nodes(&self) -> usize {
        self.n_nodes
    }
    /// Shape-function values at point `q`.
    pub fn basis(&self, q: usize) -> &[f64] {
        &self.n[q * self.n_nodes..(q + 1) * self.n_nodes]
    }
    /// Physical gradients at point `q`.
    pub fn gradients(&self, q: usize) -> &[[f64; 2]] {
        &self.dn[q * self.n_nodes..(q + 1) * self.n_nodes]
    }
    /// Reference gradients at point `q`.
    pub fn reference_gradients(&self, q: usize) -> &[[f64; 2]] {
        &self.dn_ref[q * self.n_nodes..(q + 1) * self.n_nodes]
    }
    /// Physical second derivatives `d2N_i/dx_k dx_l` at point `q` (`[i][k][l]`).
    ///
    /// # Panics
    /// If this object was not created by [`CellValues::with_hessians`] (a programming
    /// error, not an input error).
    pub fn hessians(&self, q: usize) -> &[[[f64; 2]; 2]] {
        assert!(
            self.with_hessians,
            "CellValues::hessians needs CellValues::with_hessians"
        );
        &self.d2n[q * self.n_nodes..(q + 1) * self.n_nodes]
    }
    /// Reference second derivatives at point `q` (same panic as [`CellValues::hessians`]).
    pub fn reference_hessians(&self, q: usize) -> &[[[f64; 2]; 2]] {
        assert!(
            self.with_hessians,
            "CellValues::reference_hessians needs CellValues::with_hessians"
        );
        &self.d2n_ref[q * self.n_nodes..(q + 1) * self.n_nodes]
    }
    /// `det J * w` at point `q`.
    pub fn jxw(&self, q: usize) -> f64 {
        self.jxw[q]
    }
    /// `det J` at point `q`.
    pub fn det_j(&self, q: usize) -> f64 {
        self.det_j[q]
    }
    /// Physical position of point `q`.
    pub fn point(&self, q: usize) -> [f64; 2] {
        self.x[q]
    }
    /// Reference position of point `q`.
    pub fn reference_point(&self, q: usize) -> [f64; 2] {
        self.rule.points[q]
    }
}

/// Shape-function values of one boundary edge at its quadrature points.
#[derive(Debug, Clone)]
pub struct EdgeValues {
    rule: QuadratureRule,
    n_nodes: usize,
    n: Vec<f64>,
    dn_ref: Vec<[f64; 2]>,
    jxw: Vec<f64>,
    x: Vec<[f64; 2]>,
    normal: Vec<[f64; 2]>,
    tangent: Vec<[f64; 2]>,
}

/// Edge values for the boundary edges of a mesh that may mix linear (line2) and
/// quadratic (line3) edges: the kind is chosen by the number of edge nodes.
#[derive(Debug, Clone)]
pub struct BoundaryEdgeValues {
    line2: EdgeValues,
    line3: EdgeValues,
}

impl BoundaryEdgeValues {
    /// Quadrature exact to `linear_degree` on line2 edges, `quadratic_degree` on line3.
    pub fn new(linear_degree: usize, quadratic_degree: usize) -> Self {
        BoundaryEdgeValues {
            line2: EdgeValues::new(EdgeKind::Line2, linear_degree),
            line3: EdgeValues::new(EdgeKind::Line3, quadratic_degree),
        }
    }

    /// Reinitializes on the edge nodes `coords` (2: line2, 3: line3 with the mid node
    /// last) and returns the values.
    pub fn reinit(&mut self, coords: &[[f64; 2]]) -> Result<&EdgeValues> {
        let ev = if coords.len() == 3 {
            &mut self.line3
        } else {
            &mut self.line2
        };
        ev.reinit(coords)?;
        Ok(ev)
    }
}

impl EdgeValues {
    /// Values for `kind` with quadrature exact to `degree`.
    pub fn new(kind: EdgeKind, degree: usize) -> Self {
        let el = reference_edge(kind);
        let rule = el.quadrature(degree);
        let nn = el.n_nodes();
        let nq = rule.len();
        let mut n = vec![0.0; nq * nn];
        let mut dn_ref = vec![[0.0; 2]; nq * nn];
        for q in 0..nq {
            el.populate_basis(rule.points[q], &mut n[q * nn..(q + 1) * nn]);
            el.populate_basis_gradients(rule.points[q], &mut dn_ref[q * nn..(q + 1) * nn]);
        }
        EdgeValues {
            rule,
            n_nodes: nn,
            n,
            dn_ref,
            jxw: vec![0.0; nq],
            x: vec![[0.0; 2]; nq],
            normal: vec![[0.0; 2]; nq],
            tangent: vec![[0.0; 2]; nq],
        }
    }

    /// Evaluates on the edge with node coordinates `coords`, ordered with the domain on
    /// the left, so that the normal `(t_y, -t_x)` points out of the domain.
    pub fn reinit(&mut self, coords: &[[f64; 2]]) -> Result<()> {
        let nn = self.n_nodes;
        for q in 0..self.rule.len() {
            let mut t = [0.0; 2];
            let mut x = [0.0; 2];
            for i in 0..nn {
                for a in 0..2 {
                    t[a] += coords[i][a] * self.dn_ref[q * nn + i][0];
                    x[a] += coords[i][a] * self.n[q * nn + i];
                }
            }
            let len = t[0].hypot(t[1]);
            if len <= 0.0 || !len.is_finite() {
                return Err(FemError::InvalidInput(format!(
                    "edge of zero length at quadrature point {q}"
                )));
            }
            self.jxw[q] = len * self.rule.weights[q];
            self.tangent[q] = [t[0] / len, t[1] / len];
            self.normal[q] = [t[1] / len, -t[0] / len];
            self.x[q] = x;
        }
        Ok(())
    }
    /// Number of quadrature points.
    pub fn n_points(&self) -> usize {
        self.rule.len()
    }
    /// Shape-function values at point `q`.
    pub fn basis(&self, q: usize) -> &[f64] {
        &self.n[q * self.n_nodes..(q + 1) * self.n_nodes]
    }
    /// Reference derivatives at point `q` (first component).
    pub fn reference_gradients(&self, q: usize) -> &[[f64; 2]] {
        &self.dn_ref[q * self.n_nodes..(q + 1) * self.n_nodes]
    }
    /// Length element times weight at point `q`.
    pub fn jxw(&self, q: usize) -> f64 {
        self.jxw[q]
    }
    /// Quadrature weight on the reference edge at point `q`.
    pub fn weight(&self, q: usize) -> f64 {
        self.rule.weights[q]
    }
    /// Physical position of point `q`.
    pub fn point(&self, q: usize) -> [f64; 2] {
        self.x[q]
    }
    /// Outward unit normal at point `q`.
    pub fn normal(&self, q: usize) -> [f64; 2] {
        self.normal[q]
    }
    /// Unit tangent at point `q` (from the edge's first node to its last).
    pub fn tangent(&self, q: usize) -> [f64; 2] {
        self.tangent[q]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_partition_and_gradients(el: &dyn ReferenceElement, pts: &[[f64; 2]]) {
        let nn = el.n_nodes();
        let mut n = vec![0.0; nn];
        let mut g = vec![[0.0; 2]; nn];
        let mut np = vec![0.0; nn];
        let mut nm = vec![0.0; nn];
        for &xi in pts {
            el.populate_basis(xi, &mut n);
            el.populate_basis_gradients(xi, &mut g);
            assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            let sx: f64 = g.iter().map(|v| v[0]).sum();
            assert!(sx.abs() < 1e-14);
            let h = 1e-6;
            for d in 0..2 {
                let mut a = xi;
                let mut b = xi;
                a[d] += h;
                b[d] -= h;
                el.populate_basis(a, &mut np);
                el.populate_basis(b, &mut nm);
                for i in 0..nn {
                    let fd = (np[i] - nm[i]) / (2.0 * h);
                    assert!((fd - g[i][d]).abs() < 1e-8);
                }
            }
        }
    }

    #[test]
    fn shape_functions_partition_unity_and_match_finite_differences() {
        check_partition_and_gradients(&Tri3, &[[0.2, 0.3], [0.6, 0.1]]);
        check_partition_and_gradients(&Quad4, &[[0.2, -0.3], [0.9, 0.7]]);
        check_partition_and_gradients(&Tri6, &[[0.2, 0.3], [0.6, 0.1]]);
        check_partition_and_gradients(&Quad9, &[[0.2, -0.3], [0.9, 0.7]]);
        check_partition_and_gradients(&Line3, &[[0.2, 0.0], [-0.7, 0.0]]);
    }

    /// Second derivatives against central differences of the gradients, and the
    /// Kronecker property at the nodes.
    #[test]
    fn reference_hessians_match_finite_differences_and_nodes_interpolate() {
        let els: [(&dyn ReferenceElement, usize); 6] = [
            (&Tri3, 2),
            (&Quad4, 2),
            (&Tri6, 2),
            (&Quad9, 2),
            (&Line2, 1),
            (&Line3, 1),
        ];
        for (el, dim) in els {
            let nn = el.n_nodes();
            let (mut h, mut gp, mut gm) = (
                vec![[[0.0; 2]; 2]; nn],
                vec![[0.0; 2]; nn],
                vec![[0.0; 2]; nn],
            );
            for xi in [[0.21, 0.33], [0.6, 0.1], [-0.4, 0.05]] {
                el.populate_basis_hessians(xi, &mut h);
                let eps = 1e-5;
                for b in 0..dim {
                    let (mut xp, mut xm) = (xi, xi);
                    xp[b] += eps;
                    xm[b] -= eps;
                    el.populate_basis_gradients(xp, &mut gp);
                    el.populate_basis_gradients(xm, &mut gm);
                    for i in 0..nn {
                        for a in 0..dim {
                            let fd = (gp[i][a] - gm[i][a]) / (2.0 * eps);
                            assert!(
                                (fd - h[i][a][b]).abs() < 1e-8,
                                "node {i} ({a},{b}): {fd} vs {}",
                                h[i][a][b]
                            );
                        }
                    }
                }
            }
            let mut n = vec![0.0; nn];
            for (k, xi) in el.node_points().iter().enumerate() {
                el.populate_basis(*xi, &mut n);
                for (i, v) in n.iter().enumerate() {
                    let d = if i == k { 1.0 } else { 0.0 };
                    assert!((v - d).abs() < 1e-14, "N_{i} at node {k} = {v}");
                }
            }
        }
    }

    /// Physical gradient of shape functions at reference point `xi` (direct inverse).
    fn physical_gradients_at(
        el: &dyn ReferenceElement,
        coords: &[[f64; 2]],
        xi: [f64; 2],
    ) -> Vec<[f64; 2]> {
        let nn = el.n_nodes();
        let mut g = vec![[0.0; 2]; nn];
        el.populate_basis_gradients(xi, &mut g);
        let mut j = [[0.0; 2]; 2];
        for i in 0..nn {
            for a in 0..2 {
                for b in 0..2 {
                    j[a][b] += coords[i][a] * g[i][b];
                }
            }
        }
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        let inv = [
            [j[1][1] / det, -j[0][1] / det],
            [-j[1][0] / det, j[0][0] / det],
        ];
        g.iter()
            .map(|d| {
                [
                    d[0] * inv[0][0] + d[1] * inv[1][0],
                    d[0] * inv[0][1] + d[1] * inv[1][1],
                ]
            })
            .collect()
    }

    /// Physical Hessians of every shape function against finite differences of the
    /// physical gradients (d G / dx = dG/dxi J^-1), independent of the formula in
    /// `map_hessians`; on curved and distorted cells, where the map-curvature term
    /// matters.
    fn check_hessians_fd(kind: CellKind, coords: &[[f64; 2]]) {
        let el = reference_cell(kind);
        let mut cv = CellValues::with_hessians(4);
        cv.reinit(kind, coords).unwrap();
        let nn = el.n_nodes();
        let mut scale: f64 = 0.0;
        let mut err: f64 = 0.0;
        for q in 0..cv.n_points() {
            let xi = cv.reference_point(q);
            let g0 = physical_gradients_at(el, coords, xi);
            for (i, g) in cv.gradients(q).iter().enumerate() {
                assert!((g[0] - g0[i][0]).abs() + (g[1] - g0[i][1]).abs() < 1e-10);
            }
            let eps = 1e-6;
            let mut dg = vec![[[0.0; 2]; 2]; nn]; // dg[i][a][b] = d G_ia / d xi_b
            for b in 0..2 {
                let (mut xp, mut xm) = (xi, xi);
                xp[b] += eps;
                xm[b] -= eps;
                let (gp, gm) = (
                    physical_gradients_at(el, coords, xp),
                    physical_gradients_at(el, coords, xm),
                );
                for i in 0..nn {
                    for a in 0..2 {
                        dg[i][a][b] = (gp[i][a] - gm[i][a]) / (2.0 * eps);
                    }
                }
            }
            // inverse Jacobian at xi
            let mut gr = vec![[0.0; 2]; nn];
            el.populate_basis_gradients(xi, &mut gr);
            let mut j = [[0.0; 2]; 2];
            for i in 0..nn {
                for a in 0..2 {
                    for b in 0..2 {
                        j[a][b] += coords[i][a] * gr[i][b];
                    }
                }
            }
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            let inv = [
                [j[1][1] / det, -j[0][1] / det],
                [-j[1][0] / det, j[0][0] / det],
            ];
            let h = cv.hessians(q);
            for i in 0..nn {
                for a in 0..2 {
                    for l in 0..2 {
                        let fd = dg[i][a][0] * inv[0][l] + dg[i][a][1] * inv[1][l];
                        err = err.max((fd - h[i][a][l]).abs());
                        scale = scale.max(h[i][a][l].abs());
                    }
                }
                assert!((h[i][0][1] - h[i][1][0]).abs() <= 1e-12 * scale.max(1.0));
            }
        }
        assert!(
            err <= 1e-6 * scale.max(1.0),
            "{kind:?}: Hessian error {err:.3e} (scale {scale:.3e})"
        );
    }

    /// A distorted (non-parallelogram) quad, and its straight-sided quadratic versions.
    const QUAD: [[f64; 2]; 4] = [[0.0, 0.0], [2.0, 0.1], [2.3, 1.7], [-0.2, 1.2]];
    const TRI: [[f64; 2]; 3] = [[0.1, -0.2], [1.7, 0.3], [0.4, 1.3]];

    fn mid(p: [f64; 2], q: [f64; 2]) -> [f64; 2] {
        [0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])]
    }

    fn straight_quad9() -> Vec<[f64; 2]> {
        let c = QUAD;
        let mut v = c.to_vec();
        for k in 0..4 {
            v.push(mid(c[k], c[(k + 1) % 4]));
        }
        v.push([
            0.25 * (c[0][0] + c[1][0] + c[2][0] + c[3][0]),
            0.25 * (c[0][1] + c[1][1] + c[2][1] + c[3][1]),
        ]);
        v
    }

    fn straight_tri6() -> Vec<[f64; 2]> {
        let c = TRI;
        let mut v = c.to_vec();
        for k in 0..3 {
            v.push(mid(c[k], c[(k + 1) % 3]));
        }
        v
    }

    #[test]
    fn physical_hessians_match_finite_differences_on_distorted_and_curved_cells() {
        check_hessians_fd(CellKind::Quad4, &QUAD);
        check_hessians_fd(CellKind::Tri3, &TRI);
        check_hessians_fd(CellKind::Tri6, &straight_tri6());
        check_hessians_fd(CellKind::Quad9, &straight_quad9());
        // Curved: mid nodes and centre moved off their straight places.
        let mut t = straight_tri6();
        t[4][0] += 0.15;
        t[3][1] -= 0.1;
        check_hessians_fd(CellKind::Tri6, &t);
        let mut q = straight_quad9();
        q[5][0] += 0.2;
        q[8] = [q[8][0] + 0.1, q[8][1] - 0.05];
        check_hessians_fd(CellKind::Quad9, &q);
    }

    /// A function with its exact gradient and Hessian.
    type Exact = fn([f64; 2]) -> (f64, [f64; 2], [[f64; 2]; 2]);

    /// f = c0 + c1 x + c2 y + c3 x^2 + c4 x y + c5 y^2 and its exact derivatives.
    fn quadratic_poly(x: [f64; 2]) -> (f64, [f64; 2], [[f64; 2]; 2]) {
        let c = [0.3, -1.2, 0.7, 2.1, -0.9, 1.4];
        (
            c[0] + c[1] * x[0]
                + c[2] * x[1]
                + c[3] * x[0] * x[0]
                + c[4] * x[0] * x[1]
                + c[5] * x[1] * x[1],
            [
                c[1] + 2.0 * c[3] * x[0] + c[4] * x[1],
                c[2] + c[4] * x[0] + 2.0 * c[5] * x[1],
            ],
            [[2.0 * c[3], c[4]], [c[4], 2.0 * c[5]]],
        )
    }

    /// Interpolates `f` at the nodes and compares value, gradient and Hessian at the
    /// quadrature points; returns the largest error.
    fn interpolation_error(kind: CellKind, coords: &[[f64; 2]], f: Exact) -> f64 {
        let mut cv = CellValues::with_hessians(5);
        cv.reinit(kind, coords).unwrap();
        let fv: Vec<f64> = coords.iter().map(|p| f(*p).0).collect();
        let mut err: f64 = 0.0;
        for q in 0..cv.n_points() {
            let (v, g, h) = f(cv.point(q));
            let (nb, gb, hb) = (cv.basis(q), cv.gradients(q), cv.hessians(q));
            let mut vh = 0.0;
            let mut gh = [0.0; 2];
            let mut hh = [[0.0; 2]; 2];
            for i in 0..fv.len() {
                vh += fv[i] * nb[i];
                for a in 0..2 {
                    gh[a] += fv[i] * gb[i][a];
                    for b in 0..2 {
                        hh[a][b] += fv[i] * hb[i][a][b];
                    }
                }
            }
            err = err.max((vh - v).abs());
            for a in 0..2 {
                err = err.max((gh[a] - g[a]).abs());
                for b in 0..2 {
                    err = err.max((hh[a][b] - h[a][b]).abs());
                }
            }
        }
        err
    }

    #[test]
    fn quadratic_cells_reproduce_quadratic_polynomials_to_round_off() {
        let e6 = interpolation_error(CellKind::Tri6, &straight_tri6(), quadratic_poly);
        let e9 = interpolation_error(CellKind::Quad9, &straight_quad9(), quadratic_poly);
        println!("quadratic polynomial: tri6 error {e6:.3e}, quad9 error {e9:.3e}");
        assert!(e6 < 1e-12 && e9 < 1e-12, "{e6:.3e} {e9:.3e}");
        // Linear functions on curved cells (isoparametric: x and y are in the space).
        let linear = |x: [f64; 2]| (1.0 + 2.0 * x[0] - 3.0 * x[1], [2.0, -3.0], [[0.0; 2]; 2]);
        let mut q = straight_quad9();
        q[6][1] += 0.2;
        q[8][0] += 0.1;
        let ec = interpolation_error(CellKind::Quad9, &q, linear);
        assert!(ec < 1e-12, "curved quad9, linear function: {ec:.3e}");
    }

    /// The bilinear map of a distorted quad4 has a `xi eta` term: the Hessian of the
    /// FE function `x` (exactly represented) vanishes only with the curvature term,
    /// and that of the reference-bilinear function `N_0 - N_1 + N_2 - N_3` follows the
    /// finite-difference check above.
    #[test]
    fn distorted_quad4_hessians_include_the_map_curvature() {
        let linear = |x: [f64; 2]| (0.5 - x[0] + 4.0 * x[1], [-1.0, 4.0], [[0.0; 2]; 2]);
        let e = interpolation_error(CellKind::Quad4, &QUAD, linear);
        assert!(e < 1e-12, "{e:.3e}");
        let mut cv = CellValues::with_hessians(2);
        cv.reinit(CellKind::Quad4, &QUAD).unwrap();
        // Without the correction the Hessian of x would be J^-T (sum x_i H_ref_i) J^-1 != 0.
        let href = cv.reference_hessians(0);
        let mixed: f64 = (0..4).map(|i| QUAD[i][0] * href[i][0][1]).sum();
        assert!(
            mixed.abs() > 0.1,
            "the test cell must be a non-parallelogram"
        );
    }

    #[test]
    fn quadratic_cell_areas_by_quadrature() {
        let mut cv = CellValues::new(4);
        let area = |cv: &CellValues| (0..cv.n_points()).map(|q| cv.jxw(q)).sum::<f64>();
        let shoelace = |c: &[[f64; 2]]| {
            let n = c.len();
            0.5 * (0..n)
                .map(|i| c[i][0] * c[(i + 1) % n][1] - c[(i + 1) % n][0] * c[i][1])
                .sum::<f64>()
        };
        cv.reinit(CellKind::Quad9, &straight_quad9()).unwrap();
        assert!((area(&cv) - shoelace(&QUAD)).abs() < 1e-13);
        cv.reinit(CellKind::Tri6, &straight_tri6()).unwrap();
        assert!((area(&cv) - shoelace(&TRI)).abs() < 1e-13);
        // A bulged edge: the mid node of edge 0 moved out by s along the outward normal
        // adds the parabolic segment 2/3 * chord * s.
        let mut t = straight_tri6();
        let (p, q) = (TRI[0], TRI[1]);
        let chord = (q[0] - p[0]).hypot(q[1] - p[1]);
        let nrm = [(q[1] - p[1]) / chord, -(q[0] - p[0]) / chord];
        let s = 0.1;
        t[3] = [t[3][0] + s * nrm[0], t[3][1] + s * nrm[1]];
        cv.reinit(CellKind::Tri6, &t).unwrap();
        let expect = shoelace(&TRI) + 2.0 / 3.0 * chord * s;
        assert!(
            (area(&cv) - expect).abs() < 1e-13,
            "{} vs {expect}",
            area(&cv)
        );
        // Line3 (ends, then middle): length and outward normal of a straight edge, and
        // the integral of x^2 along it (degree 2, exact with a degree-2 rule).
        let mut ev = EdgeValues::new(EdgeKind::Line3, 2);
        ev.reinit(&[[0.0, 0.0], [2.0, 0.0], [1.0, 0.0]]).unwrap();
        let len: f64 = (0..ev.n_points()).map(|q| ev.jxw(q)).sum();
        let x2: f64 = (0..ev.n_points())
            .map(|q| ev.point(q)[0].powi(2) * ev.jxw(q))
            .sum();
        assert!((len - 2.0).abs() < 1e-14 && (x2 - 8.0 / 3.0).abs() < 1e-14);
        assert!((ev.normal(0)[1] + 1.0).abs() < 1e-14);
    }

    #[test]
    fn cell_values_reproduce_area_and_linear_gradients() {
        let coords = [[0.0, 0.0], [2.0, 0.1], [2.3, 1.7], [-0.2, 1.2]];
        let mut cv = CellValues::new(2);
        cv.reinit(CellKind::Quad4, &coords).unwrap();
        let area: f64 = (0..cv.n_points()).map(|q| cv.jxw(q)).sum();
        // shoelace
        let mut a = 0.0;
        for i in 0..4 {
            let (p, r) = (coords[i], coords[(i + 1) % 4]);
            a += p[0] * r[1] - r[0] * p[1];
        }
        assert!((area - 0.5 * a).abs() < 1e-13);
        // gradient of f = 3x - 2y interpolated exactly
        let f: Vec<f64> = coords.iter().map(|p| 3.0 * p[0] - 2.0 * p[1]).collect();
        for q in 0..cv.n_points() {
            let g = cv.gradients(q);
            let gx: f64 = (0..4).map(|i| f[i] * g[i][0]).sum();
            let gy: f64 = (0..4).map(|i| f[i] * g[i][1]).sum();
            assert!((gx - 3.0).abs() < 1e-12 && (gy + 2.0).abs() < 1e-12);
        }
    }

    #[test]
    fn inverted_cell_is_reported() {
        let coords = [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]];
        let mut cv = CellValues::new(1);
        assert!(cv.reinit(CellKind::Tri3, &coords).is_err());
    }

    #[test]
    fn edge_normal_points_outward() {
        let mut ev = EdgeValues::new(EdgeKind::Line2, 2);
        // bottom edge of the unit square traversed left to right: outward normal is -y
        ev.reinit(&[[0.0, 0.0], [2.0, 0.0]]).unwrap();
        let len: f64 = (0..ev.n_points()).map(|q| ev.jxw(q)).sum();
        assert!((len - 2.0).abs() < 1e-14);
        assert!((ev.normal(0)[1] + 1.0).abs() < 1e-14);
    }
}
