//! Pseudo-elastic mesh motion: a channel narrowed to 1/20 of its width by a moving
//! wall bump keeps every cell valid; a motion that would invert a cell is refused.

use std::sync::Arc;
use voxrs_fem::mesh::structured_rectangle;
use voxrs_fem::CellKind;
use voxrs_flow::error::FlowError;
use voxrs_flow::mesh_motion::{MeshMotion, MeshMotionOptions};

const L: f64 = 0.02;
const H: f64 = 0.004;

/// A 40 x 12 channel whose rows are graded towards the moving top wall (top cells
/// 1/7 of the bottom ones), as a fluid mesh is refined where the gap closes.
fn graded_channel(kind: CellKind) -> Arc<voxrs_fem::Mesh> {
    let mut m = structured_rectangle(40, 12, [0.0, 0.0], [L, H], kind).unwrap();
    let b: f64 = 2.0;
    let x: Vec<[f64; 2]> = m
        .nodes()
        .iter()
        .map(|p| [p[0], H * (1.0 - (-b * p[1] / H).exp()) / (1.0 - (-b).exp())])
        .collect();
    m.set_nodes(x).unwrap();
    Arc::new(m)
}

fn bump_displacement(mesh: &voxrs_fem::Mesh, closure: f64) -> Vec<[f64; 2]> {
    // The top wall pushed down by `closure` x H at the middle (a Gaussian bump of
    // half-width L/2); the inlet and outlet nodes slide with u_y proportional to y, so
    // the boundary data are compatible at the corners. Only boundary entries are read.
    mesh.nodes()
        .iter()
        .map(|p| {
            let s = ((p[0] - 0.5 * L) / (L / 2.0)).powi(2);
            [0.0, -closure * p[1] * (-s).exp()]
        })
        .collect()
}

#[test]
fn channel_narrowed_to_one_twentieth_keeps_every_cell_valid() {
    let cases = [
        (
            "uniform quads",
            Arc::new(structured_rectangle(40, 12, [0.0, 0.0], [L, H], CellKind::Quad4).unwrap()),
        ),
        (
            "uniform triangles",
            Arc::new(structured_rectangle(40, 12, [0.0, 0.0], [L, H], CellKind::Tri3).unwrap()),
        ),
        ("graded quads", graded_channel(CellKind::Quad4)),
    ];
    for (name, mesh) in cases {
        let mut mm = MeshMotion::new(mesh.clone(), MeshMotionOptions::default(), None).unwrap();
        let mut worst = f64::INFINITY;
        for step in 1..=19 {
            let closure = step as f64 / 20.0; // down to a gap of H/20
            let x = mm
                .positions(&bump_displacement(&mesh, closure))
                .unwrap_or_else(|e| panic!("{name} at closure {closure}: {e}"));
            let (_, q) = mm.worst_cell(&x);
            worst = worst.min(q);
            // The positions are a valid mesh for the core as well.
            let mut m2 = (*mesh).clone();
            m2.set_nodes(x.clone()).unwrap();
        }
        println!("{name}: smallest cell quality down to a gap of H/20: {worst:.3}");
        // At a gap of H/20 the cells under the bump keep ~1/20 of their area.
        assert!(worst > 0.03);
        // Stiffening by the reference area (chi > 0) moves the compression of a closing
        // gap into the large cells: measured, and why the default is chi = 0.
        for chi in [1.0, 2.0] {
            let opts = MeshMotionOptions {
                stiffening_exponent: chi,
                ..Default::default()
            };
            let mut stiff = MeshMotion::new(mesh.clone(), opts, None).unwrap();
            match stiff.positions(&bump_displacement(&mesh, 0.95)) {
                Ok(x) => println!("{name}: chi = {chi}: quality {:.3}", stiff.worst_cell(&x).1),
                Err(e) => println!("{name}: chi = {chi}: {e}"),
            }
        }
    }
}

#[test]
fn quality_check_fires_before_a_cell_inverts() {
    let mesh = Arc::new(structured_rectangle(40, 12, [0.0, 0.0], [L, H], CellKind::Quad4).unwrap());
    let mut mm = MeshMotion::new(mesh.clone(), MeshMotionOptions::default(), None).unwrap();
    // The top wall pushed through the bottom one: the cells below would invert.
    let x_before = mm.positions(&bump_displacement(&mesh, 0.5)).unwrap();
    match mm.positions(&bump_displacement(&mesh, 1.3)) {
        Err(FlowError::MeshQuality {
            cell,
            quality,
            limit,
        }) => {
            println!("refused: cell {cell}, quality {quality:.3e} < {limit}");
            assert!(quality < limit);
        }
        other => panic!("expected a mesh-quality error, got {other:?}"),
    }
    assert!(mm.worst_cell(&x_before).1 > 0.5);
    // Closing exactly to zero gap is refused as well (degenerate cells).
    assert!(mm.positions(&bump_displacement(&mesh, 1.0)).is_err());
    // A bad option names its field.
    let bad = MeshMotionOptions {
        poisson_ratio: 0.5,
        ..Default::default()
    };
    let msg = MeshMotion::new(mesh, bad, None).err().unwrap().to_string();
    assert!(msg.contains("poisson_ratio"), "{msg}");
}
