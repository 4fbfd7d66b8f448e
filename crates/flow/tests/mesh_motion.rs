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

/// An annulus, radii 0.25 and 1, 48 cells around and 12 across (graded towards the
/// inner ring, as a fluid mesh is refined next to a body).
fn annulus() -> Arc<voxrs_fem::Mesh> {
    let (nt, nr) = (48usize, 12usize);
    let (r0, r1) = (0.25f64, 1.0f64);
    let mut nodes = Vec::new();
    for j in 0..=nr {
        let s = j as f64 / nr as f64;
        let r = r0 * (r1 / r0).powf(s);
        for i in 0..nt {
            let t = 2.0 * std::f64::consts::PI * i as f64 / nt as f64;
            nodes.push([r * t.cos(), r * t.sin()]);
        }
    }
    let id = |i: usize, j: usize| j * nt + i % nt;
    let cells: Vec<(CellKind, Vec<usize>)> = (0..nr)
        .flat_map(|j| {
            (0..nt).map(move |i| {
                (
                    CellKind::Quad4,
                    vec![id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j)],
                )
            })
        })
        .collect();
    let n = cells.len();
    Arc::new(voxrs_fem::Mesh::new(nodes, &cells, vec![0; n]).unwrap())
}

/// The inner ring turned by `angle` about the origin, the outer ring fixed.
fn turned(mesh: &voxrs_fem::Mesh, angle: f64) -> Vec<[f64; 2]> {
    let (c, s) = (angle.cos(), angle.sin());
    mesh.nodes()
        .iter()
        .map(|p| {
            if (p[0].hypot(p[1]) - 0.25).abs() < 1e-9 {
                [c * p[0] - s * p[1] - p[0], s * p[0] + c * p[1] - p[1]]
            } else {
                [0.0, 0.0]
            }
        })
        .collect()
}

#[test]
fn rebased_motion_follows_a_body_turned_far_beyond_the_reference_motion() {
    // A linear pseudo-solid on the reference mesh sees a large rotation of the body
    // as a stretch and inverts cells; rebased on the last accepted mesh whenever a
    // cell has lost 30% of its shape, it follows the turning body in 2-degree steps.
    let mesh = annulus();
    let deg = std::f64::consts::PI / 180.0;
    // The largest angle, in 2-degree steps up to 180, that each motion follows.
    let reach = |chi: f64, rebase_quality: f64| {
        let opts = MeshMotionOptions {
            stiffening_exponent: chi,
            rebase_quality,
            ..Default::default()
        };
        let mut mm = MeshMotion::new(mesh.clone(), opts, None).unwrap();
        let mut reached = 0.0;
        for k in 1..=90 {
            let a = 2.0 * k as f64;
            let Ok(x) = mm.positions(&turned(&mesh, a * deg)) else {
                break;
            };
            reached = a;
            mm.rebase_if_distorted(&x).unwrap();
        }
        println!(
            "chi = {chi}, rebase below {rebase_quality}: {reached} degrees, {} rebases",
            mm.rebases()
        );
        reached
    };
    // Measured: 54 (chi 0) and 92 (chi 1) degrees on the reference mesh; rebased, 104
    // and the whole 180 degrees.
    let (ref0, ref1) = (reach(0.0, 0.0), reach(1.0, 0.0));
    let (inc0, inc1) = (reach(0.0, 0.7), reach(1.0, 0.7));
    assert!(ref0 < 90.0 && ref1 < 120.0, "{ref0} {ref1}");
    assert!(inc0 >= 1.5 * ref0, "{inc0} against {ref0}");
    assert!(inc1 >= 1.5 * ref1, "{inc1} against {ref1}");
    assert_eq!(inc1, 180.0);
}

#[test]
fn rebasing_keeps_the_motion_a_function_of_the_boundary_at_the_base() {
    // Without distortion nothing is rebased and positions are bit-identical to the
    // reference motion; a rebase onto the reference itself changes nothing but the
    // round-off of the displacement; a rebase onto an inverted mesh is refused and
    // leaves the motion as it was.
    let mesh = graded_channel(CellKind::Quad4);
    let opts = MeshMotionOptions {
        rebase_quality: 0.7,
        ..Default::default()
    };
    let mut a = MeshMotion::new(mesh.clone(), MeshMotionOptions::default(), None).unwrap();
    let mut b = MeshMotion::new(mesh.clone(), opts, None).unwrap();
    let u = bump_displacement(&mesh, 0.05);
    let (xa, xb) = (a.positions(&u).unwrap(), b.positions(&u).unwrap());
    assert_eq!(xa, xb);
    assert!(!b.rebase_if_distorted(&xb).unwrap());
    assert_eq!(b.rebases(), 0);
    b.rebase(mesh.nodes()).unwrap();
    let xc = b.positions(&u).unwrap();
    let d = xa
        .iter()
        .zip(&xc)
        .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
        .fold(0.0, f64::max);
    assert!(d < 1e-15, "{d}");
    let mut bad = mesh.nodes().to_vec();
    let c = mesh.cell(0).to_vec();
    bad.swap(c[0], c[2]);
    let err = b.rebase(&bad).unwrap_err();
    assert!(matches!(err, FlowError::MeshQuality { .. }), "{err}");
    assert_eq!(b.positions(&u).unwrap(), xc);
    let bad_opts = MeshMotionOptions {
        rebase_quality: 1.0,
        ..Default::default()
    };
    let msg = MeshMotion::new(mesh, bad_opts, None)
        .err()
        .unwrap()
        .to_string();
    assert!(msg.contains("rebase_quality"), "{msg}");
}

#[test]
fn a_first_mesh_far_from_the_reference_is_reached_in_increments() {
    // The inner ring sent 80 degrees round (along the chord: increments of a
    // displacement are straight lines) is refused in one go (the reference motion
    // follows a turn to 54 degrees); in up to 16 increments, rebasing on each, it is
    // reached with every cell valid.
    let mesh = annulus();
    let opts = MeshMotionOptions {
        stiffening_exponent: 0.0,
        rebase_quality: 0.7,
        ..Default::default()
    };
    let mut mm = MeshMotion::new(mesh.clone(), opts, None).unwrap();
    let u = turned(&mesh, 80f64.to_radians());
    assert!(mm.positions(&u).is_err());
    let x = mm.positions_in_increments(&u, 16).unwrap();
    let q = mm.worst_cell(&x).1;
    println!(
        "80 degrees in increments: worst quality {q:.3}, {} rebases",
        mm.rebases()
    );
    assert!(q > 0.02, "{q}");
    // The inner ring is where it was sent.
    for (p, (x0, d)) in x.iter().zip(mesh.nodes().iter().zip(&u)) {
        if (x0[0].hypot(x0[1]) - 0.25).abs() < 1e-9 {
            assert!((p[0] - x0[0] - d[0]).hypot(p[1] - x0[1] - d[1]) < 1e-12);
        }
    }
    // And a motion that no number of increments makes valid is still refused.
    let mut inverted = turned(&mesh, 0.0);
    for (d, p) in inverted.iter_mut().zip(mesh.nodes()) {
        if (p[0].hypot(p[1]) - 0.25).abs() < 1e-9 {
            *d = [-2.0 * p[0], -2.0 * p[1]];
        }
    }
    assert!(matches!(
        mm.positions_in_increments(&inverted, 4),
        Err(FlowError::MeshQuality { .. })
    ));
}

#[test]
fn a_rebased_motion_returns_to_the_reference_and_leaves_no_drift() {
    // The inner ring turned to 100 degrees and back to 0 in 2-degree steps, three
    // times. A rebased motion depends on its path: without the way back to the
    // reference operator the interior had drifted by 0.103 (a tenth of the outer
    // radius) at the end (measured before the return was added). Rebased on the way
    // out and back on the reference operator on the way back, the mesh returns
    // exactly to the reference.
    let mesh = annulus();
    let deg = std::f64::consts::PI / 180.0;
    let path: Vec<f64> = (0..3)
        .flat_map(|_| (1..=50).chain((0..50).rev()).map(|k| 2.0 * k as f64))
        .collect();
    let opts = MeshMotionOptions {
        stiffening_exponent: 1.0,
        rebase_quality: 0.7,
        ..Default::default()
    };
    let mut mm = MeshMotion::new(mesh.clone(), opts, None).unwrap();
    let (mut x, mut worst, mut changes) = (mesh.nodes().to_vec(), 1.0f64, 0);
    for &a in &path {
        x = mm.positions_or_rebase(&turned(&mesh, a * deg), &x).unwrap();
        worst = worst.min(mm.worst_cell(&x).1);
        changes += usize::from(mm.rebase_if_distorted(&x).unwrap());
    }
    let drift = x
        .iter()
        .zip(mesh.nodes())
        .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
        .fold(0.0, f64::max);
    println!(
        "drift {drift:.3e}, worst quality {worst:.3}, {} rebases, {changes} operator changes",
        mm.rebases()
    );
    assert!(mm.base().is_none());
    assert_eq!(drift, 0.0);
    assert!(worst > 0.05, "{worst}");
    // Out and back three times: rebased and returned at least once each way.
    assert!(
        mm.rebases() >= 3 && changes >= 6,
        "{} {changes}",
        mm.rebases()
    );
}
