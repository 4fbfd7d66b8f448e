//! The phonation model built from a case: both folds, the left fold alone (for
//! its modes and as the template of the air interface) and the air with probes.

use crate::airway_mesh::{airway_mesh, AirwayMesh};
use crate::case::Case;
use crate::error::{PhonationError, Result};
use crate::fold_mesh::{fold_pair, FoldMesh};
use crate::m5::M5Outline;
use crate::modal::{fold_frequencies, tract_formants};
use voxrs_fem::mesh::Mesh;

/// Meshes of a case.
#[derive(Debug, Clone)]
pub struct PhonationModel {
    /// Both folds (regions 1-4; tags `left_*`, `right_*`, `fold_surface`, `contact`, `clamped`).
    pub folds: Mesh,
    /// The left fold alone.
    pub left_fold: FoldMesh,
    /// The air (trachea, glottis, tract).
    pub air: AirwayMesh,
}

impl PhonationModel {
    /// Builds the built-in geometry of `case`.
    pub fn build(case: &Case) -> Result<Self> {
        if case.geometry.mesh_files.is_some() {
            return Err(PhonationError::field(
                "geometry.mesh_files",
                "Gmsh meshes replace the built-in geometry and are read by the Python package",
                "a [geometry.mesh_files] table",
                "voxrs.load_case(path).fold_mesh() / .air_mesh(), or remove the table",
            ));
        }
        let outline = M5Outline::new(case.m5_params())?;
        let (folds, left_fold) = fold_pair(&outline, &case.layers(), case.fold_counts())?;
        let air = airway_mesh(&left_fold, &case.airway_params()?)?;
        Ok(PhonationModel {
            folds,
            left_fold,
            air,
        })
    }

    /// The fold's lowest `case.output.fold_modes` natural frequencies and the tract's
    /// lowest `case.output.formants` formants, Hz, ascending.
    pub fn modal(&self, case: &Case) -> Result<(Vec<f64>, Vec<f64>)> {
        let fold = fold_frequencies(
            &self.left_fold,
            &case.layer_materials(),
            case.output.fold_modes as usize,
        )?;
        let tract = tract_formants(
            &self.air,
            case.air.sound_speed_m_s,
            case.output.formants as usize,
        )?;
        Ok((fold, tract))
    }
}
