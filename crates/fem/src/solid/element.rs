//! Total-Lagrangian element kernels: internal force, consistent tangent, mass.
//!
//! Everything is computed on the reference (undeformed) configuration, whose
//! shape-function gradients `grad_X N_a` and weights are precomputed once per cell
//! ([`CellGeometry`]). The displacement `u` gives `F = I + sum_a u_a (x) grad_X N_a`.
//!
//! **Quad4, F-bar.** Plain bilinear quads lock when `nu -> 0.5`. We use the F-bar
//! kinematics of de Souza Neto, Perić, Dutko & Owen (IJSS 33, 1996): at each Gauss
//! point `F_bar = (J_0 / J)^{1/2} F` (plane strain, so `det F_bar = J_0`), with
//! `F_0`, `J_0 = det F_0` at the cell centre. We insert `F_bar` into the stored
//! energy, `Pi_e = sum_q W(F_bar_q) w_q`, and take the internal force and tangent as
//! its exact first and second derivatives: the element is hyperelastic
//! (conservative, symmetric tangent, energy-conserving under the trapezoidal rule),
//! and its linearization at `u = 0` is the B-bar (selective volumetric) element, so
//! it is free of volumetric locking. With `z = (vec F, vec F_0)` and `s = (J_0/J)^{1/2}`:
//!
//! `dPi/dz = G^T P`, `G = dF_bar/dz = [s I, 0] + vec F (x) ds/dz`,
//! `d^2Pi/dz^2 = G^T A G + (P:F) d^2s/dz^2 + ds/dz (x) P^ + P^ (x) ds/dz`,
//!
//! `d ln s / dz = (-F^{-T}, F_0^{-T})/2`, `d^2 ln s / dF^2 = -(E/J - F^{-T} (x) F^{-T})/2`
//! (`E` the constant Hessian of `det`), and the same with `+` and `J_0` for `F_0`.
//! For the geometrically linear material the same construction uses the linearized
//! map `F_bar = F + (tr F_0 - tr F) I / 2` (B-bar).
//!
//! **Tri3** is the plain constant-strain triangle (it locks for `nu -> 0.5`: keep
//! triangles few; the Cook's-membrane test shows a few do not spoil the result).

// Index loops mirror the tensor index notation of the formulas above.
#![allow(clippy::needless_range_loop)]

use super::material::{inv_transpose, SolidMaterial};
use crate::element::reference_cell;
use crate::error::{FemError, Result};
use crate::mesh::{CellKind, Mesh};
use crate::quadrature::{quad_rule, triangle_rule};

/// How quadrilaterals are integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QuadFormulation {
    /// F-bar (locking-free for nearly incompressible materials). The default.
    FBar,
    /// Plain full (2 x 2) integration; locks as `nu -> 0.5` (kept for comparison).
    Standard,
}

/// Reference-configuration data of one cell, computed once.
#[derive(Debug, Clone)]
pub struct CellGeometry {
    pub kind: CellKind,
    pub n_nodes: usize,
    /// Quadrature points.
    pub n_points: usize,
    /// `grad_X N_a` at point q: `grads[q * n_nodes + a]`.
    pub grads: Vec<[f64; 2]>,
    /// `N_a` at point q.
    pub basis: Vec<f64>,
    /// `det(dX/dxi) w_q` [m^2].
    pub jxw: Vec<f64>,
    /// `grad_X N_a` at the cell centre (F-bar).
    pub centre_grads: Vec<[f64; 2]>,
}

fn physical_gradients(
    dref: &[[f64; 2]],
    coords: &[[f64; 2]],
    out: &mut [[f64; 2]],
) -> std::result::Result<f64, f64> {
    let mut j = [[0.0; 2]; 2];
    for (c, d) in coords.iter().zip(dref) {
        for a in 0..2 {
            for b in 0..2 {
                j[a][b] += c[a] * d[b];
            }
        }
    }
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    if det.is_nan() || det <= 0.0 || det.is_infinite() {
        return Err(det);
    }
    for (o, d) in out.iter_mut().zip(dref) {
        *o = [
            (d[0] * j[1][1] - d[1] * j[1][0]) / det,
            (-d[0] * j[0][1] + d[1] * j[0][0]) / det,
        ];
    }
    Ok(det)
}

impl CellGeometry {
    /// Precomputes cell `c` of `mesh` (2 x 2 Gauss on quads, 3-point rule on triangles:
    /// both integrate the consistent mass exactly).
    pub fn new(mesh: &Mesh, c: usize) -> Result<Self> {
        let kind = mesh.cell_kind(c);
        let el = reference_cell(kind);
        let rule = match kind {
            CellKind::Quad4 => quad_rule(2),
            CellKind::Tri3 => triangle_rule(2),
            CellKind::Tri6 | CellKind::Quad9 => {
                return Err(crate::solid::model::quadratic_refused(c, kind))
            }
        };
        let nn = el.n_nodes();
        let coords: Vec<[f64; 2]> = mesh.cell(c).iter().map(|&n| mesh.node(n)).collect();
        let nq = rule.len();
        let mut g = CellGeometry {
            kind,
            n_nodes: nn,
            n_points: nq,
            grads: vec![[0.0; 2]; nq * nn],
            basis: vec![0.0; nq * nn],
            jxw: vec![0.0; nq],
            centre_grads: vec![[0.0; 2]; nn],
        };
        let mut dref = vec![[0.0; 2]; nn];
        for q in 0..nq {
            el.populate_basis(rule.points[q], &mut g.basis[q * nn..(q + 1) * nn]);
            el.populate_basis_gradients(rule.points[q], &mut dref);
            let det = physical_gradients(&dref, &coords, &mut g.grads[q * nn..(q + 1) * nn])
                .map_err(|det| FemError::BadCell {
                    cell: c,
                    what: "inverted or degenerate",
                    corner: q,
                    det,
                })?;
            g.jxw[q] = det * rule.weights[q];
        }
        let centre = if kind.is_triangle() {
            [1.0 / 3.0, 1.0 / 3.0]
        } else {
            [0.0, 0.0]
        };
        el.populate_basis_gradients(centre, &mut dref);
        physical_gradients(&dref, &coords, &mut g.centre_grads).map_err(|det| {
            FemError::BadCell {
                cell: c,
                what: "inverted or degenerate",
                corner: 0,
                det,
            }
        })?;
        Ok(g)
    }

    /// Reference area [m^2].
    pub fn area(&self) -> f64 {
        self.jxw.iter().sum()
    }
}

/// Largest number of element dofs (quad4: 8).
pub const MAX_DOFS: usize = 8;

/// `vec F` at gradients `grads` (one per node) for element displacements `ue`
/// (interleaved `[u_0x, u_0y, u_1x, ...]`).
#[inline]
fn deformation_gradient(grads: &[[f64; 2]], ue: &[f64]) -> [f64; 4] {
    let mut f = [1.0, 0.0, 0.0, 1.0];
    for (a, g) in grads.iter().enumerate() {
        for i in 0..2 {
            for jj in 0..2 {
                f[i * 2 + jj] += ue[a * 2 + i] * g[jj];
            }
        }
    }
    f
}

/// Whether the F-bar construction is used on this cell.
#[inline]
pub fn uses_fbar(kind: CellKind, formulation: QuadFormulation) -> bool {
    kind == CellKind::Quad4 && formulation == QuadFormulation::FBar
}

/// The effective deformation gradient at point `q` (F-bar or plain), for stresses.
pub fn effective_f(
    geom: &CellGeometry,
    q: usize,
    ue: &[f64],
    formulation: QuadFormulation,
    nonlinear: bool,
) -> Result<[f64; 4]> {
    let nn = geom.n_nodes;
    let f = deformation_gradient(&geom.grads[q * nn..(q + 1) * nn], ue);
    if !uses_fbar(geom.kind, formulation) {
        return Ok(f);
    }
    let f0 = deformation_gradient(&geom.centre_grads, ue);
    if nonlinear {
        let (j, j0) = (f[0] * f[3] - f[1] * f[2], f0[0] * f0[3] - f0[1] * f0[2]);
        if !(j > 0.0 && j0 > 0.0) {
            return Err(FemError::InvalidInput(format!(
                "deformation gradient with det F = {j:.3e}, det F_0 = {j0:.3e} (element inverted)"
            )));
        }
        let s = (j0 / j).sqrt();
        Ok([s * f[0], s * f[1], s * f[2], s * f[3]])
    } else {
        let h = 0.5 * ((f0[0] + f0[3]) - (f[0] + f[3]));
        Ok([f[0] + h, f[1], f[2], f[3] + h])
    }
}

/// Stored energy of the cell and, if asked, its gradient (internal force, length
/// `2 n_nodes`) and Hessian (tangent, row-major `2 n_nodes` squared), *added* into
/// `force` and `tangent`.
pub fn internal_force(
    geom: &CellGeometry,
    mat: &SolidMaterial,
    formulation: QuadFormulation,
    ue: &[f64],
    mut force: Option<&mut [f64]>,
    mut tangent: Option<&mut [f64]>,
) -> Result<f64> {
    let nn = geom.n_nodes;
    let nd = 2 * nn;
    let fbar = uses_fbar(geom.kind, formulation);
    let nonlinear = mat.model.is_nonlinear();
    let nz = if fbar { 8 } else { 4 };
    let f0 = if fbar {
        deformation_gradient(&geom.centre_grads, ue)
    } else {
        [1.0, 0.0, 0.0, 1.0]
    };
    let g0 = if fbar && nonlinear {
        inv_transpose(&f0)?
    } else {
        [0.0; 4]
    };
    let j0 = f0[0] * f0[3] - f0[1] * f0[2];
    // bz[m][d]: d z_m / d u_d, z = (vec F, vec F_0).
    let mut bz = [[0.0; MAX_DOFS]; 8];
    if fbar {
        for (a, g) in geom.centre_grads.iter().enumerate() {
            for i in 0..2 {
                for jj in 0..2 {
                    bz[4 + i * 2 + jj][a * 2 + i] = g[jj];
                }
            }
        }
    }
    let mut energy = 0.0;
    for q in 0..geom.n_points {
        let grads = &geom.grads[q * nn..(q + 1) * nn];
        let w = geom.jxw[q];
        let f = deformation_gradient(grads, ue);
        for row in bz.iter_mut().take(4) {
            row.iter_mut().for_each(|v| *v = 0.0);
        }
        for (a, g) in grads.iter().enumerate() {
            for i in 0..2 {
                for jj in 0..2 {
                    bz[i * 2 + jj][a * 2 + i] = g[jj];
                }
            }
        }
        // F_bar, G = dF_bar/dz (4 x nz), and the second-derivative term H2 (nz x nz).
        let mut gm = [[0.0; 8]; 4];
        let mut h2 = [[0.0; 8]; 8];
        let fb;
        let mut s_z = [0.0; 8];
        let mut s_zz = [[0.0; 8]; 8];
        let mut s = 1.0;
        if !fbar {
            fb = f;
            for (m, row) in gm.iter_mut().enumerate() {
                row[m] = 1.0;
            }
        } else if !nonlinear {
            let h = 0.5 * ((f0[0] + f0[3]) - (f[0] + f[3]));
            fb = [f[0] + h, f[1], f[2], f[3] + h];
            let id = [1.0, 0.0, 0.0, 1.0];
            for k in 0..4 {
                gm[k][k] = 1.0;
                for m in 0..4 {
                    gm[k][m] -= 0.5 * id[k] * id[m];
                    gm[k][4 + m] += 0.5 * id[k] * id[m];
                }
            }
        } else {
            let g = inv_transpose(&f)?;
            let j = f[0] * f[3] - f[1] * f[2];
            s = (j0 / j).sqrt();
            fb = [s * f[0], s * f[1], s * f[2], s * f[3]];
            let mut ls_z = [0.0; 8];
            for m in 0..4 {
                ls_z[m] = -0.5 * g[m];
                ls_z[4 + m] = 0.5 * g0[m];
            }
            // Hessian of det in vector order: (0,3), (3,0) = 1; (1,2), (2,1) = -1.
            let e = |m: usize, n: usize| -> f64 {
                match (m, n) {
                    (0, 3) | (3, 0) => 1.0,
                    (1, 2) | (2, 1) => -1.0,
                    _ => 0.0,
                }
            };
            for m in 0..8 {
                s_z[m] = s * ls_z[m];
                for n in 0..8 {
                    let ls_mn = if m < 4 && n < 4 {
                        -0.5 * (e(m, n) / j - g[m] * g[n])
                    } else if m >= 4 && n >= 4 {
                        0.5 * (e(m - 4, n - 4) / j0 - g0[m - 4] * g0[n - 4])
                    } else {
                        0.0
                    };
                    s_zz[m][n] = s * (ls_z[m] * ls_z[n] + ls_mn);
                }
            }
            for k in 0..4 {
                gm[k][k] = s;
                for m in 0..8 {
                    gm[k][m] += f[k] * s_z[m];
                }
            }
        }
        let st = mat.stress(&fb)?;
        energy += w * st.energy;
        // dPi/dz = G^T P.
        let mut pz = [0.0; 8];
        for m in 0..nz {
            for k in 0..4 {
                pz[m] += gm[k][m] * st.pk1[k];
            }
        }
        if let Some(fo) = force.as_deref_mut() {
            for d in 0..nd {
                let mut v = 0.0;
                for m in 0..nz {
                    v += pz[m] * bz[m][d];
                }
                fo[d] += w * v;
            }
        }
        if let Some(kt) = tangent.as_deref_mut() {
            // Hz = G^T A G (+ F-bar second-derivative terms).
            let mut ag = [[0.0; 8]; 4];
            for k in 0..4 {
                for n in 0..nz {
                    let mut v = 0.0;
                    for l in 0..4 {
                        v += st.tangent[k][l] * gm[l][n];
                    }
                    ag[k][n] = v;
                }
            }
            for m in 0..nz {
                for n in 0..nz {
                    let mut v = 0.0;
                    for k in 0..4 {
                        v += gm[k][m] * ag[k][n];
                    }
                    h2[m][n] = v;
                }
            }
            if fbar && nonlinear {
                let beta: f64 = (0..4).map(|k| st.pk1[k] * f[k]).sum();
                for m in 0..8 {
                    for n in 0..8 {
                        let pm = if m < 4 { st.pk1[m] } else { 0.0 };
                        let pn = if n < 4 { st.pk1[n] } else { 0.0 };
                        h2[m][n] += beta * s_zz[m][n] + s_z[m] * pn + pm * s_z[n];
                    }
                }
            }
            let _ = s;
            // K = Bz^T Hz Bz.
            let mut hb = [[0.0; MAX_DOFS]; 8];
            for m in 0..nz {
                for d in 0..nd {
                    let mut v = 0.0;
                    for n in 0..nz {
                        v += h2[m][n] * bz[n][d];
                    }
                    hb[m][d] = v;
                }
            }
            for d1 in 0..nd {
                for d2 in 0..nd {
                    let mut v = 0.0;
                    for m in 0..nz {
                        v += bz[m][d1] * hb[m][d2];
                    }
                    kt[d1 * nd + d2] += w * v;
                }
            }
        }
    }
    Ok(energy)
}

/// Consistent mass `rho int N_a N_b dV` (times the identity per component), added into
/// `mass` (row-major, `2 n_nodes` squared).
pub fn mass(geom: &CellGeometry, rho: f64, mass: &mut [f64]) {
    let nn = geom.n_nodes;
    let nd = 2 * nn;
    for q in 0..geom.n_points {
        let n = &geom.basis[q * nn..(q + 1) * nn];
        let w = rho * geom.jxw[q];
        for a in 0..nn {
            for b in 0..nn {
                let v = w * n[a] * n[b];
                mass[(2 * a) * nd + 2 * b] += v;
                mass[(2 * a + 1) * nd + 2 * b + 1] += v;
            }
        }
    }
}
