//! Glottal closure as the paper does it (section 2.5): the gap between the folds is
//! monitored; where it falls below the minimal gap `g_c` (0.15 mm), the fluid mesh
//! stops following the folds and the flow velocity there is zero, while the
//! structures go on into contact. When the folds part, the mesh follows again and
//! the flow resumes.
//!
//! The closable part of the fluid mesh is a channel across `x`: the rows of a
//! structured region (the glottis, between the medial walls), each row a line of
//! nodes at one reference height from a node of the left interface to a node of the
//! right one. Per row, the gap is the distance in `x` between the positions its two
//! end nodes would take (following the folds). Below `g_c` the two ends are
//! placed `g_c` apart about their midpoint (so the mesh stays `g_c` wide and
//! continuous as the gap crosses `g_c`, both ways, and an asymmetric closure keeps
//! its asymmetry), and the row is closed. Interface nodes outside the rows (the
//! rounded edges beside the medial walls) are kept `g_c / 2` from the reference
//! axis, so that no fluid cell is squeezed flat where the folds touch there.
//!
//! A single line of zero-velocity nodes does not stop a flow of linear elements
//! (the velocity jumps over it within one cell): every run of closed rows is widened
//! to at least [`ClosureOptions::min_rows`] rows (by the neighbouring row of smaller
//! gap), so that whole cells between closed rows are cut out of the flow. The
//! zero-velocity set is every node of the closed rows; the rest of the mesh
//! follows the folds by the mesh motion.

use crate::error::{CouplingError, Result};
use std::collections::HashMap;
use voxrs_fem::mesh::Mesh;

/// Options of the glottal closure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosureOptions {
    /// Gap below which a row closes [m] (the case's `closure_gap_mm`).
    pub min_gap_m: f64,
    /// Rows in every closed run (>= 2 so that whole cells close).
    pub min_rows: usize,
    /// Which rows of a closed run get zero velocity (see [`Seal`]).
    pub seal: Seal,
    /// Dynamic viscosity of the air [Pa s]: the flow resistance of the real gap in
    /// [`Seal::Valve`].
    pub viscosity_pa_s: f64,
    /// [`Seal::Valve`]: the smallest gap its drag uses, as a fraction of `min_gap_m`.
    pub valve_floor: f64,
    /// Keep every glottal row straight: its inner nodes get the displacement
    /// interpolated linearly (by their reference x) between its two end nodes. The
    /// fan rows beyond the glottis (the rows of the structured mesh that continue
    /// the glottal rows above and below it with both ends on the fold interfaces,
    /// [`GlottalClosure::fan_rows`]) get the displacement interpolated the same way,
    /// by reference arc length along the row, so that the shear of the glottal
    /// rows is not passed on to one row of cells beside them. The mesh motion must
    /// then constrain all these nodes ([`GlottalClosure::interpolated_nodes`]).
    /// Off, the inner nodes are left to the mesh motion.
    pub straight_rows: bool,
}

/// Which rows of a run of rows below the minimal gap stop the flow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Seal {
    /// All of them (the paper's words). The cells between them are cut out of the
    /// flow, so no air pressure acts on the fold surfaces there: the folds must part
    /// by the minimal gap before the lung pressure reaches between them.
    Whole,
    /// The `min_rows` rows at the downstream end of the most downstream run (largest
    /// reference y: the supraglottal side); runs further upstream are clamped to the
    /// minimal gap but left open (no pocket of air is trapped between two seals).
    /// The flow stops at the seal just the same; below it
    /// the air (a dead end, at rest) keeps the pressure of the subglottal side and
    /// acts on the folds, as the air between folds that are not in contact does, so
    /// that the glottis opens from below.
    Downstream,
    /// No zero-velocity rows: the air in every clamped row sees the flow resistance of
    /// the real gap the folds leave there, as a Brinkman drag in the cells next to the
    /// row (see [`GlottalClosure::cell_drag`]). The glottis then closes as a valve
    /// whose resistance grows continuously to the contact, instead of by switching
    /// rows from flow to no flow.
    Valve,
}

impl Seal {
    /// The name [`Seal::parse`] reads.
    pub fn name(self) -> &'static str {
        match self {
            Seal::Whole => "whole",
            Seal::Downstream => "downstream",
            Seal::Valve => "valve",
        }
    }
    /// Parses "whole" / "downstream".
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "whole" => Ok(Seal::Whole),
            "downstream" => Ok(Seal::Downstream),
            "valve" => Ok(Seal::Valve),
            o => Err(CouplingError::input(
                "closure seal",
                format!("'{o}'"),
                "\"whole\", \"downstream\" or \"valve\"",
            )),
        }
    }
}

impl Default for ClosureOptions {
    fn default() -> Self {
        ClosureOptions {
            min_gap_m: 0.15e-3,
            min_rows: 2,
            seal: Seal::Downstream,
            viscosity_pa_s: 1.81351e-5,
            valve_floor: 0.1,
            straight_rows: false,
        }
    }
}

#[derive(Debug, Clone)]
struct Row {
    /// End nodes on the left and the right interface.
    left: usize,
    right: usize,
    /// All nodes of the row.
    nodes: Vec<usize>,
}

/// A row of the structured mesh beyond the glottis, between the two fold
/// interfaces: its nodes from the left end to the right one, and the fraction of
/// the row's reference length at each node (0 at the left end, 1 at the right).
#[derive(Debug, Clone)]
struct FanRow {
    nodes: Vec<usize>,
    fraction: Vec<f64>,
}

/// The state of the closure after [`GlottalClosure::apply`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ClosureState {
    /// Closed rows (indices, ascending in the reference height).
    pub closed_rows: Vec<usize>,
    /// Nodes with zero velocity (sorted).
    pub zero_velocity_nodes: Vec<usize>,
    /// Smallest row gap the folds would leave [m] (negative when they overlap in x).
    pub min_gap_m: f64,
    /// The gap the folds would leave at every row [m] (in row order).
    pub row_gaps_m: Vec<f64>,
}

/// The closure of a channel of rows between two interfaces.
#[derive(Debug, Clone)]
pub struct GlottalClosure {
    rows: Vec<Row>,
    left: Vec<usize>,
    right: Vec<usize>,
    is_row_end: Vec<bool>,
    /// Rows beyond the glottis with both ends on the interfaces (below it, then
    /// above it), outward from the glottal rows.
    fans: Vec<FanRow>,
    /// Cells of the region between row `k` and row `k + 1`, per `k`.
    bands: Vec<Vec<usize>>,
    axis_x: f64,
    /// +1 when the right interface is at larger x.
    orientation: f64,
    options: ClosureOptions,
}

impl GlottalClosure {
    /// The rows of `region` on `mesh` between the nodes of `left_tag` and
    /// `right_tag` (reference configuration).
    pub fn new(
        mesh: &Mesh,
        region: u32,
        left_tag: &str,
        right_tag: &str,
        options: ClosureOptions,
    ) -> Result<Self> {
        if !(options.min_gap_m.is_finite() && options.min_gap_m > 0.0) {
            return Err(CouplingError::input(
                "closure min_gap_m",
                options.min_gap_m,
                "a finite gap > 0 [m]",
            ));
        }
        if !(options.viscosity_pa_s.is_finite() && options.viscosity_pa_s > 0.0) {
            return Err(CouplingError::input(
                "closure viscosity_pa_s",
                options.viscosity_pa_s,
                "a finite viscosity > 0 [Pa s]",
            ));
        }
        if !(options.valve_floor > 0.0 && options.valve_floor <= 1.0) {
            return Err(CouplingError::input(
                "closure valve_floor",
                options.valve_floor,
                "a fraction of the closure gap in (0, 1]",
            ));
        }
        if options.min_rows < 1 {
            return Err(CouplingError::input("closure min_rows", 0, ">= 1"));
        }
        let left = mesh.tag_nodes(left_tag)?;
        let right = mesh.tag_nodes(right_tag)?;
        let mut in_region = vec![false; mesh.n_nodes()];
        let regions = mesh.regions();
        for (c, &r) in regions.iter().enumerate() {
            if r == region {
                for &n in mesh.cell(c) {
                    in_region[n] = true;
                }
            }
        }
        let mut nodes: Vec<usize> = (0..mesh.n_nodes()).filter(|&n| in_region[n]).collect();
        if nodes.is_empty() {
            return Err(CouplingError::Interface(format!(
                "the closure region {region} has no cells"
            )));
        }
        // Group by reference height.
        let (ymin, ymax) = nodes
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &n| {
                let y = mesh.node(n)[1];
                (a.min(y), b.max(y))
            });
        let tol = 1e-9 * (ymax - ymin).max(1e-9);
        nodes.sort_by(|&a, &b| {
            let (ya, yb) = (mesh.node(a)[1], mesh.node(b)[1]);
            ya.partial_cmp(&yb)
                .unwrap()
                .then(mesh.node(a)[0].partial_cmp(&mesh.node(b)[0]).unwrap())
        });
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for n in nodes {
            match groups.last_mut() {
                Some(g) if (mesh.node(g[0])[1] - mesh.node(n)[1]).abs() <= tol => g.push(n),
                _ => groups.push(vec![n]),
            }
        }
        let mut rows = Vec::new();
        for g in groups {
            let l = g.iter().copied().find(|n| left.binary_search(n).is_ok());
            let r = g.iter().copied().find(|n| right.binary_search(n).is_ok());
            if let (Some(l), Some(r)) = (l, r) {
                rows.push(Row {
                    left: l,
                    right: r,
                    nodes: g,
                });
            }
        }
        if rows.is_empty() {
            return Err(CouplingError::Interface(format!(
                "no row of region {region} joins '{left_tag}' to '{right_tag}'"
            )));
        }
        let mid: f64 = rows
            .iter()
            .map(|r| 0.5 * (mesh.node(r.left)[0] + mesh.node(r.right)[0]))
            .sum::<f64>()
            / rows.len() as f64;
        let orientation = (mesh.node(rows[0].right)[0] - mesh.node(rows[0].left)[0]).signum();
        let mut is_row_end = vec![false; mesh.n_nodes()];
        let mut row_of = vec![usize::MAX; mesh.n_nodes()];
        for (k, r) in rows.iter().enumerate() {
            is_row_end[r.left] = true;
            is_row_end[r.right] = true;
            for &n in &r.nodes {
                row_of[n] = k;
            }
        }
        let mut bands = vec![Vec::new(); rows.len().saturating_sub(1)];
        for (c, &r) in regions.iter().enumerate() {
            if r != region {
                continue;
            }
            let ks: Vec<usize> = mesh.cell(c).iter().map(|&n| row_of[n]).collect();
            let (lo, hi) = (ks.iter().min().copied(), ks.iter().max().copied());
            if let (Some(lo), Some(hi)) = (lo, hi) {
                if hi != usize::MAX && hi == lo + 1 {
                    bands[lo].push(c);
                }
            }
        }
        let fans = if rows.len() >= 2 {
            let edges = cells_of_edges(mesh);
            let n = rows.len();
            let mut fans = trace_fan(mesh, &edges, &rows[0].nodes, &rows[1].nodes, &left, &right);
            fans.extend(trace_fan(
                mesh,
                &edges,
                &rows[n - 1].nodes,
                &rows[n - 2].nodes,
                &left,
                &right,
            ));
            fans
        } else {
            Vec::new()
        };
        Ok(GlottalClosure {
            rows,
            left,
            right,
            is_row_end,
            fans,
            bands,
            axis_x: mid,
            orientation,
            options,
        })
    }

    /// Options.
    pub fn options(&self) -> &ClosureOptions {
        &self.options
    }
    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.rows.len()
    }
    /// End nodes (left, right) of row `k`.
    pub fn row_ends(&self, k: usize) -> (usize, usize) {
        (self.rows[k].left, self.rows[k].right)
    }
    /// All nodes of row `k`, ordered in x.
    pub fn row_nodes(&self, k: usize) -> &[usize] {
        &self.rows[k].nodes
    }
    /// x of the reference axis [m].
    pub fn axis_x(&self) -> f64 {
        self.axis_x
    }
    /// Number of fan rows (rows of the structured mesh beyond the glottis, above and
    /// below it, whose two ends are on the fold interfaces).
    pub fn n_fan_rows(&self) -> usize {
        self.fans.len()
    }
    /// All nodes of fan row `k`, from its left end to its right one.
    pub fn fan_row_nodes(&self, k: usize) -> &[usize] {
        &self.fans[k].nodes
    }
    /// The nodes whose displacement [`GlottalClosure::apply`] sets with
    /// [`ClosureOptions::straight_rows`]: every node of the glottal rows and of the
    /// fan rows (sorted; empty without straight rows). The mesh motion has to
    /// prescribe them.
    pub fn interpolated_nodes(&self) -> Vec<usize> {
        if !self.options.straight_rows {
            return Vec::new();
        }
        let mut nodes: Vec<usize> = self
            .rows
            .iter()
            .flat_map(|r| r.nodes.iter().copied())
            .chain(self.fans.iter().flat_map(|f| f.nodes.iter().copied()))
            .collect();
        nodes.sort_unstable();
        nodes.dedup();
        nodes
    }

    /// Applies the closure to the displacements `u` [m] of the fluid interface nodes
    /// (which follow the folds; reference positions `x_ref`): moves the ends of the
    /// rows whose gap is below the minimum and the other interface nodes that come
    /// closer than half of it to the axis, and returns the closed rows and the
    /// zero-velocity nodes.
    pub fn apply(&self, x_ref: &[[f64; 2]], u: &mut [[f64; 2]]) -> ClosureState {
        let g = self.options.min_gap_m;
        let o = self.orientation;
        let mut gaps = Vec::with_capacity(self.rows.len());
        let mut closed = vec![false; self.rows.len()];
        let mut min_gap = f64::INFINITY;
        for (k, r) in self.rows.iter().enumerate() {
            let xl = x_ref[r.left][0] + u[r.left][0];
            let xr = x_ref[r.right][0] + u[r.right][0];
            let gap = o * (xr - xl);
            gaps.push(gap);
            min_gap = min_gap.min(gap);
            if gap < g {
                let mid = 0.5 * (xl + xr);
                u[r.left][0] = mid - 0.5 * o * g - x_ref[r.left][0];
                u[r.right][0] = mid + 0.5 * o * g - x_ref[r.right][0];
                closed[k] = true;
            }
        }
        // Interface nodes beside the rows: not closer than g/2 to the axis.
        for (nodes, side) in [(&self.left, -1.0), (&self.right, 1.0)] {
            for &n in nodes.iter() {
                if self.is_row_end[n] {
                    continue;
                }
                let x = x_ref[n][0] + u[n][0];
                let limit = self.axis_x + side * o * 0.5 * g;
                if side * o * (x - limit) < 0.0 {
                    u[n][0] = limit - x_ref[n][0];
                }
            }
        }
        // Straight rows: the inner nodes of the glottal rows (by reference x) and of the
        // fan rows (by reference arc length) between their (possibly clamped) ends.
        if self.options.straight_rows {
            let blend = |a: [f64; 2], b: [f64; 2], s: f64| {
                [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]
            };
            for r in &self.rows {
                let (ul, ur) = (u[r.left], u[r.right]);
                let (xl, xr) = (x_ref[r.left][0], x_ref[r.right][0]);
                for &n in &r.nodes {
                    if n != r.left && n != r.right {
                        u[n] = blend(ul, ur, (x_ref[n][0] - xl) / (xr - xl));
                    }
                }
            }
            for f in &self.fans {
                let last = f.nodes.len() - 1;
                let (ul, ur) = (u[f.nodes[0]], u[f.nodes[last]]);
                for (&n, &s) in f.nodes[1..last].iter().zip(&f.fraction[1..last]) {
                    u[n] = blend(ul, ur, s);
                }
            }
        }
        // Every run of closed rows at least min_rows long, and the seal's choice of
        // them; the valve zeroes no velocity and closes by drag in the cells beside
        // every clamped row instead.
        if self.options.seal != Seal::Valve {
            self.choose_seal_rows(&mut closed, &gaps);
        }
        let closed_rows: Vec<usize> = (0..closed.len()).filter(|&k| closed[k]).collect();
        let mut zero: Vec<usize> = if self.options.seal == Seal::Valve {
            Vec::new()
        } else {
            closed_rows
                .iter()
                .flat_map(|&k| self.rows[k].nodes.iter().copied())
                .collect()
        };
        zero.sort_unstable();
        zero.dedup();
        ClosureState {
            closed_rows,
            zero_velocity_nodes: zero,
            min_gap_m: min_gap,
            row_gaps_m: gaps,
        }
    }

    /// Widens every run of `closed` rows to at least `min_rows` (by the neighbouring
    /// row of smaller gap) and keeps, for [`Seal::Downstream`], only the top
    /// `min_rows` rows of the most downstream run.
    fn choose_seal_rows(&self, closed: &mut [bool], gaps: &[f64]) {
        let need = self.options.min_rows.min(self.rows.len());
        let mut k = 0;
        while k < closed.len() {
            if !closed[k] {
                k += 1;
                continue;
            }
            let mut end = k;
            while end + 1 < closed.len() && closed[end + 1] {
                end += 1;
            }
            let (mut lo, mut hi) = (k, end);
            while hi - lo + 1 < need {
                let below = (lo > 0).then(|| gaps[lo - 1]);
                let above = (hi + 1 < closed.len()).then(|| gaps[hi + 1]);
                match (below, above) {
                    (Some(b), Some(a)) if b <= a => lo -= 1,
                    (Some(_), None) => lo -= 1,
                    (_, Some(_)) => hi += 1,
                    (None, None) => break,
                }
            }
            for c in closed.iter_mut().take(hi + 1).skip(lo) {
                *c = true;
            }
            if self.options.seal == Seal::Downstream && hi + 1 - lo > need {
                // Rows are ascending in y: keep the top `need` rows of the run.
                for c in closed.iter_mut().take(hi + 1 - need).skip(lo) {
                    *c = false;
                }
            }
            k = hi + 1;
        }
        if self.options.seal == Seal::Downstream {
            // One seal only, on the most downstream run: a second one further up the
            // channel would trap a pocket of air between them, which incompressible
            // air cannot fill as the folds move (its Newton iteration stalls).
            if let Some(top) = (0..closed.len()).rev().find(|&k| closed[k]) {
                let keep = top + 1 - need.min(top + 1);
                for (k, c) in closed.iter_mut().enumerate() {
                    if k < keep {
                        *c = false;
                    }
                }
            }
        }
    }

    /// The Brinkman drag per cell of a mesh of `n_cells` for `state` ([`Seal::Valve`];
    /// empty for the other seals, and when no row is clamped) [Pa s/m^2].
    ///
    /// The cells between rows `k` and `k + 1` form a band of the clamped channel, of
    /// width `g_c`. With `g` the smaller of the two rows' real gaps, the band gets
    /// `alpha = 12 mu g_c (1/g^3 - 1/g_c^3)` for `g < g_c` and none above: with it a
    /// channel of width `g_c` passes, per unit pressure gradient, the plane
    /// Poiseuille flux `g^3 / (12 mu)` of the real gap (the channel's own viscous
    /// resistance `12 mu / g_c^2` is what the flow solves for; the drag adds the
    /// rest). The resistance is continuous at `g = g_c` (drag 0) and grows as
    /// `1/g^3` to the contact; gaps are floored at `valve_floor g_c` (0.1 by
    /// default: 1000 times the channel's own resistance).
    pub fn cell_drag(&self, state: &ClosureState, n_cells: usize) -> Vec<f64> {
        if self.options.seal != Seal::Valve || state.closed_rows.is_empty() {
            return Vec::new();
        }
        let gc = self.options.min_gap_m;
        let mu = self.options.viscosity_pa_s;
        let floor = self.options.valve_floor * gc;
        let mut drag = vec![0.0; n_cells];
        for (k, cells) in self.bands.iter().enumerate() {
            let g = state.row_gaps_m[k].min(state.row_gaps_m[k + 1]);
            if g >= gc {
                continue;
            }
            let g = g.max(floor);
            let alpha = 12.0 * mu * gc * (1.0 / (g * g * g) - 1.0 / (gc * gc * gc));
            for &c in cells {
                drag[c] = alpha;
            }
        }
        drag
    }
}

/// The cells of every edge of `mesh` (keyed by its node pair, smaller first).
fn cells_of_edges(mesh: &Mesh) -> HashMap<(usize, usize), Vec<usize>> {
    let mut cells_of_edge: HashMap<(usize, usize), Vec<usize>> = HashMap::new();
    for c in 0..mesh.n_cells() {
        let cell = mesh.cell(c);
        for i in 0..cell.len() {
            let (a, b) = (cell[i], cell[(i + 1) % cell.len()]);
            cells_of_edge
                .entry((a.min(b), a.max(b)))
                .or_default()
                .push(c);
        }
    }
    cells_of_edge
}

/// The rows of a structured quad mesh that continue `row` away from `previous` (the
/// row beside it on the other side), as long as each has the same number of nodes
/// and its two ends are on `left` and `right` (sorted node lists). A row is the far
/// side of the strip of quads that share an edge of the row before it
/// (`cells_of_edge` from [`cells_of_edges`]); tracing stops where the mesh is not a
/// strip of quads there.
fn trace_fan(
    mesh: &Mesh,
    cells_of_edge: &HashMap<(usize, usize), Vec<usize>>,
    row: &[usize],
    previous: &[usize],
    left: &[usize],
    right: &[usize],
) -> Vec<FanRow> {
    let mut fans = Vec::new();
    let (mut row, mut previous) = (row.to_vec(), previous.to_vec());
    // The node of `cell` joined by an edge to `n` that is not in `row`.
    let across = |cell: &[usize], n: usize, row: &[usize]| -> Option<usize> {
        let j = cell.iter().position(|&m| m == n)?;
        let k = cell.len();
        [cell[(j + 1) % k], cell[(j + k - 1) % k]]
            .into_iter()
            .find(|m| !row.contains(m))
    };
    loop {
        let mut next: Vec<usize> = Vec::with_capacity(row.len());
        for w in row.windows(2) {
            let key = (w[0].min(w[1]), w[0].max(w[1]));
            let Some(cells) = cells_of_edge.get(&key) else {
                return fans;
            };
            let beyond: Vec<usize> = cells
                .iter()
                .copied()
                .filter(|&c| !mesh.cell(c).iter().any(|n| previous.contains(n)))
                .collect();
            let [c] = beyond[..] else {
                return fans;
            };
            let cell = mesh.cell(c);
            if cell.len() != 4 {
                return fans;
            }
            let (Some(a), Some(b)) = (across(cell, w[0], &row), across(cell, w[1], &row)) else {
                return fans;
            };
            match next.last() {
                Some(&m) if m != a => return fans,
                Some(_) => {}
                None => next.push(a),
            }
            next.push(b);
        }
        let ends_on_interfaces = left.binary_search(&next[0]).is_ok()
            && right.binary_search(&next[next.len() - 1]).is_ok();
        let inner_free = next[1..next.len() - 1]
            .iter()
            .all(|n| left.binary_search(n).is_err() && right.binary_search(n).is_err());
        if !ends_on_interfaces || !inner_free {
            return fans;
        }
        let mut fraction = vec![0.0; next.len()];
        for k in 1..next.len() {
            let (p, q) = (mesh.node(next[k - 1]), mesh.node(next[k]));
            fraction[k] = fraction[k - 1] + (q[0] - p[0]).hypot(q[1] - p[1]);
        }
        let total = fraction[next.len() - 1];
        if total.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return fans;
        }
        for f in fraction.iter_mut() {
            *f /= total;
        }
        fans.push(FanRow {
            nodes: next.clone(),
            fraction,
        });
        previous = std::mem::replace(&mut row, next);
    }
}
