//! The generated fold mesh has the dimensions it was asked for: height, depth and the
//! thickness of every layer measured on the mesh nodes, and well-shaped cells.

use std::collections::BTreeSet;
use voxrs_phonation::geom::Seg;

/// Exact distance from `p` to a segment or arc.
fn seg_distance(p: [f64; 2], s: &Seg) -> f64 {
    match *s {
        Seg::Line { a, b } => {
            let u = [b[0] - a[0], b[1] - a[1]];
            let t = (((p[0] - a[0]) * u[0] + (p[1] - a[1]) * u[1]) / (u[0] * u[0] + u[1] * u[1]))
                .clamp(0.0, 1.0);
            (p[0] - a[0] - t * u[0]).hypot(p[1] - a[1] - t * u[1])
        }
        Seg::Arc {
            center,
            radius,
            phi0,
            phi1,
        } => {
            let phi = (p[1] - center[1]).atan2(p[0] - center[0]);
            let (lo, hi) = (phi0.min(phi1), phi0.max(phi1));
            if phi >= lo && phi <= hi {
                ((p[0] - center[0]).hypot(p[1] - center[1]) - radius).abs()
            } else {
                let (a, b) = (s.start(), s.end());
                (p[0] - a[0])
                    .hypot(p[1] - a[1])
                    .min((p[0] - b[0]).hypot(p[1] - b[1]))
            }
        }
    }
}
use voxrs_phonation::fold_mesh::{fold_mesh, EPITHELIUM, MUSCLE};
use voxrs_phonation::fold_mesh::{fold_pair, FoldCounts, LayerThickness, LIGAMENT, SLP};
use voxrs_phonation::m5::{M5Outline, M5Params};

/// Distance from `p` to the line through `a` and `b`, and the projection parameter.
#[allow(dead_code)]
fn line_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> (f64, f64) {
    let u = [b[0] - a[0], b[1] - a[1]];
    let l = u[0].hypot(u[1]);
    let r = [p[0] - a[0], p[1] - a[1]];
    let t = (r[0] * u[0] + r[1] * u[1]) / (l * l);
    ((r[0] * u[1] - r[1] * u[0]).abs() / l, t)
}

#[test]
fn fold_dimensions_and_layer_thicknesses_match_the_parameters() {
    let params = M5Params::default();
    let outline = M5Outline::new(params).unwrap();
    let layers = LayerThickness::default();
    let fold = fold_mesh(&outline, &layers, FoldCounts::at_density(1.0), "").unwrap();
    let mesh = &fold.mesh;
    let (lo, hi) = mesh.bounding_box();
    let height = hi[1] - lo[1];
    let depth = hi[0] - lo[0];
    println!(
        "fold: {} cells, {} nodes, height {:.4} mm (outline {:.4} mm), depth {:.4} mm",
        mesh.n_cells(),
        mesh.n_nodes(),
        height * 1e3,
        outline.height() * 1e3,
        depth * 1e3
    );
    assert!((depth - params.depth_m).abs() / params.depth_m < 0.01);
    assert!((height - outline.height()).abs() / outline.height() < 0.01);
    // The outline height of M5 with T = 3 mm, theta = 40 deg, D = 9 mm (docs/references.md R2).
    assert!((outline.height() - 11.25e-3).abs() < 0.02e-3);
    assert!(
        (2400..=3000).contains(&mesh.n_cells()),
        "{}",
        mesh.n_cells()
    );

    // Layer boundaries: nodes shared by cells of two consecutive layers.
    let mut node_regions = vec![BTreeSet::new(); mesh.n_nodes()];
    for c in 0..mesh.n_cells() {
        for &n in mesh.cell(c) {
            node_regions[n].insert(mesh.region(c));
        }
    }
    let depth_of = [
        (EPITHELIUM, SLP, layers.epithelium_m),
        (SLP, LIGAMENT, layers.epithelium_m + layers.slp_m),
        (
            LIGAMENT,
            MUSCLE,
            layers.epithelium_m + layers.slp_m + layers.ligament_m,
        ),
    ];
    let outline_curve = outline.outline().whole();
    for (outer, inner, d_nominal) in depth_of {
        let mut worst: f64 = 0.0;
        let mut count = 0;
        for (n, regs) in node_regions.iter().enumerate() {
            if !(regs.contains(&outer) && regs.contains(&inner)) {
                continue;
            }
            let p = mesh.node(n);
            let dist = outline_curve
                .segs
                .iter()
                .map(|s| seg_distance(p, s))
                .fold(f64::INFINITY, f64::min);
            count += 1;
            worst = worst.max((dist - d_nominal).abs() / d_nominal);
        }
        println!(
            "depth of the {inner}-side boundary of region {outer}: nominal {:.3} mm, worst relative error {:.2e} over {count} nodes",
            d_nominal * 1e3,
            worst
        );
        assert!(count >= 100, "only {count} nodes measured");
        assert!(worst < 0.01, "layer depth off by {worst}");
    }
    // Contact surface: 24 edges on the medial wall.
    let contact = mesh.edges_with_tag("contact").unwrap();
    assert_eq!(contact.len(), 24);
    for e in &contact {
        for &n in &e.nodes {
            let (dist, _) = line_distance(mesh.node(n), outline.d, outline.c);
            assert!(dist < 1e-12);
        }
    }
    // Clamped edges all on the lateral end.
    for e in mesh.edges_with_tag("clamped").unwrap() {
        for &n in &e.nodes {
            assert!((mesh.node(n)[0] - outline.x_lateral).abs() < 1e-12);
        }
    }
    let clamped_len: f64 = mesh
        .edges_with_tag("clamped")
        .unwrap()
        .iter()
        .map(|e| {
            let (p, q) = (mesh.node(e.nodes[0]), mesh.node(e.nodes[1]));
            (p[0] - q[0]).hypot(p[1] - q[1])
        })
        .sum();
    assert!((clamped_len - outline.height()).abs() < 1e-9);
}

#[test]
fn fold_cells_are_well_shaped_at_every_density() {
    for &density in &[0.5, 1.0, 2.0] {
        for &psi in &[-10f64, 0.0, 10.0] {
            let outline = M5Outline::new(M5Params {
                glottal_angle_rad: psi.to_radians(),
                ..Default::default()
            })
            .unwrap();
            let fold = fold_mesh(
                &outline,
                &LayerThickness::default(),
                FoldCounts::at_density(density),
                "",
            )
            .unwrap();
            let m = &fold.mesh;
            let (mut ar, mut amin) = (0.0f64, 180.0f64);
            let mut worst_cell = 0;
            for c in 0..m.n_cells() {
                let (a, b) = m.cell_quality(c);
                ar = ar.max(a);
                if b < amin {
                    worst_cell = c;
                }
                amin = amin.min(b);
            }
            let wc: Vec<[f64; 2]> = m.cell(worst_cell).iter().map(|&n| m.node(n)).collect();
            println!(
                "worst-angle cell {worst_cell} (region {}): {wc:?}",
                m.region(worst_cell)
            );
            println!(
                "density {density}, psi {psi} deg: {} cells, worst aspect ratio {ar:.1}, minimum angle {amin:.1} deg",
                m.n_cells()
            );
            // Mesh::new rejected inverted cells already; these bound the shape.
            assert!(amin > 30.0, "minimum angle {amin}");
            // The 0.05 mm epithelium under lateral edges of up to ~1 mm (density 0.5) is thin.
            assert!(ar < 40.0, "aspect ratio {ar}");
        }
    }
}

#[test]
fn the_pair_is_mirrored_with_the_requested_gap() {
    let outline = M5Outline::new(M5Params::default()).unwrap();
    let (pair, left) = fold_pair(
        &outline,
        &LayerThickness::default(),
        FoldCounts::at_density(0.5),
    )
    .unwrap();
    assert_eq!(pair.n_cells(), 2 * left.mesh.n_cells());
    let l = pair.nodes_named("left_contact").unwrap();
    let r = pair.nodes_named("right_contact").unwrap();
    let xl = l.iter().map(|&n| pair.node(n)[0]).fold(f64::MIN, f64::max);
    let xr = r.iter().map(|&n| pair.node(n)[0]).fold(f64::MAX, f64::min);
    assert!(((xr - xl) - 0.2e-3).abs() < 1e-12, "gap {}", xr - xl);
    assert!((pair.area() - 2.0 * left.mesh.area()).abs() < 1e-15);
    for t in ["fold_surface", "contact", "clamped"] {
        assert_eq!(
            pair.edges_with_tag(t).unwrap().len(),
            2 * left
                .mesh
                .edges_with_tag(&format!("left_{t}"))
                .unwrap()
                .len()
        );
    }
}
