//! Natural frequencies and mass-normalized mode shapes of a solid model.
//!
//! Solves `K phi = omega^2 M phi` on the unconstrained dofs (Dirichlet dofs
//! removed, so constraints are honoured exactly) with the shift-invert Lanczos
//! solver of [`crate::eigen`] (one sparse LU of `K - sigma M`). `K` is the tangent at
//! the reference state (`K_0`) or, with [`natural_frequencies_at`], at a deformed
//! state `u` (including the geometric stiffness of the stresses there). Shapes are
//! M-orthonormal: `phi_i^T M phi_j = delta_ij`, zero at constrained dofs.

use super::model::SolidModel;
use crate::eigen::{lowest_eigenpairs_constrained, EigenOptions};
use crate::error::{FemError, Result};
use crate::sparse::CscMatrix;
use std::f64::consts::PI;

/// Natural modes: ascending frequencies and M-orthonormal shapes.
#[derive(Debug, Clone)]
pub struct Modes {
    /// Natural frequencies [Hz].
    pub freq_hz: Vec<f64>,
    /// Circular frequencies [rad/s].
    pub omega_rad_s: Vec<f64>,
    /// Mode shapes, mode `i` at `shapes[i * n_dofs .. (i + 1) * n_dofs]` (interleaved x, y).
    pub shapes: Vec<f64>,
    pub n_dofs: usize,
    /// Relative eigen-residuals `|K phi - omega^2 M phi| / |omega^2 M phi|`.
    pub residuals: Vec<f64>,
}

impl Modes {
    /// Number of modes.
    pub fn n_modes(&self) -> usize {
        self.freq_hz.len()
    }
    /// Shape of mode `i`.
    pub fn shape(&self, i: usize) -> &[f64] {
        &self.shapes[i * self.n_dofs..(i + 1) * self.n_dofs]
    }
}

fn solve(model: &SolidModel, k: &CscMatrix, n_modes: usize) -> Result<Modes> {
    let free = model.free_dofs();
    if n_modes == 0 || n_modes > free.len() {
        return Err(FemError::InvalidInput(format!(
            "n_modes = {n_modes} is not allowed (must be in 1..={} free dofs)",
            free.len()
        )));
    }
    let m = model.mass_matrix();
    let mut opts = EigenOptions::default();
    if model.dirichlet().dofs().is_empty() {
        // Rigid-body modes make K singular: shift slightly below zero, on the scale of
        // the stiffness-to-mass ratio of the diagonal.
        let n = k.n();
        let (mut kd, mut md) = (0.0, 0.0);
        for i in 0..n {
            kd += k.get(i, i);
            md += m.get(i, i);
        }
        opts.shift = -1e-6 * kd / md;
    }
    let pairs = lowest_eigenpairs_constrained(k, m, &free, n_modes, opts)?;
    let omega: Vec<f64> = pairs.values.iter().map(|&l| l.max(0.0).sqrt()).collect();
    Ok(Modes {
        freq_hz: omega.iter().map(|w| w / (2.0 * PI)).collect(),
        omega_rad_s: omega,
        shapes: pairs.vectors,
        n_dofs: pairs.n,
        residuals: pairs.residuals,
    })
}

/// The lowest `n_modes` natural modes about the reference state.
pub fn natural_frequencies(model: &SolidModel, n_modes: usize) -> Result<Modes> {
    solve(model, model.stiffness_matrix0(), n_modes)
}

/// The lowest `n_modes` natural modes about the deformed state `u` (tangent `K_T(u)`,
/// which includes the stress stiffness; follower loads are not included).
pub fn natural_frequencies_at(model: &mut SolidModel, u: &[f64], n_modes: usize) -> Result<Modes> {
    let k = model.tangent_matrix(u)?;
    solve(model, &k, n_modes)
}
