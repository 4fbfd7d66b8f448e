//! The interface map and the glottal closure on small meshes with known answers.

use voxrs_coupling::{ClosureOptions, GlottalClosure, InterfaceMap, Seal};
use voxrs_fem::mesh::structured_rectangle;
use voxrs_fem::CellKind;

#[test]
fn conforming_interface_passes_displacement_exactly() {
    // Fluid above y = 0, solid below: they share the line y = 0 with the same nodes.
    let fluid = structured_rectangle(6, 3, [0.0, 0.0], [1.0, 0.5], CellKind::Quad4).unwrap();
    let solid = structured_rectangle(6, 2, [0.0, -0.4], [1.0, 0.4], CellKind::Quad4).unwrap();
    let map = InterfaceMap::new(&fluid, "bottom", &solid, "top", 1e-12).unwrap();
    assert_eq!(map.fluid_nodes().len(), 7);
    assert_eq!(map.solid_nodes().len(), 7);
    assert_eq!(map.max_distance_m(), 0.0);
    let u: Vec<f64> = (0..solid.n_nodes())
        .flat_map(|n| {
            let p = solid.node(n);
            [p[0].sin(), 0.1 * p[0] * p[0]]
        })
        .collect();
    let mut uf = vec![[0.0; 2]; fluid.n_nodes()];
    map.displacement(&u, &mut uf);
    for &n in map.fluid_nodes() {
        let x = fluid.node(n)[0];
        assert_eq!(uf[n], [x.sin(), 0.1 * x * x]);
    }
}

#[test]
fn nonmatching_interface_conserves_force_and_work() {
    let fluid = structured_rectangle(7, 2, [0.0, 0.0], [1.0, 0.5], CellKind::Quad4).unwrap();
    let solid = structured_rectangle(3, 2, [0.0, -0.4], [1.0, 0.4], CellKind::Quad4).unwrap();
    let map = InterfaceMap::new(&fluid, "bottom", &solid, "top", 1e-12).unwrap();
    // A linear displacement field is reproduced exactly by the linear stencil.
    let u: Vec<f64> = (0..solid.n_nodes())
        .flat_map(|n| {
            let p = solid.node(n);
            [0.3 * p[0] + 0.1, -0.2 * p[0]]
        })
        .collect();
    let mut uf = vec![[0.0; 2]; fluid.n_nodes()];
    map.displacement(&u, &mut uf);
    let mut ff = vec![0.0; 2 * fluid.n_nodes()];
    for &n in map.fluid_nodes() {
        let x = fluid.node(n)[0];
        assert!((uf[n][0] - (0.3 * x + 0.1)).abs() < 1e-14);
        assert!((uf[n][1] + 0.2 * x).abs() < 1e-14);
        ff[2 * n] = 1.0 + x;
        ff[2 * n + 1] = -2.0 * x * x;
    }
    let mut fs = vec![0.0; 2 * solid.n_nodes()];
    map.add_forces(&ff, &mut fs, |_| false);
    let sum = |f: &[f64], c: usize| f.iter().skip(c).step_by(2).sum::<f64>();
    assert!((sum(&ff, 0) - sum(&fs, 0)).abs() < 1e-12);
    assert!((sum(&ff, 1) - sum(&fs, 1)).abs() < 1e-12);
    // The power of the transferred forces is the same on both sides.
    let wf: f64 = map
        .fluid_nodes()
        .iter()
        .map(|&n| ff[2 * n] * uf[n][0] + ff[2 * n + 1] * uf[n][1])
        .sum();
    let ws: f64 = fs.iter().zip(&u).map(|(f, u)| f * u).sum();
    assert!((wf - ws).abs() < 1e-12, "{wf} vs {ws}");
}

#[test]
fn interface_too_far_is_refused_with_the_node() {
    let fluid = structured_rectangle(4, 2, [0.0, 0.01], [1.0, 0.5], CellKind::Quad4).unwrap();
    let solid = structured_rectangle(4, 2, [0.0, -0.4], [1.0, 0.4], CellKind::Quad4).unwrap();
    let e = InterfaceMap::new(&fluid, "bottom", &solid, "top", 1e-6).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("fluid node") && msg.contains("'bottom'") && msg.contains("'top'"),
        "{msg}"
    );
}

/// A channel 1 mm wide (x in [-0.5, 0.5] mm) and 3 mm long, 6 cells across, 10 rows.
fn channel() -> voxrs_fem::mesh::Mesh {
    structured_rectangle(6, 10, [-0.5e-3, 0.0], [1e-3, 3e-3], CellKind::Quad4).unwrap()
}

/// Rows 2..=8 (0.5 < y < 2.5 mm) pinched to a gap of 0.04 mm, the rest at 0.8 mm.
fn middle_rows_pinched(mesh: &voxrs_fem::mesh::Mesh) -> Vec<[f64; 2]> {
    squeeze(mesh, |y| {
        if y > 0.5e-3 && y < 2.5e-3 {
            0.48e-3
        } else {
            0.1e-3
        }
    })
}

/// Walls moved inwards by `d(y)` each side.
fn squeeze(mesh: &voxrs_fem::mesh::Mesh, d: impl Fn(f64) -> f64) -> Vec<[f64; 2]> {
    let mut u = vec![[0.0; 2]; mesh.n_nodes()];
    for n in mesh.tag_nodes("left").unwrap() {
        u[n][0] = d(mesh.node(n)[1]);
    }
    for n in mesh.tag_nodes("right").unwrap() {
        u[n][0] = -d(mesh.node(n)[1]);
    }
    u
}

#[test]
fn closure_clamps_gap_and_closes_at_least_two_rows() {
    let mesh = channel();
    let x: Vec<[f64; 2]> = (0..mesh.n_nodes()).map(|n| mesh.node(n)).collect();
    for seal in [Seal::Whole, Seal::Downstream] {
        let opts = ClosureOptions {
            min_gap_m: 0.15e-3,
            min_rows: 2,
            seal,
            ..Default::default()
        };
        let c = GlottalClosure::new(&mesh, 0, "left", "right", opts).unwrap();
        assert_eq!(c.n_rows(), 11);
        // Open: nothing happens.
        let mut u = squeeze(&mesh, |_| 0.1e-3);
        let before = u.clone();
        let s = c.apply(&x, &mut u);
        assert!(s.closed_rows.is_empty() && s.zero_velocity_nodes.is_empty());
        assert_eq!(u, before);
        assert!((s.min_gap_m - 0.8e-3).abs() < 1e-15);
        // One row (y = 1.5 mm) would close to 0.1 mm: clamped to 0.15 mm, and a second row added.
        let mut u = squeeze(&mesh, |y| {
            if (y - 1.5e-3).abs() < 1e-9 {
                0.45e-3
            } else {
                0.2e-3
            }
        });
        let s = c.apply(&x, &mut u);
        assert_eq!(s.closed_rows.len(), 2, "{seal:?}");
        assert!(s.closed_rows.contains(&5));
        let (l, r) = c.row_ends(5);
        let gap = (x[r][0] + u[r][0]) - (x[l][0] + u[l][0]);
        assert!((gap - 0.15e-3).abs() < 1e-15, "gap {gap}");
        assert_eq!(s.zero_velocity_nodes.len(), 2 * 7);
        // Rows 2..=8 below the gap: the whole run, or its two downstream rows.
        let mut u = middle_rows_pinched(&mesh);
        let s = c.apply(&x, &mut u);
        match seal {
            Seal::Whole => assert_eq!(s.closed_rows, (2..=8).collect::<Vec<_>>()),
            Seal::Downstream => assert_eq!(s.closed_rows, vec![7, 8]),
            Seal::Valve => unreachable!(),
        }
        // Two runs (rows 1-3 and 6-8): the downstream seal closes only the upper one
        // (no trapped pocket between two seals).
        let mut u = squeeze(&mesh, |y| {
            if (0.2e-3..1.0e-3).contains(&y) || (1.7e-3..2.5e-3).contains(&y) {
                0.48e-3
            } else {
                0.1e-3
            }
        });
        let s = c.apply(&x, &mut u);
        match seal {
            Seal::Whole => assert_eq!(s.closed_rows, vec![1, 2, 3, 6, 7, 8]),
            Seal::Downstream => assert_eq!(s.closed_rows, vec![7, 8]),
            Seal::Valve => unreachable!(),
        }
        let mut u = middle_rows_pinched(&mesh);
        let _ = c.apply(&x, &mut u);
        // Every row of the run is clamped to the minimal gap either way.
        for k in 2..=8 {
            let (l, r) = c.row_ends(k);
            let gap = (x[r][0] + u[r][0]) - (x[l][0] + u[l][0]);
            assert!((gap - 0.15e-3).abs() < 1e-15);
        }
        // An asymmetric closure keeps its midpoint.
        let mut u = squeeze(&mesh, |_| 0.0);
        for n in mesh.tag_nodes("left").unwrap() {
            u[n][0] = 0.9e-3;
        }
        let s = c.apply(&x, &mut u);
        assert_eq!(
            s.closed_rows.len(),
            if seal == Seal::Whole { 11 } else { 2 }
        );
        let (l, r) = c.row_ends(0);
        let mid = 0.5 * ((x[r][0] + u[r][0]) + (x[l][0] + u[l][0]));
        assert!((mid - 0.45e-3).abs() < 1e-15, "{mid}");
    }
}

#[test]
fn valve_seal_gives_the_real_gap_resistance_and_no_zero_velocity() {
    let mesh = channel();
    let x: Vec<[f64; 2]> = (0..mesh.n_nodes()).map(|n| mesh.node(n)).collect();
    let (gc, mu) = (0.15e-3, 1.8e-5);
    let opts = ClosureOptions {
        min_gap_m: gc,
        seal: Seal::Valve,
        viscosity_pa_s: mu,
        valve_floor: 0.1,
        ..Default::default()
    };
    let c = GlottalClosure::new(&mesh, 0, "left", "right", opts).unwrap();
    let drag_of = |g: f64| 12.0 * mu * gc * (1.0 / g.powi(3) - 1.0 / gc.powi(3));
    // Open everywhere: no drag at all.
    let mut u = squeeze(&mesh, |_| 0.1e-3);
    let s = c.apply(&x, &mut u);
    assert!(c.cell_drag(&s, mesh.n_cells()).is_empty());
    // Rows 2..=8 at a real gap of 0.04 mm: clamped to 0.15 mm, no zero velocity, and
    // the drag of the real gap in every band that touches one of them (bands 1..=8).
    let mut u = middle_rows_pinched(&mesh);
    let s = c.apply(&x, &mut u);
    assert_eq!(s.closed_rows, (2..=8).collect::<Vec<_>>());
    assert!(s.zero_velocity_nodes.is_empty());
    for k in 2..=8 {
        let (l, r) = c.row_ends(k);
        let gap = (x[r][0] + u[r][0]) - (x[l][0] + u[l][0]);
        assert!((gap - gc).abs() < 1e-15);
        assert!((s.row_gaps_m[k] - 0.04e-3).abs() < 1e-15);
    }
    let drag = c.cell_drag(&s, mesh.n_cells());
    assert_eq!(drag.len(), mesh.n_cells());
    // structured_rectangle numbers cells row by row, 6 per band.
    for (band, cells) in drag.chunks(6).enumerate() {
        let want = if (1..=8).contains(&band) {
            drag_of(0.04e-3)
        } else {
            0.0
        };
        for d in cells {
            assert!((d - want).abs() <= 1e-12 * want, "band {band}");
        }
    }
    // The resistance is continuous at the closure gap and grows as the gap closes,
    // down to the floor (folds in contact or overlapping use the floor's drag).
    let drag_at = |gap: f64| {
        let mut u = squeeze(&mesh, |y| {
            if (y - 1.5e-3).abs() < 1e-9 {
                0.5 * (1e-3 - gap)
            } else {
                0.1e-3
            }
        });
        let s = c.apply(&x, &mut u);
        let d = c.cell_drag(&s, mesh.n_cells());
        if d.is_empty() {
            0.0
        } else {
            d[6 * 5]
        }
    };
    assert_eq!(drag_at(0.2e-3), 0.0);
    assert!(drag_at(gc * (1.0 - 1e-9)) < 1e-6 * drag_of(0.1 * gc));
    let mut last = 0.0;
    for g in [0.14e-3, 0.1e-3, 0.05e-3, 0.02e-3, 0.015e-3] {
        let d = drag_at(g);
        assert!(d > last && (d - drag_of(g)).abs() <= 1e-12 * d, "{g}: {d}");
        last = d;
    }
    for g in [0.01e-3, 0.0, -0.05e-3] {
        assert!((drag_at(g) - drag_of(0.1 * gc)).abs() <= 1e-12 * last);
    }
}

#[test]
fn closure_options_are_checked() {
    let mesh = channel();
    let bad = ClosureOptions {
        min_gap_m: 0.0,
        ..Default::default()
    };
    assert!(GlottalClosure::new(&mesh, 0, "left", "right", bad)
        .unwrap_err()
        .to_string()
        .contains("min_gap_m"));
    assert!(GlottalClosure::new(&mesh, 7, "left", "right", ClosureOptions::default()).is_err());
}

#[test]
fn straight_rows_put_the_inner_nodes_between_the_row_ends() {
    // Walls moved in and up by different amounts per row (one row clamped): with
    // straight rows every inner node lies on the segment between its row's ends, at
    // its reference fraction; without, inner nodes are left as they were.
    let mesh = channel();
    let x: Vec<[f64; 2]> = (0..mesh.n_nodes()).map(|n| mesh.node(n)).collect();
    let mut u = squeeze(&mesh, |y| {
        if (y - 1.5e-3).abs() < 1e-9 {
            0.45e-3
        } else {
            0.1e-3 + 0.05 * y
        }
    });
    for n in mesh.tag_nodes("left").unwrap() {
        u[n][1] = 0.2e-3 + 0.1 * mesh.node(n)[1];
    }
    for n in mesh.tag_nodes("right").unwrap() {
        u[n][1] = 0.1e-3;
    }
    for straight in [false, true] {
        let opts = ClosureOptions {
            min_gap_m: 0.15e-3,
            min_rows: 2,
            seal: Seal::Valve,
            straight_rows: straight,
            ..Default::default()
        };
        let c = GlottalClosure::new(&mesh, 0, "left", "right", opts).unwrap();
        let mut v = u.clone();
        let s = c.apply(&x, &mut v);
        assert!(s.closed_rows.contains(&5));
        for k in 0..c.n_rows() {
            let (l, r) = c.row_ends(k);
            for &n in c.row_nodes(k) {
                if n == l || n == r {
                    continue;
                }
                if !straight {
                    assert_eq!(v[n], u[n]);
                    continue;
                }
                let f = (x[n][0] - x[l][0]) / (x[r][0] - x[l][0]);
                for (i, got) in v[n].iter().enumerate() {
                    let want = v[l][i] + f * (v[r][i] - v[l][i]);
                    assert!((got - want).abs() < 1e-18, "row {k} node {n}");
                }
            }
        }
    }
}

/// A channel 1 mm wide, 6 cells across and 12 rows: the glottis (region 1) is node
/// rows 4..=8 (y in [1, 2] mm), the rows beyond it (region 0) funnel out below and
/// above it and bend into a V above it, as the exit of the airway mesh does. The
/// walls are tagged "left" / "right" up to the reference height `wall_top` [m].
fn funnel(wall_top: f64) -> voxrs_fem::mesh::Mesh {
    let base = structured_rectangle(6, 12, [-0.5e-3, 0.0], [1e-3, 3e-3], CellKind::Quad4).unwrap();
    let nodes: Vec<[f64; 2]> = base
        .nodes()
        .iter()
        .map(|&[x, y]| {
            let above = (y - 2e-3).max(0.0) / 1e-3; // 0..1 above the glottis
            let below = (1e-3 - y).max(0.0) / 1e-3; // 0..1 below it
            let widen = 1.0 + 1.5 * above + 0.8 * below;
            let bend = 0.3e-3 * above * (1.0 - (2.0 * x / 1e-3).powi(2));
            [
                x * widen * (1.0 + 0.3 * above * (x / 0.5e-3).powi(2)),
                y + bend,
            ]
        })
        .collect();
    let cells: Vec<(CellKind, Vec<usize>)> = (0..base.n_cells())
        .map(|c| (CellKind::Quad4, base.cell(c).to_vec()))
        .collect();
    let regions: Vec<u32> = (0..base.n_cells())
        .map(|c| {
            let y = base.cell(c).iter().map(|&n| base.node(n)[1]).sum::<f64>() / 4.0;
            u32::from(y > 1e-3 && y < 2e-3)
        })
        .collect();
    let mut mesh = voxrs_fem::mesh::Mesh::new(nodes, &cells, regions).unwrap();
    for side in ["left", "right"] {
        let edges: Vec<[usize; 2]> = base
            .edges_with_tag(side)
            .unwrap()
            .iter()
            .map(|e| e.nodes)
            .filter(|e| e.iter().all(|&n| base.node(n)[1] <= wall_top + 1e-12))
            .collect();
        mesh.add_tagged_edges(side, &edges).unwrap();
    }
    mesh
}

#[test]
fn fan_rows_beyond_the_glottis_are_traced_and_interpolated_by_arc_length() {
    let mesh = funnel(3e-3);
    let x: Vec<[f64; 2]> = (0..mesh.n_nodes()).map(|n| mesh.node(n)).collect();
    // The walls move in by 0.2 mm, the left one also up by 0.1 mm, the right one
    // down by 0.05 mm with a tilt: every row's ends move differently.
    let mut u = vec![[0.0; 2]; mesh.n_nodes()];
    for n in mesh.tag_nodes("left").unwrap() {
        u[n] = [0.2e-3, 0.1e-3 + 0.02 * x[n][1]];
    }
    for n in mesh.tag_nodes("right").unwrap() {
        u[n] = [-0.2e-3, -0.05e-3 - 0.01 * x[n][1]];
    }
    for straight in [false, true] {
        let opts = ClosureOptions {
            min_gap_m: 0.15e-3,
            seal: Seal::Valve,
            straight_rows: straight,
            ..Default::default()
        };
        let c = GlottalClosure::new(&mesh, 1, "left", "right", opts).unwrap();
        assert_eq!(c.n_rows(), 5, "glottal node rows 4..=8");
        // Node rows 0..=3 below and 9..=12 above.
        assert_eq!(c.n_fan_rows(), 8);
        let mut v = u.clone();
        c.apply(&x, &mut v);
        for k in 0..c.n_fan_rows() {
            let row = c.fan_row_nodes(k);
            assert_eq!(row.len(), 7);
            let (l, r) = (row[0], row[6]);
            assert!(x[l][0] < 0.0 && x[r][0] > 0.0);
            let lengths: Vec<f64> = row
                .windows(2)
                .map(|w| (x[w[1]][0] - x[w[0]][0]).hypot(x[w[1]][1] - x[w[0]][1]))
                .collect();
            let total: f64 = lengths.iter().sum();
            let mut along = 0.0;
            for (i, &n) in row.iter().enumerate().skip(1).take(5) {
                along += lengths[i - 1];
                if !straight {
                    assert_eq!(v[n], [0.0; 2], "fan node {n} left to the mesh motion");
                    continue;
                }
                let f = along / total;
                for (d, got) in v[n].iter().enumerate() {
                    let want = v[l][d] + f * (v[r][d] - v[l][d]);
                    assert!((got - want).abs() < 1e-15, "fan row {k} node {n}");
                }
            }
        }
        let interpolated = c.interpolated_nodes();
        if straight {
            // Every node of the mesh is on a glottal or a fan row here.
            assert_eq!(interpolated, (0..mesh.n_nodes()).collect::<Vec<_>>());
        } else {
            assert!(interpolated.is_empty());
        }
    }
}

#[test]
fn fan_rows_stop_where_a_row_leaves_the_interfaces() {
    // Walls tagged only up to y = 2.5 mm (reference): above the glottis node rows 9
    // and 10 end on them, row 11 does not, and tracing stops there.
    let mesh = funnel(2.5e-3);
    let opts = ClosureOptions {
        straight_rows: true,
        ..Default::default()
    };
    let c = GlottalClosure::new(&mesh, 1, "left", "right", opts).unwrap();
    assert_eq!(c.n_fan_rows(), 4 + 2);
}
