//! Acoustic modal analysis: resonances of the 2D Helmholtz operator on a mesh.
//!
//! Pressure modes `p` with `-Δp = (ω/c)^2 p` in the air, `∂p/∂n = 0` on every
//! boundary not listed (rigid walls, a closed glottis: natural conditions), and
//! `p = 0` on the tagged boundaries listed in `pressure_release_tags` (the lips).
//! With Q1/P1 elements the weak form gives the generalized eigenproblem
//!
//! ```text
//! K p = ω² M p,   K = ∫ ∇φ_i · ∇φ_j,   M = (1/c²) ∫ φ_i φ_j,
//! ```
//!
//! solved for its lowest pairs by the core's shift-invert Lanczos on the free
//! dofs. The resonance frequencies `f = ω / 2π` are the formants of a vocal tract.
//! The shift is a small negative `ω²`, so `K - σM` is positive definite. A domain
//! needs a pressure-release boundary: without one the lowest mode is the constant
//! (`ω = 0`), which the core solver's relative residual test cannot accept.

use voxrs_fem::assembly::Assembler;
use voxrs_fem::dofmap::DofMap;
use voxrs_fem::eigen::{lowest_eigenpairs_constrained, EigenOptions, EigenPairs};
use voxrs_fem::element::CellValues;
use voxrs_fem::kernels::{add_diffusion, add_mass};
use voxrs_fem::mesh::Mesh;
use voxrs_fem::sparse::CscMatrix;
use voxrs_fem::{FemError, Result};

/// Acoustic modes of a mesh.
#[derive(Debug, Clone)]
pub struct AcousticModes {
    /// Resonance frequencies, ascending, Hz.
    pub frequencies_hz: Vec<f64>,
    /// The eigenpairs (`λ = ω²`, pressure mode shapes per node, `M`-orthonormal).
    pub pairs: EigenPairs,
}

/// The `n_modes` lowest resonances of the air in `mesh` with sound speed
/// `sound_speed` (m/s) and `p = 0` on the edges of `pressure_release_tags`.
pub fn helmholtz_modes(
    mesh: &Mesh,
    sound_speed: f64,
    pressure_release_tags: &[&str],
    n_modes: usize,
) -> Result<AcousticModes> {
    if !(sound_speed.is_finite() && sound_speed > 0.0) {
        return Err(FemError::InvalidInput(format!(
            "sound speed must be a positive number of m/s, got {sound_speed}"
        )));
    }
    let dofs = DofMap::new(mesh.n_nodes(), 1)?;
    let (flat, offsets) = dofs.cell_dofs(mesh);
    let mut asm = Assembler::new(dofs.n_dofs(), &flat, &offsets, &[])?;
    let pattern = asm.pattern().clone();
    let mut k = CscMatrix::zeros(pattern.clone());
    let mut m = CscMatrix::zeros(pattern);
    let inv_c2 = 1.0 / (sound_speed * sound_speed);
    let kernel = |with_mass: bool| {
        move |state: &mut (CellValues, Vec<[f64; 2]>), local: &mut voxrs_fem::LocalSystem| {
            let (cv, coords) = state;
            mesh.cell_coords_into(local.element, coords);
            cv.reinit(mesh.cell_kind(local.element), coords)?;
            let n = local.n();
            if with_mass {
                add_mass(cv, inv_c2, 1, 0, n, local.matrix);
            } else {
                add_diffusion(cv, 1.0, 1, 0, n, local.matrix);
            }
            Ok(())
        }
    };
    // Degree 2 (exact Q1/P1 mass on affine cells, as verified); 4 when the mesh has
    // quadratic cells (exact P2/Q2 mass on straight cells).
    let degree = if mesh.cell_kinds().iter().any(|k| k.is_quadratic()) {
        4
    } else {
        2
    };
    let init = || (CellValues::new(degree), Vec::with_capacity(4));
    asm.assemble(Some(&mut k.values), None, init, kernel(false))?;
    asm.assemble(Some(&mut m.values), None, init, kernel(true))?;
    let mut fixed = vec![false; mesh.n_nodes()];
    for tag in pressure_release_tags {
        for n in mesh.tag_nodes(tag)? {
            fixed[n] = true;
        }
    }
    let free: Vec<usize> = (0..mesh.n_nodes()).filter(|&n| !fixed[n]).collect();
    if free.len() < n_modes {
        return Err(FemError::InvalidInput(format!(
            "{n_modes} acoustic modes requested, but only {} pressure dofs are free",
            free.len()
        )));
    }
    if free.len() == mesh.n_nodes() {
        return Err(FemError::InvalidInput(
            "acoustic modes need a pressure-release (p = 0) boundary tag".into(),
        ));
    }
    let opts = EigenOptions {
        shift: -(2.0 * std::f64::consts::PI * 1.0).powi(2),
        // Relative residual 1e-6: with cells from 0.02 to 5 mm the mass entries span
        // six decades and roundoff floors |K x - λ M x| / |λ M x| near 1e-8..1e-7, so
        // the core's default 1e-10 can stall; eigenvalue errors are of the order of
        // the residual squared, far below discretization error.
        tol: 1e-6,
        max_basis: 400,
    };
    let pairs = lowest_eigenpairs_constrained(&k, &m, &free, n_modes, opts)?;
    let frequencies_hz = pairs
        .values
        .iter()
        .map(|&l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
        .collect();
    Ok(AcousticModes {
        frequencies_hz,
        pairs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use voxrs_fem::mesh::{structured_rectangle, CellKind};

    /// Closed at y = 0, p = 0 at y = L: f_n = (2n - 1) c / 4L, second order in h.
    #[test]
    fn quarter_wave_duct_converges_at_second_order() {
        let (l, w, c) = (0.2, 0.01, 350.0);
        let exact = c / (4.0 * l);
        let mut errs = Vec::new();
        let mut hs = Vec::new();
        for &ny in &[20usize, 40, 80] {
            let mesh = structured_rectangle(2, ny, [0.0, 0.0], [w, l], CellKind::Quad4).unwrap();
            let modes = helmholtz_modes(&mesh, c, &["top"], 2).unwrap();
            errs.push((modes.frequencies_hz[0] - exact).abs() / exact);
            hs.push(l / ny as f64);
            assert!((modes.frequencies_hz[1] / modes.frequencies_hz[0] - 3.0).abs() < 0.02);
        }
        let n = errs.len() as f64;
        let (lx, ly): (Vec<f64>, Vec<f64>) = (
            hs.iter().map(|h| h.ln()).collect(),
            errs.iter().map(|e| e.ln()).collect(),
        );
        let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
        let slope = lx
            .iter()
            .zip(&ly)
            .map(|(x, y)| (x - mx) * (y - my))
            .sum::<f64>()
            / lx.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
        assert!((slope - 2.0).abs() < 0.1, "rate {slope}, errors {errs:?}");
    }

    #[test]
    fn triangles_give_the_quarter_wave_too() {
        let (l, c) = (0.1, 343.0);
        let mesh = structured_rectangle(80, 2, [0.0, 0.0], [l, 0.01], CellKind::Tri3).unwrap();
        let f = helmholtz_modes(&mesh, c, &["right"], 2)
            .unwrap()
            .frequencies_hz;
        for (n, fi) in f.iter().enumerate() {
            let exact = (2 * n + 1) as f64 * c / (4.0 * l);
            assert!((fi - exact).abs() / exact < 2e-3, "{f:?}");
        }
    }

    #[test]
    fn bad_inputs_are_named() {
        let mesh = structured_rectangle(2, 2, [0.0, 0.0], [1.0, 1.0], CellKind::Quad4).unwrap();
        assert!(helmholtz_modes(&mesh, -1.0, &["top"], 1).is_err());
        let e = helmholtz_modes(&mesh, 340.0, &["lips"], 1).unwrap_err();
        assert!(e.to_string().contains("lips"));
    }
}
