//! Plane-curve and structured-mesh tools shared by the fold and airway meshers.
//!
//! Curves are chains of straight segments and circular arcs ([`Seg`]) evaluated
//! by arc length, so that node distributions can be laid along them exactly.
//! [`graded_params`] spaces nodes geometrically from a prescribed first size;
//! [`tfi_patch`] fills a four-sided patch by transfinite interpolation of its
//! boundary node rows; [`MeshBuilder`] collects quads, fuses nodes that coincide
//! (so patches sharing a side share nodes) and makes every cell counter-clockwise.

use crate::error::{PhonationError, Result};
use std::collections::HashMap;
use voxrs_fem::mesh::{CellKind, Mesh};

/// A piece of a plane curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Seg {
    /// Straight segment from `a` to `b` (metres).
    Line { a: [f64; 2], b: [f64; 2] },
    /// Circular arc about `center` of `radius` from angle `phi0` to `phi1` (radians;
    /// `phi1 > phi0` runs counter-clockwise).
    Arc {
        center: [f64; 2],
        radius: f64,
        phi0: f64,
        phi1: f64,
    },
}

impl Seg {
    /// Length (m).
    pub fn length(&self) -> f64 {
        match *self {
            Seg::Line { a, b } => (b[0] - a[0]).hypot(b[1] - a[1]),
            Seg::Arc {
                radius, phi0, phi1, ..
            } => radius * (phi1 - phi0).abs(),
        }
    }
    /// Point at fraction `t` in [0, 1] of the length.
    pub fn point(&self, t: f64) -> [f64; 2] {
        match *self {
            Seg::Line { a, b } => [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])],
            Seg::Arc {
                center,
                radius,
                phi0,
                phi1,
            } => {
                let phi = phi0 + t * (phi1 - phi0);
                [
                    center[0] + radius * phi.cos(),
                    center[1] + radius * phi.sin(),
                ]
            }
        }
    }
    /// Start point.
    pub fn start(&self) -> [f64; 2] {
        self.point(0.0)
    }
    /// End point.
    pub fn end(&self) -> [f64; 2] {
        self.point(1.0)
    }
}

/// A chain of segments, each starting where the previous ends.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Curve {
    pub segs: Vec<Seg>,
}

impl Curve {
    /// A curve of the given segments (zero-length segments are dropped).
    pub fn new(segs: Vec<Seg>) -> Self {
        Curve {
            segs: segs.into_iter().filter(|s| s.length() > 1e-15).collect(),
        }
    }
    /// Total length (m).
    pub fn length(&self) -> f64 {
        self.segs.iter().map(Seg::length).sum()
    }
    /// Point at arc length `s` (clamped to the curve).
    pub fn point_at(&self, s: f64) -> [f64; 2] {
        let mut rest = s.max(0.0);
        for seg in &self.segs {
            let l = seg.length();
            if rest <= l {
                return seg.point(if l > 0.0 { rest / l } else { 0.0 });
            }
            rest -= l;
        }
        self.segs.last().map(|s| s.end()).unwrap_or([0.0, 0.0])
    }
    /// Points at the fractions `params` (each in [0, 1]) of the length.
    pub fn points(&self, params: &[f64]) -> Vec<[f64; 2]> {
        let l = self.length();
        params.iter().map(|&t| self.point_at(t * l)).collect()
    }
    /// Start point.
    pub fn start(&self) -> [f64; 2] {
        self.segs.first().map(|s| s.start()).unwrap_or([0.0, 0.0])
    }
    /// End point.
    pub fn end(&self) -> [f64; 2] {
        self.segs.last().map(|s| s.end()).unwrap_or([0.0, 0.0])
    }
}

/// `n + 1` parameters in [0, 1] for `n` edges on a curve of `length`, the first edge
/// `first` long and the following ones growing (or shrinking) geometrically.
///
/// The ratio `r` solves `first (r^n - 1) / (r - 1) = length` by bisection. A `first`
/// of `length / n` gives uniform spacing.
pub fn graded_params(n: usize, length: f64, first: f64) -> Vec<f64> {
    let n = n.max(1);
    let target = length / first.max(1e-300);
    let sum = |r: f64| {
        if (r - 1.0).abs() < 1e-12 {
            n as f64
        } else {
            (r.powi(n as i32) - 1.0) / (r - 1.0)
        }
    };
    let (mut lo, mut hi) = (1e-3_f64, 1e3_f64);
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if sum(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let r = (lo * hi).sqrt();
    let mut t = Vec::with_capacity(n + 1);
    let mut acc = 0.0;
    let mut h = 1.0;
    t.push(0.0);
    for _ in 0..n {
        acc += h;
        h *= r;
        t.push(acc);
    }
    let total = acc;
    t.iter_mut().for_each(|v| *v /= total);
    t[n] = 1.0;
    t
}

/// Node parameters along a curve of arc length `length` from a size field: the
/// local edge length is
///
/// `h(s) = min( h_first + g s,  min_s' [ target(s') + g |s - s'| ] )`,
///
/// the `target` size limited to grow by at most `grade` (`g`, edge length per unit
/// length: neighbouring edges differ by a factor of about `1 + g`) from `h_first` at
/// `s = 0` and from every place where the target is small. The nodes sit where
/// `F(s) = int_0^s ds / h` takes the values `k F(L) / n`, `n = max(1, round F(L))`, so
/// edges follow `h` up to a uniform factor. `target` is sampled at `samples + 1`
/// points. Returns the parameters `s / L` in [0, 1].
pub fn size_field_params(
    length: f64,
    h_first: f64,
    grade: f64,
    samples: usize,
    target: impl Fn(f64) -> f64,
) -> Vec<f64> {
    let n_s = samples.max(2);
    let ds = length / n_s as f64;
    let mut h: Vec<f64> = (0..=n_s)
        .map(|i| target(i as f64 * ds).max(1e-300))
        .collect();
    h[0] = h[0].min(h_first);
    // Two sweeps give the Lipschitz envelope min_s' (h(s') + g |s - s'|).
    for i in 1..=n_s {
        h[i] = h[i].min(h[i - 1] + grade * ds);
    }
    for i in (0..n_s).rev() {
        h[i] = h[i].min(h[i + 1] + grade * ds);
    }
    let mut f = vec![0.0; n_s + 1];
    for i in 1..=n_s {
        f[i] = f[i - 1] + 0.5 * ds * (1.0 / h[i - 1] + 1.0 / h[i]);
    }
    let total = f[n_s];
    let n = (total.round() as usize).max(1);
    let mut t = Vec::with_capacity(n + 1);
    t.push(0.0);
    let mut j = 1;
    for k in 1..n {
        let v = total * k as f64 / n as f64;
        while j < n_s && f[j] < v {
            j += 1;
        }
        let w = (v - f[j - 1]) / (f[j] - f[j - 1]).max(1e-300);
        t.push(((j - 1) as f64 + w.clamp(0.0, 1.0)) / n_s as f64);
    }
    t.push(1.0);
    t
}

/// Number of edges of a geometric grading from `first` to about `last` over `length`.
pub fn graded_count(length: f64, first: f64, last: f64) -> usize {
    if last <= first * 1.0001 {
        return (length / first).ceil().max(1.0) as usize;
    }
    // Geometric sum from first to last: length = (last r - first) / (r - 1).
    let r = (length - first) / (length - last).max(1e-300);
    if r <= 1.0 {
        return (length / first).ceil().max(1.0) as usize;
    }
    ((last / first).ln() / r.ln()).round().max(1.0) as usize
}

/// Reverses a parameter list: fine at the end instead of the start.
pub fn reversed_params(t: &[f64]) -> Vec<f64> {
    t.iter().rev().map(|v| 1.0 - v).collect()
}

fn lerp(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

fn cumulative(points: &[[f64; 2]]) -> Vec<f64> {
    let mut s = vec![0.0; points.len()];
    for i in 1..points.len() {
        s[i] = s[i - 1] + (points[i][0] - points[i - 1][0]).hypot(points[i][1] - points[i - 1][1]);
    }
    let total = s[points.len() - 1].max(1e-300);
    s.iter_mut().for_each(|v| *v /= total);
    s
}

/// Transfinite interpolation of a four-sided patch.
///
/// `bottom` and `top` run from the left side to the right side (`nx + 1` points each);
/// `left` and `right` run from the bottom to the top (`ny + 1` points each); corners
/// are shared. Returns the grid `g[j][i]` (`j` from bottom to top). The interior
/// parameters blend the normalized arc lengths of opposite sides, so graded sides give
/// graded interiors (Gordon–Hall with arc-length parameters).
pub fn tfi_patch(
    bottom: &[[f64; 2]],
    top: &[[f64; 2]],
    left: &[[f64; 2]],
    right: &[[f64; 2]],
) -> Vec<Vec<[f64; 2]>> {
    let nx = bottom.len() - 1;
    let ny = left.len() - 1;
    let (sb, st, sl, sr) = (
        cumulative(bottom),
        cumulative(top),
        cumulative(left),
        cumulative(right),
    );
    let (p00, p10, p01, p11) = (bottom[0], bottom[nx], top[0], top[nx]);
    let mut g = vec![vec![[0.0; 2]; nx + 1]; ny + 1];
    for j in 0..=ny {
        for i in 0..=nx {
            let p = if j == 0 {
                bottom[i]
            } else if j == ny {
                top[i]
            } else if i == 0 {
                left[j]
            } else if i == nx {
                right[j]
            } else {
                // Solve xi = (1-eta) sb + eta st, eta = (1-xi) sl + xi sr (linear, exact).
                let (a0, a1) = (sb[i], st[i] - sb[i]);
                let (b0, b1) = (sl[j], sr[j] - sl[j]);
                let xi = (a0 + a1 * b0) / (1.0 - a1 * b1);
                let eta = b0 + b1 * xi;
                let mut q = [0.0; 2];
                for d in 0..2 {
                    q[d] = (1.0 - eta) * bottom[i][d]
                        + eta * top[i][d]
                        + (1.0 - xi) * left[j][d]
                        + xi * right[j][d]
                        - ((1.0 - xi) * (1.0 - eta) * p00[d]
                            + xi * (1.0 - eta) * p10[d]
                            + (1.0 - xi) * eta * p01[d]
                            + xi * eta * p11[d]);
                }
                q
            };
            g[j][i] = p;
        }
    }
    g
}

/// Smooths the interior nodes of a structured grid `g[j][i]` by Winslow (elliptic)
/// iterations, boundary nodes fixed. The elliptic generator's grid lines cannot
/// cross in the limit, so it untangles the folds transfinite interpolation leaves
/// near strongly curved sides. The weights are frozen per sweep (Jacobi-like
/// Gauss–Seidel sweeps); `iterations` sweeps are done.
pub fn winslow_smooth(g: &mut [Vec<[f64; 2]>], iterations: usize) {
    let ny = g.len();
    if ny < 3 {
        return;
    }
    for _ in 0..iterations {
        for j in 1..ny - 1 {
            let nx = g[j].len();
            // Only rows between rows of the same length (no transition rows).
            if g[j - 1].len() != nx || g[j + 1].len() != nx {
                continue;
            }
            for i in 1..nx - 1 {
                let (e, w, n, s) = (g[j][i + 1], g[j][i - 1], g[j + 1][i], g[j - 1][i]);
                let (ne, nw, se, sw) = (
                    g[j + 1][i + 1],
                    g[j + 1][i - 1],
                    g[j - 1][i + 1],
                    g[j - 1][i - 1],
                );
                let xi = [(e[0] - w[0]) / 2.0, (e[1] - w[1]) / 2.0];
                let eta = [(n[0] - s[0]) / 2.0, (n[1] - s[1]) / 2.0];
                let alpha = eta[0] * eta[0] + eta[1] * eta[1];
                let beta = xi[0] * eta[0] + xi[1] * eta[1];
                let gamma = xi[0] * xi[0] + xi[1] * xi[1];
                let den = 2.0 * (alpha + gamma);
                if den <= 0.0 {
                    continue;
                }
                let mut q = [0.0; 2];
                for d in 0..2 {
                    q[d] = (alpha * (e[d] + w[d]) + gamma * (n[d] + s[d])
                        - 0.5 * beta * (ne[d] - nw[d] - se[d] + sw[d]))
                        / den;
                }
                g[j][i] = q;
            }
        }
    }
}

/// Whether every cell of a structured grid is strictly convex and counter-clockwise
/// (with `i` to the right and `j` up) or every one clockwise.
pub fn grid_is_valid(g: &[Vec<[f64; 2]>]) -> bool {
    let mut sign = 0.0;
    for j in 0..g.len().saturating_sub(1) {
        if g[j].len() != g[j + 1].len() {
            continue;
        }
        for i in 0..g[j].len().saturating_sub(1) {
            let q = [g[j][i], g[j][i + 1], g[j + 1][i + 1], g[j + 1][i]];
            for c in 0..4 {
                let (a, b, cc) = (q[(c + 3) % 4], q[c], q[(c + 1) % 4]);
                let cr = (cc[0] - b[0]) * (a[1] - b[1]) - (cc[1] - b[1]) * (a[0] - b[0]);
                if sign == 0.0 {
                    sign = cr.signum();
                }
                if cr * sign <= 0.0 {
                    return false;
                }
            }
        }
    }
    true
}

/// Doubles the cells along every row of `g` from row `from` on (towards the end if
/// `towards_end`, else towards row 0), by inserting the midpoint of each row edge.
pub fn double_columns(g: &mut [Vec<[f64; 2]>], from: usize, towards_end: bool) {
    let n = g.len();
    let rows: Vec<usize> = if towards_end {
        (from..n).collect()
    } else {
        (0..=from.min(n - 1)).collect()
    };
    for j in rows {
        let r = &g[j];
        let mut out = Vec::with_capacity(2 * r.len() - 1);
        for i in 0..r.len() - 1 {
            out.push(r[i]);
            out.push([0.5 * (r[i][0] + r[i + 1][0]), 0.5 * (r[i][1] + r[i + 1][1])]);
        }
        out.push(r[r.len() - 1]);
        g[j] = out;
    }
}

/// Rows between two node rows of equal length, by linear interpolation at `params`
/// (`params[0] = 0` gives `a`, the last `= 1` gives `b`).
pub fn ruled_rows(a: &[[f64; 2]], b: &[[f64; 2]], params: &[f64]) -> Vec<Vec<[f64; 2]>> {
    params
        .iter()
        .map(|&t| a.iter().zip(b).map(|(p, q)| lerp(*p, *q, t)).collect())
        .collect()
}

/// Collects quads from structured grids into one [`Mesh`], fusing coincident nodes.
#[derive(Debug, Default)]
pub struct MeshBuilder {
    nodes: Vec<[f64; 2]>,
    index: HashMap<(i64, i64), usize>,
    cells: Vec<(CellKind, Vec<usize>)>,
    regions: Vec<u32>,
}

/// Node positions closer than this (m) are the same node.
const FUSE: f64 = 1e-11;

impl MeshBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }
    fn key(p: [f64; 2]) -> (i64, i64) {
        ((p[0] / FUSE).round() as i64, (p[1] / FUSE).round() as i64)
    }
    /// The index of the node at `p`, created if no node lies within the fusing tolerance.
    pub fn node(&mut self, p: [f64; 2]) -> usize {
        let (kx, ky) = Self::key(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                if let Some(&i) = self.index.get(&(kx + dx, ky + dy)) {
                    let q = self.nodes[i];
                    if (q[0] - p[0]).hypot(q[1] - p[1]) <= FUSE {
                        return i;
                    }
                }
            }
        }
        self.nodes.push(p);
        self.index.insert((kx, ky), self.nodes.len() - 1);
        self.nodes.len() - 1
    }
    /// The index of an existing node at `p`, if any.
    pub fn find(&self, p: [f64; 2]) -> Option<usize> {
        let (kx, ky) = Self::key(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                if let Some(&i) = self.index.get(&(kx + dx, ky + dy)) {
                    let q = self.nodes[i];
                    if (q[0] - p[0]).hypot(q[1] - p[1]) <= FUSE {
                        return Some(i);
                    }
                }
            }
        }
        None
    }
    /// Adds the cells of grid `g[j][i]` in `region`; returns the node index grid.
    ///
    /// Consecutive rows have the same number of nodes (quads), or one has `2n - 1`
    /// nodes where the other has `n` (a 1:2 transition: per coarse edge one quad and
    /// one triangle).
    pub fn add_grid(&mut self, g: &[Vec<[f64; 2]>], region: u32) -> Vec<Vec<usize>> {
        let ids: Vec<Vec<usize>> = g
            .iter()
            .map(|row| row.iter().map(|&p| self.node(p)).collect())
            .collect();
        for j in 0..ids.len().saturating_sub(1) {
            let (lo, hi) = (&ids[j], &ids[j + 1]);
            if lo.len() == hi.len() {
                for i in 0..lo.len() - 1 {
                    self.add_quad([lo[i], lo[i + 1], hi[i + 1], hi[i]], region);
                }
            } else {
                let (coarse, fine) = if hi.len() > lo.len() {
                    (lo, hi)
                } else {
                    (hi, lo)
                };
                for i in 0..coarse.len() - 1 {
                    let (c0, c1) = (coarse[i], coarse[i + 1]);
                    let (f0, f1, f2) = (fine[2 * i], fine[2 * i + 1], fine[2 * i + 2]);
                    self.add_quad([c0, c1, f2, f1], region);
                    self.add_quad([c0, f1, f0, f0], region);
                }
            }
        }
        ids
    }
    /// Adds a quad, reordering it counter-clockwise. A quad with two corners fused
    /// (a collapsed side) becomes a triangle; one with less than three distinct
    /// corners covers no area and is skipped.
    pub fn add_quad(&mut self, q: [usize; 4], region: u32) {
        let mut v: Vec<usize> = Vec::with_capacity(4);
        for &n in &q {
            if !v.contains(&n) {
                v.push(n);
            }
        }
        if v.len() < 3 {
            return;
        }
        let mut a = 0.0;
        for k in 0..v.len() {
            let p = self.nodes[v[k]];
            let r = self.nodes[v[(k + 1) % v.len()]];
            a += p[0] * r[1] - r[0] * p[1];
        }
        if a.abs() < 1e-24 {
            return;
        }
        if a < 0.0 {
            v[1..].reverse();
        }
        let kind = if v.len() == 4 {
            CellKind::Quad4
        } else {
            CellKind::Tri3
        };
        self.cells.push((kind, v));
        self.regions.push(region);
    }
    /// Node coordinates so far.
    pub fn nodes(&self) -> &[[f64; 2]] {
        &self.nodes
    }
    /// Builds the validated mesh.
    pub fn build(self) -> Result<Mesh> {
        Mesh::new(self.nodes, &self.cells, self.regions).map_err(PhonationError::from)
    }
}

/// Consecutive node pairs of a node row (the edges along it; fused pairs skipped).
pub fn row_edges(ids: &[usize]) -> Vec<[usize; 2]> {
    ids.windows(2)
        .filter(|w| w[0] != w[1])
        .map(|w| [w[0], w[1]])
        .collect()
}

/// Node indices of `points` in a finished mesh (each must exist within `tol`).
pub fn locate_nodes(mesh: &Mesh, points: &[[f64; 2]], tol: f64) -> Result<Vec<usize>> {
    let mut index: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    let cell = tol.max(1e-15);
    let key = |p: [f64; 2]| ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64);
    for (i, p) in mesh.nodes().iter().enumerate() {
        index.entry(key(*p)).or_default().push(i);
    }
    points
        .iter()
        .map(|&p| {
            let (kx, ky) = key(p);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    if let Some(l) = index.get(&(kx + dx, ky + dy)) {
                        for &i in l {
                            let q = mesh.node(i);
                            if (q[0] - p[0]).hypot(q[1] - p[1]) <= tol {
                                return Ok(i);
                            }
                        }
                    }
                }
            }
            Err(PhonationError::Geometry(format!(
                "no mesh node at ({:.6e}, {:.6e}) m",
                p[0], p[1]
            )))
        })
        .collect()
}

#[cfg(test)]
mod tests {

    /// The size field: edges follow the target up to the rounding factor, neighbours
    /// differ by about the grade, and a narrow place pulls the sizes down around it.
    #[test]
    fn size_field_edges_follow_a_graded_target() {
        let l = 200.0;
        // Target 5 everywhere except a narrow place of size 0.1 at s = 60.
        let target = |s: f64| if (s - 60.0).abs() < 1.0 { 0.1 } else { 5.0 };
        let t = size_field_params(l, 0.2, 0.1, 20_000, target);
        assert_eq!(t[0], 0.0);
        assert_eq!(t[t.len() - 1], 1.0);
        let h: Vec<f64> = t.windows(2).map(|w| (w[1] - w[0]) * l).collect();
        assert!(h.iter().all(|&x| x > 0.0));
        // First edge about h_first, none above the target (5 % rounding slack).
        assert!((h[0] - 0.2).abs() < 0.03, "{}", h[0]);
        assert!(h.iter().all(|&x| x <= 5.0 * 1.05), "{h:?}");
        // Neighbouring edges differ by at most ~ (1 + grade).
        for w in h.windows(2) {
            let r = w[1] / w[0];
            assert!(r < 1.12 && r > 1.0 / 1.12, "ratio {r}");
        }
        // Near s = 60 the edges are about 0.1; 50 beyond it they reach 5 again.
        let mid = t.iter().position(|&v| v * l >= 60.0).unwrap();
        assert!(h[mid] < 0.15, "{}", h[mid]);
        assert!(h.iter().cloned().fold(0.0, f64::max) > 4.5);
    }
    use super::*;

    #[test]
    fn graded_params_hit_first_size_and_length() {
        let t = graded_params(20, 0.01, 1e-4);
        assert_eq!(t.len(), 21);
        assert!((t[1] * 0.01 - 1e-4).abs() < 1e-9);
        assert!((t[20] - 1.0).abs() < 1e-15);
        assert!(t.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn tfi_of_a_rectangle_is_the_structured_grid() {
        let b: Vec<[f64; 2]> = (0..=4).map(|i| [i as f64, 0.0]).collect();
        let t: Vec<[f64; 2]> = (0..=4).map(|i| [i as f64, 2.0]).collect();
        let l: Vec<[f64; 2]> = (0..=2).map(|j| [0.0, j as f64]).collect();
        let r: Vec<[f64; 2]> = (0..=2).map(|j| [4.0, j as f64]).collect();
        let g = tfi_patch(&b, &t, &l, &r);
        assert!((g[1][3][0] - 3.0).abs() < 1e-14 && (g[1][3][1] - 1.0).abs() < 1e-14);
    }

    #[test]
    fn arc_length_of_a_quarter_circle() {
        let c = Curve::new(vec![Seg::Arc {
            center: [0.0, 0.0],
            radius: 2.0,
            phi0: 0.0,
            phi1: std::f64::consts::FRAC_PI_2,
        }]);
        assert!((c.length() - std::f64::consts::PI).abs() < 1e-14);
        let p = c.point_at(c.length() / 2.0);
        assert!((p[0] - 2f64.sqrt()).abs() < 1e-14);
    }
}
