//! Reference elements and their values on physical cells.
//!
//! A [`ReferenceElement`] fills caller buffers with shape-function values and
//! reference gradients at a point; it allocates nothing. [`CellValues`] and
//! [`EdgeValues`] map those to a physical cell or edge at every quadrature
//! point (values, physical gradients, `det J * w`, points, normals), reusing
//! their buffers from cell to cell. Assembly code sees only these two types,
//! so quadratic elements (tri6, quad9) slot in by adding a `ReferenceElement`
//! and a `CellKind`.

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
    fn quadrature(&self, degree: usize) -> QuadratureRule {
        line_rule(degree)
    }
    fn order(&self) -> usize {
        1
    }
}

/// The reference element of a cell kind.
pub fn reference_cell(kind: CellKind) -> &'static dyn ReferenceElement {
    match kind {
        CellKind::Tri3 => &Tri3,
        CellKind::Quad4 => &Quad4,
    }
}

/// The reference element of an edge kind.
pub fn reference_edge(kind: EdgeKind) -> &'static dyn ReferenceElement {
    match kind {
        EdgeKind::Line2 => &Line2,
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
}

impl CellValues {
    /// Values for quadrature exact to polynomial `degree`.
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
        }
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
        for q in 0..nq {
            let xi = self.rule.points[q];
            el.populate_basis(xi, &mut self.n[q * nn..(q + 1) * nn]);
            el.populate_basis_gradients(xi, &mut self.dn_ref[q * nn..(q + 1) * nn]);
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
        }
        Ok(())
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
