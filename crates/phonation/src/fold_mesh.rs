//! Layered, structured quad meshes of the M5 vocal folds.
//!
//! The fluid-facing outline is split into three sections (inferior surface with
//! the entrance arc, medial wall, exit arc with the superior surface). Nodes are
//! laid along each section: uniformly on the medial wall (24 edges by default: the
//! contact surface of the paper), geometrically graded on the other two from the
//! medial edge size at the glottis to about 0.6 mm laterally. The same section
//! parameters are laid along the exact inner offsets at the layer depths
//! (epithelium, SLP, ligament: [`crate::m5::M5Outline::offset`]), so each layer is a
//! band of mapped quads whose rows are the offsets: layer boundaries lie exactly at
//! their nominal depth. Columns follow the outline piece by piece (line to offset
//! line, arc to offset arc at the same angle); where an arc has vanished in a deep
//! offset (radius smaller than the depth) its columns meet in the corner and the
//! cells there become triangles, a fan about the corner. The muscle, bounded by the deepest offset and the clamped
//! lateral end, is a four-sided patch filled by transfinite interpolation whose
//! sides are the inner curve's three sections and the lateral end.
//!
//! Regions: 1 epithelium, 2 SLP, 3 ligament, 4 muscle. Tags (with a prefix such as
//! `left_`): `fold_surface` (the whole fluid-facing outline), `contact` (the medial
//! wall, 24 edges by default), `clamped` (the lateral end).

use crate::error::{PhonationError, Result};
use crate::geom::Seg;
use crate::geom::{graded_params, reversed_params, row_edges, ruled_rows, tfi_patch, MeshBuilder};
use crate::m5::{M5Outline, Sections};
use voxrs_fem::mesh::Mesh;

/// Region ids of the layers.
pub const EPITHELIUM: u32 = 1;
/// Region id of the superficial lamina propria.
pub const SLP: u32 = 2;
/// Region id of the vocal ligament.
pub const LIGAMENT: u32 = 3;
/// Region id of the vocalis muscle.
pub const MUSCLE: u32 = 4;
/// Region names by id.
pub const LAYER_NAMES: [(u32, &str); 4] = [
    (EPITHELIUM, "epithelium"),
    (SLP, "slp"),
    (LIGAMENT, "ligament"),
    (MUSCLE, "muscle"),
];

/// Thicknesses of the three outer layers (m); the muscle is the rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayerThickness {
    pub epithelium_m: f64,
    pub slp_m: f64,
    pub ligament_m: f64,
}

impl Default for LayerThickness {
    /// Epithelium 0.05 mm and SLP 1.00 mm (paper, Table 1); ligament 0.55 mm, our
    /// choice (unpublished; docs/references.md R2: 0.5-0.6 mm is what 70.65/142.54 Hz imply).
    fn default() -> Self {
        LayerThickness {
            epithelium_m: 0.05e-3,
            slp_m: 1.0e-3,
            ligament_m: 0.55e-3,
        }
    }
}

/// Element counts of a fold mesh at a density factor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FoldCounts {
    /// Edges on the inferior section (and on the superior one).
    pub lateral_sections: usize,
    /// Edges on the medial wall (the contact surface); the half arcs beside it in the
    /// medial section get edges of the same size.
    pub medial: usize,
    /// Rows through the epithelium, SLP, ligament.
    pub rows: [usize; 3],
}

impl FoldCounts {
    /// Counts at `density` (1 = default, about 2 700 quads a fold; counts scale linearly).
    pub fn at_density(density: f64) -> Self {
        let r = |n: f64| ((n * density).round() as usize).max(1);
        FoldCounts {
            lateral_sections: r(38.0).max(4),
            medial: r(24.0).max(2),
            rows: [r(1.0), r(6.0), r(3.0)],
        }
    }
}

/// One meshed fold with the data the airway mesher needs.
#[derive(Debug, Clone)]
pub struct FoldMesh {
    pub mesh: Mesh,
    pub outline: M5Outline,
    pub layers: LayerThickness,
    pub counts: FoldCounts,
    /// Nodes of the fluid-facing outline, from the inferior lateral end to the superior
    /// lateral end (metres): the points the air mesh shares.
    pub surface_points: Vec<[f64; 2]>,
    /// Indices in `surface_points` of the bottom and the top of the medial wall.
    pub wall_nodes: (usize, usize),
}

/// Points of curve `s` at the section parameters.
fn section_points(s: &Sections, t_inf: &[f64], t_med: &[f64], t_sup: &[f64]) -> Vec<[f64; 2]> {
    let mut p = s.inferior.points(t_inf);
    p.extend(s.medial.points(t_med).into_iter().skip(1));
    p.extend(s.superior.points(t_sup).into_iter().skip(1));
    p
}

/// Node parameters of the three outline sections, and the index range of the medial
/// wall's nodes within the medial section.
fn outline_params(
    outline: &M5Outline,
    counts: &FoldCounts,
) -> (Vec<f64>, Vec<f64>, Vec<f64>, (usize, usize)) {
    let s = outline.outline();
    let n_wall = counts.medial;
    // Pieces of the outline's medial section: half entrance arc, wall, half exit arc.
    let pieces: Vec<f64> = s.medial.segs.iter().map(Seg::length).collect();
    let wall = s
        .medial
        .segs
        .iter()
        .position(|g| matches!(g, Seg::Line { .. }))
        .unwrap_or(0);
    let h_med = pieces[wall] / n_wall as f64;
    let mut t_med = vec![0.0];
    let mut acc = 0.0;
    let mut wall_range = (0, 0);
    for (k, &l) in pieces.iter().enumerate() {
        let n = if k == wall {
            n_wall
        } else {
            ((l / h_med).round() as usize).max(1)
        };
        if k == wall {
            wall_range.0 = t_med.len() - 1;
        }
        for i in 1..=n {
            t_med.push(acc + l * i as f64 / n as f64);
        }
        if k == wall {
            wall_range.1 = t_med.len() - 1;
        }
        acc += l;
    }
    t_med.iter_mut().for_each(|t| *t /= acc);
    let n = counts.lateral_sections;
    let t_inf = reversed_params(&graded_params(n, s.inferior.length(), h_med));
    let t_sup = graded_params(n, s.superior.length(), h_med);
    (t_inf, t_med, t_sup, wall_range)
}

/// Meshes one (left) fold; tags carry `prefix`.
pub fn fold_mesh(
    outline: &M5Outline,
    layers: &LayerThickness,
    counts: FoldCounts,
    prefix: &str,
) -> Result<FoldMesh> {
    let depths = [
        0.0,
        layers.epithelium_m,
        layers.epithelium_m + layers.slp_m,
        layers.epithelium_m + layers.slp_m + layers.ligament_m,
    ];
    if !(layers.epithelium_m > 0.0 && layers.slp_m > 0.0 && layers.ligament_m > 0.0) {
        return Err(PhonationError::Geometry(
            "layer thicknesses must be positive".into(),
        ));
    }
    let (t_inf, t_med, t_sup, wall_range) = outline_params(outline, &counts);
    let curves: Vec<Sections> = depths
        .iter()
        .map(|&d| outline.offset(d))
        .collect::<Result<_>>()?;
    let rows_pts: Vec<Vec<[f64; 2]>> = curves
        .iter()
        .map(|c| section_points(c, &t_inf, &t_med, &t_sup))
        .collect();
    let mut b = MeshBuilder::new();
    let mut band_ids: Vec<Vec<usize>> = Vec::new();
    let regions = [EPITHELIUM, SLP, LIGAMENT];
    for k in 0..3 {
        let nr = counts.rows[k];
        let params: Vec<f64> = (0..=nr).map(|i| i as f64 / nr as f64).collect();
        let grid = ruled_rows(&rows_pts[k], &rows_pts[k + 1], &params);
        let ids = b.add_grid(&grid, regions[k]);
        if k == 0 {
            band_ids.push(ids[0].clone());
        }
        band_ids.extend(ids.into_iter().skip(1));
    }
    // Muscle: bottom = inner inferior (lateral -> medial), right = inner medial wall,
    // top = inner superior reversed (lateral -> medial), left = lateral end.
    let inner = &curves[3];
    let bottom = inner.inferior.points(&t_inf);
    let right = inner.medial.points(&t_med);
    let mut top = inner.superior.points(&t_sup);
    top.reverse();
    let (l0, l1) = (bottom[0], top[0]);
    let left: Vec<[f64; 2]> = (0..t_med.len())
        .map(|i| i as f64 / (t_med.len() - 1) as f64)
        .map(|t| [l0[0] + t * (l1[0] - l0[0]), l0[1] + t * (l1[1] - l0[1])])
        .collect();
    let muscle = tfi_patch(&bottom, &top, &left, &right);
    let muscle_ids = b.add_grid(&muscle, MUSCLE);
    let mut mesh = b.build()?;
    for (id, name) in LAYER_NAMES {
        mesh.set_region_name(id, name);
    }
    let n_inf = counts.lateral_sections;
    let surface = &band_ids[0];
    mesh.add_tagged_edges(&format!("{prefix}fold_surface"), &row_edges(surface))?;
    mesh.add_tagged_edges(
        &format!("{prefix}contact"),
        &row_edges(&surface[n_inf + wall_range.0..=n_inf + wall_range.1]),
    )?;
    let first_col: Vec<usize> = band_ids.iter().map(|r| r[0]).collect();
    let last_col: Vec<usize> = band_ids.iter().map(|r| r[r.len() - 1]).collect();
    let muscle_left: Vec<usize> = muscle_ids.iter().map(|r| r[0]).collect();
    let mut clamped = row_edges(&first_col);
    clamped.extend(row_edges(&muscle_left));
    clamped.extend(row_edges(&last_col));
    mesh.add_tagged_edges(&format!("{prefix}clamped"), &clamped)?;
    Ok(FoldMesh {
        mesh,
        outline: outline.clone(),
        layers: *layers,
        counts,
        surface_points: rows_pts[0].clone(),
        wall_nodes: (n_inf + wall_range.0, n_inf + wall_range.1),
    })
}

/// Both folds: the left one as meshed, the right one its mirror image about `x = 0`.
///
/// Tags: `left_*`, `right_*` and the unions `fold_surface`, `contact`, `clamped`;
/// node sets `left_fold`, `right_fold`.
pub fn fold_pair(
    outline: &M5Outline,
    layers: &LayerThickness,
    counts: FoldCounts,
) -> Result<(Mesh, FoldMesh)> {
    if outline.params.half_gap_m <= 0.0 {
        return Err(PhonationError::Geometry(
            "the two folds need a positive initial gap to be meshed apart".into(),
        ));
    }
    let left = fold_mesh(outline, layers, counts, "left_")?;
    let right_src = fold_mesh(outline, layers, counts, "right_")?;
    let right = right_src.mesh.mirrored_x(0.0);
    let mut pair = left.mesh.clone();
    let n_left = pair.n_nodes();
    let map = pair.merge(&right, 1e-13)?;
    let left_nodes: Vec<usize> = (0..n_left).collect();
    pair.add_node_set("left_fold", &left_nodes)?;
    pair.add_node_set("right_fold", &map)?;
    for what in ["fold_surface", "contact", "clamped"] {
        let mut edges = Vec::new();
        for side in ["left_", "right_"] {
            edges.extend(
                pair.edges_with_tag(&format!("{side}{what}"))?
                    .iter()
                    .map(|e| e.nodes),
            );
        }
        pair.add_tagged_edges(what, &edges)?;
    }
    Ok((pair, left))
}
