//! The air mesh: shares the folds' surface nodes, has the requested resolution,
//! tags and probes, and well-shaped cells.

// Indexed loops over modes read like the mathematics here.
#![allow(clippy::needless_range_loop)]

use voxrs_phonation::airway_mesh::{airway_mesh, AirwayParams, SUPRAGLOTTAL};
use voxrs_phonation::area_function::{AreaFunction, WidthProfile};
use voxrs_phonation::fold_mesh::{fold_pair, FoldCounts, LayerThickness};
use voxrs_phonation::geom::locate_nodes;
use voxrs_phonation::m5::{M5Outline, M5Params};

fn params(gamma: f64, length: f64) -> AirwayParams {
    let a = AreaFunction::shipped("story2008_i")
        .unwrap()
        .scaled_to(length);
    let w = a.widths(a.default_max_width(), gamma);
    AirwayParams {
        trachea_length_m: 74e-3,
        tract: WidthProfile::from_sections(&a.lengths_m, &w),
        junction_flat_length_m: 0.0,
        junction_transition_length_m: 2e-3,
        glottis_cells: 12,
        end_cell_size_m: 5e-3,
        smoothing_sweeps: 200,
        column_doublings: 0,
        target_cells: 11_000,
    }
}

#[test]
fn air_mesh_shares_fold_nodes_and_is_well_shaped() {
    let outline = M5Outline::new(M5Params::default()).unwrap();
    let (pair, left) = fold_pair(
        &outline,
        &LayerThickness::default(),
        FoldCounts::at_density(1.0),
    )
    .unwrap();
    let air = airway_mesh(&left, &params(0.764, 175.61e-3)).unwrap();
    let m = &air.mesh;
    let (mut ar, mut amin) = (0.0f64, 180.0f64);
    let mut worst = 0;
    for c in 0..m.n_cells() {
        let (a, b) = m.cell_quality(c);
        ar = ar.max(a);
        if b < amin {
            worst = c;
        }
        amin = amin.min(b);
    }
    let wc: Vec<[f64; 2]> = m.cell(worst).iter().map(|&n| m.node(n)).collect();
    println!(
        "air: {} cells, {} nodes, worst aspect ratio {ar:.1}, minimum angle {amin:.1} deg at {wc:?}",
        m.n_cells(),
        m.n_nodes()
    );
    // Every fold surface node is an air node, and vice versa on the interface.
    let surf = pair.nodes_named("fold_surface").unwrap();
    let pts: Vec<[f64; 2]> = surf.iter().map(|&n| pair.node(n)).collect();
    let found = locate_nodes(m, &pts, 1e-12).unwrap();
    assert_eq!(found.len(), pts.len());
    let iface = m.nodes_named("fold_interface").unwrap();
    assert_eq!(iface.len(), surf.len());
    assert!((10_000..=12_000).contains(&m.n_cells()), "{}", m.n_cells());
    for t in [
        "inlet",
        "outlet",
        "walls",
        "left_fold_interface",
        "right_fold_interface",
    ] {
        assert!(!m.edges_with_tag(t).unwrap().is_empty(), "{t}");
    }
    // Exterior boundary = inlet + outlet + walls + fold interfaces, nothing else.
    let tagged: usize = ["inlet", "outlet", "walls", "fold_interface"]
        .iter()
        .map(|t| m.edges_with_tag(t).unwrap().len())
        .sum();
    assert_eq!(tagged, m.exterior_faces().len());
    let probe_y: Vec<(String, f64)> = air
        .probes
        .iter()
        .map(|p| (p.name.clone(), p.point[1]))
        .collect();
    println!("probes {probe_y:?}");
    assert_eq!(air.probes.len(), 4);
    // 12 cells across the glottis at mid medial wall.
    let y = -2e-3;
    let across = (0..m.n_cells())
        .filter(|&c| {
            let ys: Vec<f64> = m.cell(c).iter().map(|&n| m.node(n)[1]).collect();
            ys.iter().cloned().fold(f64::MAX, f64::min) < y
                && ys.iter().cloned().fold(f64::MIN, f64::max) > y
                && m.region(c) == voxrs_phonation::airway_mesh::GLOTTIS
        })
        .count();
    assert_eq!(across, 12);
    // The sharpest cells sit at the foot of the junction chamber's last column
    // (see docs/phonation-geometry.md).
    assert!(amin > 25.0, "{amin}");
    assert!(ar < 10.0, "{ar}");
    let _ = SUPRAGLOTTAL;
}
