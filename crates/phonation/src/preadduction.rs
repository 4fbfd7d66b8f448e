//! The pre-adduction of the folds (paper, section 2.5): before the flow starts,
//! the two folds, `glottal_gap_mm` apart, are pushed together by a prescribed
//! medial displacement `adduction.lateral_displacement_mm` of both lateral ends, in
//! a static step.
//!
//! Both folds are free (no symmetry plane): each is clamped at its lateral end
//! (`left_clamped`, `right_clamped`: x prescribed, y fixed), and their surfaces
//! (`left_fold_surface`, `right_fold_surface`, within [`CONTACT_REACH_M`] of each
//! other) form one symmetric [`ContactPair`] with the case's Coulomb coefficient:
//! compressed by the adduction, the folds touch on the medial wall and on the
//! rounded edges beside it. The paper's count is over the medial wall
//! (`left_contact`, 24 epithelium edges). The folds first
//! move rigidly until they touch (half the gap each: no stress, no contact); the
//! rest of the lateral displacement is applied in load steps (Newton with the
//! contact's consistent tangent, augmented-Lagrangian updates at each). The
//! result is the initial state of the transient: displacements, stresses, the
//! contact pair with its state, and the quantities the paper reports.

use crate::case::Case;
use crate::error::{PhonationError, Result};
use crate::fold_mesh::{fold_pair, EPITHELIUM, LIGAMENT, MUSCLE, SLP};
use crate::m5::M5Outline;
use voxrs_contact::{ContactOptions, ContactPair, ContactResults};
use voxrs_fem::newton::NewtonOptions;
use voxrs_fem::solid::{solve_static_with, CellStress, MaterialModel, SolidMaterial, SolidModel};
use voxrs_fem::FemError;

/// Only parts of the two fold surfaces closer than this in the reference
/// configuration may touch (their couplings are reserved in the pattern): the
/// glottal region, well beyond the 0.2 mm gap and the amplitudes of phonation, but not
/// the inferior and superior surfaces, millimetres apart.
pub const CONTACT_REACH_M: f64 = 2e-3;

/// Tangential over normal penalty of the folds' contact. With the default 1, the
/// stick state of friction 1.0 under the pre-adduction's contact pressure flips
/// between stick and slip within the Newton iterations of the coupled time steps:
/// measured over the first 24 steps of the [i:] case, 3 to 18 iterations a step and
/// one step in three whose first predictor did not converge in 25 iterations; with
/// 0.1, 3 to 7 iterations and none failed (0.01 let the pre-adduction itself fail). The
/// elastic slip allowed while sticking, `mu p_N / eps_T`, is then ten times the
/// normal penetration at the same pressure: micrometres.
pub const FOLD_TANGENTIAL_RATIO: f64 = 0.1;

/// The state after the pre-adduction and what it reports.
#[derive(Debug, Clone)]
pub struct Preadduction {
    /// The model of both folds (materials, lateral ends prescribed at the adduction).
    pub model: SolidModel,
    /// The contact pair of the fold surfaces, with its committed state.
    pub pair: ContactPair,
    /// Displacement [m] (dof `2 n + c`).
    pub displacement_m: Vec<f64>,
    /// Cauchy and second Piola–Kirchhoff stress per cell [Pa].
    pub cell_stress: Vec<CellStress>,
    /// The pair's results (per-node pressure, gap, status; per-surface resultants).
    pub contact: ContactResults,
    /// Medial elements (segments of `left_contact`) in contact: the paper's count.
    pub contact_elements: usize,
    /// Medial elements of one fold (24 for the paper's mesh).
    pub medial_elements: usize,
    /// Contact length [m] along the fold surfaces, mean of the two folds.
    pub contact_length_m: f64,
    /// Largest nodal contact pressure [Pa].
    pub max_contact_pressure_pa: f64,
    /// Contact force on the left and on the right fold [N/m], per unit depth.
    pub left_force_n_per_m: [f64; 2],
    pub right_force_n_per_m: [f64; 2],
    /// Reaction at the left and right clamped ends [N/m], per unit depth (each
    /// balances its fold's contact force: an equilibrium check).
    pub left_clamp_reaction_n_per_m: [f64; 2],
    pub right_clamp_reaction_n_per_m: [f64; 2],
    /// Newton iterations of each solve (load steps and multiplier updates).
    pub newton_iterations: Vec<usize>,
}

/// The fold materials of `case` by region id.
pub fn fold_materials(case: &Case) -> Result<Vec<(u32, SolidMaterial)>> {
    let model = MaterialModel::parse(&case.materials.model)?;
    [EPITHELIUM, SLP, LIGAMENT, MUSCLE]
        .iter()
        .zip(case.layer_materials())
        .map(|(&id, m)| {
            Ok((
                id,
                SolidMaterial::new(
                    model,
                    m.youngs_modulus_pa,
                    m.poisson_ratio,
                    m.density_kg_m3,
                    m.rayleigh_alpha_per_s,
                    m.rayleigh_beta_s,
                )?,
            ))
        })
        .collect()
}

/// Runs the pre-adduction of `case` in `load_steps` load steps.
pub fn preadduction(case: &Case, load_steps: usize) -> Result<Preadduction> {
    if load_steps == 0 {
        return Err(PhonationError::Fem(FemError::InvalidInput(
            "pre-adduction load_steps = 0 is not allowed (must be >= 1)".into(),
        )));
    }
    if case.geometry.mesh_files.is_some() {
        return Err(PhonationError::field(
            "geometry.mesh_files",
            "the pre-adduction uses the built-in fold geometry",
            "a [geometry.mesh_files] table",
            "a case without [geometry.mesh_files]",
        ));
    }
    let outline = M5Outline::new(case.m5_params())?;
    let (mesh, left) = fold_pair(&outline, &case.layers(), case.fold_counts())?;
    let medial_elements = left.mesh.edges_with_tag("left_contact")?.len();
    let mats = fold_materials(case)?;
    let present = mesh.region_ids();
    let mats: Vec<_> = mats
        .into_iter()
        .filter(|(id, _)| present.contains(id))
        .collect();
    // the left fold moves towards the right one: the side of its centroid
    let centroid_x = |set: &str| -> Result<f64> {
        let nodes = mesh.nodes_named(set)?;
        Ok(nodes.iter().map(|&n| mesh.node(n)[0]).sum::<f64>() / nodes.len() as f64)
    };
    let towards_right = (centroid_x("right_fold")? - centroid_x("left_fold")?).signum();
    let d = case.adduction.lateral_displacement_mm * 1e-3;
    let mut model = SolidModel::new(mesh, &mats)?;
    model.prescribe("left_clamped", 0, towards_right * d)?;
    model.prescribe("right_clamped", 0, -towards_right * d)?;
    model.fix("left_clamped", &[1])?;
    model.fix("right_clamped", &[1])?;
    let opts = ContactOptions {
        reach_m: Some(CONTACT_REACH_M),
        tangential_ratio: FOLD_TANGENTIAL_RATIO,
        ..ContactOptions::with_friction(case.boundary.contact_friction)
    };
    let mut pair = ContactPair::surfaces(&model, "left_fold_surface", "right_fold_surface", opts)
        .map_err(FemError::from)?;
    // Up to touching, the folds move rigidly (no stress, no contact): start from
    // there, so that the load steps carry only the compression.
    let touch = d.min(0.5 * case.geometry.fold.glottal_gap_mm * 1e-3);
    let mut u = vec![0.0; model.n_dofs()];
    for (set, sign) in [("left_fold", towards_right), ("right_fold", -towards_right)] {
        for n in model.mesh().nodes_named(set)? {
            u[2 * n] = sign * touch;
        }
    }
    let mut rep = solve_static_with(
        &mut model,
        &mut u,
        load_steps,
        NewtonOptions::default(),
        &mut [&mut pair],
    )?;
    // The transient's contact is the penalty alone: solve the state again without
    // multipliers, so that the state handed on is in equilibrium in that formulation
    // (a first time step from it sees the same contact force).
    let settle = pair.settle(&mut model, &mut u, 1, NewtonOptions::default())?;
    rep.steps.extend(settle);
    let contact = pair.results();
    let (l, r) = (&contact.surfaces[0], &contact.surfaces[1]);
    let medial = |side: &str, s: &voxrs_contact::SurfaceResults| -> Result<(usize, f64)> {
        let edges = model.mesh().edges_with_tag(&format!("{side}_contact"))?;
        let is_medial = |seg: &[usize; 2]| {
            edges
                .iter()
                .any(|e| e.nodes == *seg || e.nodes == [seg[1], seg[0]])
        };
        let mut count = 0;
        let mut length = 0.0;
        for (k, seg) in s.segments.iter().enumerate() {
            if is_medial(seg) && s.segment_status[k].is_closed() {
                count += 1;
            }
        }
        for (k, seg) in s.segments.iter().enumerate() {
            let closed = seg
                .iter()
                .filter(|n| {
                    s.nodes
                        .binary_search(n)
                        .is_ok_and(|i| s.status[i].is_closed())
                })
                .count();
            let (a, b) = (model.mesh().node(seg[0]), model.mesh().node(seg[1]));
            length += (b[0] - a[0]).hypot(b[1] - a[1]) * closed as f64 / 2.0;
            let _ = k;
        }
        Ok((count, length))
    };
    let (left_medial, left_length) = medial("left", l)?;
    let (_, right_length) = medial("right", r)?;
    // reactions: the internal force at the clamped dofs (the contact acts on the
    // medial walls only, so it does not enter there)
    let mut fint = vec![0.0; model.n_dofs()];
    model.internal_force(&u, Some(&mut fint), None)?;
    let reaction = |tag: &str| -> Result<[f64; 2]> {
        let mut f = [0.0; 2];
        for n in model.mesh().tag_nodes(tag)? {
            f[0] += fint[2 * n];
            f[1] += fint[2 * n + 1];
        }
        Ok(f)
    };
    let max_p = l
        .pressure_pa
        .iter()
        .chain(&r.pressure_pa)
        .fold(0.0f64, |a, &b| a.max(b));
    Ok(Preadduction {
        displacement_m: u.clone(),
        cell_stress: model.cell_stresses(&u)?,
        contact_elements: left_medial,
        medial_elements,
        contact_length_m: 0.5 * (left_length + right_length),
        max_contact_pressure_pa: max_p,
        left_force_n_per_m: l.force_n_per_m,
        right_force_n_per_m: r.force_n_per_m,
        left_clamp_reaction_n_per_m: reaction("left_clamped")?,
        right_clamp_reaction_n_per_m: reaction("right_clamped")?,
        newton_iterations: rep.steps.iter().map(|s| s.iterations).collect(),
        contact,
        model,
        pair,
    })
}
