//! Pseudo-elastic motion of the fluid mesh, stiffer where cells are small.
//!
//! The mesh is a linear elastic solid (plane strain, Poisson ratio `nu_m`) on its
//! reference configuration, with a Young modulus per cell
//! `E_e = (A_0 / A_e)^chi`, `A_0` the mean cell area (Jacobian-based stiffening,
//! Stein, Tezduyar & Benney, J. Appl. Mech. 70 (2003) 58): small cells (the
//! glottis) are stiff and move almost rigidly, large ones absorb the deformation.
//! Measured (tests/mesh_motion.rs): for a closing gap every cell across it must
//! shrink, and reference-area stiffening then pushes the compression into the large
//! cells, which invert first (chi = 1 or 2 fails at 95% closure on a graded mesh
//! that chi = 0 handles, keeping 1/27 of the area at a gap of 1/20); the default
//! is therefore chi = 0, and
//! chi > 0 is for shear-dominated motions next to small cells.
//!
//! The nodes of the constrained set (by default every node on the mesh boundary,
//! mid nodes of quadratic edges included) get prescribed displacements; the
//! interior follows from `K u = 0`. Quadratic cells (tri6, quad9) are supported:
//! the pseudo-solid is then discretized with the same quadratic elements, so the
//! mid and centre nodes move with it (cells may curve); the quality check reads
//! their corners.
//!
//! Assembled on the reference mesh, `K` is constant: it is reduced by the strong
//! conditions and factored once (sparse Cholesky); each motion costs one lifting
//! product and one back-substitution. For large motions the operator can be
//! re-assembled on a deformed configuration ([`MeshMotion::rebase`], or
//! [`MeshMotion::rebase_if_distorted`] with `rebase_quality > 0`): later motions
//! are then linearized about that mesh, so a large rotation or tangential motion of
//! a wall is taken as a sequence of small ones (tests/mesh_motion.rs: an annulus's
//! inner ring is followed through 104 degrees instead of 54, chi = 0). Before a motion is accepted every cell's
//! quality `q` is checked: `q = min(A_e / A_e,ref, s_e)` with the area ratio to the
//! reference cell and, for quads, the shape factor `s_e = min_i c_i / A_e`,
//! `c_i = (x_{i+1}-x_i) × (x_{i-1}-x_i)` the corner Jacobians (1 for any
//! parallelogram, 0 when a corner degenerates). `q <= 0` for an inverted cell, and
//! `q` falls continuously towards 0 before inversion; a motion with
//! `q < min_quality` anywhere is refused with [`FlowError::MeshQuality`] naming the
//! cell, and the mesh is not moved.

use crate::error::{FlowError, Result};
use std::sync::Arc;
use voxrs_fem::{Assembler, CellKind, CellValues, DirichletBc, DofMap, Mesh, SparseCholesky};

/// Options of the mesh motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshMotionOptions {
    /// Stiffening exponent chi (0: uniform stiffness; 1 to 2 typical).
    pub stiffening_exponent: f64,
    /// Poisson ratio of the pseudo-solid, in [0, 0.5).
    pub poisson_ratio: f64,
    /// Smallest accepted cell quality, in (0, 1).
    pub min_quality: f64,
    /// Rebase threshold, in [0, 1): [`MeshMotion::rebase_if_distorted`] re-assembles
    /// the pseudo-solid on the given configuration once some cell has lost more than
    /// this fraction of its area or shape since the last base. 0 never rebases (the
    /// operator stays on the reference mesh).
    pub rebase_quality: f64,
}

impl Default for MeshMotionOptions {
    fn default() -> Self {
        MeshMotionOptions {
            stiffening_exponent: 0.0,
            poisson_ratio: 0.3,
            min_quality: 0.02,
            rebase_quality: 0.0,
        }
    }
}

/// Signed area of a polygon [m^2].
fn signed_area(corners: &[[f64; 2]]) -> f64 {
    let n = corners.len();
    let mut a2 = 0.0;
    for i in 0..n {
        let (p, q) = (corners[i], corners[(i + 1) % n]);
        a2 += p[0] * q[1] - q[0] * p[1];
    }
    0.5 * a2
}

/// The smallest corner Jacobian `(x_{i+1}-x_i) x (x_{i-1}-x_i)` of a quad's corners.
fn min_corner_jacobian(corners: &[[f64; 2]]) -> f64 {
    (0..4)
        .map(|i| {
            let p = corners[i];
            let a = corners[(i + 1) % 4];
            let b = corners[(i + 3) % 4];
            (a[0] - p[0]) * (b[1] - p[1]) - (a[1] - p[1]) * (b[0] - p[0])
        })
        .fold(f64::INFINITY, f64::min)
}

/// Quality of a cell with `corners` whose reference area is `reference_area` (see the
/// module documentation). Quadratic cells: the quality of their corner polygon
/// (`corners` may hold all the cell's nodes; only the corners are read); a folded
/// quadratic map is caught by the Jacobian checks of the flow solver.
pub fn cell_quality(kind: CellKind, corners: &[[f64; 2]], reference_area: f64) -> f64 {
    let corners = &corners[..kind.n_corners().min(corners.len())];
    let area = signed_area(corners);
    let ratio = area / reference_area;
    match kind.linear() {
        CellKind::Tri3 | CellKind::Tri6 => ratio,
        CellKind::Quad4 | CellKind::Quad9 => {
            let cmin = min_corner_jacobian(corners);
            if area <= 0.0 {
                ratio.min(cmin / reference_area)
            } else {
                ratio.min(cmin / area)
            }
        }
    }
}

/// The pseudo-solid assembled and factored on one configuration.
struct Operator {
    /// The configuration (`None`: the reference mesh).
    x: Option<Vec<[f64; 2]>>,
    /// The unreduced matrix (for the lifting) and the factors of the reduced one.
    stiffness: Vec<f64>,
    chol: SparseCholesky,
    /// Area and shape factor of every cell on the configuration.
    areas: Vec<f64>,
    shapes: Vec<f64>,
}

/// The pseudo-elastic mesh motion: the operator on the reference mesh, factored
/// once, and (after a rebase) one on a deformed configuration.
pub struct MeshMotion {
    mesh: Arc<Mesh>,
    opts: MeshMotionOptions,
    constrained_nodes: Vec<usize>,
    asm: Assembler,
    dirichlet: DirichletBc,
    pattern: Arc<voxrs_fem::SparsityPattern>,
    reference_areas: Vec<f64>,
    reference: Operator,
    rebased: Option<Operator>,
    rebases: usize,
}

/// Shape factor of a cell: for quads the smallest corner Jacobian over the area (1
/// for a parallelogram, 0 when a corner degenerates), 1 for triangles.
fn shape_factor(kind: CellKind, corners: &[[f64; 2]]) -> f64 {
    let corners = &corners[..kind.n_corners().min(corners.len())];
    match kind.linear() {
        CellKind::Tri3 | CellKind::Tri6 => 1.0,
        CellKind::Quad4 | CellKind::Quad9 => {
            let area = signed_area(corners);
            let cmin = min_corner_jacobian(corners);
            cmin / area
        }
    }
}

impl Operator {
    /// Assembles the pseudo-solid on the configuration `at` (`None`: the reference
    /// mesh; cell stiffness from its areas there), factors it and records its cell
    /// areas and shapes.
    fn build(
        m: &Mesh,
        asm: &mut Assembler,
        dirichlet: &DirichletBc,
        opts: &MeshMotionOptions,
        at: Option<Vec<[f64; 2]>>,
    ) -> Result<Operator> {
        let pattern = asm.pattern().clone();
        let x = at.as_deref().unwrap_or(m.nodes());
        let a0 = m.area() / m.n_cells() as f64;
        // Degree 2 as verified on linear meshes; degree 4 (exact stiffness of straight
        // quadratic cells, no spurious modes) when the mesh has quadratic cells.
        let degree = if m.cell_kinds().iter().any(|k| k.is_quadratic()) {
            4
        } else {
            2
        };
        let (chi, nu) = (opts.stiffening_exponent, opts.poisson_ratio);
        let mut values = vec![0.0; pattern.nnz()];
        asm.assemble(
            Some(&mut values),
            None,
            || (CellValues::new(degree), Vec::with_capacity(4)),
            |(cv, buf): &mut (CellValues, Vec<[f64; 2]>), local| {
                let e = local.element;
                buf.clear();
                buf.extend(m.cell(e).iter().map(|&i| x[i]));
                cv.reinit(m.cell_kind(e), buf)?;
                let area: f64 = (0..cv.n_points()).map(|q| cv.jxw(q)).sum();
                let young = (a0 / area).powf(chi);
                let lambda = young * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
                let mu = young / (2.0 * (1.0 + nu));
                let nn = buf.len();
                for q in 0..cv.n_points() {
                    let g = cv.gradients(q);
                    let dx = cv.jxw(q);
                    for a in 0..nn {
                        for b in 0..nn {
                            for i in 0..2 {
                                for j in 0..2 {
                                    // lambda div div + mu (grad + grad^T)
                                    let mut k = lambda * g[a][i] * g[b][j] + mu * g[a][j] * g[b][i];
                                    if i == j {
                                        k += mu * (g[a][0] * g[b][0] + g[a][1] * g[b][1]);
                                    }
                                    local.add(2 * a + i, 2 * b + j, k * dx);
                                }
                            }
                        }
                    }
                }
                Ok(())
            },
        )
        .map_err(FlowError::Fem)?;
        let stiffness = values.clone();
        dirichlet.apply(&pattern, &mut values, None, None);
        let mut chol = SparseCholesky::new(pattern.clone()).map_err(FlowError::Fem)?;
        chol.factorize(&values).map_err(FlowError::Fem)?;
        let mut buf = Vec::with_capacity(9);
        let (mut areas, mut shapes) = (Vec::new(), Vec::new());
        for c in 0..m.n_cells() {
            buf.clear();
            buf.extend(m.cell(c).iter().map(|&i| x[i]));
            let k = m.cell_kind(c);
            areas.push(signed_area(&buf[..k.n_corners().min(buf.len())]));
            shapes.push(shape_factor(k, &buf));
        }
        Ok(Operator {
            x: at,
            stiffness,
            chol,
            areas,
            shapes,
        })
    }
}

impl MeshMotion {
    /// Builds and factors the mesh-motion operator; `constrained_nodes = None` means
    /// every node on the mesh boundary.
    pub fn new(
        mesh: Arc<Mesh>,
        opts: MeshMotionOptions,
        constrained_nodes: Option<&[usize]>,
    ) -> Result<Self> {
        let bad = |field: &'static str, v: f64, allowed: &str| FlowError::InvalidParameter {
            field,
            value: format!("{v}"),
            allowed: allowed.into(),
        };
        if !(opts.stiffening_exponent.is_finite() && opts.stiffening_exponent >= 0.0) {
            return Err(bad(
                "stiffening_exponent",
                opts.stiffening_exponent,
                "must be finite and >= 0",
            ));
        }
        if !(0.0..0.5).contains(&opts.poisson_ratio) {
            return Err(bad(
                "poisson_ratio",
                opts.poisson_ratio,
                "must lie in [0, 0.5)",
            ));
        }
        if !(opts.min_quality > 0.0 && opts.min_quality < 1.0) {
            return Err(bad("min_quality", opts.min_quality, "must lie in (0, 1)"));
        }
        if !(0.0..1.0).contains(&opts.rebase_quality) {
            return Err(bad(
                "rebase_quality",
                opts.rebase_quality,
                "must lie in [0, 1) (0: never rebase)",
            ));
        }
        let nodes: Vec<usize> = match constrained_nodes {
            Some(n) => {
                let mut v = n.to_vec();
                v.sort_unstable();
                v.dedup();
                v
            }
            None => mesh.exterior_nodes(),
        };
        if let Some(&b) = nodes.iter().find(|&&n| n >= mesh.n_nodes()) {
            return Err(bad(
                "constrained_nodes",
                b as f64,
                "node indices must be < the number of nodes",
            ));
        }
        let dm = DofMap::new(mesh.n_nodes(), 2).map_err(FlowError::Fem)?;
        let (flat, offs) = dm.cell_dofs(&mesh);
        let asm = Assembler::new(dm.n_dofs(), &flat, &offs, &[]).map_err(FlowError::Fem)?;
        let pattern = asm.pattern().clone();
        let dofs: Vec<usize> = nodes.iter().flat_map(|&n| [2 * n, 2 * n + 1]).collect();
        let dirichlet = DirichletBc::new(&pattern, &dofs).map_err(FlowError::Fem)?;
        let reference_areas: Vec<f64> = (0..mesh.n_cells()).map(|c| mesh.cell_area(c)).collect();
        let mut asm = asm;
        let reference = Operator::build(&mesh, &mut asm, &dirichlet, &opts, None)?;
        Ok(MeshMotion {
            reference_areas,
            mesh,
            opts,
            constrained_nodes: nodes,
            asm,
            dirichlet,
            pattern,
            reference,
            rebased: None,
            rebases: 0,
        })
    }

    /// Makes the configuration `x` (positions of every node, for example the mesh of
    /// the last accepted step) the base of the motion: the pseudo-solid is assembled
    /// on `x`, with the stiffening from its cell areas, and factored again. Later
    /// motions are `x` plus the elastic response to the boundary displacement from
    /// `x`, so a large motion is taken as a sequence of small ones, each linearized
    /// about a recent configuration (an updated-Lagrangian pseudo-solid, in the
    /// manner of Tezduyar's incremental mesh moving). Refused, leaving the motion as
    /// it was, if any cell of `x` is inverted or degenerate.
    pub fn rebase(&mut self, x: &[[f64; 2]]) -> Result<()> {
        self.check_per_node(x, "base positions")?;
        if x.iter().any(|p| !(p[0].is_finite() && p[1].is_finite())) {
            return Err(FlowError::InvalidParameter {
                field: "base positions",
                value: "a non-finite coordinate".into(),
                allowed: "finite coordinates [m]".into(),
            });
        }
        let (cell, q) = self.worst_cell(x);
        if q.is_nan() || q <= 0.0 {
            return Err(FlowError::MeshQuality {
                cell,
                quality: q,
                limit: 0.0,
            });
        }
        self.rebased = Some(Operator::build(
            &self.mesh,
            &mut self.asm,
            &self.dirichlet,
            &self.opts,
            Some(x.to_vec()),
        )?);
        self.rebases += 1;
        Ok(())
    }

    /// Goes back to the operator on the reference mesh (no factorization): later
    /// motions are again a function of the boundary displacement alone.
    pub fn return_to_reference(&mut self) {
        self.rebased = None;
    }

    /// The operator motions are taken with.
    fn operator(&self) -> &Operator {
        self.rebased.as_ref().unwrap_or(&self.reference)
    }

    /// The base configuration, `None` while it is the reference mesh.
    pub fn base(&self) -> Option<&[[f64; 2]]> {
        self.rebased.as_ref().and_then(|o| o.x.as_deref())
    }

    /// How many times the motion was rebased.
    pub fn rebases(&self) -> usize {
        self.rebases
    }

    /// Sets the rebase count (restoring a checkpoint).
    pub fn set_rebases(&mut self, n: usize) {
        self.rebases = n;
    }

    /// The options the motion was built with.
    pub fn options(&self) -> &MeshMotionOptions {
        &self.opts
    }

    /// The cell whose shape at `x` has departed most from the base configuration, and
    /// its relative quality `min(A / A_base, s / s_base)` (1 for cells that only
    /// translate or rotate; `s` the shape factor of the module docs).
    pub fn worst_relative_cell(&self, x: &[[f64; 2]]) -> (usize, f64) {
        self.relative_quality(self.operator(), x)
    }

    /// The worst cell of `x` relative to the configuration of `op`.
    fn relative_quality(&self, op: &Operator, x: &[[f64; 2]]) -> (usize, f64) {
        let mut worst = (0, f64::INFINITY);
        let mut buf = Vec::with_capacity(9);
        for c in 0..self.mesh.n_cells() {
            buf.clear();
            buf.extend(self.mesh.cell(c).iter().map(|&i| x[i]));
            let k = self.mesh.cell_kind(c);
            let area = signed_area(&buf[..k.n_corners().min(buf.len())]);
            let q = (area / op.areas[c]).min(shape_factor(k, &buf) / op.shapes[c]);
            if q < worst.1 || q.is_nan() {
                worst = (c, q);
            }
        }
        worst
    }

    /// Chooses the operator for the motions from the mesh `x` (the last accepted
    /// one), if rebasing is enabled (`rebase_quality > 0`); returns whether it
    /// changed. Rebases onto `x` once some cell there has lost more than
    /// `rebase_quality` of its base area or shape. Rebased, it first checks whether
    /// the reference operator would do again: if its motion of `x`'s boundary
    /// displacement keeps every cell within `(1 + rebase_quality) / 2` of its
    /// reference area and shape, the motion goes back to it, so that a rebased
    /// motion does not drift over many cycles (a rebased motion depends on its path,
    /// the reference one only on the boundary).
    pub fn rebase_if_distorted(&mut self, x: &[[f64; 2]]) -> Result<bool> {
        if self.opts.rebase_quality <= 0.0 || x.len() != self.mesh.n_nodes() {
            return Ok(false);
        }
        if self.rebased.is_some() {
            let u: Vec<[f64; 2]> = (0..self.mesh.n_nodes())
                .map(|i| {
                    let r = self.mesh.node(i);
                    [x[i][0] - r[0], x[i][1] - r[1]]
                })
                .collect();
            let back = self.solve(true, &u)?;
            let ok = self.worst_cell(&back).1 >= self.opts.min_quality;
            if ok
                && self.relative_quality(&self.reference, &back).1
                    >= 0.5 * (1.0 + self.opts.rebase_quality)
            {
                self.return_to_reference();
                return Ok(true);
            }
        }
        if self.worst_relative_cell(x).1 >= self.opts.rebase_quality {
            return Ok(false);
        }
        self.rebase(x)?;
        Ok(true)
    }

    /// Positions for a large displacement `u_boundary` from the reference mesh (as
    /// [`MeshMotion::positions`]), reached in increments if need be: if the motion in
    /// one go is refused for its quality, it is tried again in 2, 4, ... up to
    /// `max_increments` equal increments from the base it started from, rebasing on
    /// the mesh of each increment. For a first mesh far from the reference (a
    /// pre-deformed structure); the motion is left based on the last increment's mesh.
    pub fn positions_in_increments(
        &mut self,
        u_boundary: &[[f64; 2]],
        max_increments: usize,
    ) -> Result<Vec<[f64; 2]>> {
        let first = match self.positions(u_boundary) {
            Err(e @ FlowError::MeshQuality { .. }) => e,
            r => return r,
        };
        let start: Vec<[f64; 2]> = self.base().unwrap_or(self.mesh.nodes()).to_vec();
        // Displacement of the start configuration from the reference, where constrained.
        let u_start: Vec<[f64; 2]> = (0..self.mesh.n_nodes())
            .map(|i| {
                let x = self.mesh.node(i);
                [start[i][0] - x[0], start[i][1] - x[1]]
            })
            .collect();
        let mut last = first;
        let mut n = 2;
        while n <= max_increments {
            self.rebase(&start)?;
            let mut ok = None;
            for k in 1..=n {
                let s = k as f64 / n as f64;
                let u: Vec<[f64; 2]> = u_boundary
                    .iter()
                    .zip(&u_start)
                    .map(|(a, b)| [b[0] + s * (a[0] - b[0]), b[1] + s * (a[1] - b[1])])
                    .collect();
                match self.positions(&u) {
                    Ok(x) if k == n => ok = Some(x),
                    Ok(x) => self.rebase(&x)?,
                    Err(e) => {
                        last = e;
                        break;
                    }
                }
            }
            if let Some(x) = ok {
                return Ok(x);
            }
            n *= 2;
        }
        Err(last)
    }

    /// Refuses `v` unless it has one entry per mesh node.
    fn check_per_node(&self, v: &[[f64; 2]], field: &'static str) -> Result<()> {
        let n = self.mesh.n_nodes();
        if v.len() == n {
            return Ok(());
        }
        Err(FlowError::InvalidParameter {
            field,
            value: format!("{} entries", v.len()),
            allowed: format!("one per mesh node ({n})"),
        })
    }

    /// The nodes whose displacement is prescribed.
    pub fn constrained_nodes(&self) -> &[usize] {
        &self.constrained_nodes
    }

    /// Node positions for the prescribed displacements `u_boundary` [m] (one per mesh
    /// node; only the constrained nodes' entries are read), after the quality check.
    pub fn positions(&mut self, u_boundary: &[[f64; 2]]) -> Result<Vec<[f64; 2]>> {
        self.check_per_node(u_boundary, "boundary displacements")?;
        let pos = self.solve(false, u_boundary)?;
        let (cell, q) = self.worst_cell(&pos);
        if q < self.opts.min_quality {
            return Err(FlowError::MeshQuality {
                cell,
                quality: q,
                limit: self.opts.min_quality,
            });
        }
        Ok(pos)
    }

    /// Positions for `u_boundary` by the reference operator (`reference`) or the one
    /// motions are taken with, unchecked.
    fn solve(&mut self, reference: bool, u_boundary: &[[f64; 2]]) -> Result<Vec<[f64; 2]>> {
        let op = match &mut self.rebased {
            Some(o) if !reference => o,
            _ => &mut self.reference,
        };
        let n = self.mesh.n_nodes();
        // The prescribed displacement from the operator's configuration.
        let mut g = vec![0.0; 2 * n];
        for &c in &self.constrained_nodes {
            let d = match &op.x {
                None => u_boundary[c],
                Some(b) => {
                    let x = self.mesh.node(c);
                    [
                        x[0] + u_boundary[c][0] - b[c][0],
                        x[1] + u_boundary[c][1] - b[c][1],
                    ]
                }
            };
            g[2 * c] = d[0];
            g[2 * c + 1] = d[1];
        }
        // Lifting: b_f = -K_fc g, b_c = d_c g_c (d_c = diagonal kept by DirichletBc).
        let mut kg = vec![0.0; 2 * n];
        voxrs_fem::sparse::mul_vec(&self.pattern, &op.stiffness, &g, &mut kg);
        let mut rhs: Vec<f64> = kg.iter().map(|v| -v).collect();
        let (cp, ri) = (self.pattern.col_ptr(), self.pattern.row_idx());
        for &d in self.dirichlet.dofs() {
            let diag = (cp[d]..cp[d + 1])
                .find(|&p| ri[p] == d)
                .map(|p| op.stiffness[p].abs())
                .unwrap_or(1.0);
            let diag = if diag != 0.0 { diag } else { 1.0 };
            rhs[d] = diag * g[d];
        }
        op.chol.solve_in_place(&mut rhs).map_err(FlowError::Fem)?;
        Ok((0..n)
            .map(|i| {
                let x = match &op.x {
                    None => self.mesh.node(i),
                    Some(b) => b[i],
                };
                [x[0] + rhs[2 * i], x[1] + rhs[2 * i + 1]]
            })
            .collect())
    }

    /// Positions for `u_boundary` as [`MeshMotion::positions`]; if that is refused for
    /// its quality and rebasing is enabled, the motion is rebased onto `x_last` (the
    /// last accepted mesh, unless it is the base already) and tried once more.
    pub fn positions_or_rebase(
        &mut self,
        u_boundary: &[[f64; 2]],
        x_last: &[[f64; 2]],
    ) -> Result<Vec<[f64; 2]>> {
        match self.positions(u_boundary) {
            Err(FlowError::MeshQuality { .. })
                if self.opts.rebase_quality > 0.0 && self.base() != Some(x_last) =>
            {
                self.rebase(x_last)?;
                self.positions(u_boundary)
            }
            r => r,
        }
    }

    /// The cell of lowest quality at positions `x`, and its quality.
    pub fn worst_cell(&self, x: &[[f64; 2]]) -> (usize, f64) {
        let mut worst = (0, f64::INFINITY);
        let mut buf = Vec::with_capacity(4);
        for c in 0..self.mesh.n_cells() {
            buf.clear();
            buf.extend(self.mesh.cell(c).iter().map(|&i| x[i]));
            let q = cell_quality(self.mesh.cell_kind(c), &buf, self.reference_areas[c]);
            if q < worst.1 || q.is_nan() {
                worst = (c, q);
            }
        }
        worst
    }
}
