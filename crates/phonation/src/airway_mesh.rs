//! Structured, graded quad meshes of the air: trachea, glottis and vocal tract.
//!
//! The air domain is symmetric about the channel axis `x = 0`; its left half is
//! meshed as three mapped blocks and mirrored:
//!
//! * **glottis** `G`: between the medial wall of the fold (the fold mesh's own nodes)
//!   and the axis, `n_glottis / 2` cells across (12 across the full glottis by
//!   default), one row per medial-wall edge of the fold;
//! * **subglottal** `S`: its top is the glottis inlet plus the last `k` outline edges
//!   of the fold before the medial wall (entrance arc), its left side the rest of the
//!   inferior fold surface and the trachea wall down to the inlet, its right side
//!   the axis; so `k + n_glottis/2` cells cross the trachea;
//! * **supraglottal** `U`: mirrored in `y`: its bottom is the glottis outlet plus the
//!   first `k` edges after the medial wall (exit arc), its left side the rest of
//!   the superior fold surface, then the tract wall up to the lips.
//!
//! The subglottal block is filled by transfinite interpolation of its boundary nodes
//! (level rows: the axis nodes sit at the heights of the fold and wall nodes); the
//! supraglottal block by ruled rows from the fold surface and the tract wall to the
//! axis. Where the junction wall is flatter than 45 deg, the wedge of air between it
//! and the superior fold surface is a **junction chamber** of vertical columns (fold
//! node to wall, 1:2 doublings) instead, so no row runs along the wall. The nodes on
//! the folds are the fold mesh's surface nodes, so the two meshes share them exactly.
//! **Row sizes** come from a size field: in the tract the row length targets `c W(y)`
//! (W the local channel width, so cells keep a bounded length-to-width ratio in the
//! constrictions), in the trachea `end_cell_size`, everywhere at most
//! `end_cell_size` and growing by at most [`ROW_GRADE`] per unit length from the
//! glottis; `c` is found by bisection so that the mesh has `target_cells` cells.
//!
//! The tract wall is `x = -w(y)/2` with `w` the smooth width profile of the area
//! function, `y = 0` at the folds' superior surface and `y = L_VT` at the lips.
//! Supraglottal junction (our choice, documented in `docs/phonation-geometry.md`):
//! above the folds the channel keeps the trachea's width for `flat_length`, then
//! narrows into the tract over `transition_length` by a cosine blend,
//! `w = w_t + (W - w_t) (1 + cos(pi s)) / 2`, `s` from 0 to 1 over the transition.
//!
//! Regions: 10 subglottal, 11 glottis, 12 supraglottal. Tags: `inlet`, `outlet`
//! (the lips), `walls`, `left_fold_interface`, `right_fold_interface`,
//! `fold_interface`. Probes: `s` 30 mm below the folds' superior surface, `g` 1 mm
//! below it, `e` 30 mm above it, `m` 5 mm upstream of the lips, all on the axis.

use crate::area_function::WidthProfile;
use crate::error::{PhonationError, Result};
use crate::fold_mesh::FoldMesh;
use crate::geom::{
    double_columns, grid_is_valid, row_edges, size_field_params, tfi_patch, winslow_smooth,
    MeshBuilder,
};
use voxrs_fem::mesh::Mesh;

/// Region id of the subglottal air (trachea).
pub const SUBGLOTTAL: u32 = 10;
/// Region id of the air between the folds' medial walls.
pub const GLOTTIS: u32 = 11;
/// Region id of the supraglottal air (junction and vocal tract).
pub const SUPRAGLOTTAL: u32 = 12;

/// Shape and resolution of the air domain.
#[derive(Debug, Clone, PartialEq)]
pub struct AirwayParams {
    /// Trachea length below the folds' lowest point, m (74 mm).
    pub trachea_length_m: f64,
    /// Width of the vocal tract along its axis (from the area function).
    pub tract: WidthProfile,
    /// Length above the folds at the trachea's width, m.
    pub junction_flat_length_m: f64,
    /// Length over which the channel narrows into the tract, m.
    pub junction_transition_length_m: f64,
    /// Cells across the glottis (even; 12 by default).
    pub glottis_cells: usize,
    /// Row size reached at the trachea inlet and at the lips, m (5 mm).
    pub end_cell_size_m: f64,
    /// Elliptic smoothing sweeps applied to a block that interpolation leaves tangled.
    pub smoothing_sweeps: usize,
    /// Times the cells across the trachea and the tract are doubled (1:2 transition
    /// rows) away from the glottis.
    pub column_doublings: usize,
    /// Air cells wanted (before column doublings); 0: rows sized by `end_cell_size_m`
    /// and the grading alone. Rows follow the channel width (see [`airway_mesh`]).
    pub target_cells: usize,
}

/// Growth of the row size per unit length (neighbouring rows differ by about 10 %).
pub const ROW_GRADE: f64 = 0.1;

/// A named point where signals are recorded.
#[derive(Debug, Clone, PartialEq)]
pub struct Probe {
    pub name: String,
    /// Position, m.
    pub point: [f64; 2],
    /// Index of the air cell containing it.
    pub cell: usize,
}

/// The air mesh with its probes.
#[derive(Debug, Clone)]
pub struct AirwayMesh {
    pub mesh: Mesh,
    pub probes: Vec<Probe>,
    /// Trachea (channel) width, m.
    pub trachea_width_m: f64,
    /// `y` of the trachea inlet, m.
    pub inlet_y_m: f64,
    /// `y` of the lips, m.
    pub lips_y_m: f64,
}

impl AirwayParams {
    /// Half width of the channel above the folds at `y >= 0`.
    pub fn half_width_above(&self, y: f64, trachea_width: f64) -> f64 {
        let wt = self.tract.width(y);
        let a = self.junction_flat_length_m;
        let b = self.junction_transition_length_m;
        let s = if y <= a {
            1.0
        } else if b > 0.0 && y < a + b {
            0.5 * (1.0 + (std::f64::consts::PI * (y - a) / b).cos())
        } else {
            0.0
        };
        0.5 * (wt + (trachea_width - wt) * s)
    }
}

fn line(a: [f64; 2], b: [f64; 2], params: &[f64]) -> Vec<[f64; 2]> {
    params
        .iter()
        .map(|&t| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])])
        .collect()
}

fn uniform(n: usize) -> Vec<f64> {
    (0..=n).map(|i| i as f64 / n as f64).collect()
}

fn seg_len(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Meshes the air around the fold pair whose left fold is `fold`.
pub fn airway_mesh(fold: &FoldMesh, p: &AirwayParams) -> Result<AirwayMesh> {
    if p.glottis_cells < 2 || p.glottis_cells & 1 == 1 {
        return Err(PhonationError::Geometry(format!(
            "cells across the glottis must be even and >= 2, got {}",
            p.glottis_cells
        )));
    }
    let o = &fold.outline;
    let pts = &fold.surface_points;
    let (i_d, i_c) = fold.wall_nodes;
    // Block corners sit where the boundary turns by 90 degrees (the ends of the
    // medial wall): a corner on a smooth stretch of the fold surface would give the
    // transfinite interpolation a straight angle and fold its rows.
    let k = 0;
    let half = p.glottis_cells / 2;
    let x_wall = o.x_lateral;
    let trachea_width = -2.0 * x_wall;
    let y_low = o.k0[1];
    let y_in = y_low - p.trachea_length_m;
    let y_lips = p.tract.length();
    let h_end = p.end_cell_size_m;
    let axis = |y: f64| [0.0, y];

    // Glottis block: left = medial wall nodes, right = axis at the same heights.
    let g_left: Vec<[f64; 2]> = pts[i_d..=i_c].to_vec();
    let g_right: Vec<[f64; 2]> = g_left.iter().map(|q| axis(q[1])).collect();
    let across = uniform(half);
    let g_bottom = line(pts[i_d], axis(pts[i_d][1]), &across);
    let g_top = line(pts[i_c], axis(pts[i_c][1]), &across);
    let g_grid = tfi_patch(&g_bottom, &g_top, &g_left, &g_right);

    // Row sizes. Rows follow the channel: the row length targets `c W(y)` (W the
    // full channel width), at most `end_cell_size`, growing by at most ROW_GRADE per
    // unit length from the glottis edges and from every narrow place. `c` is found by
    // bisection so that the mesh gets `target_cells` cells: cells across a row are
    // `W / glottis_cells`, so the cells' length-to-width ratio is about
    // `c glottis_cells` wherever the target, not the grading or `end_cell_size`, sets
    // the row length; narrow places get short rows instead of needle cells.
    // Trachea wall below K0, its top edge matching the fold's first edge.
    let h_k0 = seg_len(pts[0], pts[1]);
    let n_sample = 20_000;
    let wall_at = |y: f64| [-p.half_width_above(y, trachea_width), y];
    let mut wall_s = vec![0.0; n_sample + 1];
    let mut prev = wall_at(0.0);
    for i in 1..=n_sample {
        let q = wall_at(y_lips * i as f64 / n_sample as f64);
        wall_s[i] = wall_s[i - 1] + seg_len(prev, q);
        prev = q;
    }
    let wall_len = wall_s[n_sample];
    // Arc length along the tract wall -> y.
    let y_of_s = |target: f64| -> f64 {
        let k = wall_s.partition_point(|&v| v < target).clamp(1, n_sample);
        let f = (target - wall_s[k - 1]) / (wall_s[k] - wall_s[k - 1]).max(1e-300);
        y_lips * ((k - 1) as f64 + f.clamp(0.0, 1.0)) / n_sample as f64
    };
    let n_pts = pts.len() - 1;
    let ps = i_d - k;
    let chamber = junction_chamber(p, pts, i_c, trachea_width);
    // The supraglottal chain (see below): fold nodes `pts[i_c..=i_p]`, the chamber's
    // last column `col_p` up to `J` (where the wall is 45 deg steep), the wall from J.
    let (i_p, col_p, ch_grid) = match &chamber {
        Some(c) => (c.i_p, c.grid[c.grid.len() - 1].clone(), c.grid.clone()),
        None => (n_pts, vec![pts[n_pts]], Vec::new()),
    };
    let n_f = i_p - i_c;
    let n_col = col_p.len() - 1;
    let y_j = col_p[n_col][1];
    let s_j = {
        let f = (y_j / y_lips * n_sample as f64).clamp(0.0, n_sample as f64);
        let i = (f.floor() as usize).min(n_sample - 1);
        wall_s[i] + (f - i as f64) * (wall_s[i + 1] - wall_s[i])
    };
    let h_j = if n_col > 0 {
        seg_len(col_p[n_col], col_p[n_col - 1])
    } else {
        seg_len(pts[n_pts], pts[n_pts - 1])
    };
    let ch_cells: usize = (1..ch_grid.len())
        .map(|j| {
            let (a, b) = (ch_grid[j - 1].len() - 1, ch_grid[j].len() - 1);
            if a == b {
                a
            } else {
                2 * a.min(b)
            }
        })
        .sum();
    let sizing = |c: f64| -> (Vec<f64>, Vec<f64>) {
        // The trachea is uniform: its rows grow to `end_cell_size` whatever `c` (cell
        // aspect ratio at most end_cell_size / (W / glottis_cells), 3.3 by default).
        let _ = c;
        let axis_t = size_field_params(y_low - y_in, h_k0, ROW_GRADE, 2_000, |_| h_end);
        let tract_t = size_field_params(wall_len - s_j, h_j, ROW_GRADE, n_sample, |s| {
            h_end.min(c * 2.0 * p.half_width_above(y_of_s(s_j + s), trachea_width))
        });
        (axis_t, tract_t)
    };
    let cells_for = |c: f64| -> usize {
        let (a, t) = sizing(c);
        p.glottis_cells * ((a.len() - 1) + ps + (i_c - i_d) + n_f + n_col + t.len() - 1)
            + 2 * ch_cells
    };
    let c_rows = if p.target_cells == 0 {
        f64::INFINITY
    } else {
        let (mut lo, mut hi) = (1e-4_f64, 10.0_f64);
        for _ in 0..40 {
            let mid = (lo * hi).sqrt();
            if cells_for(mid) > p.target_cells {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        // The closer of the two brackets.
        let (nl, nh) = (cells_for(lo), cells_for(hi));
        if nl.abs_diff(p.target_cells) < nh.abs_diff(p.target_cells) {
            lo
        } else {
            hi
        }
    };
    let (wall_t, tract_t) = sizing(c_rows);
    let m_wall = wall_t.len() - 1;

    // Subglottal block. Rows are level: the axis nodes sit at the heights of the
    // fold's inferior surface nodes (from the glottis down to K0) and of the trachea
    // wall nodes, so the transfinite interpolation gets no shear from them.
    let mut s_top: Vec<[f64; 2]> = pts[ps..=i_d].to_vec();
    s_top.extend(g_bottom.iter().skip(1));
    let mut s_left: Vec<[f64; 2]> = wall_t
        .iter()
        .rev()
        .map(|t| [x_wall, y_low - t * (y_low - y_in)])
        .collect();
    s_left.extend(pts[1..=ps].iter());
    let s_right: Vec<[f64; 2]> = s_left.iter().map(|q| axis(q[1])).collect();
    let s_bottom = line([x_wall, y_in], axis(y_in), &uniform(k + half));
    let s_grid = tfi_patch(&s_bottom, &s_top, &s_left, &s_right);

    // Supraglottal block.
    // Ruled rows: row j joins the j-th node of the left side (the exit arc and the
    // superior fold surface, then the tract wall) to the j-th node on the axis, split
    // into equal cells. Rows with ordered ends on both sides cannot cross, so no
    // cell inverts as long as every row stays inside the channel. The fold's rows
    // fan onto the axis up to `fan_top` above the folds (the flat part of the
    // junction, at most 3 mm, or without one 60% of the transition counted up to
    // 2 mm: the row from the lateral corner then stays below the narrowing cosine
    // wall, and the rows leaving the narrowing wall are shallower than it, so the
    // cells there stay convex); the wall rows then meet the axis at their own height plus an
    // offset that fades out, so the tract rows are level.
    // With a junction chamber, rows from its column at P rise to the axis by
    // `fan_top` = |x_P| / 2 at P (so the fold surface meets the row from P at 27 deg).
    let fan_top = if let Some(c) = &chamber {
        0.5 * c.x_p.abs()
    } else if p.junction_flat_length_m > 0.0 {
        p.junction_flat_length_m.min(3e-3)
    } else {
        0.6 * p.junction_transition_length_m.min(2e-3)
    }
    .max(0.3e-3);
    // Wall nodes by arc length along the wall, so a steep junction gets as many as
    // its length asks for and the wall chords follow it.
    let wall_y: Vec<f64> = tract_t
        .iter()
        .map(|t| y_of_s(s_j + t * (wall_len - s_j)))
        .collect();
    let mut u_left: Vec<[f64; 2]> = pts[i_c..=i_p].to_vec();
    u_left.extend(col_p.iter().skip(1));
    u_left.extend(wall_y.iter().skip(1).map(|&y| wall_at(y)));
    let fold_side = &pts[i_c..=i_p];
    let mut s_frac = vec![0.0; fold_side.len()];
    for j in 1..fold_side.len() {
        s_frac[j] = s_frac[j - 1] + seg_len(fold_side[j - 1], fold_side[j]);
    }
    let total = s_frac[s_frac.len() - 1];
    let mut u_right: Vec<[f64; 2]> = fold_side
        .iter()
        .zip(&s_frac)
        .map(|(q, sf)| axis(q[1] + fan_top * sf / total))
        .collect();
    // Above the fan, rows meet the axis at max-blend heights `fan_top + y/2` up to
    // `y = 2 fan_top`, then level: shallower than the narrowing wall, so they stay in.
    let above = |y: f64| axis(y + fan_top * (1.0 - y / (2.0 * fan_top)).max(0.0));
    u_right.extend(col_p.iter().skip(1).map(|q| above(q[1])));
    u_right.extend(wall_y.iter().skip(1).map(|&y| above(y)));
    let last = u_right.len() - 1;
    u_right[last] = axis(y_lips);
    let u_grid: Vec<Vec<[f64; 2]>> = u_left
        .iter()
        .zip(&u_right)
        .map(|(l, r)| line(*l, *r, &across))
        .collect();

    let mirror = |g: &Vec<Vec<[f64; 2]>>| -> Vec<Vec<[f64; 2]>> {
        g.iter()
            .map(|r| r.iter().map(|q| [-q[0], q[1]]).collect())
            .collect()
    };
    // Transfinite interpolation folds the rows under the curved fold surface;
    // elliptic smoothing untangles them (boundary nodes stay where they are).
    let mut s_grid = s_grid;
    let mut u_grid = u_grid;
    for (name, g) in [("subglottal", &mut s_grid), ("supraglottal", &mut u_grid)] {
        if !grid_is_valid(g) {
            winslow_smooth(g, p.smoothing_sweeps);
        }
        if !grid_is_valid(g) {
            return Err(PhonationError::Geometry(format!(
                "the {name} air block has inverted cells after smoothing; \
                 a longer or less steep supraglottal junction avoids this"
            )));
        }
    }
    // More columns where the channel is wide: each doubling inserts a 1:2
    // transition row (one quad and one triangle per coarse cell) at the first row,
    // seen from the glottis, whose spacing is at least a quarter of the cell width, so
    // the transition cells are not slivers; subglottal doublings go down from the
    // trachea's top, supraglottal ones up from the end of the fold's rows.
    let mut s_limit = m_wall.saturating_sub(2);
    let mut u_start = n_f + n_col + 2;
    for _ in 0..p.column_doublings {
        if let Some(j) = first_transition(&s_grid, 1, s_limit, false) {
            double_columns(&mut s_grid, j, false);
            s_limit = j.saturating_sub(2);
        }
        if let Some(j) = first_transition(&u_grid, u_start, u_grid.len() - 2, true) {
            double_columns(&mut u_grid, j + 1, true);
            u_start = j + 3;
        }
    }
    let mut b = MeshBuilder::new();
    let mut ids = Vec::new();
    for (grid, region) in [
        (&s_grid, SUBGLOTTAL),
        (&g_grid, GLOTTIS),
        (&u_grid, SUPRAGLOTTAL),
        (&ch_grid, SUPRAGLOTTAL),
    ] {
        let l = b.add_grid(grid, region);
        let r = b.add_grid(&mirror(grid), region);
        ids.push((l, r));
    }
    let mut mesh = b.build()?;
    mesh.set_region_name(SUBGLOTTAL, "subglottal");
    mesh.set_region_name(GLOTTIS, "glottis");
    mesh.set_region_name(SUPRAGLOTTAL, "supraglottal");
    let ((s_l, s_r), (g_l, g_r), (u_l, u_r), (c_l, c_r)) = (&ids[0], &ids[1], &ids[2], &ids[3]);
    let col = |g: &Vec<Vec<usize>>, i: usize| -> Vec<usize> { g.iter().map(|r| r[i]).collect() };
    // Inlet and outlet rows.
    let mut inlet = row_edges(&s_l[0]);
    inlet.extend(row_edges(&s_r[0]));
    mesh.add_tagged_edges("inlet", &inlet)?;
    let mut outlet = row_edges(&u_l[u_l.len() - 1]);
    outlet.extend(row_edges(&u_r[u_r.len() - 1]));
    mesh.add_tagged_edges("outlet", &outlet)?;
    // Fold interfaces: the subglottal left column above the wall, the subglottal top
    // row on the fold, the glottis left column, the supraglottal bottom row on the
    // fold and its left column up to K5.
    // The chamber: column bottoms on the fold, column tops (and its first column, the
    // flat part of the junction) on the wall.
    let fold_edges =
        |s: &Vec<Vec<usize>>, g: &Vec<Vec<usize>>, u: &Vec<Vec<usize>>, ch: &Vec<Vec<usize>>| {
            let mut e = Vec::new();
            let s_col = col(s, 0);
            e.extend(row_edges(&s_col[m_wall..]));
            let s_toprow = &s[s.len() - 1];
            e.extend(row_edges(&s_toprow[..=k]));
            e.extend(row_edges(&col(g, 0)));
            e.extend(row_edges(&u[0][..=k]));
            let u_col = col(u, 0);
            e.extend(row_edges(&u_col[..=n_f]));
            e.extend(row_edges(&ch.iter().map(|r| r[0]).collect::<Vec<_>>()));
            e
        };
    let left_fold = fold_edges(s_l, g_l, u_l, c_l);
    let right_fold = fold_edges(s_r, g_r, u_r, c_r);
    mesh.add_tagged_edges("left_fold_interface", &left_fold)?;
    mesh.add_tagged_edges("right_fold_interface", &right_fold)?;
    let mut both = left_fold.clone();
    both.extend(right_fold.iter());
    mesh.add_tagged_edges("fold_interface", &both)?;
    let walls_of = |s: &Vec<Vec<usize>>, u: &Vec<Vec<usize>>, ch: &Vec<Vec<usize>>| {
        let mut e = row_edges(&col(s, 0)[..=m_wall]);
        e.extend(row_edges(&col(u, 0)[n_f + n_col..]));
        if let Some(first) = ch.first() {
            let mut c0 = first.clone();
            c0.dedup();
            e.extend(row_edges(&c0));
            e.extend(row_edges(
                &ch.iter().map(|r| r[r.len() - 1]).collect::<Vec<_>>(),
            ));
        }
        e
    };
    let mut walls = walls_of(s_l, u_l, c_l);
    walls.extend(walls_of(s_r, u_r, c_r));
    mesh.add_tagged_edges("walls", &walls)?;

    let probes = [
        ("s", -30e-3),
        ("g", -1e-3),
        ("e", 30e-3),
        ("m", y_lips - 5e-3),
    ]
    .iter()
    .map(|&(name, y)| {
        let point = [0.0, y];
        let cell = locate_cell(&mesh, point).ok_or_else(|| {
            PhonationError::Geometry(format!(
                "probe {name} at y = {:.2} mm lies outside the air mesh",
                y * 1e3
            ))
        })?;
        Ok(Probe {
            name: name.to_string(),
            point,
            cell,
        })
    })
    .collect::<Result<Vec<_>>>()?;
    Ok(AirwayMesh {
        mesh,
        probes,
        trachea_width_m: trachea_width,
        inlet_y_m: y_in,
        lips_y_m: y_lips,
    })
}

/// The junction chamber: the air between the superior fold surface and a junction
/// wall flatter than 45 deg, meshed by vertical columns.
struct Chamber {
    /// Index (in the fold surface points) of the column's foot where the chamber ends.
    i_p: usize,
    /// `x` of that foot, m.
    x_p: f64,
    /// Columns from the lateral corner K5 to P, each from the fold surface up to the
    /// wall, with 1, 2, 4 or 8 equal cells.
    grid: Vec<Vec<[f64; 2]>>,
}

/// Most cells up a chamber column.
const CHAMBER_MAX_CELLS: usize = 8;

/// Where the narrowing wall is flatter than 45 deg (a steep junction), rows from the
/// wall to the axis would run almost along it and cut needle cells out of the wedge
/// of air above the fold's superior surface. There the air is meshed by vertical
/// columns from the fold surface nodes up to the wall instead (cells with the
/// wall's slope, at least 45 deg, as their worst angle), from the lateral corner K5
/// (a degenerate column: the first cell is a triangle) to the fold node P nearest
/// below the last place where the wall is 45 deg steep. Columns start with one cell
/// and are doubled (1:2 transitions) wherever their cells would be more than twice
/// as tall as the columns are apart. `None` if the wall is nowhere flatter than 45 deg
/// or P would be the corner itself.
fn junction_chamber(
    p: &AirwayParams,
    pts: &[[f64; 2]],
    i_c: usize,
    trachea_width: f64,
) -> Option<Chamber> {
    let hw = |y: f64| p.half_width_above(y, trachea_width);
    let (a, b) = (p.junction_flat_length_m, p.junction_transition_length_m);
    let n_j = 4000;
    let mut y_p = None;
    for i in 0..n_j {
        let y0 = a + b * i as f64 / n_j as f64;
        let y1 = a + b * (i + 1) as f64 / n_j as f64;
        if hw(y0) - hw(y1) >= y1 - y0 {
            y_p = Some(y1);
        }
    }
    let x_target = -hw(y_p?);
    let n_pts = pts.len() - 1;
    // Feet on the flat superior surface only (not on the exit arc).
    let i_b = (i_c..=n_pts).find(|&i| pts[i][1].abs() < 1e-12)?;
    let i_p = (i_b..=n_pts).min_by(|&i, &j| {
        (pts[i][0] - x_target)
            .abs()
            .total_cmp(&(pts[j][0] - x_target).abs())
    })?;
    if i_p + 2 > n_pts {
        return None;
    }
    // Height of the wall above a foot at x: the last y with hw(y) >= |x|.
    let top = |x: f64| -> f64 {
        let (mut lo, mut hi) = (0.0, a + b);
        if hw(lo) < x.abs() {
            return 0.0;
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if hw(mid) >= x.abs() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    };
    let mut grid: Vec<Vec<[f64; 2]>> = (i_p..=n_pts)
        .rev()
        .map(|i| {
            let q = pts[i];
            let y = if i == n_pts { a } else { top(q[0]).max(a) };
            vec![q, [q[0], y]]
        })
        .collect();
    let mut n = 1;
    let mut start = 1;
    while n < CHAMBER_MAX_CELLS {
        let j = (start..grid.len()).find(|&j| {
            let h = grid[j][grid[j].len() - 1][1] / n as f64;
            let dx = (grid[j][0][0] - grid[j - 1][0][0]).abs();
            h >= 2.0 * dx
        });
        match j {
            Some(j) => {
                // The first column is replaced by the wall below (see after the loop).
                double_columns(&mut grid, if j == 1 { 0 } else { j }, true);
                n *= 2;
                start = j + 2;
            }
            None => break,
        }
    }
    // The first column: the wall itself from K5 up to the second column's top, its
    // nodes at that column's heights. The corner cell keeps K5's right angle and the
    // strip's top cell is a triangle whose angle at the top follows the wall's turn.
    let heights: Vec<f64> = grid[1].iter().map(|q| q[1]).collect();
    let n1 = heights.len() - 1;
    grid[0] = heights.iter().map(|&y| [-hw(y), y]).collect();
    grid[0][0] = pts[n_pts];
    grid[0][n1] = grid[1][n1];
    if grid[0][0] == grid[0][n1] {
        return None;
    }
    Some(Chamber {
        i_p,
        x_p: pts[i_p][0],
        grid,
    })
}

/// The first row `j` in `[lo, hi]`, counted from the glottis side (`from_low`: from
/// `lo` up, else from `hi` down), whose spacing to the next row (at the axis end) is at
/// least a quarter of its cell width: its transition triangles then have angles of at
/// least ~27 deg. `None` if no row qualifies.
fn first_transition(g: &[Vec<[f64; 2]>], lo: usize, hi: usize, from_low: bool) -> Option<usize> {
    if lo > hi || hi + 1 >= g.len() {
        return None;
    }
    let ok = |j: usize| {
        let r = &g[j];
        let n = r.len() - 1;
        let width = seg_len(r[0], r[n]) / n as f64;
        let h = seg_len(r[n], g[j + 1][g[j + 1].len() - 1]);
        4.0 * h >= width
    };
    if from_low {
        (lo..=hi).find(|&j| ok(j))
    } else {
        (lo..=hi).rev().find(|&j| ok(j))
    }
}

/// The cell containing `p` (closed cells, first found).
pub fn locate_cell(mesh: &Mesh, p: [f64; 2]) -> Option<usize> {
    (0..mesh.n_cells()).find(|&c| {
        let conn = mesh.cell(c);
        let n = conn.len();
        (0..n).all(|i| {
            let a = mesh.node(conn[i]);
            let b = mesh.node(conn[(i + 1) % n]);
            (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= -1e-18
        })
    })
}

/// A straight channel from `y = 0` (closed end, tag `glottis`) to `y = L` (tag
/// `outlet`), walls `x = +-w(y)/2` (tag `walls`): the vocal tract alone, for
/// comparisons with 1D theory. `n_across` cells across, rows of about `row_size_m`.
pub fn tract_channel_mesh(tract: &WidthProfile, n_across: usize, row_size_m: f64) -> Result<Mesh> {
    let l = tract.length();
    let n_rows = ((l / row_size_m).ceil() as usize).max(2);
    let mut grid = Vec::with_capacity(n_rows + 1);
    for j in 0..=n_rows {
        let y = l * j as f64 / n_rows as f64;
        let hw = 0.5 * tract.width(y);
        grid.push(
            (0..=n_across)
                .map(|i| [-hw + 2.0 * hw * i as f64 / n_across as f64, y])
                .collect::<Vec<_>>(),
        );
    }
    let mut b = MeshBuilder::new();
    let ids = b.add_grid(&grid, SUPRAGLOTTAL);
    let mut mesh = b.build()?;
    mesh.set_region_name(SUPRAGLOTTAL, "tract");
    mesh.add_tagged_edges("glottis", &row_edges(&ids[0]))?;
    mesh.add_tagged_edges("outlet", &row_edges(&ids[n_rows]))?;
    let mut walls = row_edges(&ids.iter().map(|r| r[0]).collect::<Vec<_>>());
    walls.extend(row_edges(
        &ids.iter().map(|r| r[n_across]).collect::<Vec<_>>(),
    ));
    mesh.add_tagged_edges("walls", &walls)?;
    Ok(mesh)
}

/// The cells of `regions` as a mesh of their own, with the tags and node sets that
/// survive (edges whose cell is kept).
pub fn submesh(mesh: &Mesh, regions: &[u32]) -> Result<Mesh> {
    let keep: Vec<usize> = (0..mesh.n_cells())
        .filter(|&c| regions.contains(&mesh.region(c)))
        .collect();
    if keep.is_empty() {
        return Err(PhonationError::Geometry(format!(
            "no cells in regions {regions:?}"
        )));
    }
    let mut map = vec![usize::MAX; mesh.n_nodes()];
    let mut nodes = Vec::new();
    let mut cells = Vec::with_capacity(keep.len());
    let mut regs = Vec::with_capacity(keep.len());
    let mut cell_map = vec![usize::MAX; mesh.n_cells()];
    for (new_c, &c) in keep.iter().enumerate() {
        cell_map[c] = new_c;
        let conn: Vec<usize> = mesh
            .cell(c)
            .iter()
            .map(|&n| {
                if map[n] == usize::MAX {
                    map[n] = nodes.len();
                    nodes.push(mesh.node(n));
                }
                map[n]
            })
            .collect();
        cells.push((mesh.cell_kind(c), conn));
        regs.push(mesh.region(c));
    }
    let mut out = Mesh::new(nodes, &cells, regs)?;
    for (id, name) in mesh.region_names() {
        if regions.contains(id) {
            out.set_region_name(*id, name);
        }
    }
    for (t, name) in mesh.tag_names().iter().enumerate() {
        let e: Vec<[usize; 2]> = mesh
            .boundary_edges()
            .iter()
            .filter(|e| e.tag == t && cell_map[e.cell] != usize::MAX)
            .map(|e| [map[e.nodes[0]], map[e.nodes[1]]])
            .collect();
        if !e.is_empty() {
            out.add_tagged_edges(name, &e)?;
        }
    }
    Ok(out)
}
