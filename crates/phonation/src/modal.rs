//! Modal analyses of the phonation model: natural frequencies of a vocal fold and
//! formants of the vocal tract.
//!
//! The fold: undamped small-vibration modes `K_0 phi = omega^2 M phi` of one fold
//! in plane strain, clamped at its lateral end (both components), with the layer
//! materials, by the solid model of the core (F-bar quads, so Poisson 0.49 does not
//! lock) and its shift-invert Lanczos. The tract: Helmholtz modes of the
//! supraglottal air (the glottis closed at the top of the medial wall, rigid walls
//! and fold surfaces, `p = 0` at the lips) by [`voxrs_flow::acoustic`].

use crate::airway_mesh::{submesh, AirwayMesh, SUPRAGLOTTAL};
use crate::error::Result;
use crate::fold_mesh::{FoldMesh, EPITHELIUM, LIGAMENT, MUSCLE, SLP};
use voxrs_fem::eigen::{lowest_eigenpairs_constrained, EigenOptions};
use voxrs_fem::mesh::Mesh;
use voxrs_fem::solid::{MaterialModel, SolidMaterial, SolidModel};

/// Isotropic linear-elastic properties of one tissue layer (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayerMaterial {
    pub youngs_modulus_pa: f64,
    pub poisson_ratio: f64,
    pub density_kg_m3: f64,
    pub rayleigh_alpha_per_s: f64,
    pub rayleigh_beta_s: f64,
}

/// The paper's Table 2 (density 1040 kg/m^3 throughout) with its Rayleigh coefficients,
/// in layer order epithelium, SLP, ligament, muscle.
pub const PAPER_MATERIALS: [LayerMaterial; 4] = [
    LayerMaterial {
        youngs_modulus_pa: 25_000.0,
        poisson_ratio: 0.49,
        density_kg_m3: 1040.0,
        rayleigh_alpha_per_s: 116.5279,
        rayleigh_beta_s: 0.0004,
    },
    LayerMaterial {
        youngs_modulus_pa: 2_000.0,
        poisson_ratio: 0.49,
        density_kg_m3: 1040.0,
        rayleigh_alpha_per_s: 60.3776,
        rayleigh_beta_s: 0.0006,
    },
    LayerMaterial {
        youngs_modulus_pa: 8_000.0,
        poisson_ratio: 0.49,
        density_kg_m3: 1040.0,
        rayleigh_alpha_per_s: 116.5279,
        rayleigh_beta_s: 0.0004,
    },
    LayerMaterial {
        youngs_modulus_pa: 65_000.0,
        poisson_ratio: 0.40,
        density_kg_m3: 1040.0,
        rayleigh_alpha_per_s: 116.5279,
        rayleigh_beta_s: 0.0004,
    },
];

/// The lowest `n` natural frequencies (Hz) of one fold clamped at its lateral end
/// (tag `clamped`, or `{prefix}clamped` as the fold was meshed).
pub fn fold_frequencies(
    fold: &FoldMesh,
    layers: &[LayerMaterial; 4],
    n: usize,
) -> Result<Vec<f64>> {
    fold_frequencies_of_mesh(&fold.mesh, layers, n)
}

/// As [`fold_frequencies`] for any fold mesh with the layer region ids 1-4 and a tag
/// ending in `clamped` (a mesh of both folds gives each frequency twice).
pub fn fold_frequencies_of_mesh(
    mesh: &Mesh,
    layers: &[LayerMaterial; 4],
    n: usize,
) -> Result<Vec<f64>> {
    let ids = [EPITHELIUM, SLP, LIGAMENT, MUSCLE];
    let mats: Vec<(u32, SolidMaterial)> = ids
        .iter()
        .zip(layers)
        .map(|(&id, m)| {
            SolidMaterial::new(
                MaterialModel::LinearElastic,
                m.youngs_modulus_pa,
                m.poisson_ratio,
                m.density_kg_m3,
                0.0,
                0.0,
            )
            .map(|s| (id, s))
        })
        .collect::<std::result::Result<_, _>>()?;
    let clamped = mesh
        .tag_names()
        .iter()
        .find(|t| t.ends_with("clamped"))
        .cloned()
        .unwrap_or_else(|| "clamped".into());
    let present = mesh.region_ids();
    let mats: Vec<(u32, SolidMaterial)> = mats
        .into_iter()
        .filter(|(id, _)| present.contains(id))
        .collect();
    let mut model = SolidModel::new(mesh.clone(), &mats)?;
    model.fix(&clamped, &[0, 1])?;
    // The core's default (shift 0, residual 1e-10) stalls on fine nearly
    // incompressible folds; a shift under the lowest mode and a residual of 1e-8
    // (frequencies to ~1e-16 relative, as the eigenvalue error is quadratic in the
    // residual) converge in a small basis.
    let opts = EigenOptions {
        shift: -(2.0 * std::f64::consts::PI * 10.0).powi(2),
        tol: 1e-8,
        max_basis: 400,
    };
    let pairs = lowest_eigenpairs_constrained(
        model.stiffness_matrix0(),
        model.mass_matrix(),
        &model.free_dofs(),
        n,
        opts,
    )?;
    Ok(pairs
        .values
        .iter()
        .map(|l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
        .collect())
}

/// The lowest `n` formants (Hz) of the supraglottal air of `air` at sound speed
/// `sound_speed` (m/s).
pub fn tract_formants(air: &AirwayMesh, sound_speed: f64, n: usize) -> Result<Vec<f64>> {
    tract_formants_of_mesh(&air.mesh, sound_speed, n)
}

/// As [`tract_formants`] for any air mesh with an `outlet` tag: its supraglottal
/// region if it has one (region id 12 or a region named `supraglottal`), else all of it.
pub fn tract_formants_of_mesh(mesh: &Mesh, sound_speed: f64, n: usize) -> Result<Vec<f64>> {
    let id = mesh.region_id("supraglottal").or_else(|| {
        mesh.region_ids()
            .contains(&SUPRAGLOTTAL)
            .then_some(SUPRAGLOTTAL)
    });
    let tract = match id {
        Some(id) => submesh(mesh, &[id])?,
        None => mesh.clone(),
    };
    Ok(voxrs_flow::acoustic::helmholtz_modes(&tract, sound_speed, &["outlet"], n)?.frequencies_hz)
}
