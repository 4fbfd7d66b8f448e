//! [`SolidModel`]: a 2D plane-strain solid on a mesh, with per-region materials,
//! Dirichlet conditions and boundary loads, assembled on one fixed pattern.
//!
//! The model owns the dof map (two displacement components per node, interleaved:
//! dof `2 n + c`), the reference geometry of every cell, one [`Assembler`] (pattern
//! built once), and the constant matrices: consistent mass `M`, the tangent at the
//! reference state `K_0`, and the Rayleigh damping `C = sum_regions (alpha_r M_r +
//! beta_r K0_r)`. Internal forces and tangents are assembled in parallel into
//! caller-owned buffers, so a time loop allocates nothing. Constraints are stored as
//! `dof -> prescribed value` and compiled into a [`DirichletBc`] when they change.

use super::element::{self, CellGeometry, QuadFormulation, MAX_DOFS};
use super::loads::{pressure_edge_force, pressure_edge_tangent, PressureLoad, TractionLoad};
use super::material::SolidMaterial;
use crate::assembly::Assembler;
use crate::dirichlet::DirichletBc;
use crate::dofmap::DofMap;
use crate::error::{FemError, Result};
use crate::mesh::Mesh;
use crate::sparse::{CscMatrix, SparsityPattern};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Stress of one cell, averaged over its quadrature points (area weighted).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CellStress {
    /// Cauchy stress `[s_xx, s_yy, s_xy, s_zz]` [Pa].
    pub cauchy: [f64; 4],
    /// Second Piola–Kirchhoff stress `[S_XX, S_YY, S_XY, S_ZZ]` [Pa].
    pub pk2: [f64; 4],
}

/// A plane-strain solid model. See the module documentation.
#[derive(Debug, Clone)]
pub struct SolidModel {
    mesh: Arc<Mesh>,
    dofmap: DofMap,
    formulation: QuadFormulation,
    materials: Vec<(u32, SolidMaterial)>,
    cell_material: Vec<usize>,
    geometry: Vec<CellGeometry>,
    assembler: Assembler,
    mass: CscMatrix,
    stiffness0: CscMatrix,
    damping: CscMatrix,
    constraints: BTreeMap<usize, f64>,
    bc: DirichletBc,
    bc_values: Vec<f64>,
    pressures: Vec<PressureLoad>,
    /// CSC slots of the 4 x 4 tangent block of each pressure edge, in load order.
    pressure_slots: Vec<[usize; 16]>,
    tractions: Vec<TractionLoad>,
    nodal_forces: Vec<f64>,
    /// Consistent nodal forces of the body forces [N/m] (see [`SolidModel::add_body_force`]).
    body_forces: Vec<f64>,
    /// Extra coupling groups reserved in the pattern (see [`SolidModel::reserve_couplings`]).
    reserved: Vec<Vec<usize>>,
}

impl SolidModel {
    /// A model of `mesh` with the material of each region (`(region id, material)`;
    /// every region of the mesh needs one), F-bar quads.
    pub fn new(mesh: impl Into<Arc<Mesh>>, materials: &[(u32, SolidMaterial)]) -> Result<Self> {
        Self::with_formulation(mesh, materials, QuadFormulation::FBar)
    }

    /// As [`SolidModel::new`] with a chosen quadrilateral formulation.
    pub fn with_formulation(
        mesh: impl Into<Arc<Mesh>>,
        materials: &[(u32, SolidMaterial)],
        formulation: QuadFormulation,
    ) -> Result<Self> {
        let mesh: Arc<Mesh> = mesh.into();
        if let Some(c) = mesh.cell_kinds().iter().position(|k| k.is_quadratic()) {
            return Err(quadratic_refused(c, mesh.cell_kind(c)));
        }
        let mut by_region = BTreeMap::new();
        for (k, (r, m)) in materials.iter().enumerate() {
            m.validate()
                .map_err(|e| FemError::InvalidInput(format!("material of region {r}: {e}")))?;
            if by_region.insert(*r, k).is_some() {
                return Err(FemError::InvalidInput(format!(
                    "region {r} is given two materials"
                )));
            }
        }
        let mut cell_material = Vec::with_capacity(mesh.n_cells());
        for c in 0..mesh.n_cells() {
            let r = mesh.region(c);
            match by_region.get(&r) {
                Some(&k) => cell_material.push(k),
                None => {
                    let name = mesh
                        .region_names()
                        .get(&r)
                        .map(|n| format!(" ('{n}')"))
                        .unwrap_or_default();
                    return Err(FemError::InvalidInput(format!(
                        "region {r}{name} of cell {c} has no material (given for regions {:?})",
                        by_region.keys().collect::<Vec<_>>()
                    )));
                }
            }
        }
        let geometry = (0..mesh.n_cells())
            .map(|c| CellGeometry::new(&mesh, c))
            .collect::<Result<Vec<_>>>()?;
        let dofmap = DofMap::new(mesh.n_nodes(), 2)?;
        let (flat, offsets) = dofmap.cell_dofs(&mesh);
        let assembler = Assembler::new(dofmap.n_dofs(), &flat, &offsets, &[])?;
        let pattern = assembler.pattern().clone();
        let bc = DirichletBc::new(&pattern, &[])?;
        let n = dofmap.n_dofs();
        let mut model = SolidModel {
            mesh,
            dofmap,
            formulation,
            materials: materials.to_vec(),
            cell_material,
            geometry,
            assembler,
            mass: CscMatrix::zeros(pattern.clone()),
            stiffness0: CscMatrix::zeros(pattern.clone()),
            damping: CscMatrix::zeros(pattern),
            constraints: BTreeMap::new(),
            bc,
            bc_values: vec![],
            pressures: vec![],
            pressure_slots: vec![],
            tractions: vec![],
            nodal_forces: vec![0.0; n],
            body_forces: vec![0.0; n],
            reserved: vec![],
        };
        model.assemble_constant_matrices()?;
        Ok(model)
    }

    fn assemble_constant_matrices(&mut self) -> Result<()> {
        let (geom, mats, cm, form) = (
            &self.geometry,
            &self.materials,
            &self.cell_material,
            self.formulation,
        );
        let zero = [0.0; MAX_DOFS];
        self.assembler.assemble(
            Some(&mut self.mass.values),
            None,
            || (),
            |_, ls| {
                let e = ls.element;
                element::mass(&geom[e], mats[cm[e]].1.density_kg_m3, ls.matrix);
                Ok(())
            },
        )?;
        self.assembler.assemble(
            Some(&mut self.stiffness0.values),
            None,
            || (),
            |_, ls| {
                let e = ls.element;
                let nd = ls.dofs.len();
                element::internal_force(
                    &geom[e],
                    &mats[cm[e]].1,
                    form,
                    &zero[..nd],
                    None,
                    Some(ls.matrix),
                )?;
                Ok(())
            },
        )?;
        self.assembler.assemble(
            Some(&mut self.damping.values),
            None,
            || (),
            |_, ls| {
                let e = ls.element;
                let nd = ls.dofs.len();
                let m = &mats[cm[e]].1;
                let mut buf = [0.0; MAX_DOFS * MAX_DOFS];
                let b = &mut buf[..nd * nd];
                element::internal_force(&geom[e], m, form, &zero[..nd], None, Some(b))?;
                for v in b.iter_mut() {
                    *v *= m.rayleigh_beta_s;
                }
                element::mass(&geom[e], m.rayleigh_alpha_per_s * m.density_kg_m3, b);
                ls.matrix.copy_from_slice(b);
                Ok(())
            },
        )?;
        Ok(())
    }

    /// Adds the all-to-all couplings of each dof group in `groups` to the sparsity
    /// pattern (e.g. the node pairs that may come into contact), so that a
    /// [`super::SolidContribution`] can fill them. If they are all there already
    /// nothing changes; otherwise the pattern is rebuilt and the constant matrices
    /// reassembled, and solvers built on the old pattern must be rebuilt.
    pub fn reserve_couplings(&mut self, groups: &[Vec<usize>]) -> Result<()> {
        let n = self.n_dofs();
        if let Some(&d) = groups.iter().flatten().find(|&&d| d >= n) {
            return Err(FemError::InvalidInput(format!(
                "coupling dof {d} out of range (model has {n} dofs)"
            )));
        }
        let pattern = self.assembler.pattern().clone();
        let missing: Vec<Vec<usize>> = groups
            .iter()
            .filter(|g| {
                g.iter()
                    .any(|&r| g.iter().any(|&c| pattern.find(r, c).is_none()))
            })
            .cloned()
            .collect();
        if missing.is_empty() {
            return Ok(());
        }
        self.reserved.extend(missing);
        let (flat, offsets) = self.dofmap.cell_dofs(&self.mesh);
        self.assembler = Assembler::new(n, &flat, &offsets, &self.reserved)?;
        let pattern = self.assembler.pattern().clone();
        self.mass = CscMatrix::zeros(pattern.clone());
        self.stiffness0 = CscMatrix::zeros(pattern.clone());
        self.damping = CscMatrix::zeros(pattern.clone());
        self.assemble_constant_matrices()?;
        self.pressure_slots = Self::edge_slots(&pattern, self.pressures.iter())?;
        self.rebuild_bc()
    }

    fn edge_slots<'a>(
        pattern: &SparsityPattern,
        loads: impl Iterator<Item = &'a PressureLoad>,
    ) -> Result<Vec<[usize; 16]>> {
        let mut out = Vec::new();
        for load in loads {
            for e in &load.edges {
                out.push(Self::one_edge_slots(pattern, e, &load.tag)?);
            }
        }
        Ok(out)
    }

    fn one_edge_slots(pattern: &SparsityPattern, e: &[usize; 2], tag: &str) -> Result<[usize; 16]> {
        let d = [2 * e[0], 2 * e[0] + 1, 2 * e[1], 2 * e[1] + 1];
        let mut slots = [0; 16];
        for r in 0..4 {
            for c in 0..4 {
                slots[r * 4 + c] = pattern.find(d[r], d[c]).ok_or_else(|| {
                    FemError::InvalidInput(format!(
                        "edge {:?} of tag '{tag}' is not an edge of a cell",
                        e
                    ))
                })?;
            }
        }
        Ok(slots)
    }

    // ----- accessors -----

    /// The mesh (reference configuration).
    pub fn mesh(&self) -> &Arc<Mesh> {
        &self.mesh
    }
    /// Number of displacement dofs (`2 n_nodes`).
    pub fn n_dofs(&self) -> usize {
        self.dofmap.n_dofs()
    }
    /// The dof map (dof `2 n + c` is component `c` of node `n`).
    pub fn dofmap(&self) -> &DofMap {
        &self.dofmap
    }
    /// The quadrilateral formulation.
    pub fn formulation(&self) -> QuadFormulation {
        self.formulation
    }
    /// The materials as given, `(region id, material)`.
    pub fn materials(&self) -> &[(u32, SolidMaterial)] {
        &self.materials
    }
    /// Material of cell `c`.
    pub fn cell_material(&self, c: usize) -> &SolidMaterial {
        &self.materials[self.cell_material[c]].1
    }
    /// Reference geometry of cell `c`.
    pub fn cell_geometry(&self, c: usize) -> &CellGeometry {
        &self.geometry[c]
    }
    /// The fixed sparsity pattern of all system matrices.
    pub fn pattern(&self) -> &Arc<SparsityPattern> {
        self.assembler.pattern()
    }
    /// Consistent mass matrix `M` [kg/m].
    pub fn mass_matrix(&self) -> &CscMatrix {
        &self.mass
    }
    /// Tangent stiffness at the reference state `K_0` [N/m^2].
    pub fn stiffness_matrix0(&self) -> &CscMatrix {
        &self.stiffness0
    }
    /// Rayleigh damping `C = sum_r alpha_r M_r + beta_r K0_r` [N s/m^2].
    pub fn damping_matrix(&self) -> &CscMatrix {
        &self.damping
    }
    /// True if any region has non-zero Rayleigh coefficients.
    pub fn is_damped(&self) -> bool {
        self.materials
            .iter()
            .any(|(_, m)| m.rayleigh_alpha_per_s != 0.0 || m.rayleigh_beta_s != 0.0)
    }
    /// True if some material is geometrically nonlinear or a follower pressure acts.
    pub fn is_nonlinear(&self) -> bool {
        self.materials.iter().any(|(_, m)| m.model.is_nonlinear())
            || self.pressures.iter().any(|p| p.pressure_pa != 0.0)
    }

    // ----- constraints -----

    fn check_components(components: &[usize]) -> Result<()> {
        if let Some(&c) = components.iter().find(|&&c| c > 1) {
            return Err(FemError::InvalidInput(format!(
                "displacement component {c} is not allowed (0 = x, 1 = y)"
            )));
        }
        Ok(())
    }

    fn rebuild_bc(&mut self) -> Result<()> {
        let dofs: Vec<usize> = self.constraints.keys().copied().collect();
        self.bc = DirichletBc::new(self.assembler.pattern(), &dofs)?;
        self.bc_values = self.bc.dofs().iter().map(|d| self.constraints[d]).collect();
        Ok(())
    }

    /// Prescribes component `component` (0 = x, 1 = y) of `nodes` to `value_m` [m].
    pub fn prescribe_nodes(
        &mut self,
        nodes: &[usize],
        component: usize,
        value_m: f64,
    ) -> Result<()> {
        Self::check_components(&[component])?;
        if !value_m.is_finite() {
            return Err(FemError::InvalidInput(format!(
                "prescribed displacement {value_m} m is not finite"
            )));
        }
        if let Some(&n) = nodes.iter().find(|&&n| n >= self.mesh.n_nodes()) {
            return Err(FemError::InvalidInput(format!(
                "node {n} out of range (mesh has {} nodes)",
                self.mesh.n_nodes()
            )));
        }
        for &n in nodes {
            self.constraints
                .insert(self.dofmap.dof(n, component), value_m);
        }
        self.rebuild_bc()
    }

    /// Prescribes component `component` of each of `nodes` to its own value [m]
    /// (`values[k]` for `nodes[k]`), e.g. a displacement field sampled on a boundary.
    pub fn prescribe_node_values(
        &mut self,
        nodes: &[usize],
        component: usize,
        values_m: &[f64],
    ) -> Result<()> {
        Self::check_components(&[component])?;
        if nodes.len() != values_m.len() {
            return Err(FemError::InvalidInput(format!(
                "{} nodes but {} prescribed values",
                nodes.len(),
                values_m.len()
            )));
        }
        for (&n, &v) in nodes.iter().zip(values_m) {
            if n >= self.mesh.n_nodes() {
                return Err(FemError::InvalidInput(format!(
                    "node {n} out of range (mesh has {} nodes)",
                    self.mesh.n_nodes()
                )));
            }
            if !v.is_finite() {
                return Err(FemError::InvalidInput(format!(
                    "prescribed displacement {v} m at node {n} is not finite"
                )));
            }
        }
        for (&n, &v) in nodes.iter().zip(values_m) {
            self.constraints.insert(self.dofmap.dof(n, component), v);
        }
        self.rebuild_bc()
    }

    /// Fixes the given components of `nodes` (zero displacement).
    pub fn fix_nodes(&mut self, nodes: &[usize], components: &[usize]) -> Result<()> {
        Self::check_components(components)?;
        for &c in components {
            self.prescribe_nodes(nodes, c, 0.0)?;
        }
        Ok(())
    }

    /// Fixes `components` (0 = x, 1 = y) of the node set or boundary tag `name`.
    pub fn fix(&mut self, name: &str, components: &[usize]) -> Result<()> {
        let nodes = self.mesh.nodes_named(name)?;
        self.fix_nodes(&nodes, components)
    }

    /// Prescribes `component` of the node set or boundary tag `name` to `value_m` [m].
    pub fn prescribe(&mut self, name: &str, component: usize, value_m: f64) -> Result<()> {
        let nodes = self.mesh.nodes_named(name)?;
        self.prescribe_nodes(&nodes, component, value_m)
    }

    /// Removes all Dirichlet conditions.
    pub fn clear_constraints(&mut self) -> Result<()> {
        self.constraints.clear();
        self.rebuild_bc()
    }

    /// The Dirichlet conditions (dofs sorted).
    pub fn dirichlet(&self) -> &DirichletBc {
        &self.bc
    }
    /// Prescribed values [m] of the constrained dofs, in the order of `dirichlet().dofs()`.
    pub fn prescribed_values(&self) -> &[f64] {
        &self.bc_values
    }
    /// The unconstrained dofs, sorted.
    pub fn free_dofs(&self) -> Vec<usize> {
        self.bc.free_dofs()
    }

    /// Sets the constrained entries of `u` to `scale` times their prescribed values.
    pub fn set_prescribed(&self, u: &mut [f64], scale: f64) {
        for (&d, &g) in self.bc.dofs().iter().zip(&self.bc_values) {
            u[d] = scale * g;
        }
    }

    /// Makes `(jacobian, residual)` respect the constraints for a Newton increment:
    /// zero residual, and rows and columns of the constrained dofs replaced by the
    /// (scaled) identity.
    pub fn apply_constraints(&self, jacobian: Option<&mut [f64]>, residual: Option<&mut [f64]>) {
        if let Some(j) = jacobian {
            self.bc.apply(self.assembler.pattern(), j, None, None);
        }
        if let Some(r) = residual {
            self.bc.zero_constrained(r);
        }
    }

    // ----- loads -----

    fn tag_edges(&self, tag: &str) -> Result<Vec<[usize; 2]>> {
        let e = self.mesh.edges_with_tag(tag)?;
        if e.is_empty() {
            return Err(FemError::InvalidInput(format!(
                "boundary tag '{tag}' has no edges"
            )));
        }
        Ok(e.iter().map(|e| e.nodes).collect())
    }

    /// Adds a follower pressure `pressure_pa` [Pa] (positive pushes into the body) on
    /// the edges tagged `tag`; returns its index for [`SolidModel::set_pressure`].
    pub fn add_pressure(&mut self, tag: &str, pressure_pa: f64) -> Result<usize> {
        if !pressure_pa.is_finite() {
            return Err(FemError::InvalidInput(format!(
                "pressure {pressure_pa} Pa on '{tag}' is not finite"
            )));
        }
        let edges = self.tag_edges(tag)?;
        let pattern = self.assembler.pattern().clone();
        for e in &edges {
            let slots = Self::one_edge_slots(&pattern, e, tag)?;
            self.pressure_slots.push(slots);
        }
        self.pressures.push(PressureLoad {
            tag: tag.to_string(),
            edges,
            pressure_pa,
        });
        Ok(self.pressures.len() - 1)
    }

    /// Changes the value [Pa] of pressure load `index`.
    pub fn set_pressure(&mut self, index: usize, pressure_pa: f64) -> Result<()> {
        let n = self.pressures.len();
        let p = self.pressures.get_mut(index).ok_or_else(|| {
            FemError::InvalidInput(format!(
                "pressure load {index} does not exist ({n} defined)"
            ))
        })?;
        if !pressure_pa.is_finite() {
            return Err(FemError::InvalidInput(format!(
                "pressure {pressure_pa} Pa is not finite"
            )));
        }
        p.pressure_pa = pressure_pa;
        Ok(())
    }

    /// Adds a dead traction `traction_pa` [Pa] (force per reference length and depth) on
    /// the edges tagged `tag`.
    pub fn add_traction(&mut self, tag: &str, traction_pa: [f64; 2]) -> Result<usize> {
        if !(traction_pa[0].is_finite() && traction_pa[1].is_finite()) {
            return Err(FemError::InvalidInput(format!(
                "traction {traction_pa:?} Pa on '{tag}' is not finite"
            )));
        }
        let edges = self.tag_edges(tag)?;
        self.tractions.push(TractionLoad {
            tag: tag.to_string(),
            edges,
            traction_pa,
        });
        Ok(self.tractions.len() - 1)
    }

    /// Sets the external nodal forces [N/m] (a full dof vector; e.g. the fluid load).
    pub fn set_nodal_forces(&mut self, forces: &[f64]) -> Result<()> {
        if forces.len() != self.n_dofs() {
            return Err(FemError::InvalidInput(format!(
                "nodal forces of length {} for a model with {} dofs",
                forces.len(),
                self.n_dofs()
            )));
        }
        if let Some(i) = forces.iter().position(|f| !f.is_finite()) {
            return Err(FemError::InvalidInput(format!(
                "nodal force at dof {i} is not finite"
            )));
        }
        self.nodal_forces.copy_from_slice(forces);
        Ok(())
    }

    /// The external nodal forces [N/m].
    pub fn nodal_forces(&self) -> &[f64] {
        &self.nodal_forces
    }

    /// Adds a constant body force per unit mass `acceleration_m_s2` [m/s^2] (gravity:
    /// `[0, -9.81]`) on the cells of `region` (all cells if `None`), as the consistent
    /// nodal forces `f_a = int rho N_a b dA` [N/m], i.e. the region's consistent mass
    /// matrix times the repeated `b` (exact, since the shape functions sum to one).
    /// A dead load: scaled by the load factor in static steps like the other loads.
    pub fn add_body_force(
        &mut self,
        region: Option<u32>,
        acceleration_m_s2: [f64; 2],
    ) -> Result<()> {
        if !(acceleration_m_s2[0].is_finite() && acceleration_m_s2[1].is_finite()) {
            return Err(FemError::InvalidInput(format!(
                "body force {acceleration_m_s2:?} m/s^2 is not finite"
            )));
        }
        if let Some(r) = region {
            if !self.mesh.region_ids().contains(&r) {
                return Err(FemError::InvalidInput(format!(
                    "body force on region {r}: no such region (regions {:?})",
                    self.mesh.region_ids()
                )));
            }
        }
        let mut m = CscMatrix::zeros(self.assembler.pattern().clone());
        let (geom, mats, cm, mesh) = (
            &self.geometry,
            &self.materials,
            &self.cell_material,
            &self.mesh,
        );
        self.assembler.assemble(
            Some(&mut m.values),
            None,
            || (),
            |_, ls| {
                let e = ls.element;
                let in_region = match region {
                    None => true,
                    Some(r) => mesh.region(e) == r,
                };
                if in_region {
                    element::mass(&geom[e], mats[cm[e]].1.density_kg_m3, ls.matrix);
                }
                Ok(())
            },
        )?;
        let n = self.n_dofs();
        let b: Vec<f64> = (0..n).map(|i| acceleration_m_s2[i % 2]).collect();
        let mut f = vec![0.0; n];
        m.mul_vec(&b, &mut f);
        for (a, x) in self.body_forces.iter_mut().zip(&f) {
            *a += x;
        }
        Ok(())
    }

    /// The consistent nodal forces of the body forces added so far [N/m].
    pub fn body_forces(&self) -> &[f64] {
        &self.body_forces
    }

    /// Writes `f_ext(u) = scale (pressures(u) + tractions + nodal forces + body forces)` into `out`
    /// and, if given, subtracts `scale d f_ext / d u` (the follower-pressure stiffness)
    /// from `jacobian`.
    pub fn external_force(
        &self,
        u: &[f64],
        scale: f64,
        out: &mut [f64],
        jacobian: Option<&mut [f64]>,
    ) {
        for ((o, f), b) in out
            .iter_mut()
            .zip(&self.nodal_forces)
            .zip(&self.body_forces)
        {
            *o = scale * (f + b);
        }
        let x = |n: usize| {
            let p = self.mesh.node(n);
            [p[0] + u[2 * n], p[1] + u[2 * n + 1]]
        };
        for load in &self.pressures {
            let p = scale * load.pressure_pa;
            for e in &load.edges {
                let f = pressure_edge_force(p, x(e[0]), x(e[1]));
                out[2 * e[0]] += f[0];
                out[2 * e[0] + 1] += f[1];
                out[2 * e[1]] += f[2];
                out[2 * e[1] + 1] += f[3];
            }
        }
        for load in &self.tractions {
            for e in &load.edges {
                let (a, b) = (self.mesh.node(e[0]), self.mesh.node(e[1]));
                let l0 = (b[0] - a[0]).hypot(b[1] - a[1]);
                for n in [e[0], e[1]] {
                    out[2 * n] += scale * 0.5 * l0 * load.traction_pa[0];
                    out[2 * n + 1] += scale * 0.5 * l0 * load.traction_pa[1];
                }
            }
        }
        if let Some(jac) = jacobian {
            let mut k = 0;
            for load in &self.pressures {
                let t = pressure_edge_tangent(scale * load.pressure_pa);
                for _ in &load.edges {
                    let slots = &self.pressure_slots[k];
                    for r in 0..4 {
                        for c in 0..4 {
                            jac[slots[r * 4 + c]] -= t[r][c];
                        }
                    }
                    k += 1;
                }
            }
        }
    }

    // ----- internal forces -----

    /// Internal force `f_int(u)` [N/m] into `force` and tangent `K_T(u)` into `tangent`
    /// (values on [`SolidModel::pattern`]); either may be omitted. Fails (naming the
    /// element) if an element inverts.
    pub fn internal_force(
        &mut self,
        u: &[f64],
        force: Option<&mut [f64]>,
        tangent: Option<&mut [f64]>,
    ) -> Result<()> {
        if u.len() != self.n_dofs() {
            return Err(FemError::InvalidInput(format!(
                "displacement of length {} for a model with {} dofs",
                u.len(),
                self.n_dofs()
            )));
        }
        let (geom, mats, cm, form) = (
            &self.geometry,
            &self.materials,
            &self.cell_material,
            self.formulation,
        );
        let want_k = tangent.is_some();
        let want_f = force.is_some();
        self.assembler.assemble(
            tangent,
            force,
            || (),
            |_, ls| {
                let e = ls.element;
                let nd = ls.dofs.len();
                let mut ue = [0.0; MAX_DOFS];
                for (k, &d) in ls.dofs.iter().enumerate() {
                    ue[k] = u[d];
                }
                element::internal_force(
                    &geom[e],
                    &mats[cm[e]].1,
                    form,
                    &ue[..nd],
                    if want_f { Some(ls.vector) } else { None },
                    if want_k { Some(ls.matrix) } else { None },
                )?;
                Ok(())
            },
        )
    }

    /// Tangent stiffness `K_T(u)` as a matrix.
    pub fn tangent_matrix(&mut self, u: &[f64]) -> Result<CscMatrix> {
        let mut k = CscMatrix::zeros(self.pattern().clone());
        self.internal_force(u, None, Some(&mut k.values))?;
        Ok(k)
    }

    /// Stored strain energy `sum_e Pi_e(u)` [J/m].
    pub fn strain_energy(&self, u: &[f64]) -> Result<f64> {
        let mut total = 0.0;
        let mut ue = [0.0; MAX_DOFS];
        for c in 0..self.mesh.n_cells() {
            let nodes = self.mesh.cell(c);
            for (a, &n) in nodes.iter().enumerate() {
                ue[2 * a] = u[2 * n];
                ue[2 * a + 1] = u[2 * n + 1];
            }
            total += element::internal_force(
                &self.geometry[c],
                self.cell_material(c),
                self.formulation,
                &ue[..2 * nodes.len()],
                None,
                None,
            )?;
        }
        Ok(total)
    }

    /// Kinetic energy `v^T M v / 2` [J/m].
    pub fn kinetic_energy(&self, v: &[f64], work: &mut [f64]) -> f64 {
        self.mass.mul_vec(v, work);
        0.5 * v.iter().zip(work.iter()).map(|(a, b)| a * b).sum::<f64>()
    }

    // ----- stresses -----

    /// Cauchy and second Piola–Kirchhoff stresses per cell (F-bar stresses on quads).
    pub fn cell_stresses(&self, u: &[f64]) -> Result<Vec<CellStress>> {
        let mut out = Vec::with_capacity(self.mesh.n_cells());
        let mut ue = [0.0; MAX_DOFS];
        for c in 0..self.mesh.n_cells() {
            let nodes = self.mesh.cell(c);
            for (a, &n) in nodes.iter().enumerate() {
                ue[2 * a] = u[2 * n];
                ue[2 * a + 1] = u[2 * n + 1];
            }
            let g = &self.geometry[c];
            let m = self.cell_material(c);
            let mut cs = CellStress::default();
            let area = g.area();
            for q in 0..g.n_points {
                let f = element::effective_f(
                    g,
                    q,
                    &ue[..2 * nodes.len()],
                    self.formulation,
                    m.model.is_nonlinear(),
                )
                .map_err(|e| FemError::InvalidInput(format!("cell {c}: {e}")))?;
                let sig = m.cauchy(&f)?;
                let s = m.pk2(&f)?;
                let w = g.jxw[q] / area;
                for (k, idx) in [0usize, 3, 1, 4].iter().enumerate() {
                    cs.cauchy[k] += w * sig[*idx];
                    cs.pk2[k] += w * s[*idx];
                }
            }
            out.push(cs);
        }
        Ok(out)
    }

    /// Nodal stresses: area-weighted averages of the adjacent cell stresses.
    pub fn nodal_stresses(&self, u: &[f64]) -> Result<Vec<CellStress>> {
        let cells = self.cell_stresses(u)?;
        let mut out = vec![CellStress::default(); self.mesh.n_nodes()];
        let mut weight = vec![0.0; self.mesh.n_nodes()];
        for (c, cs) in cells.iter().enumerate() {
            let a = self.geometry[c].area();
            for &n in self.mesh.cell(c) {
                weight[n] += a;
                for k in 0..4 {
                    out[n].cauchy[k] += a * cs.cauchy[k];
                    out[n].pk2[k] += a * cs.pk2[k];
                }
            }
        }
        for (o, w) in out.iter_mut().zip(&weight) {
            for k in 0..4 {
                o.cauchy[k] /= w;
                o.pk2[k] /= w;
            }
        }
        Ok(out)
    }
}

/// The error of a quadratic cell given to the solid solver: its kernels (F-bar,
/// stack buffers of [`crate::solid::element::MAX_DOFS`] dofs) are for tri3/quad4.
pub(crate) fn quadratic_refused(c: usize, kind: crate::mesh::CellKind) -> FemError {
    FemError::InvalidMesh(format!(
        "cell {c} is {kind:?}: quadratic cells are not supported by the solid solver \
         (tri3/quad4 only; its F-bar formulation is for quad4)"
    ))
}
